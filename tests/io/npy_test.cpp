#include "pointmaml/io/npy.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"

namespace fs = std::filesystem;
using namespace pointmaml;

namespace {

class NpyFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pm_npy_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write_raw(const std::string& name, const std::string& bytes) const {
    std::ofstream(path(name), std::ios::binary) << bytes;
    return path(name);
  }
  // A .npy as numpy writes it: v1 preamble, dict, spaces, '\n', padded to 64 bytes.
  static std::string npy_bytes(const std::string& dict, const std::string& data, int version = 1) {
    const size_t pre = version == 1 ? 10 : 12;
    std::string h = dict;
    while ((pre + h.size() + 1) % 64 != 0) h += ' ';
    h += '\n';
    std::string out = "\x93NUMPY";
    out += static_cast<char>(version);
    out += '\0';
    for (size_t b = 0; b < (version == 1 ? 2u : 4u); ++b) out += static_cast<char>((h.size() >> (8 * b)) & 0xff);
    return out + h + data;
  }
  template <typename T>
  static std::string raw(const std::vector<T>& v) {
    return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  std::string error_of(const std::string& file) const {
    try {
      read_npy(file);
    } catch (const Error& e) {
      return e.what();
    }
    return "no error";
  }
  std::string cloud_error_of(const std::string& file) const {
    try {
      read_npy_cloud(file);
    } catch (const Error& e) {
      return e.what();
    }
    return "no error";
  }

  fs::path dir_;
};

}  // namespace

TEST_F(NpyFiles, RoundTripsEveryDtypeAndShape) {
  const std::vector<std::string> dtypes = {"<f4", "<f8", "|u1", "|i1", "<u2", "<i2", "<u4", "<i4", "<u8", "<i8", "|b1"};
  const std::vector<std::vector<int64_t>> shapes = {{}, {0}, {7}, {3, 7}, {2, 3, 5}, {1, 0, 4}};
  Rng rng(5);
  for (const auto& dt : dtypes) {
    for (const auto& shape : shapes) {
      int64_t n = 1;
      for (auto d : shape) n *= d;
      const int item = npy_itemsize(dt);
      std::vector<char> data(static_cast<size_t>(n * item));
      for (auto& c : data) c = static_cast<char>(dt == "|b1" ? rng.uniform_int(2) : rng.uniform_int(256));
      const std::string file = path("a.npy");
      write_npy(file, dt, shape, data.data());
      const NpyArray a = read_npy(file);
      EXPECT_EQ(a.dtype, dt);
      EXPECT_EQ(a.shape, shape);
      EXPECT_EQ(a.bytes, data);
      EXPECT_EQ(a.size(), n);
      // numpy's layout: the preamble is a multiple of 64 bytes.
      EXPECT_EQ((fs::file_size(file) - data.size()) % 64, 0u);
    }
  }
  EXPECT_EQ(npy_itemsize("<u1"), 1);  // same as |u1
  EXPECT_THROW(npy_itemsize("<c8"), Error);
}

