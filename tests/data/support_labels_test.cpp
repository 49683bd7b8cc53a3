// Labelling support blocks: the task's blocks, painted labels checked, the support file holding
// exactly the painted points, labels files of another task refused, and the support re-cut as
// `adapt --support` cuts it.
#include "pointmaml/data/support_labels.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <map>

#include "data/data_fixtures.h"
#include "error_of.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/io/cloud_io.h"
#include "temp_dir.h"

namespace fs = std::filesystem;
using namespace pointmaml;
using pointmaml::testing::TempDir;
using ::testing::HasSubstr;

namespace {

Room scan() {
  const double extent[3] = {4.3, 3.2, 2.5}, origin[3] = {100.0, 200.0, 0.0};
  Room r = fixtures::random_room("site", 6007, extent, origin, 4, 11);
  r.origin = {5e5, 4e6, 12.0};
  return r;
}

LabelTask task(const std::vector<std::string>& classes = {"ground", "wall", "tree"}) {
  LabelTaskOptions o;
  o.shots = 3;
  return make_label_task(scan(), classes, o);
}

using pointmaml::testing::error_of;

// Every point of the chosen blocks painted, class = (row % classes).
PaintedLabels paint_all(const LabelTask& t) {
  PaintedLabels p;
  for (size_t r = 0; r < t.member.size(); ++r) {
    if (t.member[r] < 0) continue;
    p.rows.push_back(static_cast<uint32_t>(r));
    p.labels.push_back(static_cast<uint16_t>(r % t.classes.size()));
  }
  return p;
}

}  // namespace

TEST(SupportLabels, TaskIsTheSuggestedBlocksAndNeverReadsLabels) {
  const LabelTask t = task();
  ASSERT_EQ(t.chosen.size(), 3u);
  EXPECT_FALSE(t.scan.has_label());
  Room s = scan();
  BlockOptions bo = LabelTaskOptions().blocks;
  const BlockSet c = support_candidates(s, bo);
  EXPECT_EQ(t.chosen, suggest_blocks(c, s, 3));  // suggest-blocks' choice
  EXPECT_EQ(t.member, points_in_blocks(s, c, t.chosen));
  EXPECT_EQ(t.fingerprint, task().fingerprint);
  EXPECT_NE(t.fingerprint, task({"a", "b"}).fingerprint);
  EXPECT_THAT(error_of([] { task({"only"}); }), HasSubstr("label: expected 2..254 classes to paint, got 1"));
  EXPECT_THAT(error_of([] { task({"a", "a"}); }), HasSubstr("expected distinct class names, got 'a' twice"));
  LabelTaskOptions o;
  o.shots = 500;
  EXPECT_THAT(error_of([&] { make_label_task(scan(), {"a", "b"}, o); }), HasSubstr("expected 1 <= --shots <= "));
  EXPECT_THAT(error_of([&] {
                make_label_task(Room{}, {"a", "b"}, LabelTaskOptions());
              }),
              HasSubstr("expected points to label, got none"));
}

TEST(SupportLabels, PaintedEntriesAreChecked) {
  const LabelTask t = task();
  uint32_t outside = 0;
  while (t.member[outside] >= 0) ++outside;
  uint32_t inside = 0;
  while (t.member[inside] < 0) ++inside;
  EXPECT_THAT(error_of([&] {
                check_painted(t, {{outside}, {0}}, "POST /labels");
              }),
              HasSubstr("POST /labels: entry 0: expected a point of the 3 blocks to label, got row " +
                        std::to_string(outside)));
  EXPECT_THAT(error_of([&] {
                check_painted(t, {{inside, inside}, {0, 1}}, "f");
              }),
              HasSubstr("entry 1: expected each row once"));
  EXPECT_THAT(error_of([&] {
                check_painted(t, {{inside}, {3}}, "f");
              }),
              HasSubstr("entry 0: expected a class index in 0..2, got 3"));
  EXPECT_THAT(error_of([&] {
                check_painted(t, {{6007}, {0}}, "f");
              }),
              HasSubstr("expected a point of the scan (row < 6007), got row 6007"));
  EXPECT_THAT(error_of([&] {
                painted_from_json(t, Json{{"rows", "!!!!"}, {"labels", ""}}, "POST /labels");
              }),
              HasSubstr("POST /labels: field 'rows': base64_decode"));
  EXPECT_THAT(error_of([&] {
                painted_from_json(t, Json{{"rows", "AAA="}, {"labels", ""}}, "POST /labels");
              }),
              HasSubstr("field 'rows': expected a multiple of 4 bytes, got 2"));
}

