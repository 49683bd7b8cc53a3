#include "pointmaml/data/levelling.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>

#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/core/rng.h"

namespace pointmaml {
namespace {

constexpr int kSample = 20000, kTries = 300;
// A second plane parallel to the dominant one, this far from it (m) and holding this share of the
// points, makes the scan a room: its floor and ceiling.
constexpr double kRoomHeight = 1.5, kSecondPlaneShare = 0.05;
constexpr double kPi = 3.14159265358979323846;

struct Axis {
  UpAxis up;
  const char* name;
  Eigen::Vector3d dir;
};
const Axis kAxes[] = {{UpAxis::kAuto, "auto", {0, 0, 1}},  {UpAxis::kX, "x", {1, 0, 0}},
                      {UpAxis::kMinusX, "-x", {-1, 0, 0}}, {UpAxis::kY, "y", {0, 1, 0}},
                      {UpAxis::kMinusY, "-y", {0, -1, 0}}, {UpAxis::kZ, "z", {0, 0, 1}},
                      {UpAxis::kMinusZ, "-z", {0, 0, -1}}};

// The rotation taking the unit vector u to +z, turning about u × z (Rodrigues); u = −z: half a
// turn about x.
Eigen::Matrix3d to_z(const Eigen::Vector3d& u) {
  const Eigen::Vector3d z(0, 0, 1);
  const double c = u.dot(z);
  if (c < -1 + 1e-12) return Eigen::Vector3d(1, -1, -1).asDiagonal();
  const Eigen::Vector3d v = u.cross(z);
  Eigen::Matrix3d k;
  k << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return Eigen::Matrix3d::Identity() + k + k * k / (1 + c);
}

struct Plane {
  Eigen::Vector3d normal{0, 0, 1}, at{0, 0, 0};
  int64_t inliers = 0;
};

// The plane through most of `s` (within kPlaneDistance), refitted by least squares on its inliers.
Plane dominant_plane(const std::vector<Eigen::Vector3d>& s, Rng& rng) {
  Plane best;
  const int64_t n = static_cast<int64_t>(s.size());
  for (int t = 0; t < kTries; ++t) {
    const Eigen::Vector3d& a = s[static_cast<size_t>(rng.uniform_int(n))];
    const Eigen::Vector3d& b = s[static_cast<size_t>(rng.uniform_int(n))];
    const Eigen::Vector3d& c = s[static_cast<size_t>(rng.uniform_int(n))];
    Eigen::Vector3d nrm = (b - a).cross(c - a);
    if (nrm.norm() < 1e-12) continue;
    nrm.normalize();
    int64_t in = 0;
    for (const auto& p : s) in += std::abs((p - a).dot(nrm)) < kPlaneDistance;
    if (in > best.inliers) best = {nrm, a, in};
  }
  if (best.inliers < 3) return best;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  int64_t m = 0;
  for (const auto& p : s)
    if (std::abs((p - best.at).dot(best.normal)) < kPlaneDistance) mean += p, ++m;
  mean /= static_cast<double>(m);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : s)
    if (std::abs((p - best.at).dot(best.normal)) < kPlaneDistance) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(cov);
  best.normal = eig.eigenvectors().col(0).normalized();
  best.at = mean;
  return best;
}

Levelling with_rotation(const Eigen::Vector3d& up, Levelling l) {
  const Eigen::Matrix3d r = to_z(up);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) l.rotation[static_cast<size_t>(3 * i + j)] = static_cast<float>(r(i, j));
  l.up = {up.x(), up.y(), up.z()};
  l.tilt_degrees = std::acos(std::clamp(up.z(), -1.0, 1.0)) * 180 / kPi;
  l.rotated = true;
  return l;
}

}  // namespace

UpAxis parse_up_axis(const std::string& name) {
  for (const auto& a : kAxes)
    if (name == a.name) return a.up;
  fail(cat("--up: expected auto, x, -x, y, -y, z or -z, got '", name, "'"));
}

std::string up_axis_name(UpAxis up) {
  for (const auto& a : kAxes)
    if (a.up == up) return a.name;
  return "auto";
}

std::vector<std::string> up_axis_names() {
  std::vector<std::string> names;
  for (const auto& a : kAxes) names.emplace_back(a.name);
  return names;
}

