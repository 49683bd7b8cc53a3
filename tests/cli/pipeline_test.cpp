// End to end through the CLI on a tiny synthetic dataset: every command of the README runs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "cli/cli_fixture.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/config.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/las.h"
#include "pointmaml/meta/run_log.h"
#include "pointmaml/model/checkpoint.h"

namespace fs = std::filesystem;
using namespace pointmaml;

using namespace pointmaml::testing;

namespace {

// A table as written by write_table: cells separated by commas, quoted when they hold , " or a newline.
std::vector<std::vector<std::string>> read_csv(const std::string& file) {
  const std::string text = read_file(file);
  std::vector<std::vector<std::string>> rows(1);
  std::string cell;
  bool quoted = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        cell += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cell += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',' || c == '\n') {
      rows.back().push_back(cell);
      cell.clear();
      if (c == '\n') rows.emplace_back();
    } else {
      cell += c;
    }
  }
  if (!cell.empty()) rows.back().push_back(cell);
  if (rows.back().empty()) rows.pop_back();
  return rows;
}

// The numbers of a cell: "45.2 ± 3.1" (mean ± 95% half-width), "12.3 (81.4) mIoU 5.0", "0.001".
std::vector<double> numbers_in(const std::string& cell) {
  static const std::regex number(R"([-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?)");
  std::vector<double> out;
  for (auto it = std::sregex_iterator(cell.begin(), cell.end(), number); it != std::sregex_iterator(); ++it) {
    out.push_back(std::stod(it->str()));
  }
  return out;
}

// What one experiment's table must hold: its row labels (first column), its header, the columns
// that are not percentages (seconds, losses: ≥ 0) and those that are differences of two
// percentages (in [-100, 100]); every other cell is one or more percentages in [0, 100].
// `blank`: the one cell text allowed to hold no number.
struct TableSpec {
  std::vector<std::string> rows, header;
  std::set<std::string> not_percent, difference;
  std::string blank;
};

void expect_table(const std::string& name, const TableSpec& spec) {
  const auto t = read_csv(path("exp/" + name + ".csv"));
  ASSERT_EQ(t.size(), spec.rows.size() + 1) << name << ": header and one line per row";
  EXPECT_EQ(t[0], spec.header) << name;
  for (size_t r = 1; r < t.size(); ++r) {
    const auto& row = t[r];
    EXPECT_EQ(row[0], spec.rows[r - 1]) << name << " row " << r;
    ASSERT_EQ(row.size(), spec.header.size()) << name << " row " << row[0];
    for (size_t c = 1; c < row.size(); ++c) {
      const std::string where = cat(name, ".csv [", row[0], ", ", spec.header[c], "] = '", row[c], "'");
      if (!spec.blank.empty() && row[c] == spec.blank) continue;
      EXPECT_EQ(row[c].find("nan"), std::string::npos) << where;
      EXPECT_EQ(row[c].find("inf"), std::string::npos) << where;
      const auto v = numbers_in(row[c]);
      EXPECT_FALSE(v.empty()) << where << ": no value";
      for (double x : v) {
        EXPECT_TRUE(std::isfinite(x)) << where;
        if (spec.not_percent.count(spec.header[c]) > 0) {
          EXPECT_GE(x, 0.0) << where;
        } else if (spec.difference.count(spec.header[c]) > 0) {
          EXPECT_TRUE(x >= -100.0 && x <= 100.0) << where << ": a difference of percentages outside [-100, 100]";
        } else {
          EXPECT_TRUE(x >= 0.0 && x <= 100.0) << where << ": a percentage outside [0, 100]";
        }
      }
    }
  }
}

void expect_fraction(const Json& v, const std::string& where) {
  ASSERT_TRUE(v.is_number()) << where << " = " << v.dump();
  const double x = v.get<double>();
  EXPECT_TRUE(std::isfinite(x) && x >= 0.0 && x <= 1.0) << where << " = " << x << ": expected a fraction in [0, 1]";
}

