"""pointmaml: few-shot semantic segmentation of 3D point clouds (PointNet + MAML), from Python.

The C++ library through its module `pointmaml._pointmaml`: clouds of every format, prepare,
blocks, meta-training's episode sampler, metrics, checkpoints, adaptation and whole-scan
segmentation. Arrays are NumPy (views of the C++ memory where the layout allows); with
python3-torch installed, `pointmaml.tensors` gives torch tensors of the same memory.
Errors of the library arrive as `pointmaml.Error` (a RuntimeError and a ValueError) with its message.
"""
from ._pointmaml import *  # noqa: F401,F403
from ._pointmaml import Error, __version__  # noqa: F401

__all__ = [name for name in dir() if not name.startswith("_")]
