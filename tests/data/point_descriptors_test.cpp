// Point descriptors (data/point_descriptors.h) on shapes whose answer is known, and the descriptor
// classifier (data/descriptor_classifier.h) on data it can and cannot separate.
#include "pointmaml/data/point_descriptors.h"

#include <gtest/gtest.h>

#include <cmath>

#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/data/descriptor_classifier.h"

namespace pointmaml {
namespace {

constexpr int kScaleSize = kDescriptorsPerScale;
constexpr int kHeight = kDescriptorScales * kDescriptorsPerScale;  // height above ground

void add(Room& room, double x, double y, double z) {
  room.xyz.insert(room.xyz.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
}

// A 4 × 4 m floor (z = 0), a 4 m wall (x = 6, 0..3 m high) and a 3 m pole (x = y = 2, standing on
// the floor), random points with millimetre noise.
Room shapes() {
  Room room;
  room.name = "shapes";
  Rng rng(7);
  auto noise = [&] { return rng.uniform(-0.001, 0.001); };
  for (int i = 0; i < 40000; ++i) add(room, rng.uniform(0, 4), rng.uniform(0, 4), noise());
  for (int i = 0; i < 30000; ++i) add(room, 6 + noise(), rng.uniform(0, 4), rng.uniform(0, 3));
  for (int i = 0; i < 3000; ++i) add(room, 2 + noise(), 2 + noise(), rng.uniform(0.05, 3));
  return room;
}

const float* at(const std::vector<float>& d, int64_t row) { return d.data() + row * kDescriptorDim; }

TEST(PointDescriptors, TellAFloorAWallAndAPoleApartAtEveryScale) {
  const Room room = shapes();
  const std::vector<float> d = point_descriptors(room, {1.0, 2});
  ASSERT_EQ(d.size(), static_cast<size_t>(room.size() * kDescriptorDim));
  // A point of each shape away from its edges.
  auto first = [&](int64_t from, int64_t to, double x0, double x1, double y0, double y1, double z0, double z1) {
    for (int64_t i = from; i < to; ++i) {
      const float* p = &room.xyz[static_cast<size_t>(3 * i)];
      if (p[0] >= x0 && p[0] <= x1 && p[1] >= y0 && p[1] <= y1 && p[2] >= z0 && p[2] <= z1) return i;
    }
    return int64_t{-1};
  };
  const int64_t floor = first(0, 40000, 2.8, 3.2, 2.8, 3.2, -1, 1);
  const int64_t wall = first(40000, 70000, 5, 7, 1.8, 2.2, 1.3, 1.7);
  const int64_t pole = first(70000, 73000, 0, 9, 0, 9, 1.8, 2.0);
  ASSERT_TRUE(floor >= 0 && wall >= 0 && pole >= 0);
  for (int s = 0; s < kDescriptorScales; ++s) {
    const int o = s * kScaleSize;
    EXPECT_GT(at(d, floor)[o + 1], 0.8f) << descriptor_name(o + 1, 1.0);   // planar
    EXPECT_LT(at(d, floor)[o + 3], 0.05f) << descriptor_name(o + 3, 1.0);  // horizontal
    EXPECT_LT(at(d, floor)[o + 5], 0.05f) << descriptor_name(o + 5, 1.0);  // no z range
    EXPECT_GT(at(d, wall)[o + 1], 0.8f);
    EXPECT_GT(at(d, wall)[o + 3], 0.95f);  // vertical
    EXPECT_GT(at(d, wall)[o + 5], 0.8f);   // spans its neighbourhood's height
  }
  // The pole is a line at the two small radii (0.25, 0.5 m); at 1 m the floor around it joins in.
  EXPECT_GT(at(d, pole)[0], 0.9f) << descriptor_name(0, 1.0);
  EXPECT_GT(at(d, pole)[4], 0.9f) << descriptor_name(4, 1.0);  // along z
  EXPECT_LT(at(d, wall)[4], 0.2f);                             // a plane is no line
  // Heights above the ground (the floor, z = 0): the pole's point at its height, the floor at 0.
  EXPECT_NEAR(at(d, pole)[kHeight], room.xyz[3 * pole + 2], 0.02);
  EXPECT_NEAR(at(d, floor)[kHeight], 0.0, 0.02);
  // The wall stands on nothing: its ground is its own foot.
  EXPECT_NEAR(at(d, wall)[kHeight], room.xyz[3 * wall + 2], 0.2);
  // In units of the block side: the same scene at s = 2 has the heights halved.
  const std::vector<float> d2 = point_descriptors(room, {2.0, 2});
  EXPECT_NEAR(at(d2, pole)[kHeight], room.xyz[3 * pole + 2] / 2, 0.02);
  EXPECT_EQ(descriptor_name(1, 2.0), "planarity@0.5m");
  EXPECT_EQ(descriptor_name(4, 1.0), "vertical line@0.25m");
  EXPECT_EQ(descriptor_name(kHeight, 1.0), "height above ground");
  EXPECT_THROW(point_descriptors(room, {0.0, 1}), Error);
}

TEST(PointDescriptors, RotationAboutZAndTranslationLeaveThemAlone) {
  const Room room = shapes();
  Room moved = room;
  const double c = std::cos(0.7), s = std::sin(0.7);
  for (int64_t i = 0; i < room.size(); ++i) {
    const double x = room.xyz[3 * i], y = room.xyz[3 * i + 1];
    moved.xyz[3 * i] = static_cast<float>(c * x - s * y + 100);
    moved.xyz[3 * i + 1] = static_cast<float>(s * x + c * y - 50);
    moved.xyz[3 * i + 2] += 7;
  }
  const std::vector<float> a = point_descriptors(room, {1.0, 2}), b = point_descriptors(moved, {1.0, 2});
  // Voxels and cells fall differently after the move: the surface descriptors agree closely, the
  // per-point heights exactly where the ground is flat.
  for (int64_t row : {int64_t{123}, int64_t{40456}, int64_t{72000}}) {  // floor, wall, pole
    for (int k = 0; k < kDescriptorScales * kDescriptorsPerScale; ++k)
      EXPECT_NEAR(at(a, row)[k], at(b, row)[k], 0.1)
          << descriptor_name(k, 1.0) << " row " << row << ": " << at(a, row)[k];
  }
  EXPECT_NEAR(at(a, 72000)[kHeight], at(b, 72000)[kHeight], 0.02);
}

TEST(DescriptorClassifier, LearnsSeparableClassesAndLeavesAnUnseenClassToTheNetwork) {
  // Class 0 at x0 < 0, class 2 at x0 > 0 (x1 noise); class 1 never seen.
  Rng rng(3);
  std::vector<float> x;
  std::vector<int32_t> y;
  for (int i = 0; i < 600; ++i) {
    const bool right = i % 3 == 0;  // unbalanced: 1 of 3 points is class 2
    x.push_back(static_cast<float>(rng.normal(right ? 2 : -2, 0.7)));
    x.push_back(static_cast<float>(rng.normal(0, 5)));
    y.push_back(right ? 2 : 0);
  }
  y[5] = -1;  // an unlabelled point is not used
  const DescriptorClassifier h = train_descriptor_classifier(x, y, 2, 3);
  ASSERT_EQ(h.trained, (std::vector<uint8_t>{1, 0, 1}));
  int right = 0;
  float p[3];
  for (size_t i = 0; i < y.size(); ++i) {
    h.probabilities(&x[2 * i], p);
    EXPECT_NEAR(p[0] + p[2], 1.0f, 1e-5);
    EXPECT_EQ(p[1], 0.0f);
    right += (p[2] > p[0]) == (y[i] == 2);
  }
  EXPECT_GT(right, 580);
  // Fusion: weight 0 keeps the network's probabilities, 1 takes the head's, 0.5 the geometric mean.
  const float head[2] = {0.9f, 0.1f};
  float net[2] = {0.2f, 0.8f};
  fuse_probabilities(net, head, 2, 0.0f);
  EXPECT_NEAR(net[0], 0.2f, 1e-6);
  fuse_probabilities(net, head, 2, 1.0f);
  EXPECT_NEAR(net[0], 0.9f, 1e-6);
  float mid[2] = {0.2f, 0.8f};
  fuse_probabilities(mid, head, 2, 0.5f);
  EXPECT_NEAR(mid[0], std::sqrt(0.18) / (std::sqrt(0.18) + std::sqrt(0.08)), 1e-5);
  // A class the head lacks keeps the network's share; the trained ones split the rest by the head.
  const std::vector<uint8_t> trained = {1, 0, 1};
  const float head3[3] = {0.75f, 0.0f, 0.25f};
  float net3[3] = {0.3f, 0.4f, 0.3f};
  fuse_probabilities(net3, head3, 3, 1.0f, &trained);
  EXPECT_NEAR(net3[1], 0.4f, 1e-6);
  EXPECT_NEAR(net3[0], 0.45f, 1e-6);
  std::vector<int32_t> none(y.size(), -1);
  EXPECT_THROW(train_descriptor_classifier(x, none, 2, 3), Error);
  EXPECT_THROW(train_descriptor_classifier(x, y, 3, 3), Error);
}

TEST(DescriptorClassifier, SeparabilityTellsShiftedRowsApartAndAlikeOnesNot) {
  const auto draw = [](uint64_t seed, double shift) {
    Rng rng(seed);
    std::vector<float> x;
    for (int i = 0; i < 2000; ++i)
      for (int d = 0; d < 4; ++d) x.push_back(static_cast<float>(rng.normal() + (d == 2 ? shift : 0.0)));
    return x;
  };
  const std::vector<float> a = draw(1, 0), b = draw(2, 0), c = draw(3, 4.0);
  EXPECT_LT(descriptor_separability(a, b, 4), 0.6);   // one distribution: a coin toss
  EXPECT_GT(descriptor_separability(a, c, 4), 0.97);  // 4 standard deviations apart in one dimension
  EXPECT_EQ(descriptor_separability(a, std::vector<float>(4, 0.0f), 4), 0.5);  // one row: nothing to tell
  EXPECT_THROW(descriptor_separability(a, std::vector<float>(3, 0.0f), 4), Error);
}

}  // namespace
}  // namespace pointmaml
