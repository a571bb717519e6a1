#include "thin_wire_vo/core/tracking/tracker.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "synthetic_edges.h"

namespace twv {
namespace {

using test::angleDeg;
using test::randomScene;
using test::renderEdges;
using test::rotationErrorDeg;

Eigen::Isometry3d motion(const Eigen::Vector3d& axis, double deg, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

// Mean image displacement (px) of prev's points under the true motion.
double meanFlowPx(const VoFrame& prev, const CameraModel& cam, const Eigen::Isometry3d& T) {
  double sum = 0;
  int n = 0;
  for (const EdgePoint& p : prev.edges.points) {
    const Eigen::Vector2d xn = cam.pixelToNormalized(p.pos_undist_px.cast<double>());
    const Eigen::Vector3d X = Eigen::Vector3d(xn.x(), xn.y(), 1.0) / p.inv_depth;
    Eigen::Vector2d u;
    if (!cam.project(T * X, &u)) continue;
    sum += (u - p.pos_undist_px.cast<double>()).norm();
    ++n;
  }
  return n ? sum / n : 0.0;
}

struct Case {
  VoFrame prev, cur;
  CameraModel cam = test::testCamera();
};

void makeCase(unsigned seed, const Eigen::Isometry3d& T_cur_prev, Case* c, double noise_px = 0.0) {
  const test::SynthScene sc = randomScene(seed, 160, c->cam);
  renderEdges(sc, c->cam, Eigen::Isometry3d::Identity(), 0.002f, &c->prev, 3, 0.0, seed);
  renderEdges(sc, c->cam, T_cur_prev, 0.002f, &c->cur, 3, noise_px, seed + 1);
}

void expectRecovered(const Eigen::Isometry3d& T_true, const TrackingResult& r) {
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_LT(rotationErrorDeg(r.T_cur_prev.linear(), T_true.linear()), 0.05);
  EXPECT_LT(angleDeg(r.T_cur_prev.translation(), T_true.translation()), 1.0);
  EXPECT_NEAR(r.T_cur_prev.translation().norm(), T_true.translation().norm(),
              0.05 * T_true.translation().norm());
}

TEST(Tracker, RecoversSmallMotion) {
  const Eigen::Isometry3d T = motion({0.3, 1.0, 0.2}, 1.0, {0.03, -0.01, 0.08});
  Case c;
  makeCase(11, T, &c);
  Tracker tr;
  TrackingResult r;
  tr.track(c.prev, c.cur, c.cam, Eigen::Isometry3d::Identity(), nullptr, &r);
  expectRecovered(T, r);
  EXPECT_GT(r.quality, 0.6);
  EXPECT_LT(r.rms_px, 0.3);
}

TEST(Tracker, RecoversLargeMotionCoarseToFine) {
  // Yaw + pitch of ~4.5 deg and a step forward: > 30 px mean image motion at 752x480.
  const Eigen::Isometry3d T = motion({0.2, 1.0, 0.05}, 4.5, {0.06, 0.02, 0.15});
  Case c;
  makeCase(23, T, &c);
  ASSERT_GE(meanFlowPx(c.prev, c.cam, T), 30.0);
  Tracker tr;
  TrackingResult r;
  tr.track(c.prev, c.cur, c.cam, Eigen::Isometry3d::Identity(), nullptr, &r);
  expectRecovered(T, r);
}

TEST(Tracker, LargeMotionNeedsTheCoarseLevels) {
  // Same motion with the pyramid switched off: a 4 px search cannot bridge 30 px, which
  // shows the coarse levels are what makes the previous test pass.
  const Eigen::Isometry3d T = motion({0.2, 1.0, 0.05}, 4.5, {0.06, 0.02, 0.15});
  Case c;
  makeCase(23, T, &c);
  TrackingParams p;
  p.pyramid_levels = 1;
  Tracker tr(p);
  TrackingResult r;
  tr.track(c.prev, c.cur, c.cam, Eigen::Isometry3d::Identity(), nullptr, &r);
  const bool good = r.ok && rotationErrorDeg(r.T_cur_prev.linear(), T.linear()) < 0.05;
  EXPECT_FALSE(good);
}

TEST(Tracker, RobustToPositionNoise) {
  const Eigen::Isometry3d T = motion({1.0, 0.4, -0.3}, 2.0, {-0.05, 0.02, 0.1});
  Case c;
  makeCase(5, T, &c, /*noise_px=*/0.3);
  Tracker tr;
  TrackingResult r;
  tr.track(c.prev, c.cur, c.cam, Eigen::Isometry3d::Identity(), nullptr, &r);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_LT(rotationErrorDeg(r.T_cur_prev.linear(), T.linear()), 0.1);
  EXPECT_LT(angleDeg(r.T_cur_prev.translation(), T.translation()), 3.0);
}

TEST(Tracker, RotationWithUncertainPriorDepth) {
  // Initialisation case: every point has the same wide prior depth; pure rotation must
  // still be found exactly (rotation does not depend on depth).
  const Eigen::Isometry3d T = motion({0.1, 1.0, 0.3}, 2.5, {0, 0, 0});
  Case c;
  makeCase(7, T, &c);
  for (EdgePoint& p : c.prev.edges.points) {
    p.inv_depth = 0.25f;
    p.inv_depth_sigma = 0.25f;
  }
  Tracker tr;
  TrackingResult r;
  tr.track(c.prev, c.cur, c.cam, Eigen::Isometry3d::Identity(), nullptr, &r);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_LT(rotationErrorDeg(r.T_cur_prev.linear(), T.linear()), 0.05);
  EXPECT_LT(r.T_cur_prev.translation().norm() * 0.25, 0.01);
}

TEST(Tracker, RotationPriorRescuesVeryLargeRotation) {
  // 12 deg (~95 px) is beyond the coarse search; the gyro-style rotation prior brings the
  // initial guess into range.
  const Eigen::Isometry3d T = motion({0.0, 1.0, 0.1}, 12.0, {0.02, 0.0, 0.05});
  Case c;
  makeCase(31, T, &c);
  Tracker tr;
  RotationPrior prior;
  prior.R_prev_cur =
      T.linear().transpose() *
      Eigen::AngleAxisd(0.3 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  prior.weight = 1.0 / std::pow(0.5 * M_PI / 180.0, 2);  // 0.5 deg sigma
  Eigen::Isometry3d guess = Eigen::Isometry3d::Identity();
  guess.linear() = prior.R_prev_cur.transpose();
  TrackingResult r;
  tr.track(c.prev, c.cur, c.cam, guess, &prior, &r);
  expectRecovered(T, r);
}

// A tight translation prior that is wrong pulls the estimate; the visual-only motion the
// tracker reports (the prior removed by one Gauss-Newton step) is the edges' answer.
TEST(Tracker, TranslationPriorAndVisualOnlyMotion) {
  const Eigen::Isometry3d T = motion({0.3, 1.0, 0.2}, 1.0, {0.03, -0.01, 0.08});
  Case c;
  makeCase(11, T, &c);
  Tracker tr;
  TrackingResult free_r;
  tr.track(c.prev, c.cur, c.cam, Eigen::Isometry3d::Identity(), nullptr, &free_r);
  ASSERT_TRUE(free_r.ok);
  // Without a prior the visual-only motion is the solution itself.
  EXPECT_TRUE(free_r.T_cur_prev_visual.isApprox(free_r.T_cur_prev));

  TranslationPrior tp;
  const Eigen::Vector3d t_wrong = T.translation() + Eigen::Vector3d(0.02, 0.0, -0.03);
  tp.t_cur_prev = t_wrong;
  tp.weight = 1.0 / (2e-4 * 2e-4);  // 0.2 mm sigma: dominates the noise-free edges
  Eigen::Isometry3d guess = Eigen::Isometry3d::Identity();
  guess.translation() = t_wrong;
  TrackingResult r;
  tr.track(c.prev, c.cur, c.cam, guess, nullptr, &r, 1.0, &tp);
  ASSERT_TRUE(r.ok) << r.failure;
  const double err_post = (r.T_cur_prev.translation() - T.translation()).norm();
  const double err_vis = (r.T_cur_prev_visual.translation() - T.translation()).norm();
  EXPECT_GT(err_post, 0.01);  // pulled over 10 of the 36 mm towards the prior
  EXPECT_LT(err_vis, 0.3 * err_post) << err_post << " " << err_vis;
  EXPECT_LT(rotationErrorDeg(r.T_cur_prev_visual.linear(), T.linear()), 0.1);
}

// Noisy inverse depths (errors-in-variables) shrink a least-squares translation by about
// sigma^2 / rho^2; every frame's shrink shrinks the map and the VO's scale drifts. With the
// gyro rotation prior the corrected score (depth_noise_correction) removes most of it.
TEST(Tracker, DepthNoiseCorrectionUnbiasesTranslation) {
  const double rel_sigma = 0.3;  // inverse-depth noise of the map, relative
  double ratio_sum[2] = {0.0, 0.0};
  int n = 0;
  for (unsigned seed = 41; seed < 49; ++seed) {
    const Eigen::Isometry3d T = motion({0.2, 1.0, 0.1}, 0.6, {0.012, -0.006, 0.06});
    Case c;
    makeCase(seed, T, &c);
    std::mt19937 rng(seed);
    std::normal_distribution<float> n01(0.f, 1.f);
    for (EdgePoint& p : c.prev.edges.points) {
      const float rho = p.inv_depth;
      p.inv_depth = std::max(0.2f * rho, rho * (1.f + static_cast<float>(rel_sigma) * n01(rng)));
      p.inv_depth_sigma = static_cast<float>(rel_sigma) * rho;
    }
    RotationPrior prior;
    prior.R_prev_cur = T.linear().transpose();
    prior.weight = 1.0 / std::pow(0.05 * M_PI / 180.0, 2);
    Eigen::Isometry3d guess = Eigen::Isometry3d::Identity();
    guess.linear() = T.linear();
    Eigen::Vector3d t_no_prior[2];
    for (int k = 0; k < 2; ++k) {
      TrackingParams tp;
      tp.depth_noise_correction = k == 0 ? 0.0 : 1.0;
      Tracker tr(tp);
      TrackingResult r;
      tr.track(c.prev, c.cur, c.cam, guess, &prior, &r);
      ASSERT_TRUE(r.ok) << r.failure;
      EXPECT_LT(angleDeg(r.T_cur_prev.translation(), T.translation()), 5.0);
      ratio_sum[k] += r.T_cur_prev.translation().norm() / T.translation().norm();
      tr.track(c.prev, c.cur, c.cam, guess, nullptr, &r);
      t_no_prior[k] = r.T_cur_prev.translation();
    }
    // Without a rotation prior the correction is not applied (see TrackingParams).
    EXPECT_TRUE(t_no_prior[0] == t_no_prior[1]) << "seed " << seed;
    ++n;
  }
  const double plain = ratio_sum[0] / n, corrected = ratio_sum[1] / n;
  std::printf("|t| / true |t| at %.0f %% inverse-depth noise: %.3f plain, %.3f corrected\n",
              100 * rel_sigma, plain, corrected);
  EXPECT_LT(plain, 0.97);  // the bias this is about
  EXPECT_LT(std::abs(corrected - 1.0), 0.5 * std::abs(plain - 1.0));
}

TEST(Tracker, DetectsLossOnUnrelatedFrame) {
  Case c;
  makeCase(3, Eigen::Isometry3d::Identity(), &c);
  const test::SynthScene other = randomScene(999, 160, c.cam);
  renderEdges(other, c.cam, Eigen::Isometry3d::Identity(), 0.002f, &c.cur, 3, 0.0, 5);
  Tracker tr;
  TrackingResult r;
  EXPECT_FALSE(tr.track(c.prev, c.cur, c.cam, Eigen::Isometry3d::Identity(), nullptr, &r));
  EXPECT_FALSE(r.failure.empty());
  EXPECT_LT(r.quality, 0.3);
}

TEST(Tracker, EmptyFramesFailCleanly) {
  Case c;
  makeCase(3, Eigen::Isometry3d::Identity(), &c);
  VoFrame empty;
  empty.edges.width = c.cam.width;
  empty.edges.height = c.cam.height;
  empty.normalsFromGradient();
  empty.buildIndex(3);
  Tracker tr;
  TrackingResult r;
  EXPECT_FALSE(tr.track(c.prev, empty, c.cam, Eigen::Isometry3d::Identity(), nullptr, &r));
  EXPECT_FALSE(r.failure.empty());
  empty.has_depth = true;
  EXPECT_FALSE(tr.track(empty, c.cur, c.cam, Eigen::Isometry3d::Identity(), nullptr, &r));
  EXPECT_FALSE(r.failure.empty());
}

TEST(Motion, LogExpRoundTrip) {
  Vector6d xi;
  xi << 0.3, -0.2, 0.5, 0.4, -0.1, 0.25;
  const Vector6d back = logSE3(expSE3(xi));
  EXPECT_LT((back - xi).norm(), 1e-9);
  const Eigen::Isometry3d T = expSE3(xi);
  const Eigen::Isometry3d T3 = scaleMotion(T, 1.0, 3.0);
  EXPECT_LT((T3.matrix() - (T * T * T).matrix()).norm(), 1e-9);
}

}  // namespace
}  // namespace twv
