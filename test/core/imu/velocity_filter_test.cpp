#include "thin_wire_vo/core/imu/velocity_filter.h"

#include <gtest/gtest.h>

#include <random>

#include "synthetic_motion.h"
#include "thin_wire_vo/core/imu/imu_buffer.h"

namespace twv {
namespace {

using testing_imu::kG;

// A walk with ideal IMU samples at 200 Hz and frames at 30 Hz: the filter steps over every
// frame interval with the IMU's true displacement (optionally noisy) as the measurement.
struct Walk {
  testing_imu::Motion m = testing_imu::walking(0.02);
  ImuParams p;
  ImuBuffer buf{p};
  Eigen::Vector3d g{0, 0, -kG};
  Walk() {
    for (const ImuSample& s : testing_imu::simulateImu(m, 0.0, 12.0, 200.0, {})) buf.insert(s);
  }
  ImuDelta delta(double t0, double t1) const {
    return buf.integrate(t0, t1, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  }
  Eigen::Vector3d velocity(double t) const {
    const double h = 1e-4;
    return (m(t + h).p_w_imu - m(t - h).p_w_imu) / (2 * h);
  }
};

constexpr double kDt = 1.0 / 30.0;

TEST(VelocityFilter, ExactDisplacementsGiveTheVelocityAndPredictTheNext) {
  Walk w;
  VelocityFilter f(w.p);
  EXPECT_FALSE(f.valid());
  double max_v_err = 0.0, max_pred_err = 0.0;
  for (int k = 30; k < 300; ++k) {
    const double t0 = k * kDt, t1 = t0 + kDt;
    const Eigen::Vector3d dp = w.m(t1).p_w_imu - w.m(t0).p_w_imu;
    if (k > 60) {
      // Before stepping, the state is the velocity at t0: predict [t0, t1].
      Eigen::Vector3d pred;
      double sigma = 0.0;
      ASSERT_TRUE(f.predictDisplacement(w.m(t0).R_w_imu, w.delta(t0, t1), w.g,
                                        Eigen::Vector3d::Zero(), &pred, &sigma));
      max_pred_err = std::max(max_pred_err, (pred - dp).norm());
      EXPECT_GT(sigma, 0.0);
    }
    f.step(w.m(t0).R_w_imu, w.delta(t0, t1), w.g, Eigen::Vector3d::Zero(), &dp);
    ASSERT_TRUE(f.valid());
    if (k > 60) max_v_err = std::max(max_v_err, (f.velocity() - w.velocity(t1)).norm());
  }
  // The measurement of v_j is exact up to the preintegration's discretisation.
  EXPECT_LT(max_v_err, 0.01);     // m/s, at 1.2 m/s
  EXPECT_LT(max_pred_err, 4e-4);  // m, of a 40 mm frame displacement
  EXPECT_EQ(f.stats().rejected, 0);
}

TEST(VelocityFilter, AveragesNoisyVisualDisplacements) {
  Walk w;
  VelocityFilter f(w.p);
  std::mt19937 rng(3);
  std::normal_distribution<double> n01(0.0, 1.0);
  double se_meas = 0.0, se_filt = 0.0;
  int n = 0;
  for (int k = 30; k < 330; ++k) {
    const double t0 = k * kDt, t1 = t0 + kDt;
    const Eigen::Vector3d dp = w.m(t1).p_w_imu - w.m(t0).p_w_imu;
    // 15 % of the displacement per axis: the VO's per-frame noise on the synthetic suite.
    const Eigen::Vector3d noise = 0.15 * dp.norm() * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    const Eigen::Vector3d meas = dp + noise;
    f.step(w.m(t0).R_w_imu, w.delta(t0, t1), w.g, Eigen::Vector3d::Zero(), &meas);
    if (k < 90) continue;
    se_meas += (noise / kDt).squaredNorm();
    se_filt += (f.velocity() - w.velocity(t1)).squaredNorm();
    ++n;
  }
  const double rms_meas = std::sqrt(se_meas / n), rms_filt = std::sqrt(se_filt / n);
  EXPECT_LT(rms_filt, 0.35 * rms_meas) << rms_filt << " vs " << rms_meas;
}

TEST(VelocityFilter, GatesGlitchesRestartsOnPersistentDisagreementAndResets) {
  Walk w;
  VelocityFilter f(w.p);
  int k = 30;
  auto stepTrue = [&](double factor) {
    const double t0 = k * kDt, t1 = t0 + kDt;
    const Eigen::Vector3d dp = factor * (w.m(t1).p_w_imu - w.m(t0).p_w_imu);
    f.step(w.m(t0).R_w_imu, w.delta(t0, t1), w.g, Eigen::Vector3d::Zero(), &dp);
    ++k;
    return t1;
  };
  for (int i = 0; i < 60; ++i) stepTrue(1.0);
  // One tracking glitch (displacement x4) is rejected: the velocity stays right.
  double t = stepTrue(4.0);
  EXPECT_EQ(f.stats().rejected, 1);
  EXPECT_LT((f.velocity() - w.velocity(t)).norm(), 0.02);
  // The VO jumped to a new speed for good (e.g. after a re-initialisation at another scale):
  // after a few rejections the filter restarts from the measurement.
  const long restarts = f.stats().restarts;
  for (int i = 0; i < 6; ++i) t = stepTrue(3.0);
  EXPECT_EQ(f.stats().restarts, restarts + 1);
  EXPECT_NEAR(f.velocity().norm(), 3.0 * w.velocity(t).norm(), 0.2 * w.velocity(t).norm());
  // Dead reckoning (no measurement) holds for velocity_max_dead_reckoning_s, then resets.
  for (int i = 0; i < 10; ++i) {
    const double t0 = k * kDt;
    f.step(w.m(t0).R_w_imu, w.delta(t0, t0 + kDt), w.g, Eigen::Vector3d::Zero(), nullptr);
    ++k;
  }
  EXPECT_TRUE(f.valid());  // 0.33 s
  for (int i = 0; i < 10; ++i) {
    const double t0 = k * kDt;
    f.step(w.m(t0).R_w_imu, w.delta(t0, t0 + kDt), w.g, Eigen::Vector3d::Zero(), nullptr);
    ++k;
  }
  EXPECT_FALSE(f.valid());  // 0.67 s > 0.5 s
  // An IMU gap (invalid delta) resets, and a prediction is refused.
  stepTrue(1.0);
  EXPECT_TRUE(f.valid());
  ImuDelta gap;
  gap.status = ImuDeltaStatus::kGap;
  gap.dt_s = kDt;
  const Eigen::Vector3d dp(0.04, 0, 0);
  f.step(Eigen::Matrix3d::Identity(), gap, w.g, Eigen::Vector3d::Zero(), &dp);
  EXPECT_FALSE(f.valid());
  Eigen::Vector3d pred;
  double sigma;
  EXPECT_FALSE(f.predictDisplacement(Eigen::Matrix3d::Identity(), w.delta(5.0, 5.0 + kDt), w.g,
                                     Eigen::Vector3d::Zero(), &pred, &sigma));
}

}  // namespace
}  // namespace twv
