// Trajectory derivatives and IMU consistency: integrating the simulated IMU over 1 s
// windows reproduces the ground-truth rotation and velocity change, exactly (up to
// integration error) without noise, and within the stated noise model with noise.
#include <gtest/gtest.h>

#include <cmath>

#include "thin_wire_vo/core/common/lie.h"
#include "thin_wire_vo/core/synth/imu_sim.h"
#include "thin_wire_vo/core/synth/scene_config.h"
#include "thin_wire_vo/core/synth/trajectory.h"

using namespace twv;
using namespace twv::synth;

namespace {

struct WindowError {
  double rot_rad = 0;  // |log(R_imu^T R_gt)|
  double vel_mps = 0;  // |dv_imu - dv_gt|
};

// Integrates samples [k0, k1) (midpoint rule on the rotation, trapezoid on the specific
// force), starting from the true state at sample k0. Biases are removed with their true
// values if `remove_bias`.
WindowError integrateWindow(const WalkTrajectory& traj, const std::vector<SynthImuSample>& imu,
                            size_t k0, size_t k1, bool remove_bias) {
  const Eigen::Vector3d g(0, 0, -kGravity);
  const CameraState s0 = traj.state(imu[k0].t), s1 = traj.state(imu[k1].t);
  Eigen::Matrix3d R = s0.R_world_cam;
  Eigen::Vector3d v = s0.v_world;
  for (size_t k = k0; k < k1; ++k) {
    const double dt = imu[k + 1].t - imu[k].t;
    Eigen::Vector3d w0 = imu[k].gyro, w1 = imu[k + 1].gyro, a0 = imu[k].accel,
                    a1 = imu[k + 1].accel;
    if (remove_bias) {
      w0 -= imu[k].gyro_bias;
      w1 -= imu[k + 1].gyro_bias;
      a0 -= imu[k].accel_bias;
      a1 -= imu[k + 1].accel_bias;
    }
    const Eigen::Matrix3d R1 = R * expSO3(0.5 * (w0 + w1) * dt);
    v += 0.5 * (R * a0 + R1 * a1) * dt + g * dt;
    R = R1;
  }
  WindowError e;
  e.rot_rad = rotationAngle(R.transpose() * s1.R_world_cam);
  e.vel_mps = (v - s1.v_world).norm();
  return e;
}

SceneConfig walkScene() { return builtinScene("fast_walk", 3); }

}  // namespace

TEST(SynthTrajectory, AnalyticDerivativesMatchFiniteDifferences) {
  const SceneConfig c = walkScene();
  const WalkTrajectory traj(c);
  const double h = 1e-4;
  for (double t : {0.5, c.walk.still_s + 0.3 * c.walk.accel_s, 5.0, 11.3, 17.9}) {
    const CameraState m = traj.state(t - h), s = traj.state(t), p = traj.state(t + h);
    const Eigen::Vector3d v_fd = (p.p_world_cam - m.p_world_cam) / (2 * h);
    const Eigen::Vector3d a_fd = (p.v_world - m.v_world) / (2 * h);
    const Eigen::Vector3d w_fd = logSO3(m.R_world_cam.transpose() * p.R_world_cam) / (2 * h);
    EXPECT_LT((v_fd - s.v_world).norm(), 1e-6) << "t=" << t;
    EXPECT_LT((a_fd - s.a_world).norm(), 1e-5) << "t=" << t;
    EXPECT_LT((w_fd - s.w_cam).norm(), 1e-6) << "t=" << t;
  }
}

TEST(SynthTrajectory, StillStartThenWalkingWithGait) {
  const SceneConfig c = walkScene();
  const WalkTrajectory traj(c);
  // Standing still at the start: no motion at all.
  const CameraState s0 = traj.state(0.0), s1 = traj.state(c.walk.still_s - 0.01);
  EXPECT_LT((s0.p_world_cam - s1.p_world_cam).norm(), 1e-12);
  EXPECT_LT(s1.v_world.norm(), 1e-12);
  EXPECT_LT(s1.w_cam.norm(), 1e-12);
  EXPECT_NEAR(s0.p_world_cam.z(), c.camera.height_m, 1e-12);
  EXPECT_NEAR(s0.p_world_cam.head<2>().norm(), 0.0, 1e-12);
  // Pitched down by pitch_deg: the optical axis points below the horizon.
  const Eigen::Vector3d fwd = s0.R_world_cam.col(2);
  EXPECT_NEAR(std::asin(-fwd.z()) * 180 / M_PI, c.camera.pitch_deg, 1e-9);
  // Walking: forward speed and vertical bobbing as specified.
  double zmin = 1e9, zmax = -1e9, vsum = 0;
  int n = 0;
  for (double t = c.walk.still_s + c.walk.accel_s + 1; t < c.walk.duration_s; t += 0.01, ++n) {
    const CameraState s = traj.state(t);
    zmin = std::min(zmin, s.p_world_cam.z());
    zmax = std::max(zmax, s.p_world_cam.z());
    vsum += s.v_world.head<2>().norm();
  }
  EXPECT_NEAR(0.5 * (zmax - zmin), c.walk.bob_m, 0.1 * c.walk.bob_m);
  EXPECT_NEAR(vsum / n, c.walk.speed_mps, 0.05 * c.walk.speed_mps);
}

