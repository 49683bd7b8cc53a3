// Whole-scan segmentation against a brute-force reference: every block of the grid run on its own,
// softmax averaged per point over the blocks that hold it.
#include "pointmaml/infer/segmenter.h"

#include <c10/core/InferenceMode.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "model/random_weights.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/data/blocks.h"
#include "pointmaml/data/local_geometry.h"
#include "pointmaml/infer/label_shift.h"
#include "pointmaml/model/folded_pointnet.h"

using namespace pointmaml;

namespace {

PointNetOptions arch(Norm norm) { return fixtures::small_pointnet(0.125, 4, norm); }

// A 3 m × 2 m × 1.5 m room, corners included so the grid is exactly 0..3 × 0..2.
Room test_room(int64_t n, uint64_t seed) {
  Room r;
  r.name = "test";
  Rng rng(seed);
  for (int64_t i = 0; i < n; ++i) {
    const bool corner = i < 2;
    r.xyz.push_back(corner ? static_cast<float>(3 * i) : static_cast<float>(rng.uniform(0, 3)));
    r.xyz.push_back(corner ? static_cast<float>(2 * i) : static_cast<float>(rng.uniform(0, 2)));
    r.xyz.push_back(corner ? static_cast<float>(1.5 * static_cast<double>(i))
                           : static_cast<float>(rng.uniform(0, 1.5)));
    for (int d = 0; d < 3; ++d) r.rgb.push_back(static_cast<uint8_t>(rng.uniform_int(256)));
  }
  return r;
}

// Blocks along one axis holding v: start·stride <= v <= start·stride + size (closed, as the
// blocker's), on the smallest grid whose last block reaches the extent.
std::vector<int64_t> blocks_holding(double v, double extent, double size, double stride) {
  int64_t g = 1;
  while ((g - 1) * stride + size < extent) ++g;
  std::vector<int64_t> out;
  for (int64_t b = 0; b < g; ++b) {
    if (b * stride <= v && v <= b * stride + size) out.push_back(b);
  }
  return out;
}

struct Reference {
  std::vector<std::vector<float>> prob;  // [N][C] mean softmax
};

// Every block through the network on its own (PointNet features of data/blocks.h), softmax averaged.
Reference brute_force(const Room& room, const Params& p, const PointNetOptions& o, Params* stats, double size,
                      double stride) {
  c10::InferenceMode guard;
  const int64_t n = room.size();
  const double ex = 3, ey = 2, ez = 1.5;
  const int64_t gx = blocks_holding(ex, ex, size, stride).back() + 1,
                gy = blocks_holding(ey, ey, size, stride).back() + 1;
  std::vector<std::vector<int64_t>> members(static_cast<size_t>(gx * gy));
  for (int64_t i = 0; i < n; ++i) {
    for (int64_t x : blocks_holding(room.xyz[static_cast<size_t>(i * 3)], ex, size, stride)) {
      for (int64_t y : blocks_holding(room.xyz[static_cast<size_t>(i * 3 + 1)], ey, size, stride)) {
        members[static_cast<size_t>(x * gy + y)].push_back(i);
      }
    }
  }
  Reference ref;
  ref.prob.assign(static_cast<size_t>(n), std::vector<float>(static_cast<size_t>(o.classes), 0.f));
  std::vector<int> votes(static_cast<size_t>(n), 0);
  ForwardOptions f;
  if (stats != nullptr) {
    f.running = stats;
    f.use_running_stats = true;
  }
  for (int64_t cell = 0; cell < gx * gy; ++cell) {
    const auto& m = members[static_cast<size_t>(cell)];
    if (m.empty()) continue;
    const double cx = static_cast<double>(cell / gy) * stride + size / 2,
                 cy = static_cast<double>(cell % gy) * stride + size / 2;
    at::Tensor x = at::empty({1, static_cast<int64_t>(m.size()), 9});
    auto a = x.accessor<float, 3>();
    for (size_t j = 0; j < m.size(); ++j) {
      const size_t i = static_cast<size_t>(m[j]);
      const double px = room.xyz[i * 3], py = room.xyz[i * 3 + 1], pz = room.xyz[i * 3 + 2];
      const double v[9] = {
          px - cx, py - cy, pz,     room.rgb[i * 3] / 255.0, room.rgb[i * 3 + 1] / 255.0, room.rgb[i * 3 + 2] / 255.0,
          px / ex, py / ey, pz / ez};
      for (int d = 0; d < 9; ++d) a[0][static_cast<int64_t>(j)][d] = static_cast<float>(v[d]);
    }
    const at::Tensor prob = at::softmax(forward(p, o, x, f).logits[0], 1).contiguous();
    for (size_t j = 0; j < m.size(); ++j) {
      for (int64_t c = 0; c < o.classes; ++c)
        ref.prob[static_cast<size_t>(m[j])][static_cast<size_t>(c)] += prob[static_cast<int64_t>(j)][c].item<float>();
      ++votes[static_cast<size_t>(m[j])];
    }
  }
  for (int64_t i = 0; i < n; ++i) {
    for (auto& v : ref.prob[static_cast<size_t>(i)]) v /= static_cast<float>(votes[static_cast<size_t>(i)]);
  }
  return ref;
}

SegmentOptions options(double size, double stride) {
  SegmentOptions s;
  s.block_size = size;
  s.stride = stride;
  s.points = 4096;  // every block in one chunk: the same points as the reference's block
  s.precision = "fp32";
  s.progress = false;
  s.min_block_points = 1;
  return s;
}

void expect_matches(const Segmentation& seg, const Reference& ref, const std::string& what) {
  int64_t compared = 0;
  for (size_t i = 0; i < ref.prob.size(); ++i) {
    const auto& p = ref.prob[i];
    const int64_t best = std::max_element(p.begin(), p.end()) - p.begin();
    std::vector<float> sorted = p;
    std::sort(sorted.rbegin(), sorted.rend());
    EXPECT_NEAR(seg.confidence[i], p[static_cast<size_t>(best)], 1e-4) << what << " point " << i;
    if (sorted[0] - sorted[1] < 1e-4) continue;  // a tie: either label is right
    EXPECT_EQ(seg.label[i], best) << what << " point " << i;
    ++compared;
  }
  EXPECT_GT(compared, static_cast<int64_t>(ref.prob.size()) * 9 / 10);
}

}  // namespace

