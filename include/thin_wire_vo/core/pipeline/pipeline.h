// The whole per-frame pipeline, shared by the nodelet and process_dataset:
// edges -> tracking -> mapping -> IMU fusion -> wires -> alerts.
// Input hygiene (timestamps, image sanity) lives here so both front ends behave alike.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/common/edge_map.h"
#include "thin_wire_vo/core/common/params.h"
#include "thin_wire_vo/core/pipeline/pipeline_params.h"
#include "thin_wire_vo/core/pipeline/types.h"
#include "thin_wire_vo/core/pipeline/visual_odometry.h"

namespace twv {

enum class FrameStatus {
  kProcessed,         // FrameResult filled; publish everything (alerts included)
  kSkippedDuplicate,  // same stamp as the previous frame
  kSkippedBadImage,   // empty / wrong type image
  kSkippedNoCamera,   // no valid camera model yet
};

class Pipeline {
 public:
  explicit Pipeline(const PipelineParams& params);
  ~Pipeline();

  // Sets intrinsics; a change of size or intrinsics re-initialises. false + reason if invalid.
  bool setCamera(const CameraModel& cam, std::string* error);
  const CameraModel& camera() const;

  // IMU sample in the IMU frame, stamped on the IMU clock (t_imu = t_cam + imu/time_offset_s);
  // any order, validated (NaN/Inf, duplicates, saturation dropped and counted).
  void addImu(const ImuSample& s);
  // IMU pose in the camera optical frame (dataset T_BS, tf); overrides imu/T_cam_imu.
  void setImuExtrinsic(const Eigen::Isometry3d& T_cam_imu);
  const Eigen::Isometry3d& imuExtrinsic() const;

  // gray: CV_8UC1. Fills *out when kProcessed.
  FrameStatus processFrame(double stamp_s, const cv::Mat& gray, FrameResult* out);

  // Forget motion, depth and wire tracks (keeps camera, IMU calibration, gravity, scale
  // and edge threshold). The pose is kept: odom does not jump.
  void reset(const std::string& reason);

  // Global scale hook: multiplies the VO's translations by `factor` and divides its inverse
  // depths by it (the IMU fusion follows), so that map and trajectory stay consistent.
  void rescale(double factor);

  // Diagnostics only: see VisualOdometry::setMotionHook (motions in visual units).
  void setMotionHook(VisualOdometry::MotionHook hook);

  // Edge map of the last processed frame (points with depth, labels).
  const EdgeMap& edges() const;
  const PipelineParams& params() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace twv
