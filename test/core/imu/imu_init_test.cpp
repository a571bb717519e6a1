// Initialisation: stillness, gyro bias, gravity direction, gravity-aligned odom; bias tracking.
#include "thin_wire_vo/core/imu/imu_init.h"

#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>

#include "synthetic_motion.h"

namespace twv {
namespace {

using namespace testing_imu;

const Eigen::Matrix3d kTilted = ypr(0.7, 0.4, -0.3);  // arbitrary IMU attitude, world z up

GravityInit initFrom(const std::vector<ImuSample>& v, const ImuParams& p = ImuParams()) {
  ImuBuffer b(p);
  ImuInitializer init(p);
  GravityInit g;
  for (const auto& s : v) {
    b.insert(s);
    if (init.update(b, &g)) break;
  }
  return g;
}

TEST(ImuInit, NoiselessStillGivesExactGravityAndBias) {
  ImuNoise n;
  n.gyro_bias = Eigen::Vector3d(0.012, -0.02, 0.007);
  const auto v = simulateImu(standing(kTilted), 0.0, 3.0, 200.0, n);
  const GravityInit g = initFrom(v);
  ASSERT_TRUE(g.ok);
  EXPECT_TRUE(g.from_still);
  const Eigen::Vector3d up_true = kTilted.transpose() * Eigen::Vector3d::UnitZ();
  EXPECT_LT(angleDeg(g.up_imu, up_true), 0.1);
  EXPECT_LT(angleDeg(g.up_imu, up_true), 1e-4);  // in fact exact
  EXPECT_LT((g.gyro_bias - n.gyro_bias).norm(), 1e-6);
  EXPECT_NEAR(g.accel_norm_mps2, kG, 1e-6);
  EXPECT_LT(g.t_imu, 1.1);  // found on the first full window
}

TEST(ImuInit, PhoneGradeNoiseAndSway) {
  ImuNoise n;
  n.gyro_sigma = 0.005;
  n.accel_sigma = 0.05;
  n.gyro_bias = Eigen::Vector3d(0.015, -0.01, 0.02);
  n.accel_bias = Eigen::Vector3d(0.06, -0.08, 0.05);  // limits the tilt accuracy to ~0.5 deg
  const Eigen::Vector3d up_true = kTilted.transpose() * Eigen::Vector3d::UnitZ();
  for (unsigned seed = 1; seed <= 5; ++seed) {
    // Perfectly still: bias error = noise of a 1 s mean (0.005/sqrt(200) = 3.5e-4 per axis).
    const GravityInit g = initFrom(simulateImu(standing(kTilted), 0.0, 4.0, 200.0, n, seed));
    ASSERT_TRUE(g.ok);
    EXPECT_TRUE(g.from_still);
    EXPECT_LT(angleDeg(g.up_imu, up_true), 1.0) << seed;
    EXPECT_LT((g.gyro_bias - n.gyro_bias).norm(), 2e-3) << seed;
    EXPECT_GT(g.gyro_bias_sigma_radps, 0.0);
    // A standing person sways (2 mrad at 0.3 Hz): the mean sway rate over the window adds up
    // to 2 * 2e-3 rad / 1 s = 4e-3 rad/s to the bias; gravity stays within 1 deg.
    const GravityInit h = initFrom(simulateImu(standing(kTilted, 0.002), 0.0, 4.0, 200.0, n, seed));
    ASSERT_TRUE(h.ok);
    EXPECT_TRUE(h.from_still);
    EXPECT_LT(angleDeg(h.up_imu, up_true), 1.0) << seed;
    EXPECT_LT((h.gyro_bias - n.gyro_bias).norm(), 6e-3) << seed;
  }
}

// A noisy sensor (the synthetic suite's 0.005 rad/s/sqrt(Hz) and 0.05 m/s^2/sqrt(Hz) at
// 200 Hz: 0.07 rad/s and 0.7 m/s^2 per sample) is still when it does not move: the white
// noise is separated from motion by the within-block spread.
TEST(ImuInit, HeavyWhiteNoiseIsStillNotMotion) {
  ImuNoise n;
  n.gyro_sigma = 0.005 * std::sqrt(200.0);
  n.accel_sigma = 0.05 * std::sqrt(200.0);
  n.gyro_bias = Eigen::Vector3d(0.004, -0.003, 0.005);
  const Eigen::Vector3d up_true = kTilted.transpose() * Eigen::Vector3d::UnitZ();
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const GravityInit g = initFrom(simulateImu(standing(kTilted), 0.0, 3.0, 200.0, n, seed));
    ASSERT_TRUE(g.ok);
    EXPECT_TRUE(g.from_still) << seed;
    EXPECT_LT(g.t_imu, 1.5) << seed;
    // Mean of 200 samples: 0.05 m/s^2 per axis -> 0.3 deg, 0.005 rad/s per axis.
    EXPECT_LT(angleDeg(g.up_imu, up_true), 1.0) << seed;
    EXPECT_LT((g.gyro_bias - n.gyro_bias).norm(), 0.02) << seed;
    // The reported per-axis sigma is that of the mean: the measured white noise over sqrt(n)
    // (0.07 / sqrt(200) = 0.005 rad/s), not the configured gyro_noise_radps (0.01 / sqrt(200)
    // = 7e-4, six times too optimistic for this sensor).
    EXPECT_NEAR(g.gyro_bias_sigma_radps, 0.005, 0.001) << seed;
  }
  // The same noise while walking is not still.
  ImuParams p;
  ImuBuffer b(p);
  for (const auto& s : simulateImu(walking(0.03), 0.0, 2.0, 200.0, n)) b.insert(s);
  ImuWindowStats w;
  ASSERT_TRUE(imuWindowStats(b, 1.0, 2.0, p.still_block_s, &w));
  EXPECT_FALSE(isStill(w, p, 1.0));
}

TEST(ImuInit, StillnessRejectsWalkingAndSteadyRotation) {
  ImuParams p;
  ImuNoise n;
  n.gyro_sigma = 0.005;
  n.accel_sigma = 0.05;
  {
    ImuBuffer b(p);
    for (const auto& s : simulateImu(walking(0.02), 0.0, 2.0, 200.0, n)) b.insert(s);
    ImuWindowStats w;
    ASSERT_TRUE(imuWindowStats(b, 1.0, 2.0, p.still_block_s, &w));
    EXPECT_FALSE(isStill(w, p, 1.0)) << w.gyro_block_std_radps << " " << w.accel_block_std_mps2;
  }
  {
    // Turning at a steady 0.5 rad/s: low variance but the mean rate is no bias.
    ImuBuffer b(p);
    auto turning = [](double t) {
      Pose P;
      P.R_w_imu = ypr(0.5 * t, 0, 0);
      P.p_w_imu.setZero();
      return P;
    };
    for (const auto& s : simulateImu(turning, 0.0, 2.0, 200.0, n)) b.insert(s);
    ImuWindowStats w;
    ASSERT_TRUE(imuWindowStats(b, 1.0, 2.0, p.still_block_s, &w));
    EXPECT_FALSE(isStill(w, p, 1.0));
  }
  {
    // Not enough coverage of the window.
    ImuBuffer b(p);
    for (const auto& s : simulateImu(standing(kTilted), 0.0, 0.5, 200.0, n)) b.insert(s);
    ImuWindowStats w;
    ASSERT_TRUE(imuWindowStats(b, -0.5, 0.5, p.still_block_s, &w));
    EXPECT_FALSE(isStill(w, p, 1.0));
  }
}

TEST(ImuInit, MovingInitialisationWhenNeverStill) {
  ImuNoise n;
  n.gyro_sigma = 0.005;
  n.accel_sigma = 0.05;
  n.accel_bias = Eigen::Vector3d(0.05, -0.05, 0.05);
  const Motion m = walking(0.02);
  const auto v = simulateImu(m, 0.0, 6.0, 200.0, n);
  const GravityInit g = initFrom(v);
  ASSERT_TRUE(g.ok);
  EXPECT_FALSE(g.from_still);
  EXPECT_GE(g.t_imu, 3.0 - 1e-9);
  const Eigen::Vector3d up_true = m(g.t_imu).R_w_imu.transpose() * Eigen::Vector3d::UnitZ();
  // Error = mean acceleration over the window (weaving path) + bias: within 2 deg.
  EXPECT_LT(angleDeg(g.up_imu, up_true), 2.0);
  EXPECT_EQ(g.gyro_bias, Eigen::Vector3d::Zero());
}

TEST(ImuInit, GravityAlignedRotationKeepsHeading) {
  // Camera optical frame (x right, y down, z forward) pitched down 20 deg and rolled 5 deg
  // in a world whose x axis is the walking direction.
  const Eigen::Matrix3d R_level_cam = (Eigen::Matrix3d() << 0, 0, 1, -1, 0, 0, 0, -1, 0).finished();
  const Eigen::Matrix3d R_w_cam = ypr(0.0, 20.0 * M_PI / 180, 5.0 * M_PI / 180) * R_level_cam;
  const Eigen::Vector3d up_cam = R_w_cam.transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Matrix3d R_odom_cam = gravityAlignedRotation(up_cam);
  EXPECT_LT((R_odom_cam * R_odom_cam.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(R_odom_cam.determinant(), 1.0, 1e-12);
  EXPECT_LT(angleDeg(R_odom_cam * up_cam, Eigen::Vector3d::UnitZ()), 1e-9);
  // Heading: the optical axis maps into the x-z plane with positive x.
  const Eigen::Vector3d fwd = R_odom_cam * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(fwd.y(), 0.0, 1e-12);
  EXPECT_GT(fwd.x(), 0.9);
  // With pitch only, odom equals the world (yaw of the camera is 0 there).
  const Eigen::Matrix3d R_w_cam2 = ypr(0.0, 0.3, 0.0) * R_level_cam;
  EXPECT_LT(
      (gravityAlignedRotation(R_w_cam2.transpose() * Eigen::Vector3d::UnitZ()) - R_w_cam2).norm(),
      1e-12);
  // Degenerate: looking straight down still gives a proper rotation with z up.
  const Eigen::Matrix3d Rd = gravityAlignedRotation(Eigen::Vector3d(0, 0, -1));
  EXPECT_NEAR(Rd.determinant(), 1.0, 1e-12);
  EXPECT_LT(angleDeg(Rd * Eigen::Vector3d(0, 0, -1), Eigen::Vector3d::UnitZ()), 1e-9);
}

TEST(ImuInit, BiasTrackingFromVisualRotations) {
  ImuParams p;
  p.buffer_duration_s = 60.0;  // the whole run is buffered up front
  // An accurate VO (the default trusts visual rotations less: monocular drift leaks into the
  // bias and from there into the up direction).
  p.visual_rotation_sigma_rad = 0.002;
  const Motion m = walking(0.01);
  ImuNoise n;
  n.gyro_sigma = 0.005;
  n.gyro_bias = Eigen::Vector3d(0.02, -0.015, 0.01);
  ImuBuffer b(p);
  for (const auto& s : simulateImu(m, 0.0, 40.0, 200.0, n)) b.insert(s);
  GyroBiasTracker tr(p);
  tr.init(Eigen::Vector3d::Zero(), p.gyro_bias_sigma_radps);  // moving init: bias unknown
  std::mt19937 rng(5);
  std::normal_distribution<double> vis(0.0, 0.001);  // rad, visual rotation noise
  int accepted = 0;
  const double dt = 1.0 / 30.0;
  for (double t = 0.1; t + dt < 40.0; t += dt) {
    tr.propagate(dt);
    const ImuDelta d = b.integrateImuTime(t, t + dt, tr.bias(), Eigen::Vector3d::Zero());
    const Eigen::Matrix3d R_true = m(t).R_w_imu.transpose() * m(t + dt).R_w_imu;
    const Eigen::Matrix3d R_vis = R_true * expSO3(Eigen::Vector3d(vis(rng), vis(rng), vis(rng)));
    accepted += tr.updateVisual(d, R_vis);
  }
  EXPECT_GT(accepted, 1000);
  EXPECT_LT((tr.bias() - n.gyro_bias).norm(), 2e-3) << tr.bias().transpose();
  EXPECT_LT(tr.sigma(), 2e-3);
  // A wildly wrong visual rotation (tracking failure) is rejected and leaves the bias alone.
  const Eigen::Vector3d before = tr.bias();
  const ImuDelta d = b.integrateImuTime(20.0, 20.0 + dt, tr.bias(), Eigen::Vector3d::Zero());
  EXPECT_FALSE(tr.updateVisual(d, d.dR * expSO3(Eigen::Vector3d(0.2, 0, 0))));
  EXPECT_EQ(tr.bias(), before);
}

TEST(ImuInit, BiasTrackingFromLaterStillPeriods) {
  ImuParams p;
  GyroBiasTracker tr(p);
  tr.init(Eigen::Vector3d(0.01, 0.0, 0.0), 1e-3);
  tr.propagate(600.0);  // ten minutes later the bias may have walked
  const Eigen::Vector3d mean(0.013, 0.001, -0.002);
  tr.updateStill(mean, 200);
  // The still mean (sigma 0.01/sqrt(200) = 7e-4) dominates the aged prior (sigma ~5e-3).
  EXPECT_LT((tr.bias() - mean).norm(), 1e-3);
  EXPECT_LT(tr.sigma(), 1e-3);
}

// Real data: EuRoC V1_01 starts standing on the ground; the IMU must initialise from it.
TEST(ImuInit, EurocMicroStillStart) {
  const std::string path =
      std::string(TWV_SOURCE_DIR) + "/../shared/data/euroc_micro/mav0/imu0/data.csv";
  std::ifstream f(path);
  if (!f) GTEST_SKIP() << "no " << path << " (shared data not present)";
  ImuParams p;
  ImuBuffer b(p);
  ImuInitializer init(p);
  GravityInit g;
  std::string line;
  double t_first = -1;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string tok;
    double v[7];
    for (int i = 0; i < 7 && std::getline(ss, tok, ','); ++i) v[i] = std::stod(tok);
    ImuSample s;
    s.t = v[0] * 1e-9;
    if (t_first < 0) t_first = s.t;
    s.gyro = Eigen::Vector3d(v[1], v[2], v[3]);
    s.accel = Eigen::Vector3d(v[4], v[5], v[6]);
    b.insert(s);
    if (init.update(b, &g) || s.t - t_first > 5.0) break;
  }
  ASSERT_TRUE(g.ok);
  EXPECT_TRUE(g.from_still);
  EXPECT_LT(g.t_imu - t_first, 1.1);  // the first window: motor vibration is not motion
  EXPECT_NEAR(g.accel_norm_mps2, 9.81, 0.2);
  EXPECT_LT(g.gyro_bias.norm(), 0.1);  // ADIS16448: a few 0.01 rad/s at most
  // Ground truth at the start (body = IMU frame): q = (w 0.069433, x -0.824237, y -0.106942, z
  // -0.551702).
  const Eigen::Quaterniond q_w_imu(0.069433, -0.824237, -0.106942, -0.551702);
  const Eigen::Vector3d up_true =
      q_w_imu.normalized().toRotationMatrix().transpose() * Eigen::Vector3d::UnitZ();
  const double err = angleDeg(g.up_imu, up_true);
  std::printf(
      "EuRoC micro: bias [%.4f %.4f %.4f] rad/s, |f| %.4f m/s^2, gravity direction error %.3f "
      "deg\n",
      g.gyro_bias.x(), g.gyro_bias.y(), g.gyro_bias.z(), g.accel_norm_mps2, err);
  EXPECT_LT(err, 2.0);  // limited by the accelerometer bias of the real sensor
}

}  // namespace
}  // namespace twv
