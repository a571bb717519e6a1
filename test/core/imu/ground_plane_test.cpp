// Ground plane / camera height from synthetic 3D edge points with outliers.
#include "thin_wire_vo/core/imu/ground_plane.h"

#include <gtest/gtest.h>

#include <random>

namespace twv {
namespace {

constexpr double kScale = 2.7;      // m per visual unit
constexpr double kCamHeight = 1.6;  // m

struct Scene {
  std::vector<Eigen::Vector3d> pts;  // visual units, odom
  Eigen::Vector3d cam;               // visual units
};

// Points seen from a camera at (cx, cy, ground_z + height) (metres, converted to visual units):
// a textured floor, two walls, a horizontal wire below the camera, a table top, and random
// clutter; depth noise relative to the distance from the camera (like inverse-depth noise).
Scene makeScene(unsigned seed, int floor_pts = 1500, double wire_pts = 400,
                double depth_noise = 0.03, double ground_z = 0.0, double slope_deg = 0.0,
                double cx = 0.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  Scene s;
  const Eigen::Vector3d cam_m(cx, 0.0, ground_z + kCamHeight);
  const double slope = std::tan(slope_deg * M_PI / 180.0);
  auto floor_z = [&](double x) { return ground_z + slope * (x - cx); };
  std::vector<Eigen::Vector3d> m;
  for (int i = 0; i < floor_pts; ++i) {  // floor ahead, 0.5 .. 10 m
    const double x = cx + 0.5 + 9.5 * u(rng), y = -3.0 + 6.0 * u(rng);
    m.emplace_back(x, y, floor_z(x));
  }
  for (int i = 0; i < 600; ++i) {  // walls at y = +-3 m, 0 .. 3 m high
    const double x = cx + 0.5 + 9.5 * u(rng);
    m.emplace_back(x, u(rng) < 0.5 ? -3.0 : 3.0, floor_z(x) + 3.0 * u(rng));
  }
  for (int i = 0; i < wire_pts; ++i)  // a horizontal wire 0.7 m below the camera, 2 m ahead
    m.emplace_back(cx + 2.0 + 0.05 * n01(rng), -2.0 + 4.0 * u(rng), ground_z + kCamHeight - 0.7);
  for (int i = 0; i < 200; ++i)  // table top 0.8 m above the floor, 1 m x 1 m
    m.emplace_back(cx + 3.0 + u(rng), 1.0 + u(rng), ground_z + 0.8);
  for (int i = 0; i < 300; ++i)  // clutter
    m.emplace_back(cx + 10.0 * u(rng), -3.0 + 6.0 * u(rng), ground_z + 3.0 * u(rng));
  for (const auto& p : m) {
    const Eigen::Vector3d ray = p - cam_m;
    const Eigen::Vector3d noisy = cam_m + ray * (1.0 + depth_noise * n01(rng));
    s.pts.push_back(noisy / kScale);
  }
  s.cam = cam_m / kScale;
  return s;
}

TEST(GroundPlane, RecoversCameraHeightWithOutliers) {
  GroundPlaneEstimator g;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const Scene s = makeScene(seed);
    const GroundEstimate e = g.estimateFrame(s.pts, s.cam);
    ASSERT_TRUE(e.valid) << seed;
    const double h_m = e.camera_height_vis * kScale;
    EXPECT_NEAR(h_m, kCamHeight, 0.02) << seed;  // within 2 cm
    EXPECT_NEAR(e.ground_z_vis * kScale, 0.0, 0.02) << seed;
    EXPECT_NEAR(e.scaleFromHeight(kCamHeight), kScale, 0.03 * kScale);
    EXPECT_GT(e.normal_odom.z(), std::cos(1.0 * M_PI / 180.0));
    EXPECT_GT(e.confidence, 0.5);
  }
}

// A wire with more points than the floor: it is a line, not a plane, and is not taken.
TEST(GroundPlane, DenseWireIsNotTheGround) {
  GroundPlaneEstimator g;
  const Scene s = makeScene(7, 500, 3000);
  const GroundEstimate e = g.estimateFrame(s.pts, s.cam);
  ASSERT_TRUE(e.valid);
  EXPECT_NEAR(e.camera_height_vis * kScale, kCamHeight, 0.03);
}

TEST(GroundPlane, SlopedGroundAndNoisierDepth) {
  GroundPlaneEstimator g;
  const Scene s = makeScene(3, 1500, 400, 0.08, 0.5, 3.0);
  const GroundEstimate e = g.estimateFrame(s.pts, s.cam);
  ASSERT_TRUE(e.valid);
  EXPECT_NEAR(e.camera_height_vis * kScale, kCamHeight, 0.05);
  EXPECT_NEAR(e.ground_z_vis * kScale, 0.5, 0.05);
  const double tilt_deg = std::acos(e.normal_odom.z()) * 180.0 / M_PI;
  EXPECT_NEAR(tilt_deg, 3.0, 1.0);
}

// Without IMU "up" is only a guess (e.g. the camera's -y axis): a 6 deg error is absorbed by
// the tilted-plane hypotheses and the fitted normal is the better "up".
TEST(GroundPlane, RoughUpDirection) {
  GroundPlaneEstimator g;
  const Scene s = makeScene(11);
  const Eigen::Vector3d up_guess =
      Eigen::AngleAxisd(6.0 * M_PI / 180.0, Eigen::Vector3d(0.3, 1, 0).normalized()) *
      Eigen::Vector3d::UnitZ();
  const GroundEstimate e = g.estimateFrame(s.pts, s.cam, nullptr, up_guess);
  ASSERT_TRUE(e.valid);
  EXPECT_LT(std::acos(std::min(1.0, e.normal_odom.z())) * 180.0 / M_PI, 1.0);
  EXPECT_NEAR(e.camera_height_vis * kScale, kCamHeight, 0.04);
}

TEST(GroundPlane, NoGroundIsInvalid) {
  GroundPlaneEstimator g;
  Scene s = makeScene(2, 0, 400);  // walls, wire, table, clutter, no floor
  // Without the floor the table top is the lowest plane: remove it too.
  std::vector<Eigen::Vector3d> keep;
  for (const auto& p : s.pts)
    if (!(p.z() * kScale > 0.7 && p.z() * kScale < 0.9 && p.y() * kScale > 0.9)) keep.push_back(p);
  s.pts = keep;
  EXPECT_FALSE(g.estimateFrame(s.pts, s.cam).valid);
  EXPECT_FALSE(g.estimateFrame({}, s.cam).valid);
  std::vector<Eigen::Vector3d> bad(
      100, Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_FALSE(g.estimateFrame(bad, s.cam).valid);
}

// Over time: the camera bobs, the ground stays; a 15 cm kerb is accepted after a few frames,
// a single spurious frame is not.
TEST(GroundPlane, FilterTracksGroundThroughBobAndKerb) {
  GroundParams p;
  GroundPlaneEstimator g(p);
  double t = 0.0;
  for (int k = 0; k < 60; ++k, t += 1.0 / 30) {
    const double bob = 0.02 * std::sin(2 * M_PI * 2.0 * t);
    Scene s = makeScene(100 + k, 1500, 400, 0.03, 0.0, 0.0, 1.2 * t);
    s.cam.z() += bob / kScale;  // the camera bobs 2 cm, the ground stays
    const GroundEstimate& e = g.update(t, s.pts, s.cam);
    ASSERT_TRUE(e.valid);
  }
  EXPECT_NEAR(g.current().ground_z_vis * kScale, 0.0, 0.02);
  // One frame that sees a table as the ground is ignored.
  {
    Scene s = makeScene(999, 1500, 400, 0.03, 0.6, 0.0, 1.2 * t);
    g.update(t, s.pts, s.cam);
    t += 1.0 / 30;
    EXPECT_NEAR(g.current().ground_z_vis * kScale, 0.0, 0.02);
  }
  // Stepping up a kerb: ground 0.15 m higher from now on.
  int frames_to_accept = -1;
  for (int k = 0; k < 20; ++k, t += 1.0 / 30) {
    const Scene s = makeScene(300 + k, 1500, 400, 0.03, 0.15, 0.0, 1.2 * t);
    g.update(t, s.pts, s.cam);
    if (frames_to_accept < 0 && std::abs(g.current().ground_z_vis * kScale - 0.15) < 0.03)
      frames_to_accept = k + 1;
  }
  EXPECT_EQ(frames_to_accept, p.reacquire_frames);
  EXPECT_NEAR(g.current().camera_height_vis * kScale, kCamHeight, 0.03);
  // Frames without ground keep the estimate with fading confidence.
  const double conf = g.current().confidence;
  for (int k = 0; k < 30; ++k, t += 1.0 / 30)
    g.update(t, {}, g.current().valid ? makeScene(1).cam : Eigen::Vector3d::Zero());
  EXPECT_TRUE(g.current().valid);
  EXPECT_LT(g.current().confidence, 0.7 * conf);
  g.rescaleVisual(2.0);
  EXPECT_NEAR(g.current().ground_z_vis * kScale / 2.0, 0.15, 0.03);
}

TEST(GroundPlane, EdgePointsToOdom) {
  CameraModel cam;
  cam.width = 640;
  cam.height = 480;
  cam.fx = cam.fy = 500;
  cam.cx = 320;
  cam.cy = 240;
  EdgeMap map;
  EdgePoint a;
  a.pos_undist_px = Eigen::Vector2f(420.f, 340.f);  // normalised (0.2, 0.2)
  a.inv_depth = 0.5f;                               // depth 2
  a.inv_depth_sigma = 0.01f;
  a.matches = 5;
  EdgePoint b = a;
  b.matches = 0;  // not yet matched
  EdgePoint c = a;
  c.inv_depth_sigma = 0.4f;  // too uncertain
  EdgePoint d = a;
  d.inv_depth = std::numeric_limits<float>::quiet_NaN();
  map.points = {a, b, c, d};
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(1, 2, 3);
  std::vector<Eigen::Vector3d> pts;
  std::vector<double> w;
  edgePointsToOdom(map, cam, T, 2, 0.2, &pts, &w);
  ASSERT_EQ(pts.size(), 1u);
  EXPECT_LT((pts[0] - Eigen::Vector3d(1.4, 2.4, 5.0)).norm(), 1e-5);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NEAR(w[0], 1.0 / (1.0 + 0.04), 1e-5);
}

}  // namespace
}  // namespace twv
