#!/usr/bin/env python3
"""PointNet's own recipe for preparing S3DIS (indoor3d_util.collect_point_label, as its
collect_indoor3d_data.py runs it), written for the bench: for each room, numpy.loadtxt of every
Annotations/<class>_<i>.txt, a label column from the file's class name, concatenate, shift to the
room's minimum corner, numpy.save as [P, 7] float32. One core. Prints one key=value line.

    prepare_reference.py S3DIS_TREE OUT_DIR
"""
import glob
import os
import sys
import time

import numpy as np

CLASSES = ["ceiling", "floor", "wall", "beam", "column", "window", "door", "table", "chair", "sofa",
           "bookcase", "board", "clutter"]


def collect_point_label(room_dir, out_file):
    parts = []
    for f in sorted(glob.glob(os.path.join(room_dir, "Annotations", "*.txt"))):
        cls = os.path.basename(f).split("_")[0]
        label = CLASSES.index(cls) if cls in CLASSES else CLASSES.index("clutter")
        pts = np.loadtxt(f, ndmin=2)
        parts.append(np.hstack([pts[:, :6], np.full((pts.shape[0], 1), label)]))
    data = np.concatenate(parts, 0)
    data[:, :3] -= data[:, :3].min(axis=0)
    np.save(out_file, data.astype(np.float32))
    return data.shape[0]


def main():
    tree, out = sys.argv[1], sys.argv[2]
    os.makedirs(out, exist_ok=True)
    rooms = sorted(d for d in glob.glob(os.path.join(tree, "Area_*", "*")) if os.path.isdir(os.path.join(d, "Annotations")))
    t = time.perf_counter()
    points = 0
    mb = 0.0
    for r in rooms:
        mb += sum(os.path.getsize(f) for f in glob.glob(os.path.join(r, "Annotations", "*.txt"))) / 1e6
        area = os.path.basename(os.path.dirname(r))
        points += collect_point_label(r, os.path.join(out, f"{area}_{os.path.basename(r)}.npy"))
    s = time.perf_counter() - t
    print(f"reader=collect_indoor3d_data rooms={len(rooms)} points={points} mb={mb:.1f} seconds={s:.3f} mb_per_s={mb / s:.1f}")


if __name__ == "__main__":
    main()
