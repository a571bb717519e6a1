// IMU initialisation (gyro bias, direction of gravity), the gravity-aligned odom frame, and
// slow gyro-bias tracking afterwards.
#pragma once

#include <Eigen/Core>

#include "thin_wire_vo/core/imu/imu_buffer.h"
#include "thin_wire_vo/core/imu/imu_params.h"

namespace twv {

// Sample statistics of the IMU over a time window.
struct ImuWindowStats {
  int n = 0;
  double t0_imu = 0.0, t1_imu = 0.0;                     // s, first and last sample
  Eigen::Vector3d mean_gyro = Eigen::Vector3d::Zero();   // rad/s
  Eigen::Vector3d mean_accel = Eigen::Vector3d::Zero();  // m/s^2
  double gyro_std_radps = 0.0;  // sqrt(trace of the covariance) of the raw samples
  double accel_std_mps2 = 0.0;
  int blocks = 0;  // non-empty blocks of block_s
  // Spread of the block means minus what the within-block noise explains: low-frequency body
  // motion, not white noise or vibration.
  double gyro_block_std_radps = 0.0;
  double accel_block_std_mps2 = 0.0;
  double max_gap_s = 0.0;
  int saturated = 0;  // samples with any saturation flag
};

// Statistics of the samples with t0_imu <= t <= t1_imu, block spreads over blocks of
// block_s. false if fewer than 2 samples.
bool imuWindowStats(const ImuBuffer& buf, double t0_imu, double t1_imu, double block_s,
                    ImuWindowStats* out);

// Still = low spread of the block means of gyro and accel (vibration of a running motor or
// engine averages out within a block, body motion does not), small mean rate (it becomes the bias),
// |mean accel| near gravity, no saturation, no gap, and the window actually covered (>= 80 %).
bool isStill(const ImuWindowStats& w, const ImuParams& p, double window_s);

// Per-axis gyro sample noise of a still window (rad/s): as measured (vibration included), at
// least the configured imu/gyro_noise_radps.
double gyroSampleSigma(const ImuWindowStats& w, const ImuParams& p);

struct GravityInit {
  bool ok = false;
  bool from_still = false;  // true: bias and gravity from a still period; false: moving init
  double t_imu = 0.0;       // s, instant at which up_imu holds (end of the window)
  Eigen::Vector3d up_imu = Eigen::Vector3d::UnitZ();    // unit, opposite to gravity, IMU frame
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();  // rad/s
  double gyro_bias_sigma_radps = 0.0;
  double accel_norm_mps2 = 0.0;  // |mean specific force| (still) or |mean| (moving)
};

// Looks for the first still window in the incoming data; if none is found within
// init_timeout_s of data, initialises gravity while moving: the specific force averaged
// over the window in the (gyro-propagated) frame of its end is up to within the mean
// acceleration over the window (small for walking), and the gyro bias stays unknown (0).
class ImuInitializer {
 public:
  explicit ImuInitializer(const ImuParams& params = ImuParams()) : p_(params) {}
  // Call whenever new samples are in the buffer (e.g. once per frame). true once initialised;
  // *out is then filled (and stays the same on later calls).
  bool update(const ImuBuffer& buf, GravityInit* out);
  bool initialised() const { return result_.ok; }
  const GravityInit& result() const { return result_; }
  void reset();

 private:
  ImuParams p_;
  GravityInit result_;
  double first_t_ = 0.0;
  bool have_first_ = false;
  double last_checked_t_ = -1e300;
};

// Rotation from the camera frame to a gravity-aligned odom frame (REP 103: x forward, y left,
// z up) given "up" in camera coordinates. Yaw is free: x is the camera's optical axis
// projected on the horizontal plane (the image's up direction if the camera looks straight
// up or down). Returns R_odom_cam.
Eigen::Matrix3d gravityAlignedRotation(const Eigen::Vector3d& up_cam);

// Gyro bias as a 3-state Kalman filter with a random walk. Measurements: the mean gyro of a
// still period, or the disagreement between a gyro-integrated and a visually estimated
// rotation over the same interval (dR(bg + d) ~ dR Exp(J_R_bg d)).
class GyroBiasTracker {
 public:
  explicit GyroBiasTracker(const ImuParams& params = ImuParams());
  void init(const Eigen::Vector3d& bias_radps, double sigma_radps);
  bool initialised() const { return init_; }
  // Random walk over dt_s.
  void propagate(double dt_s);
  // Mean gyro over n still samples with a per-axis sample sigma (<= 0: gyro_noise_radps).
  void updateStill(const Eigen::Vector3d& mean_gyro_radps, int n, double sample_sigma_radps = -1.0);
  // d: gyro delta integrated with bias(); R_imu0_imu1_visual: the same rotation from vision
  // (R_cam_imu^T R_cam0_cam1 R_cam_imu). false if rejected as an outlier or too short.
  bool updateVisual(const ImuDelta& d, const Eigen::Matrix3d& R_imu0_imu1_visual);
  // Estimate and covariance corrected by another filter (the gravity filter's bias part).
  void set(const Eigen::Vector3d& bias_radps, const Eigen::Matrix3d& P);
  const Eigen::Vector3d& bias() const { return bias_; }
  const Eigen::Matrix3d& covariance() const { return P_; }
  double sigma() const { return std::sqrt(P_.trace() / 3.0); }  // rad/s, rms per axis

 private:
  ImuParams p_;
  bool init_ = false;
  Eigen::Vector3d bias_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d P_ = Eigen::Matrix3d::Identity();
};

}  // namespace twv
