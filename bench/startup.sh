#!/usr/bin/env bash
# Start-up of the torch-free `pointmaml` (data commands) beside pointmaml-torch (every command, with
# LibTorch loaded): wall time and peak RSS of `--version` and of `info` on a small file, medians of
# 20 runs each in this one script. Usage: bench/startup.sh BUILD_DIR
set -euo pipefail
build=${1:-build}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$build/pointmaml" -q synth --areas 1 --rooms-per-area 1 --out "$tmp/synth" > /dev/null
room=$(find "$tmp/synth" -name '*.txt' -path '*Annotations*' | head -1)
/usr/bin/python3 - "$build" "$room" <<'PY'
import os, statistics, subprocess, sys, time
build, small = sys.argv[1], sys.argv[2]
def measure(cmd):
    walls, rss = [], []
    for _ in range(20):
        t = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        _, status, usage = os.wait4(p.pid, 0)
        walls.append(time.perf_counter() - t)
        rss.append(usage.ru_maxrss / 1024)
        assert status == 0, (cmd, status)
    return statistics.median(walls) * 1000, statistics.median(rss)
for args in (["--version"], ["info", small]):
    light = measure([f"{build}/pointmaml"] + args)
    heavy = measure([f"{build}/pointmaml-torch"] + args)
    print(f"start-up `{' '.join(a if a != small else 'SMALL.txt' for a in args)}`: pointmaml {light[0]:.1f} ms, "
          f"{light[1]:.1f} MB vs pointmaml-torch {heavy[0]:.1f} ms, {heavy[1]:.1f} MB = {heavy[0] / light[0]:.1f}x faster")
PY
