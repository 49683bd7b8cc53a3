// The S3DIS numeric text parser, from a buffer (exact size, so ASan sees any read past the end)
// and from a file (the padded-buffer path), under the option sets its callers use.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "pointmaml/io/text_parse.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pointmaml;
  const char* text = reinterpret_cast<const char*>(data);
  TextParseOptions s3dis;  // x y z r g b with rgb in 0..255, as read_s3dis_room asks
  s3dis.ranges = {{3, 0, 255}, {4, 0, 255}, {5, 0, 255}};
  s3dis.log_warnings = false;
  TextParseOptions any;  // column count from the first valid line, extra columns kept
  any.columns = 0;
  any.allow_extra_columns = true;
  any.max_bad_fraction = 1.0;
  any.max_warnings = 2;
  any.log_warnings = false;
  TextParseReport report;
  fuzz::expect_clean([&] { parse_numeric_text(text, size, "in.txt", s3dis, &report); });
  fuzz::expect_clean([&] { parse_numeric_text(text, size, "in.txt", any, &report); });
  const std::string path = fuzz::put_file("in.txt", data, size);
  fuzz::expect_clean([&] { parse_numeric_file(path, s3dis, &report); });
  return 0;
}
