#!/usr/bin/env bash
# Each real labelled set of ../shared/data as a set (issue 17's table): for every pair of scans of a
# set (support from one, the other scored), the default path of `segment --support` (the prior,
# its recipe, suggested blocks, the ensemble, label shift, descriptor head, levelling) against the
# issue's baseline (scratch, plain adaptation on random blocks: one network, no label shift, no
# head; the file's frame, --up z), DRAWS support draws each (seeds 0..DRAWS-1, paired by seed); then the mean over the pairs
# ± 95% t interval over the pairs, and whether each set reaches ≥ 50 mIoU and ≥ +8 over the baseline.
#   bench/real_sets.sh BUILD_DIR PRIOR OUT_DIR [DRAWS] [SETS]
# SETS (default all): forest oakland-own oakland-cross mosd. Writes OUT_DIR/{default,baseline}/SET/…
# (site-eval's tables and JSON) and OUT_DIR/real_sets.{md,json}.
# A piece's share: REAL_SETS_FLAGS adds site-eval flags to the default path (e.g. "--label-shift
# off"), REAL_SETS_PATHS runs only some paths (e.g. "default": the baseline of another OUT_DIR
# stands, since the flags do not touch it: REAL_SETS_BASELINE=THAT_OUT_DIR for the table).
set -euo pipefail
BUILD=${1:?usage: bench/real_sets.sh BUILD_DIR PRIOR OUT_DIR [DRAWS] [SETS]}
PRIOR=${2:?prior checkpoint}
OUT=${3:?output folder}
DRAWS=${4:-5}
SETS=${5:-"forest oakland-own oakland-cross mosd"}
CLI="$BUILD/pointmaml"
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=bench/lib.sh
. "$here/lib.sh"
data=$(shared_data real_sets.sh) || exit 2
mkdir -p "$OUT"
oak() { echo "$data/oakland3d/oakland_part2_$1.xyz_label_conf"; }
oakflags=(--format text --label-column 3 --class-map "$here/../configs/classes/oakland.classes")
for set in $SETS; do
  case "$set" in forest | oakland-own | oakland-cross | mosd) ;; *)
    echo "real_sets.sh: unknown set $set (forest, oakland-own, oakland-cross, mosd)" >&2
    exit 2
    ;;
  esac
done
for path in ${REAL_SETS_PATHS:-default baseline}; do
  case "$path" in default | baseline) ;; *)
    echo "real_sets.sh: unknown path $path in REAL_SETS_PATHS (default, baseline)" >&2
    exit 2
    ;;
  esac
done
case " $SETS " in *" forest "*)
  "$CLI" -q prepare --s3dis "$data/forest_tls" --out "$OUT/forest_rooms" \
    --class-map "$here/../configs/classes/forest.classes" > /dev/null
  ;;
esac
read -r -a extra <<< "${REAL_SETS_FLAGS:-}"
for path in ${REAL_SETS_PATHS:-default baseline}; do
  flags=()
  # REAL_SETS_FLAGS may set --balance or --self-train itself (CLI11 takes each once).
  [ "$path" = default ] && flags+=("${extra[@]}")
  case " ${flags[*]} " in *" --balance "*) ;; *) flags+=(--balance off) ;; esac
  case " ${flags[*]} " in *" --self-train "*) ;; *) flags+=(--self-train 0) ;; esac
  # The baseline keeps the file's frame (--up z): levelled, mOSD's random blocks scored lower (60.3
  # against 79.8 mIoU, 2026-12-24), so the file's frame is the stronger baseline.
  [ "$path" = baseline ] && flags+=(--head-weight 0 --label-shift off --ensemble 1 --up z)
  for set in $SETS; do
    dir="$OUT/$path/$set"
    mkdir -p "$dir"
    echo "real_sets.sh: $path, $set ($DRAWS draws per pair)" >&2
    case "$set" in
      forest) # each plot from the other, and each plot from its own blocks (their points not scored)
        f="$OUT/forest_rooms"
        "$CLI" -q site-eval --model "$PRIOR" --scan "$f/Area_2_linchang_2.npy" --support-scan "$f/Area_1_Park_1.npy" \
          --draws "$DRAWS" "${flags[@]}" --out "$dir/park_to_linchang" > /dev/null
        "$CLI" -q site-eval --model "$PRIOR" --scan "$f/Area_1_Park_1.npy" --support-scan "$f/Area_2_linchang_2.npy" \
          --draws "$DRAWS" "${flags[@]}" --out "$dir/linchang_to_park" > /dev/null
        for plot in Area_1_Park_1 Area_2_linchang_2; do
          "$CLI" -q site-eval --model "$PRIOR" --scan "$f/$plot.npy" --square 0 --draws "$DRAWS" "${flags[@]}" \
            --out "$dir/own_$plot" > /dev/null
        done
        ;;
      oakland-own) # each tile with 5 blocks of its own, their points not scored
        for t in 1 2 3 4 5; do
          "$CLI" -q site-eval --model "$PRIOR" --scan "$(oak $t)" --square 0 "${oakflags[@]}" --draws "$DRAWS" \
            "${flags[@]}" --out "$dir/tile$t" > /dev/null
        done
        ;;
      oakland-cross) # support from another tile of the same street
        for pair in 2:1 1:2 2:3 3:4 4:5 5:1; do
          "$CLI" -q site-eval --model "$PRIOR" --scan "$(oak "${pair#*:}")" --support-scan "$(oak "${pair%:*}")" \
            "${oakflags[@]}" --draws "$DRAWS" "${flags[@]}" --out "$dir/tile${pair%:*}_to_${pair#*:}" > /dev/null
        done
        ;;
      mosd) # scene i+1 from scene i (9 → 0); a scene of two 1 m blocks gives 2 shots, else 1
        for i in 0 1 2 3 4 5 6 7 8 9; do
          j=$(((i + 1) % 10))
          k=1
          [ $i -le 1 ] && k=2
          "$CLI" -q site-eval --model "$PRIOR" --scan "$data/mosd_learn/learn$j.pcd" \
            --support-scan "$data/mosd_learn/learn$i.pcd" --mosd-two-class --shots $k --draws "$DRAWS" "${flags[@]}" \
            --out "$dir/learn${i}_to_$j" > /dev/null
        done
        ;;
    esac
  done
done
python3 "$here/real_sets_table.py" --baseline "${REAL_SETS_BASELINE:-$OUT}" "$OUT" $SETS
