#!/usr/bin/env bash
# The real-scan check of the recommended prior (demo/prior.ckpt): on each labelled real scan of
# ../shared/data, the prior against a model trained from scratch on the same blocks with the same
# recipe, suggested against random blocks, over support draws (pointmaml site-eval); each scan
# with the adaptation variants VARIANTS (default: plain, balanced, balanced+self-train; also self-train, support-stats,
# no-label-shift, no-head, single (one network, no ensemble), untransduced: one network, neither label shift nor descriptor
# head, the issue's plain baseline).
#   bench/real_scans.sh BUILD_DIR PRIOR OUT_DIR [DRAWS] [VARIANTS]
set -euo pipefail
BUILD=${1:?usage: bench/real_scans.sh BUILD_DIR PRIOR OUT_DIR [DRAWS] [VARIANTS]}
PRIOR=${2:?prior checkpoint}
OUT=${3:?output folder}
DRAWS=${4:-5}
VARIANTS=${5:-"plain balanced balanced+self-train"}
CLI="$BUILD/pointmaml"
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=bench/lib.sh
. "$here/lib.sh"
data=$(shared_data real_scans.sh) || exit 2
mkdir -p "$OUT"
"$CLI" -q prepare --s3dis "$data/forest_tls" --out "$OUT/forest" --class-map "$here/../configs/classes/forest.classes" > /dev/null
: > "$OUT/real_scans.md"
for variant in $VARIANTS; do
  case "$variant" in
    plain) flags="--balance off --self-train 0" ;;
    balanced) flags="--balance on --self-train 0" ;;
    balanced+self-train) flags="--balance on --self-train 1" ;;
    self-train) flags="--balance off --self-train 1" ;;
    support-stats) flags="--balance off --self-train 0 --norm-stats support" ;;
    no-label-shift) flags="--balance off --self-train 0 --label-shift off" ;;
    no-head) flags="--balance off --self-train 0 --head-weight 0" ;;
    untransduced) flags="--balance off --self-train 0 --head-weight 0 --label-shift off --ensemble 1" ;;
    single) flags="--balance off --self-train 0 --ensemble 1" ;;
    *) echo "real_scans.sh: unknown variant $variant (plain, balanced, balanced+self-train, self-train, support-stats, no-label-shift, no-head, single, untransduced)" >&2; exit 2 ;;
  esac
  dir="$OUT/$variant"
  mkdir -p "$dir"
  # Forest TLS plots (S3DIS layout, classes ground / tree / clutter): support from one plot, the other scored.
  # shellcheck disable=SC2086
  "$CLI" -q site-eval --model "$PRIOR" --scan "$OUT/forest/Area_2_linchang_2.npy" --support-scan "$OUT/forest/Area_1_Park_1.npy" \
    --draws "$DRAWS" $flags --title "[$variant] forest TLS: support Park_1, scored linchang_2" --out "$dir"
  # shellcheck disable=SC2086
  "$CLI" -q site-eval --model "$PRIOR" --scan "$OUT/forest/Area_1_Park_1.npy" --support-scan "$OUT/forest/Area_2_linchang_2.npy" \
    --draws "$DRAWS" $flags --title "[$variant] forest TLS: support linchang_2, scored Park_1" --out "$dir"
  # Each forest plot as a user labels it: the support blocks cut from the plot itself, their points not scored.
  for plot in Area_1_Park_1 Area_2_linchang_2; do
    # shellcheck disable=SC2086
    "$CLI" -q site-eval --model "$PRIOR" --scan "$OUT/forest/$plot.npy" --square 0 --draws "$DRAWS" $flags \
      --title "[$variant] forest TLS: support blocks from $plot itself, their points not scored" --out "$dir/forest_self"
  done
  # Oakland outdoor LiDAR tiles (codes mapped to ground / vegetation / facade / vehicle / other).
  # shellcheck disable=SC2086
  "$CLI" -q site-eval --model "$PRIOR" --scan "$data/oakland3d/oakland_part2_1.xyz_label_conf" --format text --label-column 3 \
    --class-map "$here/../configs/classes/oakland.classes" --draws "$DRAWS" $flags \
    --title "[$variant] Oakland tile 1: 2 m checkerboard, support from black squares, white squares scored" --out "$dir"
  # The same tile as a user labels it: the support blocks cut from the whole tile, their points not scored.
  # shellcheck disable=SC2086
  "$CLI" -q site-eval --model "$PRIOR" --scan "$data/oakland3d/oakland_part2_1.xyz_label_conf" --square 0 --format text \
    --label-column 3 --class-map "$here/../configs/classes/oakland.classes" --draws "$DRAWS" $flags \
    --title "[$variant] Oakland tile 1: support blocks from the whole tile, their points not scored" --out "$dir/oakland_self"
  # Another tile of the same street as the support (tile 2), tile 1 scored.
  # shellcheck disable=SC2086
  "$CLI" -q site-eval --model "$PRIOR" --scan "$data/oakland3d/oakland_part2_1.xyz_label_conf" \
    --support-scan "$data/oakland3d/oakland_part2_2.xyz_label_conf" --format text --label-column 3 \
    --class-map "$here/../configs/classes/oakland.classes" --draws "$DRAWS" $flags \
    --title "[$variant] Oakland: support tile 2, scored tile 1" --out "$dir/oakland_tiles"
  # mOSD Kinect tabletop scenes (table / object): a scene is ~1.4 x 0.5 m, two 1 m blocks: the support is 2 blocks of
  # another scene, the whole scene is scored.
  # shellcheck disable=SC2086
  "$CLI" -q site-eval --model "$PRIOR" --scan "$data/mosd_learn/learn1.pcd" --support-scan "$data/mosd_learn/learn0.pcd" \
    --mosd-two-class --shots 2 --draws "$DRAWS" $flags --title "[$variant] mOSD learn1, support 2 blocks of learn0" --out "$dir"
  cat "$dir"/*.site_eval.md "$dir"/forest_self/*.site_eval.md "$dir"/oakland_self/*.site_eval.md \
    "$dir"/oakland_tiles/*.site_eval.md >> "$OUT/real_scans.md"
done
echo "tables: $OUT/real_scans.md"
