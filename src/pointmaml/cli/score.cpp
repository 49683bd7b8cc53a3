// pointmaml score: oAcc, mAcc, per-class IoU and mIoU of any per-point predictions.
#include <algorithm>
#include <fstream>
#include <sstream>

#include "pointmaml/cli/command.h"
#include "pointmaml/cli/label_file.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/data/metrics.h"
#include "pointmaml/io/class_map.h"

namespace {

using namespace pointmaml;

struct Opts {
  std::string pred, gt, json, classes;
};

void run(const Opts& o) {
  const std::vector<int64_t> pred = cli::read_labels(o.pred);
  const std::vector<int64_t> gt = cli::read_labels(o.gt);
  PM_CHECK(pred.size() == gt.size(), "score: expected as many predictions as ground-truth labels, got ", pred.size(),
           " in ", o.pred, " and ", gt.size(), " in ", o.gt);
  std::vector<std::string> names = s3dis_class_names();
  if (!o.classes.empty()) {
    names.clear();
    std::stringstream ss(o.classes);
    std::string n;
    while (std::getline(ss, n, ',')) names.push_back(n);
  }
  int64_t top = 0;
  for (size_t i = 0; i < pred.size(); ++i) top = std::max({top, pred[i], gt[i]});
  PM_CHECK(top < static_cast<int64_t>(names.size()), "score: expected labels below ", names.size(),
           " (the classes: ", o.classes.empty() ? "the 13 of S3DIS" : o.classes, "), got ", top,
           "; pass --classes name1,name2,...");
  ConfusionMatrix cm(static_cast<int>(names.size()));
  cm.add(pred.data(), gt.data(), static_cast<int64_t>(pred.size()));
  std::printf("%s", metrics_table(cm, names).c_str());
  if (!o.json.empty()) save_json(o.json, metrics_json(cm, names));
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("--pred", o->pred, "predicted labels: .npy [N], text (one per line) or a labelled cloud")->required();
  app.add_option("--gt", o->gt, "ground-truth labels, same forms")->required();
  app.add_option("--classes", o->classes, "comma-separated class names (default: the 13 S3DIS classes)");
  app.add_option("--json", o->json, "also write oacc, macc, miou and per-class IoU as JSON");
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("score", "score per-point predictions against ground truth (oAcc, mAcc, IoU, mIoU)",
                                    setup);

}  // namespace
