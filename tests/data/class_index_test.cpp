#include "pointmaml/data/class_index.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>

#include "data/data_fixtures.h"
#include "pointmaml/core/check.h"
#include "pointmaml/data/blocks.h"

using namespace pointmaml;

TEST(ClassIndex, MatchesBruteForce) {
  const BlockSet b = fixtures::synthetic_blocks(200, 40, 13, 3);
  for (const ClassIndexOptions o :
       {ClassIndexOptions{0.05, 2}, ClassIndexOptions{0.2, 3}, ClassIndexOptions{0.0, 0}, ClassIndexOptions{0.3, 12}}) {
    const ClassIndex index = build_class_index(b, 13, o);
    const double threshold = std::max(o.min_fraction * b.points, double(o.min_points));
    EXPECT_DOUBLE_EQ(index.threshold, threshold);
    for (int c = 0; c < 13; ++c) {
      std::vector<int64_t> want;
      int64_t points = 0;
      for (int64_t k = 0; k < b.size(); ++k) {
        int64_t n = 0;
        for (int p = 0; p < b.points; ++p) n += b.block_label(k)[p] == c;
        points += n;
        if (n > 0 && double(n) >= threshold) want.push_back(k);
      }
      EXPECT_EQ(index.blocks_of(c), want) << "class " << c;
      EXPECT_EQ(index.point_counts[size_t(c)], points);
    }
    EXPECT_GT(index.classes_with(1).size(), 10u);
  }
}

TEST(ClassIndex, UnlabelledIgnoredForeignLabelsRejected) {
  BlockSet b = fixtures::synthetic_blocks(10, 40, 4, 1);
  std::fill(b.label.begin() + 40 * 3, b.label.begin() + 40 * 4, kUnlabeled);
  const ClassIndex index = build_class_index(b, 4, {0.1, 1});
  for (int c = 0; c < 4; ++c) {
    EXPECT_FALSE(std::binary_search(index.blocks_of(c).begin(), index.blocks_of(c).end(), 3))
        << "block 3 is unlabelled";
  }
  b.label[40 * 5 + 7] = 9;
  EXPECT_THAT(
      [&] {
        build_class_index(b, 4, {0.1, 1});
      },
      ::testing::ThrowsMessage<Error>(::testing::HasSubstr("block 5 point 7")));
  EXPECT_THAT(
      [&] {
        build_class_index(b, 13, {0.05, 100});
      },
      ::testing::ThrowsMessage<Error>(::testing::HasSubstr("lower min_points")));
  EXPECT_THROW(index.blocks_of(4), Error);
}
