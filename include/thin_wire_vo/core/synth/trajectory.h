// Walking trajectory of the chest-mounted camera: a smooth, twice-differentiable path
// (gentle sinusoidal curves) traversed with a C2 speed profile, plus gait terms (bobbing,
// sway, surge, yaw/roll/pitch oscillation) that fade in with walking. Position,
// velocity, acceleration and body rate are all analytic (forward-mode second-order jets).
//
// World frame: z up, origin on the ground below the start, the path heads along +x.
// Body frame: x forward, y left, z up. Camera optical frame: x right, y down, z forward.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "thin_wire_vo/core/synth/scene_config.h"

namespace twv::synth {

struct CameraState {
  double t = 0;  // s (walk time, 0 = first frame)
  Eigen::Matrix3d R_world_cam = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_world_cam = Eigen::Vector3d::Zero();  // m
  Eigen::Vector3d v_world = Eigen::Vector3d::Zero();      // m/s
  Eigen::Vector3d a_world = Eigen::Vector3d::Zero();      // m/s^2
  Eigen::Vector3d w_cam = Eigen::Vector3d::Zero();        // body rate in the camera frame, rad/s
};

class WalkTrajectory {
 public:
  explicit WalkTrajectory(const SceneConfig& config);

  // t: walk time in s (0 = first frame). Defined for any t (still before 0).
  CameraState state(double t) const;

  // Nominal path (no gait): lateral offset y = f(x) and its slope. The path parameter is x.
  double pathY(double x) const;
  double pathSlope(double x) const;
  Eigen::Vector2d pathPoint(double x) const { return {x, pathY(x)}; }
  Eigen::Vector2d pathTangent(double x) const;  // unit
  Eigen::Vector2d pathNormal(double x) const;   // unit, to the left
  // x reached along the path after `along_m` metres of arc length from x = 0.
  double xAtArcLength(double along_m) const;
  // Arc length from x = 0 to x.
  double arcLength(double x) const;
  // Nearest path point to p (xy): returns path x, and the signed lateral offset (+ left).
  double project(const Eigen::Vector2d& p, double* lateral_m) const;
  // Nominal forward progress x(t) of the walker, m.
  double progressX(double t) const;

 private:
  SceneConfig cfg_;
  double k1_, k2_, a1_, a2_, ph1_, ph2_;  // path curve terms
  std::vector<double> arc_table_;         // arc length at x = i * kArcStep
  static constexpr double kArcStep = 0.05;
};

}  // namespace twv::synth