TEST(Segmenter, OverlappingBlocksAverageEveryBlockThatHoldsAPoint) {
  const Room room = test_room(1500, 1);
  for (Norm norm : {Norm::kBatch, Norm::kGroup}) {
    const PointNetOptions o = arch(norm);
    const Params p = fixtures::random_pointnet(o, 2);
    Params stats = fixtures::random_running_stats(p, o);
    for (double stride : {1.0, 0.5}) {
      SegmentOptions s = options(1.0, stride);
      s.use_running_stats = norm == Norm::kBatch;
      const Segmentation seg = segment_room(room, p, o, &stats, s, at::kCPU);
      EXPECT_EQ(seg.predicted, room.size());
      EXPECT_EQ(seg.filled, 0);
      const Reference ref = brute_force(room, p, o, norm == Norm::kBatch ? &stats : nullptr, 1.0, stride);
      expect_matches(seg, ref, norm_name(norm) + " stride " + std::to_string(stride));
      if (stride == 1.0) {
        EXPECT_EQ(seg.forwarded, room.size());  // each point once: no padding, no repeats
      } else {
        EXPECT_GT(seg.forwarded, 2 * room.size());  // 2.5 blocks per point on average here
      }
    }
  }
}

// Also on the default path of a MAML model: batch-norm statistics from a batch of the scan's blocks
// (no running statistics) and blocks larger than P cut into random chunks.
class SegmenterOrder : public ::testing::TestWithParam<bool> {};

