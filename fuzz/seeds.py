#!/usr/bin/env python3
"""Seed corpora for the fuzz targets: small pieces (< 64 KB) of the real files in ../shared/data,
files written by pointmaml's own writers (synth, prepare, blocks, episodes make, convert), and a
few hand-made ones for forms no writer produces (big-endian PLY, binary_compressed PCD, the known
defects of the S3DIS release).

usage: fuzz/seeds.py --cli build-fuzz/pointmaml --shared ../shared/data --out build-fuzz/seeds
Writes <out>/<target>/<name> for every target; standard library only.
"""
import argparse
import ast
import os
import shutil
import struct
import subprocess
import sys
import tempfile

MAX_SEED = 64 * 1024


def run(cli, *args):
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=0")
    subprocess.run([cli, *args], check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


class Seeds:
    def __init__(self, out):
        self.out = out
        self.count = {}

    def add(self, target, name, data):
        if isinstance(data, str):
            data = data.encode()
        if len(data) > MAX_SEED:
            data = data[:MAX_SEED]  # a truncated file is a seed too
        d = os.path.join(self.out, target)
        os.makedirs(d, exist_ok=True)
        with open(os.path.join(d, name), "wb") as f:
            f.write(data)
        self.count[target] = self.count.get(target, 0) + 1

    def add_file(self, target, name, path):
        with open(path, "rb") as f:
            self.add(target, name, f.read())


def read(path):
    with open(path, "rb") as f:
        return f.read()


# --- npy -----------------------------------------------------------------------------------

def npy_bytes(descr, shape, data, version=1):
    header = repr({"descr": descr, "fortran_order": False, "shape": tuple(shape)})
    pre = 10 if version == 1 else 12
    header += " " * ((64 - (pre + len(header) + 1) % 64) % 64) + "\n"
    size = struct.pack("<H" if version == 1 else "<I", len(header))
    return b"\x93NUMPY" + bytes([version, 0]) + size + header.encode() + data


def npy_parse(blob):
    version = blob[6]
    if version == 1:
        (hlen,) = struct.unpack_from("<H", blob, 8)
        start = 10
    else:
        (hlen,) = struct.unpack_from("<I", blob, 8)
        start = 12
    header = ast.literal_eval(blob[start:start + hlen].decode("latin1"))
    return header, blob[start + hlen:]


def npy_cut(blob, rows):
    header, data = npy_parse(blob)
    shape = list(header["shape"])
    itemsize = int(header["descr"][2:])
    row_bytes = itemsize
    for d in shape[1:]:
        row_bytes *= d
    rows = min(rows, shape[0])
    shape[0] = rows
    return npy_bytes(header["descr"], shape, data[:rows * row_bytes]), header, data[:rows * row_bytes]


# --- PCD binary_compressed ---------------------------------------------------------------------

def lzf_decompress(src, out_len):
    out = bytearray()
    i = 0
    while i < len(src) and len(out) < out_len:
        ctrl = src[i]
        i += 1
        if ctrl < 32:
            out += src[i:i + ctrl + 1]
            i += ctrl + 1
        else:
            length = ctrl >> 5
            if length == 7:
                length += src[i]
                i += 1
            ref = len(out) - ((ctrl & 0x1F) << 8) - 1 - src[i]
            i += 1
            for _ in range(length + 2):
                out.append(out[ref])
                ref += 1
    return bytes(out)


def lzf_literals(data):
    """A valid LZF stream of literal runs only (no compression, but any decoder must take it)."""
    out = bytearray()
    for i in range(0, len(data), 32):
        chunk = data[i:i + 32]
        out.append(len(chunk) - 1)
        out += chunk
    return bytes(out)


def pcd_split(blob):
    end = blob.index(b"\nDATA ")
    end = blob.index(b"\n", end + 1) + 1
    lines = blob[:end].decode().splitlines()
    header = {}
    for ln in lines:
        if ln and not ln.startswith("#"):
            key, _, rest = ln.partition(" ")
            header[key] = rest.split()
    return lines, header, blob[end:]


def pcd_cut_compressed(blob, width, height=1, row0=0, col0=0):
    """A width x height window (from row0, col0) of a binary_compressed PCD, re-encoded."""
    lines, header, body = pcd_split(blob)
    comp, raw = struct.unpack_from("<II", body, 0)
    fields = lzf_decompress(body[8:8 + comp], raw)
    sizes = [int(s) * int(c) for s, c in zip(header["SIZE"], header["COUNT"])]
    full_width = int(header["WIDTH"][0])
    total = full_width * int(header["HEIGHT"][0])
    keep = width * height
    cut = bytearray()
    offset = 0
    for s in sizes:
        for r in range(height):
            start = offset + ((row0 + r) * full_width + col0) * s
            cut += fields[start:start + width * s]
        offset += total * s
    packed = lzf_literals(bytes(cut))
    out = []
    for ln in lines:
        key = ln.split(" ")[0]
        if key == "WIDTH":
            ln = f"WIDTH {width}"
        elif key == "HEIGHT":
            ln = f"HEIGHT {height}"
        elif key == "POINTS":
            ln = f"POINTS {keep}"
        out.append(ln)
    return ("\n".join(out) + "\n").encode() + struct.pack("<II", len(packed), len(cut)) + packed


# --- hand-made PLY --------------------------------------------------------------------------

def ply_big_endian(points):
    head = ("ply\nformat binary_big_endian 1.0\ncomment hand-made seed\n"
            f"element vertex {len(points)}\nproperty double x\nproperty double y\nproperty double z\n"
            "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty ushort label\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n")
    body = b"".join(struct.pack(">dddBBBH", *p) for p in points)
    body += struct.pack(">Biii", 3, 0, 1, 2)
    return head.encode() + body


def ply_float_colour_ascii(points):
    head = ("ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
            "property float z\nproperty float diffuse_red\nproperty float diffuse_green\n"
            "property float diffuse_blue\nproperty int class\nend_header\n" % len(points))
    body = "".join(f"{x} {y} {z} {r / 255:.4f} {g / 255:.4f} {b / 255:.4f} {c}\n" for x, y, z, r, g, b, c in points)
    return head + body


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cli", required=True, help="the pointmaml executable")
    ap.add_argument("--shared", required=True, help="the shared data folder (../shared/data)")
    ap.add_argument("--out", required=True, help="seeds folder: <out>/<target>/")
    ap.add_argument("--configs", default=None, help="the project's configs/ folder")
    a = ap.parse_args()
    shutil.rmtree(a.out, ignore_errors=True)
    seeds = Seeds(a.out)
    tmp = tempfile.mkdtemp(prefix="pm_fuzz_seeds_")
    try:
        build(a, seeds, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("seeds: " + ", ".join(f"{t} {n}" for t, n in sorted(seeds.count.items())))


def build(a, seeds, tmp):
    cli, shared = a.cli, a.shared
    raw, prep = os.path.join(tmp, "raw"), os.path.join(tmp, "prep")
    run(cli, "synth", "--out", raw, "--areas", "1", "--rooms-per-area", "3", "--density", "25", "--seed", "1")
    run(cli, "prepare", "--s3dis", raw, "--out", prep, "--threads", "1")

    # S3DIS annotation text: pieces of the synthetic release and of the real S3DIS subset.
    ann = os.path.join(raw, "Area_1", "office_1", "Annotations")
    for name in sorted(os.listdir(ann))[:6]:
        text = read(os.path.join(ann, name))
        piece = b"".join(text.splitlines(keepends=True)[:80])
        for target in ("text_parse", "s3dis_room"):
            seeds.add(target, name, piece)
    real = read(os.path.join(shared, "mmdet3d_fixtures", "s3dis_Area_1_office_2_xyzrgb_sem_ins.txt"))
    six = b"".join(b" ".join(ln.split()[:6]) + b"\n" for ln in real.splitlines())
    lines = six.splitlines(keepends=True)
    defects = {
        "real_s3dis_6col.txt": six,
        "real_s3dis_8col.txt": real,
        "crlf_tabs.txt": six.replace(b" ", b"\t").replace(b"\n", b"\r\n"),
        "nul_in_rgb.txt": b"".join(lines[:5]) + b"1.000 2.000 0.000 185\x00187 30\n" + b"".join(lines[5:10]),
        "ctrl_in_y.txt": b"".join(lines[:5]) + b"1.000 2.\x01500 0.000 1 2 3\n" + b"".join(lines[5:10]),
        "six_decimals.txt": b"1.123456 -2.654321 0.000001 255 0 17\n3.5e-1 1E2 -0 0 0 0\n",
        "no_final_newline.txt": b"1 2 3 4 5 6\n7 8 9 10 11 12",
        "bad_lines.txt": b"1 2 3 4 5 6\nnan inf -inf 1 2 3\n1 2 3 4 5\n1 2 3 4 5 6 7\n1 2 3 300 5 6\n",
    }
    for name, data in defects.items():
        for target in ("text_parse", "s3dis_room", "text_points"):
            seeds.add(target, name, data)

    # npy: a prepared room cut to 150 rows, and other dtypes and shapes by hand.
    rooms = sorted(f for f in os.listdir(prep) if f.endswith(".npy"))
    room_npy, header, data = npy_cut(read(os.path.join(prep, rooms[0])), 150)
    seeds.add("npy", "room_f4_p7.npy", room_npy)
    small = os.path.join(tmp, "small.npy")
    with open(small, "wb") as f:
        f.write(room_npy)
    rows = [struct.unpack_from("<7f", data, 28 * i) for i in range(len(data) // 28)]
    xyz = b"".join(struct.pack("<3d", *r[:3]) for r in rows[:40])
    seeds.add("npy", "xyz_f8_p3.npy", npy_bytes("<f8", [40, 3], xyz))
    seeds.add("npy", "xyzrgb_f4_v2.npy", npy_bytes("<f4", [20, 6], b"".join(struct.pack("<6f", *r[:6]) for r in rows[:20]), 2))
    seeds.add("npy", "labels_i8.npy", npy_bytes("<i8", [30], b"".join(struct.pack("<q", int(r[6])) for r in rows[:30])))
    seeds.add("npy", "scalar_u1.npy", npy_bytes("|u1", [], b"\x07"))
    seeds.add("npy", "empty_f4.npy", npy_bytes("<f4", [0, 7], b""))

    # The same small cloud through every writer, then the formats no writer makes.
    for ext, extra in (("ply", []), ("ascii.ply", ["--ascii"]), ("pcd", []), ("ascii.pcd", ["--ascii"]),
                       ("txt", []), ("csv", []), ("pts", []), ("xyz", []), ("bin", [])):
        out = os.path.join(tmp, "small." + ext)
        run(cli, "convert", small, out, *extra)
        target = {"ply": "ply", "pcd": "pcd"}.get(ext.split(".")[-1], "text_points")
        seeds.add(target, "written_" + ext.replace(".", "_") + "." + ext.split(".")[-1], read(out))
    pts = [(r[0], r[1], r[2], int(r[3]), int(r[4]), int(r[5]), int(r[6])) for r in rows[:30]]
    seeds.add("ply", "big_endian_double_face.ply", ply_big_endian(pts))
    seeds.add("ply", "float_colour_class.ply", ply_float_colour_ascii(pts))
    mosd = os.path.join(shared, "mosd_tabletop", "test43.pcd")
    seeds.add("pcd", "mosd_test43_cut.pcd", pcd_cut_compressed(read(mosd), 300))
    mug = os.path.join(shared, "unlabeled_real", "table_scene_mug_stereo_textured.pcd")
    seeds.add("pcd", "mug_organised_cut.pcd", pcd_cut_compressed(read(mug), 16, 8, 240, 320))
    scan = os.path.join(shared, "unlabeled_real", "room_scan1.pcd")
    seeds.add("pcd", "room_scan_cut.pcd", pcd_cut_compressed(read(scan), 400))
    seeds.add("pcd", "v06_ascii_rgba.pcd", "FIELDS x y z rgba label\nSIZE 4 4 4 4 4\nTYPE F F F U I\n"
              "COUNT 1 1 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n"
              "0 0 0 4278190335 1\n1 nan 2 16711935 2\n0.5 0.25 1e3 255 3\n")

    # Text points and label files from the real fixtures.
    mm = os.path.join(shared, "mmdet3d_fixtures")
    seeds.add_file("text_points", "scannet_8col.txt", os.path.join(mm, "scannet_scene0000_00_xyzrgb_sem_ins.txt"))
    seeds.add_file("text_points", "s3dis_points.bin", os.path.join(mm, "s3dis", "points", "Area_1_office_2.bin"))
    seeds.add_file("text_points", "s3dis_mask.bin", os.path.join(mm, "s3dis", "semantic_mask", "Area_1_office_2.bin"))
    seeds.add_file("text_points", "kitti.label",
                   os.path.join(mm, "semantickitti", "sequences", "00", "labels", "000000.label"))
    seeds.add("text_points", "header_comment.csv", "# scan\nx,y,z,red,green,blue,class\n1,2,3,4,5,6,7\n0.5,0.5,0.5,255,0,0,2\n")

    # HDF5 block files from `blocks`, and an episode file from `episodes make`.
    for feats in ("pointnet", "normalized"):
        h5 = os.path.join(tmp, f"blocks_{feats}.h5")
        run(cli, "blocks", "--rooms", os.path.join(prep, rooms[0]), "--out", h5, "--points", "8",
            "--min-points", "4", "--stride", "1", "--min-class-points", "1", "--features", feats)
        seeds.add("block_store", f"blocks_{feats}.h5", read(h5))
    h5 = os.path.join(tmp, "all.h5")
    run(cli, "blocks", "--rooms", prep, "--out", h5, "--points", "16", "--min-points", "4", "--stride", "1",
        "--min-class-points", "1", "--min-fraction", "0.01")
    episodes = os.path.join(tmp, "episodes.json")
    run(cli, "episodes", "make", "--blocks", h5, "--min-class-points", "1", "--min-fraction", "0.01",
        "--per-combination", "1", "--out", episodes)
    seeds.add_file("episode_file", "episodes.json", episodes)
    seeds.add_file("config", "manifest.json", os.path.join(prep, "manifest.json"))
    seeds.add_file("config", "episodes.json", episodes)
    if a.configs:
        for name in sorted(os.listdir(a.configs)):
            if name.endswith(".json"):
                seeds.add_file("config", name, os.path.join(a.configs, name))

    # LAS: the same small cloud as LAS, and the real samples under 16 KB (headers of every
    # version, extra bytes, an EVLR, a zero-length VLR); E57: the real samples under 16 KB.
    out = os.path.join(tmp, "small.las")
    run(cli, "convert", small, out)
    seeds.add("las", "written.las", read(out))
    survey = os.path.join(shared, "survey_formats")
    for sub, target in (("las", "las"), ("e57", "e57"), ("laz", "las")):
        folder = os.path.join(survey, sub)
        for name in sorted(os.listdir(folder)) if os.path.isdir(folder) else []:
            if os.path.getsize(os.path.join(folder, name)) <= 16384:
                seeds.add_file(target, name, os.path.join(folder, name))

    seeds.add("class_map", "aliases.classes", "# S3DIS plus aliases\nstairs clutter\nshelf 10\nunknown clutter\n")
    seeds.add("class_map", "custom.classes", "classes ground tree building car\nunknown error\nroad ground\n"
              "vegetation 1 # comment\n")


if __name__ == "__main__":
    sys.exit(main())
