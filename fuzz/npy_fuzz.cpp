// .npy files: header parsing (magic, version, dict), the data size check, and the point-cloud
// view of the array through read_cloud (as `convert` and `info` read it).
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pointmaml;
  const std::string path = fuzz::put_file("in.npy", data, size);
  fuzz::expect_clean([&] { read_npy_header(path); });
  fuzz::expect_clean([&] { read_npy(path); });
  fuzz::expect_clean([&] { read_cloud(path); });
  return 0;
}
