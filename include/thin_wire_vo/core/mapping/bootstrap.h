// Map bootstrap: a small bundle adjustment over the first frames of a fresh map.
//
// A depth filter started from a constant prior locks into a "flattened" structure with
// rotation-biased motion (the bas-relief ambiguity of small-baseline SfM): frame-to-frame
// tracking with the prior depths under-estimates lateral translation, the filter
// triangulates with that motion and the wrong structure persists for seconds. Instead,
// while a fresh map is young, a few frames are kept (spaced by parallax) and, once the
// baseline is large enough, the keyframe's inverse depths and the frames' poses are solved
// jointly: per-point plane sweep for the initial depths, then Gauss-Newton on all poses and
// depths with re-matching along the gradient and the depths eliminated by the Schur
// complement. The scale stays fixed at the map's median inverse depth (gauge).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/tracking/motion.h"
#include "thin_wire_vo/core/tracking/vo_frame.h"

namespace twv {

struct BootstrapParams {
  bool enable = true;                  // bundle-adjust the first frames of every fresh map
  double trigger_parallax_rel = 0.04;  // solve when |t| x median inverse depth reaches this
  double store_parallax_rel =
      0.008;                     // keep a frame each time the camera moved this much (same unit)
  int max_frames = 8;            // frames kept besides the keyframe
  int min_frames = 3;            // frames needed to solve
  int max_points = 1500;         // keyframe points in the bundle
  int min_observations = 3;      // frames a point must be matched in
  int iterations = 10;           // Gauss-Newton iterations
  double search_range_px = 3.0;  // px, match search range along the gradient
  double huber_px = 1.0;         // px, Huber threshold
  double max_grad_angle_deg = 40.0;  // deg, gradient compatibility of a match
  double max_grad_ratio = 2.5;       // gradient-norm compatibility of a match
  int sweep_steps = 48;              // inverse-depth samples of the per-point plane sweep
  double sweep_max_rel = 6.0;        // sweep covers inverse depth 0 .. this x median
  double min_inlier_fraction = 0.5;  // fewer inlier observations -> bootstrap rejected

  template <class V>
  void visit(V& v) {
    v("enable", enable,
      "bundle-adjust the first frames of every fresh map (keyframe depths + poses)");
    v("trigger_parallax_rel", trigger_parallax_rel,
      "solve when the translation from the keyframe x median inverse depth reaches this");
    v("store_parallax_rel", store_parallax_rel,
      "keep a frame for the bundle each time the camera moved this much (translation x median "
      "inverse depth)");
    v("max_frames", max_frames, "frames kept for the bundle besides the keyframe");
    v("min_frames", min_frames, "frames needed to solve the bundle");
    v("max_points", max_points, "keyframe points in the bundle");
    v("min_observations", min_observations,
      "frames a keyframe point must be matched in to enter the bundle");
    v("iterations", iterations, "Gauss-Newton iterations of the bundle");
    v("search_range_px", search_range_px,
      "px, match search range along the gradient in the bundle");
    v("huber_px", huber_px, "px, Huber threshold of the bundle residuals");
    v("max_grad_angle_deg", max_grad_angle_deg,
      "deg, gradient-direction compatibility of a bundle match");
    v("max_grad_ratio", max_grad_ratio,
      "gradient-norm compatibility of a bundle match (either way)");
    v("sweep_steps", sweep_steps,
      "inverse-depth samples of the per-point plane sweep that initialises the bundle");
    v("sweep_max_rel", sweep_max_rel,
      "the plane sweep covers inverse depth 0 .. this x the median");
    v("min_inlier_fraction", min_inlier_fraction,
      "0..1, bundle rejected when fewer of its observations are inliers");
  }
};

struct BootstrapResult {
  bool ok = false;
  int points = 0;        // keyframe points solved
  int observations = 0;  // matched (point, frame) pairs at the end
  double inlier_fraction = 0.0;
  double rms_px = 0.0;  // of inlier residuals
  // Refined poses T_frame_kf of the stored frames, oldest first.
  std::vector<Eigen::Isometry3d> T_frame_kf;
  std::vector<double> stamps;  // s, of the stored frames
};

class Bootstrap {
 public:
  explicit Bootstrap(const BootstrapParams& params = BootstrapParams());

  // Starts collecting for a fresh map whose keyframe is kf (copied) with median inverse
  // depth rho_median (the scale to keep).
  void start(const VoFrame& kf, double rho_median);
  void stop() {
    active_ = false;
    frames_.clear();
    poses_.clear();
  }
  bool active() const { return active_; }
  const VoFrame& keyframe() const { return kf_; }
  int storedFrames() const { return static_cast<int>(frames_.size()); }

  // Offers a tracked frame with its estimated pose relative to the keyframe; it is kept
  // when it adds parallax. Returns true when the bundle should be solved now.
  bool offer(const VoFrame& f, const Eigen::Isometry3d& T_f_kf);

  // Solves the bundle; on success the keyframe copy holds the refined inverse depths (and
  // sigmas) and res->T_frame_kf the refined poses. The bootstrap stops either way.
  bool solve(const CameraModel& cam, BootstrapResult* res);

  const BootstrapParams& params() const { return params_; }

 private:
  BootstrapParams params_;
  bool active_ = false;
  VoFrame kf_;
  double rho_median_ = 0.25;
  std::vector<VoFrame> frames_;
  std::vector<Eigen::Isometry3d> poses_;  // T_frame_kf
  Eigen::Vector3d t_last_stored_ = Eigen::Vector3d::Zero();
};

}  // namespace twv