TEST(SupportLabels, SupportFileHoldsExactlyThePaintedPoints) {
  TempDir dir("support_file");
  const LabelTask t = task();
  PaintedLabels p = paint_all(t);
  // Leave a few unpainted: they must not be in the file.
  p.rows.resize(p.rows.size() - 5);
  p.labels.resize(p.labels.size() - 5);
  save_support(t, p, dir / "support.ply", dir / "support.labels.json");
  const Room s = read_cloud(dir / "support.ply");
  ASSERT_EQ(s.size(), static_cast<int64_t>(p.rows.size()));
  EXPECT_EQ(s.class_names, t.classes);
  EXPECT_EQ(s.origin, t.scan.origin);
  std::map<std::array<float, 3>, int32_t> want;
  for (size_t i = 0; i < p.rows.size(); ++i) {
    const float* x = &t.scan.xyz[3 * p.rows[i]];
    want[{x[0], x[1], x[2]}] = p.labels[i];
  }
  for (int64_t i = 0; i < s.size(); ++i) {
    const auto it = want.find({s.xyz[3 * i], s.xyz[3 * i + 1], s.xyz[3 * i + 2]});
    ASSERT_NE(it, want.end()) << "point " << i << " of the support was not painted";
    EXPECT_EQ(s.label[static_cast<size_t>(i)], it->second);
  }
  // The labels file restores the same state; another task's labels are refused with the reason.
  const PaintedLabels back = read_labels_file(t, dir / "support.labels.json");
  EXPECT_EQ(back.rows, p.rows);
  EXPECT_EQ(back.labels, p.labels);
  EXPECT_THAT(error_of([&] {
                read_labels_file(task({"a", "b", "c"}), dir / "support.labels.json");
              }),
              HasSubstr("got labels made for other classes"));
  write_file_atomic(dir / "x.json", "{\"a\": 1}");
  EXPECT_THAT(error_of([&] { read_labels_file(t, dir / "x.json"); }),
              HasSubstr("expected a labels file of `pointmaml label`"));
}

TEST(SupportLabels, ALevelledScansSupportIsWrittenInTheFilesCoordinates) {
  // `label` shows the scan levelled (data/levelling.h) and keeps the file's coordinates for the
  // support, so that segment --support finds its points in the file.
  LabelTask t = task();
  const Room levelled = support_room(t, paint_all(t));
  t.file_xyz = t.scan.xyz;
  for (float& v : t.file_xyz) v += 100.0f;
  const Room s = support_room(t, paint_all(t));
  ASSERT_EQ(s.xyz.size(), levelled.xyz.size());
  ASSERT_FALSE(s.xyz.empty());
  for (size_t i = 0; i < s.xyz.size(); ++i) ASSERT_EQ(s.xyz[i], levelled.xyz[i] + 100.0f) << i;
  EXPECT_EQ(s.label, levelled.label);
  // In a depth camera's frame (an organised PCD) the support says so, as the scan did: levelled
  // alone (adapt without --scan), its up comes from the camera's side, as the scan's did.
  EXPECT_FALSE(s.sensor_frame);
  t.scan.sensor_frame = true;
  EXPECT_TRUE(support_room(t, paint_all(t)).sensor_frame);
}

TEST(SupportLabels, SupportIsCutIntoItsBlocksAgainAsAdaptCutsIt) {
  // `adapt --support` cuts the file's own grid from its own minimum corner: the painted blocks come
  // back whole but for thin slivers where the first painted point is not on the scan's grid line.
  const LabelTask t = task();
  const Room s = support_room(t, paint_all(t));
  BlockOptions bo;  // the model's blocks: 1 m, 100 points at least
  bo.points = 512;
  const BlockSet recut = support_candidates(s, bo);
  ASSERT_GE(recut.size(), 3);
  const std::vector<int64_t> chosen = suggest_blocks(recut, s, 3);
  const std::vector<int32_t> member = points_in_blocks(s, recut, chosen);
  int64_t in = 0;
  for (const int32_t m : member) in += m >= 0;
  EXPECT_GE(static_cast<double>(in), 0.9 * static_cast<double>(s.size())) << in << " of " << s.size();
}
