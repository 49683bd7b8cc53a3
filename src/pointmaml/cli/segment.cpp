// pointmaml segment: label every point of a whole scan (optionally adapting first on labelled blocks).
#include <filesystem>

#include "pointmaml/cli/command.h"
#include "pointmaml/core/check.h"
#include "pointmaml/cli/label_file.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/log.h"
#include "pointmaml/eval/metrics.h"
#include "pointmaml/infer/segmenter.h"
#include "pointmaml/infer/site_adapt.h"
#include "pointmaml/io/class_map.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/las.h"
#include "pointmaml/model/device.h"
#include "pointmaml/viz/palette.h"
#include "pointmaml/viz/render.h"

namespace fs = std::filesystem;

namespace {

using namespace pointmaml;

struct Opts {
  std::string model, input, out, support, device = "auto";
  int shots = 5, steps = 20;
  double lr = 0.01;
  SegmentOptions seg;
  std::string features = "auto";
  uint64_t seed = 0;
  bool no_render = false;
};

void run(Opts o) {
  set_torch_threads(cli::global().threads);
  const at::Device device = parse_device(o.device);
  Checkpoint ck = load_checkpoint(o.model);
  const Room room = read_cloud(o.input);
  PM_CHECK(room.size() > 0, o.input, ": expected points to segment, got none");
  if (!room.has_rgb()) {
    log::warn("{}: the scan has no colour; the model was trained with rgb, which is set to 0 (black): expect lower accuracy",
              o.input);
  }
  if (!o.support.empty()) {
    const Room sroom = read_cloud(o.support);
    BlockOptions bo;
    bo.points = o.seg.points;
    bo.block_size = o.seg.block_size;
    const BlockSet support = select_support_blocks(sroom, bo, o.shots, {}, o.seed);
    AdaptOptions a{o.steps, o.lr};
    ck = adapt_to_site(ck, support, a, o.seed, device);
    log::info("segment: adapted on {} labelled blocks of {} ({} steps)", support.size(), o.support, o.steps);
  }
  if (o.features == "auto") {
    o.seg.features = parse_feature_mode(json_value(ck.features, "mode", std::string("pointnet")));
  } else {
    o.seg.features = parse_feature_mode(o.features);
  }
  const Params params = ck.params().to(device);
  Params running;
  if (ck.groups.count("running") != 0 && json_value(ck.state, "kind", "") == "supervised") {
    running = ck.groups.at("running").to(device);
    o.seg.use_running_stats = true;
  }
  const Segmentation s = segment_room(room, params, ck.arch, &running, o.seg, device);
  const std::vector<int32_t> to_class = head_to_class_ids(ck.class_names);
  Room out = room;
  out.label.resize(static_cast<size_t>(room.size()));
  for (size_t i = 0; i < out.label.size(); ++i) out.label[i] = to_class[static_cast<size_t>(s.label[i])];
  // Class colours: the PLY opens in CloudCompare/MeshLab coloured by class.
  const auto palette = palette_for(ck.class_names);
  out.rgb.resize(static_cast<size_t>(room.size()) * 3);
  for (size_t i = 0; i < out.label.size(); ++i) {
    const Rgb8 c = class_color(palette, s.label[i]);
    out.rgb[i * 3] = c.r;
    out.rgb[i * 3 + 1] = c.g;
    out.rgb[i * 3 + 2] = c.b;
  }
  ensure_directory(o.out);
  const std::string stem = o.out + "/" + fs::path(o.input).stem().string();
  CloudWriteOptions w;
  w.confidence = &s.confidence;
  write_cloud(stem + ".labels.ply", out, w);
  cli::write_labels(stem + ".labels.npy", out.label);
  cli::write_labels(stem + ".labels.txt", out.label);
  // A survey tool opens the result: the input LAS, every byte kept but each point's classification.
  const bool las = cloud_format_of(o.input) == CloudFormat::kLas;
  if (las) write_las_labels(o.input, stem + ".labels.las", out.label);
  Json summary = {{"input", o.input}, {"points", room.size()}, {"predicted", s.predicted}, {"filled_from_neighbours", s.filled},
                  {"seconds", s.seconds}, {"precision", s.precision}, {"points_per_s", static_cast<double>(room.size()) / std::max(s.seconds, 1e-9)},
                  {"classes", ck.class_names},
                  {"origin", {room.origin[0], room.origin[1], room.origin[2]}}};
  if (!o.no_render) {
    RenderOptions r;
    r.color = ColorMode::kPred;
    r.caption = fs::path(o.input).filename().string() + ": prediction";
    std::vector<int32_t> pred(s.label.begin(), s.label.end());
    save_png(stem + ".labels.png", render_cloud(room, &pred, ck.class_names, r));
  }
  if (room.has_label() && las) {
    log::info("segment: {}'s classification (ASPRS codes) is not scored against the model's classes", o.input);
  } else if (room.has_label()) {
    const int classes = std::max<int>(*std::max_element(to_class.begin(), to_class.end()),
                                      *std::max_element(room.label.begin(), room.label.end())) + 1;
    ConfusionMatrix cm(std::max(classes, static_cast<int>(s3dis_class_names().size())));
    for (size_t i = 0; i < out.label.size(); ++i) cm.add(out.label[i], room.label[i]);
    std::printf("%s", metrics_table(cm, s3dis_class_names()).c_str());
    summary["metrics"] = metrics_json(cm, s3dis_class_names());
  }
  save_json(stem + ".summary.json", summary);
  std::printf("segment: %lld points (%lld by the network, %lld from neighbours) in %.2f s, %.0f points/s (%s) → %s.labels.{ply,npy,txt,png%s}\n",
              static_cast<long long>(room.size()), static_cast<long long>(s.predicted), static_cast<long long>(s.filled), s.seconds,
              summary["points_per_s"].get<double>(), s.precision.c_str(), stem.c_str(), las ? ",las" : "");
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("--model", o->model, "checkpoint (supervised, meta-trained+adapted, or site)")->required();
  app.add_option("--input", o->input, "scan: S3DIS room npy, PLY, PCD, text, .bin, LAS, E57")->required();
  app.add_option("--out", o->out, "output folder")->required();
  app.add_option("--support", o->support, "a labelled scan of the site: adapt on --shots of its blocks first");
  app.add_option("--shots", o->shots, "k labelled blocks for --support")->capture_default_str();
  app.add_option("--steps", o->steps, "adaptation steps for --support")->capture_default_str();
  app.add_option("--lr", o->lr, "adaptation learning rate for --support")->capture_default_str();
  app.add_option("--block-size", o->seg.block_size, "block size (m)")->capture_default_str();
  app.add_option("--stride", o->seg.stride, "block stride (m); smaller than the block size: several votes per point")->capture_default_str();
  app.add_option("--points", o->seg.points, "points per forward chunk")->capture_default_str();
  app.add_option("--batch", o->seg.batch, "chunks per forward; a batch-norm model is normalised with the statistics of this many blocks")
      ->capture_default_str();
  app.add_option("--precision", o->seg.precision, "auto, fp32 or bf16 (auto: bf16 on CPUs with AVX-512 BF16, else fp32)")
      ->capture_default_str();
  app.add_option("--max-memory-gb", o->seg.max_memory_gb, "refuse a scan needing more memory than this (0: what is available)")
      ->capture_default_str();
  app.add_option("--features", o->features, "auto (from the checkpoint), pointnet or normalized")->capture_default_str();
  app.add_option("--seed", o->seed, "seed")->capture_default_str();
  app.add_flag("--no-render", o->no_render, "skip the PNG");
  app.add_option("--device", o->device, "auto, cpu, cuda[:i]")->capture_default_str();
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("segment", "label every point of a scan; optionally adapt on labelled blocks first", setup);

}  // namespace
