#include "pointmaml/io/cloud_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/config.h"
#include "pointmaml/core/log.h"
#include "pointmaml/io/e57.h"
#include "pointmaml/io/las.h"
#include "pointmaml/io/npy.h"
#include "pointmaml/io/pcd.h"
#include "pointmaml/io/ply.h"
#include "pointmaml/io/text_points.h"

namespace fs = std::filesystem;

namespace pointmaml {
namespace {

constexpr const char* kExtensions = ".npy .ply .pcd .txt .xyz .csv .pts .bin .las .laz .e57";
constexpr double kHugeCoordinate = 1e6;  // metres: beyond any building or site

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

CloudFormat resolve(const std::string& path, CloudFormat format) {
  return format == CloudFormat::kAuto ? cloud_format_of(path) : format;
}

// Reads the file as is (no NaN filtering, no name); `header` gets a few lines for `info`.
Room read_raw(const std::string& path, const CloudReadOptions& options, CloudFormat format, std::string* header) {
  switch (format) {
    case CloudFormat::kNpy: {
      Room room = read_npy_cloud(path);
      if (header) *header = "npy [P,7] float32 (x y z r g b label)\n";
      return room;
    }
    case CloudFormat::kPly: {
      PlyReadReport r;
      Room room = read_ply(path, &r, options.confidence);
      if (header) {
        *header = fmt::format("ply {}\n", r.format);
        for (const auto& e : r.elements) *header += "element " + e + "\n";
        for (const auto& c : r.comments) *header += "comment " + c + "\n";
      }
      return room;
    }
    case CloudFormat::kPcd: {
      PcdReadOptions po;
      po.mosd_two_class = options.mosd_two_class;
      po.drop_non_finite = options.drop_non_finite;
      PcdReadReport r;
      Room room = read_pcd(path, po, &r);
      if (header) {
        auto join = [](const std::vector<std::string>& v) {
          std::string s;
          for (const auto& x : v) s += (s.empty() ? "" : " ") + x;
          return s;
        };
        *header =
            fmt::format("pcd {}{}\nFIELDS {}\nSIZE {}\nTYPE {}\nCOUNT {}\nWIDTH {} HEIGHT {}{} POINTS {}\n", r.data,
                        r.version.empty() ? " (no VERSION)" : " v" + r.version, join(r.fields), join(r.sizes),
                        join(r.types), join(r.counts), r.width, r.height, r.height > 1 ? " (organised)" : "", r.points);
        if (r.dropped_non_finite > 0)
          *header += fmt::format("{} points with NaN/Inf coordinates dropped\n", r.dropped_non_finite);
        if (r.dropped_unlabelled > 0) *header += fmt::format("{} points labelled 0 dropped\n", r.dropped_unlabelled);
      }
      return room;
    }
    case CloudFormat::kText: {
      TextReadOptions to;
      to.label_column = options.label_column;
      to.skip_bad_lines = options.skip_bad_lines;
      TextReadReport r;
      Room room = read_text_points(path, to, &r);
      if (header) {
        *header = fmt::format("text, {} columns per line, {} lines", r.columns, r.lines);
        if (r.label_column >= 0) *header += fmt::format(", label in column {}", r.label_column);
        if (r.skipped_lines > 0) *header += fmt::format(", {} bad lines skipped", r.skipped_lines);
        *header += "\n";
        if (!r.header.empty()) *header += "header line: " + r.header + "\n";
      }
      return room;
    }
    case CloudFormat::kBin: {
      BinReadOptions bo;
      bo.columns = options.bin_columns;
      Room room = read_bin_points(path, bo);
      if (header) *header = fmt::format("bin float32 x {} columns per point\n", bo.columns);
      return room;
    }
    case CloudFormat::kLas: {
      std::string summary;
      Room room = read_las_room(path, header ? &summary : nullptr);
      if (header) *header = summary;
      return room;
    }
    case CloudFormat::kE57: {
      std::string summary;
      Room room = read_e57_room(path, header ? &summary : nullptr);
      if (header) *header = summary;
      return room;
    }
    case CloudFormat::kAuto:
      break;
  }
  fail(cat(path, ": no reader for format ", cloud_format_name(format)));
}

// The class list of a prepared dataset's manifest (empty when there is none), parsed once per
// manifest version: `blocks` reads every room of a dataset, and the manifest lists them all.
std::vector<std::string> manifest_class_names(const std::string& manifest) {
  std::error_code ec;
  const auto stamp = fs::last_write_time(manifest, ec);
  if (ec) return {};
  static std::mutex mutex;
  static std::map<std::string, std::pair<fs::file_time_type, std::vector<std::string>>> cache;
  std::lock_guard<std::mutex> lock(mutex);
  const auto it = cache.find(manifest);
  if (it != cache.end() && it->second.first == stamp) return it->second.second;
  const Json m = parse_json(read_file(manifest), manifest);
  std::vector<std::string> names;
  if (m.is_object() && m.contains("classes") && m["classes"].is_array() && !m["classes"].empty() &&
      std::all_of(m["classes"].begin(), m["classes"].end(), [](const Json& v) { return v.is_string(); }))
    names = m["classes"].get<std::vector<std::string>>();
  cache[manifest] = {stamp, names};
  return names;
}

Room read_cloud_impl(const std::string& path, const CloudReadOptions& options, std::string* header) {
  CloudFormat format = options.format;
  if (format == CloudFormat::kAuto) {
    try {
      format = cloud_format_of(path);
    } catch (const Error& e) {
      // Oakland's .xyz_label_conf and the like: text under a name of its own.
      fail(cat(e.what(), "; a text file under another name: `--format text` where the command has it, or `pointmaml ",
               "convert ", path, " scan.ply --format text` (with `--label-column N` for its labels) first"));
    }
  }
  if (options.confidence) options.confidence->clear();
  Room room = read_raw(path, options, format, header);
  room.name = fs::path(path).stem().string();
  std::error_code ec;
  const std::string sidecar = cloud_sidecar_path(path);
  if (fs::exists(sidecar, ec)) {
    const Json j = parse_json(read_file(sidecar), sidecar);
    PM_CHECK(j.is_object(), sidecar, ": expected a JSON object, got ", j.dump());
    if (j.contains("origin") && format != CloudFormat::kLas && format != CloudFormat::kE57) {
      PM_CHECK(j["origin"].is_array() && j["origin"].size() == 3 &&
                   std::all_of(j["origin"].begin(), j["origin"].end(), [](const Json& v) { return v.is_number(); }),
               sidecar, ": expected {\"origin\": [x, y, z]}, got ", j["origin"].dump());
      for (size_t a = 0; a < 3; ++a) room.origin[a] = j["origin"][a].get<double>();
      if (header)
        *header += fmt::format("origin from {}: {:.3f} {:.3f} {:.3f}\n", sidecar, room.origin[0], room.origin[1],
                               room.origin[2]);
    }
    if (j.contains("class_names")) {
      PM_CHECK(j["class_names"].is_array() && !j["class_names"].empty() &&
                   std::all_of(j["class_names"].begin(), j["class_names"].end(),
                               [](const Json& v) { return v.is_string(); }),
               sidecar, ": expected {\"class_names\": [\"name\", ...]}, got ", j["class_names"].dump());
      room.class_names = j["class_names"].get<std::vector<std::string>>();
    }
    if (j.contains("sensor_frame")) {
      PM_CHECK(j["sensor_frame"].is_boolean(), sidecar, ": expected {\"sensor_frame\": true or false}, got ",
               j["sensor_frame"].dump());
      room.sensor_frame = room.sensor_frame || j["sensor_frame"].get<bool>();
    }
  }
  // A prepared room: the class list of its dataset's manifest.
  if (room.class_names.empty() && format == CloudFormat::kNpy)
    room.class_names = manifest_class_names((fs::path(path).parent_path() / "manifest.json").string());
  if (room.has_label() && !room.class_names.empty()) {
    const int32_t top = *std::max_element(room.label.begin(), room.label.end());
    PM_CHECK(top < static_cast<int32_t>(room.class_names.size()), path, ": label ", top, " has no name among the ",
             room.class_names.size(), " classes of its sidecar or manifest");
    if (header) {
      std::string names;
      for (const auto& n : room.class_names) names += " " + n;
      *header += "classes:" + names + "\n";
    }
  }
  if (!options.labels_path.empty()) {
    if (room.has_label()) log::info("{}: labels from {} replace the file's own", path, options.labels_path);
    room.label = read_label_file(options.labels_path, room.size());
  }
  if (options.drop_non_finite) {
    const int64_t before = room.size();
    std::vector<float>* conf = options.confidence;
    if (conf && static_cast<int64_t>(conf->size()) == before) {  // the same points as the coordinates
      size_t kept = 0;
      for (size_t i = 0; i < conf->size(); ++i) {
        const float* p = &room.xyz[3 * i];
        if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])) (*conf)[kept++] = (*conf)[i];
      }
      conf->resize(kept);
    }
    const int64_t dropped = drop_non_finite_points(room);
    if (dropped > 0) log::warn("{}: dropped {} of {} points with NaN/Inf coordinates", path, dropped, before);
  }
  float biggest = 0.0f;
  for (float v : room.xyz)
    if (std::isfinite(v)) biggest = std::max(biggest, std::fabs(v));
  if (biggest > kHugeCoordinate)
    log::warn("{}: coordinates reach {:g}; expected metres (|x| < {:g}); is the unit or the file right?", path, biggest,
              kHugeCoordinate);
  return room;
}

}  // namespace

