// A visual-inertial simulation for the scale estimator: a walking IMU + camera, a noisy IMU in
// an ImuBuffer, and a "visual odometry" that reports the camera pose with noise, a small
// gravity misalignment and an arbitrary scale.
#pragma once

#include <functional>
#include <random>
#include <vector>

#include "synthetic_motion.h"
#include "thin_wire_vo/core/imu/imu_buffer.h"
#include "thin_wire_vo/core/imu/scale_estimator.h"

namespace twv {
namespace testing_imu {

struct ScaleSimConfig {
  Motion motion = walking(0.005);
  double duration_s = 30.0;
  double fps = 30.0;
  double imu_rate_hz = 200.0;
  double true_scale = 2.7;  // m per visual unit
  // Optional drifting VO scale (m per visual unit at t; overrides true_scale): the visual
  // trajectory stays continuous, its increments are divided by the scale of their time.
  std::function<double(double)> scale_of_t;
  ImuNoise noise;
  double vis_pos_sigma_m = 0.001;     // m, white noise of the visual position (before scaling)
  double vis_rot_sigma_deg = 0.1;     // deg, white noise of the visual orientation
  double gravity_misalign_deg = 0.3;  // deg, error of the gravity alignment of odom
  Eigen::Vector3d gyro_bias_error =
      Eigen::Vector3d(1e-3, -1e-3, 5e-4);  // rad/s, of the estimate used
  Eigen::Isometry3d T_cam_imu = Eigen::Isometry3d::Identity();
  unsigned seed = 1;
  // Optional corruption of the IMU stream (sample index, sample) before insertion.
  std::function<void(int, ImuSample*)> corrupt;
  // Optional hook per frame (t, estimator) e.g. to rescale or break.
  std::function<void(double, ScaleEstimator*)> on_frame;
};

struct ScaleSimPoint {
  double t;
  ScaleEstimate est;
};

inline ScaleSimConfig defaultScaleSim() {
  ScaleSimConfig c;
  c.noise.gyro_sigma = 0.005;  // rad/s per sample at 200 Hz (phone grade or worse)
  c.noise.accel_sigma = 0.05;  // m/s^2 per sample
  c.noise.gyro_bias = Eigen::Vector3d(0.01, -0.02, 0.015);
  c.noise.accel_bias = Eigen::Vector3d(0.08, -0.05, 0.1);
  // Phone-like mount: camera optical frame = IMU frame flipped about x, plus a small rotation
  // and a lever arm of a few cm.
  c.T_cam_imu.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal() * ypr(0.02, -0.01, 0.03);
  c.T_cam_imu.translation() = Eigen::Vector3d(0.03, -0.01, 0.005);
  return c;
}

inline std::vector<ScaleSimPoint> runScaleSim(const ScaleSimConfig& c, const ImuParams& p,
                                              ImuBuffer* buffer_out = nullptr,
                                              ScaleEstimator* est_out = nullptr) {
  ImuBuffer buf(p);
  ScaleEstimator local(p);
  ScaleEstimator& est = est_out ? *est_out : local;
  est.setExtrinsic(c.T_cam_imu);
  std::vector<ImuSample> imu =
      simulateImu(c.motion, 0.0, c.duration_s + 0.1, c.imu_rate_hz, c.noise, c.seed);
  if (c.corrupt)
    for (size_t n = 0; n < imu.size(); ++n) c.corrupt(static_cast<int>(n), &imu[n]);
  std::mt19937 rng(c.seed + 1000);
  std::normal_distribution<double> n01(0.0, 1.0);
  const Eigen::Matrix3d R_odom_w = Eigen::AngleAxisd(c.gravity_misalign_deg * M_PI / 180.0,
                                                     Eigen::Vector3d(1, 1, 0).normalized())
                                       .toRotationMatrix();
  const Eigen::Matrix3d R_imu_cam = c.T_cam_imu.linear().transpose();
  const Eigen::Vector3d p_imu_cam = -R_imu_cam * c.T_cam_imu.translation();  // camera in IMU frame
  const Eigen::Vector3d bg_est = c.noise.gyro_bias + c.gyro_bias_error;
  std::vector<ScaleSimPoint> out;
  size_t next = 0;
  double t_prev = -1.0;
  Eigen::Vector3d c_clean = Eigen::Vector3d::Zero(), p_prev = Eigen::Vector3d::Zero();
  const double rs = c.vis_rot_sigma_deg * M_PI / 180.0;
  for (int k = 0;; ++k) {
    const double t = 0.05 + k / c.fps;
    if (t > c.duration_s) break;
    // Samples up to just past the frame (IMU clock); a NaN stamp is inserted (and dropped).
    while (next < imu.size() && !(imu[next].t > buf.toImuTime(t) + 0.006)) buf.insert(imu[next++]);
    const Pose P = c.motion(t);
    const Eigen::Matrix3d R_w_cam = P.R_w_imu * R_imu_cam;
    const Eigen::Vector3d p_w_cam = P.p_w_imu + P.R_w_imu * p_imu_cam;
    const Eigen::Vector3d noise_p(n01(rng), n01(rng), n01(rng));
    Eigen::Vector3d c_vis;
    if (c.scale_of_t) {
      const Eigen::Vector3d p_odom = R_odom_w * p_w_cam;
      const double s = c.scale_of_t(t);
      c_clean =
          k == 0 ? Eigen::Vector3d(p_odom / s) : Eigen::Vector3d(c_clean + (p_odom - p_prev) / s);
      p_prev = p_odom;
      c_vis = c_clean + c.vis_pos_sigma_m * noise_p / s;
    } else {
      c_vis = (R_odom_w * p_w_cam + c.vis_pos_sigma_m * noise_p) / c.true_scale;
    }
    const Eigen::Matrix3d R_odom_cam =
        R_odom_w * R_w_cam * expSO3(rs * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)));
    ImuDelta d;
    if (t_prev >= 0.0) d = buf.integrate(t_prev, t, bg_est, Eigen::Vector3d::Zero());
    est.addFrame(t, c_vis, R_odom_cam, d);
    if (c.on_frame) c.on_frame(t, &est);
    out.push_back({t, est.estimate()});
    t_prev = t;
  }
  if (buffer_out) *buffer_out = buf;
  return out;
}

}  // namespace testing_imu
}  // namespace twv