TEST_F(NpyFiles, ReadsNumpyHeaderVariants) {
  const std::vector<float> v = {1, 2, 3, 4, 5, 6};
  const NpyArray a =
      read_npy(write_raw("v1.npy", npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", raw(v))));
  EXPECT_EQ(a.shape, (std::vector<int64_t>{2, 3}));
  float back[6];
  std::memcpy(back, a.bytes.data(), sizeof back);
  EXPECT_EQ(back[5], 6.0f);
  const NpyArray b = read_npy(
      write_raw("v2.npy", npy_bytes("{\"shape\": (6,), \"fortran_order\": False, \"descr\": \"<f4\"}", raw(v), 2)));
  EXPECT_EQ(b.shape, (std::vector<int64_t>{6}));
  const NpyArray c = read_npy(write_raw(
      "py2.npy", npy_bytes("{'descr': '<u1', 'fortran_order': False, 'shape': (3L, 2L), }", std::string(6, 'x'))));
  EXPECT_EQ(c.dtype, "|u1");
  EXPECT_EQ(c.shape, (std::vector<int64_t>{3, 2}));
  // A header past 64 KiB needs format 2.0.
  std::vector<int64_t> many(25000, 1);
  const std::string big = path("big.npy");
  const uint8_t one = 7;
  write_npy(big, "|u1", many, &one);
  std::ifstream in(big, std::ios::binary);
  char pre[8];
  in.read(pre, 8);
  EXPECT_EQ(pre[6], 2);
  EXPECT_EQ(read_npy(big).shape.size(), 25000u);
}

TEST_F(NpyFiles, BadFilesSayWhatWasExpected) {
  const std::string d = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }";
  const std::string data = raw(std::vector<float>(6, 1.0f));
  const std::vector<std::pair<std::string, std::string>> cases = {
      {write_raw("empty.npy", ""), "expected a .npy file (starting with \\x93NUMPY), got a file of 0 bytes"},
      {write_raw("magic.npy", "PK\x03\x04 this is a zip file"),
       "expected a .npy file (starting with \\x93NUMPY), got other data"},
      {write_raw("short_header.npy", npy_bytes(d, data).substr(0, 40)), "got a file of only 40 bytes (truncated)"},
      {write_raw("truncated.npy", npy_bytes(d, data.substr(0, 20))), "= 24 bytes, but the file holds 20 bytes"},
      {write_raw("lying.npy", npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (10, 3), }", data)),
       "the header says shape (10, 3) of <f4 = 120 bytes, but the file holds 24 bytes"},
      {write_raw("overflow.npy",
                 npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (4611686018427387904, 8), }", data)),
       "more bytes than 64 bits count"},
      {write_raw("fortran.npy", npy_bytes("{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }", data)),
       "expected C order (fortran_order False), got a Fortran-ordered array"},
      {write_raw("big_endian.npy", npy_bytes("{'descr': '>f4', 'fortran_order': False, 'shape': (2, 3), }", data)),
       "expected a little-endian dtype ('<f4'), got '>f4'"},
      {write_raw("complex.npy", npy_bytes("{'descr': '<c8', 'fortran_order': False, 'shape': (3,), }", data)),
       "expected a dtype among <f4 <f8"},
      {write_raw("structured.npy",
                 npy_bytes("{'descr': [('x', '<f4')], 'fortran_order': False, 'shape': (6,), }", data)),
       "got a structured dtype"},
      {write_raw("no_shape.npy", npy_bytes("{'descr': '<f4', 'fortran_order': False, }", data)),
       "expected a .npy header with descr, fortran_order and shape"},
      {write_raw("bad_shape.npy", npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (2, -3), }", data)),
       "expected a non-negative dimension at byte"},
      {write_raw("version.npy", std::string("\x93NUMPY\x09\x00\x10\x00{}", 12)),
       "expected .npy format version 1, 2 or 3, got 9"},
      {path("missing.npy"), "no such file"},
      {dir_.string(), "expected a .npy file, got a directory"},
  };
  for (const auto& [file, want] : cases) {
    const std::string got = error_of(file);
    EXPECT_EQ(got.rfind(file + ": ", 0), 0u) << got;
    EXPECT_NE(got.find(want), std::string::npos) << file << ": " << got;
  }
}

TEST_F(NpyFiles, CloudsInEveryLayoutAndPrecision) {
  Room room;
  room.name = "r";
  room.xyz = {0.5f, 1, 2, -3, 4.25f, 5, 6, 7, 8.125f};
  room.rgb = {0, 128, 255, 1, 2, 3, 10, 20, 30};
  room.label = {0, 12, 3};
  for (int layout : {3, 6, 7}) {
    Room r = room;
    if (layout < 7) r.label.clear();
    if (layout < 6) r.rgb.clear();
    const std::string file = path("cloud" + std::to_string(layout) + ".npy");
    write_npy_cloud(file, r);
    const NpyArray a = read_npy(file);
    EXPECT_EQ(a.dtype, "<f4");
    EXPECT_EQ(a.shape, (std::vector<int64_t>{3, layout}));
    const Room back = read_npy_cloud(file);
    EXPECT_EQ(back.name, "cloud" + std::to_string(layout));
    EXPECT_EQ(back.xyz, r.xyz);
    EXPECT_EQ(back.rgb, r.rgb);
    EXPECT_EQ(back.label, r.label);
  }
  // float64 [N,7] as numpy's collect_indoor3d_data output before a cast.
  std::vector<double> d = {1.5, 2, 3, 10, 20, 30, 4, 4, 5, 6, 40, 50, 60, 11};
  write_npy(path("f8.npy"), "<f8", {2, 7}, d.data());
  const Room f8 = read_npy_cloud(path("f8.npy"));
  EXPECT_EQ(f8.xyz, (std::vector<float>{1.5f, 2, 3, 4, 5, 6}));
  EXPECT_EQ(f8.rgb, (std::vector<uint8_t>{10, 20, 30, 40, 50, 60}));
  EXPECT_EQ(f8.label, (std::vector<int32_t>{4, 11}));
  // Labels without colour are kept, with rgb 0.
  Room no_rgb = room;
  no_rgb.rgb.clear();
  write_npy_cloud(path("no_rgb.npy"), no_rgb);
  EXPECT_EQ(read_npy_cloud(path("no_rgb.npy")).rgb, std::vector<uint8_t>(9, 0));
  Room bad = room;
  bad.label.pop_back();
  EXPECT_THROW(write_npy_cloud(path("bad.npy"), bad), Error);
}

TEST_F(NpyFiles, NonFiniteRowsDroppedBadValuesAreErrors) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  std::vector<float> v = {1, 2, 3, 4, 5, 6, 0, nan, 2, 3, 4, 5, 6, 1, 7, 8, -inf, 1, 1, 1, 2, 9, 9, 9, 9, 9, 9, 3};
  write_npy(path("nan.npy"), "<f4", {4, 7}, v.data());
  NpyCloudReport report;
  const Room r = read_npy_cloud(path("nan.npy"), &report);
  EXPECT_EQ(r.size(), 2);
  EXPECT_EQ(report.dropped_non_finite, 2);
  EXPECT_EQ(r.label, (std::vector<int32_t>{0, 3}));

  auto write7 = [&](const std::string& name, std::vector<float> row) {
    write_npy(path(name), "<f4", {1, 7}, row.data());
    return path(name);
  };
  EXPECT_NE(cloud_error_of(write7("rgb.npy", {0, 0, 0, 300, 0, 0, 1})).find("row 0: expected rgb in 0..255, got 300"),
            std::string::npos);
  EXPECT_NE(cloud_error_of(write7("rgb01.npy", {0, 0, 0, 0.5f, -0.1f, 0, 1})).find("expected rgb in 0..255"),
            std::string::npos);
  EXPECT_NE(cloud_error_of(write7("frac.npy", {0, 0, 0, 1, 1, 1, 2.5f}))
                .find("expected a label that is an integer >= 0, got 2.5"),
            std::string::npos);
  EXPECT_NE(cloud_error_of(write7("neg.npy", {0, 0, 0, 1, 1, 1, -1})).find("got -1"), std::string::npos);
  EXPECT_NE(cloud_error_of(write7("nanlabel.npy", {0, 0, 0, 1, 1, 1, nan})).find("expected a label"),
            std::string::npos);
  EXPECT_NE(cloud_error_of(write7("allnan.npy", {nan, 0, 0, 1, 1, 1, 1})).find("got 1 rows all NaN/Inf"),
            std::string::npos);
  std::vector<float> five(10, 1.0f);
  write_npy(path("five.npy"), "<f4", {2, 5}, five.data());
  EXPECT_NE(
      cloud_error_of(path("five.npy")).find("expected a point cloud of shape [N,3] (xyz), [N,6] (xyz rgb) or [N,7]"),
      std::string::npos);
  std::vector<int32_t> ints(6, 1);
  write_npy(path("ints.npy"), "<i4", {2, 3}, ints.data());
  EXPECT_NE(cloud_error_of(path("ints.npy")).find("expected a float32 or float64 point cloud, got dtype <i4"),
            std::string::npos);
  write_npy(path("empty.npy"), "<f4", {0, 3}, nullptr);
  EXPECT_NE(cloud_error_of(path("empty.npy")).find("got an empty array"), std::string::npos);
}

TEST_F(NpyFiles, WritesAtomicallyAndIntoMissingFoldersOnly) {
  const std::string file = path("keep.npy");
  const float x = 1;
  write_npy(file, "<f4", {1}, &x);
  const auto before = fs::file_size(file);
  EXPECT_THROW(write_npy(file, "<c16", {1}, &x), Error);  // refused before touching the file
  EXPECT_EQ(fs::file_size(file), before);
  write_raw("a_file", "x");
  EXPECT_THROW(write_npy(path("a_file") + "/inside.npy", "<f4", {1}, &x), Error);
  EXPECT_THROW(write_npy(path("neg.npy"), "<f4", {-1}, &x), Error);
}
