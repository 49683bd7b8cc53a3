// E57 files: header, page CRCs, the XML section, every scan's binary section, poses, the Room and
// `info`'s summary. Each input runs twice: as is (the CRC check), and with every page's CRC-32C
// recomputed, so that mutations reach the XML and binary parsers behind the checksums.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "fuzz_util.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/e57.h"

namespace {

void read_all(const std::string& path) {
  using namespace pointmaml;
  fuzz::expect_clean([&] {
    const E57Reader r(path);
    for (size_t k = 0; k < r.info().scans.size(); ++k) r.read_scan(k);
  });
  fuzz::expect_clean([&] { describe_cloud(path); });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pointmaml;
  read_all(fuzz::put_file("in.e57", data, size));
  constexpr size_t kPage = 1024;
  std::vector<uint8_t> fixed(data, data + size);
  for (size_t p = 0; p + kPage <= size; p += kPage) {
    const uint32_t c = crc32c(fixed.data() + p, kPage - 4);
    for (int k = 0; k < 4; ++k) fixed[p + kPage - 4 + static_cast<size_t>(k)] = static_cast<uint8_t>(c >> (24 - 8 * k));
  }
  read_all(fuzz::put_file("fixed.e57", fixed.data(), fixed.size()));
  return 0;
}
