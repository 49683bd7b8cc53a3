// pointmaml bench meta-step / bench infer: the same shapes and flags as ../shared/bench's
// maml_reference.py and inference_reference.py, one key=value line each.
#include <ATen/Parallel.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "pointmaml/cli/command.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/infer/segmenter.h"
#include "pointmaml/meta/adapt.h"
#include "pointmaml/meta/maml.h"
#include "pointmaml/model/batch_norm_relu.h"
#include "pointmaml/model/device.h"
#include "pointmaml/model/gemm.h"
#include "pointmaml/model/optimizer.h"

namespace {

using namespace pointmaml;

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

struct MetaOpts {
  int points = 4096, tasks = 2, blocks = 2, classes = 3, order = 2, inner_steps = 1, steps = 5, second_order_steps = 0;
  std::string kernels = "fused";
  double width = 1.0;
  std::string device = "cpu";
  std::string precision = "fp32";
  std::string gemm = "onednn";
  std::string tasks_run = "side-by-side";
};

// --gemm torch: at::mm (OpenBLAS) for the fp32 products, to measure what oneDNN's sgemm brings.
void select_gemm(const std::string& gemm) {
  PM_CHECK(gemm == "onednn" || gemm == "torch", "bench: expected --gemm onednn or torch, got ", gemm);
  set_fast_gemm(gemm == "onednn");
}

std::string gemm_name() { return fast_gemm_enabled() ? "onednn" : "torch"; }

void run_meta(const MetaOpts& o) {
  set_torch_threads(cli::global().threads);
  select_gemm(o.gemm);
  // --kernels torch: LibTorch's batch norm, ReLU, amax and dropout, to measure what the fused ones bring.
  PM_CHECK(o.kernels == "fused" || o.kernels == "torch", "bench: expected --kernels fused or torch, got ", o.kernels);
  set_fused_kernels(o.kernels == "fused");
  const at::Device dev = parse_device(o.device);
  PointNetOptions arch;
  arch.classes = o.classes;
  arch.width = o.width;
  MamlOptions m;
  m.inner_steps = o.inner_steps;
  m.first_order = o.order == 1;
  m.second_order_steps = o.second_order_steps;
  PM_CHECK(o.tasks_run == "side-by-side" || o.tasks_run == "in-turn",
           "bench meta-step: expected --tasks-run side-by-side or in-turn, got ", o.tasks_run);
  PM_CHECK(o.precision == "fp32" || o.precision == "bf16", "bench meta-step: expected --precision fp32 or bf16, got ",
           o.precision);
  m.bf16 = o.precision == "bf16";
  m.side_by_side = o.tasks_run == "side-by-side";
  Params theta = init_pointnet(arch, 0).to(dev).clone_leaves();
  Adam adam(theta, AdamOptions{1e-3});
  at::manual_seed(0);
  std::vector<TaskTensors> tasks;
  for (int t = 0; t < o.tasks; ++t) {
    TaskTensors tt;
    tt.support = {at::rand({o.blocks, o.points, 9}).to(dev),
                  at::randint(0, o.classes, {o.blocks, o.points}, at::kLong).to(dev)};
    tt.query = {at::rand({o.blocks, o.points, 9}).to(dev),
                at::randint(0, o.classes, {o.blocks, o.points}, at::kLong).to(dev)};
    tt.num_labels = o.classes;
    tt.dropout_seed = static_cast<uint64_t>(t) + 1;  // as meta-training seeds each task's dropout
    tasks.push_back(tt);
  }
  auto step = [&] {
    MetaGradient g = meta_gradient(theta, Params(), arch, m, tasks);
    adam.step(theta, g.theta);
    if (dev.is_cuda()) theta.tensors()[0].cpu();  // synchronise
    return g.query_loss;
  };
  for (int i = 0; i < 2; ++i) step();
  std::vector<double> ms;
  double loss = 0;
  for (int i = 0; i < o.steps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    loss = step();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  const double med = ms[ms.size() / 2];
  // FLOPs of what is computed (model/pointnet.h forward_macs), with maml_reference.py's rule
  // for a step: forward+backward = 3 forwards, second order doubles the step.
  const double fwd = 2 * forward_macs(arch, o.points) * o.blocks * o.tasks;
  const double flops = (3 * fwd * o.inner_steps + 3 * fwd) * (o.order == 2 ? 2 : 1);
  std::printf(
      "pointmaml ms_per_step=%.1f min=%.1f max=%.1f gflop_per_step=%.1f gflops=%.1f peak_rss_mb=%.0f threads=%d "
      "device=%s points=%d tasks=%d blocks=%d order=%d inner_steps=%d width=%g precision=%s gemm=%s kernels=%s "
      "tasks_run=%s loss=%.4f\n",
      med, ms.front(), ms.back(), flops / 1e9, flops / 1e6 / med, peak_rss_mb(), at::get_num_threads(),
      o.device.c_str(), o.points, o.tasks, o.blocks, o.order, o.inner_steps, o.width, o.precision.c_str(),
      gemm_name().c_str(), fused_kernels_enabled() ? "fused" : "torch", o.tasks_run.c_str(), loss);
}

struct InferOpts {
  int64_t points_total = 1000000;
  int points = 4096, batch = 8, classes = 13;
  double width = 1.0;
  std::string device = "cpu";
  std::string precision = SegmentOptions().precision;
  std::string gemm = "onednn";
  int adapt_steps = 0, shots = 5;  // > 0: adapt on `shots` labelled blocks first (the construction-robot case)
};

void run_infer(const InferOpts& o) {
  set_torch_threads(cli::global().threads);
  select_gemm(o.gemm);
  const at::Device dev = parse_device(o.device);
  PointNetOptions arch;
  arch.classes = o.classes;
  arch.width = o.width;
  const Params p = init_pointnet(arch, 0).to(dev);
  // A room-sized cloud: 10 m × 10 m × 3 m, uniformly filled.
  Room room;
  room.name = "bench";
  Rng rng(1);
  room.xyz.resize(static_cast<size_t>(o.points_total) * 3);
  room.rgb.resize(static_cast<size_t>(o.points_total) * 3);
  for (int64_t i = 0; i < o.points_total; ++i) {
    room.xyz[static_cast<size_t>(i * 3)] = static_cast<float>(rng.uniform(0, 10));
    room.xyz[static_cast<size_t>(i * 3 + 1)] = static_cast<float>(rng.uniform(0, 10));
    room.xyz[static_cast<size_t>(i * 3 + 2)] = static_cast<float>(rng.uniform(0, 3));
    for (int d = 0; d < 3; ++d) room.rgb[static_cast<size_t>(i * 3 + d)] = static_cast<uint8_t>(rng.uniform_int(256));
  }
  SegmentOptions s;
  s.points = o.points;
  s.batch = o.batch;
  s.precision = o.precision;
  s.progress = false;
  segment_room(room, p, arch, nullptr, s, dev);  // warm-up
  // Adaptation on k labelled blocks of P points (SGD, full model), timed with the segmentation.
  double adapt_seconds = 0;
  Params phi = p;
  if (o.adapt_steps > 0) {
    at::manual_seed(0);
    const Batch support{at::rand({o.shots, o.points, kFeatureDim}).to(dev),
                        at::randint(0, o.classes, {o.shots, o.points}, at::kLong).to(dev)};
    const auto t0 = std::chrono::steady_clock::now();
    phi = adapt(p, arch, support, AdaptOptions{o.adapt_steps, 0.01});
    adapt_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  const Segmentation seg = segment_room(room, phi, arch, nullptr, s, dev);
  // FLOPs of what went through the network: every forwarded point, and each chunk's global part once.
  const double gflop = 2 *
                       (forward_macs(arch, static_cast<double>(seg.forwarded)) +
                        static_cast<double>(std::max<int64_t>(0, seg.chunks - 1)) * forward_macs(arch, 0)) /
                       1e9;
  std::printf(
      "pointmaml points_per_s=%.0f seconds=%.2f gflop=%.0f gflops=%.1f points_total=%lld labelled=%lld chunks=%lld "
      "points=%d "
      "batch=%d width=%g threads=%d device=%s precision=%s gemm=%s adapt_steps=%d shots=%d adapt_seconds=%.2f "
      "adapt_and_segment_seconds=%.2f peak_rss_mb=%.0f\n",
      static_cast<double>(o.points_total) / seg.seconds, seg.seconds, gflop, gflop / seg.seconds,
      static_cast<long long>(o.points_total), static_cast<long long>(seg.predicted + seg.filled),
      static_cast<long long>(seg.chunks), o.points, o.batch, o.width, at::get_num_threads(), o.device.c_str(),
      seg.precision.c_str(), gemm_name().c_str(), o.adapt_steps, o.shots, adapt_seconds, adapt_seconds + seg.seconds,
      peak_rss_mb());
}

void setup_meta(CLI::App& app) {
  auto o = std::make_shared<MetaOpts>();
  app.add_option("--points", o->points, "points per block")->capture_default_str();
  app.add_option("--tasks", o->tasks, "tasks per meta-batch")->capture_default_str();
  app.add_option("--blocks", o->blocks, "blocks in the support and in the query set")->capture_default_str();
  app.add_option("--classes", o->classes, "n-way + background")->capture_default_str();
  app.add_option("--width", o->width, "channel width multiplier")->capture_default_str();
  app.add_option("--order", o->order, "1 or 2")->capture_default_str()->check(CLI::IsMember({1, 2}));
  app.add_option("--inner-steps", o->inner_steps, "inner steps")->capture_default_str();
  app.add_option("--second-order-steps", o->second_order_steps, "differentiate only the last k inner steps (0: all)")
      ->capture_default_str();
  app.add_option("--steps", o->steps, "timed meta-steps after 2 warm-up steps")->capture_default_str();
  app.add_option("--device", o->device, "cpu or cuda")->capture_default_str();
  app.add_option("--precision", o->precision, "fp32, or bf16 (mixed: the segmentation head's GEMMs in bfloat16)")
      ->capture_default_str();
  app.add_option("--gemm", o->gemm, "onednn (oneDNN's sgemm where built with it) or torch (at::mm)")
      ->capture_default_str();
  app.add_option("--kernels", o->kernels,
                 "fused (batch norm + ReLU, block max and dropout as one pass each) or torch (LibTorch's own)")
      ->capture_default_str();
  app.add_option("--tasks-run", o->tasks_run,
                 "side-by-side (each task on its own thread, as meta-training runs them) or in-turn (one after "
                 "another, every thread on each)")
      ->capture_default_str();
  app.callback([o] { run_meta(*o); });
}

void setup_infer(CLI::App& app) {
  auto o = std::make_shared<InferOpts>();
  app.add_option("--points-total", o->points_total, "points in the scan")->capture_default_str();
  app.add_option("--points", o->points, "points per block chunk")->capture_default_str();
  app.add_option("--batch", o->batch, "chunks per forward")->capture_default_str();
  app.add_option("--classes", o->classes, "classes")->capture_default_str();
  app.add_option("--width", o->width, "channel width multiplier")->capture_default_str();
  app.add_option("--device", o->device, "cpu or cuda")->capture_default_str();
  app.add_option("--precision", o->precision, "auto, fp32 or bf16 (auto: bf16 on CPUs with AVX-512 BF16)")
      ->capture_default_str();
  app.add_option("--gemm", o->gemm, "onednn (oneDNN's sgemm where built with it) or torch (at::mm)")
      ->capture_default_str();
  app.add_option("--adapt-steps", o->adapt_steps,
                 "adapt first on --shots labelled blocks for this many SGD steps (0: no)")
      ->capture_default_str();
  app.add_option("--shots", o->shots, "labelled blocks for --adapt-steps")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.callback([o] { run_infer(*o); });
}

const pointmaml::cli::Registrar reg_meta("bench meta-step", "time one MAML meta-step (maml_reference.py's flags)",
                                         setup_meta);
const pointmaml::cli::Registrar reg_infer("bench infer",
                                          "whole-scan inference throughput (inference_reference.py's flags)",
                                          setup_infer);

}  // namespace
