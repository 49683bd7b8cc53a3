// pointmaml segment: label every point of a whole scan (optionally adapting first on labelled blocks).
#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <optional>

#include "pointmaml/cli/command.h"
#include "pointmaml/cli/label_file.h"
#include "pointmaml/cli/support_flags.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/data/levelling.h"
#include "pointmaml/data/metrics.h"
#include "pointmaml/infer/label_shift.h"
#include "pointmaml/infer/segmenter.h"
#include "pointmaml/infer/site_adapt.h"
#include "pointmaml/infer/site_head.h"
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
  std::string model, input, out, device = "auto", format = "auto", class_map;
  CloudReadOptions read;
  cli::SupportFlags support;
  bool compare = false;
  SegmentOptions seg;
  std::string features = "auto";
  std::string norm_stats = "scan", label_shift, head_weight = "auto";
  int ensemble = kEnsembleByDefault;
  bool no_render = false;
};

// Prior vs scratch, leave-one-block-out on the support, at the recipe's steps: does the prior help here?
void print_comparison(const Checkpoint& prior, const cli::SupportPlan& plan, const at::Device& device, uint64_t seed) {
  PM_CHECK(plan.blocks.size() >= 2,
           "segment --compare: expected at least 2 support blocks (one is held out in turn), got ", plan.blocks.size());
  const std::vector<int> steps = {plan.adapt.steps};
  const HeldOutScores a = held_out_scores(prior, plan.blocks, plan.adapt, steps, seed, device);
  const HeldOutScores b = held_out_scores(scratch_model(prior, seed), plan.blocks, plan.adapt, steps, seed, device);
  std::vector<double> diff;
  std::printf("segment --compare: each of the %lld support blocks held out in turn, %d steps on the others\n",
              static_cast<long long>(plan.blocks.size()), plan.adapt.steps);
  std::printf("  %-6s %10s %10s\n", "block", "prior %", "scratch %");
  for (size_t f = 0; f < a.miou.size(); ++f) {
    std::printf("  %-6zu %10.1f %10.1f\n", f, 100 * a.miou[f][0], 100 * b.miou[f][0]);
    diff.push_back(a.miou[f][0] - b.miou[f][0]);
  }
  const Interval d = mean_interval_t(diff);
  std::printf("  prior - scratch: %+.1f ± %.1f mIoU points (paired, 95%% t interval over the held-out blocks): %s\n",
              100 * d.mean, 100 * d.half_width,
              d.mean - d.half_width > 0   ? "the prior helps on this site"
              : d.mean + d.half_width < 0 ? "scratch is better on this site: do not trust the prior here"
                                          : "no clear difference on these blocks");
}

// Blocks as the model's: block size, points per chunk and features from the checkpoint unless given.
// Blocks as the support's (cut from a scan: the checkpoint's size, grown for a sparse scan), else
// as the checkpoint's, unless --block-size says otherwise.
void blocks_from_checkpoint(Opts& o, const Checkpoint& ck, const BlockSet& support) {
  if (o.seg.block_size <= 0)
    o.seg.block_size = support.block_size > 0 ? support.block_size : json_value(ck.features, "block_size", 1.0);
  if (o.seg.stride <= 0) o.seg.stride = o.seg.block_size;
  if (o.seg.points <= 0) o.seg.points = json_value(ck.features, "points", 4096);
  o.seg.features =
      parse_feature_mode(o.features == "auto" ? json_value(ck.features, "mode", std::string("pointnet")) : o.features);
  o.seg.seed = o.support.support.seed;
}

