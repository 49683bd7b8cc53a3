// pointmaml demo: the whole mission on a laptop — synthetic S3DIS, blocks, MAML meta-training,
// few-shot adaptation against the baselines, whole-room segmentation, pictures and a report.
// Each stage is the same command a user runs (this binary, as a child process); finished
// stages are reused, so an interrupted demo continues where it stopped.
#include <fmt/format.h>
#include <unistd.h>

#include <filesystem>

#include "pointmaml/cli/command.h"
#include "pointmaml/cli/label_file.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/config.h"
#include "pointmaml/data/block_store.h"
#include "pointmaml/io/class_map.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/viz/figure.h"
#include "pointmaml/viz/legend.h"
#include "pointmaml/viz/palette.h"
#include "pointmaml/viz/render.h"

namespace fs = std::filesystem;

namespace {

using namespace pointmaml;

struct Opts {
  std::string out = "demo", s3dis, device = "auto", config;
  std::string room;  // Area 6 room to segment (default: the first office)
};

std::string self_exe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("pointmaml") : p.string();
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

void stage(int n, const std::string& what) { std::fprintf(stderr, "\n== demo %d/5: %s\n", n, what.c_str()); }

void sh(const std::vector<std::string>& args) {
  std::string cmd = quote(self_exe());
  if (cli::global().threads > 0) cmd += " --threads " + std::to_string(cli::global().threads);
  for (const auto& a : args) cmd += " " + quote(a);
  std::fprintf(stderr, "$ pointmaml");
  for (const auto& a : args) std::fprintf(stderr, " %s", a.c_str());
  std::fprintf(stderr, "\n");
  const int rc = std::system(cmd.c_str());
  PM_CHECK(rc == 0, "demo: the stage `pointmaml ", args.empty() ? "" : args[0], "` failed (exit ", rc,
           "); fix the error above and run `make demo` again: finished stages are reused");
}

std::string default_config() {
  for (const std::string& c :
       {std::string("configs/demo-cpu.json"), std::string(PM_SOURCE_CONFIGS) + "/demo-cpu.json"}) {
    if (fs::exists(c)) return c;
  }
  fail("demo: expected configs/demo-cpu.json (run from the repository root or pass --config)");
}

// What the preset says about the demo's blocks and tasks, and where each stage writes.
struct Plan {
  BlocksPreset blocks;
  int n_way = 2, k_shot = 5;
  std::string config, raw, prepared, blocks_dir, results, runs, seg, local;
  std::string site_run() const { return runs + "/site_local_A1234"; }

