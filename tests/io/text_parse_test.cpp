#include "pointmaml/io/text_parse.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "io/io_fixture.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"

namespace fs = std::filesystem;
using namespace pointmaml;

namespace {

TextParseOptions quiet(int columns = 6) {
  TextParseOptions o;
  o.columns = columns;
  o.log_warnings = false;
  return o;
}

NumericTable parse(const std::string& text, const TextParseOptions& o, TextParseReport* r = nullptr) {
  return parse_numeric_text(text.data(), text.size(), "t.txt", o, r);
}

std::string error_of(const std::string& text, const TextParseOptions& o) {
  try {
    parse(text, o);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

// `rows` random S3DIS-like lines in mixed formats, and the values strtof gives for them.
std::string random_text(uint64_t seed, int rows, std::vector<float>* ref) {
  Rng rng(seed);
  std::string text;
  char buf[64];
  for (int l = 0; l < rows; ++l) {
    for (int c = 0; c < 6; ++c) {
      const double v = rng.uniform(-50, 50);
      switch (rng.uniform_int(6)) {
        case 0:
          std::snprintf(buf, sizeof buf, "%d", static_cast<int>(rng.uniform_int(256)));
          break;
        case 1:
          std::snprintf(buf, sizeof buf, "%.3f", v);
          break;
        case 2:
          std::snprintf(buf, sizeof buf, "%.6f", v);
          break;
        case 3:
          std::snprintf(buf, sizeof buf, "%.2f", v * 3e5);
          break;  // 9 digits: two-part path
        case 4:
          std::snprintf(buf, sizeof buf, "%.9f", v * 1e-4);
          break;  // long fraction
        default:
          std::snprintf(buf, sizeof buf, "%g", v * 1e4);
          break;  // exponents: careful path
      }
      ref->push_back(std::strtof(buf, nullptr));
      text += buf;
      text += rng.uniform_int(5) == 0 ? "  " : rng.uniform_int(7) == 0 ? "\t" : " ";
    }
    text += rng.uniform_int(3) == 0 ? "\r\n" : "\n";
  }
  return text;
}

}  // namespace

TEST(TextParse, MatchesStrtofOnRandomFormatsAnyThreadCount) {
  std::vector<float> ref;
  const std::string text = random_text(11, 60000, &ref);  // ~2.5 MB: several chunks
  for (int threads : {1, 3}) {
    TextParseOptions o = quiet();
    o.threads = threads;
    TextParseReport r;
    const NumericTable t = parse(text, o, &r);
    ASSERT_EQ(t.rows, 60000);
    ASSERT_EQ(t.columns, 6);
    EXPECT_EQ(r.lines, 60000);
    EXPECT_EQ(r.skipped, 0);
    int64_t mismatches = 0;
    for (size_t i = 0; i < ref.size(); ++i) mismatches += t.values[i] != ref[i];
    EXPECT_EQ(mismatches, 0) << "threads " << threads;
  }
}

// The parse at a vector level (0: SSE2, 1: AVX2, 2: AVX-512), the limit restored after.
NumericTable parse_at(int level, const std::string& text, const TextParseOptions& o, TextParseReport* r = nullptr) {
  const int before = detail::limit_text_parse_simd(level);
  NumericTable t = parse(text, o, r);
  detail::limit_text_parse_simd(before);
  return t;
}

// S3DIS-shaped lines (the AVX2 and AVX-512 paths' form) among the forms and defects they must leave
// to the portable path: every path must give the same rows, bit for bit, and the same report.
TEST(TextParse, VectorPathsAgreeWithThePortablePathBitForBit) {
  const int levels = detail::text_parse_simd();
  if (levels == 0) GTEST_SKIP() << "this CPU has no AVX2: only the portable path runs";
  Rng rng(5);
  std::string text;
  const std::vector<std::string> odd = {"-",   ".",      "-.",  "1.2.3",    "--1",      "1-2",
                                        "+5",  "-.5",    "5.",  "1234567",  "12345678", "1e3",
                                        "256", "-0.000", "0x1", "-123.456", "0.0000001"};
  char buf[64];
  for (int l = 0; l < 40000; ++l) {
    const int kind = static_cast<int>(rng.uniform_int(40));
    std::string line;
    for (int c = 0; c < 6; ++c) {
      if (c < 3)
        std::snprintf(buf, sizeof buf, "%.*f", static_cast<int>(rng.uniform_int(4)), rng.uniform(-120, 120));
      else
        std::snprintf(buf, sizeof buf, "%d", static_cast<int>(rng.uniform_int(256)));
      std::string field = buf;
      if (kind == 0 && c == static_cast<int>(rng.uniform_int(6))) field = odd[rng.uniform_int(odd.size())];
      line += (c ? (kind == 1 ? "  " : " ") : "") + field;
    }
    if (kind == 2) line += "\r";
    if (kind == 3) line = line.substr(0, line.rfind(' '));  // 5 numbers
    if (kind == 4) line += " 7";                            // 7 numbers
    if (kind == 5) line = "";
    text += line + "\n";
    if (l == 20000) text += std::string(5000, '\n') + std::string(5000, ' ') + "\n";  // segments of blank lines
  }
  TextParseOptions o = quiet();
  o.ranges = {{3, 0, 255}, {4, 0, 255}, {5, 0, 255}};
  TextParseReport portable;
  const NumericTable b = parse_at(0, text, o, &portable);
  EXPECT_GT(portable.skipped, 100);
  for (int level = 1; level <= levels; ++level) {
    TextParseReport fast;
    const NumericTable a = parse_at(level, text, o, &fast);
    ASSERT_EQ(a.rows, b.rows) << "level " << level;
    for (size_t i = 0; i < static_cast<size_t>(a.rows * 6); ++i)
      if (std::memcmp(&a.values[i], &b.values[i], sizeof(float)) != 0) {
        ADD_FAILURE() << "level " << level << ", row " << i / 6 << " column " << i % 6 << ": " << a.values[i] << " vs "
                      << b.values[i];
        break;
      }
    EXPECT_EQ(fast.lines, portable.lines);
    EXPECT_EQ(fast.skipped, portable.skipped);
    EXPECT_EQ(fast.warnings, portable.warnings);
  }
  // Clean lines only: the values strtof gives, to the bit.
  std::string s3dis;
  std::vector<float> want;
  for (int l = 0; l < 20000; ++l) {
    for (int c = 0; c < 6; ++c) {
      if (c < 3)
        std::snprintf(buf, sizeof buf, "%.3f", rng.uniform(-99.9, 99.9));
      else
        std::snprintf(buf, sizeof buf, "%d", static_cast<int>(rng.uniform_int(256)));
      want.push_back(std::strtof(buf, nullptr));
      s3dis += (c ? " " : "") + std::string(buf);
    }
    s3dis += "\n";
  }
  for (int level = 0; level <= levels; ++level) {
    const NumericTable t = parse_at(level, s3dis, o);
    ASSERT_EQ(t.rows, 20000);
    EXPECT_EQ(0, std::memcmp(t.values.data(), want.data(), want.size() * sizeof(float))) << "level " << level;
    // Negative zeros keep their sign, as strtof reads them.
    const NumericTable z = parse_at(level, "-0 -0.000 -.0 1 2 3\n" + std::string(80, ' ') + "\n", o);  // 80: windowed
    ASSERT_EQ(z.rows, 1);
    for (int c = 0; c < 3; ++c) EXPECT_TRUE(std::signbit(z.at(0, c))) << "column " << c << " level " << level;
  }
}

TEST(TextParse, LineEndingsSpacesSignsAndNoFinalNewline) {
  const std::string text =
      "\n  1.5 -2.25\t+3 0 255 7  \r\n\r\n.5 5. -0.125 1 2 3\n"
      "1e2 -2.5E-1 3 4 5 6\n000123.000 0 0 0 0 0";
  TextParseReport r;
  const NumericTable t = parse(text, quiet(), &r);
  ASSERT_EQ(t.rows, 4);
  const std::vector<float> want = {1.5f, -2.25f, 3, 0, 255, 7, 0.5f, 5, -0.125f, 1, 2, 3,
                                   100,  -0.25f, 3, 4, 5,   6, 123,  0, 0,       0, 0, 0};
  for (size_t i = 0; i < want.size(); ++i) EXPECT_EQ(t.values[i], want[i]) << i;
  EXPECT_EQ(r.lines, 4);
  EXPECT_TRUE(r.warnings.empty());
}

TEST(TextParse, NulJoiningTwoNumbersIsReadAsSeparator) {
  std::string text = "1.5 2.5 3.5 10 20 30\n1.5 2.5 3.5 185";
  text += '\0';
  text += "187 200\n4 5 6 7 8 9\n";
  TextParseReport r;
  const NumericTable t = parse(text, quiet(), &r);
  ASSERT_EQ(t.rows, 3);
  EXPECT_EQ(t.at(1, 3), 185);
  EXPECT_EQ(t.at(1, 4), 187);
  EXPECT_EQ(t.at(1, 5), 200);
  EXPECT_EQ(r.repaired, 1);
  EXPECT_EQ(r.skipped, 0);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("t.txt:2: repaired"), std::string::npos) << r.warnings[0];
  EXPECT_NE(r.warnings[0].find("\\x00"), std::string::npos) << r.warnings[0];
  EXPECT_NE(r.warnings[0].find("separator"), std::string::npos) << r.warnings[0];
}

TEST(TextParse, ControlCharacterInsideANumberIsDropped) {
  const std::string text =
      "1.5 2.\x01"
      "25 3.5 10 20 30\n1 1 1 1 1 1\n";
  TextParseReport r;
  const NumericTable t = parse(text, quiet(), &r);
  ASSERT_EQ(t.rows, 2);
  EXPECT_EQ(t.at(0, 1), 2.25f);
  EXPECT_EQ(r.repaired, 1);
  EXPECT_NE(r.warnings[0].find("t.txt:1: repaired: removed the control character \\x01"), std::string::npos)
      << r.warnings[0];
}

TEST(TextParse, UnrepairableAndBadLinesAreSkippedWithPathLine) {
  std::string good;
  for (int i = 0; i < 20; ++i) good += "1 2 3 4 5 6\n";
  const std::string nan_line = "1 nan 3 4 5 6\n", inf_line = "1 2 -inf 4 5 6\n", word = "1 2 x3 4 5 6\n",
                    short_line = "1 2 3 4 5\n", ctl = "1 2 \x02\x03q 4 5 6\n", hex = "0x10 2 3 4 5 6\n",
                    huge = "1e39 2 3 4 5 6\n";
  std::string garbage = "\xff\xfe\x80\x81 \x01\x02\x03\n";
  const std::string long_line = std::string(1 << 20, '7') + " 1 2 3 4 5\n";
  const std::string text =
      good + nan_line + inf_line + word + short_line + ctl + hex + huge + garbage + long_line + good;
  TextParseReport r;
  const NumericTable t = parse(text, quiet(), &r);
  EXPECT_EQ(t.rows, 40);
  EXPECT_EQ(r.skipped, 9);
  EXPECT_EQ(r.lines, 49);
  ASSERT_EQ(r.warnings.size(), 10u);  // 9 lines, then the summary
  const std::vector<std::pair<int, std::string>> want = {{21, "expected a finite number, got 'nan'"},
                                                         {22, "expected a finite number, got '-inf'"},
                                                         {23, "expected a number, got 'x3'"},
                                                         {24, "expected 6 numbers, got 5"},
                                                         {25, "cannot be repaired"},
                                                         {26, "expected a number, got '0x10'"},
                                                         {27, "within float range"},
                                                         {28, "expected a number"},
                                                         {29, "expected a number within float range"}};
  for (size_t i = 0; i < want.size(); ++i) {
    const std::string& w = r.warnings[i];
    EXPECT_EQ(w.rfind("t.txt:" + std::to_string(want[i].first) + ": skipped", 0), 0u) << w;
    EXPECT_NE(w.find(want[i].second), std::string::npos) << w;
    EXPECT_LT(w.size(), 400u) << "a 1 MB line must not be copied into its warning";
  }
  EXPECT_EQ(r.warnings.back(), "t.txt: 0 repaired, 9 skipped of 49 lines");
}

TEST(TextParse, WarningsAreCappedThenCounted) {
  std::string text;
  for (int i = 0; i < 100; ++i) text += i % 4 == 0 ? "1 2 3\n" : "1 2 3 4 5 6\n";
  TextParseReport r;
  TextParseOptions o = quiet();
  o.max_warnings = 20;
  const NumericTable t = parse(text, o, &r);
  EXPECT_EQ(t.rows, 75);
  EXPECT_EQ(r.skipped, 25);
  ASSERT_EQ(r.warnings.size(), 22u);
  EXPECT_EQ(r.warnings[20], "t.txt: 5 more defective lines not shown");
  EXPECT_EQ(r.warnings[19].rfind("t.txt:77: skipped", 0), 0u) << r.warnings[19];
}

TEST(TextParse, LineNumbersStayRightAcrossParallelChunks) {
  std::string text;
  for (int i = 1; i <= 200000; ++i) text += i % 50000 == 0 ? "bad line\n" : "12.345 -6.789 0.001 1 2 3\n";
  TextParseOptions o = quiet();
  o.threads = 4;
  TextParseReport r;
  const NumericTable t = parse(text, o, &r);
  EXPECT_EQ(t.rows, 199996);
  ASSERT_EQ(r.warnings.size(), 5u);
  for (int k = 0; k < 4; ++k)
    EXPECT_EQ(r.warnings[static_cast<size_t>(k)].rfind("t.txt:" + std::to_string((k + 1) * 50000) + ":", 0), 0u)
        << r.warnings[static_cast<size_t>(k)];
  EXPECT_EQ(t.at(199995, 1), -6.789f);
}

TEST(TextParse, FilesWithoutEnoughValidLinesAreErrors) {
  EXPECT_NE(error_of("", quiet()).find("t.txt: expected lines of 6 numbers, got an empty file"), std::string::npos);
  EXPECT_NE(error_of("\n \n\r\n", quiet()).find("got no non-blank line"), std::string::npos);
  EXPECT_NE(error_of("a b c\nd e f\n", quiet()).find("got no valid line among 2 (line 1: skipped: "),
            std::string::npos);
  EXPECT_NE(error_of("\x7f"
                     "ELF\x02\x01\x01\n\x00\x00\x10\n",
                     quiet())
                .find("no valid line"),
            std::string::npos);
  const std::string mostly_bad = "1 2 3 4 5 6\n1 2\n1 2\n1 2\n";
  EXPECT_NE(error_of(mostly_bad, quiet()).find("got 3 bad of 4 lines"), std::string::npos);
  TextParseOptions lenient = quiet();
  lenient.max_bad_fraction = 0.8;
  EXPECT_EQ(parse(mostly_bad, lenient).rows, 1);
}

TEST(TextParse, RangesRejectRowsAndInferredColumns) {
  TextParseOptions o = quiet();
  o.ranges = {{3, 0, 255}};
  TextParseReport r;
  const NumericTable t = parse("1 2 3 255 0 0\n1 2 3 256 0 0\n1 2 3 -1 0 0\n1 2 3 4 5 6\n", o, &r);
  EXPECT_EQ(t.rows, 2);
  EXPECT_NE(r.warnings[0].find("t.txt:2: skipped: field 4: expected a value in 0..255, got 256"), std::string::npos)
      << r.warnings[0];
  EXPECT_EQ(error_of("\n\nx y z\nfoo\n", quiet(0)), "t.txt: expected lines of numbers, got none (line 3: 'x y z')");
  EXPECT_NE(error_of("\n \n", quiet(0)).find("got no non-blank line"), std::string::npos);
  const NumericTable four = parse("# x y z i\n1 2 3 4\n5 6 7 8\n", quiet(0));
  EXPECT_EQ(four.columns, 4);
  EXPECT_EQ(four.rows, 2);
  EXPECT_EQ(four.at(1, 3), 8);
}

TEST(TextParse, RealS3disFixtureWithExtraColumns) {
  PM_SKIP_WITHOUT_SHARED(shared_, "mmdet3d_fixtures/s3dis_Area_1_office_2_xyzrgb_sem_ins.txt");
  const std::string path =
      std::string(PM_SHARED_DIR) + "/data/mmdet3d_fixtures/s3dis_Area_1_office_2_xyzrgb_sem_ins.txt";
  TextParseOptions strict = quiet();
  EXPECT_THROW(parse_numeric_file(path, strict), Error);  // 8 columns where 6 are expected
  TextParseOptions o = quiet();
  o.allow_extra_columns = true;
  TextParseReport r;
  const NumericTable t = parse_numeric_file(path, o, &r);
  ASSERT_EQ(t.rows, 100);
  EXPECT_EQ(t.columns, 6);
  EXPECT_EQ(r.skipped, 0);
  // First line: 0.151000 0.535000 2.473000 193 189 178 2 1
  EXPECT_FLOAT_EQ(t.at(0, 0), 0.151f);
  EXPECT_FLOAT_EQ(t.at(0, 2), 2.473f);
  EXPECT_EQ(t.at(0, 3), 193);
  EXPECT_EQ(t.at(0, 5), 178);
  const NumericTable all = parse_numeric_file(path, quiet(0));
  EXPECT_EQ(all.columns, 8);
  EXPECT_EQ(all.at(1, 7), 3);  // second line's instance id
}

TEST(TextParse, FileErrorsNameThePath) {
  const fs::path dir = fs::temp_directory_path() / ("pm_text_parse_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string missing = (dir / "missing.txt").string();
  try {
    parse_numeric_file(missing, quiet());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(missing + ": could not open"), std::string::npos) << e.what();
  }
  try {
    parse_numeric_file(dir.string(), quiet());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("got a directory"), std::string::npos) << e.what();
  }
  const std::string no_newline = (dir / "a.txt").string();
  std::ofstream(no_newline) << "1 2 3 4 5 6\n7 8 9 10 11 12";
  const NumericTable t = parse_numeric_file(no_newline, quiet());
  ASSERT_EQ(t.rows, 2);
  EXPECT_EQ(t.at(1, 5), 12);
  fs::remove_all(dir);
}
