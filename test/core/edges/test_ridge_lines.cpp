// Thin-line centre detector (edges/ridge_lines.h) and its use as a wire-candidate source by
// the edge detector, on analytic images with known line positions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <opencv2/imgproc.hpp>

#include "synthetic.h"
#include "thin_wire_vo/core/edges/edge_detector.h"
#include "thin_wire_vo/core/edges/ridge_lines.h"
#include "thin_wire_vo/core/tracking/vo_frame.h"

namespace twv {
namespace {

using namespace synth_test;

constexpr double kPi = 3.14159265358979;
constexpr float kScale = 128.f;  // fixed-point units per grey level of the test's g0

// The fine-scale image the detector works on: Gaussian sigma 1 px, int16 at kScale per grey.
cv::Mat fineScale(const cv::Mat& gray8) {
  cv::Mat f, g0;
  gray8.convertTo(f, CV_32F, kScale);
  cv::GaussianBlur(f, f, cv::Size(9, 9), 1.0);
  f.convertTo(g0, CV_16S);
  return g0;
}

// A sub-pixel wire (0.5 px wide, 40 grey darker or brighter: 20 grey levels of effective
// contrast, a second derivative of ~5 grey/px^2 after the anti-aliasing and sigma0 blur)
// on a flat background with noise: one long chain on the line's centre, accurate to a
// fraction of a pixel, with the line's normal and polarity.
TEST(RidgeLines, FaintSubpixelLineIsOneAccurateChain) {
  const int w = 320, h = 160;
  const double a = 80 * kPi / 180.0;  // normal angle: the line runs 10 deg off horizontal
  const double d = std::cos(a) * 160 + std::sin(a) * 80;
  for (const bool dark : {true, false}) {
    const cv::Mat img =
        toGray8(thinLine(w, h, a, d, 0.5, dark ? 120 : 100, dark ? 80 : 140), 2.0, 3);
    RidgeLineDetector det;
    RidgeParams p;
    det.detect(fineScale(img), kScale, p);
    // Noise may break the line once or twice; every chain lies on it.
    ASSERT_GE(det.chains().size(), 1u) << (dark ? "dark" : "bright") << " line";
    EXPECT_LE(det.chains().size(), 3u);
    double sum_abs = 0.0, worst_angle = 0.0, length = 0.0;
    int n = 0;
    for (const RidgeChain& c : det.chains()) {
      length += c.length_px;
      for (int k = 0; k < c.num_points; ++k, ++n) {
        const RidgePoint& q = det.points()[c.first + k];
        const double u = lineDistance(q.pos_px.x(), q.pos_px.y(), a, d);
        EXPECT_LT(std::abs(u), 1.0);
        sum_abs += std::abs(u);
        const double cosang = std::abs(q.normal.x() * std::cos(a) + q.normal.y() * std::sin(a));
        worst_angle = std::max(worst_angle, std::acos(std::min(1.0, cosang)) * 180.0 / kPi);
        EXPECT_EQ(q.polarity, dark ? 1 : -1);
        EXPECT_GE(q.normal.y(), 0.f);  // sign convention
      }
    }
    const double mean_abs = sum_abs / n;
    std::printf(
        "%s line: %zu chains, %d points, %.0f px, mean |offset| %.3f px, worst normal "
        "%.1f deg\n",
        dark ? "dark" : "bright", det.chains().size(), n, length, mean_abs, worst_angle);
    EXPECT_GT(length, 250.0);
    EXPECT_LT(mean_abs, 0.2);
    EXPECT_LT(worst_angle, 15.0);
  }
}

// A step edge has its second-derivative extrema beside it, where the first derivative is
// not zero: no line centre chain, however strong the edge.
TEST(RidgeLines, StepEdgeGivesNoChain) {
  const int w = 320, h = 160;
  for (const double contrast : {20.0, 80.0, 200.0}) {
    const cv::Mat img = toGray8(stepEdge(w, h, 1.2, 150.0, 30, 30 + contrast), 2.0, 5);
    RidgeLineDetector det;
    det.detect(fineScale(img), kScale, RidgeParams());
    EXPECT_TRUE(det.chains().empty()) << "contrast " << contrast;
  }
}

// In a strongly textured scene the edge threshold rises above a faint wire's edges; with
// the thin-line source on, the wire becomes a wire-candidate chain of centre points that
// the edge map indexes, while the edge points themselves (what tracking uses and the
// threshold controller counts) stay exactly those of the detector without it.
TEST(RidgeLines, FaintWireBecomesCandidateWithoutChangingTheEdgeMap) {
  const int w = 320, h = 240;
  const double a = 88 * kPi / 180.0;  // nearly horizontal wire at y ~ 50
  const double d = std::cos(a) * 160 + std::sin(a) * 50;
  cv::Mat scene = texture(w, h, 20, 235, 11);
  scene(cv::Rect(0, 0, w, 100)).setTo(cv::Scalar(150));        // plain sky above the texture
  const cv::Mat line = thinLine(w, h, a, d, 0.4, 0.0, -40.0);  // 16 grey effective
  const cv::Mat img = toGray8(scene + line, 2.0, 9);
  EdgeParams p_off, p_on;
  p_off.wire_ridge_min_curvature = 0.0;
  p_on.wire_ridge_min_curvature = 2.0;
  auto d_off = std::make_unique<EdgeDetector>(p_off), d_on = std::make_unique<EdgeDetector>(p_on);
  EdgeMap off, on;
  for (int i = 0; i < 8; ++i) {  // the threshold controller settles
    d_off->detect(img, off);
    d_on->detect(img, on);
  }
  auto on_line = [&](const EdgePoint& p) {
    return std::abs(lineDistance(p.pos_px.x(), p.pos_px.y(), a, d)) < 2.5 && p.pos_px.x() > 10 &&
           p.pos_px.x() < w - 10;
  };
  int cand_off = 0, centre_on = 0, centre_off_line = 0;
  for (const EdgePoint& p : off.points) cand_off += !p.filtered && on_line(p) && p.label != 0;
  for (const EdgePoint& p : on.points) {
    if (!p.centre_line) continue;
    if (on_line(p))
      ++centre_on;
    else
      ++centre_off_line;
    EXPECT_EQ(p.label, kLabelWireCandidate);
    EXPECT_FALSE(p.filtered);
    ASSERT_GE(p.chain, 0);
    EXPECT_TRUE(on.chains[p.chain].wire_candidate);
    EXPECT_EQ(on.at(static_cast<int>(std::lround(p.pos_px.x())),
                    static_cast<int>(std::lround(p.pos_px.y()))),
              static_cast<int>(&p - on.points.data()));
  }
  std::printf(
      "threshold %.1f grey/px; candidates on the wire without / with centres: %d / %d "
      "(%d centre points elsewhere, %d centre chains)\n",
      d_on->threshold(), cand_off, centre_on, centre_off_line, d_on->stats().ridge_chains);
  EXPECT_LT(cand_off, 40) << "the wire should be too faint for the edge path in this scene";
  EXPECT_GT(centre_on, 250) << "the wire's centre line should be a candidate";
  // The DoG edge points are unchanged, in the same order, and come before the centres.
  int k = 0;
  for (const EdgePoint& p : off.points) {
    if (p.filtered) continue;
    while (k < static_cast<int>(on.points.size()) && on.points[k].centre_line) ++k;
    ASSERT_LT(k, static_cast<int>(on.points.size()));
    EXPECT_EQ(p.pos_px, on.points[k].pos_px);
    ++k;
  }
  EXPECT_EQ(d_off->stats().kept_points, d_on->stats().kept_points);
  EXPECT_EQ(d_off->threshold(), d_on->threshold());
  // Chains are contiguous, kept points before filtered ones.
  bool seen_filtered = false;
  for (size_t i = 0; i < on.points.size(); ++i) {
    if (on.points[i].filtered)
      seen_filtered = true;
    else
      EXPECT_FALSE(seen_filtered) << "kept point after a filtered one";
  }
  for (const EdgeChain& c : on.chains)
    for (int q = 0; q < c.num_points; ++q) EXPECT_EQ(on.points[c.first + q].chain, c.id);
}

// The tracker's search never returns a thin line's centre point, and in a cell shared by a
// centre point and a DoG edge point the index holds the edge point.
TEST(RidgeLines, TrackingSearchSkipsCentrePoints) {
  VoFrame f;
  f.edges.width = 64;
  f.edges.height = 64;
  f.edges.index.assign(64 * 64, -1);
  auto add = [&](float x, float y, float g, bool centre) {
    EdgePoint p;
    p.pos_px = p.pos_undist_px = Eigen::Vector2f(x, y);
    p.grad = Eigen::Vector2f(0.f, g);
    p.grad_norm = g;
    p.centre_line = centre;
    f.edges.points.push_back(p);
  };
  add(20.f, 30.f, 40.f, true);   // centre point, strong
  add(20.f, 34.f, 10.f, false);  // edge point further along the search
  add(40.f, 30.f, 40.f, true);   // a centre point and a weaker edge point in one 4x4 cell
  add(41.f, 31.f, 10.f, false);
  f.normalsFromGradient();
  f.buildIndex(3);
  const Eigen::Vector2f n(0.f, 1.f);
  EXPECT_EQ(searchAlongNormal(f, 0, 20.f, 30.f, n, 20.f, 6, 0.9f, 5.f), 1);
  EXPECT_EQ(f.index.at(2, 40.f, 30.f), 3);
  EXPECT_EQ(searchAlongNormal(f, 2, 40.f, 30.f, n, 20.f, 0, 0.9f, 5.f), 3);
}

}  // namespace
}  // namespace twv
