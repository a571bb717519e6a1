#include "thin_wire_vo/core/mapping/depth_mapper.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "../tracking/synthetic_edges.h"

namespace twv {
namespace {

using test::randomScene;
using test::renderEdges;

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Camera walking forward (z) at ~1.2 m/s, 30 Hz, with gait bobbing, sway and small yaw:
// pose of camera k in the world (= camera 0) frame.
Eigen::Isometry3d walkPose(int k) {
  const double t = k / 30.0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.03 * std::sin(2 * M_PI * 1.0 * t),
                                    0.02 * std::sin(2 * M_PI * 2.0 * t), 1.2 * t);
  T.linear() = Eigen::AngleAxisd(0.03 * std::sin(2 * M_PI * 0.5 * t), Eigen::Vector3d::UnitY())
                   .toRotationMatrix();
  return T;
}

struct Sequence {
  CameraModel cam = test::testCamera();
  test::SynthScene scene;
  std::vector<VoFrame> frames;
};

// Renders frames 0..n-1; the true inverse depth is kept in a copy for checking.
void renderSequence(int n, unsigned seed, Sequence* s, std::vector<std::vector<float>>* truth) {
  s->scene = randomScene(seed, 220, s->cam, 3.0, 14.0, 1.2);
  s->frames.resize(n);
  truth->resize(n);
  for (int k = 0; k < n; ++k) {
    renderEdges(s->scene, s->cam, walkPose(k).inverse(), 0.f, &s->frames[k], 1, 0.0, seed + k);
    for (const EdgePoint& p : s->frames[k].edges.points) (*truth)[k].push_back(p.inv_depth);
    for (EdgePoint& p : s->frames[k].edges.points) p.inv_depth = p.inv_depth_sigma = NAN;
    s->frames[k].has_depth = false;
  }
}

TEST(DepthMapper, ConvergesOnWalkingSequence) {
  Sequence s;
  std::vector<std::vector<float>> truth;
  const int n = 40;
  renderSequence(n, 4, &s, &truth);
  MappingParams mp;
  DepthMapper mapper(mp);
  mapper.initialize(mp.init_inv_depth, &s.frames[0]);
  // The true scale is metric; the map's scale is fixed by the prior. Compare after the
  // frame-0 prior has been overcome: the filter is fed the true motion here, so the
  // estimated inverse depths must become metric.
  MappingStats st;
  for (int k = 1; k < n; ++k) {
    const Eigen::Isometry3d T_cur_prev = walkPose(k).inverse() * walkPose(k - 1);
    mapper.update(s.frames[k - 1], T_cur_prev, s.cam, &s.frames[k], &st);
    if (getenv("TWV_DEBUG"))
      printf("k=%d pts %d matched %d updated %d incons %d warp %d fresh %d reg %d med %.3f\n", k,
             st.points, st.matched, st.updated, st.inconsistent, st.warp_prior, st.fresh,
             st.regularized, st.median_inv_depth);
  }
  const VoFrame& last = s.frames[n - 1];
  std::vector<double> rel_err, sig, err_over_sigma;
  int converged = 0, kept = 0;
  for (size_t i = 0; i < last.edges.points.size(); ++i) {
    const EdgePoint& p = last.edges.points[i];
    ++kept;
    if (p.matches < 5) continue;
    ++converged;
    rel_err.push_back(std::abs(p.inv_depth - truth[n - 1][i]) / truth[n - 1][i]);
    sig.push_back(p.inv_depth_sigma / truth[n - 1][i]);
    err_over_sigma.push_back(std::abs(p.inv_depth - truth[n - 1][i]) / p.inv_depth_sigma);
  }
  std::sort(rel_err.begin(), rel_err.end());
  const double med = median(rel_err);
  const double p90 = rel_err.empty() ? NAN : rel_err[rel_err.size() * 9 / 10];
  RecordProperty("median_rel_err", std::to_string(med));
  printf(
      "points %d, matched >=5 frames %d; rel. inverse-depth error median %.4f p90 %.4f; "
      "median rel sigma %.4f median err/sigma %.3f\n",
      kept, converged, med, p90, median(sig), median(err_over_sigma));
  EXPECT_GT(converged, kept / 2);
  EXPECT_LT(med, 0.03);
  EXPECT_LT(p90, 0.15);
  // Sigma started at 1.0 relative to the prior; it must shrink by 5x and stay consistent
  // (errors not larger than the filter believes).
  EXPECT_LT(median(sig), 0.2);
  EXPECT_LT(median(err_over_sigma), 1.0);
  EXPECT_GT(st.updated, st.points / 2);
}

// Median of log(estimated / true inverse depth) over the points matched >= 5 frames.
double mapLogScale(const VoFrame& f, const std::vector<float>& truth) {
  std::vector<double> r;
  for (size_t i = 0; i < f.edges.points.size(); ++i) {
    const EdgePoint& p = f.edges.points[i];
    if (p.matches >= 5 && p.inv_depth > 0 && truth[i] > 0)
      r.push_back(std::log(p.inv_depth / truth[i]));
  }
  return median(r);
}

// Tracked translations 15 % too short, every frame (as the errors-in-variables shrink of a
// least-squares tracker): without scale_consistency the observations, triangulated from the
// short baselines, pull the map's inverse depths up frame by frame (the VO's scale drifts);
// with it they are rescaled to the converged map's scale, which then holds.
TEST(DepthMapper, ScaleConsistencyHoldsTheMapScaleUnderShortTranslations) {
  double drift[2];
  for (int on = 0; on < 2; ++on) {
    Sequence s;
    std::vector<std::vector<float>> truth;
    const int n = 70, k_bias = 25;
    renderSequence(n, 4, &s, &truth);
    MappingParams mp;
    mp.scale_consistency = on == 1;
    DepthMapper mapper(mp);
    mapper.initialize(mp.init_inv_depth, &s.frames[0]);
    MappingStats st;
    double at_bias = NAN;
    double obs_scale_sum = 0.0;
    int obs_scale_n = 0;
    for (int k = 1; k < n; ++k) {
      Eigen::Isometry3d T_cur_prev = walkPose(k).inverse() * walkPose(k - 1);
      if (k > k_bias) T_cur_prev.translation() *= 0.85;
      mapper.update(s.frames[k - 1], T_cur_prev, s.cam, &s.frames[k], &st);
      if (k == k_bias) at_bias = mapLogScale(s.frames[k], truth[k]);
      if (on == 1 && k > k_bias && st.scale_voters > 0) {
        obs_scale_sum += st.obs_scale;
        ++obs_scale_n;
      }
    }
    drift[on] = mapLogScale(s.frames[n - 1], truth[n - 1]) - at_bias;
    if (on == 1) {
      // The estimated factor is the one that restores the translation (1 / 0.85).
      ASSERT_GT(obs_scale_n, (n - k_bias) / 2);
      EXPECT_NEAR(obs_scale_sum / obs_scale_n, 1.0 / 0.85, 0.05);
    }
  }
  printf("map log-scale change over 44 frames of 15 %% short translations: off %+.3f, on %+.3f\n",
         drift[0], drift[1]);
  EXPECT_GT(drift[0], 0.05);  // the map shrinks (inverse depths grow)
  EXPECT_LT(std::abs(drift[1]), 0.3 * drift[0]);
}

TEST(DepthMapper, NoParallaxKeepsPriorAndCountsMatches) {
  // Pure rotation: matches are found (the rotation is compensated) but give no depth
  // information, so the prior survives unchanged apart from the process noise.
  Sequence s;
  std::vector<std::vector<float>> truth;
  s.scene = randomScene(9, 150, s.cam);
  s.frames.resize(2);
  Eigen::Isometry3d T1 = Eigen::Isometry3d::Identity();
  T1.linear() = Eigen::AngleAxisd(0.02, Eigen::Vector3d(0.2, 1, 0).normalized()).toRotationMatrix();
  renderEdges(s.scene, s.cam, Eigen::Isometry3d::Identity(), 0.f, &s.frames[0], 1);
  renderEdges(s.scene, s.cam, T1, 0.f, &s.frames[1], 1);
  MappingParams mp;
  mp.regularize = false;  // checks the propagation alone
  DepthMapper mapper(mp);
  mapper.initialize(0.3, &s.frames[0]);
  MappingStats st;
  mapper.update(s.frames[0], T1, s.cam, &s.frames[1], &st);
  EXPECT_GT(st.matched, st.points * 8 / 10);
  EXPECT_EQ(st.updated, 0);
  int with_match = 0, bad = 0;
  const std::vector<EdgePoint>& old_pts = s.frames[0].edges.points;
  for (const EdgePoint& p : s.frames[1].edges.points) {
    if (p.matches != 1) continue;
    ++with_match;
    // Rotation changes a point's z: rho_cur = rho_old / (R * ray_old).z.
    const Eigen::Vector2d xn =
        s.cam.pixelToNormalized(old_pts[p.match_id].pos_undist_px.cast<double>());
    const double expect = 0.3 / (T1.linear() * Eigen::Vector3d(xn.x(), xn.y(), 1.0)).z();
    if (std::abs(p.inv_depth - expect) > 1e-3) ++bad;
  }
  EXPECT_EQ(bad, 0);
  EXPECT_EQ(with_match, st.matched);
}

// A thin line's centre points (edges/ridge_lines.h) and DoG edge points are different
// features: the epipolar search matches each only with its own kind.
TEST(DepthMapper, CentrePointsMatchOnlyTheirKind) {
  Sequence s;
  s.scene = randomScene(9, 150, s.cam);
  s.frames.resize(2);
  Eigen::Isometry3d T1 = Eigen::Isometry3d::Identity();
  T1.translation() = Eigen::Vector3d(0.02, 0.0, 0.05);
  MappingParams mp;
  mp.regularize = false;
  for (const int kinds : {0, 1, 2}) {  // 0 edges, 1 centres in the new frame only, 2 both
    renderEdges(s.scene, s.cam, Eigen::Isometry3d::Identity(), 0.f, &s.frames[0], 1);
    renderEdges(s.scene, s.cam, T1, 0.f, &s.frames[1], 1);
    for (EdgePoint& p : s.frames[1].edges.points) p.centre_line = kinds >= 1;
    for (EdgePoint& p : s.frames[0].edges.points) p.centre_line = kinds == 2;
    DepthMapper mapper(mp);
    mapper.initialize(0.3, &s.frames[0]);
    MappingStats st;
    mapper.update(s.frames[0], T1, s.cam, &s.frames[1], &st);
    if (kinds == 1)
      EXPECT_EQ(st.matched, 0);
    else
      EXPECT_GT(st.matched, st.points * 7 / 10) << "kinds " << kinds;
  }
}

// A straight chain whose true inverse depth steps from 0.5 to 0.2 in the middle (an edge
// in front of another one), with noisy converged estimates.
VoFrame steppedChain(std::vector<float>* truth, double noise) {
  VoFrame f;
  f.edges.width = 200;
  f.edges.height = 100;
  std::mt19937 rng(3);
  std::normal_distribution<double> N(0, noise);
  const int n = 60;
  for (int i = 0; i < n; ++i) {
    EdgePoint p;
    p.pos_px = p.pos_undist_px = Eigen::Vector2f(20.f + i, 50.f);
    p.grad = Eigen::Vector2f(0.f, 30.f);
    p.grad_norm = 30.f;
    p.prev = i > 0 ? i - 1 : -1;
    p.next = i + 1 < n ? i + 1 : -1;
    p.chain = 0;
    const float rho = i < n / 2 ? 0.5f : 0.2f;
    truth->push_back(rho);
    p.inv_depth = rho + static_cast<float>(N(rng));
    p.inv_depth_sigma = 0.01f;
    p.matches = 5;
    f.edges.points.push_back(p);
  }
  f.normalsFromGradient();
  f.buildIndex(1);
  f.has_depth = true;
  return f;
}

double rms(const VoFrame& f, const std::vector<float>& truth, int a, int b) {
  double s = 0;
  for (int i = a; i < b; ++i) s += std::pow(f.edges.points[i].inv_depth - truth[i], 2);
  return std::sqrt(s / (b - a));
}

TEST(DepthMapper, RegularisationDoesNotSmearAcrossDiscontinuities) {
  std::vector<float> truth;
  VoFrame f = steppedChain(&truth, 0.01);
  const double rms_before_a = rms(f, truth, 0, 30), rms_before_b = rms(f, truth, 30, 60);
  DepthMapper mapper;
  const int n = mapper.regularize(&f);
  EXPECT_GT(n, 50);
  // No point moved towards the other side of the step.
  for (int i = 0; i < 60; ++i) EXPECT_NEAR(f.edges.points[i].inv_depth, truth[i], 0.035) << i;
  EXPECT_GT(f.edges.points[29].inv_depth, 0.46f);
  EXPECT_LT(f.edges.points[30].inv_depth, 0.24f);
  // But within each side the noise went down.
  EXPECT_LT(rms(f, truth, 0, 30), 0.8 * rms_before_a);
  EXPECT_LT(rms(f, truth, 30, 60), 0.8 * rms_before_b);
}

TEST(DepthMapper, RegularisationSkipsNeighboursOfOtherDirection) {
  std::vector<float> truth;
  VoFrame f = steppedChain(&truth, 0.0);
  // Point 10 links to a neighbour with the opposite gradient (another edge): not averaged.
  f.edges.points[11].grad = Eigen::Vector2f(0.f, -30.f);
  f.edges.points[11].inv_depth = 0.52f;
  f.normalsFromGradient();
  DepthMapper mapper;
  mapper.regularize(&f);
  EXPECT_NEAR(f.edges.points[10].inv_depth, 0.5f, 1e-6);  // only point 9 (0.5) averaged
}

TEST(DepthMapper, MedianInvDepth) {
  std::vector<float> truth;
  VoFrame f = steppedChain(&truth, 0.0);
  const double m = DepthMapper::medianInvDepth(f, 2);
  EXPECT_TRUE(m == 0.5 || m == 0.2);
  VoFrame empty;
  EXPECT_EQ(DepthMapper::medianInvDepth(empty, 0), 0.0);
}

// A frame whose points sit at the given pixels (no chains), for prior tests.
VoFrame pointsAt(const std::vector<Eigen::Vector2f>& px, const CameraModel& cam) {
  VoFrame f;
  f.edges.width = cam.width;
  f.edges.height = cam.height;
  for (const Eigen::Vector2f& u : px) {
    EdgePoint p;
    p.pos_px = p.pos_undist_px = u;
    p.grad = Eigen::Vector2f(0.f, 10.f);
    p.grad_norm = 10.f;
    f.edges.points.push_back(p);
    f.normal.push_back(Eigen::Vector2f(0.f, 1.f));
  }
  return f;
}

TEST(DepthMapper, GroundPriorOfAFreshMap) {
  const CameraModel cam = test::testCamera();
  MappingParams mp;
  DepthMapper mapper(mp);
  // Level camera (down = +y) 1.5 units above the ground: a pixel 180 px below the centre
  // sees the ground at z = 1.5 * fx / 180 = 3.75; 225 px below at 3. Rays at or above the
  // horizon get the typical depth (3 heights = 4.5 units).
  VoFrame f = pointsAt(
      {{376.f, 240.f + 180.f}, {376.f, 240.f + 225.f}, {376.f, 100.f}, {376.f, 240.f}}, cam);
  mapper.setGround(Eigen::Vector3d::UnitY(), 1.5);
  const double h = mapper.initializeGround(cam, 0.0, &f);
  EXPECT_DOUBLE_EQ(h, 1.5);
  EXPECT_NEAR(f.edges.points[0].inv_depth, 180.0 / (450.0 * 1.5), 1e-5);
  EXPECT_NEAR(f.edges.points[1].inv_depth, 225.0 / (450.0 * 1.5), 1e-5);
  EXPECT_NEAR(f.edges.points[2].inv_depth, 1.0 / (mp.ground_prior_max_depth_heights * 1.5), 1e-5);
  EXPECT_NEAR(f.edges.points[3].inv_depth, 1.0 / (mp.ground_prior_max_depth_heights * 1.5), 1e-5);
  // Ground points get the ground-prior sigma, the others the wide fresh-map sigma.
  for (int i = 0; i < 4; ++i) {
    const EdgePoint& p = f.edges.points[i];
    const double rel = i < 2 ? mp.ground_prior_sigma_rel : mp.init_sigma_rel;
    EXPECT_NEAR(p.inv_depth_sigma, rel * p.inv_depth, 1e-6);
    EXPECT_EQ(p.matches, 0);
  }
  EXPECT_TRUE(f.has_depth);

  // Pitched down by 30 deg: the optical axis itself meets the ground at 1.5 / sin(30 deg).
  const double a = 30.0 * M_PI / 180.0;
  VoFrame g = pointsAt({{376.f, 240.f}}, cam);
  mapper.setGround(Eigen::Vector3d(0.0, std::cos(a), std::sin(a)), 1.5);
  mapper.initializeGround(cam, 0.0, &g);
  EXPECT_NEAR(g.edges.points[0].inv_depth, std::sin(a) / 1.5, 1e-5);

  // Shape only, scale kept: the median becomes the given one and the implied height
  // scales with it (rho x k is the same ground at height h / k).
  VoFrame k = pointsAt({{376.f, 390.f}, {376.f, 465.f}, {376.f, 100.f}}, cam);
  mapper.setGround(Eigen::Vector3d::UnitY(), 1.0);
  const double h2 = mapper.initializeGround(cam, 0.5, &k);
  EXPECT_NEAR(DepthMapper::medianInvDepth(k, 0), 0.5, 1e-6);
  const double med_unscaled = 150.0 / 450.0;  // of the three: 1/3, 1/2, 1/3 -> 1/3
  EXPECT_NEAR(h2, med_unscaled / 0.5, 1e-6);

  // No ground: the constant prior.
  mapper.clearGround();
  VoFrame c = pointsAt({{376.f, 390.f}}, cam);
  EXPECT_EQ(mapper.initializeGround(cam, 0.3, &c), 0.0);
  EXPECT_NEAR(c.edges.points[0].inv_depth, 0.3, 1e-6);
}

TEST(DepthMapper, NewPointsAreNeverBeyondTheGround) {
  // An unmatched new point low in the image (a near ground point entering the view) gets
  // at least the ground's inverse depth, not the far median of the map.
  const CameraModel cam = test::testCamera();
  MappingParams mp;
  DepthMapper mapper(mp);
  VoFrame prev = pointsAt({{100.f, 100.f}, {120.f, 100.f}, {140.f, 100.f}}, cam);
  mapper.initialize(0.1, &prev);  // far map: median depth 10
  VoFrame cur = pointsAt({{600.f, 465.f}, {600.f, 60.f}}, cam);
  mapper.setGround(Eigen::Vector3d::UnitY(), 1.5);
  MappingStats st;
  mapper.update(prev, Eigen::Isometry3d::Identity(), cam, &cur, &st);
  EXPECT_EQ(st.fresh, 2);
  EXPECT_NEAR(cur.edges.points[0].inv_depth, 225.0 / (450.0 * 1.5), 1e-4);  // the ground
  // Above the horizon: the median, or the fresh-map typical depth (3 heights) if nearer.
  EXPECT_NEAR(cur.edges.points[1].inv_depth, 1.0 / (mp.ground_prior_max_depth_heights * 1.5), 1e-4);
  mapper.clearGround();
  mapper.update(prev, Eigen::Isometry3d::Identity(), cam, &cur, &st);
  EXPECT_NEAR(cur.edges.points[0].inv_depth, 0.1, 1e-4);
}

}  // namespace
}  // namespace twv
