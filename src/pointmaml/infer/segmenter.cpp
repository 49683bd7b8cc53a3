#include "pointmaml/infer/segmenter.h"

#include <c10/core/InferenceMode.h>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <nanoflann.hpp>

#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/core/progress.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/data/block_features.h"
#include "pointmaml/data/local_geometry.h"
#include "pointmaml/model/folded_pointnet.h"

namespace pointmaml {
namespace {

struct CloudAdaptor {
  const std::vector<float>& xyz;
  const std::vector<int64_t>& ids;
  size_t kdtree_get_point_count() const { return ids.size(); }
  float kdtree_get_pt(size_t i, size_t d) const { return xyz[static_cast<size_t>(ids[i]) * 3 + d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudAdaptor>, CloudAdaptor, 3>;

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

double segment_memory_bytes(int64_t points, int64_t window_points, int64_t classes, const SegmentOptions& o) {
  const double overlap = std::ceil(o.block_size / o.stride) + 1;
  const double per_point = 4            // sweep order
                           + 4 + 4 + 1  // label, confidence, predicted
                           + 16         // k-d tree of the fill (worst case)
                           + (o.features == FeatureMode::kGeometry ? kLocalGeometryBytesPerPoint : 0.0);
  const double per_window_point = 4.0 * static_cast<double>(classes)  // class sums
                                  + 8.0 * overlap                     // block memberships in the column
                                  + 4.0 * static_cast<double>(classes) / std::max(1.0, overlap);  // outputs of a batch
  return per_point * static_cast<double>(points) + per_window_point * static_cast<double>(window_points);
}

namespace {

// Where blocks lie (data/block_features.h, as the blocker that made the training blocks).
struct Grid {
  double size = 1, stride = 1;
  int64_t gx = 1, gy = 1;
  RoomFrame frame;
  const float* geometry = nullptr;  // the room's local geometry when the features read it
  std::vector<float> own_geometry;  // its storage when segment_room computed it

  // Block indices [a, b] along one axis (g blocks) whose closed span holds room coordinate v.
  void range(double v, int64_t g, int64_t& a, int64_t& b) const {
    blocks_holding(v, size, stride, g, a, b);
    if (a > b) a = b = std::min<int64_t>(g - 1, std::max<int64_t>(0, a));  // never on block_count's grid
  }
  void x_range(const Room& r, int64_t i, int64_t& a, int64_t& b) const {
    range(static_cast<double>(r.xyz[static_cast<size_t>(i * 3)]) - frame.lo[0], gx, a, b);
  }
  void y_range(const Room& r, int64_t i, int64_t& a, int64_t& b) const {
    range(static_cast<double>(r.xyz[static_cast<size_t>(i * 3 + 1)]) - frame.lo[1], gy, a, b);
  }
};

Grid make_grid(const Room& room, const SegmentOptions& o) {
  Grid g;
  g.size = o.block_size;
  g.stride = o.stride;
  g.frame = room_frame(room);
  g.gx = block_count(g.frame.extent[0], o.block_size, o.stride);
  g.gy = block_count(g.frame.extent[1], o.block_size, o.stride);
  return g;
}

// An order of points that does not depend on their order in the file: by x, y, z, then colour
// (exact duplicates are interchangeable: the same features). Random choices made from a list in this
// order (the statistics batch, the chunks of a large block) give every point the same label
// whatever the input order.
struct SpatialOrder {
  const Room& room;
  bool operator()(int64_t a, int64_t b) const {
    const float* pa = &room.xyz[static_cast<size_t>(3 * a)];
    const float* pb = &room.xyz[static_cast<size_t>(3 * b)];
    for (int d = 0; d < 3; ++d)
      if (pa[d] != pb[d]) return pa[d] < pb[d];
    if (room.has_rgb())
      for (int d = 0; d < 3; ++d) {
        const uint8_t ca = room.rgb[static_cast<size_t>(3 * a + d)], cb = room.rgb[static_cast<size_t>(3 * b + d)];
        if (ca != cb) return ca < cb;
      }
    return false;
  }
};

// The 9 features of points `ids` of block (bx, by): data/block_features.h. out: [count, 9].
void chunk_features(const Room& room, const Grid& g, const SegmentOptions& o, int64_t bx, int64_t by,
                    const int64_t* ids, int64_t count, float* out) {
  block_features(room, g.frame, o.features, g.size, g.stride, bx, by, ids, count, g.geometry, out);
  if (o.on_chunk) o.on_chunk(bx, by, ids, count, out);
}

// The blocks a batch-norm model takes its statistics from: one batch of `batch` blocks of P points
// drawn across the scan (distinct blocks while there are enough; points with replacement in small
// blocks), [batch, P, 9] on `device`.
at::Tensor statistics_blocks(const Room& room, const Grid& g, const SegmentOptions& o, const at::Device& device) {
  std::vector<int64_t> count(static_cast<size_t>(g.gx * g.gy), 0);
  for (int64_t i = 0; i < room.size(); ++i) {
    int64_t ax, bx, ay, by;
    g.x_range(room, i, ax, bx);
    g.y_range(room, i, ay, by);
    for (int64_t x = ax; x <= bx; ++x) {
      for (int64_t y = ay; y <= by; ++y) ++count[static_cast<size_t>(x * g.gy + y)];
    }
  }
  std::vector<int64_t> cells;
  for (size_t c = 0; c < count.size(); ++c) {
    if (count[c] >= std::max(o.min_block_points, 1)) cells.push_back(static_cast<int64_t>(c));
  }
  PM_CHECK(!cells.empty(), "segment: no block has points");
  Rng rng = Rng::derive(o.seed, 0x57a7);
  const int64_t b = std::max(2, o.batch);  // batch norm of the per-block layers needs two blocks
  std::vector<int64_t> chosen =
      rng.choose(static_cast<int64_t>(cells.size()), std::min<int64_t>(b, static_cast<int64_t>(cells.size())));
  for (size_t k = 0; chosen.size() < static_cast<size_t>(b); ++k) chosen.push_back(chosen[k]);  // few blocks: again
  std::vector<int64_t> slot(count.size(), -1);
  std::vector<std::vector<int64_t>> members(chosen.size());
  for (size_t k = 0; k < chosen.size(); ++k) {
    if (slot[static_cast<size_t>(cells[static_cast<size_t>(chosen[k])])] < 0)
      slot[static_cast<size_t>(cells[static_cast<size_t>(chosen[k])])] = static_cast<int64_t>(k);
  }
  for (int64_t i = 0; i < room.size(); ++i) {
    int64_t ax, bx, ay, by;
    g.x_range(room, i, ax, bx);
    g.y_range(room, i, ay, by);
    for (int64_t x = ax; x <= bx; ++x) {
      for (int64_t y = ay; y <= by; ++y) {
        const int64_t s = slot[static_cast<size_t>(x * g.gy + y)];
        if (s >= 0) members[static_cast<size_t>(s)].push_back(i);
      }
    }
  }
  for (auto& m : members) std::stable_sort(m.begin(), m.end(), SpatialOrder{room});
  const int64_t p = o.points;
  at::Tensor x = at::empty({b, p, kFeatureDim}, at::kFloat);
  std::vector<int64_t> ids(static_cast<size_t>(p));
  for (int64_t k = 0; k < b; ++k) {
    const int64_t cell = cells[static_cast<size_t>(chosen[static_cast<size_t>(k)])];
    const std::vector<int64_t>& m = members[static_cast<size_t>(slot[static_cast<size_t>(cell)])];
    const int64_t n = static_cast<int64_t>(m.size());
    if (n >= p) {
      const std::vector<int64_t> pick = rng.choose(n, p);
      for (int64_t j = 0; j < p; ++j)
        ids[static_cast<size_t>(j)] = m[static_cast<size_t>(pick[static_cast<size_t>(j)])];
    } else {
      for (int64_t j = 0; j < p; ++j)
        ids[static_cast<size_t>(j)] = m[static_cast<size_t>(j < n ? j : rng.uniform_int(n))];
    }
    block_features(room, g.frame, o.features, g.size, g.stride, cell / g.gy, cell % g.gy, ids.data(), p, g.geometry,
                   x.data_ptr<float>() + k * p * kFeatureDim);
  }
  return x.to(device);
}

// The network as segmentation runs it: folded (fixed statistics) when it can be, else forward()
// one block at a time (per-block norms give the same result whatever the batch).
class Network {
 public:
  Network(const Room& room, const Grid& g, const Params& params, const PointNetOptions& arch, const Params* running,
          const SegmentOptions& o, const at::Device& device)
      : arch_(arch), device_(device) {
    members_.push_back({&params, running});
    members_.insert(members_.end(), o.ensemble.begin(), o.ensemble.end());
    if (!can_fold(arch)) {
      precision_ = "fp32";
      return;
    }
    const Precision prec = parse_precision(o.precision, device);
    if (prec == Precision::kBFloat16 && device.is_cpu() && !cpu_has_fast_bf16()) {
      log::warn(
          "segment: bf16 on a CPU without AVX-512 BF16 runs emulated and is slower than fp32; --precision auto picks "
          "fp32 here");
    }
    precision_ = precision_name(prec);
    folded_ = true;
    at::Tensor blocks;  // the scan's blocks for batch statistics, drawn once for every member
    for (const SegmentOptions::Member& member : members_) {
      const Params& m = *member.params;
      if (arch.norm == Norm::kNone) {
        nets_.push_back(fold_pointnet(m, arch, nullptr, prec));
      } else if (o.use_running_stats && member.running != nullptr && member.running->size() > 0) {
        nets_.push_back(fold_pointnet(m, arch, member.running, prec));
      } else {
        if (!blocks.defined()) blocks = statistics_blocks(room, g, o, device);
        const Params stats = batch_statistics(m, arch, blocks);
        nets_.push_back(fold_pointnet(m, arch, &stats, prec));
      }
    }
  }

  // rows: [R, 9] float on the CPU, blocks laid end to end → class probabilities [R, C] on the CPU.
  at::Tensor probabilities(const at::Tensor& rows, const std::vector<int64_t>& lengths) const {
    const at::Tensor in = rows.to(device_);
    at::Tensor sum;
    for (size_t k = 0; k < members_.size(); ++k) {
      at::Tensor logits;
      if (folded_) {
        logits = folded_logits(nets_[k], in, lengths);
      } else {
        std::vector<at::Tensor> parts;
        int64_t at_row = 0;
        for (const int64_t n : lengths) {
          parts.push_back(forward(*members_[k].params, arch_, in.narrow(0, at_row, n).view({1, n, arch_.in_dim}))
                              .logits.view({n, -1}));
          at_row += n;
        }
        logits = at::cat(parts);
      }
      const at::Tensor p = at::softmax(logits.to(at::kFloat), 1);
      sum = sum.defined() ? sum + p : p;
    }
    if (members_.size() > 1) sum = sum / static_cast<double>(members_.size());
    return sum.to(at::kCPU).contiguous();
  }
  const std::string& precision() const { return precision_; }

 private:
  std::vector<SegmentOptions::Member> members_;  // the network, then the ensemble's others
  const PointNetOptions& arch_;
  at::Device device_;
  bool folded_ = false;
  std::vector<FoldedPointNet> nets_;  // one per member
  std::string precision_;
};

// Sweep order: points sorted by the last block column that holds them, so that after column x
// every point of col_begin[x] .. col_begin[x+1] is final.
struct SweepOrder {
  std::vector<int64_t> col_begin;  // [gx + 1]
  std::vector<int32_t> order;      // sweep position → point
  int64_t span = 0;                // columns that can hold one point: the open window while sweeping

  int64_t window_end(int64_t x, int64_t gx) const { return col_begin[static_cast<size_t>(std::min(gx, x + span))]; }
};

SweepOrder sweep_order(const Room& room, const Grid& g, const SegmentOptions& o) {
  const int64_t n = room.size();
  SweepOrder sw;
  sw.col_begin.assign(static_cast<size_t>(g.gx + 1), 0);
  for (int64_t i = 0; i < n; ++i) {
    int64_t a, b;
    g.x_range(room, i, a, b);
    ++sw.col_begin[static_cast<size_t>(b + 1)];
  }
  for (size_t k = 1; k < sw.col_begin.size(); ++k) sw.col_begin[k] += sw.col_begin[k - 1];
  sw.order.resize(static_cast<size_t>(n));
  std::vector<int64_t> next(sw.col_begin.begin(), sw.col_begin.end() - 1);
  for (int64_t i = 0; i < n; ++i) {
    int64_t a, b;
    g.x_range(room, i, a, b);
    sw.order[static_cast<size_t>(next[static_cast<size_t>(b)]++)] = static_cast<int32_t>(i);
  }
  sw.span = static_cast<int64_t>(std::ceil(o.block_size / o.stride - 1e-9)) + 1;
  return sw;
}

// Error before any work when the class sums of the widest window would not fit in memory.
void check_memory(const Room& room, const Grid& g, const SweepOrder& sw, const SegmentOptions& o, int64_t c) {
  int64_t window_max = 0;
  for (int64_t x = 0; x < g.gx; ++x)
    window_max = std::max(window_max, sw.window_end(x, g.gx) - sw.col_begin[static_cast<size_t>(x)]);
  const int64_t n = room.size();
  const double need = segment_memory_bytes(n, window_max, c, o);
  const double have = o.max_memory_gb > 0 ? o.max_memory_gb * 1e9 : available_memory_bytes();
  PM_CHECK(have <= 0 || need <= have, "segment: ", room.name, " has ", n, " points; labelling every one needs about ",
           fmt::format("{:.2f}", need / 1e9), " GB (", window_max, " points in the widest window of ", sw.span,
           " block columns hold ", c, " class sums each), more than the ", fmt::format("{:.2f}", have / 1e9), " GB ",
           o.max_memory_gb > 0 ? "allowed (--max-memory-gb)" : "available",
           "; split the scan into parts, or use --stride equal to --block-size (fewer open columns)");
}

// The sweep over block columns: each column's blocks are cut into chunks of at most P points,
// run through the network in batches, their probabilities summed per point; after column x the
// points whose last column it was get their label.
class ColumnSweep {
 public:
  ColumnSweep(const Room& room, const Grid& g, const SweepOrder& sw, const Network& net, const SegmentOptions& o,
              int64_t classes, Segmentation& seg)
      : room_(room),
        g_(g),
        sw_(sw),
        net_(net),
        o_(o),
        c_(classes),
        seg_(seg),
        have_(static_cast<size_t>(room.size()), 0),
        member_begin_(static_cast<size_t>(g.gy + 1)) {}

  // Column bx; returns the points whose labels it made final.
  int64_t column(int64_t bx) {
    const int64_t wb = sw_.col_begin[static_cast<size_t>(bx)], we = sw_.window_end(bx, g_.gx);
    if (static_cast<int64_t>(sums_.size()) < (we - base_) * c_)
      sums_.resize(static_cast<size_t>((we - base_) * c_), 0.f);
    gather_members(bx, wb, we);
    queue_blocks(bx);
    flush(bx);
    return finalise(bx, wb);
  }
  const std::vector<uint8_t>& have() const { return have_; }

 private:
  struct Chunk {
    int64_t by, begin, count;  // points members_[begin .. begin+count) of block (x, by)
  };

  // Points of each block (bx, y): window points whose x-span holds column bx (two passes: count, place).
  void gather_members(int64_t bx, int64_t wb, int64_t we) {
    std::fill(member_begin_.begin(), member_begin_.end(), 0);
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<int64_t> next;
      if (pass == 1) {
        for (size_t k = 1; k < member_begin_.size(); ++k) member_begin_[k] += member_begin_[k - 1];
        next.assign(member_begin_.begin(), member_begin_.end() - 1);
        members_.resize(static_cast<size_t>(member_begin_.back()));
      }
      for (int64_t q = wb; q < we; ++q) {
        const int64_t i = sw_.order[static_cast<size_t>(q)];
        int64_t ax, bx2, ay, by;
        g_.x_range(room_, i, ax, bx2);
        if (ax > bx) continue;
        g_.y_range(room_, i, ay, by);
        for (int64_t y = ay; y <= by; ++y) {
          if (pass == 0) {
            ++member_begin_[static_cast<size_t>(y + 1)];
          } else {
            members_[static_cast<size_t>(next[static_cast<size_t>(y)]++)] = q;
          }
        }
      }
    }
  }

  // Each block of the column in a seeded random order (from a spatial order, so that the result
  // does not depend on the file's order), cut into chunks of nearly equal size, none above P;
  // a batch runs whenever the queued rows reach batch × P.
  void queue_blocks(int64_t bx) {
    const int64_t row_budget = static_cast<int64_t>(o_.batch) * o_.points;
    int64_t pending_rows = 0;
    for (int64_t by = 0; by < g_.gy; ++by) {
      const int64_t b = member_begin_[static_cast<size_t>(by)], cnt = member_begin_[static_cast<size_t>(by + 1)] - b;
      if (cnt < o_.min_block_points || cnt == 0) continue;
      Rng rng = Rng::derive(o_.seed, static_cast<uint64_t>(bx * g_.gy + by));
      const SpatialOrder by_point{room_};
      std::stable_sort(members_.begin() + b, members_.begin() + b + cnt, [&](int64_t qa, int64_t qb) {
        return by_point(sw_.order[static_cast<size_t>(qa)], sw_.order[static_cast<size_t>(qb)]);
      });
      for (int64_t i = cnt; i > 1; --i)
        std::swap(members_[static_cast<size_t>(b + i - 1)], members_[static_cast<size_t>(b + rng.uniform_int(i))]);
      const int64_t k = (cnt + o_.points - 1) / o_.points;
      for (int64_t j = 0; j < k; ++j) {
        const int64_t s = cnt * j / k, e = cnt * (j + 1) / k;
        pending_.push_back({by, b + s, e - s});
        pending_rows += e - s;
        if (pending_rows >= row_budget) {
          flush(bx);
          pending_rows = 0;
        }
      }
    }
  }

  // Runs the queued chunks through the network and adds their probabilities to the points' sums.
  void flush(int64_t bx) {
    if (pending_.empty()) return;
    int64_t rows = 0;
    std::vector<int64_t> lengths;
    for (const Chunk& ch : pending_) {
      rows += ch.count;
      lengths.push_back(ch.count);
    }
    at::Tensor x = at::empty({rows, kFeatureDim}, at::kFloat);
    int64_t at_row = 0;
    for (const Chunk& ch : pending_) {
      ids_.resize(static_cast<size_t>(ch.count));
      for (int64_t j = 0; j < ch.count; ++j)
        ids_[static_cast<size_t>(j)] = sw_.order[static_cast<size_t>(members_[static_cast<size_t>(ch.begin + j)])];
      chunk_features(room_, g_, o_, bx, ch.by, ids_.data(), ch.count, x.data_ptr<float>() + at_row * kFeatureDim);
      at_row += ch.count;
    }
    const at::Tensor prob = net_.probabilities(x, lengths);
    const float* pd = prob.data_ptr<float>();
    at_row = 0;
    for (const Chunk& ch : pending_) {
      for (int64_t j = 0; j < ch.count; ++j, ++at_row) {
        float* dst = sums_.data() + (members_[static_cast<size_t>(ch.begin + j)] - base_) * c_;
        const float* src = pd + at_row * c_;
        for (int64_t q = 0; q < c_; ++q) dst[q] += src[q];
      }
    }
    seg_.chunks += static_cast<int64_t>(pending_.size());
    seg_.forwarded += rows;
    pending_.clear();
  }

  // Column bx was the last for the points wb .. col_begin[bx+1]: their labels are final.
  int64_t finalise(int64_t bx, int64_t wb) {
    const int64_t fe = sw_.col_begin[static_cast<size_t>(bx + 1)];
    for (int64_t q = wb; q < fe; ++q) {
      float* pr = sums_.data() + (q - base_) * c_;
      float sum = 0;
      for (int64_t k = 0; k < c_; ++k) sum += pr[k];
      if (sum <= 0) continue;
      const size_t i = static_cast<size_t>(sw_.order[static_cast<size_t>(q)]);
      if (o_.adjust_point || o_.on_point) {
        for (int64_t k = 0; k < c_; ++k) pr[k] /= sum;
        sum = 1;
      }
      if (o_.adjust_point) o_.adjust_point(static_cast<int64_t>(i), pr);
      if (o_.on_point) o_.on_point(static_cast<int64_t>(i), pr);
      if (!label_point(pr, c_, sum, o_.class_weights, seg_.label[i], seg_.confidence[i])) continue;
      have_[i] = 1;
      ++seg_.predicted;
    }
    sums_.erase(sums_.begin(), sums_.begin() + (fe - base_) * c_);
    base_ = fe;
    return fe - wb;
  }

  const Room& room_;
  const Grid& g_;
  const SweepOrder& sw_;
  const Network& net_;
  const SegmentOptions& o_;
  const int64_t c_;
  Segmentation& seg_;
  std::vector<uint8_t> have_;
  std::vector<float> sums_;  // [window points, C] class sums; row 0 is sweep position base_
  int64_t base_ = 0;
  std::vector<int64_t> members_;  // sweep positions of the points of each block of the column
  std::vector<int64_t> member_begin_;
  std::vector<Chunk> pending_;
  std::vector<int64_t> ids_;
};

}  // namespace

bool label_point(float* pr, int64_t classes, float sum, const std::vector<float>& class_weights, int32_t& label,
                 float& confidence) {
  if (!class_weights.empty()) {
    sum = 0;
    for (int64_t k = 0; k < classes; ++k) sum += pr[k] *= class_weights[static_cast<size_t>(k)];
  }
  if (!(sum > 0)) return false;
  const int64_t best = std::max_element(pr, pr + classes) - pr;
  label = static_cast<int32_t>(best);
  confidence = pr[best] / sum;
  return true;
}

Segmentation segment_room(const Room& room, const Params& params, const PointNetOptions& arch, const Params* running,
                          const SegmentOptions& o, const at::Device& device) {
  PM_CHECK(o.block_size > 0 && o.stride > 0 && o.stride <= o.block_size,
           "segment: expected 0 < stride <= block size, got stride ", o.stride, " and block size ", o.block_size);
  PM_CHECK(o.points >= 1 && o.batch >= 1, "segment: expected points and batch >= 1");
  PM_CHECK(o.class_weights.empty() || static_cast<int64_t>(o.class_weights.size()) == arch.classes,
           "segment: expected one class weight per head class (", arch.classes, "), got ", o.class_weights.size());
  const auto start = std::chrono::steady_clock::now();
  Segmentation seg;
  const int64_t n = room.size();
  seg.label.assign(static_cast<size_t>(n), 0);
  seg.confidence.assign(static_cast<size_t>(n), 0.f);
  if (n == 0) return seg;
  PM_CHECK(n < std::numeric_limits<int32_t>::max(), "segment: ", room.name, " has ", n,
           " points; expected fewer than 2^31: split the scan");
  Grid g = make_grid(room, o);
  const SweepOrder sw = sweep_order(room, g, o);
  check_memory(room, g, sw, o, arch.classes);
  g.geometry =
      geometry_for(room, o.features, o.geometry_cache, g.own_geometry);  // after the memory check: it counts this

  const Network net(room, g, params, arch, running, o, device);
  seg.precision = net.precision();
  c10::InferenceMode guard;
  std::unique_ptr<ProgressBar> bar;
  if (o.progress) bar = std::make_unique<ProgressBar>(n, "segment", "pt");
  ColumnSweep sweep(room, g, sw, net, o, arch.classes, seg);
  for (int64_t bx = 0; bx < g.gx; ++bx) {
    const int64_t done = sweep.column(bx);
    if (bar) bar->advance(done);
  }
  seg.filled = n - seg.predicted;
  if (seg.predicted == 0) {
    // Not one block was large enough: run the whole scan as one block rather than give nothing.
    PM_CHECK(o.min_block_points > 1, "segment: no point could be predicted");
    SegmentOptions whole = o;
    whole.min_block_points = 1;
    whole.progress = false;
    whole.block_size = whole.stride = std::max(g.frame.extent[0], g.frame.extent[1]) + 1.0;
    return segment_room(room, params, arch, running, whole, device);
  }
  fill_from_neighbours(room.xyz, sweep.have(), seg.label, seg.confidence);
  if (bar) bar->finish();
  seg.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return seg;
}

}  // namespace pointmaml
