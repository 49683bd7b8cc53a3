// `pointmaml synth`: writes the synthetic S3DIS-format dataset.
#include <fmt/format.h>

#include <memory>
#include <string>

#include "pointmaml/cli/command.h"
#include "pointmaml/synth/generator.h"

namespace {

using namespace pointmaml;

struct Opts {
  std::string out;
  SynthOptions synth;
};

void run(const Opts& o) {
  SynthOptions options = o.synth;
  options.threads = cli::global().threads;
  const SynthReport r = generate_dataset(o.out, options);
  fmt::print(
      "synth: wrote {} areas, {} rooms, {} points ({} files, {:.1f} MB) to {} in {:.2f} s ({:.2f} "
      "M points/s)\n",
      r.areas, r.rooms, r.points, r.files, static_cast<double>(r.bytes) / 1e6, o.out, r.seconds,
      r.points_per_second() / 1e6);
  std::string classes;
  for (int c = 0; c < kSynthClasses; ++c) {
    const double frac =
        r.points > 0 ? 100.0 * static_cast<double>(r.class_points[static_cast<size_t>(c)]) / r.points : 0.0;
    classes += fmt::format("{}{} {:.1f}%", c ? ", " : "", synth_class_names()[static_cast<size_t>(c)], frac);
  }
  fmt::print("synth: classes: {}\n", classes);
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("--out", o->out, "output folder: Area_k/<room>/Annotations/<class>_<i>.txt, as S3DIS")->required();
  app.add_option("--areas", o->synth.areas, "number of areas (each in its own building style)")->capture_default_str();
  app.add_option("--rooms-per-area", o->synth.rooms_per_area, "rooms in each area")->capture_default_str();
  app.add_option("--density", o->synth.density, "mean points per m² of surface (S3DIS: ~8000)")->capture_default_str();
  app.add_option("--randomize", o->synth.randomize,
                 "domain randomisation 0..1: virtual scanning with occlusion, wider per-room exposure, white "
                 "balance and noise, missing patches (0: the styles' rooms)")
      ->capture_default_str();
  app.add_option("--seed", o->synth.seed, "random seed (same seed: byte-identical files)")->capture_default_str();
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("synth", "generate the synthetic S3DIS-format indoor dataset", setup);

}  // namespace
