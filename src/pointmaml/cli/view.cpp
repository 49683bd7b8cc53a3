// pointmaml view CLOUD [--pred P] [--out page.html]: the cloud in one self-contained interactive
// page.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "pointmaml/cli/command.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/data/levelling.h"
#include "pointmaml/viz/viewer.h"

namespace fs = std::filesystem;

namespace {

using namespace pointmaml;

struct Opts {
  std::string cloud, pred, out, title, up = "auto";
  ViewerOptions viewer;
};

void run(Opts o) {
  o.viewer.up = parse_up_axis(o.up);
  const ViewerCloud v = load_viewer_cloud(o.cloud, o.pred, o.viewer);
  const std::string out = o.out.empty() ? fs::path(o.cloud).stem().string() + ".view.html" : o.out;
  const std::string page = viewer_page(v, o.title.empty() ? v.name : o.title);
  write_file_atomic(out, page);
  std::printf("view: %s: %lld of %lld points%s, %.1f MB → %s (open it in a browser; it needs no network)\n",
              o.cloud.c_str(), static_cast<long long>(v.shown()), static_cast<long long>(v.total_points),
              o.pred.empty() ? "" : (", prediction from " + o.pred).c_str(), static_cast<double>(page.size()) / 1e6,
              out.c_str());
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("CLOUD", o->cloud, "the cloud (any format pointmaml reads); its labels are the truth")->required();
  app.add_option("--pred", o->pred,
                 "the prediction: what `segment` writes (SCAN.labels.ply, with confidence; or "
                 "SCAN.labels.npy/.txt)");
  app.add_option("--out,-o", o->out, "the page to write (default: CLOUD's stem + .view.html)");
  app.add_option("--title", o->title, "page title (default: the cloud's name)");
  app.add_option("--max-points", o->viewer.max_points, "points shown at most (a uniform subsample beyond)")
      ->capture_default_str();
  app.add_option("--seed", o->viewer.seed, "seed of the subsample")->capture_default_str();
  app.add_option("--up", o->up, kUpAxisHelp)->capture_default_str()->check(CLI::IsMember(up_axis_names()));
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg(
    "view", "an interactive 3D view of a cloud and its prediction (one self-contained HTML page)", setup);

}  // namespace