Levelling find_levelling(const Room& room, UpAxis up) {
  Levelling l;
  if (up == UpAxis::kZ) return l;
  if (up != UpAxis::kAuto) {
    for (const auto& a : kAxes)
      if (a.up == up) l = with_rotation(a.dir, l);
    l.why = fmt::format("the file's {} is up (--up): turned to z", up_axis_name(up));
    return l;
  }
  const int64_t n = room.size();
  if (n < 3) return l;
  // A fixed stream: the same scan is levelled the same way by every command (label, segment).
  Rng rng(0x1e7e11e5ULL);
  std::vector<int64_t> rows(static_cast<size_t>(n));
  if (n > kSample)
    rows = rng.choose(n, kSample);
  else
    for (int64_t i = 0; i < n; ++i) rows[static_cast<size_t>(i)] = i;
  std::vector<Eigen::Vector3d> s;
  s.reserve(rows.size());
  for (int64_t r : rows) {
    const float* p = &room.xyz[static_cast<size_t>(3 * r)];
    if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])) s.emplace_back(p[0], p[1], p[2]);
  }
  if (s.size() < 3) return l;
  const Plane plane = dominant_plane(s, rng);
  l.plane_share = static_cast<double>(plane.inliers) / static_cast<double>(s.size());
  // Up is the side of the plane the sensor saw it from, in the sensor's frame (Room::sensor_frame).
  // Else, where a second plane parallel to it lies more than kRoomHeight away (a room's floor and
  // ceiling), up is from the one nearer the rest of the points (furniture stands low) to the other;
  // else the side holding more of the points off the plane: what stands on it.
  const double sensor = -plane.at.dot(plane.normal);  // the origin's height over the plane
  std::vector<double> h;
  h.reserve(s.size());
  for (const auto& p : s) h.push_back((p - plane.at).dot(plane.normal));
  bool flip = false;
  if (room.sensor_frame && std::abs(sensor) > 0.1) {
    flip = sensor < 0;
  } else {
    // The most populated slab (2 kPlaneDistance thick) more than kRoomHeight off the plane.
    std::map<int64_t, int64_t> slabs;
    for (double v : h)
      if (std::abs(v) > kRoomHeight) ++slabs[static_cast<int64_t>(std::floor(v / (2 * kPlaneDistance)))];
    std::pair<int64_t, int64_t> other{0, 0};
    for (const auto& [slab, count] : slabs)
      if (count > other.second) other = {slab, count};
    if (static_cast<double>(other.second) >= kSecondPlaneShare * static_cast<double>(h.size())) {
      const double far = (static_cast<double>(other.first) + 0.5) * 2 * kPlaneDistance;
      std::vector<double> rest;  // neither plane's points
      for (double v : h)
        if (std::abs(v) > kPlaneDistance && std::abs(v - far) > 2 * kPlaneDistance) rest.push_back(v);
      if (!rest.empty()) {
        auto mid = rest.begin() + static_cast<std::ptrdiff_t>(rest.size() / 2);
        std::nth_element(rest.begin(), mid, rest.end());
        // The floor is the plane nearer the rest's median; up points from it to the other.
        const bool floor_is_this = std::abs(*mid) < std::abs(*mid - far);
        flip = floor_is_this ? far < 0 : far > 0;
      }
    } else {
      int64_t above = 0, below = 0;
      for (double v : h) above += v > kPlaneDistance, below += v < -kPlaneDistance;
      flip = above < below;
    }
  }
  const Eigen::Vector3d normal = flip ? Eigen::Vector3d(-plane.normal) : plane.normal;
  const double tilt = std::acos(std::min(1.0, std::abs(normal.z()))) * 180 / kPi;
  const std::string seen =
      fmt::format("its dominant plane ({:.0f}% of the points, normal ({:.2f}, {:.2f}, {:.2f})) is {:.1f}° from level",
                  100 * l.plane_share, normal.x(), normal.y(), normal.z(), tilt);
  if (l.plane_share < kMinPlaneShare || tilt < kMinTiltDegrees || tilt > kMaxTiltDegrees) {
    l.tilt_degrees = std::acos(std::clamp(normal.z(), -1.0, 1.0)) * 180 / kPi;
    l.why = seen + ": kept as it is";
    return l;
  }
  l = with_rotation(normal, l);
  l.why = seen + ": turned level (--up z keeps the file's frame)";
  return l;
}

void apply_levelling(Room& room, const Levelling& l) {
  if (!l.rotated) return;
  std::array<double, 9> r;
  std::copy(l.rotation.begin(), l.rotation.end(), r.begin());
  for (size_t i = 0; i + 2 < room.xyz.size(); i += 3) {  // in double: far coordinates keep their millimetres
    const double x = room.xyz[i], y = room.xyz[i + 1], z = room.xyz[i + 2];
    room.xyz[i] = static_cast<float>(r[0] * x + r[1] * y + r[2] * z);
    room.xyz[i + 1] = static_cast<float>(r[3] * x + r[4] * y + r[5] * z);
    room.xyz[i + 2] = static_cast<float>(r[6] * x + r[7] * y + r[8] * z);
  }
}

Levelling level_scan(Room& room, UpAxis up, const std::string& what, std::vector<float>* file_xyz) {
  const Levelling l = find_levelling(room, up);
  if (file_xyz != nullptr) *file_xyz = l.rotated ? room.xyz : std::vector<float>();
  apply_levelling(room, l);
  if (l.rotated) log::info("level: {}: {}", what, l.why);
  return l;
}

}  // namespace pointmaml
