#include "pointmaml/io/cloud_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "io/io_fixture.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/core/rng.h"

namespace fs = std::filesystem;
using namespace pointmaml;
using ::testing::HasSubstr;

namespace {

fs::path make_temp_dir(const std::string& tag) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string("pm_cloud_") + std::to_string(::getpid()) + "_" + tag + "_" + info->name();
  for (char& c : name)
    if (c == '/') c = '_';
  const fs::path dir = fs::temp_directory_path() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

template <typename F>
std::string error_of(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an Error";
  return "";
}

std::string data_dir() { return std::string(PM_SHARED_DIR) + "/data/"; }

Room random_room(int64_t n, bool rgb, bool label, uint64_t seed) {
  Rng rng(seed);
  Room r;
  for (int64_t i = 0; i < 3 * n; ++i) r.xyz.push_back(static_cast<float>(rng.uniform(-50.0, 50.0)));
  if (rgb)
    for (int64_t i = 0; i < 3 * n; ++i) r.rgb.push_back(static_cast<uint8_t>(rng.uniform_int(256)));
  if (label)
    for (int64_t i = 0; i < n; ++i) r.label.push_back(static_cast<int32_t>(rng.uniform_int(13)));
  return r;
}

struct Format {
  std::string name, ext;
  bool ascii;
  double tolerance;   // 0: bit-exact xyz
  bool keeps_absent;  // a room without colour/labels reads back without them
  bool reads_empty;   // a zero-point file reads back as zero points (npy refuses it instead)
};

const Format kFormats[] = {
    {"npy", ".npy", false, 0.0, false, false},    {"ply_binary", ".ply", false, 0.0, true, true},
    {"ply_ascii", ".ply", true, 0.0, true, true}, {"pcd_binary", ".pcd", false, 0.0, true, true},
    {"pcd_ascii", ".pcd", true, 0.0, true, true}, {"text", ".txt", false, 6e-4, true, true},  // 3 decimals
    {"csv", ".csv", false, 6e-4, true, true},
};

void PrintTo(const Format& f, std::ostream* os) { *os << f.name; }

using RoundTripParam = std::tuple<Format, bool, bool, int>;  // format, rgb, label, points

class CloudRoundTrip : public ::testing::TestWithParam<RoundTripParam> {};

TEST_P(CloudRoundTrip, WriteThenReadGivesTheSameRoom) {
  const auto& [format, rgb, label, n] = GetParam();
  const fs::path dir = make_temp_dir(format.name);
  struct Cleanup {
    fs::path p;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(p, ec);
    }
  } cleanup{dir};
  const Room room = random_room(n, rgb, label, static_cast<uint64_t>(n * 4 + rgb * 2 + label));
  const std::string path = (dir / ("cloud_7" + format.ext)).string();
  CloudWriteOptions wo;
  wo.ascii = format.ascii;
  write_cloud(path, room, wo);
  if (n == 0 && !format.reads_empty) {
    EXPECT_THAT(error_of([&] { read_cloud(path); }), HasSubstr("empty"));
    return;
  }
  const Room back = read_cloud(path);
  EXPECT_EQ(back.name, "cloud_7");
  ASSERT_EQ(back.size(), n);
  if (format.tolerance == 0.0) {
    EXPECT_EQ(back.xyz, room.xyz);
  } else {
    for (size_t k = 0; k < room.xyz.size(); ++k) ASSERT_NEAR(back.xyz[k], room.xyz[k], format.tolerance) << k;
  }
  if (rgb || format.keeps_absent) {
    EXPECT_EQ(back.rgb, room.rgb);
  }
  if (label || format.keeps_absent) {
    EXPECT_EQ(back.label, room.label);
  }
}

INSTANTIATE_TEST_SUITE_P(FormatsTimesOptions, CloudRoundTrip,
                         ::testing::Combine(::testing::ValuesIn(kFormats), ::testing::Bool(), ::testing::Bool(),
                                            ::testing::Values(0, 1, 3, 7)),
                         [](const ::testing::TestParamInfo<RoundTripParam>& info) {
                           return std::get<0>(info.param).name + (std::get<1>(info.param) ? "_rgb" : "_norgb") +
                                  (std::get<2>(info.param) ? "_label" : "_nolabel") + "_" +
                                  std::to_string(std::get<3>(info.param));
                         });

class CloudIoTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = make_temp_dir("io"); }
  void TearDown() override { fs::remove_all(dir_); }
  std::string put(const std::string& name, const std::string& bytes) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return p;
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(CloudIoTest, FormatByExtension) {
  EXPECT_EQ(cloud_format_of("a/b.PLY"), CloudFormat::kPly);
  EXPECT_EQ(cloud_format_of("x.pts"), CloudFormat::kText);
  EXPECT_EQ(cloud_format_of("x.xyz"), CloudFormat::kText);
  EXPECT_EQ(cloud_format_of("x.bin"), CloudFormat::kBin);
  EXPECT_EQ(cloud_format_of("x.npy"), CloudFormat::kNpy);
  EXPECT_EQ(cloud_format_of("x.LAS"), CloudFormat::kLas);
  EXPECT_EQ(cloud_format_of("x.laz"), CloudFormat::kLas);  // whose reader refuses it with the fix
  EXPECT_EQ(cloud_format_of("x.e57"), CloudFormat::kE57);
  const std::string msg = error_of([] { read_cloud("scan.obj"); });
  EXPECT_THAT(msg, HasSubstr("scan.obj: expected a point-cloud file ending in one of .npy .ply .pcd .txt"));
  EXPECT_THAT(msg, HasSubstr("convert ")) << "says how to read a text file of another name";
  EXPECT_THAT(msg, HasSubstr(".las .laz .e57, got \".obj\""));
  EXPECT_THAT(error_of([] { parse_cloud_format("obj"); }),
              HasSubstr("expected one of auto npy ply pcd text bin las e57"));
  EXPECT_EQ(parse_cloud_format("pcd"), CloudFormat::kPcd);
  // An explicit format overrides the extension.
  CloudReadOptions o;
  o.format = CloudFormat::kText;
  EXPECT_EQ(read_cloud(put("pts.dat", "1 2 3\n"), o).size(), 1);
}

TEST_F(CloudIoTest, NonFiniteDroppedWithCountAndHugeKept) {
  const std::string p = put("n.txt", "1 2 3 5\nnan 0 0 6\n0 inf 0 7\n1e30 0 0 8\n4 5 6 9\n");
  const long before = log::warning_count();
  const Room r = read_cloud(p);
  EXPECT_EQ(log::warning_count(), before + 2);  // the dropped count, and the 1e30 coordinate
  EXPECT_EQ(r.label, (std::vector<int32_t>{5, 8, 9}));
  EXPECT_EQ(r.xyz[3], 1e30f);
  CloudReadOptions keep;
  keep.drop_non_finite = false;
  EXPECT_EQ(read_cloud(p, keep).size(), 5);
  if (!pointmaml::testing::shared_data("mosd_tabletop/test45.pcd").empty())
    EXPECT_EQ(read_cloud(data_dir() + "mosd_tabletop/test45.pcd", keep).size(), 640 * 480);
  Room room = r;
  room.xyz[1] = NAN;
  room.rgb = {1, 1, 1, 2, 2, 2, 3, 3, 3};
  EXPECT_EQ(drop_non_finite_points(room), 1);
  EXPECT_EQ(room.rgb, (std::vector<uint8_t>{2, 2, 2, 3, 3, 3}));
  EXPECT_EQ(room.label, (std::vector<int32_t>{8, 9}));
}

// Labels from a separate file, on files written here (covered where ../shared is absent).
TEST_F(CloudIoTest, BinWithLabelsFromAFileMadeHere) {
  Room room;
  room.xyz = {0, 0, 0, 1, 1, 1, 2, 2, 2};
  room.rgb = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  write_cloud(path("p.bin"), room);
  const int64_t labels[3] = {4, 0, 12};
  put("p.labels.bin", std::string(reinterpret_cast<const char*>(labels), sizeof(labels)));
  put("p.labels.txt", "4\n0\n12\n");
  CloudReadOptions o;
  o.labels_path = path("p.labels.bin");
  EXPECT_EQ(read_cloud(path("p.bin"), o).label, (std::vector<int32_t>{4, 0, 12}));
  o.labels_path = path("p.labels.txt");
  EXPECT_EQ(read_cloud(path("p.bin"), o).label, (std::vector<int32_t>{4, 0, 12}));
  put("short.txt", "4\n0\n");
  o.labels_path = path("short.txt");
  EXPECT_THAT(error_of([&] { read_cloud(path("p.bin"), o); }), HasSubstr("short.txt"));
}

