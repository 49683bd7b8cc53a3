#include "pointmaml/data/blocks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/data/block_features.h"

namespace pointmaml {
namespace {

// More grid cells than this means the coordinates are not in metres (or a stray point is far off).
constexpr int64_t kMaxGridCells = 4'000'000;
// Point-in-block memberships (N · overlap): beyond this the stride is far too small for the room.
constexpr int64_t kMaxMemberships = int64_t{1} << 30;

void check_room(const Room& room) {
  PM_CHECK(room.xyz.size() % 3 == 0, "make_blocks: room ", room.name, ": expected xyz of size 3·P, got ",
           room.xyz.size(), " values");
  const int64_t n = room.size();
  PM_CHECK(room.rgb.empty() || static_cast<int64_t>(room.rgb.size()) == 3 * n, "make_blocks: room ", room.name,
           ": expected rgb of ", 3 * n, " values (or none), got ", room.rgb.size());
  PM_CHECK(room.label.empty() || static_cast<int64_t>(room.label.size()) == n, "make_blocks: room ", room.name,
           ": expected ", n, " labels (or none), got ", room.label.size());
  for (size_t i = 0; i < room.label.size(); ++i) {
    PM_CHECK(room.label[i] >= 0 && room.label[i] < kPadLabel, "make_blocks: room ", room.name, " point ", i,
             ": expected a class index in [0, ", int(kPadLabel), "), got ", room.label[i]);
  }
  PM_CHECK(n < static_cast<int64_t>(std::numeric_limits<uint32_t>::max()), "make_blocks: room ", room.name,
           ": expected fewer than 2^32 points, got ", n);
}

// Every point binned into the blocks containing it (counting sort): members of block b are
// members[offset[b] .. offset[b+1]), in ascending row order.
struct Membership {
  std::vector<int64_t> offset;          // [nx·ny + 1]
  std::unique_ptr<uint32_t[]> members;  // [offset.back()]
  int64_t count(int64_t b) const { return offset[static_cast<size_t>(b) + 1] - offset[static_cast<size_t>(b)]; }
  const uint32_t* of(int64_t b) const { return members.get() + offset[static_cast<size_t>(b)]; }
};

// A point's blocks form a rectangle of block indices, kept from the counting pass for the filling
// pass. Scratch buffers are written before being read: left uninitialised (zeroing them costs more
// than the binning itself).
Membership bin_points(const Room& room, const RoomFrame& frame, double size, double stride, int64_t nx, int64_t ny) {
  const int64_t n = room.size();
  const float* xyz = room.xyz.data();
  const double* lo = frame.lo;
  Membership out;
  std::unique_ptr<int32_t[]> first_i(new int32_t[static_cast<size_t>(n)]), first_j(new int32_t[static_cast<size_t>(n)]);
  std::unique_ptr<uint8_t[]> count_i(new uint8_t[static_cast<size_t>(n)]), count_j(new uint8_t[static_cast<size_t>(n)]);
  std::vector<int64_t>& offset = out.offset;
  offset.assign(static_cast<size_t>(nx * ny + 1), 0);
  for (int64_t p = 0; p < n; ++p) {
    int64_t ilo, ihi, jlo, jhi;
    blocks_holding(static_cast<double>(xyz[3 * p]) - lo[0], size, stride, nx, ilo, ihi);
    blocks_holding(static_cast<double>(xyz[3 * p + 1]) - lo[1], size, stride, ny, jlo, jhi);
    const size_t up = static_cast<size_t>(p);
    first_i[up] = static_cast<int32_t>(ilo);
    first_j[up] = static_cast<int32_t>(jlo);
    count_i[up] = static_cast<uint8_t>(ihi - ilo + 1);
    count_j[up] = static_cast<uint8_t>(jhi - jlo + 1);
    for (int64_t i = ilo; i <= ihi; ++i)
      for (int64_t j = jlo; j <= jhi; ++j) ++offset[static_cast<size_t>(i * ny + j) + 1];
  }
  for (size_t b = 1; b < offset.size(); ++b) offset[b] += offset[b - 1];
  PM_CHECK(offset.back() <= kMaxMemberships, "make_blocks: room ", room.name, ": ", n, " points fall in ",
           offset.back(), " block slots with block_size ", size, " and stride ", stride, "; expected at most ",
           kMaxMemberships, "; use a larger stride");
  out.members.reset(new uint32_t[static_cast<size_t>(offset.back())]);
  std::vector<int64_t> cursor(offset.begin(), offset.end() - 1);
  for (int64_t p = 0; p < n; ++p) {
    const size_t up = static_cast<size_t>(p);
    for (int64_t i = first_i[up], ie = i + count_i[up]; i < ie; ++i) {
      for (int64_t j = first_j[up], je = j + count_j[up]; j < je; ++j) {
        out.members[static_cast<size_t>(cursor[static_cast<size_t>(i * ny + j)]++)] = static_cast<uint32_t>(p);
      }
    }
  }
  return out;
}

// COSeg's voxel filter: one random point of each `voxel`-sided cube (cubes counted from the
// block's minimum corner); the kept rows in ascending order of (cube, random tie).
std::vector<uint32_t> voxel_filter(const Room& room, const uint32_t* m, int64_t count, double voxel, Rng& rng) {
  const float* xyz = room.xyz.data();
  double lo[3] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                  std::numeric_limits<double>::infinity()};
  for (int64_t q = 0; q < count; ++q)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], static_cast<double>(xyz[3 * int64_t{m[q]} + a]));
  struct Key {
    uint64_t cube, tie;
    uint32_t row;
  };
  std::vector<Key> keys(static_cast<size_t>(count));
  constexpr uint64_t kAxis = (uint64_t{1} << 21) - 1;  // 2^21 cubes per axis: 42 km at 2 cm
  for (int64_t q = 0; q < count; ++q) {
    uint64_t cube = 0;
    for (int a = 0; a < 3; ++a) {
      const double c = std::floor((static_cast<double>(xyz[3 * int64_t{m[q]} + a]) - lo[a]) / voxel);
      cube |= std::min(static_cast<uint64_t>(c), kAxis) << (21 * a);
    }
    keys[static_cast<size_t>(q)] = {cube, rng.next_u64(), m[q]};
  }
  std::sort(keys.begin(), keys.end(),
            [](const Key& a, const Key& b) { return a.cube != b.cube ? a.cube < b.cube : a.tie < b.tie; });
  std::vector<uint32_t> kept;
  for (size_t i = 0; i < keys.size(); ++i)
    if (i == 0 || keys[i].cube != keys[i - 1].cube) kept.push_back(keys[i].row);
  return kept;
}

