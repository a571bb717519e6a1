// Edge stage tests on analytic synthetic images with known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "synthetic.h"
#include "thin_wire_vo/core/edges/edge_detector.h"

namespace twv {
namespace {

using namespace synth_test;

constexpr double kPi = 3.14159265358979;

// Runs the detector `n` times on the same image so that the threshold controller settles.
EdgeMap detectSettled(EdgeDetector& det, const cv::Mat& img, int n = 6) {
  EdgeMap map;
  for (int i = 0; i < n; ++i) det.detect(img, map);
  return map;
}

// Structural invariants every output must satisfy.
void checkInvariants(const EdgeMap& m) {
  ASSERT_EQ(m.index.size(), static_cast<size_t>(m.width) * m.height);
  int kept = 0;
  for (size_t i = 0; i < m.points.size(); ++i) {
    const EdgePoint& p = m.points[i];
    if (p.filtered) {
      EXPECT_EQ(p.chain, -1);
      EXPECT_EQ(p.prev, -1);
      EXPECT_EQ(p.next, -1);
      continue;
    }
    ASSERT_EQ(kept, static_cast<int>(i)) << "kept points must come first";
    ++kept;
    EXPECT_EQ(p.pos_px, p.pos_undist_px);
    const int x = static_cast<int>(std::floor(p.pos_px.x() + 0.5f));
    const int y = static_cast<int>(std::floor(p.pos_px.y() + 0.5f));
    EXPECT_EQ(m.at(x, y), static_cast<int>(i)) << "index must point at the point's pixel";
    EXPECT_NEAR(p.grad.norm(), p.grad_norm, 1e-3f * p.grad_norm + 1e-4f);
    if (p.next >= 0) {
      EXPECT_EQ(m.points[p.next].prev, static_cast<int>(i));
    }
    if (p.prev >= 0) {
      EXPECT_EQ(m.points[p.prev].next, static_cast<int>(i));
    }
    ASSERT_GE(p.chain, 0);
    ASSERT_LT(p.chain, static_cast<int>(m.chains.size()));
    const EdgeChain& c = m.chains[p.chain];
    EXPECT_GE(static_cast<int>(i), c.first);
    EXPECT_LT(static_cast<int>(i), c.first + c.num_points);
    EXPECT_EQ(p.label == kLabelWireCandidate, c.wire_candidate);
  }
  int indexed = 0;
  for (int v : m.index) indexed += v >= 0;
  EXPECT_EQ(indexed, kept);
}

struct SideStats {
  int n = 0;
  double sum = 0, sum2 = 0;
  void add(double v) {
    ++n;
    sum += v;
    sum2 += v * v;
  }
  double mean() const { return n ? sum / n : 0; }
  double rmsAbout(double c) const { return n ? std::sqrt(sum2 / n - 2 * c * mean() + c * c) : 0; }
};

// Points at least `margin` px from the image border (the blur sees the border there).
bool inside(const EdgePoint& p, int w, int h, float margin) {
  return p.pos_px.x() > margin && p.pos_px.y() > margin && p.pos_px.x() < w - 1 - margin &&
         p.pos_px.y() < h - 1 - margin;
}

TEST(EdgeDetector, StepEdgeSubpixelAccuracy) {
  const int w = 160, h = 120;
  // Slightly tilted so that the edge crosses pixels at every subpixel offset.
  for (double angle_deg : {3.0, 30.0, 80.0}) {
    const double a = angle_deg * kPi / 180.0;
    const double d = 0.37 + std::cos(a) * w / 2 + std::sin(a) * h / 2;
    const cv::Mat img = toGray8(stepEdge(w, h, a, d, 70, 170), 2.0);
    EdgeDetector det;
    const EdgeMap m = detectSettled(det, img);
    checkInvariants(m);
    SideStats s;
    for (const EdgePoint& p : m.points) {
      if (p.filtered || !inside(p, w, h, 6)) continue;
      const double u = lineDistance(p.pos_px.x(), p.pos_px.y(), a, d);
      ASSERT_LT(std::abs(u), 1.0) << "a point off the edge at " << p.pos_px.transpose();
      s.add(u);
    }
    ASSERT_GT(s.n, 100);
    std::printf("step angle %.0f: rms %.4f bias %.4f n %d\n", angle_deg, s.rmsAbout(0.0), s.mean(),
                s.n);
    EXPECT_LE(s.rmsAbout(0.0), 0.05) << "angle " << angle_deg << " bias " << s.mean();
  }
}

TEST(EdgeDetector, ThinDarkLineBothEdgesSubpixel) {
  const int w = 200, h = 150;
  for (double width : {1.0, 2.0, 3.0}) {
    const double a = 12.0 * kPi / 180.0;
    const double d = 0.21 + std::cos(a) * w / 2 + std::sin(a) * h / 2;
    const cv::Mat img = toGray8(thinLine(w, h, a, d, width, 190, 60), 2.0);
    EdgeDetector det;  // default sigma0 = 1.0
    const EdgeMap m = detectSettled(det, img);
    checkInvariants(m);
    SideStats neg, pos;
    for (const EdgePoint& p : m.points) {
      if (p.filtered || !inside(p, w, h, 6)) continue;
      const double u = lineDistance(p.pos_px.x(), p.pos_px.y(), a, d);
      ASSERT_LT(std::abs(u), 0.5 * width + 2.0);
      (u < 0 ? neg : pos).add(u);
      // Dark line: gradients point away from the centre line.
      const double gn = std::cos(a) * p.grad.x() + std::sin(a) * p.grad.y();
      EXPECT_GT(gn * u, 0.0);
    }
    ASSERT_GT(neg.n, 120) << "width " << width;
    ASSERT_GT(pos.n, 120) << "width " << width;
    // By symmetry the two zero crossings straddle the true centre line; each side is a
    // straight line parallel to it (the DoG places it at a width-dependent offset).
    const double half = 0.5 * (pos.mean() - neg.mean());
    std::printf("width %.1f: half %.3f centre %.4f rms %.4f %.4f n %d %d\n", width, half,
                0.5 * (pos.mean() + neg.mean()), neg.rmsAbout(-half), pos.rmsAbout(half), neg.n,
                pos.n);
    EXPECT_LE(std::abs(0.5 * (pos.mean() + neg.mean())), 0.05) << "width " << width;
    EXPECT_LE(neg.rmsAbout(-half), 0.05) << "width " << width;
    EXPECT_LE(pos.rmsAbout(half), 0.05) << "width " << width;
    EXPECT_GT(half, 0.3 * width);
    EXPECT_LT(half, 0.5 * width + 1.5);
    // The two sides are separate chains (linking never crosses the line).
    std::set<int> neg_chains, pos_chains;
    for (const EdgePoint& p : m.points) {
      if (p.filtered) continue;
      const double u = lineDistance(p.pos_px.x(), p.pos_px.y(), a, d);
      (u < 0 ? neg_chains : pos_chains).insert(p.chain);
    }
    for (int c : neg_chains) EXPECT_EQ(pos_chains.count(c), 0u) << "chain " << c << " crosses";
  }
}

TEST(EdgeDetector, CircleLinkedIntoOneChain) {
  const int w = 120, h = 110;
  const cv::Mat img = toGray8(disc(w, h, 60.3, 54.8, 30.0, 60, 180), 2.0);
  EdgeDetector det;
  const EdgeMap m = detectSettled(det, img);
  checkInvariants(m);
  int on_circle = 0;
  std::map<int, int> per_chain;
  for (const EdgePoint& p : m.points) {
    const double r = std::hypot(p.pos_px.x() - 60.3, p.pos_px.y() - 54.8);
    if (std::abs(r - 30.0) > 1.0 || p.filtered) continue;
    ++on_circle;
    ++per_chain[p.chain];
  }
  ASSERT_GT(on_circle, 150);  // circumference ~188 px
  int biggest = 0;
  for (auto& kv : per_chain) biggest = std::max(biggest, kv.second);
  EXPECT_EQ(per_chain.size(), 1u);
  EXPECT_GE(biggest, on_circle);
  const EdgeChain& c = m.chains[per_chain.begin()->first];
  EXPECT_TRUE(c.closed);
  EXPECT_NEAR(c.length_px, 2 * kPi * 30.0, 0.06 * 2 * kPi * 30.0);
}

TEST(EdgeDetector, SpeckleRemovedBySmallComponentFilter) {
  const int w = 200, h = 160;
  cv::Mat base = stepEdge(w, h, 0.0, 100.4, 80, 150);  // vertical edge at x = 100.4
  cv::RNG rng(3);
  for (int i = 0; i < 150; ++i) {  // isolated 1-2 px specks
    const int x = rng.uniform(5, 90), y = rng.uniform(5, h - 6);
    const double v = rng.uniform(0, 2) ? 230.0 : 10.0;
    base.at<double>(y, x) = v;
    if (rng.uniform(0, 2)) base.at<double>(y, x + 1) = v;
  }
  const cv::Mat img = toGray8(base, 1.0);
  EdgeParams params;
  params.target_points = 20000;  // keep the threshold low so the specks are detected
  EdgeDetector det(params);
  const EdgeMap m = detectSettled(det, img);
  checkInvariants(m);
  int speck_raw = 0, speck_kept = 0, edge_kept = 0;
  for (const EdgePoint& p : m.points) {
    const bool on_edge = std::abs(p.pos_px.x() - 100.4) < 1.0;
    if (on_edge) {
      edge_kept += !p.filtered;
    } else {
      ++speck_raw;
      speck_kept += !p.filtered;
    }
  }
  EXPECT_GT(speck_raw, 300) << "specks must be detected before filtering";
  EXPECT_EQ(speck_kept, 0);
  EXPECT_GT(edge_kept, h - 20);
}

TEST(EdgeDetector, ControllerReachesTargetAfterBrightnessStep) {
  const int w = 376, h = 240;
  const cv::Mat tex = texture(w, h, 40, 160);
  EdgeParams params;
  EdgeDetector det(params);
  EdgeMap m;
  const cv::Mat base = toGray8(tex, 2.0, 11);
  for (int i = 0; i < 15; ++i) det.detect(base, m);
  const int target = det.stats().target_points;
  ASSERT_NEAR(det.stats().kept_points, target, 0.1 * target);
  for (double gain : {1.5, 0.5, 1.0}) {
    const cv::Mat stepped = toGray8(tex * gain, 2.0, 12);
    int frames = 0;
    for (; frames < 10; ++frames) {
      det.detect(stepped, m);
      if (std::abs(det.stats().kept_points - target) <= 0.1 * target) break;
    }
    EXPECT_LT(frames, 10) << "brightness x" << gain << ": " << det.stats().kept_points
                          << " points vs target " << target;
    // And it stays there.
    for (int i = 0; i < 3; ++i) det.detect(stepped, m);
    EXPECT_NEAR(det.stats().kept_points, target, 0.1 * target) << "brightness x" << gain;
  }
}

TEST(EdgeDetector, OppositePolarityEdgesNotLinked) {
  // Two parallel edges of opposite gradient 3 px apart (a bright bar): they must form
  // separate chains, each of one polarity.
  const int w = 120, h = 100;
  const cv::Mat img = toGray8(thinLine(w, h, 0.0, 60.2, 3.0, 70, 190), 2.0);
  EdgeDetector det;
  const EdgeMap m = detectSettled(det, img);
  checkInvariants(m);
  ASSERT_GT(m.chains.size(), 1u);
  for (const EdgeChain& c : m.chains) {
    int left = 0, right = 0;
    for (int k = 0; k < c.num_points; ++k) {
      const EdgePoint& p = m.points[c.first + k];
      (p.grad.x() > 0 ? left : right) += 1;
    }
    EXPECT_TRUE(left == 0 || right == 0) << "chain " << c.id << " mixes polarities";
  }
}

TEST(EdgeDetector, WireCandidateLabel) {
  const int w = 240, h = 180;
  // A long thin dark line is a candidate, a long step edge is not.
  cv::Mat scene = stepEdge(w, h, 0.0, 60.3, 90, 150);
  const cv::Mat line =
      thinLine(w, h, 100 * kPi / 180.0,
               std::sin(100 * kPi / 180.0) * 90 + std::cos(100 * kPi / 180.0) * 150, 2.0, 0, -80);
  scene += line;
  const cv::Mat img = toGray8(scene, 2.0);
  EdgeDetector det;
  const EdgeMap m = detectSettled(det, img);
  checkInvariants(m);
  int line_pts = 0, line_cand = 0, step_pts = 0, step_cand = 0;
  const double a = 100 * kPi / 180.0;
  const double d = std::sin(a) * 90 + std::cos(a) * 150;
  for (const EdgePoint& p : m.points) {
    if (p.filtered || !inside(p, w, h, 8)) continue;
    const double u = lineDistance(p.pos_px.x(), p.pos_px.y(), a, d);
    if (std::abs(u) < 3.0 && std::abs(p.pos_px.x() - 60.3) > 8) {
      ++line_pts;
      line_cand += p.label == kLabelWireCandidate;
    } else if (std::abs(p.pos_px.x() - 60.3) < 1.0 && std::abs(u) > 8) {
      ++step_pts;
      step_cand += p.label == kLabelWireCandidate;
    }
  }
  ASSERT_GT(line_pts, 200);
  ASSERT_GT(step_pts, 100);
  EXPECT_GE(line_cand, 0.9 * line_pts);
  EXPECT_EQ(step_cand, 0);
}

// A wire a few metres away is a faint line narrower than a pixel: its anti-aliased
// coverage is a single sub-pixel-wide ridge, which the DoG still splits into two
// opposite-polarity zero crossings about one fine-scale sigma either side. Both polarities
// (dark wire on sky, light wire on a dark facade), at 0.25-0.6 px width and low contrast (down to
// 20 grey levels x px).
TEST(EdgeDetector, SubpixelRidgeLabelledAsWireCandidate) {
  const int w = 240, h = 180;
  const double a = 80 * kPi / 180.0;
  const double d = std::sin(a) * 90 + std::cos(a) * 120;
  struct Case {
    double width_px, bg, line;
  };
  for (const Case c :
       {Case{0.6, 170, 90}, Case{0.4, 180, 60}, Case{0.3, 60, 200}, Case{0.25, 150, 70}}) {
    const cv::Mat img = toGray8(thinLine(w, h, a, d, c.width_px, c.bg, c.line), 2.0);
    EdgeDetector det;
    const EdgeMap m = detectSettled(det, img);
    checkInvariants(m);
    int on = 0, cand = 0, off_cand = 0;
    std::set<int> cand_chains;
    for (const EdgePoint& p : m.points) {
      if (p.filtered || !inside(p, w, h, 8)) continue;
      const double u = lineDistance(p.pos_px.x(), p.pos_px.y(), a, d);
      if (std::abs(u) < 2.5) {
        ++on;
        if (p.label == kLabelWireCandidate) {
          ++cand;
          cand_chains.insert(p.chain);
        }
      } else {
        off_cand += p.label == kLabelWireCandidate;
      }
    }
    std::printf(
        "ridge %.2f px, contrast %+.0f: %d points on the line, %d candidates in %zu chains\n",
        c.width_px, c.line - c.bg, on, cand, cand_chains.size());
    ASSERT_GT(on, 150) << "width " << c.width_px;
    EXPECT_GE(cand, 0.9 * on) << "width " << c.width_px;
    EXPECT_EQ(off_cand, 0) << "width " << c.width_px;
    EXPECT_LE(cand_chains.size(), 4u) << "the ridge should be a few long chains";
  }
}

// A wire broken into pieces shorter than wire_min_length_px (background edges crossing it,
// faint stretches): the pieces continue each other across the gaps and are labelled as one
// candidate (one group). The same pieces, each shifted sideways by more than the join
// offset (a staircase of short lines: texture, not a wire), stay unlabelled.
TEST(EdgeDetector, BrokenWireJoinedIntoOneCandidate) {
  const int w = 240, h = 180;
  const double a = 85 * kPi / 180.0;        // normal 85 deg: a near-horizontal line
  constexpr double kOn = 28.0, kGap = 5.0;  // px along x (chain ends ~10 px apart)
  auto image = [&](double step_px) {
    // Each piece fades in and out over 3 px (a wire's contrast fading against its
    // background), nothing in the gaps.
    cv::Mat img(h, w, CV_64F, cv::Scalar(170));
    for (int piece = 0; piece * (kOn + kGap) < w; ++piece) {
      const double x0 = piece * (kOn + kGap), x1 = x0 + kOn;
      const double d = std::sin(a) * (80 + step_px * piece) + std::cos(a) * 120;
      const cv::Mat line = thinLine(w, h, a, d, 0.8, 170, 70);
      for (int y = 0; y < h; ++y)
        for (int x = static_cast<int>(x0); x < std::min<double>(x1, w); ++x) {
          const double fade = std::min({1.0, (x - x0 + 0.5) / 3.0, (x1 - x - 0.5) / 3.0});
          img.at<double>(y, x) = 170 + fade * (line.at<double>(y, x) - 170);
        }
    }
    return toGray8(img, 2.0);
  };
  auto run = [&](double step_px, const EdgeParams& p, int* cand_chains, int* groups) {
    EdgeDetector det(p);
    const EdgeMap m = detectSettled(det, image(step_px));
    checkInvariants(m);
    std::set<int> g;
    *cand_chains = 0;
    int line_chains = 0;
    for (const EdgeChain& c : m.chains) {
      if (c.num_points < 10) continue;
      ++line_chains;
      EXPECT_LT(c.length_px, p.wire_min_length_px) << "the pieces are short";
      if (!c.wire_candidate) continue;
      ++*cand_chains;
      g.insert(c.wire_group);
    }
    EXPECT_GE(line_chains, 10);  // both edges of ~6 pieces
    *groups = static_cast<int>(g.size());
  };
  int cand = 0, groups = 0;
  EdgeParams p;
  ASSERT_GE(p.wire_join_gap_px, kGap + 2.0);
  run(0.0, p, &cand, &groups);
  EXPECT_GE(cand, 10) << "the pieces of both edges are candidates";
  EXPECT_LE(groups, 2) << "one group per edge of the ridge";
  run(5.0, p, &cand, &groups);  // staircase: 5 px sideways per piece
  EXPECT_EQ(cand, 0);
  p.wire_join_gap_px = 0.0;  // without joins the pieces are too short
  run(0.0, p, &cand, &groups);
  EXPECT_EQ(cand, 0);
}

// The label tests a connected structure as a whole, and joins extend connectivity across
// small gaps as linking does across touching points: a thin line that continues (after a
// 4 px gap) into a long step edge of the same polarity is one structure, not thin as a
// whole, and neither part is a candidate — as if the two had been linked into one chain.
// (Testing the members alone after a failed join was measured worse: seeds 1-6 false-alert
// events 38 -> 44, held-out seeds 7-10 21 -> 26, alerts >= 2 s ahead 28 -> 28 / 14 -> 13.)
TEST(EdgeDetector, JoinedStructureIsLabelledAsAWhole) {
  const int w = 240, h = 120;
  cv::Mat img(h, w, CV_64F, cv::Scalar(170));
  const double y_line = 60.3;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (x < 100) {  // thin dark line, 1 px wide
        const double u = y - y_line;
        img.at<double>(y, x) = 170 - 100 * (phi((u + 0.5) / 0.5) - phi((u - 0.5) / 0.5));
      } else if (x >= 104) {  // step: dark below the line's upper edge
        img.at<double>(y, x) = y > y_line - 0.5 ? 70 : 170;
      }
    }
  EdgeDetector det;
  const EdgeMap m = detectSettled(det, toGray8(img, 2.0));
  checkInvariants(m);
  // The line's upper edge (above its centre) continues into the step; its lower edge has
  // the other polarity and is not joined.
  int upper = 0, upper_cand = 0, lower = 0, lower_cand = 0, step_cand = 0;
  for (const EdgePoint& p : m.points) {
    if (p.filtered || std::abs(p.pos_px.y() - y_line) > 3.0 || p.pos_px.x() < 8) continue;
    const bool cand = p.label == kLabelWireCandidate;
    if (p.pos_px.x() < 92 && p.pos_px.y() < y_line) {
      ++upper;
      upper_cand += cand;
    } else if (p.pos_px.x() < 92) {
      ++lower;
      lower_cand += cand;
    } else if (p.pos_px.x() > 115 && p.pos_px.x() < w - 8) {
      step_cand += cand;
    }
  }
  ASSERT_GT(upper, 50);
  ASSERT_GT(lower, 50);
  const int line_pts = upper + lower;
  EXPECT_EQ(upper_cand, 0) << "joined to the step: not thin as a whole";
  EXPECT_GE(lower_cand, 0.9 * lower);
  EXPECT_EQ(step_cand, 0);
  // Without joins the line alone is a candidate (both of its edges).
  EdgeParams p;
  p.wire_join_gap_px = 0.0;
  EdgeDetector det0(p);
  const EdgeMap m0 = detectSettled(det0, toGray8(img, 2.0));
  int cand0 = 0;
  for (const EdgePoint& q : m0.points)
    if (!q.filtered && std::abs(q.pos_px.y() - y_line) <= 3.0 && q.pos_px.x() >= 8 &&
        q.pos_px.x() < 92)
      cand0 += q.label == kLabelWireCandidate;
  EXPECT_GE(cand0, 0.9 * line_pts);
}

TEST(EdgeDetector, BlackAndSaturatedFramesGiveNoPoints) {
  EdgeDetector det;
  EdgeMap m;
  for (int v : {0, 255, 0, 255, 128}) {
    const cv::Mat img(480, 752, CV_8UC1, cv::Scalar(v));
    for (int i = 0; i < 3; ++i) {
      det.detect(img, m);
      EXPECT_EQ(m.points.size(), 0u);
      EXPECT_EQ(m.chains.size(), 0u);
      EXPECT_TRUE(std::isfinite(det.threshold()));
      EXPECT_GE(det.threshold(), det.params().min_threshold);
    }
  }
  // The controller recovers on a normal frame afterwards.
  const cv::Mat tex = toGray8(texture(752, 480, 40, 160), 2.0);
  for (int i = 0; i < 10; ++i) det.detect(tex, m);
  EXPECT_NEAR(det.stats().kept_points, det.stats().target_points, 0.1 * det.stats().target_points);
}

TEST(EdgeDetector, AnyImageSize) {
  EdgeDetector det;
  EdgeMap m;
  for (cv::Size s : {cv::Size(1, 1), cv::Size(2, 2), cv::Size(3, 3), cv::Size(7, 5),
                     cv::Size(1, 300), cv::Size(300, 1), cv::Size(641, 479), cv::Size(33, 17)}) {
    const cv::Mat img = toGray8(texture(s.width, s.height, 30, 200), 3.0);
    for (int i = 0; i < 2; ++i) {
      det.detect(img, m);
      EXPECT_EQ(m.width, s.width);
      EXPECT_EQ(m.height, s.height);
      checkInvariants(m);
    }
  }
  det.detect(cv::Mat(), m);
  EXPECT_EQ(m.points.size(), 0u);
  EXPECT_THROW(det.detect(cv::Mat(10, 10, CV_32F, cv::Scalar(0)), m), std::invalid_argument);
  // Non-continuous input (a ROI) works.
  const cv::Mat big = toGray8(texture(200, 200, 30, 200), 2.0);
  det.detect(big(cv::Rect(13, 7, 101, 77)), m);
  checkInvariants(m);
}

}  // namespace
}  // namespace twv
