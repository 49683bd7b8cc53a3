#include "pointmaml/infer/site_adapt.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/data/block_choice.h"
#include "pointmaml/data/block_store.h"
#include "pointmaml/data/metrics.h"
#include "pointmaml/data/protocols.h"
#include "pointmaml/infer/label_shift.h"
#include "pointmaml/infer/site_head.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/meta/meta_trainer.h"
#include "pointmaml/meta/side_by_side.h"
#include "pointmaml/model/folded_pointnet.h"
#include "pointmaml/model/pointnet.h"

namespace pointmaml {

BlockSet select_support_blocks(const Room& room, const BlockOptions& bo, int k_shot, const std::vector<int64_t>& ids,
                               uint64_t seed, BlockPick pick, double type_weight, const SiteDescriptors* scan) {
  PM_CHECK(room.has_label(), room.name, ": expected a labelled scan for the support, got one without labels");
  const BlockSet all = support_candidates(room, bo);
  std::vector<int64_t> chosen = ids;
  if (chosen.empty()) {
    PM_CHECK(k_shot >= 1 && k_shot <= all.size(), room.name, ": expected 1 <= --shots <= ", all.size(),
             " (the blocks of at least ", candidate_min_points(room, bo), " points), got ", k_shot);
    if (pick == BlockPick::kSuggest) {
      ScanTypes types;
      const bool other = type_weight > 0 && scan != nullptr && !scan->scan.empty() && !scan->support.empty();
      if (other) types = scan_point_types(all, scan->support, scan->scan, kPointTypes);
      chosen = suggest_blocks(all, room, k_shot, nullptr, type_weight, other ? &types : nullptr);  // labels unread
    } else {
      Rng rng = Rng::derive(seed, 0x5170);
      chosen = rng.choose(all.size(), k_shot);
    }
    std::sort(chosen.begin(), chosen.end());
  }
  for (int64_t b : chosen) {
    PM_CHECK(b >= 0 && b < all.size(), room.name, ": expected block ids in 0..", all.size() - 1, ", got ", b);
  }
  return subset_blocks(all, chosen);
}

std::vector<int32_t> head_to_class_ids(const std::vector<std::string>& names, const std::vector<std::string>& s3) {
  std::vector<int32_t> ids;
  for (size_t i = 0; i < names.size(); ++i) {
    const auto it = std::find(s3.begin(), s3.end(), names[i]);
    ids.push_back(it == s3.end() ? static_cast<int32_t>(i) : static_cast<int32_t>(it - s3.begin()));
  }
  return ids;
}

namespace {

// adapt_to_site with the dropout stream of opts (AdaptOptions::dropout_seed; none: LibTorch's
// generator as it stands, continuing the caller's stream).
Checkpoint adapt_on_current_stream(const Checkpoint& model, const BlockSet& support, const AdaptOptions& opts,
                                   uint64_t seed, const at::Device& device) {
  PM_CHECK(support.size() > 0, "adapt: expected at least one support block, got none");
  const auto& s3 = s3dis_class_names();
  // The support's label values name classes: its own list (a class map, a manifest, a sidecar) or S3DIS's 13.
  const std::vector<std::string>& names = support.class_names.empty() ? s3 : support.class_names;
  std::vector<int> present;
  for (uint8_t l : support.label) {
    if (l < names.size() && std::find(present.begin(), present.end(), l) == present.end()) present.push_back(l);
  }
  std::sort(present.begin(), present.end());
  PM_CHECK(!present.empty(), "adapt: expected labelled support points, got none");
  Checkpoint out = model;
  out.groups.clear();
  PointNetOptions arch = model.arch;
  Params theta = model.params().to(device);
  auto head_of = [&](const std::vector<std::string>& head, int label) {
    const auto it = std::find(head.begin(), head.end(), names[static_cast<size_t>(label)]);
    return it == head.end() ? -1 : static_cast<int>(it - head.begin());
  };
  const bool full_head = model.class_names == names;
  // A head that already predicts the support's classes by name (S3DIS's 13 for S3DIS-named support,
  // or an adapted model adapted again) is kept; otherwise a new head over the support's classes.
  const bool covers =
      std::all_of(present.begin(), present.end(), [&](int c) { return head_of(model.class_names, c) >= 0; });
  const bool keep_head = full_head || (json_value(model.state, "kind", std::string()) == "adapted" && covers);
  if (!keep_head) {
    // The support's own class list when it has one (every class of the scan, even one its k blocks
    // miss), else the S3DIS classes present in the support.
    std::vector<int> head = present;
    if (!support.class_names.empty()) {
      head.clear();
      for (int c = 0; c < static_cast<int>(names.size()); ++c) head.push_back(c);
    }
    PM_CHECK(head.size() >= 2, "adapt: the support holds only class ", names[static_cast<size_t>(head[0])],
             "; expected at least 2 classes to tell apart (label more blocks, or blocks of other classes)");
    theta = replace_head(theta, arch, static_cast<int>(head.size()), seed);
    out.class_names.clear();
    for (int c : head) out.class_names.push_back(names[static_cast<size_t>(c)]);
    log::info("adapt: the model's head ({} outputs) is replaced by one for the {} classes of the support",
              model.arch.classes, out.class_names.size());
  }
  // Support labels → head outputs (by name); a label past the classes (an unpainted point of a
  // painted block, padding) is not trained on.
  std::vector<int> map(256, static_cast<int>(kIgnoreLabel));
  for (int c : present) map[static_cast<size_t>(c)] = head_of(out.class_names, c);
  Batch b;
  b.x =
      at::from_blob(const_cast<float*>(support.data.data()), {support.size(), support.points, kFeatureDim}, at::kFloat)
          .clone()
          .to(device);
  std::vector<int64_t> y(support.label.size());
  for (size_t i = 0; i < y.size(); ++i) y[i] = map[support.label[i]];
  b.y = at::from_blob(y.data(), {support.size(), support.points}, at::kLong).clone().to(device);
  Params rates;
  AdaptOptions a = opts;
  if (model.groups.count("lslr") != 0 && full_head) {
    rates = model.groups.at("lslr").to(device);
    a.rates = &rates;
  }
  out.arch = arch;
  const Params phi = adapt(theta, arch, b, a);
  out.groups["params"] = phi.to(at::kCPU);
  if (arch.norm == Norm::kBatch) {
    // The support's own batch-norm statistics under φ', for `--norm-stats support`.
    out.groups["support_stats"] = batch_statistics(phi, arch, b.x).to(at::kCPU);
  }
  if (support.block_size > 0) out.features["block_size"] = support.block_size;
  out.state = {{"kind", "adapted"},
               {"from", json_value(model.state, "kind", "?")},
               {"support_blocks", support.size()},
               {"steps", opts.steps},
               {"lr", opts.lr},
               {"optimizer", opts.optimizer == AdaptOptimizer::kSgd ? "sgd" : "adam"},
               {"balance", opts.balance},
               {"support_shares", support_class_shares(support, out.class_names)}};
  return out;
}

}  // namespace

Checkpoint adapt_to_site(const Checkpoint& model, const BlockSet& support, const AdaptOptions& opts, uint64_t seed,
                         const at::Device& device) {
  // Dropout of the adaptation steps draws from a stream of this seed (LibTorch's generator would
  // start from a random seed in every process): the same support and seed give the same model.
  AdaptOptions a = opts;
  a.dropout_seed = seed;
  return adapt_on_current_stream(model, support, a, seed, device);
}

uint64_t ensemble_seed(uint64_t seed, int k) { return seed + 1000003ULL * static_cast<uint64_t>(k); }

std::vector<Checkpoint> adapt_ensemble(const Checkpoint& model, const BlockSet& support, const AdaptOptions& opts,
                                       uint64_t seed, int members, const at::Device& device) {
  PM_CHECK(members >= 1, "ensemble: expected at least 1 network, got ", members);
  std::vector<Checkpoint> out(static_cast<size_t>(members));
  auto one = [&](int64_t k) {
    out[static_cast<size_t>(k)] = adapt_to_site(model, support, opts, ensemble_seed(seed, static_cast<int>(k)), device);
  };
  // Each network draws from its own stream, so on the CPU they run side by side; on another device
  // each reseeds LibTorch's generators, so they run in turn.
  run_tasks(members, one, device.is_cpu());
  return out;
}

EnsembleMembers ensemble_members(const std::vector<Checkpoint>& others, NormStats choice, const at::Device& device) {
  EnsembleMembers out;
  for (const Checkpoint& c : others) {
    out.params.push_back(c.params().to(device));
    Params running;
    if (normalisation_stats(c, choice, running)) running = running.to(device);
    out.running.push_back(running);
  }
  return out;
}

void EnsembleMembers::add_to(SegmentOptions& o) const {
  for (size_t k = 0; k < params.size(); ++k) o.ensemble.push_back({&params[k], &running[k]});
}

NormStats parse_norm_stats(const std::string& name) {
  if (name == "scan") return NormStats::kScan;
  if (name == "support") return NormStats::kSupport;
  fail(cat("--norm-stats: expected scan or support, got '", name, "'"));
}

bool normalisation_stats(const Checkpoint& model, NormStats choice, Params& running) {
  if (json_value(model.state, "kind", std::string()) == "supervised" && model.groups.count("running") != 0) {
    running = model.groups.at("running");
    return true;
  }
  if (choice == NormStats::kScan || model.arch.norm != Norm::kBatch) return false;
  PM_CHECK(model.groups.count("support_stats") != 0, "--norm-stats support: expected a model adapted on a support (",
           "`pointmaml adapt` or `segment --support`), got a ", json_value(model.state, "kind", std::string("?")),
           " checkpoint without the support's statistics; use --norm-stats scan");
  running = model.groups.at("support_stats");
  return true;
}

AdaptRecipe adaptation_recipe(const Checkpoint& model) {
  AdaptRecipe r;
  const Json meta = json_value(model.config, "meta_train", Json::object());
  const std::string kind = json_value(model.state, "kind", std::string("?"));
  if (kind == "adapted" && model.state.contains("steps")) {
    r.options.steps = json_value(model.state, "steps", 20);
    r.options.lr = json_value(model.state, "lr", 0.01);
    r.options.optimizer = parse_adapt_optimizer(json_value(model.state, "optimizer", std::string("sgd")));
    r.options.balance = json_value(model.state, "balance", false);
    r.source = "the recipe this adapted model was made with";
    return r;
  } else if (meta.contains("eval_steps") && meta.contains("eval_lr")) {
    // The whole validation recipe (runs before it was recorded whole: steps and lr, with SGD).
    const MetaTrainOptions run = MetaTrainOptions::from_json(meta);
    r.options.steps = run.eval.steps;
    r.options.lr = run.eval.lr;
    r.options.optimizer = run.eval.optimizer;
    r.options.head_only = run.eval.head_only;
    r.source = "the adaptation its meta-training validated (best.ckpt was chosen with it)";
  } else {
    r.options.steps = 30;
    r.options.lr = 0.001;
    r.options.optimizer = AdaptOptimizer::kAdam;
    r.source = "fine-tuning's default (the checkpoint records no validated adaptation)";
  }
  r.options.balance = kBalanceByDefault;
  return r;
}

BlockSet load_support(const SupportOptions& o, const Checkpoint& model) {
  const std::string& p = o.path;
  if (p.size() > 3 && p.substr(p.size() - 3) == ".h5") {
    BlockSet blocks = load_blocks(p);
    if (o.block_ids.empty()) return blocks;
    for (int64_t b : o.block_ids)
      PM_CHECK(b >= 0 && b < blocks.size(), p, ": expected block ids in 0..", blocks.size() - 1, ", got ", b);
    return subset_blocks(blocks, o.block_ids);
  }
  // The support file, levelled as the scan when its points are the scan's (support_scan).
  SupportScan own;
  if (o.read == nullptr && o.scan != nullptr) {
    own = support_scan(p, *o.scan, o.scan_levelling, o.up, o.reading);
  } else if (o.read == nullptr) {
    own.room = read_support_file(p, o.reading);
    level_scan(own.room, o.up, p);
  }
  const Room& file = o.read != nullptr ? o.read->room : own.room;
  // A support of the scan's own points: cut from the scan itself (SupportOptions::scan).
  const std::vector<int64_t>& at = o.read != nullptr ? o.read->at : own.at;
  const bool painted = o.scan != nullptr && support_is_a_part(at, *o.scan);
  const Room room = painted ? scan_with_support_labels(*o.scan, file, at) : file;
  BlockOptions bo;
  bo.points = json_value(model.features, "points", bo.points);
  bo.block_size = o.block_size;
  if (bo.block_size <= 0) {
    std::string why;
    bo.block_size = block_size_for_scans(room, o.scan != nullptr ? *o.scan : room,
                                         json_value(model.features, "block_size", 1.0), &why);
    if (!why.empty()) log::info("{}", why);
  }
  bo.features = parse_feature_mode(json_value(model.features, "mode", std::string("pointnet")));
  // A support of the scan's own points (the file itself, or a labelled copy), or another scan whose
  // descriptors are like the scan's: blocks that cover its kinds of point (data/block_choice.h),
  // the same with or without the descriptor head.
  const bool scans_own = o.scan != nullptr && support_is_the_scans(at);
  double separability = -1;
  SiteDescriptors local;
  SiteDescriptors& d = o.descriptors != nullptr ? *o.descriptors : local;
  if (o.scan != nullptr && !scans_own && o.pick == BlockPick::kSuggest && o.block_ids.empty()) {
    std::string why;
    if (describe_site(*o.scan, room, bo.block_size, 0, d, &why)) {
      separability = d.separability;
    } else {
      log::info("{}: typical blocks only ({})", p, why);
    }
  }
  const double type_weight = support_type_weight(scans_own, separability);
  if (separability >= 0)
    log::info(
        "{}: another scan, whose descriptors a logistic regression tells from the scan's at {:.0f}% balanced "
        "accuracy: {}",
        p, 100 * separability,
        type_weight > 0
            ? fmt::format("under {:.0f}%, its blocks cover the scan's kinds of point as the scan's own would",
                          100 * kTypesCarry)
            : std::string("its typical blocks"));
  if (!painted)
    return select_support_blocks(room, bo, o.shots, o.block_ids, o.seed, o.pick, type_weight,
                                 separability >= 0 ? &d : nullptr);
  // Every block of the scan's grid whose points are painted (labels below the classes' count), a
  // tenth of them at least: a painted point on a block's edge also lies in its neighbour.
  const BlockSet all = support_candidates(room, bo);
  const int32_t outside =
      static_cast<int32_t>(room.class_names.empty() ? s3dis_class_names().size() : room.class_names.size());
  std::vector<int64_t> ids;
  for (int64_t b = 0; b < all.size(); ++b) {
    int64_t painted_points = 0;
    for (int64_t q = 0; q < all.points; ++q)
      painted_points +=
          room.label[static_cast<size_t>(all.point_index[static_cast<size_t>(b * all.points + q)])] < outside;
    if (painted_points * 10 >= all.points) ids.push_back(b);
  }
  PM_CHECK(!ids.empty(), p, ": its painted points fall in no block of at least ", candidate_min_points(room, bo),
           " points of the scan");
  log::info("{}: the scan's own points, painted in {} of its {:g} m blocks: those blocks are the support", p,
            ids.size(), bo.block_size);
  return select_support_blocks(room, bo, static_cast<int>(ids.size()), ids, o.seed, o.pick);
}

Checkpoint scratch_model(const Checkpoint& model, uint64_t seed) {
  Checkpoint out = model;
  out.groups.clear();
  out.groups["params"] = init_pointnet(model.arch, seed);
  out.state = {{"kind", "scratch"}, {"from", json_value(model.state, "kind", "?")}};
  out.config = Json::object();
  return out;
}

std::vector<double> HeldOutScores::mean() const {
  std::vector<double> m(steps.size(), 0.0);
  for (const auto& fold : miou)
    for (size_t s = 0; s < m.size(); ++s) m[s] += fold[s] / static_cast<double>(miou.size());
  return m;
}

HeldOutScores held_out_scores(const Checkpoint& model, const BlockSet& support, const AdaptOptions& recipe,
                              const std::vector<int>& steps, uint64_t seed, const at::Device& device) {
  PM_CHECK(support.size() >= 2, "leave-one-block-out: expected at least 2 support blocks, got ", support.size());
  PM_CHECK(!steps.empty() && std::is_sorted(steps.begin(), steps.end()) && steps.front() >= 0,
           "leave-one-block-out: expected ascending step counts");
  HeldOutScores out;
  out.steps = steps;
  const std::vector<std::string>& space = support.class_names.empty() ? s3dis_class_names() : support.class_names;
  const int classes = static_cast<int>(space.size());
  for (int64_t held = 0; held < support.size(); ++held) {
    std::vector<int64_t> rest;
    for (int64_t b = 0; b < support.size(); ++b)
      if (b != held) rest.push_back(b);
    const BlockSet train = subset_blocks(support, rest), test = subset_blocks(support, {held});
    at::manual_seed(static_cast<int64_t>(seed + static_cast<uint64_t>(held)));
    // Adapted in increments: the model after steps[s] is the model after steps[s-1], s more steps on.
    Checkpoint cur = model;
    int done = 0;
    std::vector<double> fold;
    for (int target : steps) {
      AdaptOptions a = recipe;
      a.steps = target - done;
      if (a.steps > 0 || done == 0) cur = adapt_on_current_stream(cur, train, a, seed, device);
      done = target;
      const std::vector<int32_t> to_class = head_to_class_ids(cur.class_names, space);
      const at::Tensor x =
          at::from_blob(const_cast<float*>(test.data.data()), {1, test.points, kFeatureDim}, at::kFloat)
              .clone()
              .to(device);
      const at::Tensor pred = predict_logits(cur.params().to(device), cur.arch, x).argmax(2).to(at::kCPU).contiguous();
      const int64_t* pd = pred.data_ptr<int64_t>();
      ConfusionMatrix cm(std::max(classes, static_cast<int>(cur.class_names.size())));
      for (int64_t q = 0; q < test.points; ++q) {
        const uint8_t gt = test.label[static_cast<size_t>(q)];
        if (gt >= classes) continue;
        cm.add(to_class[static_cast<size_t>(pd[q])], gt);
      }
      fold.push_back(cm.total() > 0 ? cm.miou() : 0.0);
    }
    out.miou.push_back(fold);
  }
  return out;
}

StepsChoice choose_steps(const Checkpoint& model, const BlockSet& support, const AdaptOptions& recipe, uint64_t seed,
                         const at::Device& device) {
  StepsChoice c;
  c.scores = held_out_scores(model, support, recipe, {0, 5, 10, 20, 40, 60, 100, 150}, seed, device);
  const std::vector<double> m = c.scores.mean();
  size_t best = 0;
  for (size_t s = 1; s < m.size(); ++s)
    if (m[s] > m[best] + 0.005) best = s;
  c.steps = c.scores.steps[best];
  std::string table;
  for (size_t s = 0; s < m.size(); ++s)
    table += fmt::format("{}{} steps {:.1f}", s ? ", " : "", c.scores.steps[s], 100 * m[s]);
  c.why = fmt::format(
      "--steps auto: {} steps, the best mean mIoU of each support block held out in turn while adapting on the other "
      "{} "
      "({}); held-out mIoU %: {}",
      c.steps, support.size() - 1,
      recipe.optimizer == AdaptOptimizer::kSgd ? fmt::format("SGD, lr {:g}", recipe.lr)
                                               : fmt::format("Adam, lr {:g}", recipe.lr),
      table);
  return c;
}

std::vector<uint8_t> support_point_mask(const Room& room, const BlockSet& support) {
  std::vector<int64_t> all(static_cast<size_t>(support.size()));
  for (int64_t b = 0; b < support.size(); ++b) all[static_cast<size_t>(b)] = b;
  const std::vector<int32_t> in = points_in_blocks(room, support, all);
  std::vector<uint8_t> mask(in.size());
  for (size_t i = 0; i < in.size(); ++i) mask[i] = in[i] >= 0;
  return mask;
}

}  // namespace pointmaml
