// Analytic body motions for the IMU tests and their ideal/noisy IMU measurements.
// World frame: z up, gravity (0, 0, -g). Derivatives are taken numerically from the analytic
// pose (5-point stencil for acceleration, symmetric log for the body rate: errors < 1e-6).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "thin_wire_vo/core/common/lie.h"
#include "thin_wire_vo/core/pipeline/types.h"

namespace twv {
namespace testing_imu {

constexpr double kG = 9.80665;

struct Pose {
  Eigen::Matrix3d R_w_imu;
  Eigen::Vector3d p_w_imu;  // m
};
using Motion = std::function<Pose(double)>;

inline Eigen::Matrix3d ypr(double yaw, double pitch, double roll) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// Ideal specific force and body rate of the IMU at t.
inline void idealImu(const Motion& m, double t, Eigen::Vector3d* gyro, Eigen::Vector3d* accel) {
  const double h = 1e-3;
  const Eigen::Vector3d a = (-m(t + 2 * h).p_w_imu + 16 * m(t + h).p_w_imu - 30 * m(t).p_w_imu +
                             16 * m(t - h).p_w_imu - m(t - 2 * h).p_w_imu) /
                            (12 * h * h);
  const Pose P = m(t);
  *accel = P.R_w_imu.transpose() * (a - Eigen::Vector3d(0, 0, -kG));
  const double hr = 1e-4;
  *gyro = logSO3(m(t - hr).R_w_imu.transpose() * m(t + hr).R_w_imu) / (2 * hr);
}

struct ImuNoise {
  double gyro_sigma = 0.0;   // rad/s per sample
  double accel_sigma = 0.0;  // m/s^2 per sample
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
};

// Samples at rate_hz on [t0, t1].
inline std::vector<ImuSample> simulateImu(const Motion& m, double t0, double t1, double rate_hz,
                                          const ImuNoise& noise, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<ImuSample> out;
  const int n = static_cast<int>(std::floor((t1 - t0) * rate_hz + 1e-9));
  for (int i = 0; i <= n; ++i) {
    ImuSample s;
    s.t = t0 + i / rate_hz;
    idealImu(m, s.t, &s.gyro, &s.accel);
    s.gyro += noise.gyro_bias + noise.gyro_sigma * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    s.accel += noise.accel_bias + noise.accel_sigma * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    out.push_back(s);
  }
  return out;
}

// A pedestrian: 1.2 m/s along a gently weaving path, 2 Hz vertical bob and fore-aft surge of
// bob_m amplitude, 1 Hz lateral sway, head pitch/roll/yaw oscillations.
inline Motion walking(double bob_m = 0.005, double height_m = 1.6) {
  return [=](double t) {
    Pose P;
    const double f = 2.0;  // Hz, step frequency
    const double x = 1.2 * t + bob_m * std::sin(2 * M_PI * f * t + 0.7);
    const double y = 0.8 * std::sin(0.25 * t) + 0.02 * std::sin(M_PI * f * t);
    const double z = height_m + bob_m * std::sin(2 * M_PI * f * t);
    P.p_w_imu = Eigen::Vector3d(x, y, z);
    const double yaw = std::atan(0.8 * 0.25 * std::cos(0.25 * t) / 1.2) + 0.05 * std::sin(M_PI * t);
    const double pitch = 0.25 + 0.03 * std::sin(2 * M_PI * f * t + 1.0);  // looking slightly down
    const double roll = 0.02 * std::sin(M_PI * f * t);
    P.R_w_imu = ypr(yaw, pitch, roll);
    return P;
  };
}

// Standing: fixed orientation with a slight body sway (amplitude sway_rad at 0.3 Hz).
inline Motion standing(const Eigen::Matrix3d& R_w_imu, double sway_rad = 0.0) {
  return [=](double t) {
    Pose P;
    P.R_w_imu = R_w_imu * ypr(0.0, sway_rad * std::sin(2 * M_PI * 0.3 * t),
                              0.5 * sway_rad * std::sin(2 * M_PI * 0.23 * t));
    P.p_w_imu = Eigen::Vector3d(0, 0, 1.5);
    return P;
  };
}

// Angle between two unit vectors, deg.
inline double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.normalized().cross(b.normalized()).norm(),
                    a.normalized().dot(b.normalized())) *
         180.0 / M_PI;
}

}  // namespace testing_imu
}  // namespace twv
