// pointmaml label SCAN --shots k --out support.ply: a page to paint labels on the k blocks that
// suggest-blocks proposes; the painted points become a support file for adapt / segment --support.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "pointmaml/cli/command.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/local_server.h"
#include "pointmaml/data/levelling.h"
#include "pointmaml/data/support_labels.h"
#include "pointmaml/io/class_list.h"
#include "pointmaml/io/class_map.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/viz/label_page.h"

namespace fs = std::filesystem;

namespace {

using namespace pointmaml;

struct Opts {
  std::string scan, out, page, classes, classes_from, apply, up = "auto";
  int serve = -1;  // -1: write the page
  LabelTaskOptions task;
  LabelPageOptions page_options;
};

std::string labels_path_of(const std::string& out) {
  return (fs::path(out).parent_path() / fs::path(out).stem()).string() + ".labels.json";
}

std::vector<std::string> class_list(const Opts& o, const Room& scan) {
  PM_CHECK(o.classes.empty() || o.classes_from.empty(), "label: expected --classes or --classes-from, got both");
  if (!o.classes.empty()) return parse_class_list(o.classes);
  if (!o.classes_from.empty()) return read_class_names(o.classes_from);
  return !scan.class_names.empty() ? scan.class_names : s3dis_class_names();
}

std::string same_flags(const Opts& o) {
  std::string s = cat(o.scan, " --shots ", o.task.shots, " --out ", o.out);
  if (o.task.blocks.block_size != LabelTaskOptions().blocks.block_size)
    s += cat(" --block-size ", o.task.blocks.block_size);
  if (o.task.blocks.min_points != LabelTaskOptions().blocks.min_points)
    s += cat(" --min-points ", o.task.blocks.min_points);
  if (!o.classes.empty()) s += " --classes " + o.classes;
  if (!o.classes_from.empty()) s += " --classes-from " + o.classes_from;
  if (o.up != "auto") s += " --up " + o.up;
  return s;
}

void print_saved(const LabelTask& t, const PaintedLabels& p, const Opts& o, const std::string& labels) {
  const std::string up = o.up == "auto" ? "" : " --up " + o.up;
  std::printf(
      "label: %zu labelled points of %zu blocks → %s (labels: %s); segment with: pointmaml segment --model M "
      "--input %s --support %s%s --out seg/ (or adapt: pointmaml adapt --model M --support %s --scan %s%s --out "
      "site.ckpt)\n",
      p.rows.size(), t.chosen.size(), o.out.c_str(), labels.c_str(), o.scan.c_str(), o.out.c_str(), up.c_str(),
      o.out.c_str(), o.scan.c_str(), up.c_str());
}

void serve(const Opts& o, const LabelTask& t, LabelPageOptions po) {
  const std::string labels = labels_path_of(o.out);
  PaintedLabels painted;
  std::error_code ec;
  if (fs::exists(labels, ec)) {
    painted = read_labels_file(t, labels);  // a restarted server goes on where the last one stopped
    std::printf("label: %zu labelled points from %s\n", painted.rows.size(), labels.c_str());
  }
  LocalServerOptions so;
  so.port = o.serve;
  LocalServer server(so);
  po.serve = true;
  const std::string page = label_page(t, po);
  std::printf(
      "label: serving http://127.0.0.1:%d/ (this machine only): open it in a browser; every change "
      "is saved to %s; "
      "press done on the page (or Ctrl-C) to stop\n",
      server.port(), o.out.c_str());
  std::fflush(stdout);
  bool quit = false;
  server.serve(
      [&](const HttpRequest& r) -> HttpResponse {
        if (r.method == "GET" && (r.path == "/" || r.path == "/index.html"))
          return {200, "text/html; charset=utf-8", page};
        if (r.method == "GET" && r.path == "/labels") return {200, "application/json", painted_to_json(painted).dump()};
        if (r.method == "POST" && r.path == "/labels") {
          try {
            const PaintedLabels p = painted_from_json(t, parse_json(r.body, "POST /labels"), "POST /labels");
            save_support(t, p, o.out, labels);
            painted = p;
          } catch (const Error& e) {
            return {400, "application/json", Json{{"error", e.what()}}.dump()};
          }
          return {200, "application/json", Json{{"saved", painted.rows.size()}, {"file", o.out}}.dump()};
        }
        if (r.method == "POST" && r.path == "/quit") {
          quit = true;
          return {200, "application/json", Json{{"saved", painted.rows.size()}, {"file", o.out}}.dump()};
        }
        return {404, "text/plain; charset=utf-8", "not found: " + r.method + " " + r.path};
      },
      [&] { return quit; });
  print_saved(t, painted, o, labels);
}

void run(Opts o) {
  PM_CHECK(o.serve >= -1 && o.serve <= 65535, "label --serve: expected a port in 0..65535 (0: any free one), got ",
           o.serve);
  Room scan = read_cloud(o.scan);
  // Levelled as segment --support levels it, so that the blocks shown are the blocks it cuts.
  std::vector<float> file_xyz;
  level_scan(scan, parse_up_axis(o.up), o.scan, &file_xyz);
  if (o.task.blocks.block_size <= 0) {
    // As segment --support cuts a support: 1 m, grown on a sparse scan (data/blocks.h), so that the
    // blocks painted here are the ones segment adapts on, and a street scan's hold enough points.
    std::string why;
    o.task.blocks.block_size = block_size_for_density(scan, 1.0, &why);
    if (!why.empty()) std::printf("label: %s\n", why.c_str());
  }
  std::vector<std::string> classes = class_list(o, scan);
  LabelTask t = make_label_task(std::move(scan), std::move(classes), o.task);
  t.file_xyz = std::move(file_xyz);
  const std::string labels = labels_path_of(o.out);
  if (!o.apply.empty()) {
    PM_CHECK(o.serve < 0, "label: expected --apply or --serve, got both");
    const PaintedLabels p = read_labels_file(t, o.apply);
    save_support(t, p, o.out, labels);
    print_saved(t, p, o, labels);
    return;
  }
  LabelPageOptions po = o.page_options;
  po.out = o.out;
  po.labels_name = fs::path(labels).filename().string();
  po.apply_command = "pointmaml label " + same_flags(o) + " --apply " + po.labels_name;
  if (o.serve >= 0) return serve(o, t, po);
  const std::string page =
      o.page.empty() ? (fs::path(o.out).parent_path() / fs::path(o.out).stem()).string() + ".label.html" : o.page;
  write_file_atomic(page, label_page(t, po));
  std::printf(
      "label: %zu blocks of %s to label (%lld candidates) → %s\n  open it in a browser and paint "
      "(labels are kept in the "
      "browser as you go); press save labels, then:\n  %s\n",
      t.chosen.size(), o.scan.c_str(), static_cast<long long>(t.candidates), page.c_str(), po.apply_command.c_str());
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("SCAN", o->scan, "the scan to label (any format pointmaml reads)")->required();
  app.add_option("--out,-o", o->out,
                 "the support file to write (.ply: the labelled points, class names in its sidecar)")
      ->required();
  app.add_option("--shots", o->task.shots, "k: blocks to label (those suggest-blocks proposes)")->capture_default_str();
  o->task.blocks.points = 1024;   // the demo prior's points per block, as suggest-blocks
  o->task.blocks.block_size = 0;  // 0: 1 m, grown for a sparse scan as segment --support does
  app.add_option("--block-size", o->task.blocks.block_size,
                 "block size (m): the model's (default 1 m, doubled up to 8x while the scan's median block holds "
                 "fewer than 32 points, as segment --support cuts it)");
  app.add_option("--min-points", o->task.blocks.min_points,
                 "blocks with fewer points, or under 5% of the median block's, are not proposed")
      ->capture_default_str();
  app.add_option("--classes", o->classes,
                 "the classes to paint, comma-separated (default: the scan's own, else S3DIS's 13)");
  app.add_option("--classes-from", o->classes_from,
                 "a file naming the classes: a checkpoint (.ckpt), a class-map file, a sidecar "
                 "(.json) or a cloud with one");
  app.add_option("--serve", o->serve,
                 "serve the page on http://127.0.0.1:PORT/ (0: any free port) and save every change to --out");
  app.add_option("--up", o->up, kUpAxisHelp)->capture_default_str()->check(CLI::IsMember(up_axis_names()));
  app.add_option("--page", o->page, "the page to write when not serving (default: --out's stem + .label.html)");
  app.add_option("--apply", o->apply, "write --out from a labels file the page saved (its save labels button)");
  app.add_option("--max-points", o->page_options.max_context_points, "points outside the blocks shown at most")
      ->capture_default_str();
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg(
    "label", "a page to label the suggested support blocks of a scan (written, or served on localhost)", setup);

}  // namespace