  // `pointmaml blocks` of `prepared` into `out` as the preset cuts them, plus `extra` flags.
  std::vector<std::string> blocks_args(const std::string& from, const std::string& out,
                                       std::vector<std::string> extra) const {
    std::vector<std::string> args = {
        "blocks", "--prepared", from, "--out-dir", out, "--points", std::to_string(blocks.points)};
    if (blocks.block_size > 0) args.insert(args.end(), {"--block-size", fmt::format("{}", blocks.block_size)});
    if (blocks.stride > 0) args.insert(args.end(), {"--stride", fmt::format("{}", blocks.stride)});
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }
};

Plan make_plan(const Opts& o) {
  Plan p;
  p.config = o.config.empty() ? default_config() : o.config;
  const Json preset = load_json(p.config);
  const Json bj = json_value(preset, "blocks", Json::object());
  p.blocks = {json_value(bj, "points", 1024),
              json_value(bj, "block_size", 0.0),
              json_value(bj, "stride", 0.0),
              json_value(bj, "voxel", 0.0),
              json_value(bj, "features", std::string()),
              json_value(bj, "padding", std::string())};
  p.n_way = json_value(preset.at("meta_train"), "n_way", 2);
  p.k_shot = json_value(preset.at("meta_train"), "k_shot", 5);
  p.raw = o.s3dis.empty() ? o.out + "/data/raw" : o.s3dis;
  p.prepared = o.out + "/data/prepared";
  p.blocks_dir = o.out + "/data/blocks";
  p.results = o.out + "/results";
  p.runs = o.out + "/runs";
  p.seg = o.out + "/segment";
  p.local = o.out + "/data/blocks_local";
  return p;
}

// A synthetic dataset at `out` (reused when complete).
void synth_once(const std::string& out, std::vector<std::string> extra) {
  if (fs::exists(out + "/.complete")) {
    std::fprintf(stderr, "reusing %s\n", out.c_str());
    return;
  }
  std::vector<std::string> args = {"synth", "--out", out};
  args.insert(args.end(), extra.begin(), extra.end());
  sh(args);
  std::string note = "synth";
  for (const auto& e : extra) note += " " + e;
  write_file_atomic(out + "/.complete", note + "\n");
}

// Stage 2: rooms prepared, cut into the preset's blocks (blocks cut for another preset are cut again).
void prepare_blocks(const Plan& p) {
  sh({"prepare", "--s3dis", p.raw, "--out", p.prepared});
  bool have_blocks = true;
  for (int a = 1; a <= 6; ++a)
    have_blocks = have_blocks && fs::exists(p.blocks_dir + "/Area_" + std::to_string(a) + ".h5");
  if (have_blocks) {
    try {
      check_blocks_match(p.blocks, load_blocks(p.blocks_dir + "/Area_1.h5"), p.blocks_dir);
    } catch (const Error& e) {
      std::fprintf(stderr, "%s: cutting them again\n", e.what());
      have_blocks = false;
    }
  }
  if (have_blocks) {
    std::fprintf(stderr, "reusing %s\n", p.blocks_dir.c_str());
    return;
  }
  sh(p.blocks_args(p.prepared, p.blocks_dir, {}));
}

// Stage 4, first half: the site model (the prior for new scans) learns block-local geometry
// features (xyz from the block's own minimum, rgb, and each point's linearity, planarity and
// normal direction in the scan: data/local_geometry.h), which mean the same on a partial real scan
// as on a whole synthetic room; PointNet's room-normalised ones do not (README "Real scans"). On
// synthetic data it learns from domain-randomised rooms (virtual scans with occlusion, wider
// colour and noise, dropouts) with augmented tasks (README "Real scans": level or slightly ahead
// of the plain prior there). Best.ckpt is chosen on Area 5, never on the test area.
void train_site_prior(const Opts& o, const Plan& p) {
  std::string prior_prepared = p.prepared;
  if (o.s3dis.empty()) {
    const std::string raw_dr = o.out + "/data/raw_randomized";
    prior_prepared = o.out + "/data/prepared_randomized";
    synth_once(raw_dr, {"--randomize", "1"});
    sh({"prepare", "--s3dis", raw_dr, "--out", prior_prepared});
  }
  // Blocks cut from other rooms (an earlier demo's plain synthetic ones) or with other features
  // (an earlier demo's normalised ones) are cut again.
  const std::string source_note = p.local + "/.source", source = prior_prepared + "\nfeatures geometry";
  const bool have_local =
      fs::exists(p.local + "/Area_5.h5") && fs::exists(source_note) && read_file(source_note) == source;
  if (!have_local) {
    sh(p.blocks_args(prior_prepared, p.local, {"--features", "geometry"}));
    write_file_atomic(source_note, source);
  }
  std::vector<std::string> mt = {
      "meta-train", "--protocol", "site",      "--out",        p.site_run(),           "--config", p.config,
      "--device",   o.device,     "--augment", "--val-blocks", p.local + "/Area_5.h5", "--blocks"};
  for (int a = 1; a <= 4; ++a) mt.push_back(p.local + "/Area_" + std::to_string(a) + ".h5");
  sh(mt);
  // The model recommended for a new scan (adapt / segment --support / site-eval start from it).
  write_file_atomic(o.out + "/prior.ckpt", read_file(p.site_run() + "/best.ckpt"));
}

// The room to segment: --room, else the first Area 6 office by name.
std::string pick_room(const Opts& o, const std::string& prepared) {
  if (!o.room.empty()) return o.room;
  std::string room;
  for (const auto& e : fs::directory_iterator(prepared)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("Area_6_office", 0) == 0 && e.path().extension() == ".npy" &&
        (room.empty() || name < fs::path(room).filename().string())) {
      room = e.path().string();
    }
  }
  PM_CHECK(!room.empty(), prepared, ": expected an Area_6 office to segment, found none; pass --room FILE");
  return room;
}

// Original / ground truth / prediction / errors of the segmented room, side by side.
void room_figure(const std::string& room, const std::string& stem, const std::string& out_png, int k_shot) {
  const Room r = read_cloud(room);
  std::vector<int32_t> pred;
  for (int64_t v : cli::read_labels(stem + ".labels.npy")) pred.push_back(static_cast<int32_t>(v));
  RenderOptions ro;
  ro.width = 640;
  ro.height = 480;
  ro.legend = false;
  std::vector<Image> row;
  for (ColorMode m : {ColorMode::kRgb, ColorMode::kLabel, ColorMode::kPred, ColorMode::kError}) {
    ro.color = m;
    row.push_back(render_cloud(r, &pred, s3dis_class_names(), ro));
  }
  GridOptions go;
  std::vector<int32_t> present = r.label;
  present.insert(present.end(), pred.begin(), pred.end());
  go.legend = legend_for_labels(present, s3dis_class_names(), palette_for(s3dis_class_names()));
  save_png(
      out_png,
      make_grid({row}, {fs::path(room).stem().string()}, {"original", "ground truth", "prediction", "errors (red)"},
                "Whole-room segmentation after adapting on " + std::to_string(k_shot) + " labelled blocks", go));
}

