#!/usr/bin/python3
"""Meta-train your own PyTorch model on pointmaml's few-shot tasks (first-order MAML), then adapt
it to a held-out task and score it with pointmaml's metrics. Needs python3-torch and the built
module (PYTHONPATH=build/python). Without --blocks it makes a tiny synthetic area with the CLI.

    PYTHONPATH=build/python python3 examples/meta_train_torch.py
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import torch
import torch.nn.functional as F

import pointmaml
import pointmaml.tensors as pt

HERE = os.path.dirname(os.path.abspath(__file__))


def tiny_blocks(cli, points):
    """One synthetic area, prepared and cut into blocks: the CLI makes the raw rooms, Python the rest."""
    d = tempfile.mkdtemp(prefix="pm_example_")
    subprocess.run([cli, "-q", "synth", "--out", f"{d}/raw", "--areas", "1", "--rooms-per-area", "3",
                    "--density", "60", "--seed", "1"], check=True, stdout=subprocess.DEVNULL)
    pointmaml.prepare(f"{d}/raw", f"{d}/prepared")
    rooms = sorted(f for f in os.listdir(f"{d}/prepared") if f.endswith(".npy"))
    parts = [pointmaml.make_blocks(pointmaml.read_cloud(f"{d}/prepared/{r}"), points=points) for r in rooms]
    for i, b in enumerate(parts):
        pointmaml.save_blocks(f"{d}/room{i}.h5", b)
    return pointmaml.load_blocks([f"{d}/room{i}.h5" for i in range(len(parts))])


def init_params(width, classes, seed):
    """A small PointNet: shared per-point MLP 9→w→2w, max-pool, per-point head on [h; g]."""
    g = torch.Generator().manual_seed(seed)

    def layer(i, o):
        return [(torch.randn(i, o, generator=g) * (2.0 / i) ** 0.5).requires_grad_(),
                torch.zeros(o, requires_grad=True)]

    return layer(9, width) + layer(width, 2 * width) + layer(3 * width, width) + layer(width, classes)


def forward(p, x):
    """x: [B, P, 9] float32 → logits [B, P, C]."""
    h1 = F.relu(x @ p[0] + p[1])
    h2 = F.relu(h1 @ p[2] + p[3])
    glob = h2.amax(dim=1, keepdim=True).expand(-1, x.shape[1], -1)
    h3 = F.relu(torch.cat([h1, glob], -1) @ p[4] + p[5])
    return h3 @ p[6] + p[7]


def loss_of(p, x, y):
    return F.cross_entropy(forward(p, x).flatten(0, 1), y.flatten())


def adapt(p, task, inner_lr, inner_steps):
    """φ' = θ − β∇L_support, first order (the inner gradients are not differentiated)."""
    fast = list(p)
    for _ in range(inner_steps):
        grads = torch.autograd.grad(loss_of(fast, task["support_x"], task["support_y"]), fast)
        fast = [w - inner_lr * gr.detach() for w, gr in zip(fast, grads)]
    return fast


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--blocks", nargs="*", help="pointmaml block files (.h5); default: a tiny synthetic area")
    ap.add_argument("--cli", default=os.path.join(HERE, "..", "build", "pointmaml"), help="the pointmaml program")
    ap.add_argument("--points", type=int, default=128, help="points per block (synthetic area only)")
    ap.add_argument("--steps", type=int, default=200, help="meta-steps")
    ap.add_argument("--meta-batch", type=int, default=4)
    ap.add_argument("--n-way", type=int, default=2)
    ap.add_argument("--k-shot", type=int, default=1)
    ap.add_argument("--width", type=int, default=32)
    ap.add_argument("--inner-lr", type=float, default=0.1)
    ap.add_argument("--inner-steps", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    torch.set_num_threads(max(1, os.cpu_count() or 1))

    blocks = pointmaml.load_blocks(a.blocks) if a.blocks else tiny_blocks(a.cli, a.points)
    print(f"{len(blocks)} blocks of {blocks.points} points")
    train = pointmaml.EpisodeSampler(blocks, n_way=a.n_way, k_shot=a.k_shot, seed=a.seed,
                                     tasks=a.steps * a.meta_batch)
    params = init_params(a.width, a.n_way + 1, a.seed)
    opt = torch.optim.Adam(params, lr=1e-3)
    start = time.perf_counter()
    tasks = pt.tasks(train)
    for step in range(a.steps):
        opt.zero_grad()
        query_loss = 0.0
        for _ in range(a.meta_batch):
            task = next(tasks)
            loss = loss_of(adapt(params, task, a.inner_lr, a.inner_steps), task["query_x"], task["query_y"])
            (loss / a.meta_batch).backward()
            query_loss += loss.item() / a.meta_batch
        opt.step()
        if step % 10 == 0 or step == a.steps - 1:
            print(f"meta-step {step + 1}/{a.steps}: query loss {query_loss:.3f}")
    print(f"meta-training: {a.steps} steps in {time.perf_counter() - start:.1f} s")

    # A task the meta-training never drew (another seed): adapt on its support, score its query.
    test = pointmaml.EpisodeSampler(blocks, n_way=a.n_way, k_shot=a.k_shot, seed=a.seed + 1000, tasks=5)
    for name, p0 in (("meta-trained", params), ("random init", init_params(a.width, a.n_way + 1, a.seed + 1))):
        cm = pointmaml.ConfusionMatrix(a.n_way + 1)
        for t in test:
            task = pt.task(t)
            fast = adapt(p0, task, a.inner_lr, a.inner_steps)  # needs gradients: outside no_grad
            with torch.no_grad():
                pred = forward(fast, task["query_x"]).argmax(-1)
            cm.add(pred.numpy(), t.query_y)
        print(f"{name}: query mIoU {100 * cm.miou():.1f}% (oAcc {100 * cm.oacc():.1f}%) over 5 held-out tasks")
    return 0


if __name__ == "__main__":
    sys.exit(main())
