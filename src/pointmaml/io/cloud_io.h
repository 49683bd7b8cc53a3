#pragma once
// One entry point for every point-cloud file format: pick the reader/writer by extension.
#include <string>
#include <vector>

#include "pointmaml/io/room.h"

namespace pointmaml {

enum class CloudFormat { kAuto, kNpy, kPly, kPcd, kText, kBin, kLas, kE57 };

/// "npy", "ply", "pcd", "text", "bin", "las", "e57" ("auto" for kAuto).
std::string cloud_format_name(CloudFormat format);
/// Inverse of cloud_format_name; Error listing the valid names.
CloudFormat parse_cloud_format(const std::string& name);
/// The help line of the commands' --format.
constexpr const char* kCloudFormatHelp =
    "input format when the extension does not say (auto npy ply pcd text bin las e57)";
/// By extension (case-insensitive): .npy .ply .pcd .txt .xyz .csv .pts .bin .las .laz .e57; Error
/// listing them (.laz is LAS whose reader refuses compressed files with the command that decompresses).
CloudFormat cloud_format_of(const std::string& path);

struct CloudReadOptions {
  CloudFormat format = CloudFormat::kAuto;   // kAuto: by extension
  int label_column = -1;                     // text: 0-based label column; -1: by column count (see TextReadOptions)
  std::string labels_path;                   // per-point labels from another file (.bin int64, .label, .txt)
  int bin_columns = 6;                       // .bin: float32 values per point (6: x y z r g b)
  bool skip_bad_lines = false;               // text: skip malformed lines with a warning
  bool mosd_two_class = false;               // pcd: mOSD labels → 0 table, 1 object
  bool drop_non_finite = true;               // drop points with NaN/Inf coordinates, with a warning
  std::vector<float>* confidence = nullptr;  // ply: receives the per-point `confidence` ([P], kept
                                             // with the points); cleared for files without one
};

/// Reads any supported cloud; room.name = the file's stem; room.origin from the file (LAS, E57) or
/// from the sidecar "<path>.pointmaml.json" that write_cloud leaves beside a shifted cloud;
/// room.class_names from that sidecar, or for a prepared room (.npy) from the manifest beside it. Labels from
/// `labels_path` replace the file's own. Points with NaN/Inf coordinates are dropped with a warning giving the count;
/// coordinates beyond 1e6 (m) are kept but warned about (a wrong unit or a corrupt file).
// returns xyz: [P,3] float32, rgb: [P,3] uint8 or empty, label: [P] int32 or empty
Room read_cloud(const std::string& path, const CloudReadOptions& options = {});

struct CloudWriteOptions {
  CloudFormat format = CloudFormat::kAuto;         // kAuto: by extension
  bool ascii = false;                              // ply/pcd: text body instead of binary
  const std::vector<float>* confidence = nullptr;  // ply only: [P] per-point confidence
  int las_version_minor = 2;                       // las: LAS 1.<minor>
  int las_point_format = -1;                       // las: 0..10; -1: 3 with colour, 1 without (7 / 6 in LAS 1.4)
};

/// Writes by extension: .npy ([P,7] float32), .ply, .pcd, .txt/.xyz/.pts (spaces), .csv (commas),
/// .bin (x y z r g b float32), .las (LAS 1.2 format 3, or 1 without colour; labels as classification).
/// Atomic; Error when the folder is a file or cannot be written, and for .e57 (read only). A room
/// with a non-zero origin (LAS keeps it in its own offset), class names or Room::sensor_frame gets
/// the sidecar "<path>.pointmaml.json": {"origin": [x, y, z], "class_names": [...], "sensor_frame":
/// true}; read_cloud reads all three back.
void write_cloud(const std::string& path, const Room& room, const CloudWriteOptions& options = {});

/// Multi-line human summary for `pointmaml info`: format, header fields, point count, bounds,
/// colour and labels, label histogram.
/// `read` (optional) gets the cloud as read_cloud reads it, so that a caller reads the file once.
std::string describe_cloud(const std::string& path, const CloudReadOptions& options = {}, Room* read = nullptr);

/// Sidecar of a written cloud (origin, class names): "<path>.pointmaml.json".
std::string cloud_sidecar_path(const std::string& path);

/// Removes points whose x, y or z is NaN/Inf (with their colour and label); returns how many.
int64_t drop_non_finite_points(Room& room);

}  // namespace pointmaml
