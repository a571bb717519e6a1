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
#include <cstdint>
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
      for (int c : touched_[l]) {
        g[c] = -1;
        bits_[l][c >> 6] = 0;  // a whole word: every cell in it was cleared or empty
      }
      touched_[l].clear();
    }
    for (int i = 0; i < static_cast<int>(points.size()); ++i) {
      const EdgePoint& p = points[i];
      if (p.filtered) continue;
      // Pixel centres are at integer coordinates: a point belongs to the pixel whose
      // centre is nearest (cell of pixel i = [i - 0.5, i + 0.5)), so that the points of a
      // thinned edge (one per pixel, sub-pixel offsets up to +-0.5 px around the centre)
      // land in distinct, 8-connected cells.
      const float x = p.pos_undist_px.x() + 0.5f, y = p.pos_undist_px.y() + 0.5f;
      if (!(x >= 0.f && y >= 0.f && x < width_ && y < height_)) continue;
      const int ix = static_cast<int>(x), iy = static_cast<int>(y);
      for (int l = 0; l < levels_; ++l) {
        const int c = (iy >> l) * lw_[l] + (ix >> l);
        int& slot = grid_[l][c];
        if (slot < 0) {
          slot = i;
          bits_[l][c >> 6] |= 1ull << (c & 63);
          touched_[l].push_back(c);
        } else if (points[slot].centre_line != p.centre_line
                       ? points[slot].centre_line
                       : points[slot].grad_norm < p.grad_norm) {
          slot = i;  // the strongest, and a DoG edge point before a thin line's centre
        }
      }
    }
  }

  // Point id in the cell containing ideal pixel (x, y) at `level`, -1 if none / outside
  // (level 0: the pixel whose centre is nearest to (x, y)).
  int at(int level, float x_px, float y_px) const {
    x_px += 0.5f;  // nearest pixel centre (see build)
    y_px += 0.5f;
    if (!(x_px >= 0.f && y_px >= 0.f)) return -1;
    const int ix = static_cast<int>(x_px) >> level, iy = static_cast<int>(y_px) >> level;
    if (ix >= lw_[level] || iy >= lh_[level]) return -1;
    const int c = iy * lw_[level] + ix;
    // Most cells are empty: the occupancy bits (a small array that stays in cache) spare
    // the load from the large id grid, a cache miss, for them.
    if (!((bits_[level][c >> 6] >> (c & 63)) & 1)) return -1;
    return grid_[level][c];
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
      bits_[l].clear();
      touched_[l].clear();
      lw_[l] = lh_[l] = 0;
    }
    for (int l = 0; l < levels; ++l) {
      lw_[l] = (width + (1 << l) - 1) >> l;
      lh_[l] = (height + (1 << l) - 1) >> l;
      grid_[l].assign(static_cast<size_t>(lw_[l]) * lh_[l], -1);
      bits_[l].assign((static_cast<size_t>(lw_[l]) * lh_[l] + 63) / 64, 0);
      touched_[l].reserve(8192);
    }
  }

  int width_ = 0, height_ = 0, levels_ = 0;
  int lw_[kMaxLevels] = {0}, lh_[kMaxLevels] = {0};
  std::vector<int> grid_[kMaxLevels];
  std::vector<uint64_t> bits_[kMaxLevels];  // 1 bit per cell: occupied (grid_ >= 0)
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

// Nearest compatible edge of `f` from ideal pixel (x, y) along the unit direction n, at
// pyramid `level`, within range_cells cells either side, searching outward. Compatible:
// gradient directions within acos(cos_min) and gradient norms within a factor `ratio`.
// Returns the point id or -1.
inline int searchAlongNormal(const VoFrame& f, int level, float x, float y,
                             const Eigen::Vector2f& n, float grad_norm, int range_cells,
                             float cos_min, float ratio) {
  const float cell = static_cast<float>(1 << level);
  int last = -2;
  for (int a = 0; a <= range_cells; ++a) {
    for (int sgn = (a == 0 ? 1 : -1); sgn <= 1; sgn += 2) {
      const float d = sgn * a * cell;
      const int id = f.index.at(level, x + d * n.x(), y + d * n.y());
      if (id < 0 || id == last) continue;
      last = id;
      if (f.edges.points[id].centre_line) continue;  // for the wire stage only
      if (f.normal[id].dot(n) < cos_min) continue;
      const float gn = f.edges.points[id].grad_norm;
      if (gn > ratio * grad_norm || grad_norm > ratio * gn) continue;
      return id;
    }
  }
  return -1;
}

}  // namespace twv