TEST(SynthImu, StillImuReadsGravityUp) {
  SceneConfig c = walkScene();
  c.imu.gyro_noise_density = c.imu.accel_noise_density = 0;
  c.imu.gyro_random_walk = c.imu.accel_random_walk = 0;
  c.imu.gyro_bias_sigma = c.imu.accel_bias_sigma = 0;
  const WalkTrajectory traj(c);
  const auto imu = simulateImu(c, traj, 1.0);
  ASSERT_EQ(imu.size(), 201u);
  EXPECT_EQ(imu[1].stamp_ns - imu[0].stamp_ns, 5000000);
  EXPECT_EQ(imu[0].stamp_ns, 1000000000);
  const Eigen::Vector3d up_cam = traj.state(0).R_world_cam.transpose() * Eigen::Vector3d::UnitZ();
  EXPECT_LT((imu[10].accel - kGravity * up_cam).norm(), 1e-12);
  EXPECT_NEAR(imu[10].accel.norm(), 9.81, 1e-12);
  EXPECT_LT(imu[10].gyro.norm(), 1e-12);
}

TEST(SynthImu, NoiseFreeIntegrationMatchesGroundTruth) {
  SceneConfig c = walkScene();
  c.imu.gyro_noise_density = c.imu.accel_noise_density = 0;
  c.imu.gyro_random_walk = c.imu.accel_random_walk = 0;
  c.imu.gyro_bias_sigma = c.imu.accel_bias_sigma = 0;
  const WalkTrajectory traj(c);
  const auto imu = simulateImu(c, traj, c.walk.duration_s - 0.1);
  double worst_r = 0, worst_v = 0;
  for (size_t k0 = 0; k0 + 200 < imu.size(); k0 += 200) {
    const WindowError e = integrateWindow(traj, imu, k0, k0 + 200, false);
    worst_r = std::max(worst_r, e.rot_rad);
    worst_v = std::max(worst_v, e.vel_mps);
  }
  // Discretisation error at 200 Hz only (body rates ~1 rad/s, gait jerk ~50 m/s^3).
  EXPECT_LT(worst_r, 1e-4);
  EXPECT_LT(worst_v, 2e-3);
}

TEST(SynthImu, NoisyIntegrationAgreesWithinTheNoiseModel) {
  const SceneConfig c = walkScene();
  const WalkTrajectory traj(c);
  const auto imu = simulateImu(c, traj, c.walk.duration_s - 0.1);
  // Expected per-axis sigma over T = 1 s: rotation sigma_g sqrt(T); velocity from accel
  // white noise sigma_a sqrt(T) plus gravity seen through the growing attitude error,
  // g * sigma_g * sqrt(int_0^T (T - t) dt) = g sigma_g T^1.5 / sqrt(3) (per tilt axis).
  const double T = 1.0, sg = c.imu.gyro_noise_density, sa = c.imu.accel_noise_density;
  const double rot_sigma = sg * std::sqrt(T) * std::sqrt(3.0);  // norm over 3 axes
  const double vel_sigma =
      std::sqrt(3 * sa * sa * T + 2 * std::pow(kGravity * sg, 2) * T * T * T / 3);
  double sr = 0, sv = 0, worst_r = 0, worst_v = 0;
  int n = 0;
  for (size_t k0 = 0; k0 + 200 < imu.size(); k0 += 100, ++n) {
    const WindowError e = integrateWindow(traj, imu, k0, k0 + 200, true);
    sr += e.rot_rad * e.rot_rad;
    sv += e.vel_mps * e.vel_mps;
    worst_r = std::max(worst_r, e.rot_rad);
    worst_v = std::max(worst_v, e.vel_mps);
  }
  ASSERT_GT(n, 20);
  const double rms_r = std::sqrt(sr / n), rms_v = std::sqrt(sv / n);
  // The RMS over ~40 windows is within a factor of ~1.6 of the model (its own spread is ~10 %).
  EXPECT_GT(rms_r, 0.6 * rot_sigma);
  EXPECT_LT(rms_r, 1.6 * rot_sigma);
  EXPECT_GT(rms_v, 0.6 * vel_sigma);
  EXPECT_LT(rms_v, 1.6 * vel_sigma);
  EXPECT_LT(worst_r, 4 * rot_sigma);
  EXPECT_LT(worst_v, 4 * vel_sigma);
  // And without removing the biases the error is visibly larger (biases are simulated).
  double sb = 0;
  for (size_t k0 = 0; k0 + 200 < imu.size(); k0 += 100) {
    const WindowError e = integrateWindow(traj, imu, k0, k0 + 200, false);
    sb += e.rot_rad * e.rot_rad;
  }
  EXPECT_GT(std::sqrt(sb / n), rms_r);
}

TEST(SynthImu, BiasesRandomWalkAtTheStatedRate) {
  SceneConfig c = walkScene();
  c.imu.gyro_random_walk = 0.01;  // exaggerated to measure it over a short walk
  const WalkTrajectory traj(c);
  const auto imu = simulateImu(c, traj, c.walk.duration_s - 0.1);
  // Bias increments over 1 s: sigma = random_walk * sqrt(1 s) per axis.
  double s2 = 0;
  int n = 0;
  for (size_t k = 0; k + 200 < imu.size(); k += 200, ++n)
    s2 += (imu[k + 200].gyro_bias - imu[k].gyro_bias).squaredNorm() / 3;
  EXPECT_NEAR(std::sqrt(s2 / n), 0.01, 0.004);
}
