// Edge mapping after REBVO (Tarrio & Pedre 2015; thesis 3.3.3): per-point inverse-depth
// Kalman filter. Each new edge point is matched to the previous edge map by a search along
// its epipolar line (new -> old) limited by its predicted inverse depth +- uncertainty;
// the matched old point's depth is propagated through the motion and fused with the new
// triangulation; depths are then regularised along the linked chains without crossing
// depth discontinuities.
//
// Inverse depth rho is per point in the frame that owns the EdgeMap, in 1/visual-unit
// (EdgePoint::inv_depth / inv_depth_sigma / matches / match_id).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/tracking/vo_frame.h"

namespace twv {

struct MappingParams {
  double init_inv_depth =
      0.25;  // 1/unit, inverse-depth prior of a fresh map (sets the visual scale)
  double init_sigma_rel = 1.0;  // prior sigma of a fresh map, relative to its inverse depth
  double new_point_sigma_rel =
      1.0;  // sigma of unmatched points without a nearby prior, relative to the median
  double search_sigmas = 2.5;          // epipolar search covers predicted rho +- this x sigma
  double max_search_px = 40.0;         // px, longest epipolar search segment
  double search_margin_px = 1.5;       // px, search extension beyond both ends (motion error)
  double search_step_px = 0.7;         // px, sampling step along the epipolar line
  double max_grad_angle_deg = 40.0;    // deg, gradient-direction compatibility of a match
  double max_grad_ratio = 2.5;         // max gradient-norm ratio of a match (either way)
  double localization_sigma_px = 0.5;  // px, edge localisation error along the gradient
  double min_epipolar_cos =
      0.2;                   // |cos| between epipolar line and gradient below this: no depth update
  double gate_sigmas = 3.0;  // innovation gate of the Kalman update, sigmas
  double process_noise_rel = 0.01;  // inverse-depth noise added per frame, relative to rho
  // Scale consistency of the observations: every depth observation of a frame scales with
  // the tracked |t| (an error e in |t| moves all of them by -e rho), so the weighted median
  // of log(rho_obs / rho_prior) over converged points estimates that error, and the frame is
  // mapped again with the translation corrected by it (propagation and observations). The
  // map then keeps its own scale instead of taking each frame's tracked translation error.
  // On by default since session 9, with _pose and imu/gyro_prior_gain 10: on 160 suite
  // walks (seeds 1-20) metric scale error (wscale) 15.6 -> 13.0 % (random drift -25 % on 1-10),
  // ground camera-height error 0.94 -> 0.53 m, distance error 19.7 -> 18.6 %, false-alert
  // events 140 -> 128, hazard wires alerted 92 -> 88, >= 2 s ahead 46 -> 43 (per-walk wire
  // results flip both ways: within their noise). Sim(3) ATE 2.66 -> 2.91 % (seeds 1-10).
  bool scale_consistency = true;
  double scale_consistency_max_rel_sigma = 0.1;  // prior sigma/rho of points that vote
  int scale_consistency_min_points = 30;         // fewer voters -> no correction
  double scale_consistency_max_log = 0.3;        // |log ratio| beyond this -> no correction
  // Also correct the tracked translation by the same factor (pose output and motion model).
  bool scale_consistency_pose = true;
  double min_inv_depth = 1e-3;  // 1/unit, lower clamp of inverse depth (far limit)
  double max_inv_depth = 10.0;  // 1/unit, upper clamp of inverse depth (near limit)
  double warp_prior_radius_px =
      2.0;  // px, search radius (along the gradient) for a forward-warped depth prior
  bool regularize = true;  // smooth inverse depth along linked chains
  double reg_max_angle_deg =
      30.0;  // deg, neighbours with more gradient-direction difference are not averaged
  double reg_gate_sigmas = 2.0;  // neighbours whose depths differ by more sigmas are not averaged
  bool ground_prior = true;  // fresh depths from the ground plane below the camera (see setGround)
  double ground_prior_sigma_rel =
      0.5;  // sigma of a ground-prior depth, relative to its inverse depth
  double ground_prior_max_depth_heights =
      3.0;  // fresh-map depth of points not on a nearer ground, in camera heights

