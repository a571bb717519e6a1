#include "thin_wire_vo/ros/vo_nodelet.h"

#include <cv_bridge/cv_bridge.h>
#include <geometry_msgs/TransformStamped.h>
#include <tf2_eigen/tf2_eigen.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <pluginlib/class_list_macros.hpp>
#include <set>
#include <sstream>

#include "thin_wire_vo/config/config.h"
#include "thin_wire_vo/ros/debug_image.h"

namespace thin_wire_vo {
namespace {

// Reads each PipelineParams field "group/name" from the private namespace (default = the
// compiled-in value) and warns when a key exists with a value of the wrong type.
struct RosParamLoader {
  ros::NodeHandle& pnh;
  std::string nodelet_name;
  template <class T>
  void operator()(const char* name, T& field, const char*) {
    if (!pnh.hasParam(name)) return;
    T v;
    if (pnh.getParam(name, v)) {
      field = v;
    } else if constexpr (std::is_same_v<T, double>) {
      int i;  // an integer literal in YAML for a double parameter is fine
      if (pnh.getParam(name, i))
        field = i;
      else
        ROS_WARN_NAMED(nodelet_name, "parameter ~%s has the wrong type; using %g", name, field);
    } else {
      ROS_WARN_STREAM_NAMED(nodelet_name,
                            "parameter ~" << name << " has the wrong type; using " << field);
    }
  }
};

std::string sizeStr(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

}  // namespace

VoNodelet::VoNodelet() = default;
VoNodelet::~VoNodelet() {
  // Stop callbacks before the pipeline and buffers they use go away.
  diag_timer_.stop();
  pending_timer_.stop();
  cam_sub_.shutdown();
  imu_sub_.shutdown();
  reset_srv_.shutdown();
}

void VoNodelet::loadParams(ros::NodeHandle& pnh) {
  RosParamLoader loader{pnh, getName()};
  params_.visit(loader);

  // Typos in pipeline groups must not silently fall back to defaults: warn on unknown keys.
  std::vector<std::string> known = twv::paramNames(params_);
  std::set<std::string> groups, names(known.begin(), known.end());
  for (const auto& n : known) groups.insert(n.substr(0, n.find('/')));
  std::vector<std::string> all;
  if (ros::param::getParamNames(all)) {
    const std::string prefix = pnh.getNamespace() + "/";
    for (const auto& full : all) {
      if (full.compare(0, prefix.size(), prefix) != 0) continue;
      const std::string key = full.substr(prefix.size());
      const auto slash = key.find('/');
      if (slash == std::string::npos || !groups.count(key.substr(0, slash))) continue;
      if (!names.count(key)) NODELET_WARN("unknown pipeline parameter ~%s (ignored)", key.c_str());
    }
  }

  pnh.param("base_frame", opt_.base_frame, opt_.base_frame);
  pnh.param("odom_frame", opt_.odom_frame, opt_.odom_frame);
  pnh.param("publish_tf", opt_.publish_tf, opt_.publish_tf);
  pnh.param("path_max_length", opt_.path_max_length, opt_.path_max_length);
  pnh.param("imu_tf_timeout_s", opt_.imu_tf_timeout_s, opt_.imu_tf_timeout_s);
  pnh.param("image_queue_size", opt_.image_queue_size, opt_.image_queue_size);
  pnh.param("imu_queue_size", opt_.imu_queue_size, opt_.imu_queue_size);
  pnh.param("mono16_shift", opt_.mono16_shift, opt_.mono16_shift);
  pnh.param("error_hold_s", opt_.error_hold_s, opt_.error_hold_s);
  pnh.param("imu_stale_s", opt_.imu_stale_s, opt_.imu_stale_s);
  pnh.param("imu_wait_s", opt_.imu_wait_s, opt_.imu_wait_s);
  if (!(opt_.imu_wait_s >= 0.0) || opt_.imu_wait_s > 1.0) {
    NODELET_WARN("~imu_wait_s %g out of [0, 1] s: using 0.05", opt_.imu_wait_s);
    opt_.imu_wait_s = 0.05;
  }
  // ~use_imu is a short alias of ~general/use_imu (it also decides whether to subscribe).
  pnh.param("use_imu", params_.general.use_imu, params_.general.use_imu);
  opt_.image_queue_size = std::max(1, opt_.image_queue_size);
  opt_.imu_queue_size = std::max(1, opt_.imu_queue_size);
  opt_.path_max_length = std::max(1, opt_.path_max_length);
}

void VoNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  loadParams(pnh);
  pipeline_ = std::make_unique<twv::Pipeline>(params_);
  to_mono8_ = twv::ImageToMono8(opt_.mono16_shift);
  path_.header.frame_id = opt_.odom_frame;

