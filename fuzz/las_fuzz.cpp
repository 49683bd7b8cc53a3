// LAS files (1.0-1.4, point formats 0-10): header, VLRs, EVLRs, extra bytes, every record, the Room,
// `info`'s summary and the labelled copy that `segment` writes.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/las.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pointmaml;
  const std::string path = fuzz::put_file("in.las", data, size);
  LasReadOptions all;
  all.all_fields = true;
  all.keep_vlr_data = true;
  fuzz::expect_clean([&] { read_las(path, all); });
  fuzz::expect_clean([&] { describe_cloud(path); });
  fuzz::expect_clean([&] {
    const LasHeader h = read_las_header(path);
    write_las_labels(path, fuzz::put_file("out.las", nullptr, 0), std::vector<int32_t>(h.point_count, 1));
  });
  return 0;
}
