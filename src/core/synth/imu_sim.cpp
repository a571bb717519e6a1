#include "thin_wire_vo/core/synth/imu_sim.h"

#include <cmath>

#include "thin_wire_vo/core/synth/rng.h"

namespace twv::synth {

std::vector<SynthImuSample> simulateImu(const SceneConfig& config, const WalkTrajectory& traj,
                                        double end_t) {
  const ImuSpec& p = config.imu;
  Rng rng(static_cast<uint64_t>(config.seed), /*stream=*/101);
  const double dt = 1.0 / p.rate_hz;
  const double sg = p.gyro_noise_density * std::sqrt(p.rate_hz);
  const double sa = p.accel_noise_density * std::sqrt(p.rate_hz);
  const double rg = p.gyro_random_walk * std::sqrt(dt);
  const double ra = p.accel_random_walk * std::sqrt(dt);
  auto randn3 = [&rng]() {
    const double a = rng.normal(), b = rng.normal(), c = rng.normal();
    return Eigen::Vector3d(a, b, c);
  };
  Eigen::Vector3d bg = p.gyro_bias_sigma * randn3();
  Eigen::Vector3d ba = p.accel_bias_sigma * randn3();
  const int64_t start_ns = std::llround(config.walk.start_time_s * 1e9);
  const Eigen::Vector3d g(0, 0, -kGravity);
  std::vector<SynthImuSample> out;
  const int64_t n = static_cast<int64_t>(std::floor(end_t * p.rate_hz + 1e-9)) + 1;
  out.reserve(n);
  for (int64_t k = 0; k < n; ++k) {
    SynthImuSample s;
    s.stamp_ns = start_ns + std::llround(k * 1e9 / p.rate_hz);
    s.t = (s.stamp_ns - start_ns) * 1e-9;
    const CameraState st = traj.state(s.t);
    s.gyro = st.w_cam + bg + sg * randn3();
    s.accel = st.R_world_cam.transpose() * (st.a_world - g) + ba + sa * randn3();
    s.gyro_bias = bg;
    s.accel_bias = ba;
    out.push_back(s);
    bg += rg * randn3();
    ba += ra * randn3();
  }
  return out;
}

}  // namespace twv::synth
