// HDF5 block files (ours and PointNet's): the bytes go through the HDF5 library, then our checks
// of datasets, shapes, types, attributes and labels.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "pointmaml/data/block_store.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pointmaml;
  const std::string path = fuzz::put_file("in.h5", data, size);
  fuzz::expect_clean([&] { load_blocks(path); });
  return 0;
}