TEST_P(SegmenterOrder, LabelsFollowTheirPointsWhateverTheInputOrder) {
  const bool running_stats = GetParam();
  const Room room = test_room(1200, 3);
  const PointNetOptions o = arch(Norm::kBatch);
  const Params p = fixtures::random_pointnet(o, 4);
  Params stats = fixtures::random_running_stats(p, o);
  SegmentOptions s = options(1.0, 0.5);
  s.use_running_stats = running_stats;
  if (!running_stats) s.points = 64;  // every block (~200-400 points) cut into chunks
  const Segmentation a = segment_room(room, p, o, running_stats ? &stats : nullptr, s, at::kCPU);
  // The same room, points in another order.
  std::vector<int64_t> perm(static_cast<size_t>(room.size()));
  std::iota(perm.begin(), perm.end(), 0);
  Rng(9).shuffle(perm);
  Room shuffled = room;
  for (size_t k = 0; k < perm.size(); ++k) {
    for (int d = 0; d < 3; ++d) {
      shuffled.xyz[k * 3 + static_cast<size_t>(d)] =
          room.xyz[static_cast<size_t>(perm[k]) * 3 + static_cast<size_t>(d)];
      shuffled.rgb[k * 3 + static_cast<size_t>(d)] =
          room.rgb[static_cast<size_t>(perm[k]) * 3 + static_cast<size_t>(d)];
    }
  }
  const Segmentation b = segment_room(shuffled, p, o, running_stats ? &stats : nullptr, s, at::kCPU);
  EXPECT_GT(a.chunks, running_stats ? 0 : 2 * 15);  // chunked: more chunks than the 15 blocks' 2 per block
  for (size_t k = 0; k < perm.size(); ++k) {
    EXPECT_EQ(b.label[k], a.label[static_cast<size_t>(perm[k])]) << k;
    EXPECT_NEAR(b.confidence[k], a.confidence[static_cast<size_t>(perm[k])], 1e-5) << k;
  }
}

INSTANTIATE_TEST_SUITE_P(Segmenter, SegmenterOrder, ::testing::Values(true, false),
                         [](const ::testing::TestParamInfo<bool>& i) {
                           return i.param ? "RunningStats" : "ScanBatchStatsAndChunks";
                         });

TEST(Segmenter, LargeBlocksAreCutIntoBalancedChunksWithoutRepeats) {
  const Room room = test_room(3000, 5);  // 6 blocks of ~500 points
  const PointNetOptions o = arch(Norm::kBatch);
  const Params p = fixtures::random_pointnet(o, 6);
  Params stats = fixtures::random_running_stats(p, o);
  SegmentOptions s = options(1.0, 1.0);
  s.points = 128;
  s.batch = 3;
  s.use_running_stats = true;
  const Segmentation seg = segment_room(room, p, o, &stats, s, at::kCPU);
  EXPECT_EQ(seg.predicted, room.size());
  EXPECT_EQ(seg.forwarded, room.size());
  // ⌈n_b / 128⌉ chunks per block.
  std::vector<int64_t> count(6, 0);
  for (int64_t i = 0; i < room.size(); ++i) {
    const int64_t x = std::min<int64_t>(2, static_cast<int64_t>(room.xyz[static_cast<size_t>(i * 3)]));
    const int64_t y = std::min<int64_t>(1, static_cast<int64_t>(room.xyz[static_cast<size_t>(i * 3 + 1)]));
    ++count[static_cast<size_t>(x * 2 + y)];
  }
  int64_t chunks = 0;
  for (int64_t c : count) chunks += (c + 127) / 128;
  EXPECT_EQ(seg.chunks, chunks);
}

