// Geometry of the wire stage: inverse-depth plane fit, 3D curve fit, corridor/height-band
// hazard geometry, time to contact, and the alert state machine.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "thin_wire_vo/core/pipeline/types.h"
#include "thin_wire_vo/core/wires/hazard.h"
#include "thin_wire_vo/core/wires/wire_fit.h"
#include "wire_scene.h"

namespace twv {
namespace {

using testing_scene::cameraPose;
using testing_scene::catenary;

// Straight horizontal wire across the path (along y) at x, height z.
WireCurve crossingWire(double x, double z, double y0 = -4.0, double y1 = 4.0) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i <= 40; ++i) pts.emplace_back(x, y0 + (y1 - y0) * i / 40.0, z);
  WireCurve c;
  std::vector<double> w(pts.size(), 1.0);
  EXPECT_TRUE(fitWireCurve(pts, w, Eigen::Matrix3d::Identity(), &c, nullptr, nullptr));
  return c;
}

WalkingFrame walkAlongX(double x, double z_cam, double speed) {
  WalkingFrame wf;
  EXPECT_TRUE(makeWalkingFrame(cameraPose({x, 0, z_cam}), {speed, 0, 0}, 0.2, &wf));
  return wf;
}

TEST(PlaneDepthFit, RecoversVerticalPlaneOfCatenaryWithOutliers) {
  const Eigen::Isometry3d T_odom_cam = cameraPose({0, 0, 1.3}, 0.1, 0.1);
  // Oblique catenary: 4.5 m ahead on the left, 6 m on the right.
  const auto wire = catenary({4.5, 3.0, 2.0}, {6.0, -3.0, 2.1}, 0.25, 400);
  std::mt19937 rng(3);
  std::normal_distribution<double> N(0, 1);
  std::vector<DepthSample> s;
  std::vector<double> true_rho;
  for (size_t i = 0; i < wire.size(); ++i) {
    const Eigen::Vector3d pc = T_odom_cam.inverse() * wire[i];
    DepthSample d;
    d.ray = pc / pc.z();
    true_rho.push_back(1.0 / pc.z());
    d.rho = true_rho.back() * (1.0 + 0.08 * N(rng));
    d.sigma = 0.08 * true_rho.back();
    if (i % 20 == 7) d.rho *= 2.0;  // 5 % gross outliers
    s.push_back(d);
  }
  const Eigen::Vector3d up_cam = T_odom_cam.linear().transpose() * Eigen::Vector3d::UnitZ();
  PlaneDepthFit fit;
  ASSERT_TRUE(fitPlaneInverseDepth(s, &up_cam, 3.0, 5.0, &fit));
  EXPECT_NEAR(fit.n_cam.dot(up_cam), 0.0, 1e-9);  // vertical plane
  int outliers_kept = 0;
  double max_err = 0.0;
  for (size_t i = 0; i < s.size(); ++i) {
    if (i % 20 == 7 && fit.inlier[i]) ++outliers_kept;
    max_err = std::max(max_err, std::abs(fit.rho(s[i].ray) - true_rho[i]) / true_rho[i]);
  }
  EXPECT_EQ(outliers_kept, 0);
  EXPECT_LT(max_err, 0.02);  // 8 % per point -> < 2 % everywhere after the fit
  EXPECT_NEAR(fit.residual_scale, 1.0, 0.25);
  // Its reported sigma is consistent with the error at the middle.
  EXPECT_GT(fit.sigma(s[200].ray), 0.0);
}

TEST(PlaneDepthFit, FreePlaneWithoutGravityAndDegenerateInputs) {
  std::vector<DepthSample> s;
  // A plane n = (0.05, -0.1, 0.25): rho = n . ray.
  const Eigen::Vector3d n(0.05, -0.1, 0.25);
  for (int i = 0; i < 50; ++i) {
    DepthSample d;
    d.ray = Eigen::Vector3d(-0.5 + 0.02 * i, 0.1 * std::sin(i * 0.3), 1.0);
    d.rho = n.dot(d.ray);
    d.sigma = 0.01;
    s.push_back(d);
  }
  PlaneDepthFit fit;
  ASSERT_TRUE(fitPlaneInverseDepth(s, nullptr, 3.0, 1.0, &fit));
  EXPECT_LT((fit.n_cam - n).norm(), 1e-3);
  std::vector<DepthSample> few(s.begin(), s.begin() + 3);
  EXPECT_FALSE(fitPlaneInverseDepth(few, nullptr, 3.0, 1.0, &fit));
  s[4].sigma = 0.0;  // invalid sigma -> refused, not a crash
  EXPECT_FALSE(fitPlaneInverseDepth(s, nullptr, 3.0, 1.0, &fit));
}

