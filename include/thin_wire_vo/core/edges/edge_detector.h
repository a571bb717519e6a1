// Edge extraction stage: DoG zero crossings with subpixel positions, automatic threshold,
// tangent-direction linking, small-component filtering and the 2D wire-candidate label.
//
// Output layout (EdgeMap): kept points first, grouped by chain — the points of chain c are
// stored contiguously in link order, ids chains[c].first .. chains[c].first+num_points-1
// (for a closed chain, the last one links back to the first). Filtered points follow: the
// above-threshold points of chains removed by the small-component filter (filtered=true,
// chain=-1, prev=next=-1, not in EdgeMap::index). A kept point without links is a chain
// of one point (only possible when min_chain_length <= 1).
//
// Threshold: points above it are "strong"; with hysteresis_ratio < 1, weaker points down
// to ratio x threshold are added where linking reaches them from a strong point, and a
// chain is kept only if it holds a strong point. The controller holds the number of kept
// points near target_points (scaled with image area).
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "thin_wire_vo/core/common/edge_map.h"
#include "thin_wire_vo/core/edges/fixed_blur.h"
#include "thin_wire_vo/core/edges/ridge_lines.h"

namespace twv {

struct EdgeParams {
  double sigma0 = 1.0;  // px, fine Gaussian (gradient is taken on this scale)
  double sigma1 = 1.6;  // px, coarse Gaussian of the DoG
  // Points kept after filtering that the threshold controller aims for at 752x480 (scaled
  // by image area). More points constrain the tracked translation better: suite seeds 1-4,
  // 6000 / 9000 / 12000 / 15000 points: Sim(3) ATE 2.8 / 2.3 / 2.0 / 1.8 %, walking scale
  // error 13 / 11 / 8 / 8 %, for 3.6 / 5.1 / 6.7 / 8.0 ms per frame in all.
  int target_points = 12000;
  double initial_threshold = 8.0;  // grey/px, starting gradient-norm threshold
  double min_threshold = 1.0;      // grey/px, controller lower bound
  double max_threshold = 200.0;    // grey/px, controller upper bound
  double controller_gain = 0.5;    // 0..1, fraction of the log-error corrected per frame
  // Min DoG slope across the edge relative to the gradient norm (rejects flat crossings).
  double dog_slope_ratio = 0.05;
  // Weak points, down to this fraction of the threshold, are kept when their chain holds a
  // point above the threshold (hysteresis, as in Canny); 1 = off.
  double hysteresis_ratio = 0.5;
  double max_link_distance = 3.0;    // px, search range along the tangent when linking
  double link_max_angle_deg = 30.0;  // deg, max gradient-direction difference of linked points
  int min_chain_length = 10;         // points; shorter chains are removed
  // 2D wire-candidate label
  double wire_min_length_px = 40.0;       // px, minimal chain arc length
  double wire_max_curvature = 0.05;       // 1/px, max mean absolute curvature
  double wire_max_ridge_width_px = 10.0;  // px, max distance to the opposite-polarity partner edge
  double wire_min_pair_fraction = 0.6;    // fraction of chain points that need a partner
  // Chains continuing each other across a gap of at most this (px; 0 = off) are labelled as
  // one wire candidate: direction change at most wire_join_max_angle_deg, the next chain's
  // end at most wire_join_max_offset_px off the line, same gradient polarity.
  double wire_join_gap_px = 12.0;
  double wire_join_max_angle_deg = 20.0;
  double wire_join_max_offset_px = 2.0;
  // Thin-line centres (edges/ridge_lines.h) whose second derivative across the line is at
  // least this (grey/px^2; 0.25-0.4 x the line's contrast) and that link into chains at least
  // wire_ridge_min_length_px long and within wire_max_curvature are added as wire candidates,
  // where no candidate edge already lies on them: wires too faint for the edge threshold.
  // Only the wire stage uses them (tracking, the scale vote and the ground plane do not).
  // 0 = off, the default. With 3.0 and 80 px (session 14, with the then 5 s limit of
  // wires/max_alert_start_ttc_s), suite seeds 1-6: wires alerted 39 -> 42 of 48, >= 2 s
  // ahead 28 -> 30, false-alert events 32 -> 50, median distance bias
  // -1 -> -9 %; held out 7-10: alerted 25 -> 27 of 32, >= 2 s 14 -> 16, false alerts
  // 18 -> 26, distance error 12.7 -> 9.5 %. More recall for more false alarms: not yet a
  // default. Cost 2-3 ms per 752x480 frame.
  double wire_ridge_min_curvature = 0.0;
  double wire_ridge_min_anisotropy = 3.0;  // min |lambda1 / lambda2| of the Hessian (a line)
  double wire_ridge_min_length_px = 80.0;  // px, min arc length of a thin-line centre chain