TEST(Segmenter, PointsOfTooSmallBlocksTakeTheirNearestNeighboursLabel) {
  Room room = test_room(800, 7);
  // A few stray points far outside the room: their block is too small to run.
  for (int k = 0; k < 3; ++k) {
    room.xyz.insert(room.xyz.end(), {8.0f + 0.1f * static_cast<float>(k), 1.0f, 0.5f});
    room.rgb.insert(room.rgb.end(), {10, 20, 30});
  }
  const PointNetOptions o = arch(Norm::kBatch);
  const Params p = fixtures::random_pointnet(o, 8);
  Params stats = fixtures::random_running_stats(p, o);
  SegmentOptions s = options(1.0, 1.0);
  s.min_block_points = 10;
  s.use_running_stats = true;
  const Segmentation seg = segment_room(room, p, o, &stats, s, at::kCPU);
  // Filled: the strays only (the room's far corner (3, 2) lies in the closed block [2, 3]).
  EXPECT_EQ(seg.filled, 3);
  EXPECT_EQ(seg.predicted + seg.filled, room.size());
  for (int64_t i : {room.size() - 3, room.size() - 2, room.size() - 1}) {
    // The nearest predicted point, by brute force.
    double best = 1e30;
    int64_t nearest = -1;
    for (int64_t j = 2; j < room.size() - 3; ++j) {
      double d = 0;
      for (int k = 0; k < 3; ++k)
        d += std::pow(room.xyz[static_cast<size_t>(i * 3 + k)] - room.xyz[static_cast<size_t>(j * 3 + k)], 2);
      if (d < best) best = d, nearest = j;
    }
    EXPECT_EQ(seg.label[static_cast<size_t>(i)], seg.label[static_cast<size_t>(nearest)]);
  }
}

TEST(Segmenter, BatchNormModelsUseOneBatchOfTheScanAndAreDeterministic) {
  const Room room = test_room(2000, 9);
  const PointNetOptions o = arch(Norm::kBatch);
  const Params p = fixtures::random_pointnet(o, 10);
  SegmentOptions s = options(1.0, 0.5);
  s.points = 256;
  const Segmentation a = segment_room(room, p, o, nullptr, s, at::kCPU);
  const Segmentation b = segment_room(room, p, o, nullptr, s, at::kCPU);
  EXPECT_EQ(a.predicted, room.size());
  EXPECT_EQ(a.label, b.label);
  EXPECT_EQ(a.confidence, b.confidence);
  // Not a constant answer: the batch statistics normalise, so several classes appear.
  std::vector<int64_t> hist(4, 0);
  for (int32_t l : a.label) ++hist[static_cast<size_t>(l)];
  EXPECT_GE(std::count_if(hist.begin(), hist.end(), [](int64_t h) { return h > 0; }), 2);
}

TEST(Segmenter, RefusesAScanBeyondTheMemoryLimit) {
  const Room room = test_room(500, 11);
  const PointNetOptions o = arch(Norm::kBatch);
  const Params p = fixtures::random_pointnet(o, 12);
  SegmentOptions s = options(1.0, 0.5);
  s.max_memory_gb = 1e-6;
  try {
    segment_room(room, p, o, nullptr, s, at::kCPU);
    FAIL() << "expected a refusal";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs about"), std::string::npos) << e.what();
  }
  s.stride = 2.0;
  EXPECT_THROW(segment_room(room, p, o, nullptr, s, at::kCPU), Error);  // stride > block size
  // The geometry features' per-point descriptors count too.
  s.stride = 1.0;
  const double plain = segment_memory_bytes(1000000, 10000, o.classes, s);
  s.features = FeatureMode::kGeometry;
  EXPECT_GE(segment_memory_bytes(1000000, 10000, o.classes, s), plain + 1000000 * kLocalGeometryBytesPerPoint);
}

