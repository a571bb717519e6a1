// Edge tracking after REBVO (Tarrio & Pedre 2015; thesis 3.3.2): estimates the SE(3)
// motion T_cur_prev that maps the previous frame's edge points (with inverse depth) onto
// the new frame's edges by minimising the robust distance, measured along the matched
// edge's gradient, between each warped old point and the new edge found by a 1D search
// along the old point's gradient. Levenberg-Marquardt on the 6-DoF twist, re-matching at
// every step; coarse-to-fine over the EdgeIndex pyramid so that large motions are caught.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/tracking/motion.h"
#include "thin_wire_vo/core/tracking/vo_frame.h"

namespace twv {

struct TrackingParams {
  int max_points = 1200;         // points used at the finest level (budget)
  int coarse_max_points = 500;   // points used at the coarse levels
  int pyramid_levels = 3;        // index levels: cells of 1, 2, 4 ... px
  double search_range_px = 4.0;  // px, search range along the gradient at the finest level
  int coarse_search_cells = 10;  // cells, search range at the coarse levels
  int fine_iterations = 6;       // match / LM rounds at the finest level
  int coarse_iterations = 6;     // match / LM rounds per coarse level
  int inner_iterations = 3;      // LM iterations per round (matches held fixed)
  double huber_px = 1.0;  // px, Huber threshold at the finest level (x cell size on coarse levels)
  double localization_sigma_px = 0.5;  // px, edge localisation error (weighting)
  double max_grad_angle_deg = 40.0;    // deg, max gradient-direction difference of a match
  double max_grad_ratio = 2.5;         // max ratio of gradient norms of a match (either way)
  double min_track_sigma_ratio =
      4.0;               // use only points whose inv-depth sigma <= this x the best-quartile sigma
  int min_matches = 40;  // fewer inlier matches -> tracking lost
  double min_quality = 0.15;         // quality (inlier fraction of used points) below -> lost
  double max_rotation_rad = 0.6;     // rad, larger estimated inter-frame rotation -> lost
  double max_translation_rel = 0.6;  // |t| x median inverse depth above this -> lost (diverged)
  double image_margin_px = 2.0;      // px, warped points closer to the border are not matched
  bool marginal_depth_likelihood =
      false;  // residual variance from depth sigma at the current estimate (+ log term)
  double translation_prior_sigma_rel =
      0.0;  // sigma of the translation around the guess, x median depth (0 = off)
  // Errors-in-variables correction of the translation (0 = off, 1 = full; applied only with
  // a gyro rotation prior). The map's inverse depths are noisy regressors of the
  // translation: least squares shrinks |t| by about sigma^2 / rho^2 of the points used,
  // every frame, and the depths then triangulated from the short |t| shrink the map the
  // same way, so the VO's scale drifts steadily (on the synthetic suite the metric scale of
  // the map grew ~3 %/s while walking). The corrected cost subtracts the expected excess,
  // 1/2 sum w sigma^2 (d u_n / d rho)^2 / s^2, so that its minimum is unbiased (a corrected
  // score, as in measurement-error regression). The filter's sigmas are conservative
  // (process noise, gating): the full correction reverses the drift (-4 %/s on seeds 1-4),
  // 0.3 leaves +1.0 / -0.8 %/s on seeds 1 2 / 3 4 (was +2.7 / +0.7 %/s).
  double depth_noise_correction = 0.3;

