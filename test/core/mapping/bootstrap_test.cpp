// Map bootstrap on a known 3D scene of curves: a fresh map whose keyframe depths are all the
// flat prior is solved from a few frames of known motion; the plane sweep and the bundle must
// recover the true inverse depths, and the result must not depend on the number of threads
// the sweeps run on.
#include "thin_wire_vo/core/mapping/bootstrap.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/core/utility.hpp>
#include <vector>

#include "../tracking/synthetic_edges.h"

namespace twv {
namespace {

using test::randomScene;
using test::renderEdges;
using test::testCamera;

struct Solved {
  bool ok = false;
  BootstrapResult res;
  std::vector<float> rho;       // refined keyframe inverse depths
  std::vector<float> rho_true;  // ground truth
  std::vector<int> matches;
};

// Walks forward and sideways from the keyframe, offering each frame with its true pose, and
// solves once the bootstrap asks for it.
Solved solveWalk(unsigned seed) {
  const CameraModel cam = testCamera();
  const test::SynthScene sc = randomScene(seed, 160, cam);
  VoFrame kf;
  renderEdges(sc, cam, Eigen::Isometry3d::Identity(), 0.f, &kf, 1, 0.0, seed);
  Solved out;
  for (const EdgePoint& p : kf.edges.points) out.rho_true.push_back(p.inv_depth);
  std::vector<float> sorted = out.rho_true;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double rho_median = sorted[sorted.size() / 2];
  // The fresh map knows nothing: every point at the median.
  for (EdgePoint& p : kf.edges.points) {
    p.inv_depth = static_cast<float>(rho_median);
    p.inv_depth_sigma = static_cast<float>(rho_median);
  }
  Bootstrap b;
  b.start(kf, rho_median);
  for (int k = 1; k <= 20; ++k) {
    Eigen::Isometry3d T_kf_frame = Eigen::Isometry3d::Identity();
    T_kf_frame.translation() = k * Eigen::Vector3d(0.03, 0.01, 0.06);  // units of the scene
    T_kf_frame.linear() = Eigen::AngleAxisd(0.002 * k, Eigen::Vector3d::UnitY()).toRotationMatrix();
    VoFrame f;
    renderEdges(sc, cam, T_kf_frame.inverse(), 0.f, &f, 1, 0.0, seed + k);
    if (b.offer(f, T_kf_frame.inverse())) {
      out.ok = b.solve(cam, &out.res);
      break;
    }
  }
  for (const EdgePoint& p : b.keyframe().edges.points) {
    out.rho.push_back(p.inv_depth);
    out.matches.push_back(p.matches);
  }
  return out;
}

TEST(Bootstrap, RecoversTheDepthsOfAFlatPriorMap) {
  const Solved s = solveWalk(3);
  ASSERT_TRUE(s.ok);
  EXPECT_GE(s.res.points, 300);
  EXPECT_GT(s.res.inlier_fraction, 0.8);
  // Errors in units of the sweep step (sweep_max_rel x median / sweep_steps = median / 8):
  // the points outside the bundle keep their swept value.
  std::vector<float> sorted = s.rho_true;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const BootstrapParams bp;
  const double step = bp.sweep_max_rel * sorted[sorted.size() / 2] / bp.sweep_steps;
  std::vector<double> err, prior_err;
  for (size_t i = 0; i < s.rho.size(); ++i) {
    if (s.matches[i] < 3) continue;
    err.push_back(std::abs(s.rho[i] - s.rho_true[i]) / step);
    prior_err.push_back(std::abs(sorted[sorted.size() / 2] - s.rho_true[i]) / step);
  }
  ASSERT_GT(err.size(), s.rho.size() / 2);
  std::sort(err.begin(), err.end());
  std::sort(prior_err.begin(), prior_err.end());
  const double med = err[err.size() / 2], p90 = err[err.size() * 9 / 10];
  std::printf(
      "bootstrap: %d bundle points, %zu of %zu keyframe points matched >= 3 frames; inverse-depth "
      "error in sweep steps: median %.2f, 90 %% %.2f (flat prior: median %.2f)\n",
      s.res.points, err.size(), s.rho.size(), med, p90, prior_err[prior_err.size() / 2]);
  // Points near the focus of expansion have little parallax and stay loosely determined;
  // the rest are within about the sweep's resolution, several times better than the prior.
  EXPECT_LT(med, 0.75);
  EXPECT_LT(med, 0.3 * prior_err[prior_err.size() / 2]);
  EXPECT_LT(p90, 3.0);
}

// The plane sweeps run on all cores; each point is independent, so one thread gives
// bit-identical depths and poses.
TEST(Bootstrap, ResultDoesNotDependOnTheThreadCount) {
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const Solved one = solveWalk(5);
  cv::setNumThreads(std::max(2, threads));
  const Solved many = solveWalk(5);
  cv::setNumThreads(threads);
  ASSERT_TRUE(one.ok);
  ASSERT_TRUE(many.ok);
  ASSERT_EQ(one.rho.size(), many.rho.size());
  for (size_t i = 0; i < one.rho.size(); ++i) {
    ASSERT_EQ(one.rho[i], many.rho[i]) << i;
    ASSERT_EQ(one.matches[i], many.matches[i]) << i;
  }
  ASSERT_EQ(one.res.T_frame_kf.size(), many.res.T_frame_kf.size());
  for (size_t k = 0; k < one.res.T_frame_kf.size(); ++k)
    EXPECT_TRUE(one.res.T_frame_kf[k].matrix() == many.res.T_frame_kf[k].matrix()) << k;
}

}  // namespace
}  // namespace twv
