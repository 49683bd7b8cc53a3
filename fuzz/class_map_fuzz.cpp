// Class-map files (`classes ...`, `unknown ...`, alias lines) and lookups through the loaded map.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "pointmaml/io/class_map.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pointmaml;
  const std::string path = fuzz::put_file("in.classes", data, size);
  fuzz::expect_clean([&] {
    const ClassMap m = ClassMap::load(path);
    for (const char* name : {"chair", "stairs", "Ground", ""}) {
      fuzz::expect_clean([&] { m.index_of(name); });
    }
  });
  return 0;
}