  template <class V>
  void visit(V& v) {
    v("init_inv_depth", init_inv_depth,
      "1/unit, inverse-depth prior of a fresh map (fixes the monocular scale at start)");
    v("init_sigma_rel", init_sigma_rel,
      "sigma of the prior of a fresh map, relative to its inverse depth");
    v("new_point_sigma_rel", new_point_sigma_rel,
      "sigma of new unmatched points without nearby prior, relative to the map median inverse "
      "depth");
    v("search_sigmas", search_sigmas,
      "epipolar search covers the predicted inverse depth +- this many sigmas");
    v("max_search_px", max_search_px, "px, maximal length of the epipolar search segment");
    v("search_margin_px", search_margin_px,
      "px, extension of the epipolar search beyond both ends (motion error)");
    v("search_step_px", search_step_px, "px, sampling step along the epipolar line");
    v("max_grad_angle_deg", max_grad_angle_deg,
      "deg, max gradient-direction difference of a mapping match");
    v("max_grad_ratio", max_grad_ratio,
      "max ratio of the gradient norms of a mapping match (either way)");
    v("localization_sigma_px", localization_sigma_px,
      "px, edge localisation error along the gradient (measurement noise)");
    v("min_epipolar_cos", min_epipolar_cos,
      "|cos| of the angle between epipolar line and gradient below which a match gives no depth");
    v("gate_sigmas", gate_sigmas, "innovation gate of the inverse-depth Kalman update, in sigmas");
    v("process_noise_rel", process_noise_rel,
      "inverse-depth process noise per frame, relative to the inverse depth");
    v("scale_consistency", scale_consistency,
      "estimate the tracked translation's length error from the weighted median ratio of the "
      "depth observations to their converged priors, and map with the corrected translation (the "
      "map keeps its scale)");
    v("scale_consistency_max_rel_sigma", scale_consistency_max_rel_sigma,
      "prior sigma relative to the inverse depth below which a point votes on the observations' "
      "scale");
    v("scale_consistency_min_points", scale_consistency_min_points,
      "points needed to estimate the observations' scale");
    v("scale_consistency_max_log", scale_consistency_max_log,
      "|log| of an estimated observation scale beyond which it is not applied");
    v("scale_consistency_pose", scale_consistency_pose,
      "with scale_consistency, multiply the tracked translation by the estimated observation "
      "scale (the map's view of the tracked |t| error) for the pose and the motion model");
    v("min_inv_depth", min_inv_depth, "1/unit, lower clamp of inverse depth (farthest depth)");
    v("max_inv_depth", max_inv_depth, "1/unit, upper clamp of inverse depth (nearest depth)");
    v("warp_prior_radius_px", warp_prior_radius_px,
      "px, radius along the gradient for a forward-warped depth prior");
    v("regularize", regularize,
      "smooth inverse depth along linked chains (never across discontinuities)");
    v("reg_max_angle_deg", reg_max_angle_deg,
      "deg, chain neighbours with larger gradient-direction difference are not averaged");
    v("reg_gate_sigmas", reg_gate_sigmas,
      "chain neighbours whose inverse depths differ by more sigmas are not averaged");
    v("ground_prior", ground_prior,
      "prior depth of a fresh map and of new points from the ground plane (camera height below, "
      "gravity or level camera), instead of one constant");
    v("ground_prior_sigma_rel", ground_prior_sigma_rel,
      "sigma of a fresh-map depth taken from the ground plane, relative to its inverse depth "
      "(points nearer than the ground are within it)");
    v("ground_prior_max_depth_heights", ground_prior_max_depth_heights,
      "fresh-map prior depth of points whose ray meets no ground nearer (walls, objects, rays "
      "above the horizon), in camera heights");
  }
};

struct MappingStats {
  int points = 0;                 // kept points of the new frame
  int matched = 0;                // found an epipolar match
  int updated = 0;                // of which Kalman-updated with a depth observation
  int inconsistent = 0;           // match rejected by the innovation gate
  int warp_prior = 0;             // unmatched, initialised from a forward-warped neighbour
  int fresh = 0;                  // unmatched, wide prior
  int regularized = 0;            // points smoothed along their chain
  double median_inv_depth = 0.0;  // 1/unit, of the new map
  // scale_consistency: the factor the tracked |t| was short by against the converged map
  // (the frame was mapped with the translation multiplied by it); 1 = not applied.
  double obs_scale = 1.0;
  int scale_voters = 0;  // points that estimated it
};

class DepthMapper {
 public:
  explicit DepthMapper(const MappingParams& params = MappingParams());