  tf_listener_ = std::make_unique<tf2_ros::TransformListener>(tf_buffer_, nh, true);
  tf_broadcaster_ = std::make_unique<tf2_ros::TransformBroadcaster>();

  alerts_pub_ = pnh.advertise<thin_wire_vo::WireAlertArray>("alerts", 10);
  status_pub_ = pnh.advertise<thin_wire_vo::TrackingStatus>("status", 10);
  edges_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("edges", 2);
  odom_pub_ = pnh.advertise<nav_msgs::Odometry>("odometry", 10);
  path_pub_ = pnh.advertise<nav_msgs::Path>("path", 1);
  wires_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("wires", 2);
  markers_pub_ = pnh.advertise<visualization_msgs::MarkerArray>("markers", 2);
  it_ = std::make_unique<image_transport::ImageTransport>(nh);
  it_private_ = std::make_unique<image_transport::ImageTransport>(pnh);
  debug_pub_ = it_private_->advertise("debug_image", 1);
  reset_srv_ = pnh.advertiseService("reset", &VoNodelet::onReset, this);

  diag_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
  diag_->setHardwareID("thin_wire_vo");
  diag_->add("pipeline", this, &VoNodelet::diagnose);
  diag_timer_ =
      nh.createTimer(ros::Duration(0.5), [this](const ros::TimerEvent&) { diag_->update(); });
  // One-shot, re-armed per waiting frame; on the same single-threaded queue as the callbacks.
  pending_timer_ = nh.createWallTimer(
      ros::WallDuration(std::max(1e-3, opt_.imu_wait_s)),  // (unused when imu_wait_s is 0)
      [this](const ros::WallTimerEvent&) {
        if (pending_img_) ++frames_imu_wait_timeout_;
        flushPendingFrame();
      },
      true, false);