TEST_F(CloudIoTest, BinWithLabelsFromASeparateFile) {
  PM_SKIP_WITHOUT_SHARED(shared_, "mmdet3d_fixtures");
  const Room s = read_cloud(data_dir() + "unlabeled_real/scannet_scene0000_00.bin");
  EXPECT_EQ(s.size(), 40684);
  EXPECT_EQ(s.name, "scannet_scene0000_00");
  CloudReadOptions o;
  o.labels_path = data_dir() + "mmdet3d_fixtures/s3dis/semantic_mask/Area_1_office_2.bin";
  const Room a = read_cloud(data_dir() + "mmdet3d_fixtures/s3dis/points/Area_1_office_2.bin", o);
  ASSERT_EQ(a.size(), 100);
  // Class histogram of the mask (numpy.bincount): 19 14 39 2 2 2 6 4 2 2 3 0 5.
  std::vector<int> hist(13, 0);
  for (int32_t l : a.label) ++hist[static_cast<size_t>(l)];
  EXPECT_EQ(hist, (std::vector<int>{19, 14, 39, 2, 2, 2, 6, 4, 2, 2, 3, 0, 5}));
  o.labels_path = data_dir() + "mmdet3d_fixtures/s3dis/semantic_mask/Area_1_office_2.bin";
  EXPECT_THAT(error_of([&] { read_cloud(data_dir() + "unlabeled_real/scannet_scene0000_00.bin", o); }),
              HasSubstr("expected 40684 labels (one per point of the cloud), got 100"));
  // Written back as .bin and read again; .bin cannot hold a cloud without colour.
  write_cloud(path("a.bin"), a);
  const Room b = read_cloud(path("a.bin"));
  EXPECT_EQ(b.xyz, a.xyz);
  EXPECT_EQ(b.rgb, a.rgb);
  Room plain;
  plain.xyz = {1, 2, 3};
  EXPECT_THAT(error_of([&] { write_cloud(path("p.bin"), plain); }), HasSubstr("stores x y z r g b"));
}

TEST_F(CloudIoTest, DescribeSaysFormatHeaderCountBoundsAndLabels) {
  if (!pointmaml::testing::shared_data("mosd_tabletop/test44.pcd").empty()) {
    const std::string d = describe_cloud(data_dir() + "mosd_tabletop/test44.pcd");
    EXPECT_THAT(d, HasSubstr("format:  pcd"));
    EXPECT_THAT(d, HasSubstr("FIELDS label x y z rgba"));
    EXPECT_THAT(d, HasSubstr("WIDTH 640 HEIGHT 480 (organised) POINTS 307200"));
    EXPECT_THAT(d, HasSubstr("134926 points with NaN/Inf coordinates dropped"));
    EXPECT_THAT(d, HasSubstr("points:  172274\n"));
    EXPECT_THAT(d, HasSubstr("bounds:  x [-0.567, 0.386]"));
    EXPECT_THAT(d, HasSubstr("colour:  yes"));
    EXPECT_THAT(d, HasSubstr("labels:  yes"));
  }
  Room room;
  room.xyz = {0, 0, 0, 1, 2, 3, 4, 4, 4};
  room.label = {5, 5, 2};
  write_cloud(path("r.ply"), room);
  const std::string p = describe_cloud(path("r.ply"));
  EXPECT_THAT(p, HasSubstr("ply binary_little_endian"));
  EXPECT_THAT(p, HasSubstr("element vertex 3: float x float y float z int label"));
  EXPECT_THAT(p, HasSubstr("size 4.000 x 4.000 x 4.000"));
  EXPECT_THAT(p, HasSubstr("colour:  no"));
  EXPECT_THAT(p, HasSubstr("labels:  yes, 2 distinct"));
  EXPECT_THAT(p, HasSubstr("     5:          2 (66.7%)"));
}

TEST_F(CloudIoTest, WriteErrors) {
  Room room;
  room.xyz = {1, 2, 3};
  room.rgb = {1, 2, 3};
  put("file", "x");
  for (const char* ext : {".ply", ".pcd", ".txt", ".csv", ".npy", ".bin"})
    EXPECT_THAT(error_of([&] { write_cloud(path("file") + "/out" + ext, room); }), HasSubstr("to be a directory"))
        << ext;
  const std::vector<float> conf = {1.f};
  CloudWriteOptions o;
  o.confidence = &conf;
  EXPECT_THAT(error_of([&] { write_cloud(path("c.pcd"), room, o); }), HasSubstr("confidence is written to .ply only"));
  EXPECT_THAT(error_of([&] { write_cloud(path("c.obj"), room); }), HasSubstr("expected a point-cloud file ending in"));
  fs::create_directories(path("dir.ply"));
  EXPECT_THAT(error_of([&] { read_cloud(path("dir.ply")); }), HasSubstr("expected a file, got a directory"));
}

