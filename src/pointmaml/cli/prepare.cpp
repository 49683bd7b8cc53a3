// pointmaml prepare --s3dis DIR --out DIR: the raw S3DIS release → one [P,7] .npy per room.
#include "pointmaml/io/prepare.h"

#include <cstdio>
#include <memory>

#include "pointmaml/cli/command.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/heap.h"

namespace {

struct Opts {
  std::string s3dis, out;
  pointmaml::PrepareOptions prepare;
};

void run(const Opts& o) {
  using namespace pointmaml;
  PrepareOptions p = o.prepare;
  if (p.threads == 0) p.threads = cli::global().threads;
  warm_heap(size_t{16} << 20);  // a room's tables and buffers, in huge pages (core/heap.h)
  const PrepareReport r = prepare_s3dis(o.s3dis, o.out, p);
  std::printf("prepared %lld of %lld rooms into %s (%lld written now, %lld already there): %lld points\n",
              static_cast<long long>(r.written + r.kept), static_cast<long long>(r.rooms), o.out.c_str(),
              static_cast<long long>(r.written), static_cast<long long>(r.kept), static_cast<long long>(r.points));
  std::string kinds;
  int64_t total = 0;
  for (const auto& [kind, n] : r.warning_counts) {
    kinds += cat(kinds.empty() ? "" : ", ", kind, " ", n);
    total += n;
  }
  std::printf("warnings: %lld%s%s%s\n", static_cast<long long>(total), kinds.empty() ? "" : " (", kinds.c_str(),
              kinds.empty() ? "" : ")");
  std::printf("manifest: %s\n", r.manifest_path.c_str());
  if (!r.failed.empty()) {
    for (const auto& f : r.failed) std::fprintf(stderr, "failed: %s\n", f.c_str());
    fail(cat("prepare: ", r.failed.size(), " of ", r.rooms, " rooms failed (listed above and in ", r.manifest_path,
             "); fix them and run the same command again to finish"));
  }
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("--s3dis", o->s3dis, "S3DIS folder (Stanford3dDataset_v1.2_Aligned_Version or its parent)")
      ->required();
  app.add_option("--out", o->out, "output folder: <room>.npy files and manifest.json")->required();
  app.add_option("--class-map", o->prepare.class_map, "class-map file (default: S3DIS's 13 classes, unknown → clutter)")
      ->capture_default_str();
  app.add_flag("--overwrite", o->prepare.overwrite, "rewrite rooms that are already prepared");
  app.add_option("--threads", o->prepare.threads, "rooms in parallel (0: the global --threads)")->capture_default_str();
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("prepare", "convert the raw S3DIS release into one .npy per room", setup);

}  // namespace
