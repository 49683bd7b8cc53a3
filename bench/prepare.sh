#!/usr/bin/env bash
# `prepare` end to end on one core (read every annotation file, repair, write one room .npy each),
# process start included, against PointNet's own recipe (bench/prepare_reference.py:
# numpy.loadtxt per annotation file, concatenate, numpy.save), on the same synthetic S3DIS tree
# in the same run. Usage: bench/prepare.sh BUILD_DIR
set -euo pipefail
BUILD=${1:?usage: bench/prepare.sh BUILD_DIR}
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$BUILD/pointmaml" -q synth --out "$tmp/raw" --areas 4 > /dev/null
mb=$(du -sm --apparent-size "$tmp/raw" | cut -f1)
ref=$(/usr/bin/python3 "$here/prepare_reference.py" "$tmp/raw" "$tmp/ref")
t0=$(date +%s.%N)
"$BUILD/pointmaml" -q --threads 1 prepare --s3dis "$tmp/raw" --out "$tmp/ours" > /dev/null
t1=$(date +%s.%N)
ours=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f", b - a }')
refs=$(echo "$ref" | sed -E 's/.*seconds=([0-9.]+).*/\1/')
echo "$ref"
echo "prepare one core, ${mb} MB tree ($(ls "$tmp/ours"/*.npy | wc -l) rooms): pointmaml ${ours} s (process start included) vs" \
     "collect_indoor3d_data ${refs} s = $(awk -v a="$refs" -v b="$ours" 'BEGIN { printf "%.1f", a / b }')x faster"
