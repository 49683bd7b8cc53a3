// pointmaml bench parse FILE: throughput of the S3DIS text parser (io/text_parse), one line of
// key=value figures to compare with shared/bench/parse_reference.py (numpy, pandas).
#include <fmt/format.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>

#include "pointmaml/cli/command.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/io/text_parse.h"

namespace {

struct Opts {
  std::string file;
  double make_mb = 0;  // > 0: write an S3DIS-format file of this size first when FILE is missing
  int repeat = 3;      // timed runs; the best is reported
  int threads = 0;     // > 1: also time the parallel parse (0: the global --threads when > 1)
  uint64_t seed = 0;
  std::string simd = "auto";  // the parser's vector path: auto (the widest the CPU has), sse2, avx2, avx512
};

constexpr const char* kSimdNames[] = {"sse2", "avx2", "avx512"};

// S3DIS-format lines `%.3f %.3f %.3f %d %d %d`, as shared/bench/parse_reference.py --make writes.
void make_file(const std::string& path, double mb, uint64_t seed) {
  pointmaml::Rng rng(seed);
  const auto target = static_cast<uint64_t>(mb * 1e6);
  pointmaml::write_file_atomic(path, [&](std::ostream& out) {
    fmt::memory_buffer buf;
    uint64_t written = 0;
    while (written < target) {
      buf.clear();
      for (int i = 0; i < 20000; ++i)
        fmt::format_to(std::back_inserter(buf), "{:.3f} {:.3f} {:.3f} {} {} {}\n", rng.uniform(-20, 40),
                       rng.uniform(-20, 40), rng.uniform(-20, 40), rng.uniform_int(256), rng.uniform_int(256),
                       rng.uniform_int(256));
      out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
      written += buf.size();
    }
  });
}

double cpu_seconds() {
  timespec t{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct Timing {
  double parse_s = 1e30;  // parsing the text already in memory
  double cpu_s = 1e30;    // its CPU time (all threads): what the parse costs on a busy machine
  double file_s = 1e30;   // reading the file and parsing it
  int64_t points = 0;
};

Timing time_parser(const std::string& path, const std::string& text, int threads, int repeat) {
  pointmaml::TextParseOptions o;
  o.threads = threads;
  o.log_warnings = false;
  Timing t;
  for (int r = 0; r < repeat; ++r) {
    const double c0 = cpu_seconds();
    auto t0 = std::chrono::steady_clock::now();
    const auto table = pointmaml::parse_numeric_text(text.data(), text.size(), path, o);
    auto t1 = std::chrono::steady_clock::now();
    t.cpu_s = std::min(t.cpu_s, cpu_seconds() - c0);
    t.parse_s = std::min(t.parse_s, std::chrono::duration<double>(t1 - t0).count());
    t.points = table.rows;
  }
  for (int r = 0; r < repeat; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    const auto table = pointmaml::parse_numeric_file(path, o);
    auto t1 = std::chrono::steady_clock::now();
    t.file_s = std::min(t.file_s, std::chrono::duration<double>(t1 - t0).count());
  }
  return t;
}

void run(const Opts& o) {
  using namespace pointmaml;
  std::error_code ec;
  if (!std::filesystem::exists(o.file, ec)) {
    PM_CHECK(o.make_mb > 0, o.file, ": no such file; pass --make-mb 200 to write one");
    std::fprintf(stderr, "writing %.0f MB of S3DIS-format text to %s\n", o.make_mb, o.file.c_str());
    make_file(o.file, o.make_mb, o.seed);
  }
  PM_CHECK(o.repeat >= 1, "bench parse: expected --repeat >= 1, got ", o.repeat);
  if (o.simd != "auto") {
    const auto* it = std::find(std::begin(kSimdNames), std::end(kSimdNames), o.simd);
    const int level = static_cast<int>(it - std::begin(kSimdNames));
    detail::limit_text_parse_simd(level);
    PM_CHECK(detail::text_parse_simd() == level, "bench parse: --simd ", o.simd, ": this CPU has ",
             kSimdNames[detail::text_parse_simd()], " at most");
  }
  const std::string text = read_file(o.file);
  const double mb = static_cast<double>(text.size()) / 1e6;
  const int threads = o.threads > 0 ? o.threads : (cli::global().threads > 1 ? cli::global().threads : 1);
  const Timing one = time_parser(o.file, text, 1, o.repeat);
  std::printf(
      "pointmaml reader=text_parse mb_per_s=%.1f points_per_s=%.0f points=%lld seconds=%.3f "
      "file_mb_per_s=%.1f file_seconds=%.3f cpu_mb_per_s=%.1f threads=1 simd=%s\n",
      mb / one.parse_s, static_cast<double>(one.points) / one.parse_s, static_cast<long long>(one.points), one.parse_s,
      mb / one.file_s, one.file_s, mb / one.cpu_s, kSimdNames[detail::text_parse_simd()]);
  if (threads > 1) {
    const Timing par = time_parser(o.file, text, threads, o.repeat);
    std::printf(
        "pointmaml reader=text_parse_parallel mb_per_s=%.1f points_per_s=%.0f points=%lld seconds=%.3f "
        "file_mb_per_s=%.1f file_seconds=%.3f threads=%d speedup=%.2f\n",
        mb / par.parse_s, static_cast<double>(par.points) / par.parse_s, static_cast<long long>(par.points),
        par.parse_s, mb / par.file_s, par.file_s, threads, one.parse_s / par.parse_s);
  }
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("file", o->file, "S3DIS-format text file (x y z r g b per line)")->required();
  app.add_option("--make-mb", o->make_mb, "write a file of this many MB first when FILE is missing")
      ->capture_default_str();
  app.add_option("--repeat", o->repeat, "timed runs; the best is reported")->capture_default_str();
  app.add_option("--threads", o->threads, "also time a parallel parse on this many threads (0: global --threads)")
      ->capture_default_str();
  app.add_option("--seed", o->seed, "seed of the generated file")->capture_default_str();
  app.add_option("--simd", o->simd, "the parser's vector path: auto (the widest this CPU has), sse2, avx2, avx512")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "sse2", "avx2", "avx512"}));
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("bench parse", "time the S3DIS text parser (MB/s, points/s)", setup);

}  // namespace
