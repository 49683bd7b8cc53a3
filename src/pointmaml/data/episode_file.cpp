#include "pointmaml/data/episode_file.h"

#include <cstdio>
#include <limits>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"

namespace pointmaml {
namespace {

constexpr const char* kFormat = "pointmaml-episodes";
constexpr int kVersion = 1;

uint64_t fnv1a(const void* data, size_t size, uint64_t h = 1469598103934665603ULL) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 1099511628211ULL;
  }
  return h;
}

std::string hex(uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::string content_checksum(const Json& j) {
  Json body = j;
  body.erase("checksum");
  const std::string s = body.dump();
  return hex(fnv1a(s.data(), s.size()));
}

// A JSON integer in [lo, hi]. nlohmann's get<int> casts whatever number it finds: 4E10 or 1.5
// would become a wrong id silently (undefined behaviour for 4E10; found by fuzzing).
int64_t integer(const Json& v, int64_t lo, int64_t hi, const std::string& what) {
  const bool in_range = v.is_number_unsigned()
                            ? v.get<uint64_t>() <= static_cast<uint64_t>(hi)
                            : v.is_number_integer() && v.get<int64_t>() >= lo && v.get<int64_t>() <= hi;
  PM_CHECK(in_range, what, ": expected an integer in [", lo, ", ", hi, "], got ",
           v.is_number() ? v.dump() : std::string(v.type_name()));
  return v.is_number_unsigned() ? static_cast<int64_t>(v.get<uint64_t>()) : v.get<int64_t>();
}

template <typename T>
std::vector<T> integers(const Json& v, int64_t lo, int64_t hi, const std::string& what) {
  PM_CHECK(v.is_array(), what, ": expected a list of integers, got ", v.type_name());
  std::vector<T> out;
  out.reserve(v.size());
  for (size_t i = 0; i < v.size(); ++i) out.push_back(static_cast<T>(integer(v[i], lo, hi, cat(what, "[", i, "]"))));
  return out;
}

}  // namespace

BlocksIdentity blocks_identity(const BlockSet& blocks, const std::string& path) {
  BlocksIdentity id;
  id.path = path;
  id.blocks = blocks.size();
  id.points = blocks.points;
  const int32_t p = blocks.points;
  id.label_checksum = hex(fnv1a(blocks.label.data(), blocks.label.size(), fnv1a(&p, sizeof p)));
  return id;
}

std::vector<EpisodeSpec> specs_of(const std::vector<Task>& tasks) {
  std::vector<EpisodeSpec> out;
  out.reserve(tasks.size());
  for (const Task& t : tasks) out.push_back({t.classes, t.support.block_ids, t.query.block_ids, {}});
  return out;
}

void save_episodes(const std::string& path, const EpisodeSet& set) {
  Json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["blocks"] = {{"path", set.blocks.path},
                 {"blocks", set.blocks.blocks},
                 {"points", set.blocks.points},
                 {"label_checksum", set.blocks.label_checksum}};
  j["meta"] = set.meta.is_null() ? Json::object() : set.meta;
  Json episodes = Json::array();
  for (const EpisodeSpec& e : set.episodes) {
    episodes.push_back({{"classes", e.classes}, {"support", e.support}, {"query", e.query}});
  }
  j["episodes"] = std::move(episodes);
  j["checksum"] = content_checksum(j);
  write_file_atomic(path, j.dump() + "\n");
}

EpisodeSet read_episodes(const std::string& path) {
  const Json j = load_json(path);
  PM_CHECK(j.is_object() && j.contains("format") && j["format"] == kFormat, path,
           ": expected an episode file (format \"", kFormat, "\"), got something else");
  EpisodeSet set;
  constexpr int64_t kMaxInt = std::numeric_limits<int>::max();
  constexpr int64_t kMaxId = std::numeric_limits<int64_t>::max();
  try {
    const int64_t version = integer(j.at("version"), 0, kMaxInt, cat(path, ": version"));
    PM_CHECK(version >= 1 && version <= kVersion, path, ": expected episode file version 1..", kVersion, ", got ",
             version, "; written by a newer pointmaml?");
    const std::string stored = j.at("checksum").get<std::string>();
    const std::string actual = content_checksum(j);
    PM_CHECK(stored == actual, path, ": expected checksum ", stored, ", got ", actual,
             "; the file was edited or corrupted; make the episodes again");
    const Json& b = j.at("blocks");
    set.blocks.path = b.at("path").get<std::string>();
    set.blocks.blocks = integer(b.at("blocks"), 0, kMaxId, cat(path, ": blocks.blocks"));
    set.blocks.points = static_cast<int>(integer(b.at("points"), 0, kMaxInt, cat(path, ": blocks.points")));
    set.blocks.label_checksum = b.at("label_checksum").get<std::string>();
    set.meta = j.at("meta");
    const Json& episodes = j.at("episodes");
    PM_CHECK(episodes.is_array(), path, ": expected \"episodes\" to be a list");
    set.episodes.reserve(episodes.size());
    for (size_t i = 0; i < episodes.size(); ++i) {
      const Json& e = episodes[i];
      EpisodeSpec spec;
      const std::string where = cat(path, ": episode ", i, ": ");
      spec.classes = integers<int>(e.at("classes"), 0, kMaxInt, where + "classes");
      spec.support = integers<int64_t>(e.at("support"), 0, kMaxId, where + "support");
      spec.query = integers<int64_t>(e.at("query"), 0, kMaxId, where + "query");
      PM_CHECK(!spec.classes.empty() && !spec.support.empty(), path, ": episode ", i,
               ": expected classes and support blocks, got none");
      set.episodes.push_back(std::move(spec));
    }
  } catch (const Json::exception& e) {
    fail(cat(path, ": expected an episode file with blocks, meta, episodes and checksum; ", e.what()));
  }
  return set;
}

EpisodeSet load_episodes(const std::string& path, const BlockSet& blocks) {
  EpisodeSet set = read_episodes(path);
  const BlocksIdentity have = blocks_identity(blocks, "");
  PM_CHECK(set.blocks.blocks == have.blocks && set.blocks.points == have.points &&
               set.blocks.label_checksum == have.label_checksum,
           path, ": the episodes were made from ", set.blocks.blocks, " blocks of ", set.blocks.points,
           " points (labels ", set.blocks.label_checksum, ", file ", set.blocks.path, "), but the given blocks are ",
           have.blocks, " blocks of ", have.points, " points (labels ", have.label_checksum,
           "); pass the same block files in the same order, or make the episodes again");
  for (size_t i = 0; i < set.episodes.size(); ++i) {
    for (const auto* ids : {&set.episodes[i].support, &set.episodes[i].query}) {
      for (int64_t b : *ids) {
        PM_CHECK(b >= 0 && b < have.blocks, path, ": episode ", i, ": expected block ids in [0, ", have.blocks,
                 "), got ", b);
      }
    }
  }
  return set;
}

}  // namespace pointmaml
