// Thin-line (ridge) detector: the wire candidates too faint for the edge threshold.
//
// A wire thinner than a pixel images as a 1-px line. On the fine-scale image (sigma0 = 1 px)
// its two DoG zero crossings have a gradient of only ~0.23 x its contrast, so a wire 10 grey
// levels darker than a facade falls below the threshold the controller sets for a textured
// scene (typically 5-8 grey/px), while the line's second derivative across it is 0.25-0.4 x
// its contrast (depending on the optics' blur) and its first derivative vanishes on its centre
// line. Line centre points are
// found after Steger (1998, "An unbiased detector of curvilinear structures"): the Hessian's
// dominant eigenvalue is large and of one sign, the other one small (a line, not a blob), and
// the zero of the first derivative along the eigenvector lies inside the pixel (a step edge
// has its second-derivative extrema ~sigma0 beside the edge, where the first derivative is
// not zero, so it gives no line points). Centre points are linked along the line; long,
// straight chains are kept.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace twv {

struct RidgeParams {
  float min_curvature = 2.f;        // grey/px^2, min |second derivative| across the line
  float min_anisotropy = 3.f;       // min |lambda1| / |lambda2| (line, not blob or corner)
  float link_max_angle_deg = 30.f;  // deg, max normal-direction change between linked points
  float min_length_px = 40.f;       // px, min arc length of a kept chain
  float max_curvature = 0.05f;      // 1/px, max mean absolute turning of the line per px
  int border_px = 2;                // px, no points nearer the image border
};

struct RidgePoint {
  Eigen::Vector2f pos_px;  // subpixel centre of the line, px
  Eigen::Vector2f normal;  // unit normal of the line, sign fixed: y >= 0 (x > 0 when y = 0)
  float strength;          // grey/px^2, |second derivative| across the line
  int8_t polarity;         // +1 dark line on a brighter background, -1 bright line
};

struct RidgeChain {
  int first = 0;       // index of the first point in RidgeLineDetector::points()
  int num_points = 0;  // points first .. first+num_points-1, in link order
  float length_px = 0.f;
};

class RidgeLineDetector {
 public:
  // g0: CV_16SC1 fine-scale image at `scale` units per grey level. Finds the line points and
  // the kept chains (points of the kept chains only, grouped by chain). Buffers are reused.
  void detect(const cv::Mat& g0, float scale, const RidgeParams& params);

  const std::vector<RidgePoint>& points() const { return chain_points_; }
  const std::vector<RidgeChain>& chains() const { return chains_; }

 private:
  std::vector<RidgePoint> pts_;       // all line points, raster order
  std::vector<int> at_;               // per pixel: index into pts_, -1 none
  std::vector<int> link_a_, link_b_;  // per point: up to two mutual links, -1 none
  std::vector<int> fwd_, bwd_;        // per point: best neighbour ahead / behind
  std::vector<uint8_t> visited_;
  std::vector<int> walk_;
  std::vector<RidgePoint> chain_points_;  // output
  std::vector<RidgeChain> chains_;        // output
};

}  // namespace twv