std::string cloud_format_name(CloudFormat format) {
  switch (format) {
    case CloudFormat::kAuto:
      return "auto";
    case CloudFormat::kNpy:
      return "npy";
    case CloudFormat::kPly:
      return "ply";
    case CloudFormat::kPcd:
      return "pcd";
    case CloudFormat::kText:
      return "text";
    case CloudFormat::kBin:
      return "bin";
    case CloudFormat::kLas:
      return "las";
    case CloudFormat::kE57:
      return "e57";
  }
  return "?";
}

CloudFormat parse_cloud_format(const std::string& name) {
  for (CloudFormat f : {CloudFormat::kAuto, CloudFormat::kNpy, CloudFormat::kPly, CloudFormat::kPcd, CloudFormat::kText,
                        CloudFormat::kBin, CloudFormat::kLas, CloudFormat::kE57})
    if (name == cloud_format_name(f)) return f;
  fail(cat("cloud format: expected one of auto npy ply pcd text bin las e57, got \"", name, "\""));
}

CloudFormat cloud_format_of(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".npy") return CloudFormat::kNpy;
  if (ext == ".ply") return CloudFormat::kPly;
  if (ext == ".pcd") return CloudFormat::kPcd;
  if (ext == ".txt" || ext == ".xyz" || ext == ".csv" || ext == ".pts") return CloudFormat::kText;
  if (ext == ".bin") return CloudFormat::kBin;
  if (ext == ".las" || ext == ".laz") return CloudFormat::kLas;
  if (ext == ".e57") return CloudFormat::kE57;
  fail(cat(path, ": expected a point-cloud file ending in one of ", kExtensions, ", got ",
           ext.empty() ? "no extension" : "\"" + ext + "\""));
}