// One evaluate_episodes result (EpisodeScores::to_json): every score a fraction, an interval ≥ 0.
void expect_scores(const Json& j, const std::string& where) {
  ASSERT_TRUE(j.is_object()) << where << " missing";
  for (const char* k : {"miou_episode", "oacc_episode", "miou_with_background"}) {
    const Json iv = j.value(k, Json::object());
    expect_fraction(iv.value("mean", Json()), where + "." + k + ".mean");
    EXPECT_GE(iv.value("ci95", -1.0), 0.0) << where << "." << k << ".ci95";
  }
  for (const char* k : {"oacc", "macc", "miou"}) expect_fraction(j.value(k, Json()), where + "." + k);
  ASSERT_TRUE(j.contains("iou")) << where;
  for (const auto& [cls, v] : j["iou"].items()) {
    if (!v.is_null()) expect_fraction(v, where + ".iou." + cls);  // null: the class is in neither truth nor prediction
  }
  EXPECT_GE(j.value("episodes", 0), 1) << where;
}

}  // namespace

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
  ASSERT_EQ(sh("adapt --model run/best.ckpt --support " + room + " --shots 2 --steps 2 --out adapted.ckpt", &out), 0)
      << out;
  const Checkpoint a = load_checkpoint(path("adapted.ckpt"));
  EXPECT_EQ(a.state["kind"], "adapted");
  {
    // A painted support (the label page's: the scan's own points of one 1 m cell) with --scan is
    // cut from the scan, as segment --support cuts it.
    const Room whole = read_cloud(room);
    float lo[2] = {whole.xyz[0], whole.xyz[1]};
    for (int64_t i = 0; i < whole.size(); ++i)
      for (int c = 0; c < 2; ++c) lo[c] = std::min(lo[c], whole.xyz[static_cast<size_t>(3 * i + c)]);
    Room painted;
    painted.class_names = whole.class_names;
    std::set<std::pair<int, int>> cells;  // the scan's 1 m cells with painted points
    for (int64_t i = 0; i < whole.size(); ++i) {
      const float x = whole.xyz[static_cast<size_t>(3 * i)] - lo[0],
                  y = whole.xyz[static_cast<size_t>(3 * i + 1)] - lo[1];
      if (x < 0.9f || (x > 1.1f && x < 1.9f && y < 0.9f)) {
        cells.insert({static_cast<int>(x), static_cast<int>(y)});
        painted.xyz.insert(painted.xyz.end(), whole.xyz.begin() + 3 * i, whole.xyz.begin() + 3 * i + 3);
        painted.rgb.insert(painted.rgb.end(), whole.rgb.begin() + 3 * i, whole.rgb.begin() + 3 * i + 3);
        painted.label.push_back(whole.label[static_cast<size_t>(i)]);
      }
    }
    write_cloud(path("painted.ply"), painted);
    ASSERT_EQ(
        sh("adapt --model site/best.ckpt --support painted.ply --scan " + room + " --steps 1 --out painted.ckpt", &out),
        0)
        << out;
    // Every painted cell of the scan's grid is a support block (on the painted file's own grid the
    // cells would be cut across, and --shots 5 of them taken).
    EXPECT_NE(out.find("adapt: " + std::to_string(cells.size()) + " support blocks"), std::string::npos)
        << cells.size() << " painted cells; " << out;
    EXPECT_GT(cells.size(), 5u);
  }
  ASSERT_EQ(sh("segment --model site/best.ckpt --input " + room + " --support " + room +
                   " --shots 2 --steps 2 --points 128 --out seg",
               &out),
            0)
      << out;
  const std::string stem = path("seg/" + fs::path(room).stem().string());
  for (const char* ext : {".labels.ply", ".labels.npy", ".labels.txt", ".labels.png", ".summary.json"}) {
    EXPECT_TRUE(fs::exists(stem + ext)) << ext;
  }
  const Json s = load_json(stem + ".summary.json");
  EXPECT_EQ(s["points"].get<int64_t>(), s["predicted"].get<int64_t>() + s["filled_from_neighbours"].get<int64_t>());
  EXPECT_TRUE(s.contains("metrics"));
  // The support came from the scored scan: its blocks' points are left out of the score.
  EXPECT_GT(s["support_points_not_scored"].get<int64_t>(), 0);
  EXPECT_EQ(s["scored_points"].get<int64_t>() + s["support_points_not_scored"].get<int64_t>(),
            s["points"].get<int64_t>());
  // A georeferenced survey file in, the same file with its classification set out, and every other
  // output keeps the scan's coordinates through the origin (LAS offset, PLY sidecar, summary).
  Room survey = read_cloud(room);
  survey.origin = {639000.25, 485000.5, 81.0};
  write_cloud(path("survey.las"), survey);
  ASSERT_EQ(sh("segment --model site/best.ckpt --input survey.las --points 128 --out seg_las", &out), 0) << out;
  const LasCloud labelled = read_las(path("seg_las/survey.labels.las"));
  const Room ply = read_cloud(path("seg_las/survey.labels.ply"));
  ASSERT_EQ(labelled.points.size(), survey.size());
  EXPECT_EQ(std::vector<int32_t>(labelled.points.classification.begin(), labelled.points.classification.end()),
            ply.label);
  EXPECT_EQ(read_las_header(path("seg_las/survey.labels.las")).offset, read_las_header(path("survey.las")).offset);
  for (size_t a = 0; a < 3; ++a) EXPECT_NEAR(ply.origin[a], survey.origin[a], 1e-3);
  EXPECT_NEAR(load_json(path("seg_las/survey.summary.json"))["origin"][0].get<double>(), 639000.25, 1e-3);
  // A user's own classes travel: the scan's sidecar → the support → the adapted head → every output.
  Room forest = read_cloud(room);
  for (int32_t& l : forest.label) l %= 3;
  forest.class_names = {"ground", "tree", "clutter"};
  write_cloud(path("forest.ply"), forest);
  ASSERT_EQ(
      sh("segment --model site/best.ckpt --input forest.ply --support forest.ply --shots 2 --steps 1 --points 128 "
         "--no-render --out seg_forest",
         &out),
      0)
      << out;
  const Json fs_summary = load_json(path("seg_forest/forest.summary.json"));
  EXPECT_EQ(fs_summary["classes"], Json({"ground", "tree", "clutter"})) << fs_summary.dump();
  EXPECT_TRUE(fs_summary["metrics"]["iou"].contains("tree")) << fs_summary.dump();
  EXPECT_FALSE(fs_summary["metrics"]["iou"].contains("ceiling")) << fs_summary.dump();
  EXPECT_EQ(read_cloud(path("seg_forest/forest.labels.ply")).class_names, forest.class_names);
  EXPECT_NE(out.find("tree"), std::string::npos) << out;
  // The same scan as a text file of its own columns (x y z code confidence, Oakland's layout) with
  // codes mapped by a class map: segment reads it with --format / --label-column / --class-map.
  {
    std::ofstream codes(path("forest.xyz_codes")), map(path("forest_codes.classes"));
    for (int64_t i = 0; i < forest.size(); ++i)
      codes << forest.xyz[3 * i] << ' ' << forest.xyz[3 * i + 1] << ' ' << forest.xyz[3 * i + 2] << ' '
            << 1000 + forest.label[static_cast<size_t>(i)] << " 0.9\n";
    map << "classes ground tree clutter\n1000 ground\n1001 tree\n1002 clutter\n";
  }
  ASSERT_EQ(sh("segment --model site/best.ckpt --input forest.xyz_codes --format text --label-column 3 --class-map "
               "forest_codes.classes --support forest.ply --shots 2 --steps 1 --points 128 --no-render --out seg_codes",
               &out),
            0)
      << out;
  const Json codes_summary = load_json(path("seg_codes/forest.summary.json"));
  EXPECT_EQ(codes_summary["classes"], Json({"ground", "tree", "clutter"})) << codes_summary.dump();
  // Scored against the mapped codes (no colour in this file, so not the PLY's figures to the digit).
  EXPECT_TRUE(codes_summary["metrics"]["iou"].contains("tree")) << codes_summary.dump();
  EXPECT_FALSE(codes_summary["metrics"]["iou"].contains("class 1001")) << codes_summary.dump();
  EXPECT_NEAR(codes_summary["metrics"]["miou"].get<double>(), fs_summary["metrics"]["miou"].get<double>(), 0.1);
  EXPECT_NE(sh("segment --model site/best.ckpt --input forest.xyz_codes --points 128 --out seg_codes2", &out), 0);
  EXPECT_NE(out.find("--format text"), std::string::npos) << out;
  // The text file as its own support: read as the scan is (its extension says nothing), its codes
  // through the same class map, so the head learns ground / tree / clutter and the support blocks'
  // points (the scan's own) are not scored.
  ASSERT_EQ(sh("segment --model site/best.ckpt --input forest.xyz_codes --format text --label-column 3 --class-map "
               "forest_codes.classes --support forest.xyz_codes --shots 2 --steps 1 --points 128 --no-render "
               "--out seg_codes_self",
               &out),
            0)
      << out;
  const Json self_summary = load_json(path("seg_codes_self/forest.summary.json"));
  EXPECT_EQ(self_summary["head_classes"], Json({"ground", "tree", "clutter"})) << self_summary.dump();
  EXPECT_GT(self_summary["support_points_not_scored"].get<int64_t>(), 0) << self_summary.dump();
  EXPECT_NE(sh("segment --model site/best.ckpt --input forest.xyz_codes --format text --label-column 3 --support "
               "forest.xyz_codes --support-format ply --points 128 --no-render --out seg_codes_bad",
               &out),
            0);
  EXPECT_NE(out.find("forest.xyz_codes"), std::string::npos) << out;
  // site-eval reads its --support-scan as segment reads --support: the text file of codes beside the
  // PLY scan, through --support-format / --support-label-column / --support-class-map.
  ASSERT_EQ(sh("site-eval --model site/best.ckpt --scan forest.ply --support-scan forest.xyz_codes --support-format "
               "text --support-label-column 3 --support-class-map forest_codes.classes --shots 2 --draws 2 --steps 1 "
               "--points 128 --out se_codes",
               &out),
            0)
      << out;
  const Json se = load_json(path("se_codes/forest.site_eval.json"));
  EXPECT_EQ(se["class_names"], Json({"ground", "tree", "clutter"})) << se.dump();
  ASSERT_FALSE(se["rows"].empty()) << se.dump();
  EXPECT_GE(se["rows"][0]["support_classes"][0].get<int>(), 1) << se.dump();  // the codes read as classes
  EXPECT_NE(sh("site-eval --model site/best.ckpt --scan forest.ply --support-scan forest.xyz_codes --shots 2 --draws "
               "2 --steps 1 --points 128",
               &out),
            0);
  EXPECT_NE(out.find("forest.xyz_codes"), std::string::npos) << out;
  // A scan in a camera's frame (the room turned 50° about x): the model sees it levelled, the support
  // cut from it is levelled the same way (its blocks' points are left out of the score), and every
  // output keeps the file's coordinates; --up z keeps the file's frame.
  Room tilted = read_cloud(room);
  const double c = std::cos(50 * M_PI / 180), sn = std::sin(50 * M_PI / 180);
  for (size_t i = 0; i < tilted.xyz.size(); i += 3) {
    const double y = tilted.xyz[i + 1], z = tilted.xyz[i + 2];
    tilted.xyz[i + 1] = static_cast<float>(c * y - sn * z);
    tilted.xyz[i + 2] = static_cast<float>(sn * y + c * z);
  }
  write_cloud(path("tilted.ply"), tilted);
  ASSERT_EQ(sh("segment --model site/best.ckpt --input tilted.ply --support tilted.ply --shots 2 --steps 1 --points "
               "128 --no-render --out seg_tilted",
               &out),
            0)
      << out;
  const Json ts = load_json(path("seg_tilted/tilted.summary.json"));
  EXPECT_TRUE(ts["levelling"]["rotated"].get<bool>()) << ts.dump();
  EXPECT_NE(ts["levelling"]["why"].get<std::string>().find("turned level"), std::string::npos) << ts.dump();
  EXPECT_NEAR(ts["levelling"]["tilt_degrees"].get<double>(), 50, 2) << ts.dump();
  EXPECT_GT(ts["support_points_not_scored"].get<int64_t>(), 0) << ts.dump();
  EXPECT_EQ(read_cloud(path("seg_tilted/tilted.labels.ply")).xyz, tilted.xyz);
  ASSERT_EQ(
      sh("segment --model site/best.ckpt --input tilted.ply --up z --points 128 --no-render --out seg_tilted_z", &out),
      0)
      << out;
  EXPECT_FALSE(load_json(path("seg_tilted_z/tilted.summary.json"))["levelling"]["rotated"].get<bool>());
  // One support path for adapt and segment: --steps auto (leave-one-block-out), --scratch, --compare.
  ASSERT_EQ(sh("adapt --model site/best.ckpt --support " + room + " --shots 3 --steps auto --out auto.ckpt", &out), 0)
      << out;
  EXPECT_NE(out.find("--steps auto: "), std::string::npos) << out;
  EXPECT_NE(out.find("held-out mIoU %"), std::string::npos) << out;
  ASSERT_EQ(sh("adapt --model site/best.ckpt --support " + room + " --shots 2 --out recipe.ckpt", &out), 0) << out;
  EXPECT_NE(out.find("the adaptation its meta-training validated"), std::string::npos) << out;
  ASSERT_EQ(sh("segment --model site/best.ckpt --input " + room + " --support " + room +
                   " --shots 3 --steps 2 --compare --points 128 --no-render --out seg_cmp",
               &out),
            0)
      << out;
  EXPECT_NE(out.find("prior - scratch: "), std::string::npos) << out;
  ASSERT_EQ(sh("segment --model site/best.ckpt --input " + room + " --support " + room +
                   " --shots 2 --steps 2 --scratch --points 128 --no-render --out seg_scratch",
               &out),
            0)
      << out;
  EXPECT_NE(out.find("from random weights"), std::string::npos) << out;
  EXPECT_NE(sh("segment --model site/best.ckpt --input " + room + " --compare --out seg_x", &out), 0);
  EXPECT_NE(out.find("expected --support"), std::string::npos) << out;
  // Without a support from the scan every point is scored, as `score` scores them.
  ASSERT_EQ(sh("segment --model site/best.ckpt --input " + room + " --points 128 --no-render --out seg_all", &out), 0)
      << out;
  const std::string all = path("seg_all/" + fs::path(room).stem().string());
  ASSERT_EQ(sh("score --pred " + all + ".labels.npy --gt " + room + " --json score.json", &out), 0) << out;
  EXPECT_NE(out.find("mIoU"), std::string::npos);
  EXPECT_NEAR(load_json(path("score.json"))["oacc"].get<double>(),
              load_json(all + ".summary.json")["metrics"]["oacc"].get<double>(), 1e-9);
  ASSERT_EQ(sh("export --model run/best.ckpt --npz w.npz", &out), 0) << out;
  EXPECT_EQ(read_file(path("w.npz")).substr(0, 2), "PK");
  ASSERT_EQ(sh("report run seg --out report.html", &out), 0) << out;
  EXPECT_NE(read_file(path("report.html")).find("data:image/png;base64"), std::string::npos);
  // Wrong invocations fail with a message, not a crash.
  EXPECT_NE(sh("segment --model nothing.ckpt --input " + room + " --out seg2", &out), 0);
  EXPECT_NE(out.find("nothing.ckpt"), std::string::npos) << out;
  // A scan too large for the memory allowed is refused with the reason, and nothing is written.
  EXPECT_NE(
      sh("segment --model site/best.ckpt --input " + room + " --points 128 --max-memory-gb 0.00001 --out seg3", &out),
      0);
  EXPECT_NE(out.find("GB allowed (--max-memory-gb)"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(path("seg3/" + fs::path(room).stem().string() + ".labels.ply")));
  EXPECT_NE(sh("meta-train --blocks blocks/Area_1.h5 --out run3 --norm fancy --config " + kTiny, &out), 0);
  EXPECT_NE(out.find("batch, group, layer, none"), std::string::npos) << out;
}

