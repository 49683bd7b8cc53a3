#include "pointmaml/io/s3dis_reader.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <set>

#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/io/text_parse.h"

namespace fs = std::filesystem;

namespace pointmaml {
namespace {

const char* const kDatasetFolder = "Stanford3dDataset_v1.2_Aligned_Version";

bool all_digits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
}

// File names can hold control characters (macOS `Icon\r`): shown as \xNN.
std::string printable(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    }
  }
  return out;
}

// Natural order: digit runs compare as numbers, so office_2 < office_10.
bool natural_less(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i])) != 0;
    const bool db = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
    if (da && db) {
      size_t ei = i, ej = j;
      while (ei < a.size() && std::isdigit(static_cast<unsigned char>(a[ei]))) ++ei;
      while (ej < b.size() && std::isdigit(static_cast<unsigned char>(b[ej]))) ++ej;
      std::string na = a.substr(i, ei - i), nb = b.substr(j, ej - j);
      na.erase(0, std::min(na.find_first_not_of('0'), na.size()));
      nb.erase(0, std::min(nb.find_first_not_of('0'), nb.size()));
      if (na.size() != nb.size()) return na.size() < nb.size();
      if (na != nb) return na < nb;
      i = ei;
      j = ej;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

// Area number of a folder named Area_N, or -1.
int area_number(const std::string& name) {
  if (name.rfind("Area_", 0) != 0) return -1;
  const std::string digits = name.substr(5);
  if (!all_digits(digits) || digits.size() > 6) return -1;
  return std::stoi(digits);
}

bool has_areas(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (area_number(e.path().filename().string()) >= 0 && e.is_directory(ec)) return true;
  return false;
}

struct AnnotationFile {
  fs::path path;
  std::string stem;   // "wall_3" (a copy's original stem)
  std::string klass;  // "wall"
  bool copy = false;  // named like `wall_3 (1).txt`
};

void warn(S3disReadReport& r, const std::string& kind, const std::string& message, bool print = true) {
  ++r.counts[kind];
  r.warnings.push_back(message);
  if (print) log::warn("{}", message);
}

}  // namespace

std::string S3disRoomEntry::name() const { return cat("Area_", area, "_", room); }

void S3disReadReport::add(const S3disReadReport& other) {
  points += other.points;
  files += other.files;
  for (const auto& [k, v] : other.counts) counts[k] += v;
  warnings.insert(warnings.end(), other.warnings.begin(), other.warnings.end());
}

std::vector<S3disRoomEntry> list_s3dis_rooms(const std::string& root) {
  std::error_code ec;
  PM_CHECK(fs::exists(root, ec), root, ": no such folder; expected the S3DIS folder ", kDatasetFolder,
           " (or its parent)");
  PM_CHECK(fs::is_directory(root, ec), root, ": expected the S3DIS folder ", kDatasetFolder, ", got a file");
  fs::path base = root;
  if (!has_areas(base)) {
    const fs::path inner = base / kDatasetFolder;
    if (fs::is_directory(inner, ec) && has_areas(inner)) {
      base = inner;
    } else {
      std::vector<std::string> seen;
      for (const auto& e : fs::directory_iterator(base, ec)) {
        if (seen.size() == 8) {
          seen.push_back("...");
          break;
        }
        seen.push_back(printable(e.path().filename().string()));
      }
      std::string listing;
      for (const auto& s : seen) listing += (listing.empty() ? "" : ", ") + s;
      fail(cat(root, ": expected Area_1 ... Area_6 folders (S3DIS ", kDatasetFolder, ") here or in ", kDatasetFolder,
               "/, got ", seen.empty() ? std::string("an empty folder") : "[" + listing + "]"));
    }
  }
  std::vector<S3disRoomEntry> rooms;
  for (const auto& a : fs::directory_iterator(base, ec)) {
    const int area = area_number(a.path().filename().string());
    if (area < 0 || !a.is_directory(ec)) continue;
    for (const auto& r : fs::directory_iterator(a.path(), ec)) {
      const std::string name = r.path().filename().string();
      if (name.empty() || name[0] == '.' || !r.is_directory(ec)) continue;
      rooms.push_back({area, name, r.path().string()});
    }
  }
  std::sort(rooms.begin(), rooms.end(), [](const S3disRoomEntry& x, const S3disRoomEntry& y) {
    if (x.area != y.area) return x.area < y.area;
    return natural_less(x.room, y.room);
  });
  PM_CHECK(!rooms.empty(), base.string(), ": expected room folders inside the Area_N folders, got none");
  return rooms;
}

