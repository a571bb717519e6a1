// IMU simulation in the camera optical frame (T_cam_imu = identity):
//   gyro  = w_cam + b_g + n_g
//   accel = R_world_cam^T (a_world - g) + b_a + n_a,  g = (0, 0, -9.81) m/s^2
// White noise sigma per sample = density * sqrt(rate); biases start at N(0, bias_sigma)
// and random-walk with sigma = random_walk * sqrt(dt) per sample.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "thin_wire_vo/core/synth/scene_config.h"
#include "thin_wire_vo/core/synth/trajectory.h"

namespace twv::synth {

constexpr double kGravity = 9.81;  // m/s^2

struct SynthImuSample {
  int64_t stamp_ns = 0;
  double t = 0;               // walk time, s
  Eigen::Vector3d gyro;       // rad/s
  Eigen::Vector3d accel;      // m/s^2
  Eigen::Vector3d gyro_bias;  // true bias at this sample
  Eigen::Vector3d accel_bias;
};

// Samples from the first frame's stamp to `end_t` (walk time, inclusive) at imu.rate_hz.
std::vector<SynthImuSample> simulateImu(const SceneConfig& config, const WalkTrajectory& traj,
                                        double end_t);

}  // namespace twv::synth