std::string run(const std::string& cmd, int* rc) {
  std::string out;
  FILE* f = ::popen((cmd + " 2>&1").c_str(), "r");
  if (f == nullptr) return out;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), f)) > 0) out.append(buf, n);
  const int status = ::pclose(f);
  *rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

TEST_F(CloudIoTest, CliConvertsPcdToPlyAndDescribesIt) {
  PM_SKIP_WITHOUT_SHARED(shared_, "mosd_tabletop/test43.pcd");
  const std::string in = data_dir() + "mosd_tabletop/test43.pcd";
  const std::string out = path("test43.ply");
  int rc = -1;
  const std::string log = run(std::string(PM_CLI) + " convert " + in + " " + out, &rc);
  ASSERT_EQ(rc, 0) << log;
  const Room ply = read_cloud(out);
  const Room pcd = read_cloud(in);
  EXPECT_EQ(ply.size(), 170986);
  EXPECT_EQ(ply.xyz, pcd.xyz);
  EXPECT_EQ(ply.rgb, pcd.rgb);
  EXPECT_EQ(ply.label, pcd.label);
  const std::string info = run(std::string(PM_CLI) + " info " + out, &rc);
  EXPECT_EQ(rc, 0) << info;
  EXPECT_THAT(info, HasSubstr("points:  170986"));
  EXPECT_THAT(info, HasSubstr("element vertex 170986"));
  // Text with an extra column, through --label-column, and the ascii PLY option.
  const std::string txt = data_dir() + "mmdet3d_fixtures/scannet_scene0000_00_xyzrgb_sem_ins.txt";
  run(std::string(PM_CLI) + " convert " + txt + " " + path("s.ply") + " --label-column 6 --ascii", &rc);
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(read_cloud(path("s.ply")).label.size(), 100u);
  // Failures exit non-zero with the reason.
  const std::string bad = run(std::string(PM_CLI) + " convert " + path("none.pcd") + " " + path("x.ply"), &rc);
  EXPECT_EQ(rc, 1);
  EXPECT_THAT(bad, HasSubstr("error: "));
  EXPECT_THAT(bad, HasSubstr("none.pcd: no such file"));
  EXPECT_FALSE(fs::exists(path("x.ply")));
  const std::string h5 = run(std::string(PM_CLI) + " info " + put("blocks.h5", "x"), &rc);
  EXPECT_EQ(rc, 0);
  EXPECT_THAT(h5, HasSubstr("not a point cloud"));
}

}  // namespace

TEST_F(CloudIoTest, ClassNamesInPlyAndPcdHeadersTravelWithoutASidecar) {
  // A PLY a user made, naming its classes in a header comment.
  const std::string ply = put("forest.ply",
                              "ply\nformat ascii 1.0\ncomment classes ground tree clutter\nelement vertex 3\n"
                              "property float x\nproperty float y\nproperty float z\nproperty int label\nend_header\n"
                              "0 0 0 0\n1 0 2 1\n2 1 1 2\n");
  Room r = read_cloud(ply);
  EXPECT_EQ(r.class_names, (std::vector<std::string>{"ground", "tree", "clutter"}));
  // A label beyond the names is an error that says so.
  const std::string bad = put("bad.ply",
                              "ply\nformat ascii 1.0\ncomment classes ground tree\nelement vertex 1\n"
                              "property float x\nproperty float y\nproperty float z\nproperty int label\nend_header\n"
                              "0 0 0 5\n");
  EXPECT_THAT(error_of([&] { read_cloud(bad); }), HasSubstr("label 5 has no name"));
  // Written PLY and PCD carry the names in their headers; read back with the sidecar removed.
  for (const std::string name : {"out.ply", "out.pcd"}) {
    write_cloud(path(name), r);
    fs::remove(cloud_sidecar_path(path(name)));
    const Room back = read_cloud(path(name));
    EXPECT_EQ(back.class_names, r.class_names) << name;
    EXPECT_EQ(back.label, r.label) << name;
  }
  // A name with a space cannot go in the header: the sidecar alone carries it.
  r.class_names = {"bare ground", "tree", "clutter"};
  write_cloud(path("spaced.ply"), r);
  EXPECT_EQ(read_cloud(path("spaced.ply")).class_names, r.class_names);
  fs::remove(cloud_sidecar_path(path("spaced.ply")));
  EXPECT_TRUE(read_cloud(path("spaced.ply")).class_names.empty());
}

