#!/usr/bin/env bash
# Survey formats, one core: pointmaml's LAS reader against a numpy structured-dtype reader (what
# laspy does; bench/las_reference.py) on the same 100 MB LAS file in one run, and the E57 reader on
# the real samples of ../shared/data/survey_formats (bit-packed ScaledInteger and double fields),
# each beside a memcpy of the same bytes (the memory-bandwidth limit). Targets: LAS >= 1 GB/s,
# E57 >= 200 MB/s.   bench/survey.sh BUILD_DIR     (PM_LAS_FILE overrides the LAS file)
set -euo pipefail
BUILD=${1:?usage: bench/survey.sh BUILD_DIR}
CLI="$BUILD/pointmaml"
here=$(cd "$(dirname "$0")" && pwd)
FILE=${PM_LAS_FILE:-/tmp/pointmaml_survey_100mb.las}
[ -f "$FILE" ] || "$CLI" --quiet bench read "$FILE" --make-las-mb 100 --min-seconds 0 > /dev/null
ref=$(/usr/bin/python3 "$here/las_reference.py" "$FILE")
ours=$("$CLI" --quiet bench read "$FILE")
echo "$ref"
echo "$ours"
val() { sed -n "s/.* $1=\([0-9.]*\).*/\1/p" | head -1; }
echo "las 100 MB: pointmaml $(echo " $ours" | val mb_per_s) MB/s vs numpy $(echo " $ref" | val mb_per_s) MB/s =" \
     "$(awk -v a="$(echo " $ours" | val mb_per_s)" -v b="$(echo " $ref" | val mb_per_s)" 'BEGIN { printf "%.1f", a / b }')x;" \
     "memcpy $(echo " $ours" | val memcpy_mb_per_s) MB/s (target 1000 MB/s)"
e57=$(cd "$here/../../shared/data/survey_formats/e57" 2>/dev/null && pwd || true)
if [ -n "$e57" ]; then
  "$CLI" --quiet bench read "$e57/pumpAVisualReferenceImage.e57" "$e57/bunnyDouble.e57" "$e57/ColouredCubeFloat.e57" |
    while read -r line; do
      echo "$line"
      echo "e57 $(echo " $line" | sed -n 's/.* file=\([^ ]*\).*/\1/p'): $(echo " $line" | val mb_per_s) MB/s (target 200 MB/s)"
    done
else
  echo "e57: skipped (needs ../shared/data/survey_formats/e57)"
fi
