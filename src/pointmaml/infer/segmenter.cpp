#include "pointmaml/infer/segmenter.h"

#include <c10/core/InferenceMode.h>
#include <fmt/format.h>
#include <nanoflann.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <memory>

#include "pointmaml/core/check.h"
#include "pointmaml/core/progress.h"
#include "pointmaml/core/rng.h"

namespace pointmaml {
namespace {

struct CloudAdaptor {
  const std::vector<float>& xyz;
  const std::vector<int64_t>& ids;
  size_t kdtree_get_point_count() const { return ids.size(); }
  float kdtree_get_pt(size_t i, size_t d) const { return xyz[static_cast<size_t>(ids[i]) * 3 + d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudAdaptor>, CloudAdaptor, 3>;

int64_t grid_count(double extent, double size, double stride) {
  if (extent <= size) return 1;
  return static_cast<int64_t>(std::ceil((extent - size) / stride - 1e-9)) + 1;
}

}  // namespace

void fill_from_neighbours(const std::vector<float>& xyz, const std::vector<uint8_t>& have, std::vector<int32_t>& label,
                          std::vector<float>& confidence) {
  std::vector<int64_t> ids;
  for (size_t i = 0; i < have.size(); ++i) {
    if (have[i] != 0) ids.push_back(static_cast<int64_t>(i));
  }
  if (ids.empty() || ids.size() == have.size()) return;
  CloudAdaptor cloud{xyz, ids};
  KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  for (size_t i = 0; i < have.size(); ++i) {
    if (have[i] != 0) continue;
    size_t nearest = 0;
    float dist = 0;
    nanoflann::KNNResultSet<float> result(1);
    result.init(&nearest, &dist);
    tree.findNeighbors(result, &xyz[i * 3], nanoflann::SearchParams());
    const size_t j = static_cast<size_t>(ids[nearest]);
    label[i] = label[j];
    confidence[i] = confidence[j];
  }
}

namespace {

// MemAvailable of /proc/meminfo in bytes, or 0 when unknown.
double available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kb = 0;
  std::string unit;
  while (in >> key >> kb >> unit) {
    if (key == "MemAvailable:") return kb * 1024.0;
  }
  return 0;
}

}  // namespace

double segment_memory_bytes(int64_t points, int64_t classes, const SegmentOptions& o) {
  const double overlap = std::ceil(o.block_size / o.stride);
  const double per_point = 4.0 * static_cast<double>(classes)  // probability sums
                           + 8.0 * overlap * overlap             // block memberships
                           + 4 + 4 + 1                           // label, confidence, seen
                           + 16;                                  // k-d tree of the fill (worst case)
  return per_point * static_cast<double>(points);
}

Segmentation segment_room(const Room& room, const Params& params, const PointNetOptions& arch, const Params* running,
                          const SegmentOptions& o, const at::Device& device) {
  {
    const double need = segment_memory_bytes(room.size(), arch.classes, o);
    const double have = o.max_memory_gb > 0 ? o.max_memory_gb * 1e9 : available_memory_bytes();
    PM_CHECK(have <= 0 || need <= have, "segment: ", room.name, " has ", room.size(), " points; labelling every one needs about ",
             fmt::format("{:.2f}", need / 1e9), " GB (", arch.classes, " class probabilities and ",
             std::ceil(o.block_size / o.stride) * std::ceil(o.block_size / o.stride), " block memberships per point), more than the ",
             fmt::format("{:.2f}", have / 1e9), " GB ", o.max_memory_gb > 0 ? "allowed (--max-memory-gb)" : "available",
             "; split the scan into parts, or use --stride equal to --block-size (one membership per point)");
  }
  PM_CHECK(o.block_size > 0 && o.stride > 0 && o.stride <= o.block_size, "segment: expected 0 < stride <= block size, got stride ",
           o.stride, " and block size ", o.block_size);
  PM_CHECK(o.points >= 1 && o.batch >= 1, "segment: expected points and batch >= 1");
  const auto start = std::chrono::steady_clock::now();
  Segmentation seg;
  const int64_t n = room.size();
  seg.label.assign(static_cast<size_t>(n), 0);
  seg.confidence.assign(static_cast<size_t>(n), 0.f);
  if (n == 0) return seg;
  const int64_t c = arch.classes;

  // Room coordinates with the minimum corner at 0 (what the blocks were trained on).
  float lo[3] = {room.xyz[0], room.xyz[1], room.xyz[2]}, hi[3] = {lo[0], lo[1], lo[2]};
  for (int64_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], room.xyz[static_cast<size_t>(i * 3 + d)]);
      hi[d] = std::max(hi[d], room.xyz[static_cast<size_t>(i * 3 + d)]);
    }
  }
  const float mx[3] = {std::max(hi[0] - lo[0], 1e-6f), std::max(hi[1] - lo[1], 1e-6f), std::max(hi[2] - lo[2], 1e-6f)};
  const int64_t gx = grid_count(hi[0] - lo[0], o.block_size, o.stride), gy = grid_count(hi[1] - lo[1], o.block_size, o.stride);

