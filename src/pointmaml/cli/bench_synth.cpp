// `pointmaml bench synth`: speed of the synthetic dataset generator (sampling + text writing).
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>

#include "pointmaml/cli/command.h"
#include "pointmaml/core/progress.h"
#include "pointmaml/synth/generator.h"

namespace {

using namespace pointmaml;
namespace fs = std::filesystem;

struct Opts {
  SynthOptions synth;
  bool no_write = false;
};

void run(const Opts& o) {
  SynthOptions options = o.synth;
  options.threads = cli::global().threads;
  ProgressBar::set_enabled(false);
  int64_t points = 0;
  double seconds = 0;
  if (o.no_write) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int a = 1; a <= options.areas; ++a)
      for (const Room& r : generate_area(a, options)) points += r.size();
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  } else {
    const fs::path dir = fs::temp_directory_path() / fmt::format("pointmaml-bench-synth-{}", ::getpid());
    std::error_code ec;
    fs::remove_all(dir, ec);
    try {
      const SynthReport r = generate_dataset(dir.string(), options);
      points = r.points;
      seconds = r.seconds;
    } catch (...) {
      fs::remove_all(dir, ec);
      throw;
    }
    fs::remove_all(dir, ec);
  }
  fmt::print("pointmaml synth points_per_s={:.0f} seconds={:.3f} points={}\n",
             seconds > 0 ? static_cast<double>(points) / seconds : 0.0, seconds, points);
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("--areas", o->synth.areas, "number of areas")->capture_default_str();
  app.add_option("--rooms-per-area", o->synth.rooms_per_area, "rooms in each area")->capture_default_str();
  app.add_option("--density", o->synth.density, "mean points per m² of surface")->capture_default_str();
  app.add_option("--seed", o->synth.seed, "random seed")->capture_default_str();
  app.add_flag("--no-write", o->no_write, "generate in memory only (no text files)");
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("bench synth", "speed of `pointmaml synth` (points/s, text files included)", setup);

}  // namespace
