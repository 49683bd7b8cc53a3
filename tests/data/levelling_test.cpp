// Levelling: a tilted tabletop is turned level, level and wall-dominated scenes are left alone,
// named axes go to z, and a real Kinect scene in its camera frame comes out with a flat table.
#include "pointmaml/data/levelling.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "io/io_fixture.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/io/cloud_io.h"

namespace pointmaml {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A 1.2 × 0.8 m table (z = 0, 6,000 points, millimetre noise, label 0) and three boxes standing on
// it (10–25 cm tall, 4,000 points on their tops and sides, label 1).
Room tabletop() {
  Room r;
  Rng rng(7);
  auto add = [&](double x, double y, double z, int label) {
    r.xyz.insert(r.xyz.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
    r.label.push_back(label);
  };
  for (int i = 0; i < 6000; ++i) add(rng.uniform(0, 1.2), rng.uniform(0, 0.8), rng.normal(0, 0.001), 0);
  const double boxes[3][3] = {{0.2, 0.2, 0.10}, {0.6, 0.4, 0.25}, {0.9, 0.6, 0.15}};  // x, y, height
  for (const auto& b : boxes)
    for (int i = 0; i < 1333; ++i) {
      const double u = rng.uniform(-0.05, 0.05), v = rng.uniform(-0.05, 0.05), h = rng.uniform(0, b[2]);
      switch (i % 3) {
        case 0:
          add(b[0] + u, b[1] + v, b[2], 1);
          break;  // top
        case 1:
          add(b[0] - 0.05, b[1] + v, h, 1);
          break;  // a side
        default:
          add(b[0] + u, b[1] - 0.05, h, 1);
          break;  // another side
      }
    }
  return r;
}

// Turns every point by the rotation about the x axis by `degrees`.
void tilt(Room& r, double degrees) {
  const double a = degrees * kPi / 180, c = std::cos(a), s = std::sin(a);
  for (size_t i = 0; i < r.xyz.size(); i += 3) {
    const double y = r.xyz[i + 1], z = r.xyz[i + 2];
    r.xyz[i + 1] = static_cast<float>(c * y - s * z);
    r.xyz[i + 2] = static_cast<float>(s * y + c * z);
  }
}

// p5..p95 spread of z over the points labelled `label`, and their median z.
std::pair<double, double> z_of(const Room& r, int label) {
  std::vector<double> z;
  for (int64_t i = 0; i < r.size(); ++i)
    if (r.label[static_cast<size_t>(i)] == label) z.push_back(r.xyz[static_cast<size_t>(3 * i + 2)]);
  std::sort(z.begin(), z.end());
  auto at = [&](double q) { return z[static_cast<size_t>(q * static_cast<double>(z.size() - 1))]; };
  return {at(0.95) - at(0.05), at(0.5)};
}

TEST(Levelling, ATiltedTabletopIsTurnedLevelWithItsObjectsOnTop) {
  for (double degrees : {-50.0, 35.0, 60.0}) {
    Room r = tabletop();
    tilt(r, degrees);
    ASSERT_GT(z_of(r, 0).first, 0.2) << "tilted: the table is not flat in z";
    const Levelling l = find_levelling(r, UpAxis::kAuto);
    ASSERT_TRUE(l.rotated) << l.why;
    EXPECT_NEAR(l.tilt_degrees, std::abs(degrees), 1.0);
    EXPECT_GT(l.plane_share, 0.5);
    apply_levelling(r, l);
    const auto [spread, table_z] = z_of(r, 0);
    EXPECT_LT(spread, 0.01) << degrees << "°: the table is level";
    EXPECT_GT(z_of(r, 1).second, table_z + 0.05) << degrees << "°: the boxes stand above it, not below";
  }
}

TEST(Levelling, NonFinitePointsAreLeftOutOfThePlane) {
  // render keeps a file's NaN rows (aligned with --pred): the plane is found among the others.
  Room r = tabletop();
  tilt(r, 45);
  for (int i = 0; i < 500; ++i) r.xyz.insert(r.xyz.end(), 3, std::nanf(""));
  r.label.resize(static_cast<size_t>(r.size()), 2);
  const Levelling l = find_levelling(r, UpAxis::kAuto);
  ASSERT_TRUE(l.rotated) << l.why;
  EXPECT_NEAR(l.tilt_degrees, 45.0, 1.0);
}

// A camera's view: the table seen from above with more of the floor below it than objects on it;
// the camera (the origin of an organised cloud's frame) says which side is up.
TEST(Levelling, InACamerasFrameUpIsTheSideTheCameraSawTheTableFrom) {
  Room r = tabletop();
  Rng rng(11);
  for (int i = 0; i < 5000; ++i) {  // floor 0.7 m below, around the table
    r.xyz.insert(r.xyz.end(), {static_cast<float>(rng.uniform(-1, 2.2)), static_cast<float>(rng.uniform(-1, 1.8)),
                               static_cast<float>(-0.7)});
    r.label.push_back(2);
  }
  for (size_t i = 0; i < r.xyz.size(); i += 3) {  // the camera 0.9 m above the table's middle is the origin
    r.xyz[i] -= 0.6f;
    r.xyz[i + 1] -= 0.4f;
    r.xyz[i + 2] -= 0.9f;
  }
  tilt(r, 130);           // looking down at it
  r.sensor_frame = true;  // as the PCD reader marks an organised cloud
  const Levelling l = find_levelling(r, UpAxis::kAuto);
  ASSERT_TRUE(l.rotated) << l.why;
  apply_levelling(r, l);
  const double table_z = z_of(r, 0).second;
  EXPECT_LT(z_of(r, 0).first, 0.01);
  EXPECT_GT(z_of(r, 1).second, table_z + 0.05) << "the boxes stand on the table";
  EXPECT_LT(z_of(r, 2).second, table_z - 0.5) << "the floor is below it";
}

// A room whose ceiling holds the most points (furniture low, a sparser floor), tilted, its origin
// inside it (no sensor): levelled the right way up, the floor below the ceiling.
TEST(Levelling, ARoomWhoseCeilingHoldsTheMostPointsIsNotTurnedUpsideDown) {
  Room r;
  Rng rng(5);
  auto add = [&](double x, double y, double z, int label) {
    r.xyz.insert(r.xyz.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
    r.label.push_back(label);
  };
  for (int i = 0; i < 8000; ++i) add(rng.uniform(-2, 2), rng.uniform(-2, 2), 1.5, 0);                      // ceiling
  for (int i = 0; i < 3000; ++i) add(rng.uniform(-2, 2), rng.uniform(-2, 2), -1.5, 1);                     // floor
  for (int i = 0; i < 3000; ++i) add(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-1.5, -0.7), 2);  // furniture
  for (int i = 0; i < 2000; ++i) add(rng.uniform(-2, 2), 2, rng.uniform(-1.5, 1.5), 3);                    // a wall
  tilt(r, 40);
  const Levelling l = find_levelling(r, UpAxis::kAuto);
  ASSERT_TRUE(l.rotated) << l.why;
  apply_levelling(r, l);
  EXPECT_LT(z_of(r, 0).first, 0.01);
  EXPECT_GT(z_of(r, 0).second, z_of(r, 1).second + 2.5) << "the ceiling is above the floor";
}

TEST(Levelling, LevelSlopedAndWallScenesAreKeptAsTheyAre) {
  Room level = tabletop();
  EXPECT_FALSE(find_levelling(level, UpAxis::kAuto).rotated);
  Room sloped = tabletop();
  tilt(sloped, 8);  // a street's slope
  const Levelling s = find_levelling(sloped, UpAxis::kAuto);
  EXPECT_FALSE(s.rotated) << s.why;
  EXPECT_NEAR(s.tilt_degrees, 8, 1.0);
  Room wall = tabletop();
  tilt(wall, 90);  // the dominant plane is a wall: nothing says the scan is not z-up
  EXPECT_FALSE(find_levelling(wall, UpAxis::kAuto).rotated);
  // Too small a plane is no evidence either: 2% of the points on a tilted plane.
  Room scattered;
  Rng rng(3);
  for (int i = 0; i < 9800; ++i)
    scattered.xyz.insert(scattered.xyz.end(),
                         {static_cast<float>(rng.uniform(0, 1)), static_cast<float>(rng.uniform(0, 1)),
                          static_cast<float>(rng.uniform(0, 1))});
  for (int i = 0; i < 200; ++i) {
    const double x = rng.uniform(0, 1), y = rng.uniform(0, 1);
    scattered.xyz.insert(scattered.xyz.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(y)});
  }
  const Levelling f = find_levelling(scattered, UpAxis::kAuto);
  EXPECT_FALSE(f.rotated) << f.why;
  EXPECT_LT(f.plane_share, kMinPlaneShare);
}

TEST(Levelling, NamedAxesGoToZAndTheSameScanIsLevelledTheSameWay) {
  Room r;
  r.xyz = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  Room up_y = r;
  const Levelling l = find_levelling(up_y, UpAxis::kMinusY);
  ASSERT_TRUE(l.rotated);
  apply_levelling(up_y, l);
  EXPECT_NEAR(up_y.xyz[0], 0, 1e-6);
  EXPECT_NEAR(up_y.xyz[1], 0, 1e-6);
  EXPECT_NEAR(up_y.xyz[2], 1, 1e-6);  // (0, -1, 0) is up now
  for (UpAxis up : {UpAxis::kX, UpAxis::kMinusX, UpAxis::kY, UpAxis::kMinusZ}) {
    Room t = r;
    t.xyz.insert(t.xyz.end(), {0, 0, -1, -1, 0, 0, 0, 1, 0});
    apply_levelling(t, find_levelling(t, up));
    // The named axis's unit point (one of the six) lands on (0, 0, 1); lengths are kept.
    bool found = false;
    for (size_t i = 0; i < t.xyz.size(); i += 3) {
      EXPECT_NEAR(std::hypot(t.xyz[i], t.xyz[i + 1], t.xyz[i + 2]), 1, 1e-6);
      found = found || (std::abs(t.xyz[i + 2] - 1) < 1e-6);
    }
    EXPECT_TRUE(found) << up_axis_name(up);
  }
  EXPECT_FALSE(find_levelling(r, UpAxis::kZ).rotated);
  EXPECT_EQ(parse_up_axis("-y"), UpAxis::kMinusY);
  EXPECT_EQ(up_axis_name(parse_up_axis("auto")), "auto");
  EXPECT_THROW(parse_up_axis("up"), Error);
  Room a = tabletop(), b = tabletop();
  tilt(a, 40);
  tilt(b, 40);
  EXPECT_EQ(find_levelling(a, UpAxis::kAuto).rotation, find_levelling(b, UpAxis::kAuto).rotation);
}

// A real Kinect tabletop (mOSD learn2, camera frame: the table 48° from level): levelled, the
// table is flat to the centimetre and the objects stand above it.
TEST(Levelling, ARealKinectSceneComesOutWithALevelTable) {
  PM_SKIP_WITHOUT_SHARED(path, "mosd_learn/learn2.pcd");
  CloudReadOptions o;
  o.mosd_two_class = true;
  Room r = read_cloud(path, o);
  ASSERT_GT(z_of(r, 0).first, 0.1) << "the file's frame: the table is not level in z";
  const Levelling l = find_levelling(r, UpAxis::kAuto);
  ASSERT_TRUE(l.rotated) << l.why;
  // The table faces the camera: up is the camera's −y and −z (toward the camera), 48° from level.
  EXPECT_LT(l.up[1], -0.5);
  EXPECT_LT(l.up[2], -0.5);
  EXPECT_NEAR(l.tilt_degrees, 180 - 48, 3);
  apply_levelling(r, l);
  const auto [spread, table_z] = z_of(r, 0);
  EXPECT_LT(spread, 0.01);
  EXPECT_GT(z_of(r, 1).second, table_z + 0.05);
}

}  // namespace
}  // namespace pointmaml