// The first network of the ensemble (the prior adapted on the support), then (with --self-train)
// on confident points of the scan.
Checkpoint self_trained(const Opts& o, const cli::SupportPlan& plan, const Room& room,
                        const std::vector<uint8_t>& unscored, const Checkpoint& adapted, const at::Device& device) {
  if (o.support.self_train.rounds == 0) return adapted;
  const SelfTrainResult st = self_train(plan.model, adapted, plan.blocks, room, unscored, plan.adapt,
                                        o.support.self_train, o.seg, o.support.support.seed, device);
  std::printf(
      "self-training: %d round(s), %lld confident points of the scan, %lld pseudo-labelled blocks beside the %lld "
      "support blocks\n",
      o.support.self_train.rounds, static_cast<long long>(st.pseudo_points), static_cast<long long>(st.pseudo_blocks),
      static_cast<long long>(plan.blocks.size()));
  return st.model;
}

// The descriptor head (infer/site_head.h) of the support's points, with the weight --head-weight
// comes to (auto: on when the support's points are the scan's own).
SegmentHead descriptor_head(const Opts& o, const Room& room, const cli::SupportPlan& plan, const SupportScan& s,
                            const Checkpoint& adapted, SiteDescriptors& described) {
  const double requested = parse_head_weight(o.head_weight);
  SegmentHead h = segment_head(room, s.room, s.at, plan.blocks, adapted.class_names, requested, o.seg.block_size,
                               cli::global().threads, o.support.support.seed, &described);
  if (!h.line.empty()) std::printf("%s\n", h.line.c_str());
  return h;
}

// The scan with each point's class in `space` (the label values written) and its class colour,
// so that the PLY opens in CloudCompare/MeshLab coloured by class.
Room labelled_scan(const Room& room, const Segmentation& s, const Checkpoint& ck, const std::vector<std::string>& space,
                   const std::vector<int32_t>& to_class) {
  Room out = room;
  out.class_names = space;
  out.label.resize(static_cast<size_t>(room.size()));
  for (size_t i = 0; i < out.label.size(); ++i) out.label[i] = to_class[static_cast<size_t>(s.label[i])];
  const auto palette = palette_for(ck.class_names);
  out.rgb.resize(static_cast<size_t>(room.size()) * 3);
  for (size_t i = 0; i < out.label.size(); ++i) {
    const Rgb8 c = class_color(palette, s.label[i]);
    out.rgb[i * 3] = c.r;
    out.rgb[i * 3 + 1] = c.g;
    out.rgb[i * 3 + 2] = c.b;
  }
  return out;
}

// The scan's own labels against the prediction, leaving out the `unscored` points (the support
// blocks when they were cut from this scan): printed and added to `summary`.
void score_scan(const Room& room, const Room& out, const std::vector<int32_t>& to_class,
                const std::vector<uint8_t>& unscored, int64_t support_blocks, Json& summary) {
  const std::vector<std::string>& space = out.class_names;
  const int classes = std::max<int>(*std::max_element(to_class.begin(), to_class.end()),
                                    *std::max_element(room.label.begin(), room.label.end())) +
                      1;
  ConfusionMatrix cm(std::max(classes, static_cast<int>(space.size())));
  std::vector<std::string> cm_names = space;
  for (int c = static_cast<int>(cm_names.size()); c < cm.classes(); ++c)
    cm_names.push_back("class " + std::to_string(c));
  int64_t left_out = 0;
  for (size_t i = 0; i < out.label.size(); ++i) {
    if (!unscored.empty() && unscored[i]) {
      ++left_out;
      continue;
    }
    cm.add(out.label[i], room.label[i]);
  }
  if (!unscored.empty())
    std::printf(
        "segment: the %lld points of the %lld support blocks (labelled by you) are not scored; %lld points are\n",
        static_cast<long long>(left_out), static_cast<long long>(support_blocks), static_cast<long long>(cm.total()));
  std::printf("%s", metrics_table(cm, cm_names).c_str());
  summary["metrics"] = metrics_json(cm, cm_names);
  summary["scored_points"] = cm.total();
  summary["support_points_not_scored"] = left_out;
}

