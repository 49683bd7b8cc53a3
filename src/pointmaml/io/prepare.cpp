#include "pointmaml/io/prepare.h"

#include <signal.h>
#include <unistd.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <limits>
#include <set>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/core/progress.h"
#include "pointmaml/core/thread_pool.h"
#include "pointmaml/io/class_map.h"
#include "pointmaml/io/npy.h"
#include "pointmaml/io/s3dis_reader.h"

namespace fs = std::filesystem;

namespace pointmaml {
namespace {

const char* const kFormat = "pointmaml-prepared-s3dis";
const char* const kManifest = "manifest.json";

std::string join_words(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : " ") + s;
  return out;
}

struct RoomResult {
  Json entry;         // the manifest entry, when the room is prepared
  std::string error;  // why it failed, otherwise
  bool kept = false;  // prepared by an earlier run
  std::map<std::string, int64_t> counts;
};

std::vector<int64_t> histogram(const std::vector<int32_t>& label, int classes, const std::string& where) {
  std::vector<int64_t> h(static_cast<size_t>(classes), 0);
  for (int32_t l : label) {
    PM_CHECK(l >= 0 && l < classes, where, ": expected labels 0..", classes - 1, ", got ", l,
             "; prepared with another class map? use --overwrite");
    ++h[static_cast<size_t>(l)];
  }
  return h;
}

Json entry_for(const S3disRoomEntry& e, int64_t points, const std::vector<int64_t>& hist) {
  Json j;
  j["name"] = e.name();
  j["area"] = e.area;
  j["room"] = e.room;
  j["file"] = e.name() + ".npy";
  j["points"] = points;
  j["class_points"] = hist;
  return j;
}

// An existing room file, described again: the old manifest's entry when it still matches.
Json kept_entry(const S3disRoomEntry& e, const std::string& file, const Json* old, int classes) {
  const NpyArray header = read_npy_header(file);
  PM_CHECK(header.shape.size() == 2 && header.shape[1] == 7, file,
           ": expected a prepared room [P,7], got another shape");
  // Only integers are taken from the old manifest (get<int64_t> of 1e300 is undefined behaviour).
  auto is_count = [](const Json& v) { return v.is_number_integer() && v.get<int64_t>() >= 0; };
  if (old && old->is_object() && old->contains("points") && is_count((*old)["points"]) &&
      (*old)["points"].get<int64_t>() == header.shape[0] && old->contains("class_points") &&
      (*old)["class_points"].is_array() && (*old)["class_points"].size() == static_cast<size_t>(classes) &&
      std::all_of((*old)["class_points"].begin(), (*old)["class_points"].end(), is_count))
    return *old;
  const Room room = read_npy_cloud(file);
  Json j = entry_for(e, room.size(), histogram(room.label, classes, file));
  j["offset"] = nullptr;  // the shift is not recorded in the file itself
  j["warnings"] = Json::array();
  j["warning_counts"] = Json::object();
  return j;
}

// `rows` parsed annotation rows (x y z r g b) as .npy rows: xyz - lo, each colour as s3dis_channel
// gives it (the parser kept only 0..255), then the label.
void room_rows(const float* v, int64_t rows, const float lo[3], float label, float* out) {
#if defined(__SSE2__)
  const __m128 shift = _mm_setr_ps(lo[0], lo[1], lo[2], 0.0f);
  const __m128 half = _mm_set1_ps(0.5f);
  const __m128 tail = _mm_set1_ps(label);
  for (int64_t j = 0; j < rows; ++j, v += 6, out += 7) {
    const __m128 xyzr = _mm_loadu_ps(v), zrgb = _mm_loadu_ps(v + 2);
    const __m128 moved = _mm_sub_ps(xyzr, shift);
    const __m128 channels = _mm_cvtepi32_ps(_mm_cvttps_epi32(_mm_add_ps(zrgb, half)));  // z's lane unused
    // [x y z] moved, then r g b rounded, then the label (the two stores overlap on r).
    const __m128 zr = _mm_shuffle_ps(moved, channels, _MM_SHUFFLE(1, 1, 2, 2));
    _mm_storeu_ps(out, _mm_shuffle_ps(moved, zr, _MM_SHUFFLE(2, 0, 1, 0)));
    const __m128 bl = _mm_shuffle_ps(channels, tail, _MM_SHUFFLE(0, 0, 3, 3));
    _mm_storeu_ps(out + 3, _mm_shuffle_ps(channels, bl, _MM_SHUFFLE(2, 0, 2, 1)));
  }
#else
  for (int64_t j = 0; j < rows; ++j, v += 6, out += 7) {
    for (int c = 0; c < 3; ++c) out[c] = v[c] - lo[c];
    for (int c = 0; c < 3; ++c) out[3 + c] = s3dis_channel(v[3 + c]);
    out[6] = label;
  }
#endif
}

RoomResult prepare_room(const S3disRoomEntry& e, const std::string& out_dir, const ClassMap& classes,
                        const PrepareOptions& o, const Json* old, BackgroundCommits& commits) {
  RoomResult res;
  const std::string file = (fs::path(out_dir) / (e.name() + ".npy")).string();
  std::error_code ec;
  if (!o.overwrite && fs::exists(file, ec)) {
    try {
      res.entry = kept_entry(e, file, old, classes.num_classes());
      res.kept = true;
      return res;
    } catch (const Error& err) {
      log::warn("{}: the existing file cannot be used ({}); preparing the room again", file, err.what());
    }
  }
  S3disReadReport report;
  // The annotation files' numbers go straight into the .npy rows: no Room in between, so one copy
  // of the room less in memory (the speed measured level, README "Benchmarks").
  const S3disRoomTables room = read_s3dis_tables(e, classes, &report);
  // PointNet's collect_indoor3d_data: the room's minimum corner becomes the origin.
  float lo[3] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
                 std::numeric_limits<float>::max()};
  std::vector<int64_t> hist(static_cast<size_t>(classes.num_classes()), 0);
  std::vector<int64_t> first_row;  // per table: its first row in the room
  for (size_t k = 0; k < room.tables.size(); ++k) {
    const NumericTable& t = room.tables[k];
    first_row.push_back(k == 0 ? 0 : first_row.back() + room.tables[k - 1].rows);
    for (int64_t i = 0; i < t.rows; ++i)
      for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], t.values[static_cast<size_t>(6 * i + c)]);
    hist[static_cast<size_t>(room.labels[k])] += t.rows;
  }
  const int64_t n = room.total;
  write_npy_rows(
      file, n, 7,
      [&](int64_t first, int64_t count, float* out) {
        // From the table holding row `first` on, a table's run of rows at a time.
        size_t k =
            static_cast<size_t>(std::upper_bound(first_row.begin(), first_row.end(), first) - first_row.begin()) - 1;
        for (int64_t i = first; i < first + count; ++k) {
          const int64_t from = i - first_row[k];
          const int64_t run = std::min(room.tables[k].rows - from, first + count - i);
          const float* v = room.tables[k].values.data() + 6 * from;
          const auto label = static_cast<float>(room.labels[k]);
          room_rows(v, run, lo, label, out);
          out += 7 * run;
          i += run;
        }
      },
      &commits);
  res.entry = entry_for(e, n, hist);
  res.entry["offset"] = {lo[0], lo[1], lo[2]};
  res.entry["warnings"] = report.warnings;
  res.entry["warning_counts"] = report.counts;
  res.counts = report.counts;
  return res;
}

