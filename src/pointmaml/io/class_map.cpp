#include "pointmaml/io/class_map.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <mutex>
#include <set>
#include <sstream>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/io/room.h"

namespace pointmaml {

struct ClassMap::Warned {
  std::mutex mutex;
  std::set<std::string> names;
};

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : " ") + s;
  return out;
}

bool parse_index(const std::string& s, int* out) {
  if (s.empty() || !std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), *out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

}  // namespace

const std::vector<std::string>& s3dis_class_names() {
  static const std::vector<std::string> names = {"ceiling", "floor", "wall", "beam",     "column", "window", "door",
                                                 "table",   "chair", "sofa", "bookcase", "board",  "clutter"};
  return names;
}

ClassMap::ClassMap() : names_(s3dis_class_names()), warned_(std::make_shared<Warned>()) {
  for (size_t i = 0; i < names_.size(); ++i) index_[names_[i]] = static_cast<int>(i);
  unknown_ = index_.at("clutter");
}

ClassMap ClassMap::load_or_default(const std::string& path) { return path.empty() ? ClassMap() : load(path); }

ClassMap ClassMap::load(const std::string& path) {
  const std::string text = read_file(path);
  ClassMap map;
  map.source_ = path;
  bool custom = false, any_alias = false;
  std::string unknown_target;
  int unknown_line = 0;
  std::istringstream lines(text);
  std::string line;
  int line_no = 0;
  auto where = [&] { return cat(path, ":", line_no, ": "); };
  // Resolves a class name, alias or index to an index; -1 when it names nothing.
  auto resolve = [&](const std::string& target) {
    int idx = -1;
    if (parse_index(target, &idx)) return idx < map.num_classes() ? idx : -1;
    const auto it = map.index_.find(lower(target));
    return it == map.index_.end() ? -1 : it->second;
  };
  while (std::getline(lines, line)) {
    ++line_no;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string s; words >> s;) w.push_back(s);
    if (w.empty()) continue;
    const std::string key = lower(w[0]);
    if (key == "classes") {
      PM_CHECK(!custom, where(), "expected one `classes` line, got a second one");
      PM_CHECK(!any_alias, where(), "expected the `classes` line before any mapping line");
      PM_CHECK(w.size() >= 2, where(), "expected `classes name1 name2 ...`, got no names");
      custom = true;
      map.names_.clear();
      map.index_.clear();
      for (size_t i = 1; i < w.size(); ++i) {
        const std::string n = lower(w[i]);
        int dummy = 0;
        PM_CHECK(!parse_index(n, &dummy), where(), "expected class names, got the number '", w[i], "'");
        PM_CHECK(!map.index_.count(n), where(), "expected distinct class names, got '", w[i], "' twice");
        map.index_[n] = static_cast<int>(map.names_.size());
        map.names_.push_back(n);
      }
      continue;
    }
    PM_CHECK(w.size() == 2, where(), "expected `name index` or `name othername`, got ", w.size(), " words: '", line,
             "'");
    if (key == "unknown") {
      unknown_target = w[1];
      unknown_line = line_no;
      continue;
    }
    const int idx = resolve(w[1]);
    PM_CHECK(idx >= 0, where(), "expected a class index 0..", map.num_classes() - 1, " or one of the classes [",
             join(map.names_), "], got '", w[1], "'");
    const auto it = map.index_.find(key);
    PM_CHECK(it == map.index_.end() || it->second == idx, where(), "'", w[0], "' already maps to ",
             map.names_[static_cast<size_t>(it->second)], ", got a second mapping to ",
             map.names_[static_cast<size_t>(idx)]);
    map.index_[key] = idx;
    any_alias = true;
  }
  if (!unknown_target.empty()) {
    line_no = unknown_line;
    if (lower(unknown_target) == "error") {
      map.unknown_ = -1;
    } else {
      map.unknown_ = resolve(unknown_target);
      map.unknown_declared_ = true;
      PM_CHECK(map.unknown_ >= 0, where(), "expected `unknown` to name a class, an index or `error`, got '",
               unknown_target, "'");
    }
  } else if (custom) {
    map.unknown_ = -1;
  }
  return map;
}

int ClassMap::index_of(const std::string& name) const { return index_of(name, nullptr); }

int ClassMap::index_of(const std::string& name, bool* was_unknown) const {
  const auto it = index_.find(lower(name));
  if (was_unknown) *was_unknown = it == index_.end();
  if (it != index_.end()) return it->second;
  PM_CHECK(unknown_ >= 0, "class '", name, "': expected one of [", join(names_), "] (", source_, "); add a line `",
           lower(name), " <class>` or `unknown <class>` to the class map");
  bool first = false;
  {
    std::lock_guard<std::mutex> lock(warned_->mutex);
    first = warned_->names.insert(lower(name)).second;
  }
  if (first && unknown_declared_)
    log::debug("class '{}' is not named in {}; mapped to {} (its `unknown` line)", name, source_,
               names_[static_cast<size_t>(unknown_)]);
  else if (first)
    log::warn("class '{}' is not one of the {} classes of {}; mapped to {}", name, names_.size(), source_,
              names_[static_cast<size_t>(unknown_)]);
  return unknown_;
}

std::vector<std::string> label_names_of(const Room& room) {
  if (!room.class_names.empty()) return room.class_names;
  const int32_t top = room.has_label() ? *std::max_element(room.label.begin(), room.label.end()) : 0;
  if (top < static_cast<int32_t>(s3dis_class_names().size())) return s3dis_class_names();
  std::vector<std::string> names;
  for (int32_t c = 0; c <= std::min(top, kMaxGenericClasses - 1); ++c) names.push_back(cat("class ", c));
  return names;
}

void apply_class_map(Room& room, const ClassMap& map) {
  for (int32_t& l : room.label) l = map.index_of(std::to_string(l));
  room.class_names = map.names();
}

}  // namespace pointmaml
