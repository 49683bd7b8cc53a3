// pointmaml info FILE: what a point-cloud file holds (format, header, count, bounds, labels), and
// which way is up in it (data/levelling.h).
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "pointmaml/cli/command.h"
#include "pointmaml/core/check.h"
#include "pointmaml/data/levelling.h"
#include "pointmaml/io/cloud_io.h"

namespace {

struct Opts {
  std::string file, format = "auto";
  pointmaml::CloudReadOptions read;
};

void run(Opts o) {
  o.read.format = pointmaml::parse_cloud_format(o.format);
  const std::filesystem::path p(o.file);
  std::string ext = p.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  std::error_code ec;
  PM_CHECK(std::filesystem::exists(p, ec), o.file, ": no such file");
  PM_CHECK(!std::filesystem::is_directory(p, ec), o.file, ": expected a file, got a directory");
  // Block files and dataset manifests are not point clouds; their own commands describe them.
  if (ext == ".h5" || ext == ".hdf5") {
    std::printf(
        "%s: an HDF5 file (PointNet blocks: data [B,P,9], label [B,P]), not a point cloud; "
        "see `pointmaml blocks --help`\n",
        o.file.c_str());
    return;
  }
  if (p.filename() == "manifest.json" || ext == ".json") {
    std::printf("%s: a JSON file (dataset manifest or config), not a point cloud\n", o.file.c_str());
    return;
  }
  pointmaml::Room room;
  std::printf("%s", pointmaml::describe_cloud(o.file, o.read, &room).c_str());
  // Which way is up, as segment, site-eval, suggest-blocks and label will see it (--up auto).
  if (room.size() > 0)
    std::printf("  up (--up auto): %s\n", pointmaml::find_levelling(room, pointmaml::UpAxis::kAuto).why.c_str());
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("FILE", o->file, "point cloud (.npy .ply .pcd .txt .xyz .csv .pts .bin)")->required();
  app.add_option("--format", o->format, pointmaml::kCloudFormatHelp)->capture_default_str();
  app.add_option("--label-column", o->read.label_column, "text: 0-based column holding the label")
      ->capture_default_str();
  app.add_option("--labels", o->read.labels_path, "per-point labels from another file (.bin int64, .label, .txt)");
  app.add_option("--bin-columns", o->read.bin_columns, ".bin: float32 values per point")->capture_default_str();
  app.add_flag("--mosd-two-class", o->read.mosd_two_class, "pcd: map mOSD labels to 0 table / 1 object")
      ->capture_default_str();
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("info", "describe a point-cloud file: format, header, points, bounds, labels",
                                    setup);

}  // namespace
