// pointmaml experiment NAME: the paper's tables and the field's benchmark, one command each.
#include <filesystem>
#include <sstream>

#include "pointmaml/cli/command.h"
#include "pointmaml/cli/model_flags.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/eval/experiments.h"
#include "pointmaml/viz/plot_spec.h"

namespace {

using namespace pointmaml;

struct Opts {
  std::string name, data, out, runs, methods;
  bool s3dis = false, reuse_stale = false;
  cli::PresetFlags preset;
};

// The preset keys an experiment does not read: a flag for one of them is refused, with why.
void refuse_unread_flags(const Opts& o) {
  const std::string cmd = "experiment " + o.name;
  if (o.name == "nway-kshot")
    cli::refuse_unread(o.preset, cmd,
                       {"train", "eval.episodes_per_combination", "meta_train.n_way", "meta_train.k_shot"},
                       "the table meta-trains MAML on 2/6-way × 2/6-shot tasks itself; no supervised model");
  if (o.name == "cross-area")
    cli::refuse_unread(o.preset, cmd,
                       {"train", "eval.episodes_per_combination", "meta_train.n_way", "meta_train.k_shot"},
                       "the table is 2-way 6-shot, MAML only");
  if (o.name == "leave-one-area")
    cli::refuse_unread(o.preset, cmd, {"train", "eval.episodes_per_combination"}, "MAML only, fixed test episodes");
  if (o.name == "methods")
    cli::refuse_unread(o.preset, cmd, {"eval.episodes_per_combination"}, "cross-area test episodes");
  if (o.name == "cross-class")
    cli::refuse_unread(o.preset, cmd, {"eval.test_episodes", "meta_train.n_way", "meta_train.k_shot"},
                       "the table covers 2/3-way × 1/5-shot with --episodes-per-combination tasks each");
  if (o.name == "lr-sweep")
    cli::refuse_unread(o.preset, cmd, {"train", "eval", "meta_train.meta_lr"},
                       "the sweep meta-trains with alpha in {1e-2, 1e-3, 1e-4} and plots the query loss");
}

// The experiment's figure, from the data it wrote (NAME.figure.json), to NAME.png.
void draw_figure(const std::string& out, const std::string& name) {
  const std::string spec = out + "/" + name + ".figure.json";
  if (std::filesystem::exists(spec)) draw_plot_spec(load_json(spec), out + "/" + name);
}

void run(const Opts& o) {
  refuse_unread_flags(o);
  PM_CHECK(o.methods.empty() || o.name == "methods", "experiment ", o.name,
           ": --methods is for the methods experiment only");
  const Preset p = o.preset.resolve();
  ExperimentOptions e;
  e.data_dir = o.data;
  e.out_dir = o.out;
  e.runs_dir = o.runs;
  e.s3dis = o.s3dis;
  e.stale = o.reuse_stale ? StaleRun::kReuse : StaleRun::kRetrain;
  std::stringstream ss(o.methods);
  std::string m;
  while (std::getline(ss, m, ',')) {
    if (!m.empty()) e.methods.push_back(m);
  }
  run_experiment(o.name, p, e);
  draw_figure(o.out, o.name);
  std::printf("%s", read_file(o.out + "/" + o.name + ".md").c_str());
  std::printf("\nwritten: %s/%s.{md,csv,json}\n", o.out.c_str(), o.name.c_str());
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  std::string names;
  for (const auto& n : experiment_names()) names += (names.empty() ? "" : ", ") + n;
  app.add_option("name", o->name, "experiment: " + names)->required();
  app.add_option("--data", o->data, "folder of Area_N.h5 block files (`pointmaml blocks --prepared ... --out-dir`)")
      ->required();
  app.add_option("--out", o->out, "results folder (tables .md/.csv/.json, figures .png)")->required();
  app.add_option("--runs", o->runs, "folder of cached training runs (default: OUT/runs)");
  app.add_option("--methods", o->methods,
                 "methods experiment: comma-separated subset of "
                 "maml,fomaml,anil,unadapted,scratch,finetune,finetune-head,protonet");
  app.add_flag("--s3dis", o->s3dis, "the data is real S3DIS: the paper's numbers are comparable anchors");
  app.add_flag("--reuse-stale", o->reuse_stale,
               "reuse cached runs trained with another config (named in a warning) instead of training them again");
  o->preset.add(app,
                cli::kArchPart | cli::kMetaTrainPart | cli::kTrainPart | cli::kEvalAdaptPart | cli::kEvalTablesPart);
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("experiment", "run one of the paper's experiments or the cross-class benchmark",
                                    setup);

struct SweepOpts {
  std::string data, out;
  cli::PresetFlags preset;
};

void setup_sweep(CLI::App& app) {
  auto o = std::make_shared<SweepOpts>();
  app.add_option("--data", o->data, "folder of Area_N.h5 block files")->required();
  app.add_option("--out", o->out, "results folder")->required();
  o->preset.add(app, cli::kArchPart | cli::kMetaTrainPart);
  app.callback([o] {
    cli::refuse_unread(o->preset, "lr-sweep", {"meta_train.meta_lr"},
                       "the sweep meta-trains with alpha in {1e-2, 1e-3, 1e-4}");
    ExperimentOptions e;
    e.data_dir = o->data;
    e.out_dir = o->out;
    run_experiment("lr-sweep", o->preset.resolve(), e);
    draw_figure(o->out, "lr-sweep");
    std::printf("%s\nwritten: %s/lr-sweep.{md,csv,json,png,svg}, lr-sweep-curves.csv\n",
                read_file(o->out + "/lr-sweep.md").c_str(), o->out.c_str());
  });
}

const pointmaml::cli::Registrar reg_sweep(
    "lr-sweep", "the paper's Fig. 2: meta-train with alpha in {1e-2, 1e-3, 1e-4}, loss curves", setup_sweep);

}  // namespace
