// The viewer's page builder: the subset shown, the binary payload (round trip), bad input named,
// the prediction files `segment` writes read back with their confidence, one bundle per page.
#include "pointmaml/viz/viewer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "data/data_fixtures.h"
#include "error_of.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/viz/html.h"
#include "pointmaml/viz/web_bundle.h"
#include "temp_dir.h"

namespace fs = std::filesystem;
using namespace pointmaml;
using pointmaml::testing::TempDir;
using ::testing::HasSubstr;

namespace {

Room room7() {
  const double extent[3] = {2.0, 1.5, 1.0}, origin[3] = {10.0, -3.0, 0.5};
  return fixtures::random_room("r7", 7, extent, origin, 3, 7);
}

using pointmaml::testing::error_of;

size_t count_of(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST(Viewer, SubsetIsAllPointsOrExactlyMaxDistinctAscendingRows) {
  EXPECT_EQ(display_subset(5, 5, 0), (std::vector<int64_t>{0, 1, 2, 3, 4}));
  EXPECT_TRUE(display_subset(0, 3, 0).empty());
  const std::vector<int64_t> s = display_subset(1001, 333, 4);
  ASSERT_EQ(s.size(), 333u);
  EXPECT_TRUE(std::is_sorted(s.begin(), s.end()));
  EXPECT_EQ(std::set<int64_t>(s.begin(), s.end()).size(), 333u);
  EXPECT_GE(s.front(), 0);
  EXPECT_LT(s.back(), 1001);
  EXPECT_EQ(display_subset(1001, 333, 4), s);  // seeded
  EXPECT_NE(display_subset(1001, 333, 5), s);
  EXPECT_THAT(error_of([] { display_subset(10, 0, 0); }),
              HasSubstr("expected at least 1 point to show (--max-points), got 0"));
}

TEST(Viewer, CloudKeepsTheShownPointsExactly) {
  const Room r = room7();
  const std::vector<int32_t> pred = {2, 1, 0, 2, 1, 0, -1};
  const std::vector<float> conf = {0.f, 0.25f, 0.5f, 1.f, 0.9f, 0.1f, 0.33f};
  ViewerOptions o;
  o.max_points = 3;
  const ViewerCloud v = make_viewer_cloud(r, &pred, &conf, {"a", "b", "c"}, o);
  EXPECT_EQ(v.total_points, 7);
  ASSERT_EQ(v.shown(), 3);
  EXPECT_EQ(v.colors.size(), 3u);
  for (int64_t j = 0; j < 3; ++j) {
    const size_t i = v.index[static_cast<size_t>(j)];
    for (size_t a = 0; a < 3; ++a) EXPECT_NEAR(v.xyz[3 * j + a] + v.center[a], r.xyz[3 * i + a], 1e-5);
    EXPECT_EQ(v.rgb[3 * j], r.rgb[3 * i]);
    EXPECT_EQ(v.truth[static_cast<size_t>(j)], r.label[i]);
    EXPECT_EQ(v.pred[static_cast<size_t>(j)], pred[i] < 0 ? kViewerNoLabel : pred[i]);
    EXPECT_EQ(v.confidence[static_cast<size_t>(j)], std::lround(255 * conf[i]));
  }
}

TEST(Viewer, PayloadRoundTripsThroughJsonText) {
  const Room r = room7();
  const std::vector<int32_t> pred = {2, 1, 0, 2, 1, 0, 1};
  const std::vector<float> conf(7, 0.5f);
  const ViewerCloud v = make_viewer_cloud(r, &pred, &conf, {"a", "b", "c"});
  const Json p = viewer_payload(v);
  EXPECT_EQ(p["kind"], "viewer");
  EXPECT_TRUE(p["xyz"].is_string());  // binary, not a list of numbers
  const ViewerCloud w = parse_viewer_payload(parse_json(p.dump(), "payload"));
  EXPECT_EQ(w.index, v.index);
  EXPECT_EQ(w.xyz, v.xyz);
  EXPECT_EQ(w.rgb, v.rgb);
  EXPECT_EQ(w.truth, v.truth);
  EXPECT_EQ(w.pred, v.pred);
  EXPECT_EQ(w.confidence, v.confidence);
  EXPECT_EQ(w.class_names, v.class_names);
  EXPECT_EQ(w.colors, v.colors);
  EXPECT_EQ(w.center, v.center);
  EXPECT_EQ(w.total_points, 7);
  // A cloud without colour, labels or prediction: those fields are absent, not empty strings.
  Room bare = r;
  bare.rgb.clear();
  bare.label.clear();
  const Json q = viewer_payload(make_viewer_cloud(bare, nullptr, nullptr, {}));
  EXPECT_FALSE(q.contains("rgb") || q.contains("truth") || q.contains("pred") || q.contains("confidence"));
  EXPECT_TRUE(parse_viewer_payload(q).rgb.empty());
}

TEST(Viewer, BadInputSaysWhatWhereAndExpected) {
  const Room r = room7();
  const std::vector<int32_t> short_pred = {0, 1, 2, 0, 1};
  EXPECT_THAT(error_of([&] { make_viewer_cloud(r, &short_pred, nullptr, {}); }),
              HasSubstr("viewer: r7: expected a prediction for each of its 7 points, got 5 labels"));
  const std::vector<int32_t> pred(7, 0);
  std::vector<float> conf(7, 0.5f);
  conf[4] = 1.5f;
  EXPECT_THAT(error_of([&] { make_viewer_cloud(r, &pred, &conf, {}); }),
              HasSubstr("point 4: expected a confidence in [0, 1], got 1.5"));
  Json p = viewer_payload(make_viewer_cloud(r, nullptr, nullptr, {}));
  p["xyz"] = p["xyz"].get<std::string>().substr(0, 8);
  EXPECT_THAT(error_of([&] { parse_viewer_payload(p); }),
              HasSubstr("field 'xyz': expected 84 bytes (7 points × 3 × 4), got 6"));
  p.erase("index");
  EXPECT_THAT(error_of([&] { parse_viewer_payload(p); }), HasSubstr("expected field 'index', got none"));
  EXPECT_THAT(error_of([] { parse_viewer_payload(Json::array()); }), HasSubstr("expected a JSON object, got array"));
}

TEST(Viewer, ReadsWhatSegmentWritesWithItsConfidence) {
  TempDir dir("viewer_seg");
  Room scan = room7();
  scan.class_names = {"ground", "tree", "building"};
  write_cloud(dir / "scan.ply", scan);
  // As `segment` writes it: class colours, the label, the confidence, the classes in the sidecar.
  Room out = scan;
  out.label = {1, 1, 0, 2, 2, 1, 0};
  const std::vector<float> conf = {0.9f, 0.8f, 0.7f, 0.6f, 0.5f, 0.4f, 0.3f};
  CloudWriteOptions w;
  w.confidence = &conf;
  write_cloud(dir / "scan.labels.ply", out, w);
  const ViewerCloud v = load_viewer_cloud(dir / "scan.ply", dir / "scan.labels.ply");
  ASSERT_EQ(v.shown(), 7);
  EXPECT_EQ(v.class_names, scan.class_names);
  for (size_t j = 0; j < 7; ++j) {
    EXPECT_EQ(v.pred[j], out.label[v.index[j]]);
    EXPECT_EQ(v.truth[j], scan.label[v.index[j]]);
    EXPECT_EQ(v.confidence[j], std::lround(255 * conf[v.index[j]]));
  }
  // The .npy labels beside it work too (no confidence).
  save_json(dir / "scan.summary.json", Json{{"input", dir / "scan.ply"}});
  const ViewerCloud s = load_segmented_scan(dir / "scan.labels.ply");
  EXPECT_EQ(s.truth, v.truth);  // the scan's own truth, found through the summary's input
  EXPECT_EQ(s.pred, v.pred);
  // A prediction of another scan is refused, naming it.
  Room other = scan;
  other.xyz.resize(3 * 5);
  other.rgb.resize(3 * 5);
  other.label.resize(5);
  write_cloud(dir / "other.labels.ply", other);
  EXPECT_THAT(error_of([&] { load_viewer_cloud(dir / "scan.ply", dir / "other.labels.ply"); }),
              HasSubstr("other.labels.ply: expected a prediction for each of the 7 points of"));
  write_file_atomic(dir / "bad.txt", "1\n2\nx\n");
  EXPECT_THAT(error_of([&] { load_viewer_cloud(dir / "scan.ply", dir / "bad.txt"); }),
              HasSubstr("bad.txt:3: expected one integer label per line, got 'x'"));
  Room unlabelled = scan;
  unlabelled.label.clear();
  write_cloud(dir / "nolabel.ply", unlabelled);
  EXPECT_THAT(error_of([&] { load_viewer_cloud(dir / "scan.ply", dir / "nolabel.ply"); }),
              HasSubstr("nolabel.ply: expected predicted labels"));
}

TEST(Viewer, ATiltedScanIsShownLevelAsSegmentSeesIt) {
  // A depth camera's table, 50 degrees from level (mOSD's Kinect clouds), with a box on it: the
  // page shows it level (--up auto), the file's frame with --up z; the rows stay the file's.
  Room r;
  r.name = "tilted";
  Rng rng(3);
  const double c = std::cos(50 * 3.14159265358979 / 180), s = std::sin(50 * 3.14159265358979 / 180);
  for (int i = 0; i < 6000; ++i) {
    const bool box = i % 4 == 0;
    const double x = box ? rng.uniform(0.4, 0.6) : rng.uniform(0, 1.2),
                 y = box ? rng.uniform(0.3, 0.5) : rng.uniform(0, 0.8);
    const double z = box ? 0.15 : 0.0;
    r.xyz.insert(r.xyz.end(),
                 {static_cast<float>(x), static_cast<float>(c * y - s * z), static_cast<float>(s * y + c * z)});
    r.label.push_back(box ? 1 : 0);
  }
  TempDir dir("viewer_level");
  write_cloud(dir / "tilted.ply", r);
  const auto table_spread = [](const ViewerCloud& v) {
    double lo = 1e9, hi = -1e9;
    for (size_t j = 0; j < v.index.size(); ++j)
      if (v.truth[j] == 0) lo = std::min<double>(lo, v.xyz[3 * j + 2]), hi = std::max<double>(hi, v.xyz[3 * j + 2]);
    return hi - lo;
  };
  const ViewerCloud level = load_viewer_cloud(dir / "tilted.ply", "", {});
  EXPECT_LT(table_spread(level), 0.02);
  ViewerOptions as_is;
  as_is.up = UpAxis::kZ;
  const ViewerCloud file = load_viewer_cloud(dir / "tilted.ply", "", as_is);
  EXPECT_GT(table_spread(file), 0.5);
  EXPECT_EQ(level.index, file.index);
}

TEST(Viewer, PagesInlineTheBundleOnceAndNoScriptEnd) {
  Room r = room7();
  const ViewerCloud v = make_viewer_cloud(r, nullptr, nullptr, {"a</script><b>", "b", "c"});
  const std::string page = viewer_page(v, "t");
  EXPECT_EQ(count_of(page, web_bundle_js().substr(0, 200)), 1u);
  EXPECT_EQ(count_of(page, "</script>"),
            2u);  // the data element's and the bundle's own, nothing from the names
  EXPECT_THAT(page, HasSubstr("a\\u003c/script>\\u003cb>"));
  // A report with two scans: two widgets, one bundle.
  TempDir dir("viewer_report");
  Room out = r;
  out.label = {0, 1, 2, 0, 1, 2, 0};
  write_cloud(dir / "a.labels.ply", out);
  write_cloud(dir / "b.labels.ply", out);
  HtmlReport report("r");
  EXPECT_TRUE(add_segmented_scan_viewer(report, dir / "a.labels.ply"));
  EXPECT_TRUE(add_segmented_scan_viewer(report, dir / "b.labels.ply"));
  EXPECT_FALSE(add_segmented_scan_viewer(report, dir / "a.ply"));
  const std::string html = report.str();
  EXPECT_EQ(count_of(html, "class=\"pm-data\""), 2u);
  EXPECT_EQ(count_of(html, web_bundle_js().substr(0, 200)), 1u);
  EXPECT_EQ(HtmlReport("plain").str().find(web_bundle_js().substr(0, 200)), std::string::npos);
}
