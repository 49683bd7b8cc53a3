#include "pointmaml/data/block_set.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <unordered_map>

#include "pointmaml/core/check.h"

namespace pointmaml {

const char* feature_mode_name(FeatureMode mode) {
  switch (mode) {
    case FeatureMode::kPointNet:
      return "pointnet";
    case FeatureMode::kBlockNormalized:
      return "normalized";
    case FeatureMode::kXyzRgb:
      return "xyzrgb";
    case FeatureMode::kGeometry:
      return "geometry";
  }
  return "?";
}

FeatureMode parse_feature_mode(const std::string& name) {
  for (FeatureMode m :
       {FeatureMode::kPointNet, FeatureMode::kBlockNormalized, FeatureMode::kXyzRgb, FeatureMode::kGeometry})
    if (name == feature_mode_name(m)) return m;
  fail(cat("features: expected one of pointnet, normalized, xyzrgb, geometry; got '", name, "'"));
}

const char* padding_name(Padding padding) { return padding == Padding::kRepeat ? "repeat" : "ignored"; }

Padding parse_padding(const std::string& name) {
  if (name == "repeat") return Padding::kRepeat;
  if (name == "ignored") return Padding::kIgnored;
  fail(cat("padding: expected one of repeat, ignored; got '", name, "'"));
}

void append_blocks(BlockSet& all, const BlockSet& more) {
  if (more.size() == 0) return;
  if (all.size() == 0 && all.room_names.empty()) {
    all.points = more.points;
    all.features = more.features;
    all.block_size = more.block_size;
    all.stride = more.stride;
    all.voxel = more.voxel;
    all.padding = more.padding;
  }
  PM_CHECK(all.points == more.points, "append_blocks: expected blocks of ", all.points, " points, got ", more.points);
  PM_CHECK(all.features == more.features, "append_blocks: expected blocks with ", feature_mode_name(all.features),
           " features, got ", feature_mode_name(more.features), "; make all block files with the same --features");
  PM_CHECK(all.padding == more.padding, "append_blocks: expected blocks padded by ", padding_name(all.padding),
           ", got ", padding_name(more.padding), "; make all block files with the same --padding");
  PM_CHECK(all.voxel == more.voxel, "append_blocks: expected blocks voxelised at ", all.voxel, " m, got ", more.voxel,
           "; make all block files with the same --voxel");
  if (all.block_size != more.block_size) all.block_size = 0.0;
  if (all.stride != more.stride) all.stride = 0.0;
  std::unordered_map<std::string, int32_t> index;
  for (size_t i = 0; i < all.room_names.size(); ++i) index[all.room_names[i]] = static_cast<int32_t>(i);
  std::vector<int32_t> remap(more.room_names.size());
  for (size_t i = 0; i < more.room_names.size(); ++i) {
    auto it = index.find(more.room_names[i]);
    if (it == index.end()) {
      it = index.emplace(more.room_names[i], static_cast<int32_t>(all.room_names.size())).first;
      all.room_names.push_back(more.room_names[i]);
    }
    remap[i] = it->second;
  }
  const bool had_index = all.point_index.size() == all.label.size();
  all.data.insert(all.data.end(), more.data.begin(), more.data.end());
  all.label.insert(all.label.end(), more.label.begin(), more.label.end());
  for (int32_t r : more.room) all.room.push_back(r < 0 ? -1 : remap[static_cast<size_t>(r)]);
  if (had_index && more.point_index.size() == more.label.size()) {
    all.point_index.insert(all.point_index.end(), more.point_index.begin(), more.point_index.end());
  } else {
    all.point_index.clear();
  }
  if (more.with_replacement.size() == static_cast<size_t>(more.size())) {
    all.with_replacement.insert(all.with_replacement.end(), more.with_replacement.begin(), more.with_replacement.end());
  } else {
    all.with_replacement.resize(static_cast<size_t>(all.size()), 0);
  }
}

BlockSet subset_blocks(const BlockSet& blocks, const std::vector<int64_t>& ids) {
  BlockSet out;
  out.points = blocks.points;
  out.features = blocks.features;
  out.block_size = blocks.block_size;
  out.stride = blocks.stride;
  out.room_names = blocks.room_names;
  out.class_names = blocks.class_names;
  const int64_t n = blocks.size();
  const size_t p = static_cast<size_t>(blocks.points);
  const bool has_room = blocks.room.size() == static_cast<size_t>(n);
  const bool has_index = blocks.point_index.size() == blocks.label.size();
  const bool has_repl = blocks.with_replacement.size() == static_cast<size_t>(n);
  out.data.reserve(ids.size() * p * kFeatureDim);
  out.label.reserve(ids.size() * p);
  for (int64_t b : ids) {
    PM_CHECK(b >= 0 && b < n, "subset_blocks: expected block ids in [0, ", n, "), got ", b);
    const size_t ub = static_cast<size_t>(b);
    out.data.insert(out.data.end(), blocks.data.begin() + static_cast<std::ptrdiff_t>(ub * p * kFeatureDim),
                    blocks.data.begin() + static_cast<std::ptrdiff_t>((ub + 1) * p * kFeatureDim));
    out.label.insert(out.label.end(), blocks.label.begin() + static_cast<std::ptrdiff_t>(ub * p),
                     blocks.label.begin() + static_cast<std::ptrdiff_t>((ub + 1) * p));
    out.room.push_back(has_room ? blocks.room[ub] : -1);
    if (has_index) {
      out.point_index.insert(out.point_index.end(), blocks.point_index.begin() + static_cast<std::ptrdiff_t>(ub * p),
                             blocks.point_index.begin() + static_cast<std::ptrdiff_t>((ub + 1) * p));
    }
    out.with_replacement.push_back(has_repl ? blocks.with_replacement[ub] : 0);
  }
  return out;
}

void check_blocks_match(const BlocksPreset& b, const BlockSet& blocks, const std::string& where) {
  PM_CHECK(b.points == 0 || b.points == blocks.points, where, ": the preset is made for blocks of ", b.points,
           " points (blocks.points), these have ", blocks.points, "; cut them with `pointmaml blocks --points ",
           b.points, "` or use a preset for ", blocks.points, "-point blocks");
  auto same = [](double a, double c) { return std::abs(a - c) <= 1e-6 * std::max(1.0, std::abs(a)); };
  PM_CHECK(b.block_size == 0 || blocks.block_size == 0 || same(b.block_size, blocks.block_size), where,
           ": the preset is made for ", b.block_size, " m blocks (blocks.block_size), these are ", blocks.block_size,
           " m; cut them with `pointmaml blocks --block-size ", b.block_size, "`");
  PM_CHECK(b.stride == 0 || blocks.stride == 0 || same(b.stride, blocks.stride), where,
           ": the preset is made for blocks at a ", b.stride, " m stride (blocks.stride), these are at ", blocks.stride,
           " m; cut them with `pointmaml blocks --stride ", b.stride, "`");
  PM_CHECK(same(b.voxel, blocks.voxel), where, ": the preset is made for blocks voxelised at ", b.voxel,
           " m (blocks.voxel), these at ", blocks.voxel, " m; cut them with `pointmaml blocks --voxel ", b.voxel, "`");
  PM_CHECK(b.features.empty() || b.features == feature_mode_name(blocks.features), where,
           ": the preset is made for blocks with ", b.features, " features (blocks.features), these have ",
           feature_mode_name(blocks.features), "; cut them with `pointmaml blocks --features ", b.features, "`");
  PM_CHECK(b.padding.empty() || b.padding == padding_name(blocks.padding), where,
           ": the preset is made for blocks padded by ", b.padding, " (blocks.padding), these by ",
           padding_name(blocks.padding), "; cut them with `pointmaml blocks --padding ", b.padding, "`");
}

}  // namespace pointmaml
