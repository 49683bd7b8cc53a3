// pointmaml convert IN OUT: any supported point-cloud format to any other, by extension.
#include <memory>
#include <string>

#include "pointmaml/cli/command.h"
#include "pointmaml/core/log.h"
#include "pointmaml/io/cloud_io.h"

namespace {

struct Opts {
  std::string in, out;
  pointmaml::CloudReadOptions read;
  pointmaml::CloudWriteOptions write;
};

void run(const Opts& o) {
  using namespace pointmaml;
  const Room room = read_cloud(o.in, o.read);
  write_cloud(o.out, room, o.write);
  log::info("wrote {}: {} points{}{}", o.out, room.size(), room.has_rgb() ? ", colour" : "",
            room.has_label() ? ", labels" : "");
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("IN", o->in, "input cloud (.npy .ply .pcd .txt .xyz .csv .pts .bin)")->required();
  app.add_option("OUT", o->out,
                 "output cloud, format by extension (.npy .ply .pcd .txt .xyz .csv .pts .bin)")
      ->required();
  app.add_option("--label-column", o->read.label_column,
                 "text input: 0-based column holding the label (-1: 7th of 7 columns, 4th of 4)")
      ->capture_default_str();
  app.add_option("--labels", o->read.labels_path,
                 "per-point labels from another file (.bin int64, .label, .txt)");
  app.add_option("--bin-columns", o->read.bin_columns,
                 ".bin input: float32 values per point (6: x y z r g b)")
      ->capture_default_str();
  app.add_flag("--skip-bad-lines", o->read.skip_bad_lines,
               "text input: skip malformed lines with a warning")
      ->capture_default_str();
  app.add_flag("--mosd-two-class", o->read.mosd_two_class,
               "pcd input: map mOSD labels to 0 table / 1 object (drops points labelled 0)")
      ->capture_default_str();
  app.add_flag("--ascii", o->write.ascii, "ply/pcd output: text body instead of binary")
      ->capture_default_str();
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("convert",
                                    "convert a point cloud between npy, ply, pcd, text, bin and las (e57: read only)",
                                    setup);

}  // namespace
