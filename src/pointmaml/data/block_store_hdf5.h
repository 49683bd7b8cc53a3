#pragma once
// The HDF5 side of data/block_store.h, in the formats module (core/formats_module.h): what the
// program calls through pointmaml_block_store_hdf5()'s table once the module is loaded. Errors
// come back as messages (empty: none), not as exceptions across the module's boundary.
#include <cstdint>
#include <string>

#include "pointmaml/data/block_set.h"
#include "pointmaml/data/block_store.h"

namespace pointmaml {

struct BlockStoreHdf5 {
  /// The sizes of the types that cross (core/formats_module.h formats_module_table).
  static constexpr uint64_t kLayout =
      sizeof(BlockSet) * 1000003ULL + sizeof(BlockStoreOptions) * 1009ULL + sizeof(std::string);
  int abi;          // kFormatsModuleAbi of the module's build
  uint64_t layout;  // kLayout of the module's build
  /// Writes `blocks` to the file `tmp` (`path`: its final name, for messages).
  std::string (*write)(const std::string& tmp, const std::string& path, const BlockSet& blocks,
                       const BlockStoreOptions& options);
  /// Reads the block file `path` into `out`.
  std::string (*read)(const std::string& path, BlockSet& out);
};

}  // namespace pointmaml

extern "C" const pointmaml::BlockStoreHdf5* pointmaml_block_store_hdf5();
