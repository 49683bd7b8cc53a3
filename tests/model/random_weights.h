#pragma once
// PointNet weights and statistics for tests of the inference paths: init_pointnet gives γ = 1,
// β = 0 and identity T-Nets, under which folding mistakes would cancel out.
#include "pointmaml/model/pointnet.h"

namespace pointmaml::fixtures {

/// A small PointNet for tests: `width` of the paper's channels, no dropout.
inline PointNetOptions small_pointnet(double width, int classes, Norm norm = Norm::kBatch) {
  PointNetOptions o;
  o.width = width;
  o.classes = classes;
  o.dropout = 0.0;
  o.norm = norm;
  return o;
}

/// γ ~ U(0.5, 1.5), β ~ N(0, 0.2²), T-Net output layers ~ N(0, 0.05²); the rest as init_pointnet.
inline Params random_pointnet(const PointNetOptions& o, uint64_t seed) {
  Params p = init_pointnet(o, seed);
  at::manual_seed(static_cast<int64_t>(seed));
  for (const auto& name : p.names()) {
    at::Tensor& t = p.at(name);
    if (name.find("bn") != std::string::npos) {
      t = name.find(".weight") != std::string::npos ? at::rand_like(t) + 0.5 : at::randn_like(t) * 0.2;
    }
    if (name.find(".out.") != std::string::npos) t = at::randn_like(t) * 0.05;
  }
  return p;
}

/// Running means ~ N(0, 0.3²), variances ~ U(0.25, 1.75).
inline Params random_running_stats(const Params& p, const PointNetOptions& o) {
  Params s = init_running_stats(p, o);
  for (const auto& name : s.names()) {
    at::Tensor& t = s.at(name);
    t = name.find("mean") != std::string::npos ? at::randn_like(t) * 0.3 : at::rand_like(t) * 1.5 + 0.25;
  }
  return s;
}

}  // namespace pointmaml::fixtures
