#include "pointmaml/io/class_list.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/config.h"
#include "pointmaml/io/class_map.h"
#include "pointmaml/io/cloud_io.h"

namespace fs = std::filesystem;

namespace pointmaml {
namespace {

std::string lower_ext(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

std::vector<std::string> names_in(const Json& j, const char* field, const std::string& where) {
  PM_CHECK(j[field].is_array() && !j[field].empty() &&
               std::all_of(j[field].begin(), j[field].end(), [](const Json& v) { return v.is_string(); }),
           where, ": expected \"", field, "\": [\"name\", ...], got ", j[field].dump().substr(0, 80));
  return j[field].get<std::vector<std::string>>();
}

// A checkpoint's header (model/checkpoint.h layout: "PMCKPT01" | u64 header bytes | header JSON |
// ...): its class names need neither the weights nor LibTorch.
std::vector<std::string> checkpoint_classes(const std::string& path) {
  const std::string bytes = read_file(path);
  PM_CHECK(bytes.size() >= 16 && std::memcmp(bytes.data(), "PMCKPT", 6) == 0, path,
           ": expected a pointmaml checkpoint (starting with PMCKPT), got ",
           bytes.size() < 16 ? "a too short file" : "another kind of file");
  uint64_t hlen = 0;
  std::memcpy(&hlen, bytes.data() + 8, 8);
  PM_CHECK(hlen <= bytes.size() - 16, path, ": expected a header of at most ", bytes.size() - 16, " bytes, got ", hlen,
           "; the checkpoint is truncated or corrupt");
  const Json header = parse_json(bytes.substr(16, hlen), path + " (checkpoint header)");
  PM_CHECK(header.is_object() && header.contains("class_names"), path,
           ": expected class names in the checkpoint header, got none");
  return names_in(header, "class_names", path + " (checkpoint header)");
}

}  // namespace

std::vector<std::string> parse_class_list(const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t end = text.find(',', start);
    std::string name = text.substr(start, end == std::string::npos ? std::string::npos : end - start);
    name.erase(0, name.find_first_not_of(" \t"));
    name.erase(name.find_last_not_of(" \t") + 1);
    PM_CHECK(!name.empty(), "class list '", text, "': name ", out.size() + 1,
             ": expected a class name, got an empty one");
    out.push_back(name);
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

std::vector<std::string> read_class_names(const std::string& path) {
  std::error_code ec;
  PM_CHECK(fs::is_regular_file(path, ec), path,
           ": expected a class list file (class map, checkpoint, sidecar or cloud), got ",
           fs::exists(path, ec) ? "a folder" : "no such file");
  const std::string ext = lower_ext(path);
  if (ext == ".ckpt") return checkpoint_classes(path);
  if (ext == ".json") {
    const Json j = parse_json(read_file(path), path);
    PM_CHECK(j.is_object() && (j.contains("class_names") || j.contains("classes")), path,
             ": expected a sidecar ({\"class_names\": [...]}) or a manifest ({\"classes\": "
             "[...]}), got a JSON without either");
    return names_in(j, j.contains("class_names") ? "class_names" : "classes", path);
  }
  bool cloud = true;
  try {
    cloud_format_of(path);
  } catch (const Error&) {
    cloud = false;
  }
  if (cloud && ext != ".txt") {
    const Room r = read_cloud(path);
    PM_CHECK(!r.class_names.empty(), path, ": expected a cloud whose sidecar (", cloud_sidecar_path(path),
             ") or manifest names its classes, got none");
    return r.class_names;
  }
  const ClassMap map = ClassMap::load(path);
  return map.names();
}

}  // namespace pointmaml