// The run's facts for NAME.summary.json (metrics are added where the scan has labels).
Json summary_json(const std::string& input, const Room& room, const Segmentation& s,
                  const std::vector<std::string>& space, const Checkpoint& ck) {
  return {{"input", input},
          {"points", room.size()},
          {"predicted", s.predicted},
          {"filled_from_neighbours", s.filled},
          {"seconds", s.seconds},
          {"precision", s.precision},
          {"points_per_s", static_cast<double>(room.size()) / std::max(s.seconds, 1e-9)},
          {"classes", space},  // the label values written: indices into these
          {"head_classes", ck.class_names},
          {"origin", {room.origin[0], room.origin[1], room.origin[2]}}};
}

void run(Opts o) {
  set_torch_threads(cli::global().threads);
  const at::Device device = parse_device(o.device);
  Checkpoint ck = load_checkpoint(o.model);
  o.read.format = parse_cloud_format(o.format);
  Room room = read_cloud(o.input, o.read);
  if (!o.class_map.empty()) apply_class_map(room, ClassMap::load(o.class_map));
  PM_CHECK(room.size() > 0, o.input, ": expected points to segment, got none");
  // The model sees the scan levelled; the outputs keep the file's coordinates.
  const UpAxis up = o.support.up_axis();
  std::vector<float> file_xyz;
  const Levelling levelling = level_scan(room, up, o.input, &file_xyz);
  if (!room.has_rgb()) {
    log::warn(
        "{}: the scan has no colour; the model was trained with rgb, which is set to 0 (black): expect lower accuracy",
        o.input);
  }
  const std::string& support_path = o.support.support.path;
  PM_CHECK(!o.compare || !support_path.empty(), "segment --compare: expected --support (the blocks to compare on)");
  PM_CHECK(!o.support.scratch || !support_path.empty(),
           "segment --scratch: expected --support (the blocks to train on)");
  // The support file, read once: for its blocks, the descriptor head and the score.
  o.support.support.reading = cli::support_reading(o.support, o.read, o.class_map);
  const SupportScan sscan = support_scan(support_path, room, levelling, up, o.support.support.reading);
  std::optional<cli::SupportPlan> plan;
  SiteDescriptors described;  // another scan's support: for its blocks' choice and the head
  if (!support_path.empty()) {
    if (o.seg.block_size > 0) o.support.support.block_size = o.seg.block_size;
    o.support.support.scan = &room;  // a support of the scan's own points is cut from the scan
    o.support.support.read = &sscan;
    o.support.support.descriptors = &described;
    plan = cli::plan_support(o.support, ck, device);
    std::printf("%s\n", plan->recipe_line.c_str());
    if (o.compare) print_comparison(ck, *plan, device, o.support.support.seed);
  }
  const BlockSet support = plan ? plan->blocks : BlockSet();
  blocks_from_checkpoint(o, ck, support);
  // Support cut from the scan itself: the user labelled those points, so they are not scored.
  std::error_code ec;
  const bool same_file = !support_path.empty() && fs::equivalent(support_path, o.input, ec);
  const std::vector<uint8_t> unscored = plan ? user_labelled(room, support, sscan, same_file) : std::vector<uint8_t>();
  // The ensemble: the same start adapted on the same blocks from different seeds, side by side.
  EnsembleMembers others;
  if (plan) {
    const std::vector<Checkpoint> nets =
        adapt_ensemble(plan->model, plan->blocks, plan->adapt, o.support.support.seed, std::max(1, o.ensemble), device);
    ck = self_trained(o, *plan, room, unscored, nets[0], device);
    others = ensemble_members({nets.begin() + 1, nets.end()}, parse_norm_stats(o.norm_stats), device);
  }
  if (plan && o.ensemble > 1) {
    others.add_to(o.seg);
    std::printf("ensemble: %d networks adapted on the support from different seeds, their probabilities averaged%s\n",
                o.ensemble, o.support.self_train.rounds > 0 ? " (the first one self-trained)" : "");
  }
  SegmentHead head = plan ? descriptor_head(o, room, *plan, sscan, ck, described) : SegmentHead();
  const Params params = ck.params().to(device);
  Params running;
  if (normalisation_stats(ck, parse_norm_stats(o.norm_stats), running)) {
    running = running.to(device);
    o.seg.use_running_stats = true;
  }
  // An adapted model (here or by `adapt`) knows the class shares of its support.
  const std::vector<double> shares = adapted_class_shares(ck);
  const bool shift = !shares.empty() && (o.label_shift.empty() ? kLabelShiftByDefault : o.label_shift == "on");
  PM_CHECK(o.label_shift != "on" || !shares.empty(),
           "segment --label-shift on: expected --support or an adapted model (the class shares it starts from)");
  LabelShift ls;
  const HeadSweep sweep = [&](const std::function<void(int64_t, float*)>& adjust, bool again) {
    return segment_sweep(room, params, ck.arch, &running, o.seg, shift ? shares : std::vector<double>(), adjust, again,
                         ls, device);
  };
  std::vector<float> geometry;  // the scan's local geometry, once for both sweeps of a head of the scan's points
  if (o.seg.geometry_cache == nullptr) o.seg.geometry_cache = &geometry;
  const auto start = std::chrono::steady_clock::now();
  Segmentation s = segment_with_head(head, static_cast<int>(ck.class_names.size()), sweep, o.support.support.seed);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();  // every sweep
  if (shift) {
    std::string shares;
    for (size_t k = 0; k < ls.source.size(); ++k)
      shares += fmt::format("{}{} {:.1f}% → {:.1f}%", k ? ", " : "", ck.class_names[k], 100 * ls.source[k],
                            100 * ls.target[k]);
    std::printf("label shift (%d EM iterations): %s\n", ls.iterations, shares.c_str());
  }
  // The label space of the outputs: the scan's own classes (sidecar, manifest), else the support's,
  // else S3DIS's 13; each head output goes to the class of its name there.
  const std::vector<std::string> space = !room.class_names.empty()      ? room.class_names
                                         : !support.class_names.empty() ? support.class_names
                                                                        : s3dis_class_names();
  const std::vector<int32_t> to_class = head_to_class_ids(ck.class_names, space);
  Room out = labelled_scan(room, s, ck, space, to_class);
  if (levelling.rotated) out.xyz = file_xyz;
  out.sensor_frame = room.sensor_frame;
  ensure_directory(o.out);
  const std::string stem = o.out + "/" + fs::path(o.input).stem().string();
  CloudWriteOptions w;
  w.confidence = &s.confidence;
  write_cloud(stem + ".labels.ply", out, w);
  cli::write_labels(stem + ".labels.npy", out.label);
  cli::write_labels(stem + ".labels.txt", out.label);
  // A survey tool opens the result: the input LAS, every byte kept but each point's classification.
  const bool las =
      (o.read.format == CloudFormat::kAuto ? cloud_format_of(o.input) : o.read.format) == CloudFormat::kLas;
  if (las) write_las_labels(o.input, stem + ".labels.las", out.label);
  Json summary = summary_json(o.input, room, s, space, ck);
  summary["head_weight"] = head.weight;
  summary["levelling"] = {{"rotated", levelling.rotated},
                          {"up", {levelling.up[0], levelling.up[1], levelling.up[2]}},
                          {"tilt_degrees", levelling.tilt_degrees},
                          {"why", levelling.why}};
  summary["ensemble"] = 1 + static_cast<int>(o.seg.ensemble.size());  // networks whose probabilities were averaged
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
    score_scan(room, out, to_class, unscored, support.size(), summary);
  }
  save_json(stem + ".summary.json", summary);
  std::printf(
      "segment: %lld points (%lld by the network, %lld from neighbours) in %.2f s, %.0f points/s (%s) → "
      "%s.labels.{ply,npy,txt,png%s}\n",
      static_cast<long long>(room.size()), static_cast<long long>(s.predicted), static_cast<long long>(s.filled),
      s.seconds, summary["points_per_s"].get<double>(), s.precision.c_str(), stem.c_str(), las ? ",las" : "");
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("--model", o->model, "checkpoint (supervised, meta-trained+adapted, or site)")->required();
  app.add_option("--input", o->input, "scan: S3DIS room npy, PLY, PCD, text, .bin, LAS, E57")->required();
  app.add_option("--format", o->format, kCloudFormatHelp)->capture_default_str();
  app.add_option("--label-column", o->read.label_column, "text scans: 0-based label column (its labels are scored)")
      ->capture_default_str();
  app.add_option(
      "--class-map", o->class_map,
      "map the scan's label values to classes by name before scoring (e.g. configs/classes/oakland.classes)");
  app.add_option("--out", o->out, "output folder")->required();
  o->support.add(app, cli::SupportCommand::kSegment);
  app.add_flag("--compare", o->compare,
               "with --support: the prior against scratch (random weights, same recipe) on each support block held out "
               "in turn, before segmenting");
  o->seg.block_size = o->seg.stride = 0;
  o->seg.points = 0;
  app.add_option("--block-size", o->seg.block_size, "block size (m; default: the checkpoint's blocks)");
  app.add_option("--stride", o->seg.stride,
                 "block stride (m; default: the block size); smaller: several votes per point");
  app.add_option("--points", o->seg.points, "points per forward chunk (default: the checkpoint's points per block)");
  app.add_option("--batch", o->seg.batch,
                 "chunks per forward; a batch-norm model is normalised with the statistics of this many blocks")
      ->capture_default_str();
  app.add_option("--precision", o->seg.precision,
                 "auto, fp32 or bf16 (auto: bf16 on CPUs with AVX-512 BF16, else fp32)")
      ->capture_default_str();
  app.add_option("--max-memory-gb", o->seg.max_memory_gb,
                 "refuse a scan needing more memory than this (0: what is available)")
      ->capture_default_str();
  app.add_option("--label-shift", o->label_shift,
                 "on | off: with --support or an adapted model, re-weigh the classes from the support's shares to the "
                 "scan's, estimated "
                 "on the scan by EM (Saerens et al. 2002); default: off (measured: README, Real scans)")
      ->check(CLI::IsMember({"on", "off"}));
  app.add_option("--features", o->features, "auto (from the checkpoint), pointnet, normalized, xyzrgb or geometry")
      ->capture_default_str();
  app.add_option(
         "--norm-stats", o->norm_stats,
         "batch-norm statistics: scan (of blocks across the scan itself) or support (of the support it was adapted on)")
      ->capture_default_str();
  app.add_option("--ensemble", o->ensemble,
                 "with --support: networks adapted on the support from different seeds (dropout, points drawn from "
                 "the blocks), their probabilities averaged (with --self-train, the first one is self-trained); 1: one "
                 "network, faster (the demo office: 2.6 s against 4.0 s)")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  app.add_option("--head-weight", o->head_weight,
                 "auto | 0..1: with --support, fuse the network's probabilities with a classifier on point "
                 "descriptors at this weight (auto: 0.7, 0.85 for the Extra-Trees; 0: the network alone): a softmax "
                 "regression on the support's "
                 "points when they are this scan's (the file itself, or one from `pointmaml label`), Extra-Trees on "
                 "them when they come from another scan whose descriptors are like this one's (told apart under 95%), "
                 "else a softmax regression on this scan's points that the adapted network labels confidently (a first "
                 "sweep)")
      ->capture_default_str();
  app.add_flag("--no-render", o->no_render, "skip the PNG");
  app.add_option("--device", o->device, "auto, cpu, cuda[:i]")->capture_default_str();
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("segment", "label every point of a scan; optionally adapt on labelled blocks first",
                                    setup);

}  // namespace
