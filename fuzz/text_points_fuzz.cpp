// Plain-text point lists (.txt/.csv/.pts: header lines, separators, label columns), the same bytes
// as a float32 .bin point file and as per-point label files (.txt, .label, .bin).
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/text_points.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pointmaml;
  const std::string txt = fuzz::put_file("in.txt", data, size);
  TextReadReport report;
  fuzz::expect_clean([&] { read_text_points(txt, {}, &report); });
  TextReadOptions lenient;
  lenient.skip_bad_lines = true;
  lenient.label_column = 3;
  fuzz::expect_clean([&] { read_text_points(txt, lenient, &report); });
  fuzz::expect_clean([&] { read_label_file(txt, -1); });
  const std::string csv = fuzz::put_file("in.csv", data, size);
  fuzz::expect_clean([&] { read_cloud(csv); });
  const std::string bin = fuzz::put_file("in.bin", data, size);
  fuzz::expect_clean([&] { read_bin_points(bin); });
  fuzz::expect_clean([&] { read_label_file(bin, -1); });
  const std::string label = fuzz::put_file("in.label", data, size);
  fuzz::expect_clean([&] { read_label_file(label, -1); });
  return 0;
}
