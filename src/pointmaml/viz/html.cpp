#include "pointmaml/viz/html.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/viz/canvas.h"
#include "pointmaml/viz/web_bundle.h"

namespace pointmaml {
namespace {

constexpr char kCss[] =
    R"(body{font-family:-apple-system,"Segoe UI",Roboto,"Helvetica Neue",Arial,sans-serif;
max-width:1100px;margin:2em auto;padding:0 1.2em;color:#222;line-height:1.5;background:#fff}
h1{font-size:1.8em;border-bottom:2px solid #ddd;padding-bottom:.3em}
h2{font-size:1.4em;margin-top:1.6em}
h3{font-size:1.15em}h4{font-size:1em}
table{border-collapse:collapse;margin:1em 0;font-size:.92em}
th,td{border:1px solid #d6d6d6;padding:.35em .7em;text-align:left}
th{background:#f3f3f3}tr:nth-child(even) td{background:#fafafa}
td.num{text-align:right;font-variant-numeric:tabular-nums}
caption{caption-side:bottom;color:#666;font-size:.9em;padding-top:.4em;text-align:left}
figure{margin:1.2em 0}figure img{max-width:100%;height:auto;border:1px solid #e2e2e2}
figcaption{color:#555;font-size:.92em;margin-top:.3em}
pre{background:#f6f8fa;border:1px solid #e1e4e8;padding:.8em;overflow:auto;font-size:.85em;
line-height:1.4}
)";

bool looks_numeric(const std::string& s) {
  if (s.empty()) return false;
  // Numbers with an optional ± part or a percent sign ("45.1 ± 2.3", "87.8%") still align right.
  size_t digits = 0;
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isdigit(u)) {
      ++digits;
    } else if (!(c == '.' || c == '-' || c == '+' || c == 'e' || c == 'E' || c == '%' || c == ' ' || u >= 0x80)) {
      return false;
    }
  }
  return digits > 0;
}

}  // namespace

std::string json_for_script(const Json& value) {
  const std::string text = value.dump();
  std::string out;
  out.reserve(text.size());
  // Outside strings JSON has no '<', so this changes only string contents, and those not in value.
  for (const char c : text) {
    if (c == '<')
      out += "\\u003c";
    else
      out += c;
  }
  return out;
}

std::string sniff_image_mime(const std::string& b) {
  if (b.size() >= 8 && b.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0) return "image/png";
  if (b.size() >= 3 && b.compare(0, 3, "\xFF\xD8\xFF") == 0) return "image/jpeg";
  if (b.size() >= 6 && (b.compare(0, 6, "GIF87a") == 0 || b.compare(0, 6, "GIF89a") == 0)) return "image/gif";
  const size_t start = b.find_first_not_of(" \t\r\n");
  if (start != std::string::npos && (b.compare(start, 4, "<svg") == 0 || b.compare(start, 5, "<?xml") == 0) &&
      b.find("<svg", start) != std::string::npos) {
    return "image/svg+xml";
  }
  return "";
}

std::vector<std::vector<std::string>> parse_csv(const std::string& text, const std::string& where,
                                                std::vector<int>* row_lines) {
  std::vector<std::vector<std::string>> rows;
  int row_line = 1;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false, field_started = false;
  int line = 1, quote_line = 0;
  auto end_field = [&] {
    row.push_back(field);
    field.clear();
    field_started = false;
  };
  auto end_row = [&] {
    end_field();
    // A blank line is no row (trailing newline, spacing between sections).
    if (!(row.size() == 1 && row[0].empty())) {
      rows.push_back(row);
      if (row_lines) row_lines->push_back(row_line);
    }
    row.clear();
  };
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') {
          field += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        if (c == '\n') ++line;
        field += c;
      }
      continue;
    }
    if (c == '"' && !field_started && field.empty()) {
      quoted = true;
      field_started = true;
      quote_line = line;
    } else if (c == ',') {
      end_field();
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      end_row();
      ++line;
      row_line = line;
    } else {
      field += c;
      field_started = true;
    }
  }
  PM_CHECK(!quoted, where, ":", quote_line,
           ": expected a closing quote for the field opened here, got the end of the file");
  if (!field.empty() || !row.empty() || field_started) end_row();
  return rows;
}

HtmlReport::HtmlReport(std::string title) : title_(std::move(title)) {}

void HtmlReport::add_heading(const std::string& text, int level) {
  level = std::clamp(level, 1, 4);
  body_ += "<h" + std::to_string(level) + ">" + xml_escape(text) + "</h" + std::to_string(level) + ">\n";
}

void HtmlReport::add_paragraph(const std::string& text) {
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find("\n\n", start);
    if (end == std::string::npos) end = text.size();
    const std::string part = text.substr(start, end - start);
    if (part.find_first_not_of(" \t\r\n") != std::string::npos) body_ += "<p>" + xml_escape(part) + "</p>\n";
    start = end + 2;
  }
}

