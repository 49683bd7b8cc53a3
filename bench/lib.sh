# Helpers the bench scripts share (sourced).
# val KEY: the number after KEY= in stdin's first matching line.
val() { sed -n "s/.*$1=\([0-9.]*\).*/\1/p" | head -1; }
# ratio A B: A / B to two decimals, "?" when B is 0.
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { if (b > 0) printf "%.2f", a / b; else print "?" }'; }
# show: copy stdin to stdout and, line by line, to the inherited stderr. (`tee /dev/stderr` re-opens
# stderr's file: under `make bench > bench.log 2>&1` it writes at its own offset over the log.)
show() { while IFS= read -r line; do printf '%s\n' "$line" >&2; printf '%s\n' "$line"; done; }
# shared_data SCRIPT: the absolute path of ../shared/data beside the repository, or a line naming
# what is missing on stderr and status 2 (use as: data=$(shared_data NAME) || exit 2).
shared_data() {
  local d
  d=$(cd "$(dirname "${BASH_SOURCE[0]}")/../../shared/data" 2> /dev/null && pwd) || {
    echo "$1: needs ../shared/data (not on this machine)" >&2
    return 2
  }
  echo "$d"
}
