#!/usr/bin/env bash
# make bench: pointmaml's figures beside the plain-Python references of ../shared/bench, measured
# in the same run on the same machine, printed as ratios. Usage: bench/run.sh BUILD_DIR
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
ref=$(cd "$here/../../shared/bench" 2>/dev/null && pwd || true)
pm="$build/pointmaml"
py=/usr/bin/python3
[ -x "$pm" ] || { echo "bench: expected the pointmaml binary at $pm (run make build)" >&2; exit 2; }
[ -n "$ref" ] || { echo "bench: expected ../shared/bench beside the repository" >&2; exit 2; }

. "$(dirname "$0")/lib.sh"

echo "== machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(date -u +%Y-%m-%d)"
limit=$($py "$ref/matmul_limit.py" | show | val gflops)

limit_line() { awk -v g="$1" -v l="$limit" 'BEGIN { printf "%.0f%%", 100 * g / l }'; }

for points in 4096 2048; do
  for order in 2 1; do
    args="--points $points --tasks 2 --blocks 2 --classes 3 --width 1.0 --order $order --inner-steps 1 --steps 3"
    r=$($py "$ref/maml_reference.py" $args | show)
    rms=$(echo "$r" | val ms_per_step)
    variants="fp32 bf16"
    [ "$order" = 2 ] && variants="fp32 bf16 fp32-torch-gemm fp32-torch-kernels fp32-in-turn"
    for v in $variants; do
      case $v in
        fp32-torch-gemm) flags="--precision fp32 --gemm torch" ;;
        fp32-torch-kernels) flags="--precision fp32 --kernels torch" ;;
        fp32-in-turn) flags="--precision fp32 --tasks-run in-turn" ;;
        *) flags="--precision $v" ;;
      esac
      p=$("$pm" bench meta-step $args $flags | show)
      pms=$(echo "$p" | val ms_per_step)
      echo "meta-step points=$points order=$order $v: pointmaml ${pms} ms vs reference ${rms} ms = $(ratio "$rms" "$pms")x faster;" \
           "$(limit_line "$(echo "$p" | val gflops)") of the matmul limit;" \
           "peak RSS $(echo "$p" | val peak_rss_mb) MB vs $(echo "$r" | val peak_rss_mb) MB"
    done
  done
done

# COSeg's block size (up to 20,480 points per block): a 2-way 1-shot meta-step (2 tasks) and the
# adaptation of one test episode (10 SGD steps on its 2 support blocks, ~ a first-order step with
# 10 inner steps), with what they would take on a GPU at 25 TFLOP/s (half an H100's fp32 peak).
for args in "--tasks 2 --blocks 2 --classes 3 --order 2 --inner-steps 1" "--tasks 1 --blocks 2 --classes 3 --order 1 --inner-steps 10"; do
  p=$("$pm" bench meta-step --points 20480 $args --steps 2 | show)
  echo "20480-point blocks ($args): $(echo "$p" | val ms_per_step) ms, $(echo "$p" | val gflop_per_step) GFLOP," \
       "peak RSS $(echo "$p" | val peak_rss_mb) MB; at 25 TFLOP/s: $(awk -v g="$(echo "$p" | val gflop_per_step)" 'BEGIN { printf "%.0f", g / 25 }') ms"
done

r=$($py "$ref/inference_reference.py" --points-total 1000000 | show)
rps=$(echo "$r" | val points_per_s)
for v in bf16 fp32 fp32-torch-gemm; do
  case $v in
    fp32-torch-gemm) flags="--precision fp32 --gemm torch" ;;
    *) flags="--precision $v" ;;
  esac
  p=$("$pm" bench infer --points-total 1000000 $flags | show)
  echo "inference 1M points $v: pointmaml $(echo "$p" | val points_per_s) points/s ($(echo "$p" | val seconds) s) vs reference $rps points/s =" \
       "$(ratio "$(echo "$p" | val points_per_s)" "$rps")x (every point labelled: $(echo "$p" | sed -n 's/.*labelled=\([0-9]*\).*/\1/p'))"
done

p=$("$pm" bench infer --points-total 1000000 --adapt-steps 20 --shots 5 | show)
echo "adapt (20 SGD steps on 5 labelled blocks of 4096 points, full width) + segment 1M points: $(echo "$p" | val adapt_and_segment_seconds) s" \
     "($(echo "$p" | val adapt_seconds) s adapting)"

"$pm" bench synth | tail -1
bash "$here/dist.sh" "$build"
bash "$here/parse.sh" "$build"
bash "$here/survey.sh" "$build"
bash "$here/startup.sh" "$build"
bash "$here/prepare.sh" "$build"
$py "$here/python_bench.py" "$build"
