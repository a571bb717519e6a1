// Minimal SO(3)/SE(3) helpers on Eigen types (rotation vectors in rad, translations in m).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace twv {

inline Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d S;
  S << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return S;
}

// Rotation vector (rad) -> rotation matrix.
inline Eigen::Matrix3d expSO3(const Eigen::Vector3d& w) {
  const double th = w.norm();
  if (th < 1e-12) return Eigen::Matrix3d::Identity() + skew(w);
  return Eigen::AngleAxisd(th, w / th).toRotationMatrix();
}

// Rotation matrix -> rotation vector (rad).
inline Eigen::Vector3d logSO3(const Eigen::Matrix3d& R) {
  Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Angle of a rotation, rad.
inline double rotationAngle(const Eigen::Matrix3d& R) {
  const double c = std::max(-1.0, std::min(1.0, 0.5 * (R.trace() - 1.0)));
  return std::acos(c);
}

// Twist xi = [v; w] -> SE(3) with first-order coupling (adequate for small inter-frame
// motions and used only as an update step inside iterative solvers).
inline Eigen::Isometry3d expSE3(const Eigen::Matrix<double, 6, 1>& xi) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d w = xi.tail<3>();
  const double th = w.norm();
  Eigen::Matrix3d V = Eigen::Matrix3d::Identity();
  if (th > 1e-9) {
    const Eigen::Matrix3d W = skew(w);
    V += (1 - std::cos(th)) / (th * th) * W + (th - std::sin(th)) / (th * th * th) * W * W;
  }
  T.linear() = expSO3(w);
  T.translation() = V * xi.head<3>();
  return T;
}

}  // namespace twv