TEST(WireCurveFit, ParabolaSagAndDistances) {
  const auto wire = catenary({5.0, -4.0, 2.2}, {5.0, 4.0, 2.2}, 0.4, 81);
  std::vector<double> w(wire.size(), 1.0);
  WireCurve c;
  double rms_z, rms_lat;
  ASSERT_TRUE(fitWireCurve(wire, w, Eigen::Matrix3d::Identity(), &c, &rms_z, &rms_lat));
  EXPECT_LT(rms_z, 1e-6);
  EXPECT_LT(rms_lat, 1e-9);
  EXPECT_NEAR(c.length(), 8.0, 1e-6);
  EXPECT_NEAR(c.z_poly[2], 4 * 0.4 / 64.0, 1e-6);  // sag 0.4 m over 8 m
  EXPECT_NEAR(std::abs(c.directionOdom().y()), 1.0, 1e-9);
  // The lowest point is 1.8 m at y = 0.
  double lat, dz;
  const double s = c.project({5.0, 0.0, 1.8}, &lat, &dz);
  EXPECT_NEAR(c.pointOdom(s).z(), 1.8, 1e-6);
  EXPECT_NEAR(c.distance({5.3, 0.0, 1.8}, 0.0), 0.3, 1e-6);
  // Beyond the end the height continues linearly (slope at the end), and the overshoot
  // along the wire counts as distance unless the curve is extended.
  const double z_end = c.pointOdom(c.s_max).z();
  const double slope_end = c.z_poly[1] + 2.0 * c.z_poly[2] * c.s_max;
  Eigen::Vector3d beyond = c.pointOdom(c.s_max) + c.directionOdom();
  beyond.z() = z_end + slope_end * 1.0;
  EXPECT_NEAR(c.distance(beyond, 2.0), 0.0, 1e-6);
  EXPECT_NEAR(c.distance(beyond, 0.0), 1.0, 1e-6);
}

TEST(WireCurveFit, VerticalStructureHasSteepSlope) {
  std::vector<Eigen::Vector3d> pole;
  for (int i = 0; i < 30; ++i) pole.emplace_back(4.0, 1.0 + 0.001 * i, 0.1 * i);
  std::vector<double> w(pole.size(), 1.0);
  EXPECT_GT(principalSlope(pole, w, Eigen::Matrix3d::Identity()), 80.0 * M_PI / 180.0);
  const auto wire = catenary({5.0, -4.0, 2.0}, {5.0, 4.0, 2.6}, 0.2);
  std::vector<double> w2(wire.size(), 1.0);
  EXPECT_LT(principalSlope(wire, w2, Eigen::Matrix3d::Identity()), 10.0 * M_PI / 180.0);
}

TEST(WalkingFrame, VelocityThenCameraHeadingFallback) {
  WalkingFrame wf;
  // Walking along +y while the camera looks along +x: the velocity wins.
  ASSERT_TRUE(makeWalkingFrame(cameraPose({0, 0, 1.3}), {0, 1.2, 0.3}, 0.2, &wf));
  EXPECT_TRUE(wf.from_velocity);
  EXPECT_NEAR(wf.forward_odom.y(), 1.0, 1e-12);
  EXPECT_NEAR(wf.left_odom.x(), -1.0, 1e-12);  // left of +y is -x
  EXPECT_NEAR(wf.speed_mps, 1.2, 1e-12);
  // Standing: the camera heading (pitched down 30 deg, yawed 90 deg -> +y).
  ASSERT_TRUE(makeWalkingFrame(cameraPose({0, 0, 1.3}, M_PI / 2, 0.5), {0.05, 0, 0}, 0.2, &wf));
  EXPECT_FALSE(wf.from_velocity);
  EXPECT_NEAR(wf.forward_odom.y(), 1.0, 1e-9);
  EXPECT_EQ(wf.speed_mps, 0.0);
  // Standing and looking straight down: no direction.
  EXPECT_FALSE(makeWalkingFrame(cameraPose({0, 0, 1.3}, 0.0, M_PI / 2), {0, 0, 0}, 0.2, &wf));
}