// Each experiment on the tiny preset: its tables (.csv) have the rows and columns of
// eval/experiments.cpp with every value finite and every percentage in [0, 100], and its .json
// has a score object, all fractions, for every cell of the table.
TEST(Pipeline, EveryExperimentRunsEndToEnd) {
  for (const std::string name : {"methods", "leave-one-area", "nway-kshot", "cross-area", "cross-class", "lr-sweep"}) {
    // One test episode each: the flag the experiment reads (the others refuse it).
    const std::string episodes = name == "cross-class" ? " --episodes-per-combination 1"
                                 : name == "lr-sweep"  ? ""
                                                       : " --test-episodes 1";
    std::string out;
    ASSERT_EQ(sh("experiment " + name + " --data blocks --out exp --runs exp_runs --config " + kTiny + episodes, &out),
              0)
        << name << ": " << out;
    EXPECT_TRUE(fs::exists(path("exp/" + name + ".md"))) << name;
    EXPECT_TRUE(fs::exists(path("exp/" + name + ".csv"))) << name;
    EXPECT_TRUE(fs::exists(path("exp/" + name + ".json"))) << name;
  }
  EXPECT_TRUE(fs::exists(path("exp/methods.png")));
  EXPECT_TRUE(fs::exists(path("exp/lr-sweep.png")));
  EXPECT_NE(read_file(path("exp/cross-area.md")).find("NOT comparable"), std::string::npos);

  const std::vector<std::string> methods = {"maml",    "fomaml",   "anil",          "unadapted",
                                            "scratch", "finetune", "finetune-head", "protonet"};
  const std::string paired = "mIoU − maml, paired";  // each method's mIoU minus MAML's, per episode
  expect_table("methods", {methods,
                           {"method", "mIoU %", "mIoU with bg %", "oAcc %", "adapt s/task", "training s", paired},
                           {"adapt s/task", "training s"},
                           {paired},
                           "—"});
  const auto mt = read_csv(path("exp/methods.csv"));
  ASSERT_GE(mt.size(), 2u);
  EXPECT_EQ(mt[1].back(), "—") << "methods.csv: maml against itself";
  const Json jm = load_json(path("exp/methods.json"))["results"];
  for (const auto& m : methods) {
    const Json j = jm.value(m, Json::object());
    expect_scores(j, "methods.json " + m);
    EXPECT_GE(j.value("training_seconds", -1.0), 0.0) << m;
    if (m == "maml") continue;
    const Json d = j.value("paired_vs_maml", Json::object()).value("mean", Json());
    EXPECT_TRUE(d.is_number() && std::abs(d.get<double>()) <= 1.0)
        << "methods.json " << m << ".paired_vs_maml.mean = " << d;
  }

  expect_table("leave-one-area",
               {{"MAML (ours)"}, {"", "oAcc %", "mIoU %", "mIoU with background %", "paper oAcc %"}, {}, {}, ""});
  expect_scores(load_json(path("exp/leave-one-area.json"))["results"].value("maml", Json()),
                "leave-one-area.json maml");

  std::vector<std::string> nk_header = {"test area"}, areas_2_6;
  for (const char* shape : {"2w2s", "2w6s", "6w2s", "6w6s"}) {
    for (const char* col : {" oAcc", " mIoU", " paper"}) nk_header.push_back(shape + std::string(col));
  }
  for (int a = 2; a <= 6; ++a) areas_2_6.push_back("Area " + std::to_string(a));
  expect_table("nway-kshot", {areas_2_6, nk_header, {}, {}, ""});
  const Json jn = load_json(path("exp/nway-kshot.json"))["results"];
  for (const char* shape : {"2w2s", "2w6s", "6w2s", "6w6s"}) {
    for (int a = 2; a <= 6; ++a) {
      const std::string area = "Area_" + std::to_string(a);
      expect_scores(jn.value(shape, Json::object()).value(area, Json()), cat("nway-kshot.json ", shape, " ", area));
    }
  }

  std::vector<std::string> areas_1_6;
  for (int a = 1; a <= 6; ++a) areas_1_6.push_back("Area " + std::to_string(a));
  std::vector<std::string> ca_header = {"pre-training"};
  ca_header.insert(ca_header.end(), areas_1_6.begin(), areas_1_6.end());
  expect_table("cross-area", {areas_1_6, ca_header, {}, {}, "—"});  // "—": the diagonal
  const auto ca = read_csv(path("exp/cross-area.csv"));
  for (size_t a = 1; a < ca.size() && a < ca[a].size(); ++a)
    EXPECT_EQ(ca[a][a], "—") << "cross-area diagonal, row " << a;
  const Json jc = load_json(path("exp/cross-area.json"))["results"];
  for (int a = 1; a <= 6; ++a) {
    for (int b = 1; b <= 6; ++b) {
      const Json cell =
          jc.value("Area_" + std::to_string(a), Json::object()).value("Area_" + std::to_string(b), Json());
      if (a == b) {
        EXPECT_TRUE(cell.is_null()) << "cross-area.json: no score on the diagonal, Area_" << a;
      } else {
        expect_scores(cell, cat("cross-area.json Area_", a, " Area_", b));
      }
    }
  }

  std::vector<std::string> cc_header = {"method"};
  for (int fold = 0; fold < 2; ++fold) {
    for (const char* shape : {"2w1s", "2w5s", "3w1s", "3w5s"}) cc_header.push_back(cat("S", fold, " ", shape));
  }
  expect_table("cross-class", {{"maml per episode", "maml accumulated", "protonet per episode", "protonet accumulated",
                                "published ProtoNet (attMPTI's protocol; real S3DIS)",
                                "published attMPTI (attMPTI's protocol; real S3DIS)"},
                               cc_header,
                               {},
                               {},
                               "—"});
  // The anchors stand in their own columns only (2-way 1-shot, S0 and S1).
  const auto cc = read_csv(path("exp/cross-class.csv"));
  ASSERT_GE(cc.size(), 7u);
  const auto col = [&](const std::string& name) {
    return static_cast<size_t>(std::find(cc[0].begin(), cc[0].end(), name) - cc[0].begin());
  };
  ASSERT_LT(col("S0 2w1s"), cc[0].size());
  EXPECT_EQ(cc[6][col("S0 2w1s")], "53.8");
  EXPECT_EQ(cc[6][col("S1 2w1s")], "55.9");
  EXPECT_EQ(cc[6][col("S0 2w5s")], "—");
  const Json jx = load_json(path("exp/cross-class.json"))["results"];
  for (size_t c = 1; c < cc_header.size(); ++c) {
    const Json col = jx.value(cc_header[c], Json::object());
    for (const char* m : {"maml", "protonet"})
      expect_scores(col.value(m, Json()), cat("cross-class.json ", cc_header[c], " ", m));
    EXPECT_GE(col.value("episodes", 0), 1) << cc_header[c];
  }

  const std::vector<std::string> alphas = {"0.01", "0.001", "0.0001"};
  expect_table("lr-sweep", {alphas,
                            {"alpha", "first loss", "last loss (mean of last 10%)", "min loss"},
                            {"first loss", "last loss (mean of last 10%)", "min loss"},
                            {},
                            ""});
  const Json jl = load_json(path("exp/lr-sweep.json"))["results"];
  for (const auto& a : alphas) {
    const Json run = jl.value(a, Json::object());
    const Json loss = run.value("loss", Json::array());
    EXPECT_FALSE(loss.empty()) << "lr-sweep.json " << a << ": no loss curve";
    for (const Json& v : loss)
      EXPECT_TRUE(v.is_number() && std::isfinite(v.get<double>()) && v.get<double>() > 0)
          << "lr-sweep " << a << ": " << v;
    EXPECT_TRUE(run.value("last", Json()).is_number()) << "lr-sweep.json " << a;
  }
}