// The network sees at inference exactly the inputs the blocker gives it in training: the same
// blocks (closed spans), the same 9 features in every mode, bit for bit.
TEST(Segmenter, SeesTheFeaturesTheBlockerComputes) {
  Room room = test_room(900, 11);
  room.xyz[3 * 5] = 1.0f;               // a point on a block boundary: in both blocks, for both
  for (auto& v : room.xyz) v += 7.25f;  // a room not at the origin
  const PointNetOptions o = arch(Norm::kGroup);
  const Params p = fixtures::random_pointnet(o, 12);
  for (FeatureMode mode : {FeatureMode::kPointNet, FeatureMode::kBlockNormalized, FeatureMode::kGeometry}) {
    SCOPED_TRACE(feature_mode_name(mode));
    BlockOptions bo;
    bo.block_size = bo.stride = 1.0;
    bo.points = 4096;  // every point of a block (then repeats): the segmenter's one chunk per block
    bo.min_points = 1;
    bo.features = mode;
    const BlockSet blocks = make_blocks(room, bo);
    std::map<std::vector<int64_t>, std::map<int64_t, std::vector<float>>> by_rows;  // block rows → row → features
    for (int64_t b = 0; b < blocks.size(); ++b) {
      std::map<int64_t, std::vector<float>> f;
      for (int64_t q = 0; q < bo.points; ++q) {
        const int64_t r = blocks.point_index[static_cast<size_t>(b * bo.points + q)];
        f[r].assign(blocks.block_data(b) + q * kFeatureDim, blocks.block_data(b) + (q + 1) * kFeatureDim);
      }
      std::vector<int64_t> rows;
      for (const auto& [r, v] : f) rows.push_back(r);
      by_rows[rows] = f;
    }
    SegmentOptions s = options(1.0, 1.0);
    s.features = mode;
    int64_t chunks = 0, boundary = 0;
    s.on_chunk = [&](int64_t, int64_t, const int64_t* rows, int64_t count, const float* features) {
      std::vector<int64_t> sorted(rows, rows + count);
      std::sort(sorted.begin(), sorted.end());
      const auto it = by_rows.find(sorted);
      ASSERT_NE(it, by_rows.end()) << "a chunk of " << count << " points that is no block of the blocker";
      for (int64_t j = 0; j < count; ++j) {
        boundary += rows[j] == 5;
        for (int d = 0; d < kFeatureDim; ++d)
          ASSERT_EQ(features[j * kFeatureDim + d], it->second.at(rows[j])[static_cast<size_t>(d)])
              << "row " << rows[j] << " feature " << d;
      }
      ++chunks;
    };
    segment_room(room, p, o, nullptr, s, at::kCPU);
    EXPECT_EQ(chunks, blocks.size());
    EXPECT_EQ(boundary, 2);  // the boundary point was seen in both blocks that hold it
  }
}

TEST(Segmenter, ClassWeightsChooseTheLabelAndEveryPointsProbabilitiesAreReported) {
  const Room room = test_room(1200, 9);
  const PointNetOptions o = arch(Norm::kGroup);
  const Params p = fixtures::random_pointnet(o, 12);
  SegmentOptions s = options(1.0, 1.0);
  std::vector<std::vector<float>> seen(static_cast<size_t>(room.size()));
  s.on_point = [&](int64_t row, const float* pr) { seen[static_cast<size_t>(row)].assign(pr, pr + o.classes); };
  const Segmentation plain = segment_room(room, p, o, nullptr, s, at::kCPU);
  for (int64_t i = 0; i < room.size(); ++i) {
    const std::vector<float>& pr = seen[static_cast<size_t>(i)];
    ASSERT_EQ(pr.size(), static_cast<size_t>(o.classes)) << "point " << i << " not reported";
    EXPECT_NEAR(std::accumulate(pr.begin(), pr.end(), 0.0), 1.0, 1e-5);
    EXPECT_EQ(std::max_element(pr.begin(), pr.end()) - pr.begin(), plain.label[static_cast<size_t>(i)]);
  }
  // Weights move each point's label to the argmax of its weighted probabilities.
  s.on_point = nullptr;
  s.class_weights = {1.0f, 3.0f, 0.5f, 1.0f};
  const Segmentation weighted = segment_room(room, p, o, nullptr, s, at::kCPU);
  int64_t changed = 0;
  for (int64_t i = 0; i < room.size(); ++i) {
    std::vector<float> q = seen[static_cast<size_t>(i)];
    for (int k = 0; k < o.classes; ++k) q[static_cast<size_t>(k)] *= s.class_weights[static_cast<size_t>(k)];
    EXPECT_EQ(std::max_element(q.begin(), q.end()) - q.begin(), weighted.label[static_cast<size_t>(i)]) << i;
    changed += weighted.label[static_cast<size_t>(i)] != plain.label[static_cast<size_t>(i)];
  }
  EXPECT_GT(changed, 0) << "the weights must change some labels";
  s.class_weights = {1.0f, 2.0f};
  EXPECT_THROW(segment_room(room, p, o, nullptr, s, at::kCPU), Error);
}