TEST(HazardGeometry, HeightBands) {
  const WireParams p;
  const WalkingFrame wf = walkAlongX(0.0, 1.3, 1.4);
  struct Case {
    double z;
    bool hazard;
    uint8_t level;
  } cases[] = {{1.8, true, kLevelHead},   {2.05, true, kLevelHead}, {1.2, true, kLevelTorso},
               {0.95, true, kLevelTorso}, {2.5, false, 0},          {2.35, false, 0},
               {0.6, false, 0},           {0.1, false, 0}};
  for (const Case& c : cases) {
    const HazardGeometry g = evaluateHazard(crossingWire(4.0, c.z), wf, 0.0, p);
    EXPECT_EQ(g.hazard, c.hazard) << "height " << c.z;
    EXPECT_TRUE(g.in_corridor);
    EXPECT_NEAR(g.min_height_m, c.z, 1e-9);
    if (!c.hazard) continue;
    EXPECT_EQ(g.level, c.level) << "height " << c.z;
    EXPECT_NEAR(g.distance_m, 4.0, 1e-9);
    EXPECT_NEAR(g.height_m, c.z, 1e-9);
    EXPECT_NEAR(g.bearing_rad, 0.0, 1e-9);
    // The contact point: on the walking line (y = 0), at the crossing.
    EXPECT_TRUE(g.contact_odom.isApprox(Eigen::Vector3d(4.0, 0.0, c.z), 1e-9))
        << g.contact_odom.transpose();
  }
  EXPECT_FALSE(evaluateHazard(crossingWire(4.0, 2.5), wf, 0.0, p).contact_odom.allFinite());
  // Height is measured above the given ground, not above odom z = 0.
  EXPECT_FALSE(evaluateHazard(crossingWire(4.0, 1.6), walkAlongX(0, 2.3, 1.4), 1.0, p).hazard);
  EXPECT_EQ(evaluateHazard(crossingWire(4.0, 2.8), walkAlongX(0, 2.3, 1.4), 1.0, p).level,
            kLevelHead);
}

TEST(HazardGeometry, Corridor) {
  const WireParams p;  // half width 0.5 + margin 0.15
  const WalkingFrame wf = walkAlongX(0.0, 1.3, 1.4);
  // Ends beside the path, on the left, 0.8 m from the centre line: not in the corridor.
  HazardGeometry g = evaluateHazard(crossingWire(3.0, 1.8, 0.8, 4.0), wf, 0.0, p);
  EXPECT_FALSE(g.hazard);
  EXPECT_FALSE(g.in_corridor);
  // Ends 0.4 m left of the centre line: in the corridor, bearing of its end (left, +).
  g = evaluateHazard(crossingWire(3.0, 1.8, 0.4, 4.0), wf, 0.0, p);
  EXPECT_TRUE(g.hazard);
  EXPECT_NEAR(g.bearing_rad, std::atan2(0.4, 3.0), 1e-6);
  EXPECT_NEAR(g.distance_m, 3.0, 1e-9);
  // Right side: bearing negative.
  g = evaluateHazard(crossingWire(3.0, 1.8, -4.0, -0.3), wf, 0.0, p);
  EXPECT_TRUE(g.hazard);
  EXPECT_NEAR(g.bearing_rad, std::atan2(-0.3, 3.0), 1e-6);
  // A wire alongside the path (parallel to the walking direction) 1.5 m to the left.
  std::vector<Eigen::Vector3d> side;
  for (int i = 0; i <= 20; ++i) side.emplace_back(1.0 + 0.5 * i, 1.5, 1.8);
  std::vector<double> w(side.size(), 1.0);
  WireCurve c;
  ASSERT_TRUE(fitWireCurve(side, w, Eigen::Matrix3d::Identity(), &c, nullptr, nullptr));
  EXPECT_FALSE(evaluateHazard(c, wf, 0.0, p).hazard);
  // The same wire 0.3 m to the left runs along the corridor: hazard at its near end.
  for (auto& q : side) q.y() = 0.3;
  ASSERT_TRUE(fitWireCurve(side, w, Eigen::Matrix3d::Identity(), &c, nullptr, nullptr));
  g = evaluateHazard(c, wf, 0.0, p);
  EXPECT_TRUE(g.hazard);
  EXPECT_NEAR(g.distance_m, 1.0, 1e-6);
  // Walking on beside it (its near end behind, the rest alongside): passed, not "0 m ahead".
  g = evaluateHazard(c, walkAlongX(3.0, 1.3, 1.4), 0.0, p);
  EXPECT_FALSE(g.hazard);
  EXPECT_TRUE(g.passed);
  // Oblique crossing (45 deg): distance to the crossing of the walking line.
  std::vector<Eigen::Vector3d> obl;
  for (int i = 0; i <= 40; ++i) obl.emplace_back(5.0 - 2.0 + 0.1 * i, -2.0 + 0.1 * i, 1.7);
  std::vector<double> wo(obl.size(), 1.0);
  ASSERT_TRUE(fitWireCurve(obl, wo, Eigen::Matrix3d::Identity(), &c, nullptr, nullptr));
  g = evaluateHazard(c, wf, 0.0, p);
  EXPECT_TRUE(g.hazard);
  EXPECT_NEAR(g.distance_m, 5.0, 1e-6);
  // Beyond the alert range: not yet.
  EXPECT_FALSE(evaluateHazard(crossingWire(p.max_alert_distance_m + 1.0, 1.8), wf, 0.0, p).hazard);
}

