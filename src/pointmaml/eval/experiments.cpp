#include "pointmaml/eval/experiments.h"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <map>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/data/class_index.h"
#include "pointmaml/data/episode_file.h"
#include "pointmaml/meta/run_log.h"
#include "pointmaml/model/device.h"

namespace fs = std::filesystem;

namespace pointmaml {
namespace {

// The paper's published oAcc (%) — anchors when the data is real S3DIS.
// Table 2: pre-training on Area 1; rows Area 2..6; columns 2w2s, 2w6s, 6w2s, 6w6s.
const double kPaperTable2[5][4] = {{79.7, 81.4, 77.5, 80.5},
                                   {71.2, 75.8, 69.8, 73.6},
                                   {73.5, 77.4, 70.6, 75.0},
                                   {83.7, 86.2, 80.8, 85.5},
                                   {79.9, 81.2, 76.7, 80.9}};
// Table 3: rows = pre-training area 1..6, columns = test area 1..6 (2-way 6-shot); NaN on the diagonal.
const double kNa = std::nan("");
const double kPaperTable3[6][6] = {{kNa, 81.4, 75.8, 77.4, 86.2, 81.2}, {71.1, kNa, 81.2, 76.4, 86.0, 82.0},
                                   {69.0, 75.3, kNa, 70.8, 79.7, 74.5}, {75.4, 78.5, 74.7, kNa, 80.5, 76.7},
                                   {79.2, 82.2, 88.0, 77.8, kNa, 84.7}, {77.0, 80.3, 85.8, 78.6, 83.1, kNa}};
const double kPaperLeaveOneArea = 87.8;

std::string pct(double v) { return std::isnan(v) ? "-" : fmt::format("{:.1f}", 100 * v); }
std::string pct_ci(const Json& iv) {
  if (iv["mean"].is_null()) return "-";
  return fmt::format("{:.1f} ± {:.1f}", 100 * iv["mean"].get<double>(), 100 * iv["ci95"].get<double>());
}
std::string paper(double v) { return std::isnan(v) ? "-" : fmt::format("{:.1f}", v); }
// The experiment's figure as data (viz/plot_spec.h), out_dir/NAME.figure.json: the command draws it.
void write_figure(const std::string& out_dir, const std::string& name, const Json& spec) {
  save_json(out_dir + "/" + name + ".figure.json", spec);
}

double mean_of(const Json& iv) { return iv["mean"].is_null() ? kNa : iv["mean"].get<double>(); }

std::string runs(const ExperimentOptions& o) { return o.runs_dir.empty() ? o.out_dir + "/runs" : o.runs_dir; }

// The blocks of the areas, cut as the preset says (blocks.points, block_size, stride).
BlockSet area_blocks(const Preset& preset, const ExperimentOptions& o, const std::vector<int>& areas) {
  BlockSet b = load_area_blocks(o.data_dir, areas);
  check_blocks_match(preset.blocks, b, o.data_dir);
  return b;
}

std::string anchor_note(const ExperimentOptions& o) {
  return o.s3dis ? "Paper: the published oAcc on S3DIS (TensorFlow, GTX 1080 Ti), the anchors for this table."
                 : "Paper: the published oAcc on real S3DIS. This run used the synthetic dataset, so the paper's "
                   "numbers are NOT comparable; they are shown only as the shape to expect.";
}

Preset with_shape(Preset p, int n_way, int k_shot) {
  p.meta.n_way = n_way;
  p.meta.k_shot = k_shot;
  return p;
}

// How the preset's test episodes are scored: seeded, side by side where its meta-training's tasks are.
EvaluateOptions evaluation(const Preset& p, const std::string& label) {
  EvaluateOptions e{label, true, p.seed};
  e.side_by_side = p.meta.maml.side_by_side;
  return e;
}

// MAML scores of a checkpoint on fixed tasks of one area.
Json score_maml(const Checkpoint& ck, const Preset& preset, const std::vector<Task>& tasks, const std::string& label) {
  const EpisodeScores s = evaluate_episodes("maml", method_predictor("maml", preset, &ck, nullptr), tasks,
                                            kS3disNumClasses, parse_device(preset.device), evaluation(preset, label));
  return s.to_json(s3dis_class_names());
}

Json nway_kshot(const Preset& preset, const ExperimentOptions& o) {
  const std::vector<std::pair<int, int>> shapes = {{2, 2}, {2, 6}, {6, 2}, {6, 6}};
  const BlockSet train = area_blocks(preset, o, {1});
  Table t;
  t.title = "n-way × k-shot after meta-training on Area 1 (the paper's Table 2): oAcc and mIoU (%)";
  t.header = {"test area"};
  for (auto [n, k] : shapes) {
    t.header.push_back(fmt::format("{}w{}s oAcc", n, k));
    t.header.push_back(fmt::format("{}w{}s mIoU", n, k));
    t.header.push_back(fmt::format("{}w{}s paper", n, k));
  }
  Json out = Json::object();
  std::vector<std::vector<std::string>> rows(5);
  Json chart = {{"kind", "bars"},
                {"title", "mIoU after meta-training on Area 1"},
                {"y_label", "mIoU (%)"},
                {"groups", Json::array()},
                {"series", Json::array()}};
  for (int a = 2; a <= 6; ++a) chart["groups"].push_back("Area " + std::to_string(a));
  for (size_t s = 0; s < shapes.size(); ++s) {
    const auto [n, k] = shapes[s];
    const Preset p = with_shape(preset, n, k);
    const Protocol proto = cross_area_protocol({1}, {2, 3, 4, 5, 6});
    const TrainedModel m = meta_train_cached(train, proto, p, fmt::format("{}/maml_A1_{}w{}s", runs(o), n, k), o.stale);
    Json bars = {{"name", fmt::format("{}-way {}-shot", n, k)}, {"value", Json::array()}, {"error", Json::array()}};
    for (int a = 2; a <= 6; ++a) {
      const BlockSet test = area_blocks(preset, o, {a});
      const auto tasks =
          cross_area_test_tasks(test, cross_area_protocol({1}, {a}), n, k, p.eval.test_episodes, p.seed + a);
      const Json j = score_maml(m.ckpt, p, tasks, fmt::format("Area {} {}w{}s", a, n, k));
      out[fmt::format("{}w{}s", n, k)][fmt::format("Area_{}", a)] = j;
      auto& row = rows[static_cast<size_t>(a - 2)];
      if (row.empty()) row.push_back("Area " + std::to_string(a));
      row.push_back(pct_ci(j["oacc_episode"]));
      row.push_back(pct_ci(j["miou_episode"]));
      row.push_back(paper(kPaperTable2[a - 2][s]));
      bars["value"].push_back(100 * mean_of(j["miou_episode"]));
      bars["error"].push_back(100 * j["miou_episode"]["ci95"].get<double>());
    }
    chart["series"].push_back(bars);
  }
  t.rows = rows;
  t.notes = {"oAcc and mIoU: mean ± 95% CI over the fixed test episodes; mIoU over the task's n foreground classes.",
             anchor_note(o)};
  write_figure(o.out_dir, "nway-kshot", chart);
  write_table(o.out_dir, "nway-kshot", t, out);
  return out;
}

Json cross_area(const Preset& preset, const ExperimentOptions& o) {
  const Preset p = with_shape(preset, 2, 6);
  Table t;
  t.title =
      "Cross-area validation, 2-way 6-shot (the paper's Table 3): rows = pre-training area, columns = test area; oAcc "
      "% (paper)";
  t.header = {"pre-training"};
  for (int b = 1; b <= 6; ++b) t.header.push_back("Area " + std::to_string(b));
  Json out = Json::object();
  std::vector<BlockSet> areas;
  for (int a = 1; a <= 6; ++a) areas.push_back(area_blocks(preset, o, {a}));
  for (int a = 1; a <= 6; ++a) {
    const TrainedModel m = meta_train_cached(areas[static_cast<size_t>(a - 1)], cross_area_protocol({a}, {a % 6 + 1}),
                                             p, fmt::format("{}/maml_A{}_2w6s", runs(o), a), o.stale);
    std::vector<std::string> row = {"Area " + std::to_string(a)};
    for (int b = 1; b <= 6; ++b) {
      if (a == b) {
        row.push_back("—");
        continue;
      }
      const auto tasks = cross_area_test_tasks(areas[static_cast<size_t>(b - 1)], cross_area_protocol({a}, {b}), 2, 6,
                                               p.eval.test_episodes, p.seed + b);
      const Json j = score_maml(m.ckpt, p, tasks, fmt::format("A{} → A{}", a, b));
      out[fmt::format("Area_{}", a)][fmt::format("Area_{}", b)] = j;
      row.push_back(fmt::format("{} ({}) mIoU {}", pct(mean_of(j["oacc_episode"])), paper(kPaperTable3[a - 1][b - 1]),
                                pct(mean_of(j["miou_episode"]))));
    }
    t.rows.push_back(row);
  }
  t.notes = {"Cells: our oAcc (paper's oAcc) and our mIoU, means over the fixed test episodes.", anchor_note(o)};
  write_table(o.out_dir, "cross-area", t, out);
  return out;
}

Json leave_one_area(const Preset& preset, const ExperimentOptions& o) {
  const Protocol proto = cross_area_protocol({1, 2, 3, 4, 5}, {6});
  const BlockSet train = area_blocks(preset, o, {1, 2, 3, 4, 5});
  const BlockSet test = area_blocks(preset, o, {6});
  const TrainedModel m =
      meta_train_cached(train, proto, preset,
                        fmt::format("{}/maml_A12345_{}w{}s", runs(o), preset.meta.n_way, preset.meta.k_shot), o.stale);
  const auto tasks = cross_area_test_tasks(test, proto, preset.meta.n_way, preset.meta.k_shot,
                                           preset.eval.test_episodes, preset.seed + 6);
  const Json j = score_maml(m.ckpt, preset, tasks, "Areas 1-5 → 6");
  Table t;
  t.title = fmt::format("Areas 1–5 → Area 6, {}-way {}-shot", preset.meta.n_way, preset.meta.k_shot);
  t.header = {"", "oAcc %", "mIoU %", "mIoU with background %", "paper oAcc %"};
  t.rows = {{"MAML (ours)", pct_ci(j["oacc_episode"]), pct_ci(j["miou_episode"]), pct_ci(j["miou_with_background"]),
             paper(kPaperLeaveOneArea)}};
  t.notes = {anchor_note(o)};
  Json out = {{"maml", j}};
  write_table(o.out_dir, "leave-one-area", t, out);
  return out;
}

// The trained models of the methods table, each trained (or its cached run reused) when first asked for.
class MethodModels {
 public:
  MethodModels(const Preset& preset, const ExperimentOptions& o, const BlockSet& train, const Protocol& proto,
               std::string tag)
      : preset_(preset), o_(o), train_(train), proto_(proto), tag_(std::move(tag)) {}

