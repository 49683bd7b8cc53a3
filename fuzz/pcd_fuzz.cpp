// PCD files (DATA ascii, binary, binary_compressed): header, fields, LZF body, mOSD labels.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/pcd.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pointmaml;
  const std::string path = fuzz::put_file("in.pcd", data, size);
  PcdReadReport report;
  fuzz::expect_clean([&] { read_pcd(path, {}, &report); });
  PcdReadOptions mosd;
  mosd.mosd_two_class = true;
  mosd.drop_non_finite = false;
  fuzz::expect_clean([&] { read_pcd(path, mosd, &report); });
  fuzz::expect_clean([&] { describe_cloud(path); });
  return 0;
}