  // image_transport reads ~image_transport (raw, compressed, ...) from the private namespace.
  image_transport::TransportHints hints("raw", ros::TransportHints().tcpNoDelay(), pnh);
  cam_sub_ = it_->subscribeCamera("image", static_cast<uint32_t>(opt_.image_queue_size),
                                  &VoNodelet::onImage, this, hints);
  if (params_.general.use_imu)
    imu_sub_ = nh.subscribe("imu", static_cast<uint32_t>(opt_.imu_queue_size), &VoNodelet::onImu,
                            this, ros::TransportHints().tcpNoDelay());
  NODELET_INFO("thin_wire_vo: image '%s' (+ camera_info '%s'), imu '%s'%s, odom frame '%s'",
               cam_sub_.getTopic().c_str(), cam_sub_.getInfoTopic().c_str(),
               nh.resolveName("imu").c_str(), params_.general.use_imu ? "" : " (disabled)",
               opt_.odom_frame.c_str());
}

void VoNodelet::badInput(const std::string& why) {
  ++skipped_bad_;
  const bool new_error =
      why != last_error_ || (ros::WallTime::now() - last_error_wall_).toSec() > opt_.error_hold_s;
  // A new reason is logged at once; a repeated one is throttled (a bad stream is ~30 Hz).
  if (new_error)
    NODELET_ERROR("frame skipped: %s", why.c_str());
  else
    NODELET_ERROR_THROTTLE(5.0, "frame skipped: %s", why.c_str());
  last_error_ = why;
  last_error_wall_ = ros::WallTime::now();
  if (new_error && diag_) diag_->force_update();  // make the error visible at once
}

void VoNodelet::onImage(const sensor_msgs::ImageConstPtr& img,
                        const sensor_msgs::CameraInfoConstPtr& info) {
  // A frame still waiting for the IMU goes first (with what has arrived): order is kept.
  flushPendingFrame();
  // Wait for the IMU to cover this frame only while the IMU stream covers the frames (its
  // newest sample reached the previous frame, within 0.1 s of data time; before any frame:
  // samples arrived within the last 0.25 s of wall time). Judged in data time, a CPU-starved
  // machine (late deliveries) still waits; a stopped IMU stops the waits within ~0.1 s.
  if (img->header.stamp.toSec() < last_processed_stamp_) {  // time went back (replay loop)
    newest_imu_cam_s_ = -1e300;
    last_processed_stamp_ = std::numeric_limits<double>::quiet_NaN();
  }
  const bool imu_live =
      params_.general.use_imu && opt_.imu_wait_s > 0.0 && imu_received_ > 0 &&
      (std::isfinite(last_processed_stamp_)
           ? newest_imu_cam_s_ >= last_processed_stamp_ - 0.1
           : (ros::WallTime::now() - last_imu_wall_).toSec() < opt_.imu_wait_s + 0.2);
  if (imu_live && newest_imu_cam_s_ < img->header.stamp.toSec()) {
    pending_img_ = img;
    pending_info_ = info;
    ++frames_waited_imu_;
    pending_timer_.stop();  // (re)start the one-shot: it fires imu_wait_s from now
    pending_timer_.start();
    return;
  }
  processImage(img, info);
}

void VoNodelet::flushPendingFrame() {
  if (!pending_img_) return;
  pending_timer_.stop();
  const sensor_msgs::ImageConstPtr img = pending_img_;
  const sensor_msgs::CameraInfoConstPtr info = pending_info_;
  pending_img_.reset();
  pending_info_.reset();
  processImage(img, info);
}

void VoNodelet::processImage(const sensor_msgs::ImageConstPtr& img,
                             const sensor_msgs::CameraInfoConstPtr& info) {
  ++frames_received_;
  // Frames lost to the queue of 1 (CPU starvation) show as gaps in the publisher's seq.
  const uint32_t seq = img->header.seq;
  if (have_seq_ && seq > last_seq_ + 1 && seq - last_seq_ < 100000)
    dropped_seq_gap_ += seq - last_seq_ - 1;
  have_seq_ = seq != 0 || have_seq_;
  last_seq_ = seq;

  if (img->header.frame_id.empty()) {
    NODELET_WARN_ONCE("image header has an empty frame_id; using 'camera'");
    cam_frame_ = "camera";
  } else if (cam_frame_ != img->header.frame_id) {
    cam_frame_ = img->header.frame_id;
    have_T_cam_base_ = false;
  }

  // Samples that arrived before the camera frame was known (the IMU often starts first) go
  // in before this frame, as they would offline.
  drainPendingImu();

  std::string err;
  twv::CameraModel cam;
  if (!twv::cameraModelFromInfo(*info, &cam, &err)) return badInput(err);
  cv::Mat gray;
  if (!to_mono8_.convert(*img, &gray, &err)) return badInput(err);
  if (gray.cols != cam.width || gray.rows != cam.height)
    return badInput("image size " + sizeStr(gray.cols, gray.rows) +
                    " differs from camera_info size " + sizeStr(cam.width, cam.height));
  if (!have_cam_ || !twv::sameCamera(cam, cam_)) {
    if (have_cam_)
      NODELET_WARN("camera changed (%s -> %s, fx %.1f -> %.1f): re-initialising",
                   sizeStr(cam_.width, cam_.height).c_str(), sizeStr(cam.width, cam.height).c_str(),
                   cam_.fx, cam.fx);
    if (!pipeline_->setCamera(cam, &err)) return badInput(err);
    cam_ = cam;
    have_cam_ = true;
  }

  twv::FrameResult r;
  twv::FrameStatus st;
  try {
    st = pipeline_->processFrame(img->header.stamp.toSec(), gray, &r);
  } catch (const std::exception& e) {
    // A bug or an OpenCV assertion in the core must not take the node (and the user's
    // warnings) down: reset and go on with the next frame.
    pipeline_->reset(std::string("pipeline exception: ") + e.what());
    return badInput(std::string("pipeline exception: ") + e.what());
  }
  switch (st) {
    case twv::FrameStatus::kProcessed:
      break;
    case twv::FrameStatus::kSkippedDuplicate:
      ++skipped_duplicate_;
      NODELET_WARN_THROTTLE(2.0, "frame skipped: duplicated stamp %.6f", img->header.stamp.toSec());
      return;
    case twv::FrameStatus::kSkippedBadImage:
      return badInput("pipeline rejected the image (stamp or size)");
    case twv::FrameStatus::kSkippedNoCamera:
      return badInput("pipeline has no valid camera model");
  }
  ++frames_processed_;
  last_processed_stamp_ = img->header.stamp.toSec();
  if (!r.reset_reason.empty()) {
    ++resets_;
    last_reset_reason_ = r.reset_reason;
    NODELET_WARN("pipeline reset at %.3f: %s", img->header.stamp.toSec(), r.reset_reason.c_str());
  }
  last_state_ = r.state;
  last_total_ms_ = r.times.total;
  last_imu_warning_ = r.imu_warning;
  publishOutputs(r, *img, gray);
}

bool VoNodelet::cameraToBase(Eigen::Isometry3d* T_cam_base, std::string* child_frame) {
  if (opt_.base_frame.empty() || opt_.base_frame == cam_frame_) {
    *T_cam_base = Eigen::Isometry3d::Identity();
    *child_frame = cam_frame_;
    return true;
  }
  *child_frame = opt_.base_frame;
  if (!have_T_cam_base_) {
    try {
      // Static mounting: the latest transform is the transform.
      const auto tf = tf_buffer_.lookupTransform(cam_frame_, opt_.base_frame, ros::Time(0));
      T_cam_base_ = tf2::transformToEigen(tf);
      have_T_cam_base_ = true;
    } catch (const tf2::TransformException& e) {
      NODELET_WARN_THROTTLE(2.0, "no tf %s -> %s yet (%s): odometry and tf not published",
                            opt_.base_frame.c_str(), cam_frame_.c_str(), e.what());
      return false;
    }
  }
  *T_cam_base = T_cam_base_;
  return true;
}

void VoNodelet::publishOutputs(const twv::FrameResult& r, const sensor_msgs::Image& img,
                               const cv::Mat& gray) {
  std_msgs::Header h_cam, h_odom;
  h_cam.stamp = h_odom.stamp = img.header.stamp;
  h_cam.frame_id = cam_frame_;
  h_odom.frame_id = opt_.odom_frame;
  const uint32_t dropped =
      static_cast<uint32_t>(dropped_seq_gap_ + skipped_bad_ + skipped_duplicate_);

  // Alerts first: they are what the user waits for.
  {
    auto msg = boost::make_shared<thin_wire_vo::WireAlertArray>();
    twv::toAlertArrayMsg(r, h_odom, msg.get());
    alerts_pub_.publish(msg);
  }
  {
    auto msg = boost::make_shared<thin_wire_vo::TrackingStatus>();
    twv::toStatusMsg(r, dropped, h_cam, msg.get());
    status_pub_.publish(msg);
  }
  if (edges_pub_.getNumSubscribers() > 0) {
    auto msg = boost::make_shared<sensor_msgs::PointCloud2>();
    twv::edgesToCloud(pipeline_->edges(), cam_, h_cam, msg.get());
    edges_pub_.publish(msg);
  }

  Eigen::Isometry3d T_cam_base;
  std::string child;
  const bool pose_ok = r.T_odom_cam.matrix().allFinite();
  if (!pose_ok) NODELET_ERROR_THROTTLE(5.0, "non-finite pose from the pipeline: not published");
  if (pose_ok && cameraToBase(&T_cam_base, &child)) {
    auto odom = boost::make_shared<nav_msgs::Odometry>();
    twv::toOdometryMsg(r, T_cam_base, h_odom, child, odom.get());
    odom_pub_.publish(odom);

    if (opt_.publish_tf) {
      // Never fight another publisher: if our child frame already has a parent other than
      // odom (robot_state_publisher, wheel odometry, ...), do not publish.
      std::string parent;
      if (tf_buffer_._getParent(child, ros::Time(0), parent) && parent != opt_.odom_frame) {
        if (tf_conflict_.empty())
          NODELET_WARN(
              "'%s' already has the tf parent '%s': not publishing %s -> %s (set "
              "~base_frame to the root of that tree)",
              child.c_str(), parent.c_str(), opt_.odom_frame.c_str(), child.c_str());
        tf_conflict_ = child + " has parent " + parent;
      } else {
        tf_conflict_.clear();
        geometry_msgs::TransformStamped t;
        t.header = h_odom;
        t.child_frame_id = child;
        const auto& p = odom->pose.pose;
        t.transform.translation.x = p.position.x;
        t.transform.translation.y = p.position.y;
        t.transform.translation.z = p.position.z;
        t.transform.rotation = p.orientation;
        tf_broadcaster_->sendTransform(t);
      }
    }

    geometry_msgs::PoseStamped ps;
    ps.header = h_odom;
    ps.pose = odom->pose.pose;
    path_poses_.push_back(ps);
    while (static_cast<int>(path_poses_.size()) > opt_.path_max_length) path_poses_.pop_front();
    if (path_pub_.getNumSubscribers() > 0) {
      path_.header.stamp = h_odom.stamp;
      path_.poses.assign(path_poses_.begin(), path_poses_.end());
      path_pub_.publish(path_);
    }
  }

  if (wires_pub_.getNumSubscribers() > 0) {
    auto msg = boost::make_shared<sensor_msgs::PointCloud2>();
    twv::wiresToCloud(r.wires, h_odom, msg.get());
    wires_pub_.publish(msg);
  }
  if (markers_pub_.getNumSubscribers() > 0) {
    auto msg = boost::make_shared<visualization_msgs::MarkerArray>();
    twv::toMarkers(r, h_odom, msg.get());
    markers_pub_.publish(msg);
  }
  if (debug_pub_.getNumSubscribers() > 0) {
    cv_bridge::CvImage out;
    out.header = h_cam;
    out.encoding = "bgr8";
    twv::drawDebugImage(gray, pipeline_->edges(), r, cam_, &out.image);
    debug_pub_.publish(out.toImageMsg());
  }
}

// IMU -> camera extrinsic, in order: tf between the IMU's and the camera's frame_id (a
// dataset_player publishes the dataset's T_BS there), identity when both frames are the
// same, else the pipeline's imu/T_cam_imu parameter.
bool VoNodelet::resolveImuRotation(const std::string& imu_frame) {
  if (imu_rot_resolved_) return true;
  if (imu_frame.empty()) {
    imu_rot_source_ = "parameter imu/T_cam_imu (IMU frame_id empty)";
    return imu_rot_resolved_ = true;
  }
  if (imu_frame == cam_frame_) {
    pipeline_->setImuExtrinsic(Eigen::Isometry3d::Identity());
    imu_rot_source_ = "identity (IMU frame = camera frame)";
    return imu_rot_resolved_ = true;
  }
  if (cam_frame_.empty()) return false;  // wait for the first image to know the camera frame
  if (!imu_wait_started_) {
    imu_wait_started_ = true;
    imu_wait_start_ = ros::WallTime::now();
  }
  try {
    const auto tf = tf_buffer_.lookupTransform(cam_frame_, imu_frame, ros::Time(0));
    pipeline_->setImuExtrinsic(tf2::transformToEigen(tf));
    imu_rot_source_ = "tf " + imu_frame + " -> " + cam_frame_;
    return imu_rot_resolved_ = true;
  } catch (const tf2::TransformException&) {
  }
  if ((ros::WallTime::now() - imu_wait_start_).toSec() > opt_.imu_tf_timeout_s) {
    imu_rot_source_ = "parameter imu/T_cam_imu (no tf " + imu_frame + " -> " + cam_frame_ + ")";
    NODELET_WARN("no tf from IMU frame '%s' to camera frame '%s': using ~imu/T_cam_imu",
                 imu_frame.c_str(), cam_frame_.c_str());
    return imu_rot_resolved_ = true;
  }
  return false;
}

bool VoNodelet::drainPendingImu() {
  if (imu_pending_.empty()) return true;
  if (!resolveImuRotation(imu_pending_.back()->header.frame_id)) return false;
  NODELET_INFO("IMU -> camera rotation from %s", imu_rot_source_.c_str());
  for (const auto& m : imu_pending_) pipeline_->addImu(twv::imuFromMsg(*m));
  imu_pending_.clear();
  return true;
}

void VoNodelet::onImu(const sensor_msgs::ImuConstPtr& msg) {
  ++imu_received_;
  last_imu_wall_ = ros::WallTime::now();
  newest_imu_cam_s_ =
      std::max(newest_imu_cam_s_, msg->header.stamp.toSec() - params_.imu.time_offset_s);
  if (!drainPendingImu() || !resolveImuRotation(msg->header.frame_id)) {
    // Keep the samples (gravity/bias initialisation wants them) until the rotation is known:
    // the first image (its frame_id) or the tf may still be missing. A waiting frame drains
    // them when it is processed.
    imu_pending_.push_back(msg);
    while (imu_pending_.size() > 4000) imu_pending_.pop_front();
  } else {
    pipeline_->addImu(twv::imuFromMsg(*msg));
  }
  if (pending_img_ && newest_imu_cam_s_ >= pending_img_->header.stamp.toSec()) flushPendingFrame();
}

bool VoNodelet::onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  pipeline_->reset("reset service");
  NODELET_WARN("reset requested through ~reset");
  res.success = true;
  res.message = "pipeline reset; depth and motion re-initialise from the next frame";
  return true;
}

