#include "pointmaml/data/block_store.h"

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/formats_module.h"
#include "pointmaml/data/block_store_hdf5.h"

namespace pointmaml {
namespace {

// The HDF5 code, in the formats module (loaded on first use).
const BlockStoreHdf5& hdf5() { return PM_FORMATS_TABLE(BlockStoreHdf5, pointmaml_block_store_hdf5); }

}  // namespace

void check_block_set(const BlockSet& b, const std::string& where) {
  PM_CHECK(b.points >= 1 || b.label.empty(), where, ": expected points per block >= 1, got ", b.points);
  const size_t n = static_cast<size_t>(b.size());
  const size_t p = static_cast<size_t>(b.points);
  PM_CHECK(b.points == 0 || b.label.size() % p == 0, where, ": expected label of size B·", p, ", got ", b.label.size());
  PM_CHECK(b.data.size() == n * p * kFeatureDim, where, ": expected data of ", n * p * kFeatureDim, " values ([", n,
           ",", p, ",9]), got ", b.data.size());
  PM_CHECK(b.room.empty() || b.room.size() == n, where, ": expected room of ", n, " values, got ", b.room.size());
  PM_CHECK(b.point_index.empty() || b.point_index.size() == n * p, where, ": expected point_index of ", n * p,
           " values, got ", b.point_index.size());
  PM_CHECK(b.with_replacement.empty() || b.with_replacement.size() == n, where, ": expected with_replacement of ", n,
           " values, got ", b.with_replacement.size());
  for (size_t i = 0; i < b.room.size(); ++i) {
    PM_CHECK(b.room[i] >= -1 && b.room[i] < static_cast<int32_t>(b.room_names.size()), where, ": block ", i,
             ": expected a room index in [-1, ", b.room_names.size(), "), got ", b.room[i]);
  }
}

void save_blocks(const std::string& path, const BlockSet& blocks, const BlockStoreOptions& options) {
  check_block_set(blocks, path);
  PM_CHECK(options.gzip_level >= 0 && options.gzip_level <= 9, path, ": expected gzip level 0..9, got ",
           options.gzip_level);
  const BlockStoreHdf5& h5 = hdf5();
  write_path_atomic(path, [&](const std::string& tmp) {
    const std::string error = h5.write(tmp, path, blocks, options);
    if (!error.empty()) fail(error);
  });
}

BlockSet load_blocks(const std::string& path) {
  BlockSet out;
  const std::string error = hdf5().read(path, out);
  if (!error.empty()) fail(error);
  return out;
}

BlockSet load_blocks_many(const std::vector<std::string>& paths) {
  PM_CHECK(!paths.empty(), "load_blocks_many: expected at least one block file");
  BlockSet all;
  for (const auto& path : paths) {
    BlockSet one = load_blocks(path);
    try {
      append_blocks(all, one);
    } catch (const Error& e) {
      fail(cat(path, ": ", e.what()));
    }
  }
  return all;
}

}  // namespace pointmaml