TEST(HazardGeometry, TimeToContactAndPassing) {
  const WireParams p;
  const WireCurve wire = crossingWire(5.0, 1.8);
  HazardGeometry g = evaluateHazard(wire, walkAlongX(1.0, 1.3, 1.25), 0.0, p);
  ASSERT_TRUE(g.hazard);
  EXPECT_NEAR(g.distance_m, 4.0, 1e-9);
  EXPECT_NEAR(g.time_to_contact_s, 4.0 / 1.25, 1e-9);
  // Standing: direction from the camera heading, not approaching -> +inf.
  WalkingFrame standing;
  ASSERT_TRUE(makeWalkingFrame(cameraPose({1.0, 0, 1.3}), {0.05, 0.0, 0}, 0.2, &standing));
  g = evaluateHazard(wire, standing, 0.0, p);
  ASSERT_TRUE(g.hazard);
  EXPECT_TRUE(std::isinf(g.time_to_contact_s));
  // Walking away from it (backwards, camera still facing the wire): it is behind the user.
  WalkingFrame back;
  ASSERT_TRUE(makeWalkingFrame(cameraPose({1.0, 0, 1.3}), {-1.2, 0.0, 0}, 0.2, &back));
  g = evaluateHazard(wire, back, 0.0, p);
  EXPECT_FALSE(g.hazard);
  EXPECT_TRUE(g.passed);
  // Just under it: distance 0; just past it: passed.
  g = evaluateHazard(wire, walkAlongX(5.0, 1.3, 1.4), 0.0, p);
  EXPECT_TRUE(g.hazard);
  EXPECT_NEAR(g.distance_m, 0.0, 1e-9);
  g = evaluateHazard(wire, walkAlongX(5.0 + p.passed_margin_m + 0.05, 1.3, 1.4), 0.0, p);
  EXPECT_FALSE(g.hazard);
  EXPECT_TRUE(g.passed);
  // An oblique wire (45 deg) is passed once its crossing of the walking line is behind the
  // user, although its corridor part on the far side is still up to 0.65 m ahead.
  std::vector<Eigen::Vector3d> obl;
  for (int i = 0; i <= 40; ++i) obl.emplace_back(5.0 - 2.0 + 0.1 * i, -2.0 + 0.1 * i, 1.7);
  std::vector<double> wo(obl.size(), 1.0);
  WireCurve c;
  ASSERT_TRUE(fitWireCurve(obl, wo, Eigen::Matrix3d::Identity(), &c, nullptr, nullptr));
  g = evaluateHazard(c, walkAlongX(5.0 - 0.05, 1.3, 1.4), 0.0, p);
  EXPECT_TRUE(g.hazard);
  EXPECT_NEAR(g.distance_m, 0.05, 1e-6);
  g = evaluateHazard(c, walkAlongX(5.0 + p.passed_margin_m + 0.05, 1.3, 1.4), 0.0, p);
  EXPECT_FALSE(g.hazard);
  EXPECT_TRUE(g.passed);
}

