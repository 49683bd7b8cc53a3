#include "pointmaml/data/block_features.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "pointmaml/core/check.h"
#include "pointmaml/data/local_geometry.h"

namespace pointmaml {

RoomFrame room_frame(const Room& room) {
  RoomFrame f;
  const int64_t n = room.size();
  if (n == 0) return f;
  double hi[3];
  for (int a = 0; a < 3; ++a) {
    f.lo[a] = std::numeric_limits<double>::infinity();
    hi[a] = -f.lo[a];
  }
  const float* xyz = room.xyz.data();
  for (int64_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      const double v = xyz[3 * i + a];
      PM_CHECK(std::isfinite(v), "room ", room.name, " point ", i, ": expected finite coordinates, got ", v);
      f.lo[a] = std::min(f.lo[a], v);
      hi[a] = std::max(hi[a], v);
    }
  }
  for (int a = 0; a < 3; ++a) f.extent[a] = hi[a] - f.lo[a];
  return f;
}

int64_t block_count(double extent, double block_size, double stride) {
  PM_CHECK(std::isfinite(extent) && extent >= 0 && extent / stride < 1e15, "blocks: expected a finite extent, got ",
           extent, " m for stride ", stride);
  int64_t n = 1;
  if (extent > block_size) n = static_cast<int64_t>(std::ceil((extent - block_size) / stride)) + 1;
  // Rounding in ceil may leave the last block just short of the maximum (or one block too many).
  auto covers = [&](int64_t k) { return static_cast<double>(k - 1) * stride + block_size >= extent; };
  while (!covers(n)) ++n;
  while (n > 1 && covers(n - 1)) --n;
  return n;
}

void blocks_holding(double s, double block_size, double stride, int64_t n, int64_t& lo, int64_t& hi) {
  lo = std::max<int64_t>(0, static_cast<int64_t>(std::ceil((s - block_size) / stride)) - 1);
  hi = std::min<int64_t>(n - 1, static_cast<int64_t>(std::floor(s / stride)) + 1);
  auto inside = [&](int64_t i) {
    const double x0 = static_cast<double>(i) * stride;
    return s >= x0 && s <= x0 + block_size;
  };
  while (lo <= hi && !inside(lo)) ++lo;
  while (hi >= lo && !inside(hi)) --hi;
}

void rederive_block_local(float* x, int64_t points, FeatureMode mode) {
  if (mode == FeatureMode::kPointNet || points == 0) return;
  double lo[3] = {1e30, 1e30, 1e30}, hi[3] = {-1e30, -1e30, -1e30};
  for (int64_t p = 0; p < points; ++p)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], static_cast<double>(x[p * kFeatureDim + a]));
      hi[a] = std::max(hi[a], static_cast<double>(x[p * kFeatureDim + a]));
    }
  for (int64_t p = 0; p < points; ++p) {
    float* q = x + p * kFeatureDim;
    for (int a = 0; a < 3; ++a) {
      const double d = q[a] - lo[a], ext = hi[a] - lo[a];
      q[a] = static_cast<float>(d);
      if (mode != FeatureMode::kGeometry)
        q[6 + a] = mode == FeatureMode::kBlockNormalized && ext > 0 ? static_cast<float>(d / ext) : 0.0f;
    }
  }
}

void block_features(const Room& room, const RoomFrame& frame, FeatureMode mode, double block_size, double stride,
                    int64_t bx, int64_t by, const int64_t* rows, int64_t count, const float* geometry, float* out) {
  PM_CHECK(mode != FeatureMode::kGeometry || geometry != nullptr,
           "block features: geometry features need the room's local geometry (room ", room.name, ")");
  const float* xyz = room.xyz.data();
  const double x0 = static_cast<double>(bx) * stride, y0 = static_cast<double>(by) * stride;
  double bmin[3] = {0, 0, 0}, bext[3] = {0, 0, 0};
  if (mode != FeatureMode::kPointNet && count > 0) {
    double bmax[3];
    for (int a = 0; a < 3; ++a) {
      bmin[a] = std::numeric_limits<double>::infinity();
      bmax[a] = -bmin[a];
    }
    for (int64_t q = 0; q < count; ++q)
      for (int a = 0; a < 3; ++a) {
        const double s = static_cast<double>(xyz[3 * rows[q] + a]) - frame.lo[a];
        bmin[a] = std::min(bmin[a], s);
        bmax[a] = std::max(bmax[a], s);
      }
    for (int a = 0; a < 3; ++a) bext[a] = bmax[a] - bmin[a];
  }
  const bool has_rgb = room.has_rgb();
  for (int64_t q = 0; q < count; ++q, out += kFeatureDim) {
    const int64_t r = rows[q];
    double s[3];
    for (int a = 0; a < 3; ++a) s[a] = static_cast<double>(xyz[3 * r + a]) - frame.lo[a];
    if (mode == FeatureMode::kPointNet) {
      out[0] = static_cast<float>(s[0] - (x0 + block_size / 2));
      out[1] = static_cast<float>(s[1] - (y0 + block_size / 2));
      out[2] = static_cast<float>(s[2]);
      for (int a = 0; a < 3; ++a) out[6 + a] = frame.extent[a] > 0 ? static_cast<float>(s[a] / frame.extent[a]) : 0.0f;
    } else {
      for (int a = 0; a < 3; ++a) {
        const double d = s[a] - bmin[a];
        out[a] = static_cast<float>(d);
        if (mode == FeatureMode::kGeometry)
          out[6 + a] = geometry[kGeometryDim * r + a];
        else
          out[6 + a] = mode == FeatureMode::kBlockNormalized && bext[a] > 0 ? static_cast<float>(d / bext[a]) : 0.0f;
      }
    }
    for (int a = 0; a < 3; ++a)
      out[3 + a] = has_rgb ? static_cast<float>(room.rgb[static_cast<size_t>(3 * r + a)] / 255.0) : 0.0f;
  }
}

const float* geometry_for(const Room& room, FeatureMode mode, std::vector<float>* cache, std::vector<float>& storage) {
  if (mode != FeatureMode::kGeometry) return nullptr;
  std::vector<float>& g = cache ? *cache : storage;
  if (g.empty()) g = local_geometry(room);
  PM_CHECK(g.size() == static_cast<size_t>(kGeometryDim * room.size()), "block features: room ", room.name, " has ",
           room.size(), " points; the cached local geometry has ", g.size() / kGeometryDim);
  return g.data();
}

}  // namespace pointmaml
