#include "pointmaml/data/support_labels.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/base64.h"
#include "pointmaml/core/check.h"
#include "pointmaml/io/cloud_io.h"

namespace pointmaml {
namespace {

constexpr const char* kFormat = "pointmaml-labels";
constexpr int kVersion = 1;

// FNV-1a, 64 bits: stable across runs and machines (the page keys its stored labels by it).
struct Fnv {
  uint64_t h = 1469598103934665603ull;
  void add(const void* data, size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  }
  template <typename T>
  void add(const T& v) {
    add(&v, sizeof v);
  }
};

template <typename T>
std::vector<T> decode(const Json& j, const char* field, const std::string& where) {
  PM_CHECK(j.contains(field) && j[field].is_string(), where, ": expected field '", field, "' (base64), got ",
           j.contains(field) ? j[field].type_name() : "none");
  std::string bytes;
  try {
    bytes = base64_decode(j[field].get<std::string>());
  } catch (const Error& e) {
    fail(cat(where, ": field '", field, "': ", e.what()));
  }
  PM_CHECK(bytes.size() % sizeof(T) == 0, where, ": field '", field, "': expected a multiple of ", sizeof(T),
           " bytes, got ", bytes.size());
  std::vector<T> out(bytes.size() / sizeof(T));
  if (!out.empty()) std::memcpy(out.data(), bytes.data(), bytes.size());
  return out;
}

}  // namespace

LabelTask make_label_task(Room scan, std::vector<std::string> classes, const LabelTaskOptions& o) {
  PM_CHECK(scan.size() > 0, "label: ", scan.name, ": expected points to label, got none");
  PM_CHECK(scan.size() <= static_cast<int64_t>(UINT32_MAX), "label: ", scan.name, ": expected at most ", UINT32_MAX,
           " points, got ", scan.size());
  PM_CHECK(classes.size() >= 2 && classes.size() <= static_cast<size_t>(kMaxLabelClasses), "label: expected 2..",
           kMaxLabelClasses, " classes to paint, got ", classes.size(),
           "; give them with --classes a,b,c or --classes-from FILE");
  for (size_t i = 0; i < classes.size(); ++i) {
    PM_CHECK(!classes[i].empty(), "label: class ", i, ": expected a name, got an empty one");
    for (size_t j = 0; j < i; ++j)
      PM_CHECK(classes[i] != classes[j], "label: expected distinct class names, got '", classes[i], "' twice");
  }
  LabelTask t;
  t.block_size = o.blocks.block_size;
  t.classes = std::move(classes);
  t.scan = std::move(scan);
  t.scan.label.clear();  // the labels to paint are the user's, never the file's
  const BlockSet candidates = support_candidates(t.scan, o.blocks);
  t.candidates = candidates.size();
  PM_CHECK(o.shots >= 1 && o.shots <= t.candidates, "label: ", t.scan.name, ": expected 1 <= --shots <= ", t.candidates,
           " (the blocks of ", o.blocks.block_size, " m with at least ", candidate_min_points(t.scan, o.blocks),
           " points), got ", o.shots);
  t.chosen = suggest_blocks(candidates, t.scan, o.shots);
  t.cells = block_cells(t.scan, candidates, t.chosen);
  t.member = points_in_blocks(t.scan, candidates, t.chosen);
  Fnv f;
  f.add(t.scan.size());
  f.add(t.scan.xyz.data(), t.scan.xyz.size() * sizeof(float));
  f.add(t.block_size);
  for (const int64_t b : t.chosen) f.add(b);
  for (const std::string& c : t.classes) f.add(c.data(), c.size() + 1);
  t.fingerprint = fmt::format("{:016x}", f.h);
  return t;
}

void check_painted(const LabelTask& t, const PaintedLabels& p, const std::string& where) {
  PM_CHECK(p.rows.size() == p.labels.size(), where, ": expected as many labels as rows, got ", p.labels.size(),
           " labels for ", p.rows.size(), " rows");
  std::vector<uint8_t> seen(static_cast<size_t>(t.scan.size()), 0);
  for (size_t i = 0; i < p.rows.size(); ++i) {
    const uint32_t r = p.rows[i];
    PM_CHECK(r < seen.size(), where, ": entry ", i, ": expected a point of the scan (row < ", seen.size(),
             "), got row ", r);
    PM_CHECK(t.member[r] >= 0, where, ": entry ", i, ": expected a point of the ", t.chosen.size(),
             " blocks to label, got row ", r, " outside them");
    PM_CHECK(!seen[r], where, ": entry ", i, ": expected each row once, got row ", r, " again");
    seen[r] = 1;
    PM_CHECK(p.labels[i] < t.classes.size(), where, ": entry ", i, ": expected a class index in 0..",
             t.classes.size() - 1, ", got ", p.labels[i]);
  }
}

PaintedLabels painted_from_json(const LabelTask& t, const Json& j, const std::string& where) {
  PM_CHECK(j.is_object(), where, ": expected a JSON object {\"rows\": ..., \"labels\": ...}, got ", j.type_name());
  PaintedLabels p;
  p.rows = decode<uint32_t>(j, "rows", where);
  p.labels = decode<uint16_t>(j, "labels", where);
  check_painted(t, p, where);
  return p;
}

Json painted_to_json(const PaintedLabels& p) {
  return {{"rows", base64_encode(p.rows.data(), p.rows.size() * sizeof(uint32_t))},
          {"labels", base64_encode(p.labels.data(), p.labels.size() * sizeof(uint16_t))},
          {"count", p.rows.size()}};
}

Json labels_file_json(const LabelTask& t, const PaintedLabels& p) {
  Json j = {{"format", kFormat},
            {"version", kVersion},
            {"scan", t.scan.name},
            {"points", t.scan.size()},
            {"fingerprint", t.fingerprint},
            {"classes", t.classes},
            {"block_size", t.block_size},
            {"blocks", t.chosen}};
  const Json painted = painted_to_json(p);
  for (auto it = painted.begin(); it != painted.end(); ++it) j[it.key()] = it.value();
  return j;
}

PaintedLabels read_labels_file(const LabelTask& t, const std::string& path) {
  const Json j = parse_json(read_file(path), path);
  PM_CHECK(j.is_object() && json_value(j, "format", std::string()) == kFormat, path,
           ": expected a labels file of `pointmaml label` ", "(\"format\": \"", kFormat, "\"), got ",
           j.is_object() ? "another JSON object" : j.type_name());
  PM_CHECK(json_value(j, "version", 0) == kVersion, path, ": expected labels file version ", kVersion, ", got ",
           json_value(j, "version", 0));
  const std::string fp = json_value(j, "fingerprint", std::string());
  if (fp != t.fingerprint) {
    const auto classes = json_value(j, "classes", std::vector<std::string>());
    const auto blocks = json_value(j, "blocks", std::vector<int64_t>());
    const std::string why =
        json_value(j, "points", int64_t{-1}) != t.scan.size()
            ? cat("another scan (", json_value(j, "points", int64_t{-1}), " points, this one has ", t.scan.size(), ")")
        : classes != t.classes ? std::string("other classes")
        : blocks != t.chosen   ? std::string("other blocks (other --shots, --block-size or --min-points)")
                               : std::string("another scan");
    fail(cat(path, ": expected labels painted on this scan's blocks (fingerprint ", t.fingerprint,
             "), got labels made for ", why, "; run label with the flags and classes it was made with"));
  }
  return painted_from_json(t, j, path);
}

Room support_room(const LabelTask& t, const PaintedLabels& p) {
  check_painted(t, p, "support_room");
  std::vector<int32_t> label(static_cast<size_t>(t.scan.size()), -1);
  for (size_t i = 0; i < p.rows.size(); ++i) label[p.rows[i]] = p.labels[i];
  Room s;
  s.name = t.scan.name + "_support";
  s.origin = t.scan.origin;
  s.class_names = t.classes;
  s.sensor_frame = t.scan.sensor_frame;  // written in the file's frame: levelled again as the scan was
  const bool rgb = t.scan.has_rgb();
  const std::vector<float>& xyz = t.file_xyz.empty() ? t.scan.xyz : t.file_xyz;
  for (size_t r = 0; r < label.size(); ++r) {
    if (label[r] < 0) continue;
    s.xyz.insert(s.xyz.end(), &xyz[3 * r], &xyz[3 * r] + 3);
    if (rgb) s.rgb.insert(s.rgb.end(), &t.scan.rgb[3 * r], &t.scan.rgb[3 * r] + 3);
    s.label.push_back(label[r]);
  }
  return s;
}

void save_support(const LabelTask& t, const PaintedLabels& p, const std::string& support_path,
                  const std::string& labels_path) {
  write_cloud(support_path, support_room(t, p));
  write_file_atomic(labels_path, labels_file_json(t, p).dump());
}

}  // namespace pointmaml
