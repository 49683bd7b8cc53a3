// pointmaml bench read FILE...: throughput of the cloud readers (read_cloud: the file to a Room),
// beside a memcpy of the same bytes (the memory-bandwidth limit), one line of key=value per file.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <vector>

#include "pointmaml/cli/command.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/las.h"
#include "pointmaml/io/mapped_file.h"

namespace {

struct Opts {
  std::vector<std::string> files;
  double make_las_mb = 0;    // > 0: write a LAS 1.2 format-3 file of this size first when FILE is missing
  double min_seconds = 1.0;  // repeat each timing until this much time has passed; the best run counts
  uint64_t seed = 0;
};

template <typename F>
double best_seconds(F&& f, double min_seconds) {
  double best = 1e30, total = 0;
  for (int r = 0; r < 3 || total < min_seconds; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::min(best, s);
    total += s;
  }
  return best;
}

// An airborne-survey-like LAS: 34-byte records, georeferenced coordinates, 16-bit colour, classes.
void make_las(const std::string& path, double mb, uint64_t seed) {
  pointmaml::Rng rng(seed);
  const auto n = static_cast<size_t>(mb * 1e6 / 34);
  pointmaml::LasCloud c;
  c.points.xyz.resize(3 * n);
  c.points.rgb.resize(3 * n);
  c.points.classification.resize(n);
  for (size_t i = 0; i < n; ++i) {
    c.points.xyz[3 * i] = 639000 + rng.uniform(0, 1000);
    c.points.xyz[3 * i + 1] = 485000 + rng.uniform(0, 1000);
    c.points.xyz[3 * i + 2] = 80 + rng.uniform(0, 40);
    for (size_t k = 0; k < 3; ++k) c.points.rgb[3 * i + k] = static_cast<uint16_t>(rng.uniform_int(65536));
    c.points.classification[i] = static_cast<uint8_t>(rng.uniform_int(10));
  }
  pointmaml::write_las(path, c, {2, 3, {0.01, 0.01, 0.01}});
}

void run(const Opts& o) {
  using namespace pointmaml;
  for (const std::string& file : o.files) {
    std::error_code ec;
    if (!std::filesystem::exists(file, ec)) {
      PM_CHECK(o.make_las_mb > 0, file, ": no such file; pass --make-las-mb 100 to write one");
      std::fprintf(stderr, "writing a %.0f MB LAS file to %s\n", o.make_las_mb, file.c_str());
      make_las(file, o.make_las_mb, o.seed);
    }
    const MappedFile mapped(file);
    const double mb = static_cast<double>(mapped.size()) / 1e6;
    std::vector<uint8_t> copy(mapped.size());
    const double copy_s = best_seconds([&] { std::memcpy(copy.data(), mapped.data(), mapped.size()); }, o.min_seconds);
    int64_t points = 0;
    const double read_s = best_seconds([&] { points = read_cloud(file).size(); }, o.min_seconds);
    std::printf(
        "pointmaml reader=%s file=%s mb=%.1f mb_per_s=%.1f points_per_s=%.0f points=%lld seconds=%.4f "
        "memcpy_mb_per_s=%.1f threads=1\n",
        cloud_format_name(cloud_format_of(file)).c_str(), std::filesystem::path(file).filename().c_str(), mb,
        mb / read_s, static_cast<double>(points) / read_s, static_cast<long long>(points), read_s, mb / copy_s);
  }
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("files", o->files, "cloud files (any format read_cloud reads)")->required();
  app.add_option("--make-las-mb", o->make_las_mb, "write a LAS file of this many MB first when a FILE is missing")
      ->capture_default_str();
  app.add_option("--min-seconds", o->min_seconds, "repeat each timing for at least this long; the best run counts")
      ->capture_default_str();
  app.add_option("--seed", o->seed, "seed of the generated file")->capture_default_str();
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("bench read", "time the cloud readers (MB/s) beside a memcpy of the file", setup);

}  // namespace
