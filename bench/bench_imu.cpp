// Per-frame cost of the IMU stage: buffer insertion, preintegration of one frame interval,
// scale-estimator update, ground-plane estimate, and the whole ImuFusion::update.
#include <benchmark/benchmark.h>

#include <random>

#include "../test/core/imu/synthetic_motion.h"
#include "thin_wire_vo/core/imu/imu_fusion.h"

namespace twv {
namespace {

using namespace testing_imu;

std::vector<ImuSample> walkImu(double seconds) {
  ImuNoise n;
  n.gyro_sigma = 0.005;
  n.accel_sigma = 0.05;
  return simulateImu(walking(0.01), 0.0, seconds, 200.0, n);
}

void BM_BufferInsert(benchmark::State& state) {
  const auto v = walkImu(30.0);
  ImuBuffer b;
  size_t i = 0;
  double t_off = 0.0;
  for (auto _ : state) {
    ImuSample s = v[i];
    s.t += t_off;
    benchmark::DoNotOptimize(b.insert(s));
    if (++i == v.size()) i = 0, t_off += 31.0;
  }
}
BENCHMARK(BM_BufferInsert);

void BM_IntegrateFrameInterval(benchmark::State& state) {
  ImuBuffer b;
  for (const auto& s : walkImu(20.0)) b.insert(s);
  double t = 1.0;
  for (auto _ : state) {
    const ImuDelta d =
        b.integrate(t, t + 1.0 / 30.0, Eigen::Vector3d(0.01, 0, 0), Eigen::Vector3d::Zero());
    benchmark::DoNotOptimize(d.dR);
    t += 1.0 / 30.0;
    if (t > 18.0) t = 1.0;
  }
}
BENCHMARK(BM_IntegrateFrameInterval);

void BM_ScaleEstimatorAddFrame(benchmark::State& state) {
  ImuParams p;
  p.buffer_duration_s = 100.0;
  ImuBuffer b(p);
  const Motion m = walking(0.01);
  for (const auto& s : walkImu(62.0)) b.insert(s);
  std::vector<double> ts;
  for (double t = 0.1; t < 60.0; t += 1.0 / 30.0) ts.push_back(t);
  std::vector<ImuDelta> deltas(ts.size());
  for (size_t k = 1; k < ts.size(); ++k) deltas[k] = b.integrate(ts[k - 1], ts[k]);
  ScaleEstimator est(p);
  size_t k = 0;
  double t_off = 0.0;
  for (auto _ : state) {
    const Pose P = m(ts[k]);
    est.addFrame(ts[k] + t_off, P.p_w_imu / 2.7, P.R_w_imu, deltas[k]);
    if (++k == ts.size()) k = 1, t_off += 61.0;
  }
  state.counters["triplets"] = static_cast<double>(est.estimate().triplets);
}
BENCHMARK(BM_ScaleEstimatorAddFrame);

std::vector<Eigen::Vector3d> floorAndWalls(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<Eigen::Vector3d> pts;
  const Eigen::Vector3d c(0, 0, 1.6);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d p;
    if (i % 3 != 2)
      p = Eigen::Vector3d(0.5 + 9.5 * u(rng), -3 + 6 * u(rng), 0.0);
    else
      p = Eigen::Vector3d(0.5 + 9.5 * u(rng), u(rng) < 0.5 ? -3.0 : 3.0, 3.0 * u(rng));
    pts.push_back(c + (p - c) * (1.0 + 0.03 * n01(rng)));
  }
  return pts;
}

// range(0) = number of 3D edge points (6000 ~ a 752x480 frame of the edge stage).
void BM_GroundPlaneFrame(benchmark::State& state) {
  const auto pts = floorAndWalls(static_cast<int>(state.range(0)), 3);
  GroundPlaneEstimator g;
  for (auto _ : state) {
    const GroundEstimate e = g.estimateFrame(pts, Eigen::Vector3d(0, 0, 1.6));
    benchmark::DoNotOptimize(e.camera_height_vis);
  }
}
BENCHMARK(BM_GroundPlaneFrame)->Arg(2000)->Arg(6000);

// Whole ImuFusion::update per frame (30 Hz walk), range(0) = edge points for the ground (0 = none).
void BM_FusionUpdate(benchmark::State& state) {
  ImuParams p;
  p.buffer_duration_s = 100.0;
  const auto imu = walkImu(62.0);
  const Motion m = walking(0.01);
  const auto pts = floorAndWalls(static_cast<int>(state.range(0)), 5);
  ImuFusion f(p, GroundParams(), ImuFusionOptions());
  size_t next = 0;
  double t = 0.1;
  for (auto _ : state) {
    state.PauseTiming();
    if (t > 60.0) {
      f.reset();
      t = 0.1;
      next = 0;
    }
    while (next < imu.size() && imu[next].t <= t + 0.006) f.addSample(imu[next++]);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const Pose P = m(t);
    T.linear() = P.R_w_imu;
    T.translation() = P.p_w_imu / 2.7;
    state.ResumeTiming();
    Eigen::Matrix3d R;
    f.rotationPrior(t - 1.0 / 30.0, t, &R);
    benchmark::DoNotOptimize(f.update(t, T, true, pts.empty() ? nullptr : &pts).scale);
    t += 1.0 / 30.0;
  }
}
BENCHMARK(BM_FusionUpdate)->Arg(0)->Arg(6000);

}  // namespace
}  // namespace twv

BENCHMARK_MAIN();
