#pragma once
// BlockSets in HDF5, in PointNet's layout (readable by its train.py and by h5py) plus our extras:
//   data              float32 [B,P,9]   features (data/blocks.h)
//   label             uint8   [B,P]     class index
//   room              int32   [B]       index into room_names, -1 unknown       (optional)
//   room_names        strings [R]                                              (optional)
//   point_index       int64   [B,P]     row of the point in its room file      (optional)
//   with_replacement  uint8   [B]                                              (optional)
//   attributes on /: format "pointmaml-blocks", version, features ("pointnet"|"normalized"|"xyzrgb"|"geometry"),
//                    block_size, stride, voxel (metres), padding ("repeat"|"ignored"; label 254 = pad).
// Datasets are chunked by whole blocks with a Fletcher-32 checksum (corruption fails to read);
// all but `data` are gzipped (float features barely shrink). Written in HDF5 1.10's format, whose
// metadata (chunk indexes included) is checksummed too: reading needs HDF5 >= 1.10.
// PointNet's own ply_data_all_*.h5 (data + label only, label of any integer type) read as is.
// HDF5 here is the serial build: call these from one thread at a time.
#include <string>
#include <vector>

#include "pointmaml/data/block_set.h"

namespace pointmaml {

constexpr int kBlockStoreVersion = 1;

struct BlockStoreOptions {
  int gzip_level = 1;  // labels, rooms, point indices (0: none); features are never compressed
};

/// Error when the arrays of `blocks` disagree in size (names the field, expected and found).
void check_block_set(const BlockSet& blocks, const std::string& where);

/// Writes atomically (the previous file survives any failure).
void save_blocks(const std::string& path, const BlockSet& blocks, const BlockStoreOptions& options = {});
/// Error naming the file and what was expected for a missing dataset, wrong shape or type,
/// a label outside 0..255, a non-HDF5, truncated or corrupted (checksum) file.
BlockSet load_blocks(const std::string& path);
/// The files' blocks appended in order (same P and features).
BlockSet load_blocks_many(const std::vector<std::string>& paths);

}  // namespace pointmaml