// The label-shift correction keeps the first sweep's probabilities instead of running the network
// again: its labels are those of a second sweep with the estimated weights, filled points included.
TEST(Segmenter, LabelShiftInOneSweepLabelsAsASecondSweepWould) {
  const Room room = test_room(1200, 10);
  const PointNetOptions o = arch(Norm::kGroup);
  const Params p = fixtures::random_pointnet(o, 13);
  SegmentOptions s = options(1.0, 1.0);
  s.min_block_points = 200;  // about half the 1 m blocks are too small: their points are filled
  LabelShift ls;
  const Segmentation one = segment_with_label_shift(room, p, o, nullptr, s, {0.1, 0.1, 0.1, 0.7}, at::kCPU, &ls);
  s.class_weights = ls.weights;
  const Segmentation two = segment_room(room, p, o, nullptr, s, at::kCPU);
  EXPECT_GT(two.filled, 0);
  EXPECT_EQ(one.predicted, two.predicted);
  EXPECT_EQ(one.filled, two.filled);
  int64_t moved = 0;
  s.class_weights.clear();
  const Segmentation plain = segment_room(room, p, o, nullptr, s, at::kCPU);
  for (int64_t i = 0; i < room.size(); ++i) {
    ASSERT_EQ(one.label[static_cast<size_t>(i)], two.label[static_cast<size_t>(i)]) << "point " << i;
    EXPECT_NEAR(one.confidence[static_cast<size_t>(i)], two.confidence[static_cast<size_t>(i)], 1e-5);
    moved += plain.label[static_cast<size_t>(i)] != one.label[static_cast<size_t>(i)];
  }
  EXPECT_GT(moved, 0) << "the estimated weights must move some labels";
}

// An ensemble (SegmentOptions::ensemble): every point's probabilities are the mean of its members'
// (each batch-norm member normalised with its own statistics of the same batch of blocks), so the
// labels are those of the averaged probabilities, not of one member.
TEST(Segmenter, AnEnsembleAveragesItsMembersProbabilities) {
  const Room room = test_room(1500, 21);
  for (Norm norm : {Norm::kBatch, Norm::kGroup}) {
    const PointNetOptions o = arch(norm);
    const Params a = fixtures::random_pointnet(o, 31), b = fixtures::random_pointnet(o, 32);
    SegmentOptions s = options(1.0, 1.0);
    s.points = 256;
    s.precision = "fp32";
    auto probabilities = [&](const SegmentOptions& opts, const Params& first, Segmentation* seg) {
      std::vector<std::vector<float>> seen(static_cast<size_t>(room.size()));
      SegmentOptions with = opts;
      with.on_point = [&](int64_t row, const float* pr) { seen[static_cast<size_t>(row)].assign(pr, pr + o.classes); };
      *seg = segment_room(room, first, o, nullptr, with, at::kCPU);
      return seen;
    };
    Segmentation sa, sb, se;
    const auto pa = probabilities(s, a, &sa), pb = probabilities(s, b, &sb);
    SegmentOptions both = s;
    both.ensemble = {{&b, nullptr}};
    const auto pe = probabilities(both, a, &se);
    int64_t differs_from_a = 0;
    for (int64_t i = 0; i < room.size(); ++i) {
      const size_t r = static_cast<size_t>(i);
      ASSERT_EQ(pe[r].size(), static_cast<size_t>(o.classes)) << "point " << i << " not reported";
      for (int k = 0; k < o.classes; ++k)
        EXPECT_NEAR(pe[r][static_cast<size_t>(k)],
                    0.5f * (pa[r][static_cast<size_t>(k)] + pb[r][static_cast<size_t>(k)]), 1e-5)
            << "point " << i << " class " << k << " norm " << norm_name(norm);
      EXPECT_EQ(se.label[r], std::max_element(pe[r].begin(), pe[r].end()) - pe[r].begin());
      differs_from_a += se.label[r] != sa.label[r];
    }
    EXPECT_GT(differs_from_a, 0) << "two random networks should disagree somewhere";
    // A member twice is that member.
    SegmentOptions same = s;
    same.ensemble = {{&a, nullptr}};
    Segmentation twice;
    probabilities(same, a, &twice);
    EXPECT_EQ(twice.label, sa.label);
  }
}
