// pointmaml adapt: few-shot adaptation of a (meta-)trained model to k labelled blocks of a new site.
#include "pointmaml/cli/command.h"
#include "pointmaml/cli/support_flags.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/infer/site_adapt.h"
#include "pointmaml/infer/site_head.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/model/device.h"

namespace {

using namespace pointmaml;

struct Opts {
  std::string model, out, device = "auto", scan;
  cli::SupportFlags support;
};

void run(const Opts& o) {
  set_torch_threads(cli::global().threads);
  const at::Device device = parse_device(o.device);
  // With --scan, a support of the scan's own points (what `pointmaml label` writes) is cut from the
  // scan, as `segment --support` cuts it.
  cli::SupportFlags flags = o.support;
  Room scan;
  SupportScan read;
  flags.support.reading = cli::support_reading(flags, {}, "");
  if (!o.scan.empty()) {
    scan = read_cloud(o.scan);
    const Levelling levelling = level_scan(scan, flags.up_axis(), o.scan);
    read = support_scan(flags.support.path, scan, levelling, flags.up_axis(), flags.support.reading);
    flags.support.scan = &scan;
    flags.support.read = &read;
  }
  const cli::SupportPlan plan = cli::plan_support(flags, load_checkpoint(o.model), device);
  std::printf("%s\n", plan.recipe_line.c_str());
  const Checkpoint out = adapt_to_site(plan.model, plan.blocks, plan.adapt, o.support.support.seed, device);
  save_checkpoint(o.out, out);
  std::printf("adapt: %lld support blocks, %d steps → %s (classes:", static_cast<long long>(plan.blocks.size()),
              plan.adapt.steps, o.out.c_str());
  for (const auto& n : out.class_names) std::printf(" %s", n.c_str());
  std::printf(")\n");
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("--model", o->model, "checkpoint to adapt (meta-trained, supervised or site)")->required();
  o->support.add(app, cli::SupportCommand::kAdapt);
  app.add_option("--scan", o->scan,
                 "the scan the support belongs to: a support of its own points (painted with `pointmaml label`) is "
                 "then cut from the scan, on its grid and at its density, as `segment --support` cuts it");
  app.add_option("--out", o->out, "adapted checkpoint")->required();
  app.add_option("--device", o->device, "auto, cpu, cuda[:i]")->capture_default_str();
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("adapt", "adapt a model to k labelled blocks of a new site", setup);

}  // namespace
