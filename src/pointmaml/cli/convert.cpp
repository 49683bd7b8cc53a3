// pointmaml convert IN OUT: any supported point-cloud format to any other, by extension.
#include <memory>
#include <string>

#include "pointmaml/cli/command.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/io/class_map.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/las.h"

namespace {

struct Opts {
  std::string in, out;
  pointmaml::CloudReadOptions read;
  pointmaml::CloudWriteOptions write;
  std::string las_version;  // "1.0".."1.4"; empty: 1.2, or the input's for LAS to LAS
  std::string format = "auto", class_map;
};

void run(Opts o) {
  using namespace pointmaml;
  if (!o.las_version.empty()) {
    PM_CHECK(o.las_version.size() == 3 && o.las_version.rfind("1.", 0) == 0 && o.las_version[2] >= '0' &&
                 o.las_version[2] <= '4',
             "convert --las-version: expected 1.0, 1.1, 1.2, 1.3 or 1.4, got \"", o.las_version, "\"");
    o.write.las_version_minor = o.las_version[2] - '0';
  }
  o.read.format = parse_cloud_format(o.format);
  const CloudFormat in_format = o.read.format == CloudFormat::kAuto ? cloud_format_of(o.in) : o.read.format;
  const bool las_to_las = in_format == CloudFormat::kLas && cloud_format_of(o.out) == CloudFormat::kLas &&
                          o.read.labels_path.empty() && o.class_map.empty();
  if (las_to_las) {
    // Every field, VLR and EVLR kept (a Room holds only xyz, colour and class).
    LasReadOptions r;
    r.all_fields = true;
    r.keep_vlr_data = true;
    const LasCloud c = read_las(o.in, r);
    LasWriteOptions w;
    w.version_minor = o.las_version.empty() ? c.header.version_minor : o.write.las_version_minor;
    w.point_format = o.write.las_point_format >= 0 ? o.write.las_point_format : c.header.point_format;
    w.scale = c.header.scale;
    write_las(o.out, c, w);
    log::info("wrote {}: {} points, LAS 1.{} point format {}, every field kept", o.out, c.points.size(),
              w.version_minor, w.point_format);
    return;
  }
  Room room = read_cloud(o.in, o.read);
  if (!o.class_map.empty()) {
    PM_CHECK(room.has_label(), "convert --class-map: ", o.in, " has no labels to map (text input: --label-column)");
    apply_class_map(room, ClassMap::load(o.class_map));
  }
  write_cloud(o.out, room, o.write);
  log::info("wrote {}: {} points{}{}", o.out, room.size(), room.has_rgb() ? ", colour" : "",
            room.has_label()
                ? (room.class_names.empty() ? ", labels"
                                            : ", labels (" + std::to_string(room.class_names.size()) + " classes)")
                : "");
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("IN", o->in, "input cloud (.npy .ply .pcd .txt .xyz .csv .pts .bin .las .e57)")->required();
  app.add_option("OUT", o->out, "output cloud, format by extension (.npy .ply .pcd .txt .xyz .csv .pts .bin .las)")
      ->required();
  app.add_option("--label-column", o->read.label_column,
                 "text input: 0-based column holding the label (-1: 7th of 7 columns, 4th of 4)")
      ->capture_default_str();
  app.add_option("--format", o->format, pointmaml::kCloudFormatHelp)->capture_default_str();
  app.add_option("--class-map", o->class_map,
                 "map the label values to classes by name (e.g. configs/classes/oakland.classes for Oakland's codes); "
                 "the class names travel in the output's header and sidecar");
  app.add_option("--labels", o->read.labels_path, "per-point labels from another file (.bin int64, .label, .txt)");
  app.add_option("--bin-columns", o->read.bin_columns, ".bin input: float32 values per point (6: x y z r g b)")
      ->capture_default_str();
  app.add_flag("--skip-bad-lines", o->read.skip_bad_lines, "text input: skip malformed lines with a warning")
      ->capture_default_str();
  app.add_flag("--mosd-two-class", o->read.mosd_two_class,
               "pcd input: map mOSD labels to 0 table / 1 object (drops points labelled 0)")
      ->capture_default_str();
  app.add_option("--las-version", o->las_version, "las output: 1.0 .. 1.4 (default 1.2; LAS to LAS: the input's)");
  app.add_option("--las-format", o->write.las_point_format,
                 "las output: point data format 0..10 (6-10 need 1.4; default 3 with colour, 1 without; LAS to LAS: "
                 "the input's)")
      ->capture_default_str();
  app.add_flag("--ascii", o->write.ascii, "ply/pcd output: text body instead of binary")->capture_default_str();
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("convert",
                                    "convert a point cloud between npy, ply, pcd, text, bin and las (e57: read only)",
                                    setup);

}  // namespace
