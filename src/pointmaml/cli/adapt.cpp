// pointmaml adapt: few-shot adaptation of a (meta-)trained model to k labelled blocks of a new site.
#include "pointmaml/cli/command.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/data/block_store.h"
#include "pointmaml/infer/site_adapt.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/model/device.h"

namespace {

using namespace pointmaml;

struct Opts {
  std::string model, support, out, device = "auto", optimizer = "sgd";
  std::vector<int64_t> block_ids;
  int shots = 5;
  AdaptOptions adapt{20, 0.01};
  uint64_t seed = 0;
};

void run(const Opts& o) {
  set_torch_threads(cli::global().threads);
  const Checkpoint model = load_checkpoint(o.model);
  BlockSet support;
  if (o.support.size() > 3 && o.support.substr(o.support.size() - 3) == ".h5") {
    support = load_blocks(o.support);
    if (!o.block_ids.empty()) {
      for (int64_t b : o.block_ids) {
        PM_CHECK(b >= 0 && b < support.size(), o.support, ": expected block ids in 0..", support.size() - 1, ", got ", b);
      }
      support = subset_blocks(support, o.block_ids);
    }
  } else {
    const Room room = read_cloud(o.support);
    BlockOptions bo;
    bo.points = json_value(model.features, "points", bo.points);
    bo.block_size = json_value(model.features, "block_size", bo.block_size);
    support = select_support_blocks(room, bo, o.shots, o.block_ids, o.seed);
  }
  AdaptOptions a = o.adapt;
  a.optimizer = parse_adapt_optimizer(o.optimizer);
  const Checkpoint out = adapt_to_site(model, support, a, o.seed, parse_device(o.device));
  save_checkpoint(o.out, out);
  std::printf("adapt: %lld support blocks, %d steps → %s (classes:", static_cast<long long>(support.size()), a.steps, o.out.c_str());
  for (const auto& n : out.class_names) std::printf(" %s", n.c_str());
  std::printf(")\n");
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("--model", o->model, "checkpoint to adapt (meta-trained, supervised or site)")->required();
  app.add_option("--support", o->support, "labelled support: blocks (.h5) or a labelled scan (npy/ply/pcd/txt)")->required();
  app.add_option("--block-ids", o->block_ids, "the support blocks to use (default: --shots random blocks)")->delimiter(',');
  app.add_option("--shots", o->shots, "k: labelled blocks taken from a labelled scan")->capture_default_str();
  app.add_option("--steps", o->adapt.steps, "adaptation steps")->capture_default_str();
  app.add_option("--lr", o->adapt.lr, "adaptation learning rate")->capture_default_str();
  app.add_option("--optimizer", o->optimizer, "sgd (MAML's inner loop) or adam")->capture_default_str();
  app.add_flag("--head-only", o->adapt.head_only, "adapt only the classifier head");
  app.add_option("--out", o->out, "adapted checkpoint")->required();
  app.add_option("--seed", o->seed, "seed for the support choice and a new head")->capture_default_str();
  app.add_option("--device", o->device, "auto, cpu, cuda[:i]")->capture_default_str();
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("adapt", "adapt a model to k labelled blocks of a new site", setup);

}  // namespace