TEST_F(CloudIoTest, ACloudWrittenWithoutClassNamesLeavesNoStaleSidecarBehind) {
  // suggest-blocks wrote block ids as labels over a scan whose classes had named an earlier file
  // of the same path: the old sidecar's names then made the new file unreadable.
  Room r;
  r.xyz = {0, 0, 0, 1, 0, 0};
  r.label = {0, 1};
  r.class_names = {"ground", "tree"};
  r.class_names.push_back("with space");  // keeps the names out of the PLY header: the sidecar has them
  write_cloud(path("blocks.ply"), r);
  ASSERT_TRUE(fs::exists(cloud_sidecar_path(path("blocks.ply"))));
  Room ids = r;
  ids.class_names.clear();
  ids.label = {-1, 863};
  write_cloud(path("blocks.ply"), ids);
  EXPECT_FALSE(fs::exists(cloud_sidecar_path(path("blocks.ply"))));
  const Room back = read_cloud(path("blocks.ply"));
  EXPECT_TRUE(back.class_names.empty());
  EXPECT_EQ(back.label, ids.label);
}

TEST_F(CloudIoTest, CliConvertMapsRawLabelCodesThroughAClassMap) {
  // Oakland's layout: x y z code confidence, in a file whose extension says nothing.
  const std::string in = put("tile.xyz_label_conf", "0 0 0 1200 2\n1 0 0 1400 2\n0 1 0 1004 2\n1 1 1 1200 2\n");
  const std::string map =
      put("codes.classes", "classes ground facade other\n1200 ground\n1400 facade\nunknown other\n");
  int rc = -1;
  const std::string log = run(std::string(PM_CLI) + " convert " + in + " " + path("tile.ply") +
                                  " --format text --label-column 3 --class-map " + map,
                              &rc);
  ASSERT_EQ(rc, 0) << log;
  EXPECT_THAT(log, HasSubstr("labels (3 classes)"));
  const Room r = read_cloud(path("tile.ply"));
  EXPECT_EQ(r.class_names, (std::vector<std::string>{"ground", "facade", "other"}));
  EXPECT_EQ(r.label, (std::vector<int32_t>{0, 1, 2, 0}));
  // Without labels there is nothing to map: said, and nothing written.
  const std::string bad = run(std::string(PM_CLI) + " convert " + put("xyz.txt", "0 0 0\n1 1 1\n") + " " +
                                  path("none.ply") + " --class-map " + map,
                              &rc);
  EXPECT_NE(rc, 0);
  EXPECT_THAT(bad, HasSubstr("has no labels to map"));
  EXPECT_FALSE(fs::exists(path("none.ply")));
}

TEST_F(CloudIoTest, ADepthCamerasFrameTravelsInTheSidecar) {
  // A support painted on an organised PCD (a depth camera's frame) is written as a PLY in that
  // frame: levelling reads the sign of up from the camera's side, so the flag must come back.
  Room r;
  r.xyz = {0, 0, 1, 1, 0, 1, 0, 1, 1};
  r.label = {0, 1, 0};
  r.sensor_frame = true;
  for (const std::string name : {"camera.ply", "camera.txt", "camera.npy"}) {
    write_cloud(path(name), r);
    EXPECT_TRUE(read_cloud(path(name)).sensor_frame) << name;
  }
  r.sensor_frame = false;
  write_cloud(path("camera.ply"), r);  // nothing else for a sidecar to say: it goes
  EXPECT_FALSE(fs::exists(cloud_sidecar_path(path("camera.ply"))));
  EXPECT_FALSE(read_cloud(path("camera.ply")).sensor_frame);
  put("camera.ply.pointmaml.json", "{\"sensor_frame\": \"yes\"}");
  EXPECT_THAT(error_of([&] { read_cloud(path("camera.ply")); }),
              HasSubstr("expected {\"sensor_frame\": true or false}"));
}
