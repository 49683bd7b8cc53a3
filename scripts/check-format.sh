#!/usr/bin/env bash
# The tree is formatted as .clang-format says (run by `make test`): lists every C++ file that is
# not, with the command that fixes it. Exit 77 (ctest: skipped) where clang-format is missing.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
command -v clang-format > /dev/null || { echo "check-format: clang-format not installed (scripts/install-deps.sh --test)"; exit 77; }
cd "$root"
mapfile -t files < <(find src tests bench fuzz python -type f \( -name '*.cpp' -o -name '*.h' \) 2> /dev/null | sort)
bad=()
for f in "${files[@]}"; do
  clang-format --dry-run --Werror "$f" > /dev/null 2>&1 || bad+=("$f")
done
if [ ${#bad[@]} -gt 0 ]; then
  echo "check-format: ${#bad[@]} of ${#files[@]} files are not formatted as .clang-format says:"
  printf '  %s\n' "${bad[@]}"
  echo "fix: clang-format -i ${bad[*]}"
  exit 1
fi
echo "check-format: ${#files[@]} files formatted"