  // A meta-trained variant: maml, fomaml or anil.
  TrainedModel& meta(const std::string& variant) {
    if (models_.count(variant) == 0) {
      Preset p = preset_;
      if (variant == "fomaml") p.meta.maml.first_order = true;
      if (variant == "anil") p.meta.maml.anil = true;
      models_[variant] =
          meta_train_cached(train_, proto_, p, fmt::format("{}/{}_{}", runs(o_), variant, tag_), o_.stale);
    }
    return models_[variant];
  }
  TrainedModel& pretrained() {
    if (models_.count("pretrain") == 0)
      models_["pretrain"] = pretrain_cached(train_, nullptr, proto_, preset_, runs(o_) + "/pretrain_A12345", o_.stale);
    return models_["pretrain"];
  }

 private:
  const Preset& preset_;
  const ExperimentOptions& o_;
  const BlockSet& train_;
  const Protocol& proto_;
  std::string tag_;
  std::map<std::string, TrainedModel> models_;
};

// Method `name` scored on the test tasks, with its training time.
Json score_method(const std::string& name, MethodModels& models, const Preset& preset, const std::vector<Task>& tasks,
                  std::vector<double>& miou_fg) {
  const Checkpoint* meta = nullptr;
  const Checkpoint* pre = nullptr;
  double train_s = 0;
  if (name == "maml" || name == "unadapted" || name == "fomaml" || name == "anil") {
    TrainedModel& m = models.meta(name == "unadapted" ? "maml" : name);
    meta = &m.ckpt;
    train_s = m.seconds;
  } else if (name != "scratch") {
    pre = &models.pretrained().ckpt;
    train_s = models.pretrained().seconds;
  }
  const std::string method = name == "fomaml" ? "maml" : name;
  Preset p = preset;
  const EpisodeScores s = evaluate_episodes(name, method_predictor(method, p, meta, pre), tasks, kS3disNumClasses,
                                            parse_device(preset.device), evaluation(preset, name));
  Json j = s.to_json(s3dis_class_names());
  j["training_seconds"] = train_s;
  miou_fg = s.miou_fg;
  return j;
}

// Each method against MAML on the same episodes: the paired difference with its 95% t interval,
// as the rows' last column and in `out`.
void add_paired_vs_maml(Table& t, const std::map<std::string, std::vector<double>>& per_episode, Json& out) {
  const auto maml = per_episode.find("maml");
  for (auto& row : t.rows) {
    if (maml == per_episode.end() || row[0] == "maml") {
      row.push_back("—");
      continue;
    }
    std::vector<double> diff;
    const std::vector<double>& mine = per_episode.at(row[0]);
    for (size_t i = 0; i < mine.size() && i < maml->second.size(); ++i) diff.push_back(mine[i] - maml->second[i]);
    const Interval d = mean_interval_t(diff);
    const bool apart = d.count >= 2 && std::abs(d.mean) > d.half_width;
    row.push_back(fmt::format("{:+.1f} ± {:.1f}{}", 100 * d.mean, 100 * d.half_width,
                              apart ? (d.mean > 0 ? " (above)" : " (below)") : ""));
    out[row[0]]["paired_vs_maml"] = {{"mean", d.mean}, {"ci95", d.half_width}, {"episodes", d.count}};
  }
}

Json methods(const Preset& preset, const ExperimentOptions& o) {
  const Protocol proto = cross_area_protocol({1, 2, 3, 4, 5}, {6});
  const BlockSet train = area_blocks(preset, o, {1, 2, 3, 4, 5});
  const BlockSet test = area_blocks(preset, o, {6});
  const int n = preset.meta.n_way, k = preset.meta.k_shot;
  std::vector<std::string> names = o.methods;
  if (names.empty())
    names = {"maml", "fomaml", "anil", "unadapted", "scratch", "finetune", "finetune-head", "protonet"};
  MethodModels models(preset, o, train, proto, fmt::format("A12345_{}w{}s", n, k));
  const auto tasks = cross_area_test_tasks(test, proto, n, k, preset.eval.test_episodes, preset.seed + 6);
  Table t;
  t.title = fmt::format("Methods on the same {} test episodes: Areas 1–5 → Area 6, {}-way {}-shot", tasks.size(), n, k);
  t.header = {"method", "mIoU %", "mIoU with bg %", "oAcc %", "adapt s/task", "training s", "mIoU − maml, paired"};
  std::map<std::string, std::vector<double>> per_episode;  // foreground mIoU of each method on each episode
  Json out = Json::object();
  // The plots' bitmap font is ASCII.
  Json chart = {{"kind", "bars"},
                {"y_label", "%"},
                {"width", 1000},
                {"groups", Json::array({"mIoU", "oAcc"})},
                {"series", Json::array()},
                {"title", fmt::format("Methods on the same {} test episodes: Areas 1-5 -> Area 6, {}-way {}-shot",
                                      tasks.size(), n, k)}};
  for (const std::string& name : names) {
    const Json j = score_method(name, models, preset, tasks, per_episode[name]);
    out[name] = j;
    t.rows.push_back({name, pct_ci(j["miou_episode"]), pct_ci(j["miou_with_background"]), pct_ci(j["oacc_episode"]),
                      fmt::format("{:.2f}", j["seconds_per_task"].get<double>()),
                      fmt::format("{:.0f}", j["training_seconds"].get<double>())});
    chart["series"].push_back(
        {{"name", name},
         {"value", {100 * mean_of(j["miou_episode"]), 100 * mean_of(j["oacc_episode"])}},
         {"error", {100 * j["miou_episode"]["ci95"].get<double>(), 100 * j["oacc_episode"]["ci95"].get<double>()}}});
  }
  add_paired_vs_maml(t, per_episode, out);
  t.notes = {
      "maml: second-order MAML adapted with SGD; fomaml: first-order meta-training; anil: inner loop on the head only; "
      "unadapted: the meta-trained weights with no adaptation step; scratch: PointNet from random weights trained on "
      "the support only; finetune / finetune-head: supervised pre-training on Areas 1–5 (13 classes), a new head, "
      "then the support (whole network / head only); protonet: cosine nearest prototype of pre-trained features.",
      "mIoU over the n foreground classes per episode, mean ± 95% CI over episodes; training s: meta-training or "
      "pre-training time, summed from the run's log.jsonl (the same when a cached run is reused); mIoU − maml, "
      "paired: the method's mIoU minus MAML's on each episode, mean ± 95% t interval; (above)/(below) where the "
      "interval excludes 0, otherwise the table does not show a difference."};
  write_figure(o.out_dir, "methods", chart);
  write_table(o.out_dir, "methods", t, out);
  return out;
}

// The published accumulated mIoU on real S3DIS under each protocol: per method, (column, S0, S1).
struct Anchor {
  const char* method;
  std::vector<std::array<const char*, 3>> cells;  // {"2w1s", S0, S1}
};
const std::vector<Anchor>& published(Benchmark b) {
  // attMPTI (CVPR 2021) Table 1; COSeg (CVPR 2024) Table 1, the field re-evaluated without the leak.
  static const std::vector<Anchor> attmpti = {{"ProtoNet", {{"2w1s", "48.4", "50.0"}}},
                                              {"attMPTI", {{"2w1s", "53.8", "55.9"}}}};
  static const std::vector<Anchor> coseg = {{"attMPTI", {{"2w1s", "31.1", "29.6"}}},
                                            {"QGPA", {{"2w1s", "25.5", "26.3"}}},
                                            {"COSeg", {{"1w1s", "46.3", "48.1"}, {"2w1s", "37.4", "36.5"}}}};
  return b == Benchmark::kAttMpti ? attmpti : coseg;
}

// The table's note on what the protocol did.
std::string protocol_note(const Preset& p) {
  if (p.eval.protocol == Benchmark::kCoSeg)
    return fmt::format(
        "Protocol: COSeg's (CVPR 2024): attMPTI's 1 m blocks, one random point per {} m voxel, then up to {} points "
        "uniformly, never looking at labels, no padding (a block with fewer points repeats some, labelled as no "
        "point: never trained on or scored); {}-d input; test-class points in training queries (and in "
        "pre-training) ignored; fixed test episodes, {} per combination for 1-way and {} for 2-way.",
        p.blocks.voxel, p.blocks.points, p.arch.in_dim,
        p.eval.episodes_one_way > 0 ? p.eval.episodes_one_way : p.eval.episodes_per_combination,
        p.eval.episodes_per_combination);
  return p.eval.sample_points > 0
             ? fmt::format(
                   "Protocol: attMPTI's (CVPR 2021): 1 m blocks stored with up to {} points, each episode "
                   "drawing {} per block with attMPTI's sampler (⌊π_c·M⌋ of the episode class's points first, "
                   "then uniformly: the target is denser than in the scan, which COSeg showed leaks it); "
                   "{}-d input; {} fixed test episodes per combination.",
                   p.blocks.points, p.eval.sample_points, p.arch.in_dim, p.eval.episodes_per_combination)
             : fmt::format(
                   "Protocol: attMPTI's blocks (1 m, stride 1) sampled uniformly to {} points when cut (not "
                   "attMPTI's class-biased sampler: set eval.sample_points for it); {}-d input; {} fixed test "
                   "episodes per combination.",
                   p.blocks.points, p.arch.in_dim, p.eval.episodes_per_combination);
}

// The fixed test episodes of one table cell, written once and reused so that every method sees the same tasks.
std::vector<Task> cell_episodes(const BlockSet& blocks, const ClassIndex& index, const Protocol& proto, const Preset& p,
                                const std::string& ep_path, const ExperimentOptions& o) {
  const int n = p.meta.n_way, k = p.meta.k_shot;
  const int per_combination =
      n == 1 && p.eval.episodes_one_way > 0 ? p.eval.episodes_one_way : p.eval.episodes_per_combination;
  // Reused only when drawn as asked now (protocol, seed, tasks per combination); otherwise set aside.
  const Json ep_meta = {{"protocol", "cross-class"},
                        {"benchmark", benchmark_name(proto.benchmark)},
                        {"sample_points", proto.sampling.points},
                        {"fold", proto.fold},
                        {"n_way", n},
                        {"k_shot", k},
                        {"seed", p.seed},
                        {"episodes_per_combination", per_combination}};
  std::vector<Task> tasks;
  if (fs::exists(ep_path)) {
    const EpisodeSet set = load_episodes(ep_path, blocks);
    const std::vector<std::string> diff = json_differences(ep_meta, set.meta);
    if (diff.empty()) {
      for (size_t e = 0; e < set.episodes.size(); ++e)
        tasks.push_back(make_test_task(blocks, set.episodes[e], proto, p.seed, e));
      return tasks;
    }
    log::warn("{}: drawn with another {}; kept as {} and drawn again", ep_path, diff.front(), set_aside(ep_path));
  }
  TestEpisodeOptions te;
  te.n_way = n;
  te.k_shot = k;
  te.episodes_per_combination = per_combination;
  te.seed = p.seed;
  tasks = make_test_episodes(blocks, index, proto, te);
  EpisodeSet set;
  set.episodes = specs_of(tasks);
  set.blocks = blocks_identity(blocks, o.data_dir);
  set.meta = ep_meta;
  save_episodes(ep_path, set);
  return tasks;
}

Json cross_class(const Preset& preset, const ExperimentOptions& o) {
  const BlockSet blocks = area_blocks(preset, o, {1, 2, 3, 4, 5, 6});
  const ClassIndex index = class_index_for(blocks);
  const Benchmark bench = preset.eval.protocol;
  const bool coseg = bench == Benchmark::kCoSeg;
  Table t;
  t.title =
      fmt::format("Cross-class benchmark, {} protocol (1 m blocks, S0/S1 folds): mIoU % over the test fold's classes",
                  coseg ? "COSeg's" : "attMPTI's");
  t.header = {"method"};
  // Per-episode mean ± 95% CI (ours) and the accumulated figure the field reports (IoU of each test
  // class over all test episodes, mean over the classes).
  std::vector<std::vector<std::string>> rows = {
      {"maml per episode"}, {"maml accumulated"}, {"protonet per episode"}, {"protonet accumulated"}};
  Json out = Json::object();
  out["protocol"] = benchmark_name(bench);
  // The shapes each paper reports: attMPTI 2/3-way, COSeg 1/2-way; 1 and 5 shots.
  const std::vector<int> ways = coseg ? std::vector<int>{1, 2} : std::vector<int>{2, 3};
  for (int fold = 0; fold < 2; ++fold) {
    const Protocol proto = cross_class_protocol(fold, bench, PointSampling{preset.eval.sample_points, true});
    const TrainedModel pre =
        pretrain_cached(blocks, nullptr, proto, preset, fmt::format("{}/pretrain_fold{}", runs(o), fold), o.stale);
    for (int n : ways) {
      for (int k : {1, 5}) {
        const std::string shape = fmt::format("{}w{}s", n, k), col = fmt::format("S{} {}", fold, shape);
        t.header.push_back(col);
        const Preset p = with_shape(preset, n, k);
        const TrainedModel m =
            meta_train_cached(blocks, proto, p, fmt::format("{}/maml_fold{}_{}", runs(o), fold, shape), o.stale);
        const std::vector<Task> tasks =
            cell_episodes(blocks, index, proto, p, fmt::format("{}/episodes_fold{}_{}.json", runs(o), fold, shape), o);
        const auto dev = parse_device(p.device);
        const Json jm = evaluate_episodes("maml", method_predictor("maml", p, &m.ckpt, nullptr), tasks,
                                          kS3disNumClasses, dev, evaluation(p, col + " maml"))
                            .to_json(s3dis_class_names());
        const Json jp = evaluate_episodes("protonet", method_predictor("protonet", p, nullptr, &pre.ckpt), tasks,
                                          kS3disNumClasses, dev, evaluation(p, col + " protonet"))
                            .to_json(s3dis_class_names());
        out[col] = {{"maml", jm}, {"protonet", jp}, {"episodes", tasks.size()}};
        rows[0].push_back(pct_ci(jm["miou_episode"]));
        rows[1].push_back(fmt::format("{:.1f}", 100 * jm["miou"].get<double>()));
        rows[2].push_back(pct_ci(jp["miou_episode"]));
        rows[3].push_back(fmt::format("{:.1f}", 100 * jp["miou"].get<double>()));
      }
    }
  }
  // The anchors: published accumulated mIoU on real S3DIS, under this protocol.
  for (const Anchor& a : published(bench)) {
    std::vector<std::string> row = {
        fmt::format("published {} ({} protocol; real S3DIS)", a.method, coseg ? "COSeg's" : "attMPTI's")};
    for (size_t c = 1; c < t.header.size(); ++c) {
      std::string v = "—";
      for (const auto& [column, s0, s1] : a.cells) {
        if (t.header[c] == fmt::format("S0 {}", column)) v = s0;
        if (t.header[c] == fmt::format("S1 {}", column)) v = s1;
      }
      row.push_back(v);
    }
    rows.push_back(row);
  }
  t.rows = rows;
  t.notes = {
      "S0 = {beam, board, bookcase, ceiling, chair, column}, S1 = {door, floor, sofa, table, wall, window}; "
      "clutter is always background. Column S<i>: test on fold i, train on the other fold.",
      "Fixed test episodes (one query block per way), written to runs/episodes_*.json and reused by every method. "
      "'per episode': mean ± 95% CI over episodes of the foreground mIoU (ours); 'accumulated': each test class's "
      "IoU over all test episodes, mean over the classes (the figure the field reports).",
      protocol_note(preset),
      "The published rows are real S3DIS under the protocol named (attMPTI's and COSeg's tables); rows from "
      "synthetic data are not comparable with them."};
  write_table(o.out_dir, "cross-class", t, out);
  return out;
}

Json lr_sweep(const Preset& preset, const ExperimentOptions& o) {
  const BlockSet train = area_blocks(preset, o, {1});
  const Protocol proto = cross_area_protocol({1}, {2});
  Json series = Json::array();
  Table t;
  t.title = "Meta learning rate α (the paper's Fig. 2): query loss during meta-training on Area 1";
  t.header = {"alpha", "first loss", "last loss (mean of last 10%)", "min loss"};
  Json out = Json::object();
  std::string csv = "step";
  std::vector<std::vector<double>> curves;
  for (double lr : {1e-2, 1e-3, 1e-4}) {
    Preset p = preset;
    p.meta.meta_lr = lr;
    const std::string dir = fmt::format("{}/lr_{:g}", runs(o), lr);
    meta_train_cached(train, proto, p, dir, o.stale);
    std::vector<double> xs, ys;
    std::vector<double> raw;
    for (const Json& e : RunLog::read(dir + "/log.jsonl")) {
      if (e.contains("query_loss")) raw.push_back(e["query_loss"].get<double>());
    }
    // A trailing mean over ~2% of the run, as loss curves are usually drawn.
    const size_t w = std::max<size_t>(1, raw.size() / 50);
    double acc = 0;
    for (size_t i = 0; i < raw.size(); ++i) {
      acc += raw[i];
      if (i >= w) acc -= raw[i - w];
      xs.push_back(static_cast<double>(i + 1));
      ys.push_back(acc / static_cast<double>(std::min(i + 1, w)));
    }
    curves.push_back(ys);
    csv += fmt::format(",alpha_{:g}", lr);
    double tail = 0, mn = 1e30;
    const size_t from = raw.size() - std::max<size_t>(1, raw.size() / 10);
    for (size_t i = from; i < raw.size(); ++i) tail += raw[i];
    for (double v : raw) mn = std::min(mn, v);
    tail /= static_cast<double>(raw.size() - from);
    t.rows.push_back({fmt::format("{:g}", lr), fmt::format("{:.3f}", raw.empty() ? kNa : raw.front()),
                      fmt::format("{:.3f}", tail), fmt::format("{:.3f}", mn)});
    out[fmt::format("{:g}", lr)] = {{"loss", raw}, {"last", tail}};
    series.push_back({{"name", fmt::format("alpha = {:g}", lr)}, {"x", xs}, {"y", ys}});
  }
  csv += "\n";
  size_t len = 0;
  for (const auto& c : curves) len = std::max(len, c.size());
  for (size_t i = 0; i < len; ++i) {
    csv += std::to_string(i + 1);
    for (const auto& c : curves) csv += i < c.size() ? fmt::format(",{:.5f}", c[i]) : ",";
    csv += "\n";
  }
  write_file_atomic(o.out_dir + "/lr-sweep-curves.csv", csv);
  write_figure(o.out_dir, "lr-sweep",
               {{"kind", "lines"},
                {"title", "Query loss during meta-training (smoothed)"},
                {"x_label", "meta-step"},
                {"y_label", "query loss"},
                {"svg", true},
                {"series", series}});
  t.notes = {"The paper chose α = 1e-3: too large or too small slows convergence."};
  write_table(o.out_dir, "lr-sweep", t, out);
  return out;
}

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace

std::string Table::markdown() const {
  std::string s = "### " + title + "\n\n|";
  for (const auto& h : header) s += " " + h + " |";
  s += "\n|";
  for (size_t i = 0; i < header.size(); ++i) s += "---|";
  s += "\n";
  for (const auto& r : rows) {
    s += "|";
    for (const auto& c : r) s += " " + c + " |";
    s += "\n";
  }
  for (const auto& n : notes) s += "\n" + n + "\n";
  return s;
}

std::string Table::csv() const {
  std::string s;
  for (size_t i = 0; i < header.size(); ++i) s += (i ? "," : "") + csv_cell(header[i]);
  s += "\n";
  for (const auto& r : rows) {
    for (size_t i = 0; i < r.size(); ++i) s += (i ? "," : "") + csv_cell(r[i]);
    s += "\n";
  }
  return s;
}

void write_table(const std::string& out_dir, const std::string& name, const Table& table, const Json& json) {
  ensure_directory(out_dir);
  write_file_atomic(out_dir + "/" + name + ".md", table.markdown());
  write_file_atomic(out_dir + "/" + name + ".csv", table.csv());
  save_json(out_dir + "/" + name + ".json", Json{{"title", table.title}, {"results", json}});
}

const std::vector<std::string>& experiment_names() {
  static const std::vector<std::string> names = {"nway-kshot", "cross-area",  "leave-one-area",
                                                 "methods",    "cross-class", "lr-sweep"};
  return names;
}

Json run_experiment(const std::string& name, const Preset& preset, const ExperimentOptions& o) {
  ensure_directory(o.out_dir);
  ensure_directory(runs(o));
  save_json(o.out_dir + "/" + name + ".preset.json", preset.to_json());
  if (name == "nway-kshot") return nway_kshot(preset, o);
  if (name == "cross-area") return cross_area(preset, o);
  if (name == "leave-one-area") return leave_one_area(preset, o);
  if (name == "methods") return methods(preset, o);
  if (name == "cross-class") return cross_class(preset, o);
  if (name == "lr-sweep") return lr_sweep(preset, o);
  std::string valid;
  for (const auto& n : experiment_names()) valid += (valid.empty() ? "" : ", ") + n;
  fail(cat("experiment: expected one of ", valid, "; got '", name, "'"));
}

}  // namespace pointmaml
