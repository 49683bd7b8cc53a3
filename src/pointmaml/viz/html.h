#pragma once
// A self-contained HTML report: headings, paragraphs, tables, preformatted text and images
// embedded as base64 data URIs, in one file that opens anywhere (no network, no side files).
#include <string>
#include <vector>

#include "pointmaml/core/base64.h"  // the images' data URIs; callers of the report find it here
#include "pointmaml/core/config.h"
#include "pointmaml/viz/image.h"

namespace pointmaml {

class HtmlReport {
 public:
  explicit HtmlReport(std::string title);

  /// level 1..4 (1 is the page title's size).
  void add_heading(const std::string& text, int level = 2);
  /// Text is escaped; blank lines separate paragraphs.
  void add_paragraph(const std::string& text);
  /// Cells are escaped; numeric cells are right-aligned. Rows shorter than the header are padded,
  /// longer ones are an Error.
  void add_table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                 const std::string& caption = "");
  /// The first row of the CSV file (RFC 4180 quoting) is the header. Error with path:line for an
  /// unterminated quote or a row with more fields than the header.
  void add_table_csv(const std::string& csv_path, const std::string& caption = "");
  /// Embeds a PNG (or JPEG/SVG/GIF, told by its bytes) file; Error when it cannot be read or is
  /// not an image.
  void add_image(const std::string& image_path, const std::string& caption = "");
  void add_image(const Image& image, const std::string& caption = "");
  void add_image_bytes(const std::string& bytes, const std::string& caption = "");
  /// E.g. the config JSON; escaped, whitespace kept.
  void add_preformatted(const std::string& text);
  /// An interactive widget of viz/web_bundle.h (a viewer, a label page) showing `payload` (its
  /// "kind" says which); the bundle is inlined once per page, whatever the number of widgets.
  void add_widget(const Json& payload, const std::string& caption = "");

  std::string str() const;
  /// Writes atomically (temp file + rename).
  void save(const std::string& path) const;

 private:
  std::string title_;
  std::string body_;
  int widgets_ = 0;
};

/// JSON text safe inside a <script> element: every '<' written as \u003c (same JSON value).
std::string json_for_script(const Json& value);
/// "image/png", "image/jpeg", "image/gif", "image/svg+xml" from the first bytes; "" if none.
std::string sniff_image_mime(const std::string& bytes);
/// RFC 4180 rows (quoted fields, "" escapes, CRLF or LF; blank lines skipped); `where` names the
/// source in errors; row_lines (if given) receives the line each row starts on.
std::vector<std::vector<std::string>> parse_csv(const std::string& text, const std::string& where,
                                                std::vector<int>* row_lines = nullptr);

}  // namespace pointmaml
