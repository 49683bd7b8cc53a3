// pointmaml blocks: prepared rooms → 1 m blocks in PointNet's h5 layout (one file, or one per
// area).
#include "pointmaml/data/blocks.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pointmaml/cli/command.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/core/progress.h"
#include "pointmaml/core/thread_pool.h"
#include "pointmaml/data/block_store.h"
#include "pointmaml/data/class_index.h"
#include "pointmaml/data/protocols.h"
#include "pointmaml/io/class_map.h"
#include "pointmaml/io/cloud_io.h"

namespace fs = std::filesystem;

namespace {

struct Opts {
  std::vector<std::string> rooms;
  std::string out;
  std::string prepared;
  std::string out_dir;
  std::string area;
  std::string features = pointmaml::feature_mode_name(pointmaml::BlockOptions{}.features);
  std::string padding = pointmaml::padding_name(pointmaml::BlockOptions{}.padding);
  std::string class_map;
  pointmaml::BlockOptions blocks;
  pointmaml::ClassIndexOptions index{pointmaml::ClassIndexOptions{}.min_fraction, -1};  // -1: as the experiments
};

// "Area_6" or "6" → 6.
int parse_area(const std::string& s) {
  using namespace pointmaml;
  int a = area_of_room(s + "_");
  if (a < 0 && !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char ch) { return ch >= '0' && ch <= '9'; }))
    a = std::stoi(s);
  PM_CHECK(a >= 0, "--area: expected Area_<n> or <n>, got '", s, "'");
  return a;
}

// Room files: each argument a file, or a folder whose *.npy files are taken (sorted by name).
std::vector<std::string> room_files(const std::vector<std::string>& args, int area) {
  using namespace pointmaml;
  std::vector<std::string> files;
  for (const auto& arg : args) {
    std::error_code ec;
    if (fs::is_directory(arg, ec)) {
      std::vector<std::string> found;
      for (const auto& e : fs::directory_iterator(arg)) {
        if (e.is_regular_file() && e.path().extension() == ".npy") found.push_back(e.path().string());
      }
      std::sort(found.begin(), found.end());
      PM_CHECK(!found.empty(), arg, ": expected prepared rooms (*.npy from `pointmaml prepare`), found none");
      files.insert(files.end(), found.begin(), found.end());
    } else {
      PM_CHECK(fs::is_regular_file(arg, ec), arg, ": expected a room file or a folder of rooms, got ",
               fs::exists(arg, ec) ? "something else" : "no such file");
      files.push_back(arg);
    }
  }
  if (area >= 0) {
    std::vector<std::string> kept;
    for (const auto& f : files) {
      if (area_of_room(fs::path(f).stem().string()) == area) kept.push_back(f);
    }
    PM_CHECK(!kept.empty(), "--area ", area, ": expected rooms named Area_", area, "_*, found none among ",
             files.size(), " files");
    files = kept;
  }
  return files;
}

// Blocks of every room, in file order (parallel over rooms; the result does not depend on threads).
pointmaml::BlockSet block_rooms(const std::vector<std::string>& files, const pointmaml::BlockOptions& options,
                                const std::string& label) {
  using namespace pointmaml;
  std::vector<BlockSet> per_room(files.size());
  ProgressBar bar(static_cast<int64_t>(files.size()), label, "rooms");
  parallel_for(static_cast<int64_t>(files.size()), cli::global().threads, [&](int64_t i) {
    const std::string& file = files[static_cast<size_t>(i)];
    Room room = read_cloud(file);
    if (room.name.empty()) room.name = fs::path(file).stem().string();
    if (!room.has_label()) log::warn("{}: no labels; its points get label {} (unlabelled)", file, int(kUnlabeled));
    per_room[static_cast<size_t>(i)] = make_blocks(room, options);
    bar.advance(1, room.name);
  });
  bar.finish();
  BlockSet all;
  all.points = options.points;
  all.features = options.features;
  all.block_size = options.block_size;
  all.stride = options.stride;
  size_t total = 0;
  for (const auto& b : per_room) total += b.label.size();
  all.data.reserve(total * kFeatureDim);
  all.label.reserve(total);
  all.point_index.reserve(total);
  for (auto& b : per_room) {
    append_blocks(all, b);
    b = BlockSet();  // keep the peak near one copy of the blocks
  }
  return all;
}

void check_some_blocks(const pointmaml::BlockSet& blocks, size_t rooms, const pointmaml::BlockOptions& o) {
  PM_CHECK(blocks.size() > 0, "blocks: expected at least one block from ", rooms, " rooms, got none: no ", o.block_size,
           " m block holds --min-points ", o.min_points, " points; lower --min-points");
}