// The P rows of one block: drawn without replacement when it has enough points; returns whether
// points repeat.
bool sample_rows(const uint32_t* m, int64_t count, int64_t P, Rng& rng, int64_t* rows) {
  if (count >= P) {
    const std::vector<int64_t> pick = rng.choose(count, P);
    for (int64_t q = 0; q < P; ++q) rows[q] = m[pick[static_cast<size_t>(q)]];
    return false;
  }
  // As PointNet: every point once, then random repeats to fill the block.
  for (int64_t q = 0; q < count; ++q) rows[q] = m[q];
  for (int64_t q = count; q < P; ++q) rows[q] = m[rng.uniform_int(count)];
  return true;
}

// An empty set carrying the options and the room's names; `num_blocks` blocks of zeros.
BlockSet empty_blocks(const Room& room, const BlockOptions& options, int64_t num_blocks) {
  BlockSet out;
  out.points = options.points;
  out.features = options.features;
  out.block_size = options.block_size;
  out.stride = options.stride;
  out.voxel = options.voxel;
  out.padding = options.padding;
  out.room_names = {room.name};
  out.class_names = room.class_names;
  const int64_t P = options.points;
  out.data.assign(static_cast<size_t>(num_blocks * P * kFeatureDim), 0.0f);
  out.label.assign(static_cast<size_t>(num_blocks * P), kUnlabeled);
  out.point_index.resize(static_cast<size_t>(num_blocks * P));
  out.room.assign(static_cast<size_t>(num_blocks), 0);
  out.with_replacement.assign(static_cast<size_t>(num_blocks), 0);
  return out;
}

}  // namespace

void validate(const BlockOptions& o) {
  PM_CHECK(std::isfinite(o.block_size) && o.block_size > 0, "blocks: expected block_size > 0 metres, got ",
           o.block_size);
  PM_CHECK(std::isfinite(o.stride) && o.stride > 0 && o.stride <= o.block_size,
           "blocks: expected 0 < stride <= block_size (", o.block_size, "), got ", o.stride,
           "; a larger stride would leave gaps between blocks");
  PM_CHECK(o.block_size / o.stride <= 200, "blocks: expected stride >= block_size / 200 (", o.block_size / 200,
           "), got ", o.stride, "; every point would be copied into tens of thousands of blocks");
  PM_CHECK(o.points >= 1, "blocks: expected points per block >= 1, got ", o.points);
  PM_CHECK(o.min_points >= 0, "blocks: expected min_points >= 0, got ", o.min_points);
  PM_CHECK(std::isfinite(o.voxel) && o.voxel >= 0 && o.voxel < o.block_size,
           "blocks: expected 0 <= voxel < block_size (", o.block_size, ") metres, got ", o.voxel);
}

uint64_t room_stream(const std::string& room_name) {
  uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : room_name) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

