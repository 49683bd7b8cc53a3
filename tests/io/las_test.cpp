#include "pointmaml/io/las.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <random>

#include "io/io_fixture.h"
#include "io/survey_truth.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/config.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/ply.h"

using namespace pointmaml;
using ::testing::HasSubstr;

namespace {

class LasTest : public pointmaml::testing::TempDirTest {};

template <typename T>
std::map<std::string, int64_t> histogram(const std::vector<T>& v) {
  std::map<std::string, int64_t> h;
  for (T x : v) ++h[std::to_string(static_cast<int64_t>(x))];
  return h;
}
std::map<std::string, int64_t> json_histogram(const Json& j) {
  std::map<std::string, int64_t> h;
  for (auto it = j.begin(); it != j.end(); ++it) h[it.key()] = it.value().get<int64_t>();
  return h;
}
template <typename T>
std::pair<double, double> range(const std::vector<T>& v) {
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return {static_cast<double>(*lo), static_cast<double>(*hi)};
}

// Every figure of ../shared/data/survey_formats/truth.json (an independent pure-Python decode,
// cross-checked against the upstream projects' own test assertions) for every LAS file.
TEST_F(LasTest, EveryRealSampleMatchesTheIndependentDecode) {
  PM_SKIP_WITHOUT_SHARED(dir, "survey_formats/truth.json");
  int checked = 0;
  for (const auto& [full, file, t] : pointmaml::testing::survey_truth(dir, "las/")) {
    SCOPED_TRACE(file);
    LasReadOptions o;
    o.all_fields = true;
    const LasCloud c = read_las(full, o);
    const LasHeader& h = c.header;
    const LasPoints& p = c.points;
    EXPECT_EQ(h.version(), t["version"].get<std::string>());
    EXPECT_EQ(h.point_format, t["point_format"].get<int>());
    EXPECT_EQ(h.record_length, t["record_length"].get<int>());
    EXPECT_EQ(h.header_size, t["header_size"].get<int>());
    EXPECT_EQ(h.offset_to_point_data, t["offset_to_point_data"].get<uint32_t>());
    EXPECT_EQ(h.legacy_point_count, t["legacy_point_count"].get<uint32_t>());
    EXPECT_EQ(h.point_count, t["point_count"].get<uint64_t>());
    EXPECT_EQ(p.size(), t["decoded_points"].get<int64_t>());
    EXPECT_EQ(h.global_encoding, t["global_encoding"].get<int>());
    EXPECT_EQ(h.generating_software, t["generating_software"].get<std::string>());
    EXPECT_EQ(h.creation_year, t["creation_year"].get<int>());
    EXPECT_EQ(h.extra_bytes, t["extra_bytes_per_record"].get<int>());
    for (size_t a = 0; a < 3; ++a) {
      EXPECT_DOUBLE_EQ(h.scale[a], t["scale"][a].get<double>());
      EXPECT_DOUBLE_EQ(h.offset[a], t["offset"][a].get<double>());
      EXPECT_DOUBLE_EQ(h.min[a], t["header_min"][a].get<double>());
    }
    ASSERT_EQ(h.vlrs.size(), t["vlrs"].size());
    for (size_t v = 0; v < h.vlrs.size(); ++v) {
      EXPECT_EQ(h.vlrs[v].user_id, t["vlrs"][v]["user_id"].get<std::string>());
      EXPECT_EQ(h.vlrs[v].record_id, t["vlrs"][v]["record_id"].get<int>());
      EXPECT_EQ(h.vlrs[v].length, t["vlrs"][v]["length"].get<uint64_t>());
      EXPECT_EQ(h.vlrs[v].description, t["vlrs"][v]["description"].get<std::string>());
    }
    const size_t n_evlrs = t.contains("evlrs") ? t["evlrs"].size() : 0;
    ASSERT_EQ(h.evlrs.size(), n_evlrs);
    for (size_t v = 0; v < n_evlrs; ++v) {
      EXPECT_EQ(h.evlrs[v].user_id, t["evlrs"][v]["user_id"].get<std::string>());
      EXPECT_EQ(h.evlrs[v].record_id, t["evlrs"][v]["record_id"].get<int>());
      EXPECT_EQ(h.evlrs[v].length, t["evlrs"][v]["length"].get<uint64_t>());
    }
    const size_t n_dims = t.contains("extra_bytes_dims") ? t["extra_bytes_dims"].size() : 0;
    ASSERT_EQ(h.extra_dims.size(), n_dims);
    for (size_t d = 0; d < n_dims; ++d) {
      const Json& e = t["extra_bytes_dims"][d];
      EXPECT_EQ(h.extra_dims[d].name, e["name"].get<std::string>());
      EXPECT_EQ(h.extra_dims[d].data_type, e["data_type"].get<int>());
      EXPECT_EQ(h.extra_dims[d].size, e["size"].get<int>());
      // Unset scale / offset (options bits 3 / 4 clear) mean 1 / 0.
      EXPECT_DOUBLE_EQ(h.extra_dims[d].scale, (e["options"].get<int>() & 8) ? e["scale"][0].get<double>() : 1.0);
      EXPECT_DOUBLE_EQ(h.extra_dims[d].offset, (e["options"].get<int>() & 16) ? e["offset"][0].get<double>() : 0.0);
      const auto [lo, hi] = range(p.extra[d]);
      EXPECT_NEAR(lo, t["extra_bytes_ranges"][e["name"].get<std::string>()][0].get<double>(), 1e-9);
      EXPECT_NEAR(hi, t["extra_bytes_ranges"][e["name"].get<std::string>()][1].get<double>(), 1e-9);
    }
    if (p.size() == 0) continue;
    for (size_t a = 0; a < 3; ++a) {
      double lo = 1e300, hi = -1e300;
      int32_t rlo = INT32_MAX, rhi = INT32_MIN;
      for (int64_t i = 0; i < p.size(); ++i) {
        lo = std::min(lo, p.xyz[static_cast<size_t>(3 * i) + a]);
        hi = std::max(hi, p.xyz[static_cast<size_t>(3 * i) + a]);
        rlo = std::min(rlo, p.raw_xyz[static_cast<size_t>(3 * i) + a]);
        rhi = std::max(rhi, p.raw_xyz[static_cast<size_t>(3 * i) + a]);
      }
      EXPECT_NEAR(lo, t["computed_min"][a].get<double>(), 1e-7);
      EXPECT_NEAR(hi, t["computed_max"][a].get<double>(), 1e-7);
      EXPECT_EQ(rlo, t["raw_XYZ_min"][a].get<int32_t>());
      EXPECT_EQ(rhi, t["raw_XYZ_max"][a].get<int32_t>());
    }
    EXPECT_EQ(histogram(p.classification), json_histogram(t["classification_hist"]));
    EXPECT_EQ(histogram(p.return_number), json_histogram(t["return_number_hist"]));
    EXPECT_EQ(histogram(p.number_of_returns), json_histogram(t["number_of_returns_hist"]));
    EXPECT_EQ(histogram(p.point_source_id), json_histogram(t["point_source_ids"]));
    if (t.contains("scanner_channel_hist"))
      EXPECT_EQ(histogram(p.scanner_channel), json_histogram(t["scanner_channel_hist"]));
    if (t.contains("wave_descriptor_index_hist"))
      EXPECT_EQ(histogram(p.wave_descriptor_index), json_histogram(t["wave_descriptor_index_hist"]));
    std::map<std::string, int64_t> flags;
    const int synthetic_bit = 0, overlap_bit = 3;
    for (int64_t i = 0; i < p.size(); ++i) {
      const size_t k = static_cast<size_t>(i);
      if (p.class_flags[k] >> synthetic_bit & 1) ++flags["synthetic"];
      if (p.class_flags[k] >> 1 & 1) ++flags["key_point"];
      if (p.class_flags[k] >> 2 & 1) ++flags["withheld"];
      if (h.point_format >= 6 && (p.class_flags[k] >> overlap_bit & 1)) ++flags["overlap"];
      if (p.scan_direction[k]) ++flags["scan_dir"];
      if (p.edge_of_flight_line[k]) ++flags["edge_of_flight_line"];
    }
    EXPECT_EQ(flags, json_histogram(t["flags"]));
    EXPECT_EQ(range(p.intensity).first, t["intensity_range"][0].get<double>());
    EXPECT_EQ(range(p.intensity).second, t["intensity_range"][1].get<double>());
    EXPECT_EQ(range(p.scan_angle).first, t["scan_angle_range"][0].get<double>());
    EXPECT_EQ(range(p.scan_angle).second, t["scan_angle_range"][1].get<double>());
    if (t.contains("gps_time_range")) {
      EXPECT_DOUBLE_EQ(range(p.gps_time).first, t["gps_time_range"][0].get<double>());
      EXPECT_DOUBLE_EQ(range(p.gps_time).second, t["gps_time_range"][1].get<double>());
    } else {
      EXPECT_TRUE(p.gps_time.empty());
    }
    if (t.contains("rgb_min")) {
      for (size_t ch = 0; ch < 3; ++ch) {
        uint16_t lo = 65535, hi = 0;
        for (int64_t i = 0; i < p.size(); ++i) {
          lo = std::min(lo, p.rgb[static_cast<size_t>(3 * i) + ch]);
          hi = std::max(hi, p.rgb[static_cast<size_t>(3 * i) + ch]);
        }
        EXPECT_EQ(lo, t["rgb_min"][ch].get<int>());
        EXPECT_EQ(hi, t["rgb_max"][ch].get<int>());
      }
    } else {
      EXPECT_TRUE(p.rgb.empty());
    }
    if (t.contains("nir_range")) EXPECT_EQ(range(p.nir).second, t["nir_range"][1].get<double>());
    const Json& f = t["first_point"];
    EXPECT_EQ(p.raw_xyz[0], f["X"].get<int32_t>());
    EXPECT_EQ(p.raw_xyz[2], f["Z"].get<int32_t>());
    EXPECT_NEAR(p.xyz[1], f["y"].get<double>(), 1e-9);
    EXPECT_EQ(p.intensity[0], f["intensity"].get<int>());
    EXPECT_EQ(p.classification[0], f["classification"].get<int>());
    EXPECT_EQ(p.scan_angle[0], f["scan_angle"].get<int>());
    EXPECT_EQ(p.user_data[0], f["user_data"].get<int>());
    if (f.contains("gps_time")) EXPECT_DOUBLE_EQ(p.gps_time[0], f["gps_time"].get<double>());
    if (f.contains("extra"))
      for (size_t d = 0; d < p.extra.size(); ++d) EXPECT_NEAR(p.extra[d][0], f["extra"][d].get<double>(), 1e-9);

    // The Room every command reads: the minimum corner subtracted in double, classes as labels.
    const Room room = read_cloud(full);
    ASSERT_EQ(room.size(), p.size());
    EXPECT_EQ(histogram(room.label), json_histogram(t["classification_hist"]));
    for (size_t a = 0; a < 3; ++a) {
      EXPECT_NEAR(room.origin[a], t["computed_min"][a].get<double>(), 1e-7);
      float lo = 1e30f;
      for (int64_t i = 0; i < room.size(); ++i) lo = std::min(lo, room.xyz[static_cast<size_t>(3 * i) + a]);
      EXPECT_EQ(lo, 0.0f);
    }
    // Millimetre survey coordinates survive: the first point, given back in the scan's frame.
    EXPECT_NEAR(room.xyz[0] + room.origin[0], f["x"].get<double>(), 2e-3);
    EXPECT_EQ(room.has_rgb(), t.contains("rgb_min"));
    ++checked;
  }
  EXPECT_EQ(checked, 16);
}

TEST_F(LasTest, CompressedLasIsRefusedInOneClearLine) {
  PM_SKIP_WITHOUT_SHARED(dir, "survey_formats/laz");
  for (const char* f : {"1815.laz", "1_4_w_evlr.laz"}) {
    const std::string msg = error_of([&] { read_cloud(dir + "/" + f); });
    EXPECT_THAT(msg, HasSubstr("compressed LAS (LAZ) is not supported"));
    EXPECT_EQ(msg.find('\n'), std::string::npos);
  }
}

TEST_F(LasTest, LazMarkRefusedWhateverTheExtension) {
  LasCloud c;
  c.points.xyz = {0, 0, 0, 1, 1, 1};
  write_las(path("a.las"), c, {2, 1});
  std::string bytes = read_file(path("a.las"));
  bytes[104] = static_cast<char>(bytes[104] | 0x80);  // LASzip's mark on the point format
  EXPECT_THAT(error_of([&] { read_las(put("b.las", bytes)); }), HasSubstr("(LAZ) is not supported"));
}

// Every field of every point format in every version that holds it, written and read back.
TEST_F(LasTest, WriteReadRoundTripOverEveryPointFormatAndVersion) {
  std::mt19937 rng(7);
  const int n = 37;
  for (int minor = 0; minor <= 4; ++minor)
    for (int format = 0; format <= 10; ++format) {
      if (format >= 6 && minor < 4) continue;
      SCOPED_TRACE("LAS 1." + std::to_string(minor) + " format " + std::to_string(format));
      LasCloud c;
      LasPoints& p = c.points;
      const bool ext = format >= 6;
      for (int i = 0; i < n; ++i) {
        p.xyz.push_back(639000.0 + std::uniform_int_distribution<int>(0, 900000)(rng) * 0.001);
        p.xyz.push_back(485000.0 + std::uniform_int_distribution<int>(0, 900000)(rng) * 0.001);
        p.xyz.push_back(80.0 + std::uniform_int_distribution<int>(0, 30000)(rng) * 0.001);
        p.intensity.push_back(static_cast<uint16_t>(rng() & 0xFFFF));
        p.return_number.push_back(static_cast<uint8_t>(1 + rng() % (ext ? 15 : 7)));
        p.number_of_returns.push_back(static_cast<uint8_t>(1 + rng() % (ext ? 15 : 7)));
        p.classification.push_back(static_cast<uint8_t>(rng() % (ext ? 256 : 32)));
        p.class_flags.push_back(static_cast<uint8_t>(rng() % (ext ? 16 : 8)));
        p.scan_direction.push_back(static_cast<uint8_t>(rng() & 1));
        p.edge_of_flight_line.push_back(static_cast<uint8_t>(rng() & 1));
        p.scanner_channel.push_back(static_cast<uint8_t>(ext ? rng() % 4 : 0));
        p.scan_angle.push_back(
            static_cast<int16_t>(ext ? static_cast<int>(rng() % 60001) - 30000 : static_cast<int>(rng() % 181) - 90));
        p.user_data.push_back(static_cast<uint8_t>(rng() & 0xFF));
        p.point_source_id.push_back(static_cast<uint16_t>(rng() & 0xFFFF));
        p.gps_time.push_back(2.0e8 + (rng() % 1000000) * 1e-3);
        for (int k = 0; k < 3; ++k) p.rgb.push_back(static_cast<uint16_t>(rng() & 0xFFFF));
        p.nir.push_back(static_cast<uint16_t>(rng() & 0xFFFF));
        p.wave_descriptor_index.push_back(static_cast<uint8_t>(rng() & 0xFF));
      }
      LasExtraDim height{"height above ground", "5 cm steps", 4, 24, 2, 0.05, 0.0};
      LasExtraDim amplitude{"Amplitude", "", 9, 24, 4, 1.0, 0.0};
      c.header.extra_dims = {height, amplitude};
      p.extra.resize(2);
      for (int i = 0; i < n; ++i) {
        p.extra[0].push_back(0.05 * (static_cast<int>(rng() % 2000) - 1000));
        p.extra[1].push_back(static_cast<float>(rng() % 10000) * 0.25f);
      }
      const std::string f = path("rt.las");
      write_las(f, c, {minor, format});
      LasReadOptions o;
      o.all_fields = true;
      const LasCloud r = read_las(f, o);
      EXPECT_EQ(r.header.version_minor, minor);
      EXPECT_EQ(r.header.point_format, format);
      EXPECT_EQ(r.header.record_length, las_record_size(format) + 6);
      ASSERT_EQ(r.points.size(), n);
      for (size_t i = 0; i < p.xyz.size(); ++i) EXPECT_NEAR(r.points.xyz[i], p.xyz[i], 1e-6);
      EXPECT_EQ(r.points.intensity, p.intensity);
      EXPECT_EQ(r.points.return_number, p.return_number);
      EXPECT_EQ(r.points.number_of_returns, p.number_of_returns);
      EXPECT_EQ(r.points.classification, p.classification);
      EXPECT_EQ(r.points.class_flags, p.class_flags);
      EXPECT_EQ(r.points.scan_direction, p.scan_direction);
      EXPECT_EQ(r.points.edge_of_flight_line, p.edge_of_flight_line);
      EXPECT_EQ(r.points.scan_angle, p.scan_angle);
      EXPECT_EQ(r.points.user_data, p.user_data);
      EXPECT_EQ(r.points.point_source_id, p.point_source_id);
      if (ext) EXPECT_EQ(r.points.scanner_channel, p.scanner_channel);
      EXPECT_EQ(r.points.gps_time.empty(), !las_format_has_gps(format));
      if (las_format_has_gps(format)) EXPECT_EQ(r.points.gps_time, p.gps_time);
      EXPECT_EQ(r.points.rgb.empty(), !las_format_has_rgb(format));
      if (las_format_has_rgb(format)) EXPECT_EQ(r.points.rgb, p.rgb);
      if (format == 8 || format == 10) EXPECT_EQ(r.points.nir, p.nir);
      if (format == 4 || format == 5 || format == 9 || format == 10)
        EXPECT_EQ(r.points.wave_descriptor_index, p.wave_descriptor_index);
      ASSERT_EQ(r.header.extra_dims.size(), 2u);
      EXPECT_EQ(r.header.extra_dims[0].name, "height above ground");
      for (int i = 0; i < n; ++i) {
        EXPECT_NEAR(r.points.extra[0][static_cast<size_t>(i)], p.extra[0][static_cast<size_t>(i)], 1e-9);
        EXPECT_EQ(r.points.extra[1][static_cast<size_t>(i)], p.extra[1][static_cast<size_t>(i)]);
      }
    }
}

// A header that lies about the file gets an Error naming what; no read past the end (ASan).
TEST_F(LasTest, LyingHeadersAreRefusedClearly) {
  LasCloud c;
  for (int i = 0; i < 10; ++i) c.points.xyz.insert(c.points.xyz.end(), {i * 1.0, i * 2.0, i * 3.0});
  write_las(path("ok.las"), c, {4, 6});
  const std::string good = read_file(path("ok.las"));
  ASSERT_EQ(read_las(path("ok.las")).points.size(), 10);
  auto patched = [&](size_t at, std::string v) {
    std::string b = good;
    b.replace(at, v.size(), v);
    return b;
  };
  auto u64 = [](uint64_t v) { return std::string(reinterpret_cast<const char*>(&v), 8); };
  auto u32 = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
  auto u16 = [](uint16_t v) { return std::string(reinterpret_cast<const char*>(&v), 2); };
  EXPECT_THAT(error_of([&] { read_las(put("t.las", good.substr(0, good.size() - 5))); }), HasSubstr("holds only 9"));
  EXPECT_THAT(error_of([&] { read_las(put("c.las", patched(247, u64(uint64_t{1} << 60)))); }),
              HasSubstr("truncated file or wrong point count"));
  EXPECT_THAT(error_of([&] { read_las(put("l.las", patched(107, u32(11)))); }), HasSubstr("legacy point count"));
  EXPECT_THAT(error_of([&] { read_las(put("r.las", patched(105, u16(12)))); }), HasSubstr("at least 30 bytes"));
  EXPECT_THAT(error_of([&] { read_las(put("v.las", patched(100, u32(1)))); }), HasSubstr("VLR 0 of 1"));
  EXPECT_THAT(error_of([&] { read_las(put("o.las", patched(96, u32(1u << 30)))); }), HasSubstr("point data to start"));
  EXPECT_THAT(error_of([&] { read_las(put("f.las", patched(104, std::string(1, '\x0b')))); }), HasSubstr("0..10"));
  EXPECT_THAT(error_of([&] { read_las(put("s.las", patched(0, "LASX"))); }), HasSubstr("starting with \"LASF\""));
  EXPECT_THAT(error_of([&] { read_las(put("h.las", good.substr(0, 100))); }), HasSubstr("at least 227 bytes"));
  EXPECT_THAT(error_of([&] { read_las(put("e.las", patched(243, u32(3)))); }), HasSubstr("EVLR"));
}

// segment's LAS output: the input file with only the classification bits changed.
TEST_F(LasTest, LabelsWrittenIntoACopyChangeOnlyTheClassification) {
  for (int format : {3, 7}) {
    SCOPED_TRACE(format);
    LasCloud c;
    for (int i = 0; i < 9; ++i) {
      c.points.xyz.insert(c.points.xyz.end(), {100.0 + i, 200.0 - i, 3.0 * i});
      c.points.classification.push_back(static_cast<uint8_t>(i % 3));
      c.points.class_flags.push_back(static_cast<uint8_t>(i % 2 ? 5 : 2));
      c.points.rgb.insert(c.points.rgb.end(), {uint16_t(i * 1000), 7, 65535});
    }
    write_las(path("in.las"), c, {format >= 6 ? 4 : 2, format});
    std::vector<int32_t> labels = {4, 3, 2, 1, 0, 12, 13, 30, 31};
    write_las_labels(path("in.las"), path("out.las"), labels);
    const std::string a = read_file(path("in.las")), b = read_file(path("out.las"));
    ASSERT_EQ(a.size(), b.size());
    LasReadOptions o;
    o.all_fields = true;
    const LasCloud r = read_las(path("out.las"), o);
    EXPECT_EQ(std::vector<int32_t>(r.points.classification.begin(), r.points.classification.end()), labels);
    EXPECT_EQ(r.points.class_flags, c.points.class_flags);
    const LasHeader h = r.header;
    for (size_t i = 0; i < a.size(); ++i) {
      const bool class_byte = i >= h.offset_to_point_data && (i - h.offset_to_point_data) % h.record_length ==
                                                                 static_cast<size_t>(format >= 6 ? 16 : 15);
      if (!class_byte) ASSERT_EQ(a[i], b[i]) << "byte " << i;
    }
    labels[0] = format >= 6 ? 256 : 32;
    EXPECT_THAT(error_of([&] { write_las_labels(path("in.las"), path("bad.las"), labels); }),
                HasSubstr("expected a label 0.."));
    EXPECT_THAT(error_of([&] {
                  write_las_labels(path("in.las"), path("bad.las"), {1, 2});
                }),
                HasSubstr("one label per point"));
  }
}

// Georeferenced coordinates through every other format: the sidecar keeps the origin.
TEST_F(LasTest, OriginTravelsThroughTheSidecarOfOtherFormats) {
  Room room;
  room.xyz = {0, 0, 0, 1.5f, 2.25f, 3.125f, 0.001f, 0.002f, 0.003f};
  room.rgb = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  room.label = {2, 5, 6};
  room.origin = {639913.26, 485143.14, 84.7};
  write_cloud(path("a.las"), room);
  const Room las = read_cloud(path("a.las"));
  for (size_t a = 0; a < 3; ++a) EXPECT_NEAR(las.origin[a], room.origin[a], 1e-9);
  for (size_t i = 0; i < room.xyz.size(); ++i) EXPECT_NEAR(las.xyz[i], room.xyz[i], 1e-3);
  EXPECT_EQ(las.label, room.label);
  EXPECT_EQ(las.rgb, room.rgb);
  write_cloud(path("b.ply"), las);
  const Room ply = read_cloud(path("b.ply"));
  EXPECT_EQ(ply.origin, las.origin);
  EXPECT_THAT(error_of([&] { write_cloud(path("c.e57"), las); }), HasSubstr("does not write it"));
  put("d.ply.pointmaml.json", "{\"origin\": [1, 2]}");
  write_ply(path("d.ply"), room);
  EXPECT_THAT(error_of([&] { read_cloud(path("d.ply")); }), HasSubstr("expected {\"origin\": [x, y, z]}"));
}

TEST_F(LasTest, VlrsAndEvlrsKeptOnRewrite) {
  LasCloud c;
  c.points.xyz = {1, 2, 3, 4, 5, 6};
  LasVlr wkt{"LASF_Projection", 2112, 5, "OGC WKT", false, {'P', 'R', 'O', 'J', '['}};
  LasVlr empty{"funny", 12345, 0, "just a funny VLR", false, {}};
  LasVlr ev{"pylastest", 42, 3, "just a test evlr", true, {1, 2, 3}};
  c.header.vlrs = {wkt, empty};
  c.header.evlrs = {ev};
  write_las(path("v.las"), c, {4, 6});
  LasReadOptions o;
  o.keep_vlr_data = true;
  const LasCloud r = read_las(path("v.las"), o);
  ASSERT_EQ(r.header.vlrs.size(), 2u);
  EXPECT_EQ(r.header.vlrs[0].data, wkt.data);
  EXPECT_EQ(r.header.vlrs[1].description, "just a funny VLR");
  ASSERT_EQ(r.header.evlrs.size(), 1u);
  EXPECT_EQ(r.header.evlrs[0].user_id, "pylastest");
  EXPECT_EQ(r.header.evlrs[0].data, ev.data);
  EXPECT_EQ(r.points.size(), 2);
  // Before 1.4 there is nowhere to put an EVLR: the VLRs stay, the EVLR goes.
  write_las(path("v12.las"), c, {2, 1});
  EXPECT_TRUE(read_las(path("v12.las"), o).header.evlrs.empty());
  EXPECT_EQ(read_las(path("v12.las"), o).header.vlrs.size(), 2u);
}

TEST(LasNames, AsprsClasses) {
  EXPECT_EQ(asprs_class_name(2), "ground");
  EXPECT_EQ(asprs_class_name(6), "building");
  EXPECT_EQ(asprs_class_name(77), "class 77");
}

}  // namespace
