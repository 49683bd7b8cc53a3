#include "pointmaml/viz/html.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"

namespace fs = std::filesystem;
using namespace pointmaml;

namespace {

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag) {
    path = fs::temp_directory_path() / ("pm_viz_" + tag + "_" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

// The payload of the first data URI in html, decoded.
std::string first_data_uri(const std::string& html, std::string* mime) {
  const size_t a = html.find("src=\"data:");
  if (a == std::string::npos) return "";
  const size_t semi = html.find(";base64,", a);
  const size_t end = html.find('"', semi);
  *mime = html.substr(a + 10, semi - a - 10);
  return base64_decode(html.substr(semi + 8, end - semi - 8));
}

constexpr Rgb8 kMarker{13, 200, 77};  // a colour nothing else on the page has

}  // namespace

TEST(VizHtml, EscapesTextEverywhere) {
  HtmlReport r("Report <b>&</b>");
  r.add_heading("<script>alert(1)</script>");
  r.add_paragraph("a < b && c > \"d\"\n\nsecond 'para'");
  r.add_table({"<h>", "v"}, {{"x&y", "1.5"}, {"<z>"}});
  r.add_preformatted("{\n  \"k\": \"<v>\"\n}");
  const std::string html = r.str();
  EXPECT_EQ(html.find("<script>"), std::string::npos);
  EXPECT_EQ(html.find("<b>"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;alert(1)&lt;/script&gt;"), std::string::npos);
  EXPECT_NE(html.find("<title>Report &lt;b&gt;&amp;&lt;/b&gt;</title>"), std::string::npos);
  EXPECT_NE(html.find("<p>a &lt; b &amp;&amp; c &gt; &quot;d&quot;</p>"), std::string::npos);
  EXPECT_NE(html.find("<p>second &#39;para&#39;</p>"), std::string::npos);
  EXPECT_NE(html.find("<th>&lt;h&gt;</th>"), std::string::npos);
  EXPECT_NE(html.find("<td class=\"num\">1.5</td>"), std::string::npos);
  EXPECT_NE(html.find("<pre>{\n  &quot;k&quot;: &quot;&lt;v&gt;&quot;\n}</pre>"), std::string::npos);
  // Invalid UTF-8 cannot break the document.
  HtmlReport bad("t");
  bad.add_paragraph(std::string("ok \xFF\xFE end"));
  EXPECT_NE(bad.str().find("ok \xEF\xBF\xBD\xEF\xBF\xBD end"), std::string::npos);
  EXPECT_THROW(r.add_table({"a"}, {{"1", "2"}}), Error);
}

TEST(VizHtml, EmbedsImagesAsDataUris) {
  TempDir dir("html_img");
  Image img(5, 4, kMarker);
  const std::string png = encode_png(img);
  save_png(dir / "a.png", img);
  HtmlReport r("images");
  r.add_image(dir / "a.png", "a <caption>");
  const std::string html = r.str();
  std::string mime;
  EXPECT_EQ(first_data_uri(html, &mime), png);
  EXPECT_EQ(mime, "image/png");
  EXPECT_NE(html.find("<figcaption>a &lt;caption&gt;</figcaption>"), std::string::npos);
  // SVG text is embedded too; non-images are refused.
  HtmlReport s("svg");
  s.add_image_bytes("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"1\" height=\"1\"></svg>");
  EXPECT_EQ(first_data_uri(s.str(), &mime).rfind("<svg", 0), 0u);
  EXPECT_EQ(mime, "image/svg+xml");
  write_file_atomic(dir / "x.png", std::string("plain text"));
  EXPECT_THROW(r.add_image(dir / "x.png"), Error);
  EXPECT_THROW(r.add_image(dir / "missing.png"), Error);
  // The report is written atomically and reads back identical.
  r.save(dir / "r.html");
  EXPECT_EQ(read_file(dir / "r.html"), html);
}

TEST(VizHtml, Base64RoundTripsAndRejectsGarbage) {
  for (const std::string s : {std::string(), std::string("f"), std::string("fo"), std::string("foo"),
                              std::string("foob"), std::string("\0\xff\x10", 3)}) {
    EXPECT_EQ(base64_decode(base64_encode(s)), s);
  }
  EXPECT_EQ(base64_encode("foobar"), "Zm9vYmFy");
  EXPECT_EQ(base64_encode("fo"), "Zm8=");
  EXPECT_THROW(base64_decode("abc"), Error);
  EXPECT_THROW(base64_decode("ab!d"), Error);
}

TEST(VizHtml, CsvTablesWithQuotesAndErrorsWithLines) {
  TempDir dir("html_csv");
  write_file_atomic(dir / "t.csv", std::string("method,mIoU,note\r\nMAML,45.1,\"a, \"\"quoted\"\" note\"\n"
                                               "ProtoNet,40.2,\"two\nlines\"\n\nlast,1\n"));
  const auto rows = parse_csv(read_file(dir / "t.csv"), "t.csv");
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[1][2], "a, \"quoted\" note");
  EXPECT_EQ(rows[2][2], "two\nlines");
  EXPECT_EQ(rows[3], (std::vector<std::string>{"last", "1"}));
  HtmlReport r("csv");
  r.add_table_csv(dir / "t.csv", "results");
  EXPECT_NE(r.str().find("<td>a, &quot;quoted&quot; note</td>"), std::string::npos);
  EXPECT_NE(r.str().find("<caption>results</caption>"), std::string::npos);

  write_file_atomic(dir / "open.csv", std::string("a,b\n1,\"never closed\n"));
  try {
    r.add_table_csv(dir / "open.csv");
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("open.csv:2"), std::string::npos) << e.what();
  }
  write_file_atomic(dir / "wide.csv", std::string("a,b\n1,2\n\"x\ny\",2\n1,2,3\n"));
  try {
    r.add_table_csv(dir / "wide.csv");
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("wide.csv:5"), std::string::npos) << e.what();
  }
}