void print_class_table(const pointmaml::BlockSet& blocks, const std::vector<std::string>& names,
                       const pointmaml::ClassIndexOptions& options) {
  using namespace pointmaml;
  const int c = static_cast<int>(names.size());
  // Blocks holding any point of a class, beside those that count for episodes.
  const ClassIndex any = build_class_index(blocks, c, {0.0, 0});
  ClassIndexOptions counted = options;
  // By default the rule the experiments apply to these blocks (class_index_options: 100 points scaled to P).
  if (options.min_points < 0) counted.min_points = class_index_options(blocks.points).min_points;
  if (std::max(counted.min_fraction * blocks.points, double(counted.min_points)) > blocks.points) {
    log::warn("blocks: --min-class-points {} exceeds the {} points per block; the table uses {}", counted.min_points,
              blocks.points, blocks.points);
    counted.min_points = blocks.points;
  }
  const ClassIndex index = build_class_index(blocks, c, counted);
  std::printf("%-12s %10s %12s %14s\n", "class", "blocks", "episode-able", "points");
  for (int k = 0; k < c; ++k) {
    std::printf("%-12s %10lld %12lld %14lld\n", names[static_cast<size_t>(k)].c_str(),
                static_cast<long long>(any.block_count(k)), static_cast<long long>(index.block_count(k)),
                static_cast<long long>(any.point_counts[static_cast<size_t>(k)]));
  }
  std::printf("(episode-able: at least %.0f points of the class in the block)\n", index.threshold);
}

void run(const Opts& o) {
  using namespace pointmaml;
  BlockOptions options = o.blocks;
  options.features = parse_feature_mode(o.features);
  options.padding = parse_padding(o.padding);
  validate(options);
  const ClassMap classes = ClassMap::load_or_default(o.class_map);
  const bool single = !o.rooms.empty();
  PM_CHECK(single != !o.prepared.empty(), "blocks: expected either --rooms with --out, or --prepared with --out-dir");
  if (single) {
    PM_CHECK(!o.out.empty() && o.out_dir.empty(), "blocks --rooms: expected --out FILE.h5 (not --out-dir)");
    const auto files = room_files(o.rooms, o.area.empty() ? -1 : parse_area(o.area));
    const BlockSet blocks = block_rooms(files, options, "blocks");
    check_some_blocks(blocks, files.size(), options);
    save_blocks(o.out, blocks);
    log::info("wrote {}: {} blocks of {} points from {} rooms", o.out, blocks.size(), blocks.points, files.size());
    print_class_table(blocks, classes.names(), o.index);
    return;
  }
  PM_CHECK(!o.out_dir.empty() && o.out.empty(), "blocks --prepared: expected --out-dir DIR (not --out)");
  PM_CHECK(o.area.empty(), "blocks --prepared: --area is for --rooms; --prepared writes every area");
  const auto files = room_files({o.prepared}, -1);
  std::map<int, std::vector<std::string>> by_area;
  for (const auto& f : files) {
    const int a = area_of_room(fs::path(f).stem().string());
    if (a < 0) {
      log::warn("{}: not named Area_<n>_*; skipped", f);
      continue;
    }
    by_area[a].push_back(f);
  }
  PM_CHECK(!by_area.empty(), o.prepared, ": expected rooms named Area_<n>_*.npy, found none");
  ensure_directory(o.out_dir);
  for (const auto& [area, area_files] : by_area) {
    const std::string out = (fs::path(o.out_dir) / ("Area_" + std::to_string(area) + ".h5")).string();
    const BlockSet blocks = block_rooms(area_files, options, "Area_" + std::to_string(area));
    check_some_blocks(blocks, area_files.size(), options);
    save_blocks(out, blocks);
    log::info("wrote {}: {} blocks of {} points from {} rooms", out, blocks.size(), blocks.points, area_files.size());
    std::printf("Area_%d\n", area);
    print_class_table(blocks, classes.names(), o.index);
  }
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("--rooms", o->rooms, "room files or folders of prepared rooms (*.npy)");
  app.add_option("--out", o->out, "output block file (.h5), with --rooms");
  app.add_option("--area", o->area, "with --rooms: only this area's rooms (Area_6 or 6)");
  app.add_option("--prepared", o->prepared, "folder of prepared rooms: one block file per area");
  app.add_option("--out-dir", o->out_dir, "with --prepared: folder for Area_<n>.h5");
  app.add_option("--block-size", o->blocks.block_size, "block side in metres")->capture_default_str();
  app.add_option("--stride", o->blocks.stride, "metres between blocks (PointNet: 0.5 train, 1.0 test)")
      ->capture_default_str();
  app.add_option("--points", o->blocks.points, "points per block")->capture_default_str();
  app.add_option("--min-points", o->blocks.min_points, "drop blocks with fewer points")->capture_default_str();
  app.add_option(
         "--features", o->features,
         "pointnet | normalized (attMPTI's block-normalised xyz) | xyzrgb (COSeg's 6-d input) | geometry (block-local "
         "xyz, rgb, local linearity, planarity and |n_z|)")
      ->capture_default_str();
  app.add_option("--voxel", o->blocks.voxel, "metres: keep one random point per voxel first (COSeg: 0.02; 0: none)")
      ->capture_default_str();
  app.add_option("--padding", o->padding,
                 "blocks with fewer points: repeat (PointNet) | ignored (COSeg: repeats are not points)")
      ->capture_default_str();
  app.add_option("--seed", o->blocks.seed, "seed of the point sampling")->capture_default_str();
  app.add_option("--class-map", o->class_map, "class-map file (default: S3DIS's 13 classes)");
  app.add_option("--min-fraction", o->index.min_fraction, "table: fraction of a block a class needs to count")
      ->capture_default_str();
  app.add_option("--min-class-points", o->index.min_points,
                 "table: points of a class a block needs to count (default: as the experiments, 100 scaled by "
                 "points/2048)");
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("blocks", "cut prepared rooms into 1 m blocks (PointNet h5 layout)", setup);

}  // namespace
