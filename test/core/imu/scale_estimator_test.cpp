// Metric scale from the accelerometer on a simulated walk with a noisy IMU and a noisy VO.
#include <gtest/gtest.h>

#include <cstdio>

#include "scale_sim.h"

namespace twv {
namespace {

using namespace testing_imu;

double relErr(double s, double truth) { return std::abs(s / truth - 1.0); }

const ScaleSimPoint& at(const std::vector<ScaleSimPoint>& r, double t) {
  for (const auto& x : r)
    if (x.t >= t) return x;
  return r.back();
}

// Walking with gait accelerations of a few 0.1 m/s^2 (5 mm bob at 2 Hz: 0.8 m/s^2 peak),
// phone-grade IMU noise and biases, 1 mm / 0.1 deg VO noise, 0.3 deg gravity misalignment,
// lever arm and camera-IMU rotation: within 3 % from 5 s on.
TEST(ScaleEstimator, RecoversKnownScaleWhileWalking) {
  ImuParams p;
  ScaleSimConfig c = defaultScaleSim();
  for (unsigned seed = 1; seed <= 4; ++seed) {
    c.seed = seed;
    const auto r = runScaleSim(c, p);
    double worst = 0.0;
    int beyond_3sigma = 0, checked = 0;
    for (const auto& x : r) {
      if (x.t < 5.0) continue;
      ASSERT_TRUE(x.est.valid) << "seed " << seed << " t " << x.t;
      worst = std::max(worst, relErr(x.est.scale, c.true_scale));
      ++checked;
      beyond_3sigma += std::abs(x.est.scale - c.true_scale) > 3.0 * x.est.sigma;
    }
    const ScaleEstimate& e = r.back().est;
    std::printf(
        "seed %u: worst scale error after 5 s %.2f %%, final %.2f %% (sigma %.2f %%, conf %.2f)\n",
        seed, 100 * worst, 100 * relErr(e.scale, c.true_scale), 100 * e.rel_sigma, e.confidence);
    EXPECT_LT(worst, 0.03) << "seed " << seed;
    EXPECT_LT(relErr(e.scale, c.true_scale), 0.01);
    EXPECT_EQ(beyond_3sigma, 0) << "reported sigma too optimistic, of " << checked;
    EXPECT_TRUE(e.converged);
    EXPECT_GT(e.confidence, 0.6);
    EXPECT_LT(e.rel_sigma, 0.03);
    EXPECT_GT(e.excitation_mps2, 0.3);
    EXPECT_LT((e.accel_bias - c.noise.accel_bias).norm(), 0.05) << e.accel_bias.transpose();
    EXPECT_EQ(e.skipped, 0);
  }
}

// The two-window estimator (off by default, see imu_params.h) and the long window alone.
ImuParams twoWindowParams() {
  ImuParams p;
  p.scale_short_forget_s = 3.0;
  return p;
}
ImuParams longOnly(ImuParams p) {
  p.scale_short_forget_s = 0.0;
  return p;
}

// Two windows on a constant scale: the short window almost never takes over, and the estimate
// and its sigma are those of the long window alone.
TEST(ScaleEstimator, ShortWindowIdleOnConstantScale) {
  const ImuParams p = twoWindowParams();
  const ImuParams long_only = longOnly(p);
  ScaleSimConfig c = defaultScaleSim();
  for (unsigned seed = 1; seed <= 4; ++seed) {
    c.seed = seed;
    const auto r = runScaleSim(c, p);
    const auto rl = runScaleSim(c, long_only);
    int used = 0, n = 0;
    for (size_t k = 0; k < r.size(); ++k) {
      if (r[k].t < 5.0) continue;
      ++n;
      used += r[k].est.short_weight > 0.0;
      EXPECT_EQ(rl[k].est.short_weight, 0.0);
    }
    const ScaleEstimate& e = r.back().est;
    const ScaleEstimate& el = rl.back().est;
    std::printf("seed %u: short window used in %d of %d frames; final sigma %.2f %% vs %.2f %%\n",
                seed, used, n, 100 * e.rel_sigma, 100 * el.rel_sigma);
    EXPECT_LT(used, n / 10) << "seed " << seed;
    EXPECT_LT(e.rel_sigma, 1.1 * el.rel_sigma);
    EXPECT_LT(relErr(e.scale, c.true_scale), 0.01);
  }
}

// The VO's scale jumps by +25 % at 12 s (e.g. a map re-anchoring): the long window alone needs
// about its forgetting time x ln(25 % / 3 %) ~ 17 s to be within 3 %; with the short one the
// estimate is within 5 % 6 s after the jump (once the windows agree within ~2 sigma of their
// difference the long one takes over again, still lagging by up to ~3-4 %).
TEST(ScaleEstimator, FollowsScaleStep) {
  const ImuParams p = twoWindowParams();
  const ImuParams long_only = longOnly(p);
  ScaleSimConfig c = defaultScaleSim();
  c.scale_of_t = [](double t) { return t < 12.0 ? 2.7 : 2.7 * 1.25; };
  for (unsigned seed = 1; seed <= 4; ++seed) {
    c.seed = seed;
    const auto r = runScaleSim(c, p);
    const auto rl = runScaleSim(c, long_only);
    double worst = 0.0, worst9 = 0.0, worst_long = 0.0;
    int beyond_3sigma = 0, beyond_3sigma_long = 0;
    for (size_t k = 0; k < r.size(); ++k) {
      const double t = r[k].t, truth = c.scale_of_t(t);
      if (t >= 5.0 && t < 12.0) {
        EXPECT_LT(relErr(r[k].est.scale, truth), 0.03) << t;
      }
      if (t >= 12.0) {
        beyond_3sigma += std::abs(r[k].est.scale - truth) > 3.0 * r[k].est.sigma;
        beyond_3sigma_long += std::abs(rl[k].est.scale - truth) > 3.0 * rl[k].est.sigma;
      }
      if (t < 18.0) continue;
      worst = std::max(worst, relErr(r[k].est.scale, truth));
      if (t >= 21.0) worst9 = std::max(worst9, relErr(r[k].est.scale, truth));
      worst_long = std::max(worst_long, relErr(rl[k].est.scale, truth));
    }
    std::printf(
        "seed %u: worst error 6 s after the step %.2f %% (long window only %.2f %%), "
        "9 s after %.2f %%, frames beyond 3 sigma %d (long only %d)\n",
        seed, 100 * worst, 100 * worst_long, 100 * worst9, beyond_3sigma, beyond_3sigma_long);
    EXPECT_LT(worst, 0.05) << "seed " << seed;
    EXPECT_LT(worst, 0.6 * worst_long) << "seed " << seed;
    EXPECT_GT(worst_long, 0.05) << "seed " << seed;
    // The sigma of a window does not include its lag: right after the step neither window's
    // sigma covers the error, but the short one's lag is over sooner.
    EXPECT_LT(beyond_3sigma, beyond_3sigma_long / 2) << "seed " << seed;
    EXPECT_TRUE(r.back().est.valid);
  }
}

// The VO's scale grows 3 %/s (x1.8 over 20 s), as a monocular VO's does: the long window lags
// by about rate x forgetting time, the short one by rate x its shorter time.
TEST(ScaleEstimator, FollowsScaleRamp) {
  const ImuParams p = twoWindowParams();
  const ImuParams long_only = longOnly(p);
  ScaleSimConfig c = defaultScaleSim();
  c.scale_of_t = [](double t) { return 2.7 * std::exp(0.03 * t); };
  for (unsigned seed = 1; seed <= 4; ++seed) {
    c.seed = seed;
    const auto r = runScaleSim(c, p);
    const auto rl = runScaleSim(c, long_only);
    double worst = 0.0, worst_long = 0.0;
    for (size_t k = 0; k < r.size(); ++k) {
      if (r[k].t < 8.0) continue;
      const double truth = c.scale_of_t(r[k].t);
      worst = std::max(worst, relErr(r[k].est.scale, truth));
      worst_long = std::max(worst_long, relErr(rl[k].est.scale, truth));
    }
    std::printf("seed %u: ramp, worst error after 8 s %.2f %% (long window only %.2f %%)\n", seed,
                100 * worst, 100 * worst_long);
    EXPECT_LT(worst, 0.6 * worst_long) << "seed " << seed;
    EXPECT_LT(worst, 0.12) << "seed " << seed;
  }
}

// The same ramp (and a slower, a falling and a faster one) with the drift model of the long
// window (scale_drift_sigma_per_s, off by default), which fits a linear drift of 1/s: its lag
// is a fraction of the constant-scale window's. What remains is the curvature of the
// exponential ramp, which a linear drift of 1/s over the window does not follow (worst at
// +5 %/s).
TEST(ScaleEstimator, DriftModelFollowsScaleRamp) {
  ImuParams p;
  p.scale_drift_sigma_per_s = 0.05;
  p.scale_short_forget_s = 0.0;  // the long window alone
  ImuParams constant = p;
  constant.scale_drift_sigma_per_s = 0.0;
  for (double rate : {-0.03, 0.015, 0.03, 0.05}) {
    ScaleSimConfig c = defaultScaleSim();
    c.scale_of_t = [rate](double t) { return 2.7 * std::exp(rate * t); };
    for (unsigned seed = 1; seed <= 4; ++seed) {
      c.seed = seed;
      const auto r = runScaleSim(c, p);
      const auto rc = runScaleSim(c, constant);
      double worst = 0.0, worst_const = 0.0, drift_err = 0.0;
      for (size_t k = 0; k < r.size(); ++k) {
        if (r[k].t < 8.0) continue;
        const double truth = c.scale_of_t(r[k].t);
        worst = std::max(worst, relErr(r[k].est.scale, truth));
        worst_const = std::max(worst_const, relErr(rc[k].est.scale, truth));
        drift_err = std::max(drift_err, std::abs(r[k].est.drift_per_s - rate));
        EXPECT_LT(std::abs(rc[k].est.drift_per_s), 1e-6);
      }
      std::printf(
          "rate %+.3f/s seed %u: worst error after 8 s %.2f %% (constant-scale window %.2f %%), "
          "worst drift-rate error %.4f/s\n",
          rate, seed, 100 * worst, 100 * worst_const, drift_err);
      EXPECT_LT(worst, 0.35 * worst_const) << "rate " << rate << " seed " << seed;
      EXPECT_LT(worst, std::abs(rate) <= 0.03 ? 0.06 : 0.12) << "rate " << rate << " seed " << seed;
      EXPECT_LT(drift_err, std::abs(rate) <= 0.03 ? 0.015 : 0.05)
          << "rate " << rate << " seed " << seed;
    }
  }
}

TEST(ScaleEstimator, StrongerGaitConvergesFaster) {
  ImuParams p;
  ScaleSimConfig c = defaultScaleSim();
  c.motion = walking(0.02);  // 2 cm bob: 3 m/s^2 peak, typical of a head-worn camera
  const auto r = runScaleSim(c, p);
  EXPECT_TRUE(at(r, 3.0).est.converged);
  for (const auto& x : r) {
    if (x.t >= 3.0) {
      EXPECT_LT(relErr(x.est.scale, c.true_scale), 0.02) << x.t;
    }
  }
}

TEST(ScaleEstimator, NoExcitationGivesNoConfidentScale) {
  ImuParams p;
  ScaleSimConfig c = defaultScaleSim();
  // Gliding at constant velocity and attitude: accelerations are pure noise.
  c.motion = [](double t) {
    Pose P;
    P.R_w_imu = ypr(0.1, 0.2, 0.0);
    P.p_w_imu = Eigen::Vector3d(1.2 * t, 0.1 * t, 1.5);
    return P;
  };
  c.duration_s = 15.0;
  const auto r = runScaleSim(c, p);
  for (const auto& x : r) {
    EXPECT_FALSE(x.est.converged) << x.t;
    EXPECT_LT(x.est.confidence, 0.2) << x.t;
  }
  EXPECT_LT(r.back().est.excitation_mps2, 0.1);
}

// Stopping after 10 s of walking: no new information on the scale, and the estimate holds.
TEST(ScaleEstimator, HoldsSteadyWhileStanding) {
  ImuParams p;
  ScaleSimConfig c = defaultScaleSim();
  const Motion walk = walking(0.005);
  c.motion = [walk](double t) {
    // Time warp: tau' goes smoothly from 1 to 0 after 10 s (stop within ~1 s).
    const double tau = t < 10.0 ? t : 10.0 + 0.3 * (1.0 - std::exp(-(t - 10.0) / 0.3));
    return walk(tau);
  };
  c.duration_s = 30.0;
  const auto r = runScaleSim(c, p);
  const ScaleEstimate& walking_end = at(r, 10.0).est;
  ASSERT_TRUE(walking_end.converged);
  for (const auto& x : r) {
    if (x.t < 12.0) continue;
    EXPECT_TRUE(x.est.valid) << x.t;
    EXPECT_LT(std::abs(x.est.scale / walking_end.scale - 1.0), 0.01) << x.t;
    EXPECT_LT(relErr(x.est.scale, c.true_scale), 0.03) << x.t;
  }
  EXPECT_LT(r.back().est.rel_sigma, 1.5 * walking_end.rel_sigma);
}

// Clipped accelerometer plateaus (4 g range, 30 ms bursts every 2 s) are flagged by the buffer
// and the triplets over them are skipped; without the flags the estimate is off.
TEST(ScaleEstimator, SaturatedSamplesAreExcluded) {
  ScaleSimConfig c = defaultScaleSim();
  c.corrupt = [](int n, ImuSample* s) {
    if (n % 400 >= 200 && n % 400 < 206) s->accel.x() = 39.2;
  };
  ImuParams p;
  ImuBuffer buf(p);
  const auto r = runScaleSim(c, p, &buf);
  EXPECT_GT(buf.stats().accel_saturated, 0);
  EXPECT_GT(r.back().est.skipped, 100);
  double worst = 0.0;
  for (const auto& x : r)
    if (x.t >= 5.0) worst = std::max(worst, relErr(x.est.scale, c.true_scale));
  EXPECT_LT(worst, 0.03);

  ImuParams blind = p;  // no saturation detection at all
  blind.accel_saturation_mps2 = 1e9;
  blind.clip_run_samples = 1000000;
  const auto rb = runScaleSim(c, blind);
  EXPECT_EQ(rb.back().est.skipped, 0);
  double worst_blind = 0.0;
  for (const auto& x : rb)
    if (x.t >= 5.0)
      worst_blind = std::max(worst_blind, x.est.valid ? relErr(x.est.scale, c.true_scale) : 1.0);
  std::printf("clipping: worst error %.2f %% excluded, %.2f %% if used\n", 100 * worst,
              100 * worst_blind);
  EXPECT_GT(worst_blind, worst);
}

// 0.5 s without IMU samples: the frames across it carry invalid deltas, triplets spanning
// them are skipped, and the estimate carries on.
TEST(ScaleEstimator, ImuGapIsSkipped) {
  ScaleSimConfig c = defaultScaleSim();
  c.corrupt = [](int, ImuSample* s) {
    if (s->t > 10.0 && s->t < 10.5) s->t = std::numeric_limits<double>::quiet_NaN();  // dropped
  };
  ImuParams p;
  ImuBuffer buf(p);
  const auto r = runScaleSim(c, p, &buf);
  EXPECT_EQ(buf.stats().dropped_nonfinite, 99);
  EXPECT_GT(r.back().est.skipped, 10);
  for (const auto& x : r) {
    if (x.t >= 5.0) {
      EXPECT_LT(relErr(x.est.scale, c.true_scale), 0.03) << x.t;
    }
  }
}

// IMU clock 40 ms ahead of the camera clock, known through time_offset_s.
TEST(ScaleEstimator, ConstantTimeOffset) {
  ScaleSimConfig c = defaultScaleSim();
  c.corrupt = [](int, ImuSample* s) { s->t += 0.04; };
  ImuParams p;
  p.time_offset_s = 0.04;
  const auto r = runScaleSim(c, p);
  for (const auto& x : r) {
    if (x.t >= 5.0) {
      EXPECT_LT(relErr(x.est.scale, c.true_scale), 0.03) << x.t;
    }
  }
  EXPECT_EQ(r.back().est.skipped, 0);
  EXPECT_TRUE(r.back().est.converged);
}

TEST(ScaleEstimator, RescaleVisualIsExact) {
  ImuParams p;
  ScaleEstimator est(p);
  ScaleSimConfig c = defaultScaleSim();
  c.duration_s = 8.0;
  runScaleSim(c, p, nullptr, &est);
  const ScaleEstimate before = est.estimate();
  ASSERT_TRUE(before.valid);
  est.rescaleVisual(2.5);  // visual units are now 2.5x larger numbers
  EXPECT_NEAR(est.estimate().scale, before.scale / 2.5, 1e-9 * before.scale);
  EXPECT_NEAR(est.estimate().rel_sigma, before.rel_sigma, 1e-9);
  EXPECT_LT((est.estimate().accel_bias - before.accel_bias).norm(), 1e-9);
  est.reset();
  EXPECT_FALSE(est.estimate().valid);
}

TEST(ScaleEstimator, BadFramesAreIgnored) {
  ImuParams p;
  ScaleEstimator est(p);
  ImuDelta none;
  est.addFrame(1.0, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), none);
  est.addFrame(1.0, Eigen::Vector3d::Ones(), Eigen::Matrix3d::Identity(), none);  // same stamp
  est.addFrame(0.5, Eigen::Vector3d::Ones(), Eigen::Matrix3d::Identity(), none);  // older
  est.addFrame(std::numeric_limits<double>::quiet_NaN(), Eigen::Vector3d::Ones(),
               Eigen::Matrix3d::Identity(), none);
  est.addFrame(1.1, Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()),
               Eigen::Matrix3d::Identity(), none);
  for (int k = 0; k < 100; ++k)
    est.addFrame(2.0 + k * 0.033, Eigen::Vector3d(k, 0, 0), Eigen::Matrix3d::Identity(), none);
  EXPECT_FALSE(est.estimate().valid);
  EXPECT_EQ(est.estimate().triplets, 0);
}

}  // namespace
}  // namespace twv
