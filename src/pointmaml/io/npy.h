#pragma once
// NumPy .npy files (format versions 1.0, 2.0, 3.0; C order; little-endian numeric dtypes), and
// point clouds stored in them: PointNet's [P,7] `x y z r g b label` rooms, [P,6] or [P,3].
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pointmaml/io/room.h"

namespace pointmaml {

class BackgroundCommits;

struct NpyArray {
  std::string dtype;           // numpy's descr, normalised: "<f4", "<f8", "|u1", "|i1", "<u2", "<i4", "<i8", "|b1", ...
  std::vector<int64_t> shape;  // empty for a scalar
  std::vector<char> bytes;     // C order, product(shape) * itemsize bytes

  int64_t size() const;  // number of elements
  int itemsize() const;
};

/// Bytes per element of a supported dtype; Error listing the supported ones otherwise.
int npy_itemsize(const std::string& dtype);

/// Reads a .npy file. Error (naming the path and what was expected) for a bad magic or header,
/// Fortran order, big-endian or unsupported dtypes, or data that does not match the header's
/// shape (truncated or lying files).
NpyArray read_npy(const std::string& path);
/// The dtype and shape only (bytes left empty), with the same checks, reading just the header.
NpyArray read_npy_header(const std::string& path);

/// Writes a .npy file atomically (version 1.0 header, or 2.0 when it does not fit).
/// data: product(shape) elements of dtype in C order.
void write_npy(const std::string& path, const std::string& dtype, const std::vector<int64_t>& shape, const void* data);

struct NpyCloudReport {
  int64_t dropped_non_finite = 0;  // rows whose xyz held NaN or Inf
};

/// A point cloud from an [N,3] (xyz), [N,6] (xyz rgb 0..255) or [N,7] (xyz rgb label) float32 or
/// float64 array. Rows with non-finite xyz are dropped with a warning; rgb outside 0..255 or a
/// label that is not a non-negative integer is an Error naming the row. Room name: file stem.
Room read_npy_cloud(const std::string& path, NpyCloudReport* report = nullptr);

/// Writes float32 [P,7] (x y z r g b label), or [P,6] without labels, [P,3] without colour
/// (a labelled room without colour is written [P,7] with rgb 0, and a warning). Atomic; with
/// `commits`, flushed to disk and moved into place by its committer thread.
void write_npy_cloud(const std::string& path, const Room& room, BackgroundCommits* commits = nullptr);

/// Writes a float32 [rows, cols] .npy as write_npy_cloud does (atomic; `commits` as there), its
/// rows made slice by slice: fill(first, count, out) writes rows first..first+count-1 into out
/// ([count, cols], every value), so that no copy of the whole array is held.
void write_npy_rows(const std::string& path, int64_t rows, int cols,
                    const std::function<void(int64_t, int64_t, float*)>& fill, BackgroundCommits* commits = nullptr);

}  // namespace pointmaml