// The methods table and the whole-room line, as the demo's last words.
void print_summary(const Opts& o, const Plan& p, const std::string& room, const std::string& stem) {
  const Json m = load_json(p.results + "/methods.json")["results"];
  std::printf("\npointmaml demo — Areas 1-5 -> Area 6, %d-way %d-shot (synthetic S3DIS%s)\n", p.n_way, p.k_shot,
              o.s3dis.empty() ? "" : ": real S3DIS");
  std::printf("%-14s %16s %16s\n", "method", "mIoU %", "oAcc %");
  for (auto it = m.begin(); it != m.end(); ++it) {
    const Json& mi = it.value()["miou_episode"];
    const Json& oa = it.value()["oacc_episode"];
    std::printf("%-14s %9.1f ± %4.1f %9.1f ± %4.1f\n", it.key().c_str(), 100 * json_value(mi, "mean", 0.0),
                100 * json_value(mi, "ci95", 0.0), 100 * json_value(oa, "mean", 0.0),
                100 * json_value(oa, "ci95", 0.0));
  }
  const Json s = load_json(stem + ".summary.json");
  if (s.contains("metrics")) {
    std::printf(
        "\nwhole room %s: oAcc %.1f%%, mIoU %.1f%% over the %lld points outside the %d support blocks "
        "(%lld support points not scored; %.0f points/s)\n",
        fs::path(room).stem().c_str(), 100 * s["metrics"].value("oacc", 0.0), 100 * s["metrics"].value("miou", 0.0),
        json_value(s, "scored_points", 0LL), p.k_shot, json_value(s, "support_points_not_scored", 0LL),
        json_value(s, "points_per_s", 0.0));
  }
  std::printf("\nreport: %s/report.html   tables: %s/methods.md   figure: %s/figure.png\n", o.out.c_str(),
              p.results.c_str(), p.seg.c_str());
  std::printf(
      "prior for your own scans: %s/prior.ckpt (pointmaml segment --model %s/prior.ckpt --input SCAN --support "
      "LABELLED --compare --out seg/)\n",
      o.out.c_str(), o.out.c_str());
}

void run(const Opts& o) {
  const Plan p = make_plan(o);
  ensure_directory(o.out);
  stage(1, o.s3dis.empty() ? "generate the synthetic S3DIS-format dataset (6 areas)" : "use the S3DIS tree " + o.s3dis);
  if (o.s3dis.empty()) synth_once(p.raw, {});

  stage(2, "prepare the rooms and cut them into 1 m blocks");
  prepare_blocks(p);

  stage(3, fmt::format("meta-train PointNet with MAML on Areas 1-5, pre-train the baselines; then (4) adapt to Area 6 "
                       "with {}-way {}-shot tasks and (5) score every method on the same episodes",
                       p.n_way, p.k_shot));
  // The MAML variants (first order, ANIL) are in `pointmaml experiment methods`; the demo keeps
  // to MAML against the baselines so that it fits in minutes.
  sh({"experiment", "methods", "--data", p.blocks_dir, "--out", p.results, "--runs", p.runs, "--config", p.config,
      "--device", o.device, "--methods", "maml,unadapted,scratch,finetune,finetune-head,protonet"});

  stage(4,
        "site adaptation: meta-train in the full label space on Areas 1-4 (best.ckpt chosen on Area 5, never on the "
        "test area), adapt on k labelled blocks of an Area 6 room, segment the rest of it");
  train_site_prior(o, p);
  const std::string room = pick_room(o, p.prepared);
  // The adaptation recipe is the checkpoint's (the one its validation used); the support blocks'
  // points are left out of the room's score.
  sh({"segment", "--model", p.site_run() + "/best.ckpt", "--input", room, "--support", room, "--shots",
      std::to_string(p.k_shot), "--out", p.seg, "--points", std::to_string(p.blocks.points), "--device", o.device});
  const std::string stem = p.seg + "/" + fs::path(room).stem().string();
  room_figure(room, stem, p.seg + "/figure.png", p.k_shot);

  stage(5, "write the report and the summary");
  sh({"report", p.results, p.seg, p.site_run(), "--out", o.out + "/report.html", "--title", "pointmaml demo"});
  print_summary(o, p, room, stem);
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("--out", o->out, "demo folder")->capture_default_str();
  app.add_option("--s3dis", o->s3dis,
                 "a real Stanford3dDataset_v1.2_Aligned_Version tree instead of the synthetic data");
  app.add_option("--config", o->config, "preset (default: configs/demo-cpu.json)");
  app.add_option("--device", o->device, "auto, cpu, cuda[:i]")->capture_default_str();
  app.add_option("--room", o->room, "prepared room (.npy) to segment (default: the first Area_6 office)");
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("demo",
                                    "the whole pipeline on synthetic data: meta-train, adapt, compare, segment, report",
                                    setup);

}  // namespace
