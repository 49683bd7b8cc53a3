"""Torch tensors of pointmaml's arrays (needs python3-torch): torch.from_numpy, so a tensor shares
the memory of the NumPy view, which shares the C++ object's; nothing is copied.

    import pointmaml, pointmaml.tensors as pt
    for task in pt.tasks(pointmaml.EpisodeSampler(blocks, n_way=2, k_shot=1, tasks=100)):
        logits = model(task["support_x"])  # [S, P, 9] float32; task["support_y"]: [S, P] int64
"""
import numpy as np
import torch

_TASK_ARRAYS = ("support_x", "support_y", "support_ids", "query_x", "query_y", "query_ids")


def to_torch(array, device=None):
    """A tensor of a NumPy array, sharing its memory (moved only when `device` is not the CPU)."""
    if array is None:
        return None
    t = torch.from_numpy(np.asarray(array))
    return t if device is None else t.to(device)


def task(t, device=None):
    """A pointmaml.Task as a dict of tensors (support_x [S,P,9] float32, support_y [S,P] int64, ...)
    plus classes, num_labels and background."""
    d = {name: to_torch(getattr(t, name), device) for name in _TASK_ARRAYS}
    d.update(classes=list(t.classes), num_labels=t.num_labels, background=t.background)
    return d


def tasks(sampler, device=None):
    """Iterates a pointmaml.EpisodeSampler, yielding each task as task(...) does."""
    for t in sampler:
        yield task(t, device)


def cloud(c, device=None):
    """A pointmaml.Cloud's arrays as tensors: xyz [P,3] float32, rgb [P,3] uint8, label [P] int32 (None when absent)."""
    return {"xyz": to_torch(c.xyz, device), "rgb": to_torch(c.rgb, device), "label": to_torch(c.label, device)}


def blocks(b, device=None):
    """A pointmaml.BlockSet's data [B,P,9] float32 and label [B,P] uint8 as tensors."""
    return {"data": to_torch(b.data, device), "label": to_torch(b.label, device)}
