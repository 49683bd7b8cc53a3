// pointmaml report RUN_DIR...: one self-contained HTML page with configs, curves, tables, figures.
#include <algorithm>
#include <filesystem>

#include "pointmaml/cli/command.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/config.h"
#include "pointmaml/meta/run_log.h"
#include "pointmaml/viz/html.h"
#include "pointmaml/viz/plot.h"
#include "pointmaml/viz/viewer.h"

namespace fs = std::filesystem;

namespace {

using namespace pointmaml;

struct Opts {
  std::vector<std::string> dirs;
  std::string out, title = "pointmaml report";
};

std::vector<fs::path> files_with(const fs::path& dir, const std::string& ext) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().extension() == ext) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

void add_curves(HtmlReport& html, const fs::path& dir) {
  const std::vector<Json> log = RunLog::read((dir / "log.jsonl").string());
  Series loss{"training loss", {}, {}}, val{"validation mIoU (%)", {}, {}}, unadapted{"unadapted mIoU (%)", {}, {}};
  for (const Json& e : log) {
    const double step = json_value(e, "step", 0.0);
    if (e.contains("query_loss")) {
      loss.x.push_back(step);
      loss.y.push_back(e["query_loss"].get<double>());
    }
    if (e.contains("loss")) {
      loss.x.push_back(step);
      loss.y.push_back(e["loss"].get<double>());
    }
    if (e.contains("val_miou") && !e["val_miou"].is_null()) {
      val.x.push_back(step);
      val.y.push_back(100 * e["val_miou"].get<double>());
    }
    if (e.contains("val_miou_unadapted") && !e["val_miou_unadapted"].is_null()) {
      unadapted.x.push_back(step);
      unadapted.y.push_back(100 * e["val_miou_unadapted"].get<double>());
    }
  }
  if (!loss.y.empty()) {
    PlotOptions po;
    po.title = "loss per step";
    po.x_label = "step";
    po.y_label = "loss";
    html.add_image(plot_lines({loss}, po), "training loss (" + dir.filename().string() + ")");
  }
  if (!val.y.empty()) {
    PlotOptions po;
    po.title = "validation mIoU per epoch";
    po.x_label = "step";
    po.y_label = "mIoU (%)";
    std::vector<Series> s = {val};
    if (!unadapted.y.empty()) s.push_back(unadapted);
    html.add_image(plot_lines(s, po), "validation (" + dir.filename().string() + ")");
  }
}

void add_dir(HtmlReport& html, const fs::path& dir, int depth) {
  PM_CHECK(fs::is_directory(dir), dir.string(), ": expected a run or results folder, got ",
           fs::exists(dir) ? "a file" : "nothing");
  html.add_heading(dir.filename().string(), depth == 0 ? 2 : 3);
  for (const auto& md : files_with(dir, ".md")) {
    const fs::path csv = fs::path(md).replace_extension(".csv");
    const std::string text = read_file(md.string());
    const std::string title = text.rfind("### ", 0) == 0 ? text.substr(4, text.find('\n') - 4) : md.stem().string();
    if (fs::exists(csv)) html.add_table_csv(csv.string(), title);
    // The notes under the table (lines after it) explain the columns.
    const size_t end = text.rfind("|\n");
    if (end != std::string::npos && end + 2 < text.size()) html.add_paragraph(text.substr(end + 2));
  }
  for (const auto& png : files_with(dir, ".png")) html.add_image(png.string(), png.filename().string());
  for (const auto& ply : files_with(dir, ".ply"))
    add_segmented_scan_viewer(html, ply.string());  // segment's SCAN.labels.ply
  if (fs::exists(dir / "log.jsonl")) add_curves(html, dir);
  if (fs::exists(dir / "config.json")) html.add_preformatted(load_json((dir / "config.json").string()).dump(2));
  if (depth == 0) {
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.is_directory() && (fs::exists(e.path() / "log.jsonl") || !files_with(e.path(), ".md").empty()))
        add_dir(html, e.path(), 1);
    }
  }
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("dirs", o->dirs, "run folders (meta-train/train) or results folders (experiment, segment)")
      ->required();
  app.add_option("--out", o->out, "HTML file to write (images embedded)")->required();
  app.add_option("--title", o->title, "page title")->capture_default_str();
  app.callback([o] {
    HtmlReport html(o->title);
    for (const auto& d : o->dirs) add_dir(html, d, 0);
    html.save(o->out);
    std::printf("report: %s\n", o->out.c_str());
  });
}

const pointmaml::cli::Registrar reg("report", "a self-contained HTML report of run and results folders", setup);

}  // namespace
