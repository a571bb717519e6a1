// SE(3) helpers used by the VO: logarithm (inverse of expSE3 in common/lie.h) and a
// constant-velocity motion model that scales the last inter-frame motion to a new time step.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "thin_wire_vo/core/common/lie.h"

namespace twv {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// SE(3) -> twist [v; w] (v in the translation unit, w in rad), exact inverse of expSE3.
inline Vector6d logSE3(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d w = logSO3(T.linear());
  const double th = w.norm();
  Eigen::Matrix3d Vinv = Eigen::Matrix3d::Identity();
  if (th > 1e-9) {
    const Eigen::Matrix3d W = skew(w);
    const double half = 0.5 * th;
    Vinv += -0.5 * W + (1.0 - half * std::cos(half) / std::sin(half)) / (th * th) * W * W;
  }
  Vector6d xi;
  xi.head<3>() = Vinv * T.translation();
  xi.tail<3>() = w;
  return xi;
}

// Constant-velocity model: the motion over dt_new given the motion T over dt_old, both
// T_cur_prev style. Returns identity for non-positive times.
inline Eigen::Isometry3d scaleMotion(const Eigen::Isometry3d& T, double dt_old, double dt_new) {
  if (!(dt_old > 0.0) || !(dt_new > 0.0)) return Eigen::Isometry3d::Identity();
  return expSE3(logSE3(T) * (dt_new / dt_old));
}

}  // namespace twv
