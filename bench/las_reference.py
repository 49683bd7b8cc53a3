#!/usr/bin/env python3
"""Reference LAS reader for `make bench`: what laspy does, in numpy. The header is parsed with
struct, the point records are viewed as a numpy structured dtype (np.fromfile), and the same Room
as pointmaml's is built: xyz = raw * scale + offset in float64, minus the minimum corner, as
float32; rgb >> 8 as uint8; classification & 31. Prints one key=value line.

usage: bench/las_reference.py FILE.las [--repeat 3]
"""
import argparse
import struct
import sys
import time

import numpy as np


def read_las(path):
    with open(path, "rb") as f:
        head = f.read(375)
    if head[:4] != b"LASF":
        sys.exit(f"{path}: not a LAS file")
    offset_to_points, = struct.unpack_from("<I", head, 96)
    fmt, rec = struct.unpack_from("<BH", head, 104)
    count, = struct.unpack_from("<I", head, 107)
    scale = np.array(struct.unpack_from("<3d", head, 131))
    offset = np.array(struct.unpack_from("<3d", head, 155))
    if fmt != 3:
        sys.exit(f"{path}: this reference reads point format 3 only, got {fmt}")
    dtype = np.dtype([("X", "<i4"), ("Y", "<i4"), ("Z", "<i4"), ("intensity", "<u2"), ("bits", "u1"),
                      ("classification", "u1"), ("angle", "i1"), ("user", "u1"), ("psid", "<u2"),
                      ("gps", "<f8"), ("red", "<u2"), ("green", "<u2"), ("blue", "<u2"),
                      ("extra", "V%d" % (rec - 34))] if rec > 34 else
                     [("X", "<i4"), ("Y", "<i4"), ("Z", "<i4"), ("intensity", "<u2"), ("bits", "u1"),
                      ("classification", "u1"), ("angle", "i1"), ("user", "u1"), ("psid", "<u2"),
                      ("gps", "<f8"), ("red", "<u2"), ("green", "<u2"), ("blue", "<u2")])
    pts = np.fromfile(path, dtype=dtype, count=count, offset=offset_to_points)
    xyz = np.stack([pts["X"], pts["Y"], pts["Z"]], axis=1) * scale + offset
    xyz = (xyz - xyz.min(axis=0)).astype(np.float32)
    rgb = (np.stack([pts["red"], pts["green"], pts["blue"]], axis=1) >> 8).astype(np.uint8)
    label = (pts["classification"] & 31).astype(np.int32)
    return xyz, rgb, label


def main():
    p = argparse.ArgumentParser()
    p.add_argument("file")
    p.add_argument("--repeat", type=int, default=3)
    a = p.parse_args()
    import os
    mb = os.path.getsize(a.file) / 1e6
    best = 1e30
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        xyz, _, _ = read_las(a.file)
        best = min(best, time.perf_counter() - t0)
    print(f"reference reader=numpy.fromfile mb={mb:.1f} mb_per_s={mb / best:.1f} points={len(xyz)} seconds={best:.4f}")


if __name__ == "__main__":
    main()
