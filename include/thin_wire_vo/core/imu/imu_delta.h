// Preintegrated IMU motion between two instants (Forster et al. style, without gravity):
//   dR = R_imu0_imu1,  dv = sum R_imu0_imu(t) (f(t) - ba) dt,  dp = double integral of the same,
// all in the IMU frame at the first instant. Gravity is added by whoever uses the delta:
//   R_w1 = R_w0 dR,  v1 = v0 + g dt + R_w0 dv,  p1 = p0 + v0 dt + 0.5 g dt^2 + R_w0 dp.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace twv {

enum class ImuDeltaStatus : uint8_t {
  kOk = 0,
  kBadInterval,  // t1 < t0 or not finite
  kNoData,       // the interval starts before the buffered data (or the buffer is empty)
  kPending,      // the interval ends after the newest sample: not yet received
  kGap,          // spacing between samples above gap_threshold_s inside the interval
};
const char* toString(ImuDeltaStatus s);

struct ImuDelta {
  ImuDeltaStatus status = ImuDeltaStatus::kNoData;
  bool valid() const { return status == ImuDeltaStatus::kOk; }

  double t0_imu = 0.0, t1_imu = 0.0;  // s, IMU clock
  double dt_s = 0.0;
  Eigen::Matrix3d dR = Eigen::Matrix3d::Identity();  // R_imu0_imu1
  Eigen::Vector3d dv = Eigen::Vector3d::Zero();      // m/s, in imu0, gravity not included
  Eigen::Vector3d dp = Eigen::Vector3d::Zero();      // m, in imu0, gravity not included
  // First-order effect of bias changes: dR(bg + d) ~ dR Exp(J_R_bg d); dv, dp are exactly
  // linear in the accel bias: dv(ba + d) = dv + J_v_ba d, dp(ba + d) = dp + J_p_ba d.
  Eigen::Matrix3d J_R_bg = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d J_v_ba = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d J_p_ba = Eigen::Matrix3d::Zero();
  Eigen::Vector3d bias_gyro = Eigen::Vector3d::Zero();   // rad/s, subtracted during integration
  Eigen::Vector3d bias_accel = Eigen::Vector3d::Zero();  // m/s^2, subtracted during integration

  int samples = 0;         // raw samples that contributed (inside or bracketing the interval)
  int gyro_saturated = 0;  // of those, flagged saturated
  int accel_saturated = 0;
  double max_gap_s = 0.0;  // largest spacing between contributing samples

  // Rotation between the camera frames at t0 and t1: R_cam0_cam1 = R_cam_imu dR R_cam_imu^T.
  Eigen::Matrix3d rotationCam(const Eigen::Matrix3d& R_cam_imu) const {
    return R_cam_imu * dR * R_cam_imu.transpose();
  }
  // Mean angular velocity over the interval in the IMU frame at t1, rad/s.
  Eigen::Vector3d meanRateImu() const;
};

// Delta over [a, c] from deltas over [a, b] and [b, c] (exact for the integrals; both must use
// the same biases). The result is valid only if both are.
ImuDelta compose(const ImuDelta& ab, const ImuDelta& bc);

// Parses "x y z qx qy qz qw" (translation m, unit quaternion) into T. Empty -> identity.
// Returns false with a one-line reason on malformed input.
bool parsePose(const std::string& text, Eigen::Isometry3d* T, std::string* error);

}  // namespace twv