  template <class V>
  void visit(V& v) {
    v("sigma0", sigma0, "px, fine Gaussian sigma; the gradient is taken on this scale");
    v("sigma1", sigma1, "px, coarse Gaussian sigma of the difference of Gaussians");
    v("target_points", target_points,
      "edge points kept after filtering that the threshold controller holds (at 752x480; scaled "
      "with image area)");
    v("initial_threshold", initial_threshold, "grey/px, starting gradient-norm threshold");
    v("min_threshold", min_threshold, "grey/px, lower bound of the automatic threshold");
    v("max_threshold", max_threshold, "grey/px, upper bound of the automatic threshold");
    v("controller_gain", controller_gain,
      "0..1, fraction of the log point-count error corrected per frame");
    v("dog_slope_ratio", dog_slope_ratio,
      "minimal DoG slope across the edge relative to the gradient norm");
    v("hysteresis_ratio", hysteresis_ratio,
      "0..1, points down to this x the threshold are kept if their chain holds a point above it "
      "(1 = off)");
    v("max_link_distance", max_link_distance,
      "px, search range along the edge tangent when linking");
    v("link_max_angle_deg", link_max_angle_deg,
      "deg, max gradient-direction difference of linked points");
    v("min_chain_length", min_chain_length,
      "points; chains shorter than this are removed (small-component filter)");
    v("wire_min_length_px", wire_min_length_px, "px, minimal arc length of a 2D wire candidate");
    v("wire_max_curvature", wire_max_curvature,
      "1/px, max mean absolute curvature of a wire candidate");
    v("wire_max_ridge_width_px", wire_max_ridge_width_px,
      "px, max width of a wire ridge (distance to the opposite-polarity edge)");
    v("wire_min_pair_fraction", wire_min_pair_fraction,
      "fraction of a candidate's points that must have an opposite-polarity partner");
    v("wire_join_gap_px", wire_join_gap_px,
      "px, chains continuing each other end to end across a gap up to this are tested as one "
      "wire candidate (a wire broken by crossing edges or faint stretches; 0 = off)");
    v("wire_join_max_angle_deg", wire_join_max_angle_deg,
      "deg, max direction change between joined chains (and of the gap against them)");
    v("wire_join_max_offset_px", wire_join_max_offset_px,
      "px, max offset of the next chain's end from the line of the previous chain's end");
    v("wire_ridge_min_curvature", wire_ridge_min_curvature,
      "grey/px^2, min second derivative across a thin line whose centre chain is added as a wire "
      "candidate (wires too faint for the edge threshold; 0 = off)");
    v("wire_ridge_min_anisotropy", wire_ridge_min_anisotropy,
      "min ratio of the Hessian's eigenvalues at a thin-line centre point (line, not blob)");
    v("wire_ridge_min_length_px", wire_ridge_min_length_px,
      "px, min arc length of a thin-line centre chain added as a wire candidate");
  }
};

struct EdgeStats {
  int prefiltered = 0;    // pixels passing the vectorised prefilter (evaluated exactly)
  int candidates = 0;     // zero crossings passing the slope test above the histogram floor
  int raw_points = 0;     // above the threshold, before filtering (what the controller holds)
  int weak_points = 0;    // in [hysteresis_ratio x threshold, threshold) reached by linking
  int target_points = 0;  // controller target for this image size
  int kept_points = 0;    // after small-component filtering
  int chains = 0;
  int wire_candidate_chains = 0;
  int wire_candidate_points = 0;
  int ridge_chains = 0;         // thin-line centre chains added as wire candidates (included above)
  int ridge_points = 0;         // their points (kept points, not counted in kept_points)
  double threshold = 0.0;       // grey/px, threshold used on this frame
  double next_threshold = 0.0;  // grey/px, threshold chosen for the next frame
  double dog_ms = 0, detect_ms = 0, link_ms = 0, label_ms = 0, ridge_ms = 0, total_ms = 0;  // ms
};

class EdgeDetector {
 public:
  explicit EdgeDetector(const EdgeParams& params = EdgeParams());

