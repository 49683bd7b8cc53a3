// JSON configuration files: load_json's parse and error message (byte offset to line), and
// merging the result into a preset as `--config` does.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "pointmaml/core/config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pointmaml;
  const std::string path = fuzz::put_file("in.json", data, size);
  fuzz::expect_clean([&] {
    const Json j = load_json(path);
    Json preset = {{"model", {{"points", 4096}, {"dropout", 0.3}}}, {"meta", {{"inner_steps", 1}}}};
    merge_json(preset, j);
    Json again = j;
    merge_json(again, j);
  });
  return 0;
}
