#pragma once
// `pointmaml prepare`: the raw S3DIS release → one float32 [P,7] .npy per room (PointNet's
// collect_indoor3d_data layout: x y z r g b label, xyz shifted so the room's minimum corner is 0)
// plus <out>/manifest.json. Resumable: rooms whose .npy exists are kept (files are atomic).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "pointmaml/core/config.h"

namespace pointmaml {

struct PrepareOptions {
  int threads = 0;         // rooms read in parallel (0: all cores)
  std::string class_map;   // class-map file; empty: S3DIS's 13 classes, unknown names → clutter
  bool overwrite = false;  // rewrite rooms whose .npy already exists
};

struct PrepareReport {
  int64_t rooms = 0;                              // rooms found
  int64_t written = 0;                            // rooms read and written now
  int64_t kept = 0;                               // rooms already prepared by an earlier run
  int64_t points = 0;                             // points of all prepared rooms
  std::map<std::string, int64_t> warning_counts;  // kind → count, of the rooms read now
  std::vector<std::string> failed;                // "Area_1_office_1: <error>"
  std::string manifest_path;
};

/// Prepares every room of `s3dis_root` into `out_dir` (see list_s3dis_rooms for the accepted
/// layouts). A room that fails is reported in PrepareReport::failed and the manifest, and the
/// others go on. Temp files left by a killed run (`<room>.npy.tmp.<pid>` of a process that is
/// gone) are removed. Error when out_dir is a file, no rooms are found, the class map is bad, or
/// out_dir was prepared with other classes (unless overwrite).
PrepareReport prepare_s3dis(const std::string& s3dis_root, const std::string& out_dir,
                            const PrepareOptions& options = {});

/// The manifest.json of a prepared folder; Error when it is missing or not a prepare manifest.
Json load_manifest(const std::string& out_dir);

}  // namespace pointmaml