void VoNodelet::diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  using diagnostic_msgs::DiagnosticStatus;
  const ros::WallTime now = ros::WallTime::now();
  const bool recent_error =
      !last_error_.empty() && (now - last_error_wall_).toSec() <= opt_.error_hold_s;
  const bool imu_stale = params_.general.use_imu &&
                         (imu_received_ == 0 || (now - last_imu_wall_).toSec() > opt_.imu_stale_s);
  if (recent_error) {
    stat.summary(DiagnosticStatus::ERROR, "bad input: " + last_error_);
  } else if (frames_processed_ == 0) {
    stat.summary(DiagnosticStatus::WARN, "no image processed yet");
  } else if (imu_stale) {
    stat.summary(DiagnosticStatus::WARN, "use_imu is true but no IMU samples: visual only");
  } else if (params_.general.use_imu && !last_imu_warning_.empty()) {
    stat.summary(DiagnosticStatus::WARN, "IMU: " + last_imu_warning_);
  } else if (!tf_conflict_.empty()) {
    stat.summary(DiagnosticStatus::WARN, "tf not published: " + tf_conflict_);
  } else {
    stat.summary(DiagnosticStatus::OK, "running");
  }
  static const char* kStates[] = {"init", "tracking", "lost"};
  stat.add("state", kStates[std::min<int>(2, static_cast<int>(last_state_))]);
  stat.add("frames received", frames_received_);
  stat.add("frames processed", frames_processed_);
  stat.add("frames dropped (seq gaps)", dropped_seq_gap_);
  stat.add("frames skipped (bad input)", skipped_bad_);
  stat.add("frames skipped (duplicate stamp)", skipped_duplicate_);
  stat.add("last error", last_error_.empty() ? std::string("none") : last_error_);
  stat.add("resets", resets_);
  stat.add("last reset reason",
           last_reset_reason_.empty() ? std::string("none") : last_reset_reason_);
  stat.add("last frame ms", last_total_ms_);
  stat.add("imu samples received", imu_received_);
  stat.add("frames that waited for the IMU", frames_waited_imu_);
  stat.add("frames processed after the IMU wait timed out", frames_imu_wait_timeout_);
  stat.add("imu -> camera extrinsic", imu_rot_source_);
  stat.add("imu warning", last_imu_warning_.empty() ? std::string("none") : last_imu_warning_);
  stat.add("camera", have_cam_ ? sizeStr(cam_.width, cam_.height) + " frame " + cam_frame_
                               : std::string("none"));
  stat.add("mono16 shift (bits)", to_mono8_.mono16Shift());
}

}  // namespace thin_wire_vo

PLUGINLIB_EXPORT_CLASS(thin_wire_vo::VoNodelet, nodelet::Nodelet)
