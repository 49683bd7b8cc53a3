// End to end through the CLI on a tiny synthetic dataset: every command of the README runs.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/config.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/las.h"
#include "pointmaml/meta/run_log.h"
#include "pointmaml/model/checkpoint.h"
#include "cli/cli_fixture.h"

namespace fs = std::filesystem;
using namespace pointmaml;

using namespace pointmaml::testing;

TEST(Pipeline, MetaTrainAdaptSegmentScoreExport) {
  std::string out;
  ASSERT_EQ(sh("meta-train --blocks blocks/Area_1.h5 blocks/Area_2.h5 --out run --config " + kTiny, &out), 0) << out;
  EXPECT_TRUE(fs::exists(path("run/best.ckpt")));
  EXPECT_TRUE(fs::exists(path("run/config.json")));
  EXPECT_FALSE(RunLog::read(path("run/log.jsonl")).empty());
  ASSERT_EQ(sh("meta-train --protocol site --blocks blocks/Area_1.h5 --out site --config " + kTiny, &out), 0) << out;
  std::string room;
  for (const auto& e : fs::directory_iterator(path("prepared"))) {
    if (e.path().filename().string().rfind("Area_6_", 0) == 0) room = e.path().string();
  }
  ASSERT_FALSE(room.empty());
  ASSERT_EQ(sh("adapt --model run/best.ckpt --support " + room + " --shots 2 --steps 2 --out adapted.ckpt", &out), 0) << out;
  const Checkpoint a = load_checkpoint(path("adapted.ckpt"));
  EXPECT_EQ(a.state["kind"], "adapted");
  ASSERT_EQ(sh("segment --model site/best.ckpt --input " + room + " --support " + room + " --shots 2 --steps 2 --points 128 --out seg", &out), 0) << out;
  const std::string stem = path("seg/" + fs::path(room).stem().string());
  for (const char* ext : {".labels.ply", ".labels.npy", ".labels.txt", ".labels.png", ".summary.json"}) {
    EXPECT_TRUE(fs::exists(stem + ext)) << ext;
  }
  const Json s = load_json(stem + ".summary.json");
  EXPECT_EQ(s["points"].get<int64_t>(), s["predicted"].get<int64_t>() + s["filled_from_neighbours"].get<int64_t>());
  EXPECT_TRUE(s.contains("metrics"));
  // The support came from the scored scan: its blocks' points are left out of the score.
  EXPECT_GT(s["support_points_not_scored"].get<int64_t>(), 0);
  EXPECT_EQ(s["scored_points"].get<int64_t>() + s["support_points_not_scored"].get<int64_t>(), s["points"].get<int64_t>());
  // A georeferenced survey file in, the same file with its classification set out, and every other
  // output keeps the scan's coordinates through the origin (LAS offset, PLY sidecar, summary).
  Room survey = read_cloud(room);
  survey.origin = {639000.25, 485000.5, 81.0};
  write_cloud(path("survey.las"), survey);
  ASSERT_EQ(sh("segment --model site/best.ckpt --input survey.las --points 128 --out seg_las", &out), 0) << out;
  const LasCloud labelled = read_las(path("seg_las/survey.labels.las"));
  const Room ply = read_cloud(path("seg_las/survey.labels.ply"));
  ASSERT_EQ(labelled.points.size(), survey.size());
  EXPECT_EQ(std::vector<int32_t>(labelled.points.classification.begin(), labelled.points.classification.end()), ply.label);
  EXPECT_EQ(read_las_header(path("seg_las/survey.labels.las")).offset, read_las_header(path("survey.las")).offset);
  for (size_t a = 0; a < 3; ++a) EXPECT_NEAR(ply.origin[a], survey.origin[a], 1e-3);
  EXPECT_NEAR(load_json(path("seg_las/survey.summary.json"))["origin"][0].get<double>(), 639000.25, 1e-3);
  // A user's own classes travel: the scan's sidecar → the support → the adapted head → every output.
  Room forest = read_cloud(room);
  for (int32_t& l : forest.label) l %= 3;
  forest.class_names = {"ground", "tree", "clutter"};
  write_cloud(path("forest.ply"), forest);
  ASSERT_EQ(sh("segment --model site/best.ckpt --input forest.ply --support forest.ply --shots 2 --steps 1 --points 128 "
               "--no-render --out seg_forest", &out), 0) << out;
  const Json fs_summary = load_json(path("seg_forest/forest.summary.json"));
  EXPECT_EQ(fs_summary["classes"], Json({"ground", "tree", "clutter"})) << fs_summary.dump();
  EXPECT_TRUE(fs_summary["metrics"]["iou"].contains("tree")) << fs_summary.dump();
  EXPECT_FALSE(fs_summary["metrics"]["iou"].contains("ceiling")) << fs_summary.dump();
  EXPECT_EQ(read_cloud(path("seg_forest/forest.labels.ply")).class_names, forest.class_names);
  EXPECT_NE(out.find("tree"), std::string::npos) << out;
  // One support path for adapt and segment: --steps auto (leave-one-block-out), --scratch, --compare.
  ASSERT_EQ(sh("adapt --model site/best.ckpt --support " + room + " --shots 3 --steps auto --out auto.ckpt", &out), 0) << out;
  EXPECT_NE(out.find("--steps auto: "), std::string::npos) << out;
  EXPECT_NE(out.find("held-out mIoU %"), std::string::npos) << out;
  ASSERT_EQ(sh("adapt --model site/best.ckpt --support " + room + " --shots 2 --out recipe.ckpt", &out), 0) << out;
  EXPECT_NE(out.find("the adaptation its meta-training validated"), std::string::npos) << out;
  ASSERT_EQ(sh("segment --model site/best.ckpt --input " + room + " --support " + room +
                   " --shots 3 --steps 2 --compare --points 128 --no-render --out seg_cmp", &out), 0) << out;
  EXPECT_NE(out.find("prior - scratch: "), std::string::npos) << out;
  ASSERT_EQ(sh("segment --model site/best.ckpt --input " + room + " --support " + room +
                   " --shots 2 --steps 2 --scratch --points 128 --no-render --out seg_scratch", &out), 0) << out;
  EXPECT_NE(out.find("from random weights"), std::string::npos) << out;
  EXPECT_NE(sh("segment --model site/best.ckpt --input " + room + " --compare --out seg_x", &out), 0);
  EXPECT_NE(out.find("expected --support"), std::string::npos) << out;
  // Without a support from the scan every point is scored, as `score` scores them.
  ASSERT_EQ(sh("segment --model site/best.ckpt --input " + room + " --points 128 --no-render --out seg_all", &out), 0) << out;
  const std::string all = path("seg_all/" + fs::path(room).stem().string());
  ASSERT_EQ(sh("score --pred " + all + ".labels.npy --gt " + room + " --json score.json", &out), 0) << out;
  EXPECT_NE(out.find("mIoU"), std::string::npos);
  EXPECT_NEAR(load_json(path("score.json"))["oacc"].get<double>(), load_json(all + ".summary.json")["metrics"]["oacc"].get<double>(), 1e-9);
  ASSERT_EQ(sh("export --model run/best.ckpt --npz w.npz", &out), 0) << out;
  EXPECT_EQ(read_file(path("w.npz")).substr(0, 2), "PK");
  ASSERT_EQ(sh("report run seg --out report.html", &out), 0) << out;
  EXPECT_NE(read_file(path("report.html")).find("data:image/png;base64"), std::string::npos);
  // Wrong invocations fail with a message, not a crash.
  EXPECT_NE(sh("segment --model nothing.ckpt --input " + room + " --out seg2", &out), 0);
  EXPECT_NE(out.find("nothing.ckpt"), std::string::npos) << out;
  // A scan too large for the memory allowed is refused with the reason, and nothing is written.
  EXPECT_NE(sh("segment --model site/best.ckpt --input " + room + " --points 128 --max-memory-gb 0.00001 --out seg3", &out), 0);
  EXPECT_NE(out.find("GB allowed (--max-memory-gb)"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(path("seg3/" + fs::path(room).stem().string() + ".labels.ply")));
  EXPECT_NE(sh("meta-train --blocks blocks/Area_1.h5 --out run3 --norm fancy --config " + kTiny, &out), 0);
  EXPECT_NE(out.find("batch, group, layer, none"), std::string::npos) << out;
}

TEST(Pipeline, EveryExperimentRunsEndToEnd) {
  for (const std::string name : {"methods", "leave-one-area", "nway-kshot", "cross-area", "cross-class", "lr-sweep"}) {
    std::string out;
    ASSERT_EQ(sh("experiment " + name + " --data blocks --out exp --runs exp_runs --config " + kTiny +
                     " --test-episodes 1 --episodes-per-combination 1",
                 &out),
              0)
        << name << ": " << out;
    EXPECT_TRUE(fs::exists(path("exp/" + name + ".md"))) << name;
    EXPECT_TRUE(fs::exists(path("exp/" + name + ".csv"))) << name;
    EXPECT_TRUE(fs::exists(path("exp/" + name + ".json"))) << name;
  }
  EXPECT_TRUE(fs::exists(path("exp/methods.png")));
  EXPECT_TRUE(fs::exists(path("exp/lr-sweep.png")));
  EXPECT_NE(read_file(path("exp/cross-area.md")).find("NOT comparable"), std::string::npos);
}

TEST(Pipeline, KilledMetaTrainingResumesWithTheSameEpisodeStream) {
  const std::string common = "meta-train --blocks blocks/Area_1.h5 --config " + kTiny +
                             " --epochs 1 --steps-per-epoch 40 --checkpoint-every 5 --val-episodes 0";
  const std::string args = common + " --out kill";
  // Uninterrupted reference run.
  std::string out;
  ASSERT_EQ(sh(common + " --out ref", &out), 0) << out;
  // Kill a second run mid-way (SIGKILL as soon as a checkpoint exists), then resume it.
  run_until_checkpoint_then_kill(args, path("kill/last.ckpt"));
  ASSERT_TRUE(fs::exists(path("kill/last.ckpt")));
  const Checkpoint mid = load_checkpoint(path("kill/last.ckpt"));  // never corrupt
  EXPECT_GE(mid.state["step"].get<int64_t>(), 5);
  ASSERT_LT(mid.state["step"].get<int64_t>(), 40) << "the kill came after the run ended: nothing was resumed";
  ASSERT_EQ(sh(args, &out), 0) << out;
  const Checkpoint resumed = load_checkpoint(path("kill/last.ckpt"));
  const Checkpoint ref = load_checkpoint(path("ref/last.ckpt"));
  EXPECT_EQ(resumed.state["step"], 40);
  EXPECT_LT(max_abs_diff(resumed.params(), ref.params()), 1e-5);
  // The log has exactly one entry per step, and the same episode stream: task i of step s comes
  // from its own seed, so every step's support loss (θ before the step, on that step's tasks) matches.
  std::map<int64_t, double> ref_loss;
  for (const Json& e : RunLog::read(path("ref/log.jsonl"))) {
    if (e.contains("support_loss")) ref_loss[e["step"].get<int64_t>()] = e["support_loss"].get<double>();
  }
  int64_t steps = 0;
  for (const Json& e : RunLog::read(path("kill/log.jsonl"))) {
    if (!e.contains("support_loss")) continue;
    ++steps;
    EXPECT_NEAR(e["support_loss"].get<double>(), ref_loss.at(e["step"].get<int64_t>()), 1e-6) << "step " << e["step"];
  }
  EXPECT_EQ(steps, 40);
}

TEST(Pipeline, KilledSupervisedTrainingResumesToTheSameWeights) {
  const std::string common = "train --blocks blocks/Area_1.h5 --config " + kTiny +
                             " --train-epochs 1 --train-steps-per-epoch 30 --batch 4";
  std::string out;
  ASSERT_EQ(sh(common + " --out tref", &out), 0) << out;
  run_until_checkpoint_then_kill(common + " --out tkill", path("tkill/last.ckpt"));
  ASSERT_TRUE(fs::exists(path("tkill/last.ckpt")));
  EXPECT_NO_THROW(load_checkpoint(path("tkill/last.ckpt")));
  ASSERT_LT(load_checkpoint(path("tkill/last.ckpt")).state["step"].get<int64_t>(), 30)
      << "the kill came after the run ended: nothing was resumed";
  ASSERT_EQ(sh(common + " --out tkill", &out), 0) << out;
  const Checkpoint a = load_checkpoint(path("tkill/last.ckpt"));
  const Checkpoint b = load_checkpoint(path("tref/last.ckpt"));
  EXPECT_EQ(a.state["step"], 30);
  EXPECT_LT(max_abs_diff(a.params(), b.params()), 1e-5);
}