int64_t drop_non_finite_points(Room& room) {
  const int64_t n = room.size();
  const bool rgb = room.has_rgb(), label = room.has_label();
  int64_t kept = 0;
  for (int64_t i = 0; i < n; ++i) {
    const float* p = &room.xyz[static_cast<size_t>(3 * i)];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) continue;
    if (kept != i) {
      std::copy(p, p + 3, &room.xyz[static_cast<size_t>(3 * kept)]);
      if (rgb) std::copy_n(&room.rgb[static_cast<size_t>(3 * i)], 3, &room.rgb[static_cast<size_t>(3 * kept)]);
      if (label) room.label[static_cast<size_t>(kept)] = room.label[static_cast<size_t>(i)];
    }
    ++kept;
  }
  room.xyz.resize(static_cast<size_t>(3 * kept));
  if (rgb) room.rgb.resize(static_cast<size_t>(3 * kept));
  if (label) room.label.resize(static_cast<size_t>(kept));
  return n - kept;
}

Room read_cloud(const std::string& path, const CloudReadOptions& options) {
  return read_cloud_impl(path, options, nullptr);
}

std::string cloud_sidecar_path(const std::string& path) { return path + ".pointmaml.json"; }

namespace {

void write_cloud_data(const std::string& path, const Room& room, const CloudWriteOptions& options, CloudFormat format);

}  // namespace

void write_cloud(const std::string& path, const Room& room, const CloudWriteOptions& options) {
  const CloudFormat format = resolve(path, options.format);
  PM_CHECK(format != CloudFormat::kE57, path,
           ": pointmaml reads E57 but does not write it; write .las (survey tools open it) or .ply");
  const bool shifted = room.origin[0] != 0 || room.origin[1] != 0 || room.origin[2] != 0;
  if ((shifted && format != CloudFormat::kLas) || !room.class_names.empty() || room.sensor_frame) {
    Json j = Json::object();
    if (shifted && format != CloudFormat::kLas) {
      j["origin"] = {room.origin[0], room.origin[1], room.origin[2]};
      j["origin_meaning"] = "scan coordinates = xyz + origin (metres)";
    }
    if (!room.class_names.empty()) j["class_names"] = room.class_names;
    if (room.sensor_frame) j["sensor_frame"] = true;  // a depth camera's frame: levelling reads its side
    write_file_atomic(cloud_sidecar_path(path), j.dump(1) + "\n");
    write_cloud_data(path, room, options, format);
    return;
  }
  write_cloud_data(path, room, options, format);
  // Nothing for a sidecar to say: one left by an earlier file of this name would describe this
  // one wrongly (its class names for labels that are not those classes), so it goes.
  std::error_code ec;
  fs::remove(cloud_sidecar_path(path), ec);
}

