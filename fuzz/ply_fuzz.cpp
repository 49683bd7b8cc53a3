// PLY files (ascii, binary little and big endian): header, properties, body, and `info`'s summary.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/ply.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pointmaml;
  const std::string path = fuzz::put_file("in.ply", data, size);
  PlyReadReport report;
  fuzz::expect_clean([&] { read_ply(path, &report); });
  fuzz::expect_clean([&] { describe_cloud(path); });
  return 0;
}
