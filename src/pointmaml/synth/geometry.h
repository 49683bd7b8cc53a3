#pragma once
// Small value types of the scene generator: vectors, colours, poses and floor rectangles.
#include <algorithm>
#include <cmath>

namespace pointmaml::synth {

constexpr double kPi = 3.14159265358979323846;

struct Vec3 {
  double x = 0, y = 0, z = 0;
};
inline Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator*(Vec3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
inline Vec3 operator*(double s, Vec3 a) { return a * s; }
inline double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline double norm(Vec3 a) { return std::sqrt(dot(a, a)); }
inline Vec3 normalized(Vec3 a) {
  const double n = norm(a);
  return n > 0 ? a * (1.0 / n) : a;
}

/// Linear rgb in 0..255 (doubles so that shading does not round twice).
struct Rgb {
  double r = 0, g = 0, b = 0;
};
inline Rgb operator*(Rgb c, double s) { return {c.r * s, c.g * s, c.b * s}; }
inline Rgb operator+(Rgb a, Rgb b) { return {a.r + b.r, a.g + b.g, a.b + b.b}; }
inline Rgb mix(Rgb a, Rgb b, double t) { return a * (1.0 - t) + b * t; }

/// Where an object stands: `origin` is the centre of its footprint on its support (floor, table
/// top, wall base), local +x runs along its width, local +y points to its front, yaw about +z.
struct Pose {
  Vec3 origin;
  double yaw = 0;

  Vec3 axis_x() const { return {std::cos(yaw), std::sin(yaw), 0}; }
  Vec3 axis_y() const { return {-std::sin(yaw), std::cos(yaw), 0}; }
  /// Local coordinates → room coordinates.
  Vec3 apply(Vec3 local) const { return origin + axis_x() * local.x + axis_y() * local.y + Vec3{0, 0, local.z}; }
  /// A pose in this pose's frame → room frame.
  Pose compose(const Pose& child) const { return {apply(child.origin), yaw + child.yaw}; }
};

/// Axis-aligned rectangle on the floor (room frame), for occupancy.
struct Rect2 {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool overlaps(const Rect2& o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
  Rect2 grown(double m) const { return {x0 - m, y0 - m, x1 + m, y1 + m}; }
  double area() const { return std::max(0.0, x1 - x0) * std::max(0.0, y1 - y0); }
};

/// The floor footprint (axis-aligned bounds) of a width × depth rectangle placed at `pose`.
inline Rect2 footprint(const Pose& pose, double width, double depth) {
  const double c = std::abs(std::cos(pose.yaw)), s = std::abs(std::sin(pose.yaw));
  const double hx = 0.5 * (width * c + depth * s), hy = 0.5 * (width * s + depth * c);
  return {pose.origin.x - hx, pose.origin.y - hy, pose.origin.x + hx, pose.origin.y + hy};
}

}  // namespace pointmaml::synth