// pointInImage (the alert_contact_in_view start gate, and whether a track is in view): a
// head-height contact point ahead of the camera is in view at 4 m; at 0.2 m (an
// extrapolated crossing at the user's feet) it is far above the image; behind the camera it
// is not in view; a point near the border is out once the margin covers it.
TEST(HazardGeometry, ContactPointInView) {
  const Eigen::Isometry3d T_cam_odom = cameraPose({0, 0, 1.3}).inverse();
  const CameraModel cam = testing_scene::testCamera();
  auto in_view = [&](const Eigen::Vector3d& p_odom, double margin_px = 0.0) {
    return pointInImage(T_cam_odom * p_odom, cam, 0.3, margin_px);
  };
  EXPECT_TRUE(in_view({4.0, 0.0, 1.9}));
  EXPECT_TRUE(in_view({4.0, 0.5, 1.0}));
  EXPECT_FALSE(in_view({0.2, 0.0, 1.9}));
  EXPECT_FALSE(in_view({-2.0, 0.0, 1.3}));
  EXPECT_FALSE(in_view({4.0, 30.0, 1.3}));  // far to the side
  EXPECT_FALSE(in_view(Eigen::Vector3d::Constant(std::nan(""))));
  // 1 px inside the left border (camera x = -(cx - 1) / fx at depth 1 m).
  const Eigen::Vector3d near_border(-(cam.cx - 1.0) / cam.fx, 0.0, 1.0);
  EXPECT_TRUE(pointInImage(near_border, cam, 0.3, 0.0));
  EXPECT_FALSE(pointInImage(near_border, cam, 0.3, 2.0));
}

TEST(AlertStateMachine, PersistenceHoldAndPassing) {
  WireParams p;  // 3 of 5 to start, 0.4 s hold
  HazardGeometry haz;
  haz.hazard = true;
  haz.distance_m = 4.0;
  HazardGeometry none;
  HazardGeometry passed;
  passed.passed = true;
  AlertStateMachine a;
  const double dt = 1.0 / 30;
  double t = 0.0;
  // Two hazardous observations are not enough; the third starts the alert.
  EXPECT_FALSE(a.update(t += dt, true, true, haz, 0.9, p));
  EXPECT_FALSE(a.update(t += dt, true, true, haz, 0.9, p));
  EXPECT_TRUE(a.update(t += dt, true, true, haz, 0.9, p));
  // A frame without observation (geometry from the track still hazardous): stays on.
  EXPECT_TRUE(a.update(t += dt, true, false, haz, 0.9, p));
  // Geometry lost (e.g. the estimate leaves the band) for less than the hold: stays on.
  EXPECT_TRUE(a.update(t += dt, true, false, none, 0.9, p));
  EXPECT_TRUE(a.update(t += dt, true, false, none, 0.9, p));
  EXPECT_TRUE(a.update(t += dt, true, true, haz, 0.9, p));
  // Lost for longer than the hold: ends.
  bool on = true;
  for (int i = 0; i < 20; ++i) on = a.update(t += dt, true, false, none, 0.9, p);
  EXPECT_FALSE(on);
  // Not confirmed or too little confidence: never starts.
  AlertStateMachine b;
  for (int i = 0; i < 10; ++i) {
    EXPECT_FALSE(b.update(t += dt, false, true, haz, 0.9, p));
  }
  for (int i = 0; i < 10; ++i) {
    EXPECT_FALSE(b.update(t += dt, true, true, haz, 0.05, p));
  }
  // Interleaved evidence 1 0 1 0 1: 3 of the last 5 -> starts.
  AlertStateMachine c;
  bool seq[] = {true, false, true, false, true};
  bool last = false;
  for (bool s : seq) last = c.update(t += dt, true, s, s ? haz : none, 0.9, p);
  EXPECT_TRUE(last);
  // Passing the wire ends it at once.
  EXPECT_FALSE(c.update(t += dt, true, false, passed, 0.9, p));
  EXPECT_FALSE(c.active());
  // Confidence fading below half the start threshold ends an active alert (hysteresis: just
  // below the start threshold keeps it).
  AlertStateMachine d;
  for (int i = 0; i < 3; ++i) d.update(t += dt, true, true, haz, 0.9, p);
  EXPECT_TRUE(d.active());
  EXPECT_TRUE(d.update(t += dt, true, true, haz, 0.8 * p.min_alert_confidence, p));
  EXPECT_FALSE(d.update(t += dt, true, true, haz, 0.4 * p.min_alert_confidence, p));
  // A wire already at the body does not start an alert; a running one continues to contact.
  HazardGeometry at_body = haz;
  at_body.distance_m = 0.5 * p.min_start_distance_m;
  AlertStateMachine e;
  for (int i = 0; i < 10; ++i) EXPECT_FALSE(e.update(t += dt, true, true, at_body, 0.9, p));
  AlertStateMachine f;
  for (int i = 0; i < 3; ++i) f.update(t += dt, true, true, haz, 0.9, p);
  EXPECT_TRUE(f.update(t += dt, true, true, at_body, 0.9, p));
  // Telling "0 m" (at the wire) ends after contact_hold_s, and does not start again.
  HazardGeometry at_wire = haz;
  at_wire.distance_m = 0.0;
  AlertStateMachine g;
  for (int i = 0; i < 3; ++i) g.update(t += dt, true, true, haz, 0.9, p);
  const double t_contact = t + dt;
  bool on_at_wire = true;
  while (t < t_contact + p.contact_hold_s - 1e-6)
    on_at_wire &= g.update(t += dt, true, true, at_wire, 0.9, p);
  EXPECT_TRUE(on_at_wire) << "on while at the wire for up to contact_hold_s";
  for (int i = 0; i < 20; ++i) EXPECT_FALSE(g.update(t += dt, true, true, at_wire, 0.9, p));
}

}  // namespace
}  // namespace twv

