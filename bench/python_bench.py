"""make bench: `import pointmaml` against plain Python and against the CLI, in one run.
  1. tasks/s of pointmaml.EpisodeSampler vs bench/python_sampler.py (h5py + NumPy) on one h5;
  2. segment of one scan from Python (pointmaml.segment) vs `pointmaml segment` (the CLI).
Usage: python3 bench/python_bench.py BUILD_DIR. Prints key=value lines and ratios."""
import atexit
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

build = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "build")
here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(build, "python"))
sys.path.insert(0, here)
sys.dont_write_bytecode = True  # no __pycache__ in the source tree
import numpy as np  # noqa: E402

import pointmaml  # noqa: E402
from python_sampler import PlainSampler  # noqa: E402

cli = os.path.join(build, "pointmaml")
work = tempfile.mkdtemp(prefix="pm_pybench_")
atexit.register(shutil.rmtree, work, True)


def run(*args):
    subprocess.run([cli, "-q", *args], cwd=work, check=True, stdout=subprocess.DEVNULL)


def median_of(fn, repeats):
    fn()  # warm-up
    return statistics.median(timeit(fn) for _ in range(repeats))


def timeit(fn):
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


# Data: one synthetic area in blocks of 2048 points (the paper's cross-class P), and a denser room.
run("synth", "--out", "raw", "--areas", "1", "--rooms-per-area", "4", "--density", "150", "--seed", "2")
run("prepare", "--s3dis", "raw", "--out", "prepared")
run("blocks", "--prepared", "prepared", "--out-dir", "blocks", "--points", "2048")
h5 = os.path.join(work, "blocks", "Area_1.h5")

n_tasks = 200
for n_way, k_shot in ((2, 1), (2, 5)):
    blocks = pointmaml.load_blocks(h5)
    ours = pointmaml.EpisodeSampler(blocks, n_way=n_way, k_shot=k_shot, seed=0, tasks=n_tasks)
    plain = PlainSampler(h5, n_way=n_way, k_shot=k_shot)
    def our_tasks():
        for t in ours:
            t.support_x  # each task dropped when the next comes, as in a training loop

    t_ours = median_of(our_tasks, 5)

    def plain_tasks():
        rng = np.random.default_rng(0)
        for _ in range(n_tasks):
            plain.sample(rng)

    t_plain = median_of(plain_tasks, 5)
    print(f"python sampler {n_way}-way {k_shot}-shot, {len(blocks)} blocks of 2048 points: pointmaml "
          f"{n_tasks / t_ours:.0f} tasks/s vs plain Python (h5py + NumPy) {n_tasks / t_plain:.0f} tasks/s = "
          f"{t_plain / t_ours:.2f}x faster")

# A checkpoint of the demo's block geometry (1024 points, quarter width), trained for 2 steps: the
# comparison is of the two paths around the same segmenter, not of the weights.
run("blocks", "--prepared", "prepared", "--out-dir", "blocks1k", "--points", "1024")
with open(os.path.join(here, "..", "configs", "tiny-test.json")) as f:
    preset = json.load(f)
preset["blocks"]["points"] = 1024
preset["arch"]["width"] = 0.25
with open(os.path.join(work, "preset.json"), "w") as f:
    json.dump(preset, f)
run("meta-train", "--blocks", "blocks1k/Area_1.h5", "--out", "run", "--config", "preset.json")
ckpt = os.path.join(work, "run", "best.ckpt")
# The scan: one dense synthetic office (a few hundred thousand points).
run("synth", "--out", "scan_raw", "--areas", "1", "--rooms-per-area", "1", "--density", "1000", "--seed", "3")
run("prepare", "--s3dis", "scan_raw", "--out", "scan")
room = os.path.join(work, "scan", sorted(f for f in os.listdir(os.path.join(work, "scan")) if f.endswith(".npy"))[0])
points = len(pointmaml.read_cloud(room))


def cli_segment():
    subprocess.run([cli, "-q", "segment", "--model", ckpt, "--input", room, "--out", "seg", "--no-render"],
                   cwd=work, check=True, stdout=subprocess.DEVNULL)


model = pointmaml.load_checkpoint(ckpt)
t_cli = median_of(cli_segment, 3)
t_py = median_of(lambda: pointmaml.segment(room, model), 3)
t_load = median_of(lambda: pointmaml.load_checkpoint(ckpt), 3)
inner = pointmaml.segment(room, model).seconds
with open(os.path.join(work, "seg", os.path.basename(room)[:-4] + ".summary.json")) as f:
    cli_inner = json.load(f)["seconds"]
print(f"python segment {points} points: pointmaml.segment {t_py:.2f} s (+ {t_load:.3f} s load_checkpoint once; "
      f"segmenter {inner:.2f} s) vs CLI `pointmaml segment` {t_cli:.2f} s (segmenter {cli_inner:.2f} s; the rest: "
      f"LibTorch start, writing ply/npy/txt) = {t_cli / t_py:.2f}x faster from Python")