  // gray: CV_8UC1 of any size (an empty image gives an empty map; another type throws
  // std::invalid_argument). Fills `out` (buffers reused: no heap allocation in steady
  // state for a constant image size). Thread-compatible, not thread-safe.
  void detect(const cv::Mat& gray, EdgeMap& out);

  const EdgeStats& stats() const { return stats_; }
  double threshold() const { return threshold_; }
  void resetController() { threshold_ = params_.initial_threshold; }
  const EdgeParams& params() const { return params_; }

 private:
  struct Candidate {
    float x, y;    // subpixel position, px
    float nx, ny;  // unit gradient direction
    float gx, gy;  // gradient, grey/px
    float norm;    // grey/px
    float dog;     // DoG at the pixel centre
    int pix;       // linear pixel index
    bool strong;   // above the threshold (not only the hysteresis one)
  };

  void smooth(const cv::Mat& gray);
  void findZeroCrossings(int width, int height);
  void updateController();
  int scanIdAt(int x, int y) const;
  int rawId(int sid);
  int pointAt(int x, int y);
  void link(int width);
  void buildChainsAndFilter(EdgeMap& out);
  void labelWires(EdgeMap& out);
  void joinWireChains(const EdgeMap& out);  // fills join_root_
  bool hasRidgePartner(const EdgeMap& m, int i, float cos_max, float max_width) const;
  void addRidgeChains(EdgeMap& out);

  EdgeParams params_;
  EdgeStats stats_;
  double threshold_;
  float hist_lo_ = 0.f;  // grey/px, gradient norm of the first controller histogram bin

  // Work buffers, reused across frames.
  edges_internal::FixedKernel k0_, k1_;
  edges_internal::DualBlur blur_;
  cv::Mat g0_, dog_;            // CV_16SC1, kBlurScale units per grey level
  std::vector<int> join_root_;  // per chain: union-find parent of the wire-candidate joins
  struct ChainEnd {
    // End point, unit outward direction, gradient a few points inside (where a fading
    // edge has not curled yet).
    Eigen::Vector2f pos, out_dir, grad;
    int chain;
  };
  std::vector<ChainEnd> ends_;
  std::vector<int> end_best_;                             // per end: the end it joins best, -1 none
  std::vector<int> join_cells_, join_order_, join_fill_;  // grid of ends (counting sort)
  std::vector<int> group_next_, group_last_;              // members of each joined group
  std::vector<uint8_t> flags_;  // prefilter result of two rows (flag_stride_ bytes each)
  int flag_stride_ = 0;
  bool use_avx2_ = false, use_avx512_ = false;  // batched zero-crossing test: AVX2 / AVX-512
  std::vector<float> zc_buf_;                   // zero-crossing batch (structure of arrays)
  std::vector<uint8_t> zc_ok_;                  // batch results, 1 bit per pixel
  std::vector<int> zc_x_;                       // batch pixel columns
  // Accepted points (strong and weak) in raster order, by scan id (sized for at least the
  // points of the frame: only the first ones are valid).
  std::vector<Candidate> scan_;
  std::vector<int> raw_of_scan_;  // per scan id: raw id, -1 for a weak point not reached
  int scan_count_ = 0;            // accepted points of the frame
  int raw_n_ = 0;                 // raw ids used (while linking)
  // 1 bit per pixel, rows of bit_words_: accepted point (until the chains are built), then
  // kept point (for the wire label).
  std::vector<uint64_t> point_bits_;
  std::vector<int> word_base_;  // per bit-map word: scan id of its first point
  int bit_words_ = 0;
  std::vector<int> work_;        // linker work list (raw ids)
  std::vector<uint8_t> queued_;  // per raw point: in the work list
  std::vector<int> raw_sid_;     // raw id -> scan id: strong points in raster order, then weak
                                 // ones as linking reaches them
  int raw_height_ = 0;
  std::vector<int> fwd_, bwd_;    // link search results per raw point
  std::vector<int> next_, prev_;  // mutual links per raw point
  std::vector<int> chain_of_;     // per raw point: visited by the chain walk
  std::vector<int> new_id_;       // raw id -> output id
  std::vector<uint32_t> hist_;    // gradient-norm histogram of candidates (log bins)
  RidgeLineDetector ridge_;
  std::vector<EdgePoint> tail_;  // filtered points, moved behind the added ridge chains
};

}  // namespace twv