namespace twv {
namespace {

// Rays from camera centres walking toward a catenary (forward motion + 2 cm bob).
std::vector<RayBundle> raysOf(const std::vector<Eigen::Vector3d>& wire, double x0, double x1,
                              int views, bool gait = true) {
  std::vector<RayBundle> out;
  for (int k = 0; k < views; ++k) {
    RayBundle v;
    v.stamp = k / 30.0;
    const double x = x0 + (x1 - x0) * k / (views - 1);
    const double g = gait ? 1.0 : 0.0;
    v.center_odom =
        Eigen::Vector3d(x, g * 0.05 * std::sin(0.7 * k), 1.3 + g * 0.02 * std::sin(1.3 * k));
    for (size_t i = 0; i < wire.size(); i += 4)
      v.dirs_odom.push_back((wire[i] - v.center_odom).normalized());
    out.push_back(v);
  }
  return out;
}

TEST(Triangulation, RecoversWireFromRaysOnly) {
  const auto wire = catenary({6.0, -3.0, 2.0}, {6.5, 3.0, 2.1}, 0.2, 121);
  const std::vector<RayBundle> views = raysOf(wire, 0.0, 1.0, 10);
  std::vector<const RayBundle*> sel;
  for (const auto& v : views) sel.push_back(&v);
  // Start far off: rays of the last view placed at 3 m (the wire is ~5.2 m away).
  std::vector<Eigen::Vector3d> guess;
  for (const auto& d : views.back().dirs_odom) guess.push_back(views.back().center_odom + 3.0 * d);
  std::vector<double> w(guess.size(), 1.0);
  WireCurve init;
  ASSERT_TRUE(fitWireCurve(guess, w, Eigen::Matrix3d::Identity(), &init, nullptr, nullptr));
  WireCurve c;
  double sd = 0.0, chi2 = 0.0;
  ASSERT_TRUE(triangulateWireCurve(sel, init, init, 0.003, 100.0, 3.0, &c, &sd, &chi2));
  double max_err = 0.0;
  std::vector<Eigen::Vector3d> samples;
  c.sample(20, &samples);
  for (const auto& q : samples) {
    double best = 1e9;
    for (const auto& g : wire) best = std::min(best, (q - g).norm());
    max_err = std::max(max_err, best);
  }
  EXPECT_LT(max_err, 0.03);  // noise-free rays: cm-level
  EXPECT_LT(chi2, 1.0);
  EXPECT_LT(sd, 0.2);  // < 4 % of the range after 1 m of walking
  EXPECT_GT(c.length(), 5.0);
}

TEST(Triangulation, NeedsParallax) {
  const auto wire = catenary({6.0, -3.0, 2.0}, {6.0, 3.0, 2.0}, 0.2, 121);
  const std::vector<RayBundle> still = raysOf(wire, 0.0, 0.001, 5, false);  // standing still
  std::vector<const RayBundle*> sel;
  for (const auto& v : still) sel.push_back(&v);
  WireCurve init;
  std::vector<Eigen::Vector3d> guess;
  for (const auto& d : still.back().dirs_odom) guess.push_back(still.back().center_odom + 3.0 * d);
  std::vector<double> w(guess.size(), 1.0);
  ASSERT_TRUE(fitWireCurve(guess, w, Eigen::Matrix3d::Identity(), &init, nullptr, nullptr));
  WireCurve c;
  double sd, chi2;
  EXPECT_FALSE(triangulateWireCurve(sel, init, init, 0.003, 100.0, 3.0, &c, &sd, &chi2));
}

}  // namespace
}  // namespace twv

