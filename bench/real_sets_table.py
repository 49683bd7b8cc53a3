#!/usr/bin/env python3
"""The set-level table of bench/real_sets.sh: OUT/{default,baseline}/SET/PAIR/*.site_eval.json →
OUT/real_sets.md and OUT/real_sets.json (standard library only); --baseline BASE reads the baseline
from BASE/baseline/SET/… (a run of the default path alone with other flags).

For each pair: the default path's row (prior, suggested blocks) and the baseline's (scratch, random
blocks), paired by draw (seed); per set, the mean over the pairs ± 95% t interval over the pairs."""
import glob
import json
import math
import os
import statistics
import sys

T95 = {1: 12.71, 2: 4.30, 3: 3.18, 4: 2.78, 5: 2.57, 6: 2.45, 7: 2.36, 8: 2.31, 9: 2.26, 10: 2.23}
NAMES = {
    "forest": "forest TLS: each plot from the other, and from its own 5 blocks",
    "oakland-own": "Oakland, each tile with 5 blocks of its own (tiles 1-5)",
    "oakland-cross": "Oakland, support from another tile (2>1, 1>2, 2>3, 3>4, 4>5, 5>1)",
    "mosd": "mOSD, scene learn(i+1) from scene learn(i), i = 0..9",
}


def row(path, model, pick):
    for r in json.load(open(path))["rows"]:
        if r["model"] == model and r["pick"] == pick:
            return [100 * v for v in r["miou"]]
    raise SystemExit(f"real_sets_table.py: {path}: no row {model}/{pick}")


def interval(xs):
    return T95.get(len(xs) - 1, 1.96) * statistics.stdev(xs) / math.sqrt(len(xs)) if len(xs) > 1 else float("nan")


def main(out, sets, base):
    table, lines = {}, [
        "| set | pairs | default path | baseline (scratch, random, plain) | default - baseline | >= 50 | >= +8 |",
        "|---|---|---|---|---|---|---|",
    ]
    for s in sets:
        pairs = []
        for a in sorted(glob.glob(os.path.join(out, "default", s, "*", "*.site_eval.json"))):
            b = os.path.join(base, "baseline", os.path.relpath(a, os.path.join(out, "default")))
            if not os.path.exists(b):
                continue
            x, y = row(a, "prior", "suggest"), row(b, "scratch", "random")
            n = min(len(x), len(y))
            levelled = json.load(open(a)).get("levelled", False)
            pairs.append({"pair": os.path.basename(os.path.dirname(a)), "default": statistics.mean(x[:n]),
                          "baseline": statistics.mean(y[:n]), "gain": statistics.mean(x[i] - y[i] for i in range(n)),
                          "draws": n, "levelled": levelled})
        if not pairs:
            continue
        d, b, g = ([p[k] for p in pairs] for k in ("default", "baseline", "gain"))
        table[s] = {"pairs": pairs, "default": statistics.mean(d), "default_ci95": interval(d),
                    "baseline": statistics.mean(b), "gain": statistics.mean(g), "gain_ci95": interval(g)}
        t = table[s]
        each = ", ".join(f"{p['pair']} {p['default']:.1f}" for p in pairs)  # named: the folders' order
        lines.append(f"| {NAMES.get(s, s)} | {len(pairs)} | {t['default']:.1f} ± {t['default_ci95']:.1f} ({each}) | "
                     f"{t['baseline']:.1f} | {t['gain']:+.1f} ± {t['gain_ci95']:.1f} | "
                     f"{'yes' if t['default'] >= 50 else 'no'} | {'yes' if t['gain'] >= 8 else 'no'} |")
    md = "\n".join(lines) + "\n"
    tmp = os.path.join(out, "real_sets.md.tmp")
    open(tmp, "w").write(md)
    os.replace(tmp, os.path.join(out, "real_sets.md"))
    tmp = os.path.join(out, "real_sets.json.tmp")
    json.dump(table, open(tmp, "w"), indent=1)
    os.replace(tmp, os.path.join(out, "real_sets.json"))
    sys.stdout.write(md)


if __name__ == "__main__":
    args = sys.argv[1:]
    base = None
    if args[:1] == ["--baseline"] and len(args) > 1:
        base, args = args[1], args[2:]
    if len(args) < 2:
        raise SystemExit("usage: real_sets_table.py [--baseline BASE_OUT_DIR] OUT_DIR SET...")
    main(args[0], args[1:], base or args[0])