void HtmlReport::add_table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                           const std::string& caption) {
  const size_t cols = header.size();
  for (size_t r = 0; r < rows.size(); ++r) {
    PM_CHECK(cols == 0 || rows[r].size() <= cols, "add_table: row ", r + 1, " has ", rows[r].size(),
             " cells; expected at most ", cols, " (the header's)");
  }
  std::string t = "<table>\n";
  if (!caption.empty()) t += "<caption>" + xml_escape(caption) + "</caption>\n";
  if (cols > 0) {
    t += "<thead><tr>";
    for (const auto& h : header) t += "<th>" + xml_escape(h) + "</th>";
    t += "</tr></thead>\n";
  }
  t += "<tbody>\n";
  for (const auto& row : rows) {
    t += "<tr>";
    const size_t n = std::max(cols, row.size());
    for (size_t c = 0; c < n; ++c) {
      const std::string cell = c < row.size() ? row[c] : "";
      t += looks_numeric(cell) ? "<td class=\"num\">" : "<td>";
      t += xml_escape(cell) + "</td>";
    }
    t += "</tr>\n";
  }
  t += "</tbody></table>\n";
  body_ += t;
}

void HtmlReport::add_table_csv(const std::string& csv_path, const std::string& caption) {
  std::vector<int> lines;
  auto rows = parse_csv(read_file(csv_path), csv_path, &lines);
  PM_CHECK(!rows.empty(), csv_path, ": expected a CSV table with a header row, got an empty file");
  const std::vector<std::string> header = rows.front();
  rows.erase(rows.begin());
  for (size_t r = 0; r < rows.size(); ++r) {
    PM_CHECK(rows[r].size() <= header.size(), csv_path, ":", lines[r + 1], ": expected at most ", header.size(),
             " fields (as the header), got ", rows[r].size());
  }
  add_table(header, rows, caption);
}

void HtmlReport::add_image(const std::string& image_path, const std::string& caption) {
  const std::string bytes = read_file(image_path);
  PM_CHECK(!sniff_image_mime(bytes).empty(), image_path, ": expected a PNG, JPEG, GIF or SVG image, got ", bytes.size(),
           " bytes of something else");
  add_image_bytes(bytes, caption);
}

void HtmlReport::add_image(const Image& image, const std::string& caption) {
  add_image_bytes(encode_png(image), caption);
}

void HtmlReport::add_image_bytes(const std::string& bytes, const std::string& caption) {
  const std::string mime = sniff_image_mime(bytes);
  PM_CHECK(!mime.empty(), "add_image_bytes: expected the bytes of a PNG, JPEG, GIF or SVG image, got ", bytes.size(),
           " bytes of something else");
  body_ += "<figure><img src=\"data:" + mime + ";base64," + base64_encode(bytes) + "\" alt=\"" +
           xml_escape(caption.empty() ? "figure" : caption) + "\">";
  if (!caption.empty()) body_ += "<figcaption>" + xml_escape(caption) + "</figcaption>";
  body_ += "</figure>\n";
}

void HtmlReport::add_preformatted(const std::string& text) { body_ += "<pre>" + xml_escape(text) + "</pre>\n"; }

void HtmlReport::add_widget(const Json& payload, const std::string& caption) {
  PM_CHECK(payload.is_object() && payload.contains("kind"),
           "add_widget: expected a widget payload (an object with a \"kind\"), got ",
           payload.is_object() ? "an object without one" : payload.type_name());
  const std::string id = "pm-widget-" + std::to_string(widgets_++);
  body_ += "<figure class=\"pm-figure\"><div id=\"" + id + "\" class=\"pm-host\"></div>";
  body_ += "<script type=\"application/json\" class=\"pm-data\" data-for=\"" + id + "\">" + json_for_script(payload) +
           "</script>";
  if (!caption.empty()) body_ += "<figcaption>" + xml_escape(caption) + "</figcaption>";
  body_ += "</figure>\n";
}

std::string HtmlReport::str() const {
  std::string out = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  out += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  // A page with widgets may be served: no icon request (it would be the page's only other one).
  if (widgets_ > 0) out += "<link rel=\"icon\" href=\"data:,\">\n";
  out += "<title>" + xml_escape(title_) + "</title>\n<style>\n" + kCss + "</style>\n</head>\n<body>\n";
  if (!title_.empty()) out += "<h1>" + xml_escape(title_) + "</h1>\n";
  out += body_;
  if (widgets_ > 0) out += "<script>\n" + web_bundle_js() + "\n</script>\n";
  out += "</body>\n</html>\n";
  return out;
}

void HtmlReport::save(const std::string& path) const { write_file_atomic(path, str()); }

}  // namespace pointmaml