namespace twv {
namespace {

// Views of a thin dark wire as an edge detector sees it: two edges kappa px either side of
// the ridge's centre line, gradients pointing outward; which edges a view holds changes
// from frame to frame (both, upper only, lower only).
std::vector<RayBundle> ridgeViews(const std::vector<Eigen::Vector3d>& wire, double kappa_px,
                                  bool with_ridge_model) {
  const CameraModel cam = testing_scene::testCamera();
  std::vector<RayBundle> out;
  for (int k = 0; k < 24; ++k) {
    const double x = 1.0 * k / 23.0;  // 1 m of walking
    const Eigen::Isometry3d T = cameraPose({x, 0.0, 1.3 + 0.02 * std::sin(1.3 * k)}, 0.0, 0.08);
    const Eigen::Isometry3d Tinv = T.inverse();
    RayBundle v;
    v.stamp = k / 30.0;
    v.center_odom = T.translation();
    for (size_t i = 0; i + 1 < wire.size(); i += 3) {
      Eigen::Vector2d a, b;
      if (!cam.project(Tinv * wire[i], &a) || !cam.project(Tinv * wire[i + 1], &b)) continue;
      if (a.x() < 0 || a.x() >= cam.width || a.y() < 0 || a.y() >= cam.height) continue;
      const Eigen::Vector2d t = (b - a).normalized();
      const Eigen::Vector2d nrm(-t.y(), t.x());
      for (int side = -1; side <= 1; side += 2) {
        if (k % 3 == 1 && side > 0) continue;
        if (k % 3 == 2 && side < 0) continue;
        const Eigen::Vector2d q = a + side * kappa_px * nrm;
        const Eigen::Vector2d g = side * nrm;  // outward
        const Eigen::Vector3d r(cam.pixelToNormalized(q).x(), cam.pixelToNormalized(q).y(), 1.0);
        v.dirs_odom.push_back(T.linear() * r.normalized());
        if (with_ridge_model)
          v.ridge_odom.push_back(T.linear() * Eigen::Vector3d(g.x() / cam.fx, g.y() / cam.fy, 0.0) /
                                 r.norm());
      }
    }
    out.push_back(v);
  }
  return out;
}

double planeOffsetError(const std::vector<RayBundle>& views, double x_true) {
  std::vector<const RayBundle*> sel;
  for (size_t k = 0; k < views.size(); k += 2) sel.push_back(&views[k]);
  std::vector<Eigen::Vector3d> guess;
  for (const auto& d : views.back().dirs_odom) guess.push_back(views.back().center_odom + 4.0 * d);
  std::vector<double> w(guess.size(), 1.0);
  WireCurve init, c;
  EXPECT_TRUE(fitWireCurve(guess, w, Eigen::Matrix3d::Identity(), &init, nullptr, nullptr));
  double sd = 0.0, chi2 = 0.0;
  if (!triangulateWireCurve(sel, init, init, 0.003, 100.0, 3.0, &c, &sd, &chi2)) return 1e9;
  return std::abs(c.pointOdom(0.5 * (c.s_min + c.s_max)).x() - x_true);
}

TEST(Triangulation, RidgeEdgesSwitchingBetweenViewsDoNotBiasTheDepth) {
  const auto wire = catenary({6.0, -4.0, 2.0}, {6.0, 4.0, 2.0}, 0.2, 161);
  // With the ridge model: within 10 cm at 6 m although no two consecutive views hold the
  // same edges (2 px half width, i.e. a 4 px thick ridge image).
  const double err = planeOffsetError(ridgeViews(wire, 2.0, true), 6.0);
  EXPECT_LT(err, 0.1);
  // The same rays without it: the switch reads as parallax (documents why the model exists).
  const double err_plain = planeOffsetError(ridgeViews(wire, 2.0, false), 6.0);
  EXPECT_GT(err_plain, 2.0 * err);
}

}  // namespace
}  // namespace twv
