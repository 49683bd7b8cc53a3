#include "pointmaml/viz/plot_spec.h"

#include <limits>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/viz/image.h"
#include "pointmaml/viz/plot.h"

namespace pointmaml {
namespace {

std::vector<double> numbers(const Json& s, const char* key) {
  std::vector<double> out;
  if (!s.contains(key)) return out;
  PM_CHECK(s[key].is_array(), "plot spec: expected '", key, "' to be an array, got ", s[key].dump());
  for (const Json& v : s[key])
    out.push_back(v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN());
  return out;
}

}  // namespace

std::vector<std::string> draw_plot_spec(const Json& spec, const std::string& stem) {
  PM_CHECK(spec.is_object() && spec.contains("series") && spec["series"].is_array(), "plot spec for ", stem,
           ": expected an object with a 'series' array");
  PlotOptions po;
  po.title = json_value(spec, "title", std::string());
  po.x_label = json_value(spec, "x_label", std::string());
  po.y_label = json_value(spec, "y_label", std::string());
  po.width = json_value(spec, "width", po.width);
  po.height = json_value(spec, "height", po.height);
  const std::string kind = json_value(spec, "kind", std::string());
  const bool svg = json_value(spec, "svg", false);
  std::vector<std::string> written{stem + ".png"};
  if (kind == "bars") {
    BarChart chart;
    chart.groups = json_value(spec, "groups", std::vector<std::string>{});
    for (const Json& s : spec["series"])
      chart.series.push_back({json_value(s, "name", std::string()), numbers(s, "value"), numbers(s, "error")});
    save_png(stem + ".png", plot_bars(chart, po));
    if (svg) write_file_atomic(stem + ".svg", plot_bars_svg(chart, po));
  } else {
    PM_CHECK(kind == "lines", "plot spec for ", stem, ": expected kind 'bars' or 'lines', got '", kind, "'");
    std::vector<Series> series;
    for (const Json& s : spec["series"])
      series.push_back({json_value(s, "name", std::string()), numbers(s, "x"), numbers(s, "y")});
    save_png(stem + ".png", plot_lines(series, po));
    if (svg) write_file_atomic(stem + ".svg", plot_lines_svg(series, po));
  }
  if (svg) written.push_back(stem + ".svg");
  return written;
}

}  // namespace pointmaml