  template <class V>
  void visit(V& v) {
    v("max_points", max_points,
      "points used by tracking at the finest level (budget, best-constrained first)");
    v("coarse_max_points", coarse_max_points,
      "points used by tracking at the coarse pyramid levels");
    v("pyramid_levels", pyramid_levels,
      "levels of the edge index pyramid (cells of 1, 2, 4, ... px); 1 = no coarse-to-fine");
    v("search_range_px", search_range_px,
      "px, match search range along the gradient at the finest level");
    v("coarse_search_cells", coarse_search_cells,
      "cells, match search range at the coarse levels (x cell size in px)");
    v("fine_iterations", fine_iterations,
      "match-then-optimise rounds at the finest level (re-matching along the gradient each round)");
    v("coarse_iterations", coarse_iterations,
      "match-then-optimise rounds per coarse pyramid level");
    v("inner_iterations", inner_iterations,
      "Levenberg-Marquardt iterations per round, with the matches held fixed");
    v("huber_px", huber_px,
      "px, Huber threshold of the residual at the finest level (scaled by the cell size)");
    v("localization_sigma_px", localization_sigma_px,
      "px, edge localisation error used to weight residuals");
    v("max_grad_angle_deg", max_grad_angle_deg,
      "deg, max gradient-direction difference of a tracking match");
    v("max_grad_ratio", max_grad_ratio,
      "max ratio of the gradient norms of a tracking match (either way)");
    v("min_track_sigma_ratio", min_track_sigma_ratio,
      "points with inverse-depth sigma above this x the best-quartile sigma are not used");
    v("min_matches", min_matches, "inlier matches below this -> tracking lost");
    v("min_quality", min_quality,
      "0..1, tracking quality (inlier fraction of used points) below this -> lost");
    v("max_rotation_rad", max_rotation_rad,
      "rad, estimated inter-frame rotation above this -> lost (diverged)");
    v("max_translation_rel", max_translation_rel,
      "translation x median inverse depth above this -> lost (diverged)");
    v("image_margin_px", image_margin_px,
      "px, warped points closer than this to the image border are not matched");
    v("marginal_depth_likelihood", marginal_depth_likelihood,
      "weight residuals by the depth uncertainty at the current motion estimate with the Gaussian "
      "log-normaliser (rotation-dominant while depth is unconverged); false = weights fixed at the "
      "initial guess");
    v("depth_noise_correction", depth_noise_correction,
      "0..1, errors-in-variables correction of the translation for the noise of the map's inverse "
      "depths (without it the translation and then the map shrink a little every frame: scale "
      "drift); 0 = off");
    v("translation_prior_sigma_rel", translation_prior_sigma_rel,
      "sigma of the translation prior around the initial guess, relative to the median depth (0 = "
      "off); keeps ambiguous lateral motion from being explained by translation while depth is "
      "unconverged");
  }
};

// Optional prior on the inter-frame rotation (e.g. integrated gyro).
struct RotationPrior {
  Eigen::Matrix3d R_prev_cur = Eigen::Matrix3d::Identity();
  double weight = 0.0;  // 1/rad^2, information of the prior (0 = initial guess only)
};

// Optional prior on the translation of T_cur_prev (e.g. predicted from the IMU velocity);
// replaces the relative translation prior of TrackingParams for that call.
struct TranslationPrior {
  Eigen::Vector3d t_cur_prev = Eigen::Vector3d::Zero();  // visual units
  double weight = 0.0;                                   // 1/unit^2, information (0 = none)
};

struct TrackingResult {
  bool ok = false;
  std::string failure;  // reason when !ok
  Eigen::Isometry3d T_cur_prev = Eigen::Isometry3d::Identity();
  // Covariance of the left-perturbation twist [v (unit), w (rad)] of T_cur_prev.
  Matrix6d cov = Matrix6d::Identity();
  // With a translation prior: the motion the edges (and the rotation prior) alone give, one
  // Gauss-Newton step from the solution with the translation prior removed, so that a filter
  // fed by the tracked motion does not count its own prediction again. Else = T_cur_prev.
  Eigen::Isometry3d T_cur_prev_visual = Eigen::Isometry3d::Identity();
  int used_points = 0;     // old points warped at the finest level
  int matched_points = 0;  // of which found a compatible edge
  int inliers = 0;         // of which |residual| <= Huber threshold
  double rms_px = 0.0;     // RMS of inlier residuals, px
  double quality = 0.0;    // 0..1
  int iterations = 0;      // LM iterations, all levels
};

class Tracker {
 public:
  explicit Tracker(const TrackingParams& params = TrackingParams());

  // prev must have depth (has_depth); cam gives the ideal pinhole intrinsics (fx fy cx cy)
  // of both frames. T_guess: initial T_cur_prev (e.g. constant velocity). rot_prior may be
  // null. Fills *out; returns out->ok.
  // translation_prior_scale multiplies the translation-prior sigma (e.g. grows with the
  // time since prev when frames were dropped).
  bool track(const VoFrame& prev, const VoFrame& cur, const CameraModel& cam,
             const Eigen::Isometry3d& T_guess, const RotationPrior* rot_prior, TrackingResult* out,
             double translation_prior_scale = 1.0, const TranslationPrior* t_prior = nullptr);

  const TrackingParams& params() const { return params_; }

 private:
  struct Sel {            // a selected old point
    Eigen::Vector3d ray;  // [xn, yn, 1] on the ideal image of prev
    Eigen::Vector2f n;    // unit gradient (prev)
    float grad_norm;
    double rho, sigma;  // inverse depth and its sigma
  };
  struct Eval {
    double cost = 0.0;
    Matrix6d H = Matrix6d::Zero();
    Vector6d g = Vector6d::Zero();
    int used = 0, matched = 0, inliers = 0;
    double sq_inlier = 0.0, chi2 = 0.0;
  };
  void select(const VoFrame& prev);
  // Matches the first `count` selected points at motion T (match_: id, -1 none, -2 not
  // warped into the image).
  void matchAll(const VoFrame& cur, const Eigen::Isometry3d& T, int level, int count,
                double range_px);
  // Robust cost, gradient and Gauss-Newton Hessian at T with the matches held fixed.
  void evaluate(const VoFrame& cur, const Eigen::Isometry3d& T, int count, double huber_px,
                const Eigen::Vector3d& t_weight, Eval* e) const;
  int search(const VoFrame& cur, int level, const Eigen::Vector2d& u, const Eigen::Vector2f& n,
             float grad_norm, int range_cells) const;

  TrackingParams params_;
  double cos_max_angle_ = 0.0;
  CameraModel cam_;
  std::vector<Sel> sel_;  // finest-level selection (first coarse_count_ form the coarse subset)
  std::vector<Sel> scratch_;
  std::vector<Sel> fine_;
  std::vector<float> keys_, tmp_, rhos_;
  std::vector<char> taken_;
  std::vector<int> match_;
  int coarse_count_ = 0;
  double median_rho_ = 0.0;
  double eiv_ = 0.0;  // depth_noise_correction in effect for this track() call
};

}  // namespace twv
