#!/usr/bin/env bash
# Distributed meta-training scaling: meta-steps/s at the demo shape (configs/demo-cpu.json:
# width 0.25, 1024 points, 2-way 5-shot, meta-batch 2) for 1 worker and for `launch -n 2`,
# each worker with one thread. Usage: bench/dist.sh BUILD_DIR
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
pm="$(cd "$build" && pwd)/pointmaml"
cfg="$here/../configs/demo-cpu.json"
work=$(mktemp -d /tmp/pointmaml-dist-bench.XXXXXX)
trap 'rm -rf "$work"' EXIT
cd "$work"
"$pm" -q synth --out raw --areas 1 --rooms-per-area 4 --seed 3
"$pm" -q prepare --s3dis raw --out prepared
"$pm" -q blocks --prepared prepared --out-dir blocks --points 1024
steps=${DIST_BENCH_STEPS:-12}
args="meta-train --blocks blocks/Area_1.h5 --config $cfg --epochs 1 --steps-per-epoch $steps --val-episodes 0 --device cpu"
"$pm" -q --threads 1 $args --out one
"$pm" -q launch -n 2 --threads-per-worker 1 -- $args --out two
# Steps per second from worker 0's log, the first step (warm-up) left out.
rate() { awk -F'"seconds":' 'NR > 1 && NF > 1 { split($2, a, /[,}]/); s += a[1]; n++ } END { printf "%.3f", n / s }' "$1/log.jsonl"; }
r1=$(rate one); r2=$(rate two)
echo "distributed meta-train (demo shape, meta-batch 2, 1 thread per worker): 1 worker $r1 steps/s," \
     "2 workers $r2 steps/s = $(awk -v a="$r2" -v b="$r1" 'BEGIN { printf "%.2fx, scaling efficiency %.0f%%", a / b, 50 * a / b }')"
