// Conversions between ROS messages and the ROS-free core types (thin_wire_vo/core).
// Pure functions (plus one small stateful image converter) so they can be unit tested and
// reused by tools; the nodelet only wires them together.
#pragma once

#include <geometry_msgs/Pose.h>
#include <nav_msgs/Odometry.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Header.h>
#include <thin_wire_vo/TrackingStatus.h>
#include <thin_wire_vo/WireAlertArray.h>
#include <visualization_msgs/MarkerArray.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/common/edge_map.h"
#include "thin_wire_vo/core/pipeline/types.h"

namespace twv {

// sensor_msgs/Image -> CV_8UC1 grey image for the pipeline.
// Accepted encodings: mono8 (zero copy: the result aliases msg.data), mono16, rgb8, bgr8,
// rgba8, bgra8. Everything else (32FC1, bayer_*, 16UC3, ...) is rejected with a reason.
// mono16 -> 8 bit by a right shift, either fixed (mono16_shift >= 0) or automatic
// (mono16_shift < 0): the shift is chosen from the largest value seen so far in the stream
// (so a 10/12-bit camera is not rendered nearly black), and that gain only ever decreases.
// A per-frame min/max stretch is deliberately NOT used: it would fight the edge threshold
// controller and turn the sensor noise of a black frame into edges.
class ImageToMono8 {
 public:
  explicit ImageToMono8(int mono16_shift = -1) : fixed_shift_(mono16_shift) {}
  // false + one-line reason when the image is unusable (encoding, size, step, data size).
  bool convert(const sensor_msgs::Image& msg, cv::Mat* gray, std::string* error);
  // Shift used for the last mono16 frame (bits).
  int mono16Shift() const { return last_shift_; }

 private:
  int fixed_shift_;
  int last_shift_ = 8;
  uint16_t max_seen_ = 0;
  cv::Mat scratch_;
};

// Intrinsics of a sensor_msgs/CameraInfo (K, D with plumb_bob/radtan or no distortion).
// Rejects zero or non-finite focal lengths, zero size, non-finite distortion and distortion
// models the core cannot undo (e.g. equidistant, rational_polynomial with k4..k6 != 0).
bool cameraModelFromInfo(const sensor_msgs::CameraInfo& info, CameraModel* cam, std::string* error);
// Exact comparison (intrinsics and size), to detect a camera change mid-stream.
bool sameCamera(const CameraModel& a, const CameraModel& b);

// IMU message -> core sample in the IMU frame on the IMU clock (the pipeline applies the
// extrinsic imu/T_cam_imu or the one from tf, and imu/time_offset_s).
ImuSample imuFromMsg(const sensor_msgs::Imu& msg);

geometry_msgs::Pose toPoseMsg(const Eigen::Isometry3d& T);
Eigen::Isometry3d fromPoseMsg(const geometry_msgs::Pose& p);

// ~status: every field from the frame result. frames_dropped is counted by the caller
// (bad input, starvation, duplicates). header.frame_id = camera optical frame.
void toStatusMsg(const FrameResult& r, uint32_t frames_dropped, const std_msgs::Header& header,
                 thin_wire_vo::TrackingStatus* msg);

// ~alerts: header = {image stamp, odom}; one WireAlert per hazard (empty when clear).
void toAlertArrayMsg(const FrameResult& r, const std_msgs::Header& header_odom,
                     thin_wire_vo::WireAlertArray* msg);

// ~odometry: pose of base_frame in odom and its twist in base_frame, with covariances
// propagated from the camera through the rigid transform T_cam_base (identity when
// base_frame is the camera frame).
void toOdometryMsg(const FrameResult& r, const Eigen::Isometry3d& T_cam_base,
                   const std_msgs::Header& header_odom, const std::string& child_frame,
                   nav_msgs::Odometry* msg);

// ~edges, in the camera optical frame. One point per kept edge point (filtered ones are
// skipped). Layout (point_step 28 bytes, little endian as the host):
//   x y z inv_depth inv_depth_sigma : FLOAT32 (m, 1/m)      offsets 0..16
//   matches                         : UINT32 (consecutive matched frames)   offset 20
//   label                           : UINT8 (0 edge, 1 wire candidate, 2 wire) offset 24
// Points without a valid depth are placed at unit depth on their ray, inv_depth = NaN.
void edgesToCloud(const EdgeMap& edges, const CameraModel& cam, const std_msgs::Header& header_cam,
                  sensor_msgs::PointCloud2* cloud);

// ~wires, in odom: x y z FLOAT32, id UINT32 (wire track id), level UINT8 (0/1/2),
// point_step 20.
void wiresToCloud(const std::vector<WireTrack3D>& wires, const std_msgs::Header& header_odom,
                  sensor_msgs::PointCloud2* cloud);

// ~markers: DELETEALL first, then a LINE_STRIP per wire (head red, torso orange, other
// grey; ns "wires", id = track id) and a TEXT_VIEW_FACING per alert (ns "alerts").
void toMarkers(const FrameResult& r, const std_msgs::Header& header_odom,
               visualization_msgs::MarkerArray* msg);

}  // namespace twv
