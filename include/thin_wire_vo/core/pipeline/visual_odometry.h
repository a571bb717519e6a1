// Monocular edge-based visual odometry (REBVO-style): edges -> tracking against the
// keyframe -> mapping -> keyframe decision -> pose bookkeeping. Poses are in the VO's own
// frame ("vis": the first camera frame, arbitrary scale); Pipeline adds input hygiene, the
// IMU (gravity, metric scale, rotation prior) and the wire stage on top.
#pragma once

#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/common/edge_map.h"
#include "thin_wire_vo/core/pipeline/pipeline_params.h"
#include "thin_wire_vo/core/pipeline/types.h"

namespace twv {

class VisualOdometry {
 public:
  explicit VisualOdometry(const PipelineParams& params);
  ~VisualOdometry();

  // Valid camera model; re-initialises the map.
  void setCamera(const CameraModel& cam);

  // gray: CV_8UC1 of the camera's size, stamps strictly increasing (Pipeline checks).
  // Fills the VO fields of *out; out->T_odom_cam is T_vis_cam (VO frame, visual units),
  // v_odom_mps the velocity in that frame (visual units/s), pose_cov in that frame.
  void processFrame(double stamp_s, const cv::Mat& gray, FrameResult* out);

  // Forget motion and depth. The pose is kept (no jump) and so is the scale (the fresh
  // map gets the median inverse depth of the last one).
  void reset();

  // Prior on the rotation from the frame the next image is tracked against (stamp
  // trackingReferenceStamp()) to the next image; weight = information (1/rad^2; 0 =
  // initial guess only). Valid for the next processFrame only.
  void setRotationPrior(const Eigen::Matrix3d& R_prev_cur, double weight);
  // Prior on the camera displacement (VO frame, visual units, 1-sigma per axis) from the
  // frame with stamp t_from_s to the next image, e.g. from the IMU velocity. Used only if
  // t_from_s is the last tracked frame; valid for the next processFrame only.
  void setTranslationPrior(double t_from_s, const Eigen::Vector3d& dc_vis, double sigma_vis);
  // Stamp (s) of the frame the next image will be tracked against; NaN if none.
  double trackingReferenceStamp() const;

  // Ground hint for depth priors (mapping/ground_prior): unit "down" direction in the VO
  // frame, and the metric scale (m per visual unit) if known (NaN otherwise). Without a
  // hint the first camera is assumed level (down = +y) and the first map is built with
  // general/camera_height_m, so that visual units start close to metres.
  void setGroundHint(const Eigen::Vector3d& down_vis, double scale_m_per_unit);

  // Multiplies all translations by `factor` and divides all inverse depths by it.
  void rescale(double factor);

  // Diagnostics (separating tracking errors from mapping errors): called after each
  // successful tracking with the stamps of the reference frame and of the image and the
  // tracked motion T_cur_ref (visual units). Returning true with *T_use replaces that motion
  // for mapping and the pose (e.g. ground-truth motion in the map's units). Empty = none.
  using MotionHook =
      std::function<bool(double t_ref_s, double t_cur_s, const Eigen::Isometry3d& T_cur_ref_tracked,
                         Eigen::Isometry3d* T_cur_ref_use)>;
  void setMotionHook(MotionHook hook);

  // Edge map of the last processed frame (points with depth, labels); the mutable one
  // lets the wire stage write its labels.
  const EdgeMap& edges() const;
  EdgeMap& mutableEdges();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace twv
