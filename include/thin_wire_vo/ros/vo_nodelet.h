// ROS front end of the thin-wire detector: one class, loaded as the nodelet
// thin_wire_vo/VoNodelet or run by the standalone thin_wire_vo_node (which calls init()
// directly on the global callback queue). It only converts messages and wires topics to the
// core Pipeline; all algorithmic decisions live in thin_wire_vo/core.
//
// Callbacks (image, IMU, reset, diagnostics timer) all run on the nodelet's single-threaded
// queue, so the Pipeline (not thread-safe) is never entered concurrently.
#pragma once

#include <diagnostic_updater/diagnostic_updater.h>
#include <image_transport/image_transport.h>
#include <nav_msgs/Path.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <limits>
#include <memory>
#include <string>

#include "thin_wire_vo/core/pipeline/pipeline.h"
#include "thin_wire_vo/ros/conversions.h"

namespace thin_wire_vo {

// ROS-only parameters (private namespace), besides every PipelineParams "group/name".
struct RosOptions {
  std::string base_frame;  // empty = the image's frame_id (camera optical frame)
  std::string odom_frame = "odom";
  bool publish_tf = true;
  int path_max_length = 2000;     // poses kept in ~path
  double imu_tf_timeout_s = 1.0;  // s (wall), wait this long for tf imu->camera, then imu/T_cam_imu
  int image_queue_size = 1;       // 1: frames are dropped (and counted) under CPU starvation
  int imu_queue_size = 400;       // 2 s at 200 Hz: IMU samples must not be lost
  int mono16_shift = -1;          // bits; -1 = automatic (see ImageToMono8)
  double error_hold_s = 5.0;      // s (wall), diagnostics stay ERROR this long after bad input
  double imu_stale_s = 1.0;       // s (wall), no IMU for this long -> diagnostics WARN
  // s (wall): a frame whose stamp the IMU does not cover yet (the IMU and image topics are
  // separate connections: samples up to the image time may arrive after it) waits this long
  // for them; then it is processed with what has arrived. 0 = never wait.
  double imu_wait_s = 0.05;
};

class VoNodelet : public nodelet::Nodelet {
 public:
  VoNodelet();
  ~VoNodelet() override;

 private:
  void onInit() override;
  void loadParams(ros::NodeHandle& pnh);
  void onImage(const sensor_msgs::ImageConstPtr& img, const sensor_msgs::CameraInfoConstPtr& info);
  void onImu(const sensor_msgs::ImuConstPtr& msg);
  // Processes one frame (the pipeline and every output).
  void processImage(const sensor_msgs::ImageConstPtr& img,
                    const sensor_msgs::CameraInfoConstPtr& info);
  // Processes the frame waiting for IMU samples, if any.
  void flushPendingFrame();
  bool onReset(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat);

  void badInput(const std::string& why);
  bool resolveImuRotation(const std::string& imu_frame);
  // Feeds the samples held while the IMU -> camera rotation was unknown, once it is known.
  bool drainPendingImu();
  // T_cam_base for odometry/tf; false (and a throttled warning) while tf does not have it.
  bool cameraToBase(Eigen::Isometry3d* T_cam_base, std::string* child_frame);
  void publishOutputs(const twv::FrameResult& r, const sensor_msgs::Image& img,
                      const cv::Mat& gray);

  RosOptions opt_;
  twv::PipelineParams params_;
  std::string last_imu_warning_;  // of the last processed frame (pipeline's IMU fusion)
  std::unique_ptr<twv::Pipeline> pipeline_;
  twv::ImageToMono8 to_mono8_;

  std::unique_ptr<image_transport::ImageTransport> it_, it_private_;
  image_transport::CameraSubscriber cam_sub_;
  ros::Subscriber imu_sub_;
  ros::Publisher alerts_pub_, status_pub_, edges_pub_, odom_pub_, path_pub_, wires_pub_,
      markers_pub_;
  image_transport::Publisher debug_pub_;
  ros::ServiceServer reset_srv_;
  ros::Timer diag_timer_;
  std::unique_ptr<diagnostic_updater::Updater> diag_;

  tf2_ros::Buffer tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_broadcaster_;

  // Camera state.
  twv::CameraModel cam_;
  bool have_cam_ = false;
  std::string cam_frame_;
  bool have_T_cam_base_ = false;
  Eigen::Isometry3d T_cam_base_ = Eigen::Isometry3d::Identity();
  std::string tf_conflict_;  // non-empty: someone else publishes our child frame's parent

  // IMU state.
  bool imu_rot_resolved_ = false;
  bool imu_wait_started_ = false;
  ros::WallTime imu_wait_start_;
  std::string imu_rot_source_ = "unresolved";
  std::deque<sensor_msgs::ImuConstPtr> imu_pending_;
  ros::WallTime last_imu_wall_;
  uint64_t imu_received_ = 0;
  double newest_imu_cam_s_ = -1e300;  // newest IMU stamp received, in camera time (s)
  double last_processed_stamp_ = std::numeric_limits<double>::quiet_NaN();  // s, image stamp
  // A frame waiting (at most imu_wait_s) for the IMU to cover its stamp.
  sensor_msgs::ImageConstPtr pending_img_;
  sensor_msgs::CameraInfoConstPtr pending_info_;
  ros::WallTimer pending_timer_;
  uint64_t frames_waited_imu_ = 0, frames_imu_wait_timeout_ = 0;

  // Counters (diagnostics, ~status.frames_dropped).
  uint64_t frames_received_ = 0, frames_processed_ = 0;
  uint64_t dropped_seq_gap_ = 0, skipped_bad_ = 0, skipped_duplicate_ = 0, resets_ = 0;
  bool have_seq_ = false;
  uint32_t last_seq_ = 0;
  std::string last_error_, last_reset_reason_;
  ros::WallTime last_error_wall_;
  twv::TrackState last_state_ = twv::TrackState::kInit;
  double last_total_ms_ = 0.0;

  nav_msgs::Path path_;
  std::deque<geometry_msgs::PoseStamped> path_poses_;
};

}  // namespace thin_wire_vo
