// Metric velocity of the IMU in the gravity-aligned odom, for a translation prior in tracking
// (tight coupling of the translation).
//
// Why: a monocular VO's scale drifts because every tracked translation is noisy (on the
// synthetic suite ~15 % of |t| per frame) and the depths triangulated from it inherit the
// error; with exact motion the map keeps its scale. The accelerometer knows the velocity
// change between frames almost exactly, the VO the velocity itself only noisily: a Kalman
// filter of v (3 states) propagated by the accelerometer and corrected by each frame's visual
// displacement averages the visual noise over ~1/sqrt(gain) frames, and its predicted
// displacement is a much better guess for the next frame than constant velocity.
//
// One step per frame interval j -> k, with the IMU delta preintegrated at zero accel bias:
//   measurement of v_j: z = (dp_imu - 1/2 g dt^2 - R_j dp(ba)) / dt, dp_imu the IMU's measured
//                       displacement (m, odom: metric camera displacement plus the lever arm)
//   propagation:       v_k = v_j + g dt + R_j dv(ba)
// The state is the velocity at the last frame; predictDisplacement() gives the next interval.
#pragma once

#include <Eigen/Core>
#include <limits>

#include "thin_wire_vo/core/imu/imu_delta.h"
#include "thin_wire_vo/core/imu/imu_params.h"

namespace twv {

struct VelocityFilterStats {
  long updates = 0;   // accepted measurements
  long rejected = 0;  // measurements outside the innovation gate
  long restarts = 0;  // (re)initialisations from a measurement
};

class VelocityFilter {
 public:
  explicit VelocityFilter(const ImuParams& p = ImuParams());

  // Forget the velocity (tracking lost, IMU gap, no scale).
  void reset();
  bool valid() const { return valid_; }

  // Interval j -> k. R_odom_imu_j: IMU orientation at j; d: delta over the interval
  // (preintegrated with zero accel bias, J_*_ba filled); g_odom: gravity (m/s^2);
  // ba: accelerometer bias (m/s^2, IMU frame); dp_meas: measured IMU displacement over the
  // interval (m, odom), or null when there is none (dead reckoning, for at most
  // velocity_max_dead_reckoning_s). An invalid delta resets the filter.
  void step(const Eigen::Matrix3d& R_odom_imu_j, const ImuDelta& d, const Eigen::Vector3d& g_odom,
            const Eigen::Vector3d& ba, const Eigen::Vector3d* dp_meas);

  // Predicted IMU displacement (m, odom) over d starting at the state's frame, and its
  // isotropic 1-sigma (m). false when the filter is not valid or d is not.
  bool predictDisplacement(const Eigen::Matrix3d& R_odom_imu, const ImuDelta& d,
                           const Eigen::Vector3d& g_odom, const Eigen::Vector3d& ba,
                           Eigen::Vector3d* dp, double* sigma_m) const;

  const Eigen::Vector3d& velocity() const { return v_; }  // m/s, odom, at the last frame
  const Eigen::Matrix3d& covariance() const { return P_; }
  const VelocityFilterStats& stats() const { return stats_; }

 private:
  ImuParams p_;
  bool valid_ = false;
  Eigen::Vector3d v_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d P_ = Eigen::Matrix3d::Zero();
  double dead_s_ = 0.0;  // s since the last accepted measurement
  int rejected_run_ = 0;
  VelocityFilterStats stats_;
};

}  // namespace twv