BlockSet make_blocks(const Room& room, const BlockOptions& options) {
  validate(options);
  check_room(room);
  const int64_t n = room.size();
  if (n == 0) return empty_blocks(room, options, 0);

  const RoomFrame frame = room_frame(room);
  const double* ext = frame.extent;
  const double size = options.block_size, stride = options.stride;
  const int64_t nx = block_count(ext[0], size, stride);
  const int64_t ny = block_count(ext[1], size, stride);
  PM_CHECK(nx <= kMaxGridCells && ny <= kMaxGridCells && nx * ny <= kMaxGridCells, "make_blocks: room ", room.name,
           " spans ", ext[0], " × ", ext[1], " (", nx, " × ", ny,
           " blocks); expected coordinates in metres and at most ", kMaxGridCells,
           " blocks; check the units or remove far-off points");
  const Membership blocks = bin_points(room, frame, size, stride, nx, ny);

  std::vector<float> own_geometry;
  const float* geometry = geometry_for(room, options.features, options.geometry_cache, own_geometry);
  std::vector<int64_t> kept;
  const int64_t min_points = std::max(options.min_points, 1);
  for (int64_t b = 0; b < nx * ny; ++b) {
    if (blocks.count(b) >= min_points) kept.push_back(b);
  }
  const int64_t num_blocks = static_cast<int64_t>(kept.size());
  const int64_t P = options.points;
  BlockSet out = empty_blocks(room, options, num_blocks);
  Rng rng = Rng::derive(options.seed, options.stream_by_name ? room_stream(room.name) : 0);
  for (int64_t k = 0; k < num_blocks; ++k) {
    const int64_t b = kept[static_cast<size_t>(k)];
    int64_t* rows = out.point_index.data() + k * P;
    const uint32_t* members = blocks.of(b);
    int64_t count = blocks.count(b);
    std::vector<uint32_t> voxelised;
    if (options.voxel > 0) {
      voxelised = voxel_filter(room, members, count, options.voxel, rng);
      members = voxelised.data();
      count = static_cast<int64_t>(voxelised.size());
    }
    const bool repeats = sample_rows(members, count, P, rng, rows);
    out.with_replacement[static_cast<size_t>(k)] = repeats;
    block_features(room, frame, options.features, size, stride, b / ny, b % ny, rows, P, geometry,
                   out.data.data() + k * P * kFeatureDim);
    uint8_t* l = out.label.data() + k * P;
    if (room.has_label()) {
      for (int64_t q = 0; q < P; ++q) l[q] = static_cast<uint8_t>(room.label[static_cast<size_t>(rows[q])]);
    }
    // sample_rows puts every point first and the repeats after them.
    if (repeats && options.padding == Padding::kIgnored) std::fill(l + count, l + P, kPadLabel);
  }
  return out;
}

std::vector<int64_t> cell_point_counts(const Room& room, double side) {
  PM_CHECK(std::isfinite(side) && side > 0, "blocks: expected a block size > 0 m, got ", side);
  if (room.size() == 0) return {};
  const RoomFrame frame = room_frame(room);
  const int64_t ny = static_cast<int64_t>(std::floor(frame.extent[1] / side)) + 1;
  std::vector<int64_t> cells(static_cast<size_t>(room.size()));
  for (int64_t i = 0; i < room.size(); ++i) {
    const int64_t cx = static_cast<int64_t>(std::floor((room.xyz[static_cast<size_t>(3 * i)] - frame.lo[0]) / side));
    const int64_t cy =
        static_cast<int64_t>(std::floor((room.xyz[static_cast<size_t>(3 * i + 1)] - frame.lo[1]) / side));
    cells[static_cast<size_t>(i)] = cx * ny + cy;
  }
  std::sort(cells.begin(), cells.end());
  std::vector<int64_t> counts;
  for (size_t i = 0; i < cells.size();) {
    size_t j = i;
    while (j < cells.size() && cells[j] == cells[i]) ++j;
    counts.push_back(static_cast<int64_t>(j - i));
    i = j;
  }
  return counts;
}

namespace {

// Median point count over the occupied side × side cells of the room's x–y grid.
int64_t median_cell_points(const Room& room, double side) {
  std::vector<int64_t> counts = cell_point_counts(room, side);
  if (counts.empty()) return 0;
  std::nth_element(counts.begin(), counts.begin() + static_cast<std::ptrdiff_t>(counts.size() / 2), counts.end());
  return counts[counts.size() / 2];
}

}  // namespace

double block_size_for_density(const Room& room, double base, std::string* why) {
  PM_CHECK(std::isfinite(base) && base > 0, "blocks: expected a block size > 0 m, got ", base);
  if (why) why->clear();
  if (room.size() == 0) return base;
  const int64_t at_base = median_cell_points(room, base);
  double side = base;
  int64_t median = at_base;
  while (median < kMinMedianBlockPoints && side < 8 * base) {
    side *= 2;
    median = median_cell_points(room, side);
  }
  if (why && side != base)
    *why = cat(room.name, ": ", side, " m blocks instead of the model's ", base, " m: its ", base,
               " m blocks hold a median of ", at_base, " points (expected >= ", kMinMedianBlockPoints, "), its ", side,
               " m blocks ", median);
  return side;
}

double block_size_for_scans(const Room& support, const Room& scan, double base, std::string* why) {
  std::string for_scan;
  const double a = block_size_for_density(support, base, why);
  if (&support == &scan) return a;
  const double b = block_size_for_density(scan, base, &for_scan);
  if (b <= a) return a;
  if (why) *why = for_scan + " (the scan the support labels)";
  return b;
}

}  // namespace pointmaml
