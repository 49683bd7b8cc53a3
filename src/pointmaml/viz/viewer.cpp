#include "pointmaml/viz/viewer.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/io/class_map.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/npy.h"
#include "pointmaml/viz/html.h"

namespace fs = std::filesystem;

namespace pointmaml {
namespace {

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

template <typename T>
std::string b64(const std::vector<T>& v) {
  return base64_encode(v.data(), v.size() * sizeof(T));
}

Json rgb_json(const Rgb8& c) { return Json::array({c.r, c.g, c.b}); }

Rgb8 rgb_from_json(const Json& j, const std::string& field) {
  PM_CHECK(j.is_array() && j.size() == 3 &&
               std::all_of(j.begin(), j.end(),
                           [](const Json& v) {
                             return v.is_number_integer() && v.get<int64_t>() >= 0 && v.get<int64_t>() <= 255;
                           }),
           "viewer payload: field '", field, "': expected [r, g, b] in 0..255, got ", j.dump());
  return {j[0].get<uint8_t>(), j[1].get<uint8_t>(), j[2].get<uint8_t>()};
}

// Field `name` of `p` as n·per values of T; empty when absent and optional.
template <typename T>
std::vector<T> typed_field(const Json& p, const char* name, int64_t n, int per, bool required) {
  if (!p.contains(name) || p[name].is_null()) {
    PM_CHECK(!required, "viewer payload: expected field '", name, "', got none");
    return {};
  }
  PM_CHECK(p[name].is_string(), "viewer payload: field '", name, "': expected a base64 string, got ",
           p[name].type_name());
  const std::string bytes = base64_decode(p[name].get<std::string>());
  const size_t want = static_cast<size_t>(n) * static_cast<size_t>(per) * sizeof(T);
  PM_CHECK(bytes.size() == want, "viewer payload: field '", name, "': expected ", want, " bytes (", n, " points × ",
           per, " × ", sizeof(T), "), got ", bytes.size());
  std::vector<T> out(static_cast<size_t>(n) * static_cast<size_t>(per));
  if (!out.empty()) std::memcpy(out.data(), bytes.data(), want);
  return out;
}

// The sidecar's class names of a written cloud (segment writes them beside SCAN.labels.ply).
std::vector<std::string> prediction_classes(const Room& pred, const Room& cloud) {
  if (!pred.class_names.empty()) return pred.class_names;
  if (!cloud.class_names.empty()) return cloud.class_names;
  return s3dis_class_names();
}

// A text file of one integer per line (segment's SCAN.labels.txt), not a text cloud: told by its
// first non-empty line.
bool is_label_list(const std::string& path) {
  std::istringstream in(read_file(path));
  std::string s;
  while (std::getline(in, s)) {
    if (!s.empty() && s.back() == '\r') s.pop_back();
    if (s.empty()) continue;
    return s.find_first_of(" ,\t#") == std::string::npos;
  }
  return true;
}

}  // namespace

std::vector<int64_t> display_subset(int64_t n, int64_t max_points, uint64_t seed) {
  PM_CHECK(max_points >= 1, "viewer: expected at least 1 point to show (--max-points), got ", max_points);
  std::vector<int64_t> rows;
  if (n <= max_points) {
    rows.resize(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) rows[static_cast<size_t>(i)] = i;
    return rows;
  }
  Rng rng = Rng::derive(seed, 0x71e3);
  rows = rng.choose(n, max_points);
  std::sort(rows.begin(),
            rows.end());  // the cloud's order: a scan's neighbours stay neighbours in memory
  return rows;
}

ViewerCloud make_viewer_cloud(const Room& cloud, const std::vector<int32_t>* pred, const std::vector<float>* confidence,
                              const std::vector<std::string>& class_names, const ViewerOptions& options) {
  const int64_t n = cloud.size();
  PM_CHECK(n <= static_cast<int64_t>(UINT32_MAX), "viewer: ", cloud.name, ": expected at most ", UINT32_MAX,
           " points, got ", n);
  PM_CHECK(pred == nullptr || static_cast<int64_t>(pred->size()) == n, "viewer: ", cloud.name,
           ": expected a prediction for each of its ", n, " points, got ", pred ? pred->size() : 0, " labels");
  PM_CHECK(confidence == nullptr || static_cast<int64_t>(confidence->size()) == n, "viewer: ", cloud.name,
           ": expected a confidence for each of its ", n, " points, got ", confidence ? confidence->size() : 0);
  ViewerCloud v;
  v.name = cloud.name;
  v.total_points = n;
  v.origin = cloud.origin;
  v.class_names = !class_names.empty() ? class_names : label_names_of(cloud);
  PM_CHECK(v.class_names.size() < kViewerNoLabel, "viewer: expected fewer than ", kViewerNoLabel, " classes, got ",
           v.class_names.size());
  v.colors = palette_for(v.class_names);
  const std::vector<int64_t> rows = display_subset(n, options.max_points, options.seed);
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (int a = 0; a < 3; ++a) {
    lo[a] = n > 0 ? HUGE_VAL : 0;
    hi[a] = n > 0 ? -HUGE_VAL : 0;
  }
  for (const int64_t r : rows) {
    for (int a = 0; a < 3; ++a) {
      const double x = cloud.xyz[static_cast<size_t>(3 * r + a)];
      lo[a] = std::min(lo[a], x);
      hi[a] = std::max(hi[a], x);
    }
  }
  for (int a = 0; a < 3; ++a) v.center[static_cast<size_t>(a)] = rows.empty() ? 0.0 : 0.5 * (lo[a] + hi[a]);
  const size_t m = rows.size();
  v.index.resize(m);
  v.xyz.resize(3 * m);
  if (cloud.has_rgb()) v.rgb.resize(3 * m);
  if (cloud.has_label()) v.truth.resize(m);
  if (pred) v.pred.resize(m);
  if (confidence) v.confidence.resize(m);
  const auto label16 = [&](int64_t l) {
    return l >= 0 && l < static_cast<int64_t>(kViewerNoLabel) ? static_cast<uint16_t>(l) : kViewerNoLabel;
  };
  for (size_t j = 0; j < m; ++j) {
    const size_t r = static_cast<size_t>(rows[j]);
    v.index[j] = static_cast<uint32_t>(r);
    for (size_t a = 0; a < 3; ++a) v.xyz[3 * j + a] = static_cast<float>(cloud.xyz[3 * r + a] - v.center[a]);
    if (cloud.has_rgb()) std::copy_n(&cloud.rgb[3 * r], 3, &v.rgb[3 * j]);
    if (cloud.has_label()) v.truth[j] = label16(cloud.label[r]);
    if (pred) v.pred[j] = label16((*pred)[r]);
    if (confidence) {
      const float c = (*confidence)[r];
      PM_CHECK(std::isfinite(c) && c >= 0.0f && c <= 1.0f, "viewer: ", cloud.name, ": point ", r,
               ": expected a confidence in [0, 1], got ", c);
      v.confidence[j] = static_cast<uint8_t>(std::lround(255.0f * c));
    }
  }
  return v;
}

ViewerCloud load_viewer_cloud(const std::string& cloud_path, const std::string& pred_path,
                              const ViewerOptions& options) {
  Room cloud = read_cloud(cloud_path);
  level_scan(cloud, options.up, cloud_path);  // the rows stay: the prediction's labels still match
  if (pred_path.empty()) return make_viewer_cloud(cloud, nullptr, nullptr, {}, options);
  std::vector<int32_t> pred;
  std::vector<float> confidence;
  std::vector<std::string> classes;
  int64_t pred_points = 0;
  if (ends_with(pred_path, ".npy") && read_npy_header(pred_path).shape.size() == 1) {
    // A label file ([N] integers), as `segment` writes beside its PLY.
    const NpyArray a = read_npy(pred_path);
    pred_points = a.shape[0];
    PM_CHECK(a.dtype == "<i4" || a.dtype == "<i8", pred_path, ": expected int32 or int64 labels, got dtype ", a.dtype);
    pred.resize(static_cast<size_t>(pred_points));
    for (int64_t i = 0; i < pred_points; ++i) {
      int64_t l = 0;
      if (a.dtype == "<i4") {
        int32_t x;
        std::memcpy(&x, a.bytes.data() + 4 * i, 4);
        l = x;
      } else {
        std::memcpy(&l, a.bytes.data() + 8 * i, 8);
      }
      pred[static_cast<size_t>(i)] = static_cast<int32_t>(l);
    }
    classes = !cloud.class_names.empty() ? cloud.class_names : s3dis_class_names();
  } else if (ends_with(pred_path, ".labels") || (ends_with(pred_path, ".txt") && is_label_list(pred_path))) {
    std::istringstream in(read_file(pred_path));
    std::string s;
    int64_t line = 0;
    while (std::getline(in, s)) {
      ++line;
      if (!s.empty() && s.back() == '\r') s.pop_back();
      if (s.empty()) continue;
      char* end = nullptr;
      const long v = std::strtol(s.c_str(), &end, 10);
      PM_CHECK(end != s.c_str() && *end == '\0', pred_path, ":", line, ": expected one integer label per line, got '",
               s.substr(0, 40), "'");
      pred.push_back(static_cast<int32_t>(v));
    }
    pred_points = static_cast<int64_t>(pred.size());
    classes = !cloud.class_names.empty() ? cloud.class_names : s3dis_class_names();
  } else {
    CloudReadOptions ro;
    ro.confidence = &confidence;
    const Room p = read_cloud(pred_path, ro);
    PM_CHECK(p.has_label(), pred_path,
             ": expected predicted labels (a label field, as `pointmaml segment` writes), got a "
             "cloud without labels");
    pred_points = p.size();
    pred = p.label;
    classes = prediction_classes(p, cloud);
  }
  PM_CHECK(pred_points == cloud.size(), pred_path, ": expected a prediction for each of the ", cloud.size(),
           " points of ", cloud_path, ", got ", pred_points, "; is it the prediction of another scan?");
  for (size_t i = 0; i < pred.size(); ++i) {
    PM_CHECK(pred[i] >= -1 && pred[i] < static_cast<int32_t>(classes.size()), pred_path, ": point ", i,
             ": expected a label in -1..", classes.size() - 1, " (", classes.size(), " classes), got ", pred[i]);
  }
  return make_viewer_cloud(cloud, &pred, confidence.empty() ? nullptr : &confidence, classes, options);
}

ViewerCloud load_segmented_scan(const std::string& labels_ply, const ViewerOptions& options) {
  const std::string stem = labels_ply.substr(0, labels_ply.size() - std::string(".labels.ply").size());
  std::string input;
  const std::string summary = stem + ".summary.json";
  std::error_code ec;
  if (fs::exists(summary, ec)) {
    const Json s = parse_json(read_file(summary), summary);
    input = json_value(s, "input", std::string());
  }
  // The scan itself when it is still there: its own colour and its truth beside the prediction.
  if (!input.empty() && fs::exists(input, ec)) {
    Room scan = read_cloud(input);
    level_scan(scan, options.up, input);
    CloudReadOptions ro;
    std::vector<float> confidence;
    ro.confidence = &confidence;
    const Room pred = read_cloud(labels_ply, ro);
    if (pred.size() == scan.size() && pred.has_label())
      return make_viewer_cloud(scan, &pred.label, confidence.empty() ? nullptr : &confidence,
                               prediction_classes(pred, scan), options);
  }
  // Else the prediction alone (its colours are the classes').
  CloudReadOptions ro;
  std::vector<float> confidence;
  ro.confidence = &confidence;
  Room pred = read_cloud(labels_ply, ro);
  level_scan(pred, options.up, labels_ply);
  PM_CHECK(pred.has_label(), labels_ply, ": expected predicted labels (a label field), got a cloud without labels");
  const std::vector<int32_t> labels = pred.label;
  pred.label.clear();
  return make_viewer_cloud(pred, &labels, confidence.empty() ? nullptr : &confidence, prediction_classes(pred, pred),
                           options);
}

Json viewer_payload(const ViewerCloud& v) {
  const int64_t m = v.shown();
  PM_CHECK(static_cast<int64_t>(v.xyz.size()) == 3 * m, "viewer_payload: expected xyz of 3 × ", m, " values, got ",
           v.xyz.size());
  Json colors = Json::array();
  for (const Rgb8& c : v.colors) colors.push_back(rgb_json(c));
  Json ramp = Json::array();
  for (int k = 0; k <= 4; ++k)
    ramp.push_back(rgb_json(ramp_color(k / 4.0)));  // its stops: the page interpolates as ramp_color
  Json p = {{"kind", "viewer"},
            {"name", v.name},
            {"total_points", v.total_points},
            {"shown_points", m},
            {"center", v.center},
            {"origin", v.origin},
            {"classes", v.class_names},
            {"colors", colors},
            {"ramp", ramp},
            {"unknown_color", rgb_json(kUnknownColor)},
            {"correct_color", rgb_json(kCorrectColor)},
            {"wrong_color", rgb_json(kWrongColor)},
            {"index", b64(v.index)},
            {"xyz", b64(v.xyz)}};
  if (!v.rgb.empty()) p["rgb"] = b64(v.rgb);
  if (!v.truth.empty()) p["truth"] = b64(v.truth);
  if (!v.pred.empty()) p["pred"] = b64(v.pred);
  if (!v.confidence.empty()) p["confidence"] = b64(v.confidence);
  return p;
}

ViewerCloud parse_viewer_payload(const Json& p) {
  PM_CHECK(p.is_object(), "viewer payload: expected a JSON object, got ", p.type_name());
  for (const char* f : {"shown_points", "total_points"})
    PM_CHECK(p.contains(f) && p[f].is_number_integer() && p[f].get<int64_t>() >= 0, "viewer payload: field '", f,
             "': expected a non-negative integer, got ", p.contains(f) ? p[f].dump() : "none");
  ViewerCloud v;
  const int64_t m = p["shown_points"].get<int64_t>();
  v.total_points = p["total_points"].get<int64_t>();
  v.name = json_value(p, "name", std::string());
  for (const char* f : {"center", "origin"}) {
    PM_CHECK(p.contains(f) && p[f].is_array() && p[f].size() == 3, "viewer payload: field '", f,
             "': expected [x, y, z], got ", p.contains(f) ? p[f].dump() : "none");
  }
  for (size_t a = 0; a < 3; ++a) {
    v.center[a] = p["center"][a].get<double>();
    v.origin[a] = p["origin"][a].get<double>();
  }
  PM_CHECK(p.contains("classes") && p["classes"].is_array(),
           "viewer payload: expected field 'classes' (a list of names)");
  v.class_names = p["classes"].get<std::vector<std::string>>();
  PM_CHECK(p.contains("colors") && p["colors"].is_array() && p["colors"].size() == v.class_names.size(),
           "viewer payload: field 'colors': expected one [r, g, b] per class (", v.class_names.size(), ")");
  for (const Json& c : p["colors"]) v.colors.push_back(rgb_from_json(c, "colors"));
  v.index = typed_field<uint32_t>(p, "index", m, 1, true);
  v.xyz = typed_field<float>(p, "xyz", m, 3, true);
  v.rgb = typed_field<uint8_t>(p, "rgb", m, 3, false);
  v.truth = typed_field<uint16_t>(p, "truth", m, 1, false);
  v.pred = typed_field<uint16_t>(p, "pred", m, 1, false);
  v.confidence = typed_field<uint8_t>(p, "confidence", m, 1, false);
  return v;
}

std::string viewer_page(const ViewerCloud& cloud, const std::string& title) {
  HtmlReport page(title);
  std::string what = fmt::format("{} points", cloud.total_points);
  if (cloud.shown() < cloud.total_points)
    what = fmt::format("{} of its {} points (a uniform subsample)", cloud.shown(), cloud.total_points);
  std::vector<std::string> has;
  if (!cloud.rgb.empty()) has.push_back("colour");
  if (!cloud.truth.empty()) has.push_back("truth");
  if (!cloud.pred.empty()) has.push_back("prediction");
  if (!cloud.confidence.empty()) has.push_back("confidence");
  std::string with;
  for (size_t i = 0; i < has.size(); ++i) with += (i == 0 ? "" : i + 1 == has.size() ? " and " : ", ") + has[i];
  page.add_paragraph(cloud.name + ": " + what + (with.empty() ? "" : ", with " + with) + ".");
  page.add_widget(viewer_payload(cloud));
  return page.str();
}

bool add_segmented_scan_viewer(HtmlReport& report, const std::string& path, int64_t max_points) {
  if (!ends_with(path, ".labels.ply")) return false;
  ViewerOptions o;
  o.max_points = max_points;
  const ViewerCloud v = load_segmented_scan(path, o);
  report.add_widget(viewer_payload(v),
                    fs::path(path).filename().string() + ": interactive (drag to orbit, click a point)");
  return true;
}

}  // namespace pointmaml
