// Ground plane from 3D edge points: the camera's height above the ground in visual units (a
// second scale cue, and the fallback without IMU: scale = camera_height_m / h_vis) and the
// ground height in odom under the camera (wire heights are measured above it).
//
// Per frame: points seen at least min_depression_deg below the horizon are candidates, thinned
// to one per voxel (support = area covered, not point density). Plane hypotheses come from the
// peaks of a log-drop histogram (horizontal planes; relative bins make it independent of the
// visual unit) and from RANSAC on three voxels (tilt <= max_tilt_deg: slopes, or "up" known
// only roughly without IMU). Each is refined by iterated least squares on its inliers
// (relative height tolerance) and must be a ground: enough inlier voxels, spread in two
// horizontal directions (a horizontal wire is a line), and almost nothing below it (a table
// top or a plane through a wire has the floor below it). The best supported one that passes
// wins. Over
// time the ground height in odom is low-pass filtered; jumps (kerbs, stairs) are accepted
// after reacquire_frames consistent frames.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <vector>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/common/edge_map.h"
#include "thin_wire_vo/core/imu/imu_params.h"

namespace twv {

struct GroundEstimate {
  bool valid = false;
  double camera_height_vis = std::numeric_limits<double>::quiet_NaN();  // along up, visual units
  double ground_z_vis =
      std::numeric_limits<double>::quiet_NaN();            // odom z of the ground under the camera
  Eigen::Vector3d normal_odom = Eigen::Vector3d::UnitZ();  // unit, upwards
  int candidates = 0;                                      // points below the horizon
  int inliers = 0;                                         // points on the plane
  double spread_rel = 0.0;  // rms height residual of the inliers / camera height
  double confidence = 0.0;  // 0..1

  // m per visual unit given the true camera height, NaN if invalid.
  double scaleFromHeight(double camera_height_m) const {
    return valid ? camera_height_m / camera_height_vis : std::numeric_limits<double>::quiet_NaN();
  }
};

class GroundPlaneEstimator {
 public:
  explicit GroundPlaneEstimator(const GroundParams& params = GroundParams());

  // Single frame, no memory. points_odom in visual units in the gravity-aligned odom, weights
  // optional (nullptr or empty = 1, else one per point), up = odom z unless told otherwise.
  GroundEstimate estimateFrame(const std::vector<Eigen::Vector3d>& points_odom,
                               const Eigen::Vector3d& camera_odom,
                               const std::vector<double>* weights = nullptr,
                               const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ()) const;

  // Frame estimate fused over time (stamp in s). Returns the filtered estimate, which stays
  // valid (with decaying confidence) through frames without a ground measurement.
  const GroundEstimate& update(double t, const std::vector<Eigen::Vector3d>& points_odom,
                               const Eigen::Vector3d& camera_odom,
                               const std::vector<double>* weights = nullptr,
                               const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());
  const GroundEstimate& current() const { return filtered_; }
  void setParams(const GroundParams& p) { p_ = p; }
  const GroundParams& params() const { return p_; }
  void reset();
  // The visual units (and odom positions) were multiplied by factor.
  void rescaleVisual(double factor);

 private:
  GroundParams p_;
  GroundEstimate filtered_;
  bool have_ = false;
  double t_last_ = 0.0;
  double z_f_ = 0.0;  // filtered ground z, visual units
  int jump_count_ = 0;
  double jump_z_ = 0.0;  // running mean of the pending jump
};

// Edge points with a depth estimate -> points in odom (visual units) and weights from their
// relative inverse-depth sigma (1 / (1 + (sigma_rel / 0.1)^2)). Points with fewer than
// min_matches consecutive matches, without depth, or with sigma_rel above max_sigma_rel are
// skipped.
void edgePointsToOdom(const EdgeMap& map, const CameraModel& cam,
                      const Eigen::Isometry3d& T_odom_cam, int min_matches, double max_sigma_rel,
                      std::vector<Eigen::Vector3d>* points, std::vector<double>* weights);

}  // namespace twv
