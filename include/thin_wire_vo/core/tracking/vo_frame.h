// Per-frame data of the visual odometry: the edge map plus what tracking and mapping need
// on the ideal (undistorted) pinhole image: unit gradient directions and a multi-level
// index of the points. Header-only so that tracking and mapping share it without a link
// dependency between their libraries.
//
// Design choice (distortion): the VO works on undistorted point coordinates
// (EdgePoint::pos_undist_px) and builds its own index on the undistorted pixel grid from
// them, instead of undistorting the image before edge detection. Undistorting ~6000 points
// through a lookup table costs far less than remapping a full image (which would also blur
// the sub-pixel edges and need a second gradient pass), and the edge detector keeps
// working on the raw image it was tuned for.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "thin_wire_vo/core/common/edge_map.h"

namespace twv {

// Index of edge points on a pyramid of grids over the ideal image: level l has cells of
// 2^l x 2^l px and stores, per cell, the id of its strongest point (largest gradient
// norm). Coarse levels let the tracker search far with few look-ups.
class EdgeIndex {
 public:
  static constexpr int kMaxLevels = 5;

  // Rebuilds the index over `points` (filtered points are skipped). Cells touched by the
  // previous build are cleared, not the whole grid, so steady state costs O(points).
  void build(const std::vector<EdgePoint>& points, int width, int height, int levels) {
    levels = std::max(1, std::min(levels, kMaxLevels));
    if (width != width_ || height != height_ || levels != levels_) allocate(width, height, levels);
    for (int l = 0; l < levels_; ++l) {
      std::vector<int>& g = grid_[l];
      for (int c : touched_[l]) g[c] = -1;
      touched_[l].clear();
    }
    for (int i = 0; i < static_cast<int>(points.size()); ++i) {
      const EdgePoint& p = points[i];
      if (p.filtered) continue;
      const float x = p.pos_undist_px.x(), y = p.pos_undist_px.y();
      if (!(x >= 0.f && y >= 0.f && x < width_ && y < height_)) continue;
      const int ix = static_cast<int>(x), iy = static_cast<int>(y);
      for (int l = 0; l < levels_; ++l) {
        const int c = (iy >> l) * lw_[l] + (ix >> l);
        int& slot = grid_[l][c];
        if (slot < 0) {
          slot = i;
          touched_[l].push_back(c);
        } else if (points[slot].grad_norm < p.grad_norm) {
          slot = i;
        }
      }
    }
  }

  // Point id in the cell containing ideal pixel (x, y) at `level`, -1 if none / outside.
  int at(int level, float x_px, float y_px) const {
    if (!(x_px >= 0.f && y_px >= 0.f)) return -1;
    const int ix = static_cast<int>(x_px) >> level, iy = static_cast<int>(y_px) >> level;
    if (ix >= lw_[level] || iy >= lh_[level]) return -1;
    return grid_[level][iy * lw_[level] + ix];
  }
  int levels() const { return levels_; }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  void allocate(int width, int height, int levels) {
    width_ = width;
    height_ = height;
    levels_ = levels;
    for (int l = 0; l < kMaxLevels; ++l) {
      grid_[l].clear();
      touched_[l].clear();
      lw_[l] = lh_[l] = 0;
    }
    for (int l = 0; l < levels; ++l) {
      lw_[l] = (width + (1 << l) - 1) >> l;
      lh_[l] = (height + (1 << l) - 1) >> l;
      grid_[l].assign(static_cast<size_t>(lw_[l]) * lh_[l], -1);
      touched_[l].reserve(8192);
    }
  }

  int width_ = 0, height_ = 0, levels_ = 0;
  int lw_[kMaxLevels] = {0}, lh_[kMaxLevels] = {0};
  std::vector<int> grid_[kMaxLevels];
  std::vector<int> touched_[kMaxLevels];
};

struct VoFrame {
  double stamp = 0.0;  // s
  EdgeMap edges;       // points carry pos_undist_px; mapping fills inv_depth/sigma/matches
  // Unit gradient direction of each point on the ideal image (same order as edges.points).
  std::vector<Eigen::Vector2f> normal;
  EdgeIndex index;
  bool has_depth = false;  // inverse depths initialised (prior or estimated)

  int numPoints() const { return static_cast<int>(edges.points.size()); }

  // Normals from the raw gradients (exact when the camera has no distortion). The pipeline
  // instead maps the gradients through the undistortion Jacobian.
  void normalsFromGradient() {
    normal.resize(edges.points.size());
    for (size_t i = 0; i < edges.points.size(); ++i) {
      const Eigen::Vector2f& g = edges.points[i].grad;
      const float n = g.norm();
      normal[i] = n > 0.f ? Eigen::Vector2f(g / n) : Eigen::Vector2f(1.f, 0.f);
    }
  }
  void buildIndex(int levels) { index.build(edges.points, edges.width, edges.height, levels); }
};

}  // namespace twv
