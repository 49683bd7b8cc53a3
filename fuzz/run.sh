#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan, torch-free) and runs each for a bounded time,
# one after the other. Keeps corpora in build-fuzz/corpus/<target>/, writes findings to
# build-fuzz/crashes/<target>/, and prints a summary. Exit status 1 when any input crashes.
#
# usage: fuzz/run.sh [seconds_per_target] [target ...]      (default 60 s; targets: all)
#   env: JOBS (build jobs, default nproc), PM_FUZZ_BUILD (default <root>/build-fuzz),
#        PM_SHARED_DATA (default <root>/../shared/data), PM_FUZZ_RESTARTS (default 5)
# Reproduce a finding:  build-fuzz/fuzz/<target>_fuzz build-fuzz/crashes/<target>/<file>
# (PM_FUZZ_LOG=1 shows the readers' warnings). Findings of earlier runs are replayed first and
# count again while they still fail; sub-folders of crashes/<target>/ (triaged, see
# fuzz/README.md) are not replayed.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${PM_FUZZ_BUILD:-$root/build-fuzz}
shared=${PM_SHARED_DATA:-$root/../shared/data}
jobs=${JOBS:-$(nproc)}
restarts=${PM_FUZZ_RESTARTS:-5}
seconds=${1:-60}
[ $# -gt 0 ] && shift
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
  echo "fuzz/run.sh: expected seconds per target (a positive integer), got '$seconds'" >&2
  exit 2
fi

# Inputs larger than this are not generated: a few times the seeds, small enough to stay fast.
declare -A max_len=(
  [text_parse]=16384 [s3dis_room]=16384 [text_points]=16384 [npy]=8192 [ply]=16384 [pcd]=16384
  [block_store]=65536 [episode_file]=8192 [config]=8192 [class_map]=4096 [las]=16384 [e57]=16384
)
declare -A dict=(
  [text_parse]=text [s3dis_room]=text [text_points]=text [npy]=npy [ply]=ply [pcd]=pcd
  [episode_file]=json [config]=json
)
# HDF5 asks malloc for absurd sizes (16 GiB, 2^62 bytes) while parsing some corrupt headers and
# fails cleanly when it gets NULL, as it does outside ASan; memory really used stays limited by
# -rss_limit_mb.
declare -A extra=(
  [block_store]="-malloc_limit_mb=1048576"
)
declare -A asan_extra=(
  [block_store]=":allocator_may_return_null=1"
)
all_targets=(text_parse s3dis_room npy ply pcd text_points block_store episode_file config class_map las e57)
targets=("${@:-${all_targets[@]}}")
for t in "${targets[@]}"; do
  [ -n "${max_len[$t]:-}" ] || { echo "fuzz/run.sh: unknown target '$t'; expected one of ${all_targets[*]}" >&2; exit 2; }
done

if [ ! -f "$build/build.ninja" ]; then
  CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DPOINTMAML_TORCH=OFF -DPOINTMAML_TESTS=OFF -DPOINTMAML_BENCH=OFF -DPOINTMAML_FUZZ=ON -DPOINTMAML_SANITIZE=ON
fi
cmake --build "$build" -j "$jobs"

# Seeds from the real files and pointmaml's writers; made again when the generator changes.
seeds=$build/seeds
if [ ! -f "$seeds/.done" ] || [ "$root/fuzz/seeds.py" -nt "$seeds/.done" ]; then
  ASAN_OPTIONS=detect_leaks=0 python3 "$root/fuzz/seeds.py" --cli "$build/pointmaml" --shared "$shared" \
    --out "$seeds" --configs "$root/configs"
  touch "$seeds/.done"
fi

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$root/fuzz/lsan.supp:print_suppressions=0}
mkdir -p "$build/logs"
rows=()
failed=0
for t in "${targets[@]}"; do
  bin=$build/fuzz/${t}_fuzz
  corpus=$build/corpus/$t
  crashes=$build/crashes/$t
  log=$build/logs/$t.log
  mkdir -p "$corpus" "$crashes"
  [ -d "$seeds/$t" ] && cp -n "$seeds/$t"/* "$corpus"/ 2>/dev/null || true
  : > "$log"

  # Findings of earlier runs first: each counts again while it still fails.
  still=0
  for f in "$crashes"/*; do
    [ -f "$f" ] || continue
    if ! ASAN_OPTIONS="$ASAN_OPTIONS${asan_extra[$t]:-}" "$bin" -timeout=10 -rss_limit_mb=2048 ${extra[$t]:-} \
      "$f" >> "$log" 2>&1; then
      still=$((still + 1))
    fi
  done

  opts=(-max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len="${max_len[$t]}"
        -print_final_stats=1 -artifact_prefix="$crashes/")
  [ -n "${dict[$t]:-}" ] && opts+=(-dict="$root/fuzz/dicts/${dict[$t]}.dict")
  # shellcheck disable=SC2206
  [ -n "${extra[$t]:-}" ] && opts+=(${extra[$t]})
  before=$(find "$crashes" -maxdepth 1 -type f | wc -l)
  runs=0
  start=$(date +%s)
  # libFuzzer stops at its first finding: go on from the corpus for the time left (bounded).
  for ((attempt = 0; attempt <= restarts; attempt++)); do
    left=$((seconds - ($(date +%s) - start)))
    [ "$left" -ge 1 ] || break
    opts[0]=-max_total_time=$left
    rc=0
    ASAN_OPTIONS="$ASAN_OPTIONS${asan_extra[$t]:-}" "$bin" "${opts[@]}" "$corpus" >> "$log" 2>&1 || rc=$?
    n=$(grep -a 'stat::number_of_executed_units:' "$log" | tail -1 | awk '{print $2}')
    runs=$((runs + ${n:-0}))
    # Mark the stats line as counted, so the next attempt's line is the last one.
    sed -i 's/^stat::number_of_executed_units:/counted::number_of_executed_units:/' "$log"
    [ "$rc" -eq 0 ] && break
  done
  elapsed=$(($(date +%s) - start))
  new=$(($(find "$crashes" -maxdepth 1 -type f | wc -l) - before))
  found=$((still + new))
  [ "$found" -gt 0 ] && failed=1
  rows+=("$(printf '%-13s %12s %8s %8s %8s' "$t" "$runs" "$elapsed" "$(ls "$corpus" | wc -l)" "$found")")
  echo "fuzz: $t: $runs runs in ${elapsed} s, $found crashing inputs (log: $log)"
done

# Scratch folders of targets that died on a finding (the others remove theirs at exit).
for d in /dev/shm/pm_fuzz_* "${TMPDIR:-/tmp}"/pm_fuzz_*; do
  [ -d "$d" ] || continue
  pid=${d##*_}
  [[ "$pid" =~ ^[0-9]+$ ]] && ! kill -0 "$pid" 2>/dev/null && rm -rf "$d"
done

echo
printf '%-13s %12s %8s %8s %8s\n' target runs seconds corpus crashes
for r in "${rows[@]}"; do echo "$r"; done
if [ "$failed" -ne 0 ]; then
  echo "fuzz: crashing inputs in $build/crashes/<target>/ (replay: $build/fuzz/<target>_fuzz <file>)"
  exit 1
fi