  // Points of each block (CSR): a point belongs to every block whose square contains it.
  auto range = [&](float v, int64_t g, int64_t& a, int64_t& b) {
    a = std::max<int64_t>(0, static_cast<int64_t>(std::floor((v - o.block_size) / o.stride)) + 1);
    b = std::min<int64_t>(g - 1, static_cast<int64_t>(std::floor(v / o.stride)));
    if (a > b) a = b = std::min<int64_t>(g - 1, std::max<int64_t>(0, a));
  };
  std::vector<int64_t> offsets(static_cast<size_t>(gx * gy + 1), 0);
  std::vector<int64_t> all_members;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int64_t> fill;
    if (pass == 1) {
      for (size_t k = 1; k < offsets.size(); ++k) offsets[k] += offsets[k - 1];
      fill.assign(offsets.begin(), offsets.end() - 1);
    }
    if (pass == 1) all_members.assign(static_cast<size_t>(offsets.back()), 0);
    for (int64_t i = 0; i < n; ++i) {
      int64_t ax, bx, ay, by;
      range(room.xyz[static_cast<size_t>(i * 3)] - lo[0], gx, ax, bx);
      range(room.xyz[static_cast<size_t>(i * 3 + 1)] - lo[1], gy, ay, by);
      for (int64_t x = ax; x <= bx; ++x) {
        for (int64_t y = ay; y <= by; ++y) {
          const size_t cell = static_cast<size_t>(x * gy + y);
          if (pass == 0) {
            ++offsets[cell + 1];
          } else {
            all_members[static_cast<size_t>(fill[cell]++)] = i;
          }
        }
      }
    }
  }

  // Chunks of P points: (block, first member, count).
  struct Chunk { int64_t cell, begin, count; };
  std::vector<Chunk> chunks;
  Rng rng = Rng::derive(o.seed, 0x5e6);
  for (int64_t cell = 0; cell < gx * gy; ++cell) {
    const int64_t b = offsets[static_cast<size_t>(cell)], e = offsets[static_cast<size_t>(cell + 1)];
    if (e - b < o.min_block_points) continue;
    for (int64_t i = e - b; i > 1; --i) std::swap(all_members[static_cast<size_t>(b + i - 1)], all_members[static_cast<size_t>(b + rng.uniform_int(i))]);
    for (int64_t s = b; s < e; s += o.points) chunks.push_back({cell, s, std::min<int64_t>(o.points, e - s)});
  }
  seg.chunks = static_cast<int64_t>(chunks.size());

  std::vector<float> prob(static_cast<size_t>(n * c), 0.f);
  std::vector<uint8_t> have(static_cast<size_t>(n), 0);
  Params run;
  ForwardOptions f;
  if (o.use_running_stats && running != nullptr && running->size() > 0) {
    run = *running;
    f.running = &run;
    f.use_running_stats = true;
  }
  c10::InferenceMode guard;
  const int64_t p = o.points;
  std::unique_ptr<ProgressBar> bar;
  if (o.progress) bar = std::make_unique<ProgressBar>(n, "segment", "pt");
  at::Tensor x = at::empty({o.batch, p, kFeatureDim}, at::kFloat);
  std::vector<int64_t> rows(static_cast<size_t>(o.batch * p));
  for (size_t first = 0; first < chunks.size(); first += static_cast<size_t>(o.batch)) {
    // Batch-statistics models need full batches: a short last batch is topped up with earlier
    // chunks whose outputs are not used again.
    const size_t real = std::min<size_t>(static_cast<size_t>(o.batch), chunks.size() - first);
    const size_t take = std::min<size_t>(static_cast<size_t>(o.batch), chunks.size());
    const size_t begin = first + real < take ? 0 : first + real - take;
    float* xd = x.data_ptr<float>();
    for (size_t k = 0; k < take; ++k) {
      const Chunk& ch = chunks[begin + k];
      const int64_t bx = ch.cell / gy, by = ch.cell % gy;
      const float cx = static_cast<float>(bx * o.stride + o.block_size / 2), cy = static_cast<float>(by * o.stride + o.block_size / 2);
      const float bx0 = static_cast<float>(bx * o.stride), by0 = static_cast<float>(by * o.stride);
      const int64_t cell_begin = offsets[static_cast<size_t>(ch.cell)], cell_n = offsets[static_cast<size_t>(ch.cell + 1)] - cell_begin;
      for (int64_t j = 0; j < p; ++j) {
        // Past the chunk's own points: repeats drawn from the whole block.
        const int64_t m = j < ch.count ? ch.begin + j : cell_begin + rng.uniform_int(cell_n);
        const int64_t i = all_members[static_cast<size_t>(m)];
        rows[k * static_cast<size_t>(p) + static_cast<size_t>(j)] = j < ch.count ? i : -1;
        const float px = room.xyz[static_cast<size_t>(i * 3)] - lo[0], py = room.xyz[static_cast<size_t>(i * 3 + 1)] - lo[1],
                    pz = room.xyz[static_cast<size_t>(i * 3 + 2)] - lo[2];
        float* fo = xd + (k * static_cast<size_t>(p) + static_cast<size_t>(j)) * kFeatureDim;
        if (o.features == FeatureMode::kPointNet) {
          fo[0] = px - cx;
          fo[1] = py - cy;
          fo[2] = pz;
        } else {
          fo[0] = (px - bx0) / static_cast<float>(o.block_size);
          fo[1] = (py - by0) / static_cast<float>(o.block_size);
          fo[2] = pz / mx[2];
        }
        for (int d = 0; d < 3; ++d) fo[3 + d] = room.has_rgb() ? room.rgb[static_cast<size_t>(i * 3 + d)] / 255.f : 0.f;
        fo[6] = px / mx[0];
        fo[7] = py / mx[1];
        fo[8] = pz / mx[2];
      }
    }
    const at::Tensor in = x.narrow(0, 0, static_cast<int64_t>(take)).to(device);
    const at::Tensor out = at::softmax(forward(params, arch, in, f).logits, -1).to(at::kCPU).contiguous();
    const float* od = out.data_ptr<float>();
    int64_t done = 0;
    for (size_t k = take - real; k < take; ++k) {
      for (int64_t j = 0; j < p; ++j) {
        const int64_t i = rows[k * static_cast<size_t>(p) + static_cast<size_t>(j)];
        if (i < 0) continue;
        const float* src = od + (k * static_cast<size_t>(p) + static_cast<size_t>(j)) * static_cast<size_t>(c);
        float* dst = prob.data() + i * c;
        for (int64_t q = 0; q < c; ++q) dst[q] += src[q];
        if (have[static_cast<size_t>(i)] == 0) ++done;
        have[static_cast<size_t>(i)] = 1;
      }
    }
    if (bar) bar->advance(done);
  }
  for (int64_t i = 0; i < n; ++i) {
    if (have[static_cast<size_t>(i)] == 0) continue;
    const float* pr = prob.data() + i * c;
    const int64_t best = std::max_element(pr, pr + c) - pr;
    float sum = 0;
    for (int64_t q = 0; q < c; ++q) sum += pr[q];
    seg.label[static_cast<size_t>(i)] = static_cast<int32_t>(best);
    seg.confidence[static_cast<size_t>(i)] = sum > 0 ? pr[best] / sum : 0.f;
    ++seg.predicted;
  }
  seg.filled = n - seg.predicted;
  if (seg.predicted == 0) {
    // Not one block was large enough: run the whole scan as one block rather than give nothing.
    SegmentOptions whole = o;
    whole.min_block_points = 1;
    whole.block_size = whole.stride = std::max<double>(mx[0], mx[1]) + 1.0;
    PM_CHECK(o.min_block_points > 1, "segment: no point could be predicted");
    return segment_room(room, params, arch, running, whole, device);
  }
  fill_from_neighbours(room.xyz, have, seg.label, seg.confidence);
  if (bar) {
    bar->advance(seg.filled);
    bar->finish();
  }
  seg.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return seg;
}

}  // namespace pointmaml