// Validation every second epoch and after the last: epochs 2 and 3 of 3 (best.ckpt among them).
TEST(Pipeline, MetaTrainValidatesEveryNthEpochAndTheLast) {
  std::string out;
  ASSERT_EQ(sh("meta-train --blocks blocks/Area_1.h5 --out run_val --epochs 3 --val-every 2 --config " + kTiny, &out),
            0)
      << out;
  std::vector<int> validated;
  for (const Json& e : RunLog::read(path("run_val/log.jsonl")))
    if (e.contains("val_miou")) validated.push_back(e.at("epoch").get<int>());
  EXPECT_EQ(validated, (std::vector<int>{2, 3}));
  EXPECT_TRUE(fs::exists(path("run_val/best.ckpt")));
}

// COSeg's protocol end to end: blocks voxelised and padded with ignored points, a 6-d model, the
// 1- and 2-way columns with COSeg's anchors, and a preset that refuses blocks cut otherwise.
TEST(Pipeline, CrossClassUnderCosegsProtocol) {
  std::string out;
  ASSERT_EQ(sh("blocks --prepared prepared --out-dir blocks_coseg --points 128 --voxel 0.02 --padding ignored "
               "--features xyzrgb",
               &out),
            0)
      << out;
  Json preset = load_json(kTiny);
  preset["blocks"] = {{"points", 128}, {"voxel", 0.02}, {"features", "xyzrgb"}, {"padding", "ignored"}};
  preset["arch"]["in_dim"] = 6;
  preset["eval"]["protocol"] = "coseg";
  preset["eval"]["episodes_one_way"] = 2;
  const std::string config = path("coseg-tiny.json");
  write_file_atomic(config, preset.dump(2));
  ASSERT_EQ(
      sh("experiment cross-class --data blocks_coseg --out exp_coseg --runs exp_coseg_runs --config " + config, &out),
      0)
      << out;
  const std::string md = read_file(path("exp_coseg/cross-class.md"));
  EXPECT_NE(md.find("COSeg's protocol"), std::string::npos) << md;
  const auto cc = read_csv(path("exp_coseg/cross-class.csv"));
  ASSERT_GE(cc.size(), 8u);
  std::vector<std::string> header = {"method"};
  for (int fold = 0; fold < 2; ++fold)
    for (const char* shape : {"1w1s", "1w5s", "2w1s", "2w5s"}) header.push_back(cat("S", fold, " ", shape));
  EXPECT_EQ(cc[0], header);
  EXPECT_EQ(cc[7][0], "published COSeg (COSeg's protocol; real S3DIS)");
  EXPECT_EQ(cc[7][1], "46.3");
  EXPECT_EQ(cc[7][3], "37.4");
  EXPECT_EQ(cc[7][2], "—");
  const Json jx = load_json(path("exp_coseg/cross-class.json"))["results"];
  EXPECT_EQ(jx.value("protocol", ""), "coseg");
  // 1-way: episodes_one_way per test class (6 per fold); 2-way: one per pair (15).
  EXPECT_EQ(jx["S0 1w1s"].value("episodes", 0), 12);
  EXPECT_EQ(jx["S0 2w1s"].value("episodes", 0), 15);
  for (size_t c = 1; c < header.size(); ++c)
    for (const char* m : {"maml", "protonet"})
      expect_scores(jx[header[c]].value(m, Json()), cat("cross-class.json ", header[c], " ", m));
  // The COSeg preset on blocks cut for PointNet: refused with the flag that cuts them right.
  EXPECT_NE(sh("experiment cross-class --data blocks --out exp_coseg2 --runs exp_coseg_runs2 --config " + config, &out),
            0);
  EXPECT_NE(out.find("--voxel 0.02"), std::string::npos) << out;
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
  const std::string common =
      "train --blocks blocks/Area_1.h5 --config " + kTiny + " --epochs 1 --steps-per-epoch 30 --batch 4";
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
