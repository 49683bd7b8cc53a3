// pointmaml suggest-blocks SCAN --shots k: the k blocks of an unlabelled scan most worth labelling.
#include <fmt/format.h>

#include <cstdio>
#include <memory>

#include "pointmaml/cli/command.h"
#include "pointmaml/core/check.h"
#include "pointmaml/data/block_choice.h"
#include "pointmaml/data/levelling.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/viz/palette.h"

namespace {

using namespace pointmaml;

struct Opts {
  std::string scan, ply, up = "auto", format = "auto";
  int shots = 5, label_column = -1;
  BlockOptions blocks;
};

void run(const Opts& o) {
  CloudReadOptions read;
  read.format = parse_cloud_format(o.format);
  read.label_column = o.label_column;  // a text file's label column, read past (never used)
  Room room = read_cloud(o.scan, read);
  room.label.clear();  // never read: a scan's own codes (Oakland's 1400, …) are no classes to check
  // Levelled as segment --support levels it (the blocks are its blocks); the PLY keeps the file's frame.
  std::vector<float> file_xyz;
  const Levelling levelling = level_scan(room, parse_up_axis(o.up), o.scan, &file_xyz);
  BlockOptions bo = o.blocks;
  if (bo.block_size <= 0) {
    // As segment --support cuts a support: 1 m, grown on a sparse scan (data/blocks.h).
    std::string why;
    bo.block_size = block_size_for_density(room, 1.0, &why);
    if (!why.empty()) std::printf("suggest-blocks: %s\n", why.c_str());
  }
  const BlockSet candidates = support_candidates(room, bo);
  std::vector<double> coverage;
  const std::vector<int64_t> chosen = suggest_blocks(candidates, room, o.shots, &coverage);
  const std::vector<int32_t> member = points_in_blocks(room, candidates, chosen);
  std::vector<int64_t> count(chosen.size(), 0);
  std::vector<std::array<double, 4>> box(chosen.size(), {1e300, 1e300, -1e300, -1e300});
  for (size_t i = 0; i < member.size(); ++i) {
    if (member[i] < 0) continue;
    const size_t k = static_cast<size_t>(member[i]);
    ++count[k];
    const double x = room.xyz[3 * i] + room.origin[0], y = room.xyz[3 * i + 1] + room.origin[1];
    box[k] = {std::min(box[k][0], x), std::min(box[k][1], y), std::max(box[k][2], x), std::max(box[k][3], y)};
  }
  std::printf(
      "suggest-blocks: %d of the %lld blocks of %s (%.1f m, at least %d points), chosen from geometry and colour "
      "alone (labels are not read)\n",
      o.shots, static_cast<long long>(candidates.size()), o.scan.c_str(), bo.block_size,
      static_cast<int>(candidate_min_points(room, bo)));
  std::printf("%4s %6s %10s  %-40s %9s\n", "pick", "block", "points",
              levelling.rotated ? "x, y span (levelled coordinates, m)" : "x, y span (scan coordinates, m)",
              "coverage");
  for (size_t k = 0; k < chosen.size(); ++k)
    std::printf("%4zu %6lld %10lld  %-40s %8.1f%%\n", k + 1, static_cast<long long>(chosen[k]),
                static_cast<long long>(count[k]),
                fmt::format("[{:.2f}, {:.2f}] x [{:.2f}, {:.2f}]", box[k][0], box[k][2], box[k][1], box[k][3]).c_str(),
                100 * coverage[k]);
  std::printf("label these blocks, then: pointmaml segment --model M --input %s --support LABELLED --shots %d%s%s%s\n",
              o.scan.c_str(), o.shots, o.up == "auto" ? "" : (" --up " + o.up).c_str(),
              o.format == "auto" ? "" : (" --format " + o.format).c_str(),
              o.label_column < 0 ? "" : fmt::format(" --label-column {}", o.label_column).c_str());
  if (!o.ply.empty()) {
    // The suggested blocks in class colours (pick 1 = first colour), the rest of the scan grey.
    const std::vector<Rgb8>& pal = s3dis_palette();
    room.rgb.resize(static_cast<size_t>(room.size()) * 3);
    room.label.assign(static_cast<size_t>(room.size()), -1);
    room.class_names.clear();  // the labels written are block ids, not the scan's classes
    for (size_t i = 0; i < member.size(); ++i) {
      const bool in = member[i] >= 0;
      const Rgb8 c = in ? pal[static_cast<size_t>(member[i]) % pal.size()] : Rgb8{150, 150, 150};
      room.rgb[3 * i] = c.r;
      room.rgb[3 * i + 1] = c.g;
      room.rgb[3 * i + 2] = c.b;
      room.label[i] = in ? static_cast<int32_t>(chosen[static_cast<size_t>(member[i])]) : -1;
    }
    if (levelling.rotated) room.xyz = file_xyz;
    write_cloud(o.ply, room);
    std::printf("wrote %s: the suggested blocks coloured, label = block id (-1 elsewhere)\n", o.ply.c_str());
  }
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  o->blocks.points = 1024;   // the demo prior's points per block: segment --support then picks the same blocks
  o->blocks.block_size = 0;  // 0: 1 m, grown for a sparse scan as segment --support does
  app.add_option("SCAN", o->scan, "the unlabelled scan (any format pointmaml reads)")->required();
  app.add_option("--shots", o->shots, "k: blocks to label")->capture_default_str();
  app.add_option("--block-size", o->blocks.block_size,
                 "block size (m): the model's (default 1 m, doubled up to 8x while the scan's median block holds "
                 "fewer than 32 points, as segment --support cuts it)");
  app.add_option("--points", o->blocks.points, "points sampled per block to describe it: the model's")
      ->capture_default_str();
  app.add_option("--min-points", o->blocks.min_points,
                 "blocks with fewer points, or under 5% of the median block's, are not proposed")
      ->capture_default_str();
  app.add_option("--format", o->format, kCloudFormatHelp)->capture_default_str();
  app.add_option("--label-column", o->label_column,
                 "text scans: 0-based label column, skipped (the labels are never read)")
      ->capture_default_str();
  app.add_option("--up", o->up, kUpAxisHelp)->capture_default_str()->check(CLI::IsMember(up_axis_names()));
  app.add_option("--ply", o->ply, "write the scan as a PLY with the suggested blocks coloured");
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("suggest-blocks", "the k blocks of an unlabelled scan most worth labelling", setup);

}  // namespace
