#!/usr/bin/env bash
# S3DIS text parsing, measured side by side in one run: pointmaml's parser (io/text_parse)
# against numpy.loadtxt and pandas.read_csv (shared/bench/parse_reference.py), one core each,
# on the same 200 MB `x y z r g b` file. Prints each reader's line, then the ratios.
#   bench/parse.sh BUILD_DIR        (PM_PARSE_FILE overrides the file, PM_PARSE_MB its size)
set -euo pipefail
BUILD=${1:?usage: bench/parse.sh BUILD_DIR}
CLI="$BUILD/pointmaml"
REF="$(dirname "$0")/../../shared/bench/parse_reference.py"
FILE=${PM_PARSE_FILE:-/tmp/pointmaml_parse_200mb.txt}
MB=${PM_PARSE_MB:-200}
[ -x "$CLI" ] || { echo "parse.sh: $CLI not found; build first" >&2; exit 1; }
[ -f "$REF" ] || { echo "parse.sh: $REF not found" >&2; exit 1; }
if [ ! -f "$FILE" ]; then
  "$CLI" --quiet bench parse "$FILE" --make-mb "$MB" --repeat 1 > /dev/null
fi

ref=$(/usr/bin/python3 "$REF" "$FILE")
ours=$("$CLI" --quiet bench parse "$FILE" --repeat 3)
echo "$ref"
echo "$ours"

# field KEY from the line of READER
field() { echo "$1" | grep " reader=$2 " | head -1 | sed -E "s/.* $3=([0-9.]+).*/\1/"; }
line_ours=" $(echo "$ours" | grep 'reader=text_parse ')"
numpy=$(field " $ref" numpy.loadtxt mb_per_s || true)
pandas=$(field " $ref" pandas.read_csv mb_per_s || true)
parse=$(field "$line_ours" text_parse mb_per_s)
file=$(field "$line_ours" text_parse file_mb_per_s)
cpu=$(field "$line_ours" text_parse cpu_mb_per_s)
ratio() { if [ -n "$2" ]; then awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", a / b }'; else echo "n/a"; fi; }
echo "ratio parse/numpy=$(ratio "$parse" "$numpy") parse/pandas=$(ratio "$parse" "$pandas")" \
     "file/numpy=$(ratio "$file" "$numpy") file/pandas=$(ratio "$file" "$pandas")" \
     "parse_cpu_mb_per_s=$cpu (parse: text in memory; file: read + parse; wall clock, one core each;" \
     "cpu: our parse per CPU-second, for a busy machine)"
# The narrower vector paths of the same parser, as CPUs without AVX-512 (or AVX2) take them.
for simd in avx2 sse2; do
  "$CLI" --quiet bench parse "$FILE" --repeat 3 --simd "$simd" 2> /dev/null | grep 'reader=text_parse ' || true
done