namespace {

void write_cloud_data(const std::string& path, const Room& room, const CloudWriteOptions& options, CloudFormat format) {
  PM_CHECK(options.confidence == nullptr || format == CloudFormat::kPly, path,
           ": per-point confidence is written to .ply only, got format ", cloud_format_name(format));
  switch (format) {
    case CloudFormat::kNpy:
      write_npy_cloud(path, room);
      return;
    case CloudFormat::kPly: {
      PlyWriteOptions po;
      po.ascii = options.ascii;
      po.confidence = options.confidence;
      write_ply(path, room, po);
      return;
    }
    case CloudFormat::kPcd: {
      PcdWriteOptions po;
      po.ascii = options.ascii;
      write_pcd(path, room, po);
      return;
    }
    case CloudFormat::kText: {
      TextWriteOptions to;
      if (lower_extension(path) == ".csv") to.separator = ',';
      write_text_points(path, room, to);
      return;
    }
    case CloudFormat::kBin:
      write_bin_points(path, room);
      return;
    case CloudFormat::kLas: {
      PM_CHECK(lower_extension(path) != ".laz", path, ": pointmaml writes uncompressed LAS only; name it .las");
      LasWriteOptions lo;
      lo.version_minor = options.las_version_minor;
      lo.point_format = options.las_point_format >= 0 ? options.las_point_format
                        : lo.version_minor == 4       ? (room.has_rgb() ? 7 : 6)
                                                      : (room.has_rgb() ? 3 : 1);
      write_las_room(path, room, lo);
      return;
    }
    case CloudFormat::kE57:
    case CloudFormat::kAuto:
      break;
  }
  fail(cat(path, ": no writer for format ", cloud_format_name(format)));
}

}  // namespace

std::string describe_cloud(const std::string& path, const CloudReadOptions& options, Room* read) {
  std::string header;
  Room own;
  Room& room = read != nullptr ? *read : own;
  room = read_cloud_impl(path, options, &header);
  const int64_t n = room.size();
  std::string s = fmt::format("file:    {}\nformat:  {}\n", path, cloud_format_name(resolve(path, options.format)));
  std::string indented;
  for (size_t pos = 0; pos < header.size();) {
    const size_t end = header.find('\n', pos);
    indented += (indented.empty() ? "header:  " : "         ") + header.substr(pos, end - pos) + "\n";
    pos = end == std::string::npos ? header.size() : end + 1;
  }
  s += indented;
  s += fmt::format("points:  {}\n", n);
  if (n > 0) {
    float lo[3], hi[3];
    for (int a = 0; a < 3; ++a) lo[a] = hi[a] = room.xyz[static_cast<size_t>(a)];
    for (int64_t i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a) {
        const float v = room.xyz[static_cast<size_t>(3 * i + a)];
        lo[a] = std::min(lo[a], v);
        hi[a] = std::max(hi[a], v);
      }
    s += fmt::format(
        "bounds:  x [{:.3f}, {:.3f}]  y [{:.3f}, {:.3f}]  z [{:.3f}, {:.3f}]  (size {:.3f} x "
        "{:.3f} x {:.3f})\n",
        lo[0], hi[0], lo[1], hi[1], lo[2], hi[2], hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
  }
  s += fmt::format("colour:  {}\n", room.has_rgb() ? "yes" : "no");
  if (!room.has_label()) {
    s += "labels:  no\n";
    return s;
  }
  std::map<int32_t, int64_t> hist;
  for (int32_t l : room.label) ++hist[l];
  const bool asprs = resolve(path, options.format) == CloudFormat::kLas && room.class_names.empty();
  s += fmt::format("labels:  yes, {} distinct\n", hist.size());
  constexpr size_t kShown = 40;
  size_t k = 0;
  for (const auto& [label, count] : hist) {
    if (k++ == kShown) {
      s += fmt::format("         ... and {} more labels\n", hist.size() - kShown);
      break;
    }
    s += fmt::format("         {:>6}: {:>10} ({:.1f}%){}\n", label, count,
                     100.0 * static_cast<double>(count) / static_cast<double>(n),
                     asprs ? "  " + asprs_class_name(label)
                     : label >= 0 && label < static_cast<int32_t>(room.class_names.size())
                         ? "  " + room.class_names[static_cast<size_t>(label)]
                         : "");
  }
  return s;
}

}  // namespace pointmaml
