// pointmaml site-eval --model M --scan S: on a labelled scan of one's own, does the prior beat
// training from scratch on the same few blocks, and do suggested blocks beat random ones?
#include "pointmaml/infer/site_eval.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "pointmaml/cli/command.h"
#include "pointmaml/cli/support_flags.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/config.h"
#include "pointmaml/core/log.h"
#include "pointmaml/data/levelling.h"
#include "pointmaml/infer/site_head.h"
#include "pointmaml/io/class_map.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/model/device.h"

namespace {

using namespace pointmaml;

struct Opts {
  std::string model, scan, support, class_map, out, device = "auto", steps, title, format = "auto", balance, features;
  std::string norm_stats = "scan", label_shift, head_weight = "auto", up = "auto";
  std::string support_format = "auto", support_class_map;  // the support scan's (default: the scan's)
  int support_label_column = -1;
  double lr = 0, block_size = 0;
  CloudReadOptions read;
  SiteEvalOptions eval;
};

// Labels as written in the file, mapped through a class map (Oakland's codes → dense classes).
void remap(Room& room, const std::string& class_map) {
  if (!class_map.empty()) apply_class_map(room, ClassMap::load(class_map));
}

void run(Opts o) {
  set_torch_threads(cli::global().threads);
  const at::Device device = parse_device(o.device);
  Checkpoint prior = load_checkpoint(o.model);
  if (!o.features.empty()) {
    const std::string trained = json_value(prior.features, "mode", std::string("pointnet"));
    if (o.features != trained)
      log::warn("site-eval: the prior learned {} features; with --features {} only its scratch rows are a fair measure",
                trained, o.features);
    prior.features["mode"] = feature_mode_name(parse_feature_mode(o.features));
  }
  if (o.block_size > 0) {
    log::warn("site-eval: the prior learned {} m blocks; with --block-size {} only its scratch rows are a fair measure",
              json_value(prior.features, "block_size", 1.0), o.block_size);
    o.eval.block_size = o.block_size;
  }
  o.read.format = parse_cloud_format(o.format);
  Room scan = read_cloud(o.scan, o.read);
  remap(scan, o.class_map);
  const Levelling levelling = level_scan(scan, parse_up_axis(o.up), o.scan);
  Room support;
  std::error_code ec;
  if (!o.support.empty() && std::filesystem::equivalent(o.support, o.scan, ec)) {
    // The support from the scored scan itself: as segment --support does, its blocks are not scored.
    o.support.clear();
    o.eval.square = 0;
  }
  if (!o.support.empty()) {
    // Read as its extension says, else as the scan; a text support takes the scan's label column.
    const SupportRead how = cli::support_reading(o.support, o.support_format, o.support_label_column, o.read, "");
    CloudReadOptions read = o.read;
    read.format = how.cloud.format;
    if (how.cloud.format == CloudFormat::kText) read.label_column = how.cloud.label_column;
    support = read_cloud(o.support, read);
    remap(support, o.support_class_map.empty() ? o.class_map : o.support_class_map);
    // A copy of the scored scan (another format, labels of its own) is turned as the scan was
    // (matched against the scan only when the scan was turned: that costs a k-d tree of the scan).
    if (levelling.rotated)
      level_as_scan(support, scan, levelling, parse_up_axis(o.up), o.support);
    else
      level_scan(support, parse_up_axis(o.up), o.support);
  }
  const AdaptRecipe r = adaptation_recipe(prior);
  o.eval.recipe = r.options;
  if (!o.steps.empty()) o.eval.recipe.steps = std::stoi(o.steps);
  if (o.lr > 0) o.eval.recipe.lr = o.lr;
  if (!o.balance.empty()) o.eval.recipe.balance = o.balance == "on";
  o.eval.norm_stats = parse_norm_stats(o.norm_stats);
  if (!o.label_shift.empty()) o.eval.label_shift = o.label_shift == "on";
  o.eval.head_weight = parse_head_weight(o.head_weight);
  o.eval.segment.progress = false;
  std::printf(
      "site-eval: %d shots, %d draws (seeds) of random blocks and of the suggested blocks, %d steps%s, %d "
      "self-training round(s) (%s)\n",
      o.eval.shots, o.eval.draws, o.eval.recipe.steps, o.eval.recipe.balance ? ", class-balanced" : "",
      o.eval.self_train.rounds, r.source.c_str());
  const SiteEvalResult res = evaluate_site(prior, scan, o.support.empty() ? nullptr : &support, o.eval, device);
  const std::string title = o.title.empty() ? scan.name : o.title;
  const std::string table = site_eval_table(res, title);
  std::printf("%s", table.c_str());
  if (!o.out.empty()) {
    ensure_directory(o.out);
    write_file_atomic(o.out + "/" + scan.name + ".site_eval.md", table);
    Json rows = Json::array();
    // NaN (a class neither in the scan nor predicted) is written as null.
    auto or_null = [](double v) { return std::isnan(v) ? Json() : Json(v); };
    for (const auto& row : res.rows) {
      Json per_draw = Json::array(), mean = Json::array();
      for (const auto& draw : row.class_iou) {
        Json d = Json::array();
        for (double v : draw) d.push_back(or_null(v));
        per_draw.push_back(d);
      }
      for (double v : mean_class_iou(row)) mean.push_back(or_null(v));
      rows.push_back({{"model", row.model},
                      {"pick", row.pick},
                      {"miou", row.miou},
                      {"oacc", row.oacc},
                      {"miou_mean", row.miou_ci.mean},
                      {"miou_ci95", row.miou_ci.half_width},
                      {"class_iou", per_draw},
                      {"class_iou_mean", mean},
                      {"support_classes", row.support_classes},
                      {"label_shift_moved", row.shift_moved}});
    }
    save_json(o.out + "/" + scan.name + ".site_eval.json", {{"scan", o.scan},
                                                            {"support", o.support},
                                                            {"model", o.model},
                                                            {"rows", rows},
                                                            {"class_names", res.class_names},
                                                            {"class_share", res.class_share},
                                                            {"prior_minus_scratch", res.prior_minus_scratch},
                                                            {"gain_mean", res.gain.mean},
                                                            {"gain_ci95", res.gain.half_width},
                                                            {"steps", o.eval.recipe.steps},
                                                            {"lr", o.eval.recipe.lr},
                                                            {"balance", o.eval.recipe.balance},
                                                            {"constant_miou", res.constant_miou},
                                                            {"square", o.eval.square},
                                                            {"levelled", levelling.rotated},
                                                            {"levelling", levelling.why},
                                                            {"support_points_not_scored", res.unscored_points},
                                                            {"self_train_rounds", o.eval.self_train.rounds},
                                                            {"norm_stats", o.norm_stats},
                                                            {"label_shift", o.eval.label_shift},
                                                            {"head_weight", res.head_weight},
                                                            {"head_on_scan", res.head_on_scan},
                                                            {"descriptor_separability", res.separability}});
  }
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("--model", o->model, "the prior (checkpoint)")->required();
  app.add_option("--scan", o->scan, "a labelled scan to score")->required();
  app.add_option("--support-scan", o->support,
                 "take the support from this scan (default: the scan's black 2 m squares)");
  app.add_option("--class-map", o->class_map, "map the file's label values to classes (e.g. Oakland's codes)");
  app.add_option("--up", o->up, kUpAxisHelp)->capture_default_str()->check(CLI::IsMember(up_axis_names()));
  app.add_option("--format", o->format, kCloudFormatHelp)->capture_default_str();
  app.add_option("--label-column", o->read.label_column, "text scans: 0-based label column")->capture_default_str();
  app.add_option("--support-format", o->support_format,
                 "the --support-scan file's format when its extension does not say (auto: the scan's --format)")
      ->capture_default_str();
  app.add_option("--support-label-column", o->support_label_column,
                 "a text --support-scan file's 0-based label column (default: the scan's --label-column)")
      ->capture_default_str();
  app.add_option("--support-class-map", o->support_class_map,
                 "map the --support-scan file's label values to classes (default: --class-map)");
  app.add_flag("--mosd-two-class", o->read.mosd_two_class, "pcd: mOSD labels to table / object");
  app.add_option("--shots", o->eval.shots, "support blocks per draw")->capture_default_str();
  app.add_option("--draws", o->eval.draws, "support draws (seeds): random blocks and the suggested blocks, each")
      ->capture_default_str();
  app.add_option("--square", o->eval.square,
                 "checkerboard square (m); 0: the support from the whole scan, its blocks' points not scored (as "
                 "--support-scan SCAN)")
      ->capture_default_str();
  app.add_option("--steps", o->steps, "adaptation steps (default: the checkpoint's recipe)");
  app.add_option("--lr", o->lr, "adaptation learning rate (default: the checkpoint's recipe)");
  o->eval.segment.points = 0;
  app.add_option("--points", o->eval.segment.points,
                 "points per forward chunk (default: the prior's points per block)");
  app.add_option(
      "--block-size", o->block_size,
      "block side (m) of support and scoring (default: the prior's, doubled up to 8x while the support scan's "
      "median block holds fewer than 32 points)");
  app.add_option("--features", o->features,
                 "block features (default: the prior's): pointnet, normalized, xyzrgb or geometry");
  app.add_option("--balance", o->balance, "on | off: class-balanced adaptation loss (default: the recipe's)")
      ->check(CLI::IsMember({"on", "off"}));
  app.add_option("--self-train", o->eval.self_train.rounds,
                 "rounds of self-training on the scored scan (pseudo-labels of its confident points; labels unread)")
      ->capture_default_str();
  app.add_option("--pseudo-blocks", o->eval.self_train.max_blocks, "self-training: pseudo-labelled blocks per round")
      ->capture_default_str();
  app.add_option("--norm-stats", o->norm_stats,
                 "batch-norm statistics when scoring: scan or support (as segment --norm-stats)")
      ->capture_default_str();
  app.add_option("--label-shift", o->label_shift,
                 "on | off: re-weigh the classes from the support's shares to the scan's (EM; as segment "
                 "--label-shift; default: off)")
      ->check(CLI::IsMember({"on", "off"}));
  app.add_option("--ensemble", o->eval.ensemble,
                 "networks adapted on each support from different seeds, their probabilities averaged (as segment "
                 "--ensemble; 1: one network)")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  app.add_option("--head-weight", o->head_weight,
                 "auto | 0..1: fusion weight of the descriptor head (a softmax regression on point descriptors, "
                 "trained on the support's points when the support is cut from the scored scan, else on the scored "
                 "scan's confidently labelled points; Extra-Trees on the support's points when it is another scan "
                 "whose descriptors are like it; as segment --head-weight); auto: 0.7 (0.85 for the Extra-Trees); 0: "
                 "the network alone")
      ->capture_default_str();
  app.add_option("--seed", o->eval.seed, "first draw's seed")->capture_default_str();
  app.add_option("--title", o->title, "table title");
  app.add_option("--out", o->out, "folder for NAME.site_eval.{md,json}");
  app.add_option("--device", o->device, "auto, cpu, cuda[:i]")->capture_default_str();
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("site-eval",
                                    "prior vs scratch, suggested vs random blocks, on a labelled scan of your own",
                                    setup);

}  // namespace