  // Fresh map: every kept point gets inverse depth `inv_depth` with sigma
  // init_sigma_rel * inv_depth, matches = 0.
  void initialize(double inv_depth, VoFrame* f) const;

  // Ground-plane prior (params.ground_prior): the unit "down" direction in the camera
  // frame of the map that the next initializeGround()/update() starts from (the fresh
  // frame, or `prev` of update), and the camera height above the ground in map units.
  // Without it (or height <= 0) priors are the constant / median inverse depth.
  void setGround(const Eigen::Vector3d& down_cam, double height_units);
  void clearGround() { ground_valid_ = false; }
  // Inverse depth of the ground plane along normalised ray (x, y, 1) of a camera with
  // unit down direction `down` at height h (a lower bound of the point's inverse depth);
  // <= 0 for rays at or above the horizon.
  double groundInvDepth(const Eigen::Vector3d& ray, const Eigen::Vector3d& down, double h) const;
  // Fresh map from the ground prior: below-horizon rays at the ground, others at the cap,
  // then scaled so that the median is `median_inv_depth` if that is > 0 (scale kept), else
  // left in the units of the height. Sigma init_sigma_rel x rho. Falls back to
  // initialize(median_inv_depth) without a ground (returns 0). Returns the camera height
  // in the map's units (the set height, or what the median scaling made of it); the
  // ground is set to that height.
  double initializeGround(const CameraModel& cam, double median_inv_depth, VoFrame* f);

  // Depth of `cur` from `prev` (with depth) and the tracked motion T_cur_prev. cam: ideal
  // pinhole intrinsics. Sets cur->has_depth.
  // correct_scale false: take T_cur_prev as exact even with scale_consistency (e.g. a
  // ground-truth motion given for diagnostics).
  void update(const VoFrame& prev, const Eigen::Isometry3d& T_cur_prev, const CameraModel& cam,
              VoFrame* cur, MappingStats* stats, bool correct_scale = true);

  // Smooths inverse depth along linked chains (part of update when params.regularize).
  int regularize(VoFrame* f);

  // Median inverse depth of the points with at least min_matches (all valid points if
  // fewer than 20 qualify); 0 if none.
  static double medianInvDepth(const VoFrame& f, int min_matches);

  const MappingParams& params() const { return params_; }

 private:
  MappingParams params_;
  double cos_match_ = 0.0, cos_reg_ = 0.0;
  // Buffers reused across frames.
  std::vector<float> prop_rho_, prop_sigma_;
  // Deferred depth observations of the new points (scale_consistency).
  struct Obs {
    enum Kind { kObserved, kMatched, kWarp };  // depth observation / match without / warp prior
    int i;                                     // point of the new frame
    Kind kind;
    int j;                    // old point: the match, or the forward-warped neighbour
    double rho_obs, sig_obs;  // kObserved: the observation (uncorrected)
    int matches;              // match count with this match
  };
  std::vector<Obs> obs_;
  std::vector<std::pair<double, double>> votes_;  // (log ratio, weight)
  std::vector<int> warp_grid_, warp_touched_;
  std::vector<float> reg_rho_;
  int grid_w_ = 0, grid_h_ = 0;
  bool ground_valid_ = false;
  Eigen::Vector3d ground_down_ = Eigen::Vector3d::UnitY();
  double ground_height_ = 0.0;
};

}  // namespace twv