namespace {

// The Annotations folder's <class>_<index>.txt files (and their copies); warns of the others.
std::vector<AnnotationFile> list_annotation_files(const fs::path& ann, S3disReadReport& r) {
  std::error_code ec;
  std::vector<AnnotationFile> files;
  for (const auto& e : fs::directory_iterator(ann, ec)) {
    const std::string fname = e.path().filename().string();
    const std::string shown = cat(ann.string(), "/", printable(fname));
    if (!e.is_regular_file(ec)) {
      warn(r, "ignored_files", cat(shown, ": not a regular file; ignored"));
      continue;
    }
    if (fname.size() < 5 || fname.compare(fname.size() - 4, 4, ".txt") != 0) {
      warn(r, "ignored_files", cat(shown, ": not a .txt annotation file; ignored"));
      continue;
    }
    if (fname[0] == '.') {  // macOS metadata (._wall_1.txt) and hidden files
      warn(r, "ignored_files", cat(shown, ": a hidden/metadata file; ignored"));
      continue;
    }
    AnnotationFile f;
    f.path = e.path();
    f.stem = fname.substr(0, fname.size() - 4);
    // "wall_3 (1)": a copy made by a file manager.
    const auto paren = f.stem.rfind(" (");
    if (paren != std::string::npos && f.stem.back() == ')' &&
        all_digits(f.stem.substr(paren + 2, f.stem.size() - paren - 3))) {
      f.copy = true;
      f.stem.resize(paren);
    }
    const auto us = f.stem.rfind('_');
    if (us == std::string::npos || us == 0 || !all_digits(f.stem.substr(us + 1))) {
      warn(r, "ignored_files", cat(shown, ": expected a name <class>_<index>.txt; ignored"));
      continue;
    }
    f.klass = f.stem.substr(0, us);
    files.push_back(std::move(f));
  }
  return files;
}

// One file per stem: the original, or a copy where the original is missing.
std::vector<AnnotationFile> choose_annotation_files(const fs::path& ann, std::vector<AnnotationFile> files,
                                                    S3disReadReport& r) {
  // Originals first, so that a copy is only read when its original is missing.
  std::sort(files.begin(), files.end(), [](const AnnotationFile& a, const AnnotationFile& b) {
    if (a.stem != b.stem) return natural_less(a.stem, b.stem);
    if (a.copy != b.copy) return !a.copy;
    return a.path.filename().string() < b.path.filename().string();
  });
  std::vector<AnnotationFile> chosen;
  std::set<std::string> stems;
  for (auto& f : files) {
    const std::string shown = cat(ann.string(), "/", printable(f.path.filename().string()));
    if (stems.count(f.stem)) {
      warn(r, "duplicate_files", cat(shown, ": a copy of ", f.stem, ".txt; skipped"));
      continue;
    }
    if (f.copy)
      warn(r, "duplicate_files", cat(shown, ": a copy of ", f.stem, ".txt, which is missing; read in its place"));
    stems.insert(f.stem);
    chosen.push_back(std::move(f));
  }
  PM_CHECK(!chosen.empty(), ann.string(), ": expected <class>_<index>.txt annotation files, got none");
  return chosen;
}

// Each annotation file's points (x y z r g b) and its class index.
S3disRoomTables read_annotation_files(const std::vector<AnnotationFile>& chosen, const ClassMap& classes,
                                      S3disReadReport& r) {
  TextParseOptions opt;
  opt.columns = 6;
  opt.ranges = {{3, 0, 255}, {4, 0, 255}, {5, 0, 255}};
  S3disRoomTables out;
  std::set<std::string> unknown_seen;
  for (const auto& f : chosen) {
    bool unknown = false;
    int label = 0;
    try {
      label = classes.index_of(f.klass, &unknown);
    } catch (const Error& e) {
      fail(cat(f.path.string(), ": ", e.what()));
    }
    // The class map prints this once per name for the whole run; the report keeps it per room.
    if (unknown && unknown_seen.insert(f.klass).second)
      warn(r, "unknown_classes",
           cat(f.path.string(), ": class '", f.klass, "' mapped to ", classes.names()[static_cast<size_t>(label)]),
           false);
    TextParseReport tr;
    out.tables.push_back(parse_numeric_file(f.path.string(), opt, &tr));
    out.labels.push_back(label);
    out.total += out.tables.back().rows;
    if (tr.repaired) r.counts["repaired_lines"] += tr.repaired;
    if (tr.skipped) r.counts["skipped_lines"] += tr.skipped;
    r.warnings.insert(r.warnings.end(), tr.warnings.begin(), tr.warnings.end());
  }
  return out;
}

// The tables' rows as one room, each labelled with its file's class; the tables are released.
Room room_of(const std::string& name, S3disRoomTables& a) {
  Room room;
  room.name = name;
  room.xyz.resize(static_cast<size_t>(a.total) * 3);
  room.rgb.resize(static_cast<size_t>(a.total) * 3);
  room.label.resize(static_cast<size_t>(a.total));
  size_t at = 0;
  for (size_t k = 0; k < a.tables.size(); ++k) {
    NumericTable& t = a.tables[k];
    for (int64_t i = 0; i < t.rows; ++i, ++at) {
      const float* row = t.values.data() + i * 6;
      room.xyz[3 * at] = row[0];
      room.xyz[3 * at + 1] = row[1];
      room.xyz[3 * at + 2] = row[2];
      for (int c = 0; c < 3; ++c) room.rgb[3 * at + static_cast<size_t>(c)] = s3dis_channel(row[3 + c]);
      room.label[at] = a.labels[k];
    }
    t = NumericTable();  // release as we go: rooms reach 10^7 points
  }
  return room;
}

}  // namespace

S3disRoomTables read_s3dis_tables(const S3disRoomEntry& entry, const ClassMap& classes, S3disReadReport* report) {
  S3disReadReport r;
  const fs::path ann = fs::path(entry.dir) / "Annotations";
  std::error_code ec;
  PM_CHECK(fs::is_directory(ann, ec), ann.string(),
           ": expected the room's Annotations folder of <class>_<i>.txt files, got ",
           fs::exists(ann, ec) ? "a file" : "nothing");
  const std::vector<AnnotationFile> chosen = choose_annotation_files(ann, list_annotation_files(ann, r), r);
  S3disRoomTables tables = read_annotation_files(chosen, classes, r);
  r.points = tables.total;
  r.files = static_cast<int64_t>(chosen.size());
  if (report) report->add(r);
  return tables;
}

Room read_s3dis_room(const S3disRoomEntry& entry, const ClassMap& classes, S3disReadReport* report) {
  S3disRoomTables tables = read_s3dis_tables(entry, classes, report);
  return room_of(entry.name(), tables);
}

}  // namespace pointmaml