// A real browser opens the report: the page renders and its embedded image is loaded.
TEST(VizHtml, ChromiumShowsTheEmbeddedImage) {
  if (!fs::exists("/usr/bin/chromium")) GTEST_SKIP() << "/usr/bin/chromium not installed";
  TempDir dir("html_chromium");
  HtmlReport r("Browser check");
  r.add_paragraph("The green block below is an embedded PNG.");
  r.add_table({"method", "mIoU"}, {{"MAML", "45.1"}, {"ProtoNet", "40.2"}});
  Image img(300, 160, kMarker);
  r.add_image_bytes(encode_png(img), "marker");
  r.save(dir / "report.html");
  const std::string shot = dir / "shot.png";
  const std::string cmd =
      "timeout 60 /usr/bin/chromium --headless --no-sandbox --disable-gpu --disable-quic "
      "--no-first-run --disable-background-networking --disable-component-update --disable-sync "
      "--user-data-dir=" +
      (dir / "profile") + " --screenshot=" + shot + " --window-size=1000,800 file://" + (dir / "report.html") + " > " +
      (dir / "log.txt") + " 2>&1";
  const int rc = std::system(cmd.c_str());
  ASSERT_EQ(rc, 0) << "chromium failed: " << (fs::exists(dir / "log.txt") ? read_file(dir / "log.txt") : "");
  ASSERT_TRUE(fs::exists(shot)) << read_file(dir / "log.txt");
  const Image s = load_png(shot);
  EXPECT_EQ(s.width, 1000);
  // Not blank: text and table borders differ from the white page.
  const int64_t total = static_cast<int64_t>(s.width) * s.height;
  EXPECT_LT(count_color(s, kBackgroundColor), total - 2000);
  // The embedded image's colour (allowing for colour management rounding).
  int64_t marker = 0;
  for (int y = 0; y < s.height; ++y) {
    for (int x = 0; x < s.width; ++x) {
      const Rgb8 c = s.at(x, y);
      marker += std::abs(c.r - kMarker.r) <= 3 && std::abs(c.g - kMarker.g) <= 3 && std::abs(c.b - kMarker.b) <= 3;
    }
  }
  EXPECT_GT(marker, 300 * 160 / 2);
}