// A run killed while writing leaves "<file>.tmp.<pid>" beside the file (core/atomic_file.h):
// never taken for a room (the name does not end in .npy), it is removed once its writer is gone.
void remove_stale_temp_files(const std::string& out_dir, const std::vector<S3disRoomEntry>& rooms) {
  std::set<std::string> ours = {kManifest};
  for (const auto& e : rooms) ours.insert(e.name() + ".npy");
  std::error_code ec;
  for (fs::directory_iterator it(out_dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string f = it->path().filename().string();
    const size_t at = f.rfind(".tmp.");
    if (at == std::string::npos || ours.count(f.substr(0, at)) == 0) continue;
    const std::string digits = f.substr(at + 5);
    if (digits.empty() || digits.size() > 9 ||
        !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    const pid_t pid = static_cast<pid_t>(std::stol(digits));
    if (pid <= 0 || pid == ::getpid() || ::kill(pid, 0) == 0 || errno != ESRCH) continue;  // writer may be alive
    std::error_code rm;
    if (fs::remove(it->path(), rm)) log::info("{}: removed, left by an interrupted run", it->path().string());
  }
}

// What an earlier run's manifest holds: its entries by room name, and its classes.
struct OldManifest {
  std::map<std::string, Json> entries;
  std::vector<std::string> classes;
};

// Entries of an earlier run, to keep for rooms that are already written (none when unreadable).
OldManifest read_old_manifest(const std::string& manifest_path) {
  OldManifest old;
  std::error_code ec;
  if (!fs::exists(manifest_path, ec)) return old;
  try {
    const Json m = load_json(manifest_path);
    if (json_value(m, "format", "") == kFormat) {
      old.classes = m.at("classes").get<std::vector<std::string>>();
      for (const auto& r : json_value(m, "rooms", Json::array())) old.entries[r.at("name").get<std::string>()] = r;
    }
  } catch (const std::exception& e) {
    log::warn("{}: ignoring the old manifest ({})", manifest_path, e.what());
    old.entries.clear();
    old.classes.clear();
  }
  return old;
}

// Every room prepared in parallel; a room that fails says why in its result. The rooms' waits for
// the disk run on a committer thread while the next rooms are parsed; all are on disk on return.
std::vector<RoomResult> prepare_rooms(const std::vector<S3disRoomEntry>& rooms, const std::string& out_dir,
                                      const ClassMap& classes, const PrepareOptions& o,
                                      const std::map<std::string, Json>& old_entries) {
  std::vector<RoomResult> results(rooms.size());
  BackgroundCommits commits;
  ProgressBar bar(static_cast<int64_t>(rooms.size()), "prepare", "rooms");
  parallel_for(static_cast<int64_t>(rooms.size()), o.threads, [&](int64_t i) {
    const auto& e = rooms[static_cast<size_t>(i)];
    auto& res = results[static_cast<size_t>(i)];
    const auto it = old_entries.find(e.name());
    try {
      res = prepare_room(e, out_dir, classes, o, it == old_entries.end() ? nullptr : &it->second, commits);
    } catch (const std::exception& err) {
      res.error = err.what();
      log::warn("{}: failed: {}", e.name(), err.what());
    }
    bar.advance(1, e.name());
  });
  commits.finish();
  return results;
}

// The manifest of the rooms' results; adds their points, counts and failures to the report.
Json manifest_of(const std::string& s3dis_root, const ClassMap& classes, const std::vector<S3disRoomEntry>& rooms,
                 std::vector<RoomResult>& results, PrepareReport& report) {
  Json m;
  m["format"] = kFormat;
  m["version"] = 1;
  m["source"] = fs::absolute(s3dis_root).lexically_normal().string();
  m["layout"] = "float32 [P,7]: x y z r g b label; xyz shifted so that the room's minimum corner is 0";
  m["classes"] = classes.names();
  Json room_list = Json::array(), failed = Json::array();
  std::map<int, std::pair<int64_t, int64_t>> areas;  // area → rooms, points
  std::vector<int64_t> class_points(static_cast<size_t>(classes.num_classes()), 0);
  std::map<std::string, int64_t> all_counts;
  for (size_t i = 0; i < rooms.size(); ++i) {
    auto& r = results[i];
    if (!r.error.empty()) {
      report.failed.push_back(rooms[i].name() + ": " + r.error);
      failed.push_back({{"name", rooms[i].name()}, {"error", r.error}});
      continue;
    }
    const int64_t pts = r.entry["points"].get<int64_t>();
    report.points += pts;
    (r.kept ? report.kept : report.written) += 1;
    auto& a = areas[rooms[i].area];
    a.first += 1;
    a.second += pts;
    const auto hist = r.entry["class_points"].get<std::vector<int64_t>>();
    for (size_t c = 0; c < class_points.size() && c < hist.size(); ++c) class_points[c] += hist[c];
    for (const auto& [k, v] : r.counts) report.warning_counts[k] += v;
    if (r.entry.contains("warning_counts"))
      for (const auto& [k, v] : r.entry["warning_counts"].items())
        if (v.is_number_integer()) all_counts[k] += v.get<int64_t>();  // kept entries come from disk
    room_list.push_back(std::move(r.entry));
  }
  Json area_list = Json::array();
  for (const auto& [area, rp] : areas)
    area_list.push_back({{"area", area}, {"rooms", rp.first}, {"points", rp.second}});
  m["areas"] = area_list;
  m["rooms"] = room_list;
  m["failed"] = failed;
  m["totals"] = {{"rooms", room_list.size()},
                 {"points", report.points},
                 {"class_points", class_points},
                 {"warnings", all_counts},
                 {"failed", failed.size()}};
  return m;
}

}  // namespace

PrepareReport prepare_s3dis(const std::string& s3dis_root, const std::string& out_dir, const PrepareOptions& o) {
  const ClassMap classes = ClassMap::load_or_default(o.class_map);
  const std::vector<S3disRoomEntry> rooms = list_s3dis_rooms(s3dis_root);
  ensure_directory(out_dir);
  remove_stale_temp_files(out_dir, rooms);
  const std::string manifest_path = (fs::path(out_dir) / kManifest).string();
  const OldManifest old = read_old_manifest(manifest_path);
  PM_CHECK(o.overwrite || old.classes.empty() || old.classes == classes.names(), out_dir,
           ": expected a folder prepared with the classes [", join_words(classes.names()), "], got one prepared with [",
           join_words(old.classes), "]; use --overwrite or another --out folder");
  std::vector<RoomResult> results = prepare_rooms(rooms, out_dir, classes, o, old.entries);
  PrepareReport report;
  report.rooms = static_cast<int64_t>(rooms.size());
  report.manifest_path = manifest_path;
  save_json(manifest_path, manifest_of(s3dis_root, classes, rooms, results, report));
  return report;
}

Json load_manifest(const std::string& out_dir) {
  const std::string path = (fs::path(out_dir) / kManifest).string();
  std::error_code ec;
  PM_CHECK(fs::exists(path, ec), out_dir, ": expected a prepared folder with ", kManifest,
           ", got none; run `pointmaml prepare --s3dis DIR --out ", out_dir, "`");
  Json m = load_json(path);
  PM_CHECK(m.is_object() && json_value(m, "format", "") == kFormat && m.contains("rooms") && m.contains("classes"),
           path, ": expected a manifest written by `pointmaml prepare` (format ", kFormat, "), got another JSON file");
  return m;
}

}  // namespace pointmaml
