#include "pointmaml/data/block_choice.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "pointmaml/core/check.h"
#include "pointmaml/data/block_features.h"
#include "pointmaml/data/local_geometry.h"
#include "pointmaml/data/point_descriptors.h"

namespace pointmaml {
namespace {

constexpr int kHeightSlices = 8;
// Height above the block's own ground (its 5th-percentile z), in metres: the same on a floor, a
// street and a forest plot, where the scan's height slices are not (a facade or a tree sets them).
constexpr double kLocalHeightEdges[] = {0.2, 0.5, 1.0, 2.0, 4.0};
constexpr int kLocalHeightBins = 6;
constexpr double kMinSpread = 0.02;
constexpr double kTypeCovered = 0.25;  // of a block's sampled points
constexpr int kBlockDescriptorDim = kHeightSlices + 1 + 6 + 2 * kGeometryDim + kLocalHeightBins;

// linearity, planarity, |n_z| of each sampled point of `blocks`: [B·P, 3]. Geometry-feature blocks
// carry them in channels 6..8; otherwise they are computed from the room.
std::vector<float> sampled_geometry(const BlockSet& blocks, const Room& room) {
  const size_t rows = blocks.point_index.size();
  std::vector<float> out(rows * kGeometryDim);
  if (blocks.features == FeatureMode::kGeometry && blocks.data.size() == rows * kFeatureDim) {
    for (size_t r = 0; r < rows; ++r)
      for (int c = 0; c < kGeometryDim; ++c) out[r * kGeometryDim + c] = blocks.data[r * kFeatureDim + 6 + c];
    return out;
  }
  const std::vector<float> g = local_geometry(room);
  for (size_t r = 0; r < rows; ++r)
    for (int c = 0; c < kGeometryDim; ++c)
      out[r * kGeometryDim + c] = g[static_cast<size_t>(blocks.point_index[r]) * kGeometryDim + c];
  return out;
}

// k-means of `rows` points of `x` ([N, D], standardised) into `k` centres (k-means++ seeding, a
// fixed seed: the same scan gives the same types); at most kMeansSample points are clustered.
constexpr int64_t kMeansSample = 20000;
constexpr int kMeansIterations = 20;

std::vector<float> kmeans_centres(const std::vector<float>& x, int64_t n, int dim, int k) {
  std::mt19937_64 rng(0x7e57ab1e);
  const int64_t step = std::max<int64_t>(1, n / kMeansSample);
  std::vector<int64_t> sample;
  for (int64_t i = 0; i < n; i += step) sample.push_back(i);
  const auto d2 = [&](int64_t i, const float* c) {
    double s = 0;
    for (int j = 0; j < dim; ++j)
      s += (x[static_cast<size_t>(i * dim + j)] - c[j]) * (x[static_cast<size_t>(i * dim + j)] - c[j]);
    return s;
  };
  std::vector<float> centres;
  const int64_t first = sample[std::uniform_int_distribution<size_t>(0, sample.size() - 1)(rng)];
  centres.insert(centres.end(), x.begin() + first * dim, x.begin() + (first + 1) * dim);
  std::vector<double> near(sample.size(), std::numeric_limits<double>::max());
  while (static_cast<int>(centres.size() / static_cast<size_t>(dim)) < k) {
    const float* last = centres.data() + centres.size() - static_cast<size_t>(dim);
    double total = 0;
    for (size_t s = 0; s < sample.size(); ++s) total += near[s] = std::min(near[s], d2(sample[s], last));
    if (total <= 0) break;  // fewer distinct points than types
    double r = std::uniform_real_distribution<double>(0, total)(rng);
    size_t pick = 0;
    while (pick + 1 < sample.size() && (r -= near[pick]) > 0) ++pick;
    centres.insert(centres.end(), x.begin() + sample[pick] * dim, x.begin() + (sample[pick] + 1) * dim);
  }
  const int types = static_cast<int>(centres.size() / static_cast<size_t>(dim));
  std::vector<double> sum(centres.size());
  std::vector<int64_t> count(static_cast<size_t>(types));
  for (int it = 0; it < kMeansIterations; ++it) {
    std::fill(sum.begin(), sum.end(), 0.0);
    std::fill(count.begin(), count.end(), 0);
    for (const int64_t i : sample) {
      int best = 0;
      double bd = std::numeric_limits<double>::max();
      for (int c = 0; c < types; ++c) {
        const double d = d2(i, centres.data() + c * dim);
        if (d < bd) bd = d, best = c;
      }
      ++count[static_cast<size_t>(best)];
      for (int j = 0; j < dim; ++j) sum[static_cast<size_t>(best * dim + j)] += x[static_cast<size_t>(i * dim + j)];
    }
    for (int c = 0; c < types; ++c)
      if (count[static_cast<size_t>(c)] > 0)
        for (int j = 0; j < dim; ++j)
          centres[static_cast<size_t>(c * dim + j)] = static_cast<float>(
              sum[static_cast<size_t>(c * dim + j)] / static_cast<double>(count[static_cast<size_t>(c)]));
  }
  return centres;
}

// The mean and spread of each of the `dim` columns of `x` ([n, dim]).
struct ColumnScale {
  std::vector<double> mean, spread;
};
ColumnScale column_scale(const std::vector<float>& x, int dim) {
  const int64_t n = static_cast<int64_t>(x.size()) / dim;
  ColumnScale c{std::vector<double>(static_cast<size_t>(dim), 0.0), std::vector<double>(static_cast<size_t>(dim), 0.0)};
  for (int64_t i = 0; i < n; ++i)
    for (int j = 0; j < dim; ++j) c.mean[static_cast<size_t>(j)] += x[static_cast<size_t>(i * dim + j)];
  for (double& m : c.mean) m /= static_cast<double>(std::max<int64_t>(1, n));
  for (int64_t i = 0; i < n; ++i)
    for (int j = 0; j < dim; ++j) {
      const double e = x[static_cast<size_t>(i * dim + j)] - c.mean[static_cast<size_t>(j)];
      c.spread[static_cast<size_t>(j)] += e * e;
    }
  for (double& s : c.spread) s = std::sqrt(s / static_cast<double>(std::max<int64_t>(1, n)));
  return c;
}

// Standardises the columns of `x` ([n, dim]) by `c` (constant columns become 0).
void standardise(std::vector<float>& x, int dim, const ColumnScale& c) {
  for (size_t i = 0; i < x.size(); ++i) {
    const size_t j = i % static_cast<size_t>(dim);
    x[i] = c.spread[j] > 1e-9 ? static_cast<float>((x[i] - c.mean[j]) / c.spread[j]) : 0.0f;
  }
}

// The index of the centre (of `centres`, [k, dim]) nearest to row i of x.
int nearest_centre(const std::vector<float>& x, int64_t i, const std::vector<float>& centres, int dim) {
  const int k = static_cast<int>(centres.size() / static_cast<size_t>(dim));
  int best = 0;
  double bd = std::numeric_limits<double>::max();
  for (int c = 0; c < k; ++c) {
    double d = 0;
    for (int j = 0; j < dim; ++j) {
      const double e = x[static_cast<size_t>(i * dim + j)] - centres[static_cast<size_t>(c * dim + j)];
      d += e * e;
    }
    if (d < bd) bd = d, best = c;
  }
  return best;
}

// Each block's distinct sampled rows, sorted.
std::vector<int64_t> block_rows(const BlockSet& blocks, int64_t b) {
  const int64_t P = blocks.points;
  std::vector<int64_t> own(blocks.point_index.begin() + b * P, blocks.point_index.begin() + (b + 1) * P);
  std::sort(own.begin(), own.end());
  own.erase(std::unique(own.begin(), own.end()), own.end());
  return own;
}

}  // namespace

ScanTypes scan_point_types(const BlockSet& candidates, const std::vector<float>& support_descriptors,
                           const std::vector<float>& scan_descriptors, int types) {
  const int dim = kDescriptorDim;
  const int64_t P = candidates.points, B = candidates.size();
  PM_CHECK(candidates.point_index.size() == static_cast<size_t>(B * P),
           "scan_point_types: expected the blocks' point rows");
  PM_CHECK(types >= 1 && !scan_descriptors.empty() && scan_descriptors.size() % dim == 0 &&
               support_descriptors.size() % dim == 0,
           "scan_point_types: expected descriptors of ", dim, " values a point and at least one type");
  const int64_t n_support = static_cast<int64_t>(support_descriptors.size()) / dim;
  const ColumnScale scale = column_scale(scan_descriptors, dim);
  // The scan's shares from the rows kmeans_centres would sample (at most about kMeansSample,
  // spread evenly: a whole scan's descriptors are not copied); the types from those rows and as
  // many of the support scan's, both standardised by the scan's: a kind of point that the two scans
  // describe a little apart is one type, not a type of the scan that lies on another class of the
  // support (Oakland's tile 4's cars lay on tile 3's facades: its blocks held no car).
  const int64_t n_all = static_cast<int64_t>(scan_descriptors.size()) / dim;
  const auto every = [&](const std::vector<float>& d, int64_t n, int64_t count) {
    const int64_t step = std::max<int64_t>(1, n / std::max<int64_t>(1, count));
    std::vector<float> rows(static_cast<size_t>((n + step - 1) / step * dim));
    for (int64_t i = 0, k = 0; i < n; i += step, ++k) std::copy_n(d.begin() + i * dim, dim, rows.begin() + k * dim);
    standardise(rows, dim, scale);
    return rows;
  };
  const std::vector<float> scan = every(scan_descriptors, n_all, kMeansSample);
  const int64_t n_scan = static_cast<int64_t>(scan.size()) / dim;
  const std::vector<float> support = every(support_descriptors, n_support, n_scan);
  std::vector<float> both(scan.size() + support.size());
  for (size_t i = 0; i < scan.size(); ++i) both[i] = scan[i];
  for (size_t i = 0; i < support.size(); ++i) both[scan.size() + i] = support[i];
  const std::vector<float> centres = kmeans_centres(both, static_cast<int64_t>(both.size()) / dim, dim, types);
  ScanTypes out;
  out.scan_share.assign(static_cast<size_t>(types), 0.0);
  for (int64_t i = 0; i < n_scan; ++i) out.scan_share[static_cast<size_t>(nearest_centre(scan, i, centres, dim))] += 1;
  for (double& x : out.scan_share) x /= static_cast<double>(std::max<int64_t>(1, n_scan));
  out.block_share.assign(static_cast<size_t>(B), std::vector<double>(static_cast<size_t>(types), 0.0));
  for (int64_t b = 0; b < B; ++b) {
    const std::vector<int64_t> own = block_rows(candidates, b);
    std::vector<float> x(own.size() * static_cast<size_t>(dim));
    for (size_t i = 0; i < own.size(); ++i) {
      PM_CHECK(own[i] >= 0 && own[i] < n_support, "scan_point_types: block row ", own[i], " is not a row of the ",
               n_support, " described support points");
      std::copy_n(support_descriptors.begin() + own[i] * dim, dim, x.begin() + static_cast<std::ptrdiff_t>(i * dim));
    }
    standardise(x, dim, scale);
    for (size_t i = 0; i < own.size(); ++i)
      out.block_share[static_cast<size_t>(b)]
                     [static_cast<size_t>(nearest_centre(x, static_cast<int64_t>(i), centres, dim))] +=
          1.0 / static_cast<double>(own.size());
  }
  return out;
}

std::vector<std::vector<double>> block_point_types(const BlockSet& blocks, const Room& room, int types) {
  const int64_t P = blocks.points, B = blocks.size();
  PM_CHECK(blocks.point_index.size() == static_cast<size_t>(B * P),
           "block_point_types: expected the blocks' point rows");
  std::vector<int64_t> rows(blocks.point_index.begin(), blocks.point_index.end());
  std::sort(rows.begin(), rows.end());
  rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
  // The descriptors of the sampled points among themselves: bounded by B·P points on any scan.
  Room sampled;
  sampled.name = room.name;
  sampled.xyz.resize(rows.size() * 3);
  for (size_t i = 0; i < rows.size(); ++i)
    std::copy_n(room.xyz.begin() + rows[i] * 3, 3, sampled.xyz.begin() + static_cast<std::ptrdiff_t>(3 * i));
  std::vector<float> x = point_descriptors(sampled, {blocks.block_size, 0});
  const int dim = kDescriptorDim;
  const int64_t n = static_cast<int64_t>(rows.size());
  standardise(x, dim, column_scale(x, dim));
  std::vector<std::vector<double>> share(static_cast<size_t>(B), std::vector<double>(static_cast<size_t>(types), 0.0));
  if (n == 0) return share;
  const std::vector<float> centres = kmeans_centres(x, n, dim, types);
  std::vector<int> type(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) type[static_cast<size_t>(i)] = nearest_centre(x, i, centres, dim);
  // Each of a block's points once (not as often as the sampling repeated it: block_descriptors).
  for (int64_t b = 0; b < B; ++b) {
    const std::vector<int64_t> own = block_rows(blocks, b);
    for (const int64_t r : own) {
      const auto at = std::lower_bound(rows.begin(), rows.end(), r) - rows.begin();
      share[static_cast<size_t>(b)][static_cast<size_t>(type[static_cast<size_t>(at)])] +=
          1.0 / static_cast<double>(own.size());
    }
  }
  return share;
}

const char* block_pick_name(BlockPick pick) { return pick == BlockPick::kSuggest ? "suggest" : "random"; }

BlockPick parse_block_pick(const std::string& name) {
  if (name == "suggest") return BlockPick::kSuggest;
  if (name == "random") return BlockPick::kRandom;
  fail(cat("--pick: expected suggest or random, got \"", name, "\""));
}

int64_t candidate_min_points(const Room& room, const BlockOptions& options) {
  const int64_t floor_points = std::max(options.min_points, 1);
  std::vector<int64_t> counts = cell_point_counts(room, options.block_size);
  counts.erase(std::remove_if(counts.begin(), counts.end(), [&](int64_t n) { return n < floor_points; }), counts.end());
  if (counts.empty()) return floor_points;
  const auto mid = counts.begin() + static_cast<std::ptrdiff_t>(counts.size() / 2);
  std::nth_element(counts.begin(), mid, counts.end());
  return std::max(floor_points, static_cast<int64_t>(std::ceil(kMinCandidateShare * static_cast<double>(*mid))));
}

BlockSet support_candidates(const Room& room, const BlockOptions& options) {
  BlockOptions o = options;
  o.stride = o.block_size;   // disjoint blocks: the support never overlaps itself
  o.stream_by_name = false;  // the same scan under another file name: the same candidates
  o.min_points = static_cast<int>(candidate_min_points(room, o));
  return make_blocks(room, o);
}

std::vector<std::vector<double>> block_descriptors(const BlockSet& blocks, const Room& room) {
  const RoomFrame frame = room_frame(room);
  const double height = std::max(frame.extent[2], 1e-6);
  const int64_t P = blocks.points;
  PM_CHECK(blocks.point_index.size() == blocks.label.size(), "block_descriptors: expected the blocks' point rows");
  const std::vector<float> geometry = sampled_geometry(blocks, room);
  std::vector<std::vector<double>> d(static_cast<size_t>(blocks.size()));
  std::vector<double> zs;
  std::vector<int64_t> firsts;
  for (int64_t b = 0; b < blocks.size(); ++b) {
    std::vector<double>& v = d[static_cast<size_t>(b)];
    v.assign(kBlockDescriptorDim, 0.0);
    // Each of the block's points once: a block with fewer than P points holds all of them plus
    // random repeats (data/blocks.h), and counting the repeats made the descriptor follow the
    // sampling stream, which follows the file's name (an Oakland tile as .ply and as .xyz: other
    // blocks suggested, 51 against 34 mIoU on the next tile).
    firsts.clear();
    const bool repeats = !blocks.with_replacement.empty() && blocks.with_replacement[static_cast<size_t>(b)] != 0;
    if (repeats) {
      std::vector<std::pair<int64_t, int64_t>> order;  // (row, q)
      for (int64_t q = 0; q < P; ++q) order.push_back({blocks.point_index[static_cast<size_t>(b * P + q)], q});
      std::sort(order.begin(), order.end());
      for (size_t i = 0; i < order.size(); ++i)
        if (i == 0 || order[i].first != order[i - 1].first) firsts.push_back(order[i].second);
    } else {
      for (int64_t q = 0; q < P; ++q) firsts.push_back(q);
    }
    const int64_t n = static_cast<int64_t>(firsts.size());
    const double share = 1.0 / static_cast<double>(n);
    zs.resize(static_cast<size_t>(n));
    double sum[3] = {0, 0, 0}, sq[3] = {0, 0, 0}, gsum[kGeometryDim] = {}, gsq[kGeometryDim] = {};
    for (int64_t i = 0; i < n; ++i) {
      const int64_t q = firsts[static_cast<size_t>(i)];
      const int64_t r = blocks.point_index[static_cast<size_t>(b * P + q)];
      zs[static_cast<size_t>(i)] = room.xyz[static_cast<size_t>(3 * r + 2)];
      const double z = (zs[static_cast<size_t>(i)] - frame.lo[2]) / height;
      v[static_cast<size_t>(std::clamp(static_cast<int>(z * kHeightSlices), 0, kHeightSlices - 1))] += share;
      for (int c = 0; c < 3; ++c) {
        const double x = room.has_rgb() ? room.rgb[static_cast<size_t>(3 * r + c)] / 255.0 : 0.0;
        sum[c] += x;
        sq[c] += x * x;
      }
      for (int c = 0; c < kGeometryDim; ++c) {
        const double g = geometry[static_cast<size_t>((b * P + q) * kGeometryDim + c)];
        gsum[c] += g;
        gsq[c] += g * g;
      }
    }
    for (int c = 0; c < kGeometryDim; ++c) {
      const double m = gsum[c] * share;
      v[static_cast<size_t>(kHeightSlices + 7 + c)] = m;
      v[static_cast<size_t>(kHeightSlices + 7 + kGeometryDim + c)] = std::sqrt(std::max(0.0, gsq[c] * share - m * m));
    }
    std::vector<double> sorted_z = zs;
    std::nth_element(sorted_z.begin(), sorted_z.begin() + n / 20, sorted_z.end());
    const double ground = sorted_z[static_cast<size_t>(n / 20)];
    for (int64_t i = 0; i < n; ++i) {
      const double above = zs[static_cast<size_t>(i)] - ground;
      int bin = 0;
      while (bin < kLocalHeightBins - 1 && above >= kLocalHeightEdges[bin]) ++bin;
      v[static_cast<size_t>(kHeightSlices + 7 + 2 * kGeometryDim + bin)] += share;
    }
    v[kHeightSlices] = std::log1p(static_cast<double>(n));  // density: the block's distinct points
    for (int c = 0; c < 3; ++c) {
      const double m = sum[c] * share;
      v[static_cast<size_t>(kHeightSlices + 1 + c)] = m;
      v[static_cast<size_t>(kHeightSlices + 4 + c)] = std::sqrt(std::max(0.0, sq[c] * share - m * m));
    }
  }
  // Standardise each dimension over the blocks (constant dimensions drop out). The surface and
  // above-ground dimensions (values in 0..1) are divided by at least kMinSpread: a spread below
  // it is the noise of one kind of block (a floor's |n_z| from 0.97 to 0.99), which standardising
  // would blow up to the weight of a real difference.
  if (!d.empty()) {
    for (size_t j = 0; j < d[0].size(); ++j) {
      double m = 0, s = 0;
      for (const auto& v : d) m += v[j] / static_cast<double>(d.size());
      for (const auto& v : d) s += (v[j] - m) * (v[j] - m) / static_cast<double>(d.size());
      s = std::sqrt(s);
      if (s > 1e-12 && j >= static_cast<size_t>(kHeightSlices + 7)) s = std::max(s, kMinSpread);
      for (auto& v : d) v[j] = s > 1e-12 ? (v[j] - m) / s : 0.0;
    }
  }
  return d;
}

std::vector<int64_t> suggest_blocks(const BlockSet& blocks, const Room& room, int k, std::vector<double>* coverage,
                                    double type_weight, const ScanTypes* scan_types) {
  PM_CHECK(type_weight >= 0 && type_weight <= 1, "suggest_blocks: expected a type-coverage weight in 0..1, got ",
           type_weight);
  const int64_t n = blocks.size();
  PM_CHECK(k >= 1 && k <= n, room.name, ": expected 1 <= --shots <= ", n,
           " (its blocks of at least the minimum points), got ", k);
  const auto d = block_descriptors(blocks, room);
  std::vector<double> dist2(static_cast<size_t>(n * n), 0.0), pairs;
  for (int64_t a = 0; a < n; ++a)
    for (int64_t b = a + 1; b < n; ++b) {
      double s = 0;
      for (size_t j = 0; j < d[0].size(); ++j)
        s += (d[static_cast<size_t>(a)][j] - d[static_cast<size_t>(b)][j]) *
             (d[static_cast<size_t>(a)][j] - d[static_cast<size_t>(b)][j]);
      dist2[static_cast<size_t>(a * n + b)] = dist2[static_cast<size_t>(b * n + a)] = s;
      pairs.push_back(s);
    }
  double sigma2 = 1.0;
  if (!pairs.empty()) {
    std::nth_element(pairs.begin(), pairs.begin() + static_cast<std::ptrdiff_t>(pairs.size() / 2), pairs.end());
    sigma2 = std::max(pairs[pairs.size() / 2], 1e-9);
  }
  // Every block of the scan counts once: coverage of the scan's area.
  const std::vector<double> w(static_cast<size_t>(n), 1.0);
  double total = 0;
  for (double x : w) total += x;
  // Coverage of the scan's point types: type t (share p_t of the candidates' sampled points, or
  // of another scan's points) weighs sqrt(p_t) and is covered once the support holds kTypeCovered
  // of a block's worth of it.
  const double lambda = type_weight;
  const int types = scan_types != nullptr ? static_cast<int>(scan_types->scan_share.size()) : kPointTypes;
  std::vector<std::vector<double>> h;
  std::vector<double> tw_t(static_cast<size_t>(types), 0.0), held(static_cast<size_t>(types), 0.0);
  double tw_total = 0;
  if (lambda > 0 && scan_types != nullptr) {
    PM_CHECK(scan_types->block_share.size() == static_cast<size_t>(n),
             "suggest_blocks: expected the point types of each of the ", n, " candidates, got ",
             scan_types->block_share.size());
    h = scan_types->block_share;
    tw_t = scan_types->scan_share;
    for (auto& x : tw_t) tw_total += x = std::sqrt(x);
  } else if (lambda > 0) {
    h = block_point_types(blocks, room, types);
    for (const auto& hb : h)
      for (int t = 0; t < types; ++t)
        tw_t[static_cast<size_t>(t)] += hb[static_cast<size_t>(t)] / static_cast<double>(n);
    for (auto& x : tw_t) tw_total += x = std::sqrt(x);
  }
  const auto type_gain = [&](int64_t c) {
    if (lambda <= 0 || tw_total <= 0) return 0.0;
    double g = 0;
    for (int t = 0; t < types; ++t) {
      const double before = held[static_cast<size_t>(t)];
      const double after = before + h[static_cast<size_t>(c)][static_cast<size_t>(t)];
      g += tw_t[static_cast<size_t>(t)] * (std::min(1.0, after / kTypeCovered) - std::min(1.0, before / kTypeCovered));
    }
    return g / tw_total;
  };
  std::vector<double> best(static_cast<size_t>(n), 0.0);  // max similarity to the chosen set
  std::vector<int64_t> chosen;
  std::vector<uint8_t> taken(static_cast<size_t>(n), 0);
  for (int pick = 0; pick < k; ++pick) {
    int64_t arg = -1;
    double gain_best = -1;
    for (int64_t c = 0; c < n; ++c) {
      if (taken[static_cast<size_t>(c)]) continue;
      double gain = 0;
      for (int64_t b = 0; b < n; ++b) {
        const double s = std::exp(-dist2[static_cast<size_t>(c * n + b)] / sigma2);
        gain += w[static_cast<size_t>(b)] * std::max(0.0, s - best[static_cast<size_t>(b)]);
      }
      gain = (1 - lambda) * gain / total + lambda * type_gain(c);
      if (gain > gain_best + 1e-12) gain_best = gain, arg = c;
    }
    taken[static_cast<size_t>(arg)] = 1;
    if (lambda > 0)
      for (int t = 0; t < types; ++t)
        held[static_cast<size_t>(t)] += h[static_cast<size_t>(arg)][static_cast<size_t>(t)];
    chosen.push_back(arg);
    double covered = 0;
    for (int64_t b = 0; b < n; ++b) {
      best[static_cast<size_t>(b)] =
          std::max(best[static_cast<size_t>(b)], std::exp(-dist2[static_cast<size_t>(arg * n + b)] / sigma2));
      covered += w[static_cast<size_t>(b)] * best[static_cast<size_t>(b)];
    }
    if (coverage) coverage->push_back(covered / total);
  }
  return chosen;
}

std::vector<std::array<int64_t, 2>> block_cells(const Room& room, const BlockSet& blocks,
                                                const std::vector<int64_t>& chosen) {
  std::vector<std::array<int64_t, 2>> cells;
  if (chosen.empty() || room.size() == 0) return cells;
  PM_CHECK(blocks.point_index.size() == blocks.label.size(), "block_cells: expected the blocks' point rows");
  const int64_t n = room.size();
  const RoomFrame frame = room_frame(room);
  const double size = blocks.block_size;
  const int64_t nx = block_count(frame.extent[0], size, size), ny = block_count(frame.extent[1], size, size);
  const int64_t P = blocks.points;
  for (const int64_t b : chosen) {
    PM_CHECK(b >= 0 && b < blocks.size(), "block_cells: expected block ids in 0..", blocks.size() - 1, ", got ", b);
    // The mean of the block's sampled points lies inside its cell (all lie in its closed span).
    double sx = 0, sy = 0;
    for (int64_t q = 0; q < P; ++q) {
      const int64_t r = blocks.point_index[static_cast<size_t>(b * P + q)];
      PM_CHECK(r >= 0 && r < n, "block_cells: block row ", r, " is not a row of ", room.name);
      sx += room.xyz[static_cast<size_t>(3 * r)] - frame.lo[0];
      sy += room.xyz[static_cast<size_t>(3 * r + 1)] - frame.lo[1];
    }
    cells.push_back({std::min<int64_t>(nx - 1, static_cast<int64_t>(std::floor(sx / static_cast<double>(P) / size))),
                     std::min<int64_t>(ny - 1, static_cast<int64_t>(std::floor(sy / static_cast<double>(P) / size)))});
  }
  return cells;
}

std::vector<int32_t> points_in_blocks(const Room& room, const BlockSet& blocks, const std::vector<int64_t>& chosen) {
  const int64_t n = room.size();
  std::vector<int32_t> out(static_cast<size_t>(n), -1);
  if (chosen.empty() || n == 0) return out;
  const std::vector<std::array<int64_t, 2>> cells = block_cells(room, blocks, chosen);
  const RoomFrame frame = room_frame(room);
  const double size = blocks.block_size;
  for (size_t k = 0; k < chosen.size(); ++k) {
    const int64_t bx = cells[k][0], by = cells[k][1];
    for (int64_t i = 0; i < n; ++i) {
      const double x = room.xyz[static_cast<size_t>(3 * i)] - frame.lo[0],
                   y = room.xyz[static_cast<size_t>(3 * i + 1)] - frame.lo[1];
      if (out[static_cast<size_t>(i)] < 0 && x >= bx * size && x <= (bx + 1) * size && y >= by * size &&
          y <= (by + 1) * size)
        out[static_cast<size_t>(i)] = static_cast<int32_t>(k);
    }
  }
  return out;
}

}  // namespace pointmaml
