// Episode files: the raw bytes (JSON syntax, format, version, checksum), then the same JSON with
// its checksum made right so the fields behind it are reached, and loaded against a tiny block set.
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "fuzz_util.h"
#include "pointmaml/data/episode_file.h"

namespace {

// As episode_file.cpp computes it: fnv1a64 of the compact dump without "checksum".
std::string checksum_of(pointmaml::Json j) {
  j.erase("checksum");
  const std::string s = j.dump();
  uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

const pointmaml::BlockSet& tiny_blocks() {
  static const pointmaml::BlockSet b = [] {
    pointmaml::BlockSet s;
    s.points = 3;
    s.label = {0, 1, 2, 1, 1, 0, 2, 2, 2, 0, 0, 0};
    s.data.assign(s.label.size() * pointmaml::kFeatureDim, 0.5f);
    return s;
  }();
  return b;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pointmaml;
  const std::string path = fuzz::put_file("in.json", data, size);
  fuzz::expect_clean([&] { read_episodes(path); });
  Json j;
  try {
    j = load_json(path);  // as read_episodes reads it (which refuses, e.g., too deep nesting)
  } catch (const std::exception&) {
    return 0;
  }
  if (!j.is_object()) return 0;
  j["checksum"] = checksum_of(j);
  const std::string fixed = j.dump();
  fuzz::put_file("in.json", reinterpret_cast<const uint8_t*>(fixed.data()), fixed.size());
  fuzz::expect_clean([&] { load_episodes(path, tiny_blocks()); });
  // The same episodes claimed for the tiny block set: reaches the block-id range checks.
  const BlocksIdentity id = blocks_identity(tiny_blocks(), "tiny.h5");
  j["blocks"] = {
      {"path", id.path}, {"blocks", id.blocks}, {"points", id.points}, {"label_checksum", id.label_checksum}};
  j["checksum"] = checksum_of(j);
  const std::string claimed = j.dump();
  fuzz::put_file("in.json", reinterpret_cast<const uint8_t*>(claimed.data()), claimed.size());
  fuzz::expect_clean([&] { load_episodes(path, tiny_blocks()); });
  return 0;
}
