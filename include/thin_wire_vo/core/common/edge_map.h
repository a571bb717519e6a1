// Edge map: the per-frame set of subpixel edge points ("keylines" in REBVO).
// Shared by every stage: edges fills position/gradient/links, mapping fills depth,
// wires fills the 3D label.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <vector>

namespace twv {

enum EdgeLabel : uint8_t { kLabelEdge = 0, kLabelWireCandidate = 1, kLabelWire = 2 };

struct EdgePoint {
  Eigen::Vector2f pos_px{0.f, 0.f};         // subpixel position in the (distorted) input image, px
  Eigen::Vector2f pos_undist_px{0.f, 0.f};  // same point on the ideal pinhole image, px
  Eigen::Vector2f grad{0.f, 0.f};  // gradient of the fine-scale image, grey/px (dark -> bright)
  float grad_norm = 0.f;           // |grad|, grey/px
  float dog = 0.f;                 // DoG value at the pixel centre (for the slope test)
  int prev = -1;                   // id of the previous linked point, -1 if none
  int next = -1;                   // id of the next linked point, -1 if none
  int chain = -1;                  // chain id, -1 if unlinked / filtered
  uint8_t label = kLabelEdge;
  bool filtered = false;  // removed by the small-component filter (kept for debug)
  // A thin line's centre point (ridge detector, edges/ridge_lines.h), not a DoG edge: grad is
  // the line's normal (sign: y >= 0) scaled to the edge gradient of a line of that contrast.
  bool centre_line = false;

  // Filled by the mapping stage.
  float inv_depth = std::numeric_limits<float>::quiet_NaN();        // 1/m (or 1/visual unit)
  float inv_depth_sigma = std::numeric_limits<float>::quiet_NaN();  // same unit as inv_depth
  int matches = 0;                                                  // consecutive frames matched
  int match_id = -1;  // id of the matched point in the previous edge map
};

struct EdgeChain {
  int id = -1;
  int first = -1;  // id of the first point (prev == -1 or loop start)
  int num_points = 0;
  float length_px = 0.f;  // arc length, px
  bool closed = false;    // loop
  bool wire_candidate = false;
  // Why the 2D wire label rejected it (debug dump and statistics): 0 candidate or not
  // examined, 1 too short, 2 too curved, 3 too few ridge partners (not thin).
  std::uint8_t wire_reject = 0;
  // Chains continuing each other end to end across a small gap (one wire broken by crossing
  // edges or faint stretches) are labelled as one: the id of the group's root chain, -1 alone.
  int wire_group = -1;
};

struct EdgeMap {
  int width = 0, height = 0;      // px
  double stamp = 0.0;             // s
  std::vector<EdgePoint> points;  // kept points first; filtered points (filtered=true) may follow
  std::vector<EdgeChain> chains;
  // width*height, id of the edge point at that pixel or -1. Filtered points are not indexed.
  std::vector<int> index;

  int at(int x, int y) const {
    if (x < 0 || y < 0 || x >= width || y >= height) return -1;
    return index[static_cast<size_t>(y) * width + x];
  }
  void clear() {
    points.clear();
    chains.clear();
    std::fill(index.begin(), index.end(), -1);
  }
};

}  // namespace twv
