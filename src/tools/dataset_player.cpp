// Plays a rosbag, an EuRoC/ASL folder or a phone recording on the detector's input topics,
// with the data's own stamps and /clock; or converts a folder dataset into a rosbag.
//
//   rosrun thin_wire_vo dataset_player _input:=PATH [_rate:=1.0] ...
//   rosrun thin_wire_vo dataset_player PATH            (same, input as argument)
//   rosrun thin_wire_vo dataset_player --to-bag DIR OUT.bag [--mono] [--frame-id F]
//
// Publishes (names relative to the node's namespace, where the detector listens):
//   image + camera_info  image_transport CameraPublisher (mono8, or bgr8 for colour
//                        sources unless ~mono)
//   imu                  sensor_msgs/Imu
//   /clock               rosgraph_msgs/Clock (data time, for use_sim_time)
//   /tf_static           camera -> IMU extrinsic, when the dataset gives it
// Services: ~pause, ~resume (std_srvs/Trigger).
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/static_transform_broadcaster.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <iostream>
#include <mutex>
#include <opencv2/imgproc.hpp>

#include "thin_wire_vo/TrackingStatus.h"
#include "thin_wire_vo/dataset/dataset.h"

using namespace twv;

namespace {

const char* kUsage =
    "usage: dataset_player [PATH] [ROS remappings and _param:=value ...]\n"
    "       dataset_player --to-bag DIR OUT.bag [--mono] [--frame-id F]\n"
    "Plays a rosbag, EuRoC/ASL folder or phone recording on `image` (+ `camera_info`,\n"
    "image_transport), `imu` and /clock with the data's stamps (for use_sim_time).\n"
    "Private parameters:\n"
    "  ~input (string)        the dataset (or the PATH argument)\n"
    "  ~rate (1.0)            playback speed factor; 0 = as fast as possible\n"
    "  ~start (0.0)           s, offset from the start of the data\n"
    "  ~duration (0.0)        s to play; 0 = to the end\n"
    "  ~loop (false)          start again at the end; stamps keep increasing across loops\n"
    "  ~mono (false)          publish mono8 even for colour sources\n"
    "  ~scale (1.0)           resize factor of the images (camera_info scaled too)\n"
    "  ~frame_id ('')         override of the image frame_id ('' = from the data)\n"
    "  ~imu_frame_id ('')     override of the IMU frame_id\n"
    "  ~use_imu (true)        publish the IMU\n"
    "  ~publish_clock (true)  publish /clock\n"
    "  ~publish_tf (true)     publish the camera-IMU extrinsic on /tf_static if known\n"
    "  ~latch (false)         at the end keep running with latched last image/camera_info\n"
    "                         instead of exiting\n"
    "  ~wait_for_subscriber (2.0)  s to wait for subscribers on image and imu before playing\n"
    "  ~lockstep_status ('')  a detector's TrackingStatus topic (e.g. /thin_wire_vo/status):\n"
    "                         after each image, wait for its status before playing on, so that\n"
    "                         no frame is dropped and the run does not depend on timing\n"
    "  ~lockstep_timeout_s (5.0)  s (wall) to wait for that status, then play on\n"
    "  ~image_topic, ~camera_info_topic, ~imu_topic ('')  rosbag topics to read ('' = by type)\n"
    "Services: ~pause, ~resume (std_srvs/Trigger).\n"
    "--to-bag writes /cam0/image_raw, /cam0/camera_info, /imu0 (+ /tf_static), no master needed.\n";

sensor_msgs::CameraInfo toCameraInfo(const CameraModel& c, const std_msgs::Header& h) {
  sensor_msgs::CameraInfo ci;
  ci.header = h;
  ci.width = c.width;
  ci.height = c.height;
  ci.distortion_model = "plumb_bob";
  ci.D = {c.k1, c.k2, c.p1, c.p2, c.k3};
  ci.K = {c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1};
  ci.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  ci.P = {c.fx, 0, c.cx, 0, 0, c.fy, c.cy, 0, 0, 0, 1, 0};
  return ci;
}

int toBag(int argc, char** argv) {
  std::string in, out, frame_id;
  bool mono = false;
  for (int i = 2; i < argc; ++i) {
    const std::string s = argv[i];
    if (s == "--mono") {
      mono = true;
    } else if (s == "--frame-id") {
      if (i + 1 >= argc) {
        std::cerr << "dataset_player: --frame-id needs a value\n";
        return 2;
      }
      frame_id = argv[++i];
    } else if (s.rfind("--", 0) == 0) {
      std::cerr << "dataset_player: unknown option '" << s << "' for --to-bag (see --help)\n";
      return 2;
    } else if (in.empty()) {
      in = s;
    } else if (out.empty()) {
      out = s;
    } else {
      std::cerr << "dataset_player: --to-bag takes DIR OUT.bag, extra argument '" << s << "'\n";
      return 2;
    }
  }
  if (in.empty() || out.empty()) {
    std::cerr
        << "dataset_player: usage: dataset_player --to-bag DIR OUT.bag [--mono] [--frame-id F]\n";
    return 2;
  }
  std::string err;
  const InputKind kind = detectInputKind(in, &err);
  if (kind == InputKind::kUnknown) {
    std::cerr << "dataset_player: " << err << "\n";
    return 1;
  }
  if (kind == InputKind::kRosbag) {
    std::cerr << "dataset_player: --to-bag converts a folder dataset; " << in
              << " is already a bag\n";
    return 1;
  }
  DatasetOptions o;
  o.keep_color = !mono;
  auto reader = openDataset(in, o, &err);
  if (!reader) {
    std::cerr << "dataset_player: " << err << "\n";
    return 1;
  }
  BagWriteOptions w;
  w.mono = mono;
  w.frame_id = frame_id;
  BagWriteResult res;
  if (!writeRosbag(reader.get(), out, w, &res, &err)) {
    std::cerr << "dataset_player: " << err << "\n";
    return 1;
  }
  std::cout << "dataset_player: wrote " << out << ": " << res.frames << " frames on "
            << w.image_topic << " + " << w.camera_info_topic << ", " << res.imu
            << " IMU samples on " << w.imu_topic
            << (reader->hasTCamImu() ? ", extrinsic on /tf_static" : "") << " ("
            << reader->stats().frames_missing + reader->stats().frames_corrupt
            << " frames skipped)\n";
  return 0;
}

class Player {
 public:
  Player() : pnh_("~"), it_(nh_) {}
  int run(const std::string& input_arg);

 private:
  bool pause(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    paused_ = true;
    res.success = true;
    res.message = "paused";
    return true;
  }
  bool resume(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    paused_ = false;
    res.success = true;
    res.message = "resumed";
    return true;
  }
  void publishClock(double t) {
    if (!publish_clock_) return;
    rosgraph_msgs::Clock c;
    c.clock = ros::Time(std::max(t, 1e-9));
    clock_pub_.publish(c);
  }
  // Sleeps until data time t is due (honouring pause); false on shutdown.
  bool waitUntil(double t);

  ros::NodeHandle nh_, pnh_;
  image_transport::ImageTransport it_;
  image_transport::CameraPublisher cam_pub_;
  ros::Publisher imu_pub_, clock_pub_;
  std::atomic<bool> paused_{false};
  bool publish_clock_ = true;
  double rate_ = 1.0;
  // Pacing: data time t is due at wall0_ + (t - t0_) / rate_ (+ time spent paused).
  ros::WallTime wall0_;
  double t0_ = 0.0;
  // Lock-step: stamp of the newest status of the detector (s), written by the spinner thread.
  std::mutex status_mutex_;
  double status_stamp_ = -1e300;
  void onStatus(const thin_wire_vo::TrackingStatus::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(status_mutex_);
    status_stamp_ = std::max(status_stamp_, m->header.stamp.toSec());
  }
  // Waits (wall time, pausing the pacing clock) until the detector answered the frame of
  // stamp t; false on timeout.
  bool waitForStatus(double t, double timeout_s) {
    const ros::WallTime w0 = ros::WallTime::now();
    bool ok = false;
    while (ros::ok()) {
      {
        std::lock_guard<std::mutex> lock(status_mutex_);
        ok = status_stamp_ >= t - 1e-9;
      }
      if (ok || (ros::WallTime::now() - w0).toSec() > timeout_s) break;
      ros::WallDuration(0.001).sleep();
    }
    wall0_ += ros::WallTime::now() - w0;  // waiting does not count as playing time
    return ok;
  }
};

bool Player::waitUntil(double t) {
  if (rate_ <= 0) {
    while (paused_ && ros::ok()) ros::WallDuration(0.02).sleep();
    return ros::ok();
  }
  while (ros::ok()) {
    if (paused_) {
      const ros::WallTime p0 = ros::WallTime::now();
      while (paused_ && ros::ok()) ros::WallDuration(0.02).sleep();
      wall0_ += ros::WallTime::now() - p0;  // the pause does not count as playing time
      continue;
    }
    const ros::WallTime due = wall0_ + ros::WallDuration((t - t0_) / rate_);
    const ros::WallDuration left = due - ros::WallTime::now();
    if (left <= ros::WallDuration(0)) return true;
    std::min(left, ros::WallDuration(0.02)).sleep();
  }
  return false;
}

int Player::run(const std::string& input_arg) {
  std::string input = input_arg, frame_id, imu_frame_id;
  double start = 0.0, duration = 0.0, scale = 1.0, wait_sub = 2.0;
  bool loop = false, mono = false, latch = false, use_imu = true, publish_tf = true;
  if (input.empty()) pnh_.getParam("input", input);
  pnh_.param("rate", rate_, 1.0);
  pnh_.param("start", start, 0.0);
  pnh_.param("duration", duration, 0.0);
  pnh_.param("loop", loop, false);
  pnh_.param("mono", mono, false);
  pnh_.param("scale", scale, 1.0);
  pnh_.param("frame_id", frame_id, std::string());
  pnh_.param("imu_frame_id", imu_frame_id, std::string());
  pnh_.param("use_imu", use_imu, true);
  pnh_.param("publish_clock", publish_clock_, true);
  pnh_.param("publish_tf", publish_tf, true);
  pnh_.param("latch", latch, false);
  pnh_.param("wait_for_subscriber", wait_sub, 2.0);
  std::string lockstep_status;
  double lockstep_timeout = 5.0;
  pnh_.param("lockstep_status", lockstep_status, std::string());
  pnh_.param("lockstep_timeout_s", lockstep_timeout, 5.0);
  DatasetOptions o;
  pnh_.param("image_topic", o.image_topic, std::string());
  pnh_.param("camera_info_topic", o.camera_info_topic, std::string());
  pnh_.param("imu_topic", o.imu_topic, std::string());
  o.keep_color = !mono;
  o.read_imu = use_imu;
  o.warn = [](const std::string& s) { ROS_WARN("dataset_player: %s", s.c_str()); };

  if (input.empty()) {
    ROS_FATAL("dataset_player: no input (set ~input or give PATH; see --help)");
    return 2;
  }
  if (!(scale > 0.0 && scale <= 8.0) || !(rate_ >= 0.0) || !(start >= 0.0) || !(duration >= 0.0)) {
    ROS_FATAL("dataset_player: need 0 < ~scale <= 8, ~rate >= 0, ~start >= 0, ~duration >= 0");
    return 2;
  }
  std::string err;
  auto reader = openDataset(input, o, &err);
  if (!reader) {
    ROS_FATAL("dataset_player: %s", err.c_str());
    return 1;
  }
  ROS_INFO("dataset_player: %s, %d frames", reader->description().c_str(),
           reader->framesExpected());

  cam_pub_ = it_.advertiseCamera("image", 5, latch);
  if (use_imu) imu_pub_ = nh_.advertise<sensor_msgs::Imu>("imu", 400);
  if (publish_clock_) clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>("/clock", 10);
  ros::ServiceServer s_pause = pnh_.advertiseService("pause", &Player::pause, this);
  ros::ServiceServer s_resume = pnh_.advertiseService("resume", &Player::resume, this);
  ros::Subscriber status_sub;
  if (!lockstep_status.empty())
    status_sub = nh_.subscribe(lockstep_status, 10, &Player::onStatus, this);
  ros::AsyncSpinner spinner(1);  // services (and lock-step statuses) while the main thread plays
  spinner.start();

  const std::string cam_frame = frame_id.empty() ? reader->imageFrameId() : frame_id;
  const std::string imu_frame = imu_frame_id.empty() ? reader->imuFrameId() : imu_frame_id;
  tf2_ros::StaticTransformBroadcaster tf_static;
  if (publish_tf && reader->hasTCamImu() && !cam_frame.empty() && !imu_frame.empty()) {
    geometry_msgs::TransformStamped ts;
    ts.header.stamp = ros::Time(std::max(reader->startTime(), 1e-9));
    ts.header.frame_id = cam_frame;  // parent camera, child IMU: maps IMU points to the camera
    ts.child_frame_id = imu_frame;
    const Eigen::Isometry3d& T = reader->T_cam_imu();
    const Eigen::Quaterniond q(T.linear());
    ts.transform.translation.x = T.translation().x();
    ts.transform.translation.y = T.translation().y();
    ts.transform.translation.z = T.translation().z();
    ts.transform.rotation.x = q.x();
    ts.transform.rotation.y = q.y();
    ts.transform.rotation.z = q.z();
    ts.transform.rotation.w = q.w();
    tf_static.sendTransform(ts);
  }

  const ros::WallTime wait_end = ros::WallTime::now() + ros::WallDuration(wait_sub);
  // Wait for the detector's image (and, if published, IMU) subscriptions so that the first
  // messages are not lost; a detector without IMU just costs the timeout.
  while (ros::ok() && ros::WallTime::now() < wait_end &&
         (cam_pub_.getNumSubscribers() == 0 || (use_imu && imu_pub_.getNumSubscribers() == 0) ||
          (status_sub && status_sub.getNumPublishers() == 0)))
    ros::WallDuration(0.02).sleep();

  const double t_begin = reader->startTime() + start;
  const double t_stop = duration > 0 ? t_begin + duration : std::numeric_limits<double>::infinity();
  double loop_offset = 0.0;  // s added to stamps in later loops so time keeps increasing
  int frames = 0, loops = 0, lockstep_timeouts = 0;
  DatasetEvent ev;
  bool first = true;
  while (ros::ok()) {
    reader->seek(t_begin);
    double last_t = t_begin;
    while (ros::ok() && reader->next(&ev)) {
      if (ev.t < t_begin) continue;
      if (ev.t > t_stop) break;
      const double t = ev.t + loop_offset;
      if (first) {
        wall0_ = ros::WallTime::now();
        t0_ = t;
        first = false;
      }
      if (!waitUntil(t)) break;
      last_t = ev.t;
      publishClock(t);
      const ros::Time stamp(std::max(t, 1e-9));
      if (ev.type == EventType::kImu) {
        sensor_msgs::Imu m;
        m.header.stamp = stamp;
        m.header.frame_id = imu_frame;
        m.orientation_covariance[0] = -1;  // no orientation estimate
        m.angular_velocity.x = ev.imu.gyro.x();
        m.angular_velocity.y = ev.imu.gyro.y();
        m.angular_velocity.z = ev.imu.gyro.z();
        m.linear_acceleration.x = ev.imu.accel.x();
        m.linear_acceleration.y = ev.imu.accel.y();
        m.linear_acceleration.z = ev.imu.accel.z();
        imu_pub_.publish(m);
      } else if (ev.type == EventType::kImage) {
        cv::Mat img = (!mono && !ev.color.empty()) ? ev.color : ev.gray;
        CameraModel cam = ev.camera;
        if (scale != 1.0) {
          cv::Mat small;
          const cv::Size size(std::max(1, static_cast<int>(std::lround(img.cols * scale))),
                              std::max(1, static_cast<int>(std::lround(img.rows * scale))));
          cv::resize(img, small, size, 0, 0, scale < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
          img = small;
          cam = cam.scaled(double(size.width) / ev.gray.cols, double(size.height) / ev.gray.rows);
          cam.width = size.width;
          cam.height = size.height;
        }
        sensor_msgs::ImagePtr im(new sensor_msgs::Image);
        im->header.stamp = stamp;
        im->header.seq = frames;
        im->header.frame_id = cam_frame;
        im->encoding = img.channels() == 3 ? "bgr8" : "mono8";
        im->width = img.cols;
        im->height = img.rows;
        im->step = static_cast<uint32_t>(img.cols * img.elemSize());
        im->data.resize(size_t(im->step) * im->height);
        for (int r = 0; r < img.rows; ++r)
          std::memcpy(&im->data[size_t(r) * im->step], img.ptr(r), im->step);
        sensor_msgs::CameraInfoPtr ci(new sensor_msgs::CameraInfo(toCameraInfo(cam, im->header)));
        cam_pub_.publish(im, ci);
        ++frames;
        if (status_sub && !waitForStatus(t, lockstep_timeout)) {
          ++lockstep_timeouts;
          ROS_WARN_THROTTLE(5.0, "dataset_player: no status from %s for frame %.3f within %.1f s",
                            lockstep_status.c_str(), t, lockstep_timeout);
        }
      }
    }
    if (!reader->error().empty()) ROS_ERROR("dataset_player: %s", reader->error().c_str());
    ++loops;
    if (!loop || frames == 0) break;
    loop_offset += (last_t - t_begin) + 0.1;  // next loop starts 0.1 s after this one ended
    ROS_INFO("dataset_player: loop %d done (%d frames so far)", loops, frames);
  }
  const DatasetStats& st = reader->stats();
  ROS_INFO(
      "dataset_player: played %d frames (%d loops), %d IMU samples; skipped %d missing, %d "
      "corrupt, %d bad-encoding frames",
      frames, loops, st.imu_samples, st.frames_missing, st.frames_corrupt, st.frames_bad_encoding);
  if (status_sub)
    ROS_INFO("dataset_player: lock-step on %s, %d frames without a status in time",
             lockstep_status.c_str(), lockstep_timeouts);
  if (latch && ros::ok()) {
    ROS_INFO("dataset_player: end of data, latching (Ctrl-C to quit)");
    ros::waitForShutdown();
  } else {
    ros::WallDuration(0.3).sleep();  // let the last messages leave the queues
  }
  spinner.stop();
  return reader->error().empty() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
      std::cout << kUsage;
      return 0;
    }
  if (argc >= 2 && !std::strcmp(argv[1], "--to-bag")) return toBag(argc, argv);
  ros::init(argc, argv, "dataset_player");
  std::vector<std::string> args;
  ros::removeROSArgs(argc, argv, args);
  std::string input;
  for (size_t i = 1; i < args.size(); ++i) {
    if (args[i].rfind("--", 0) == 0) {
      std::cerr << "dataset_player: unknown option '" << args[i] << "' (see --help)\n";
      return 2;
    }
    if (!input.empty()) {
      std::cerr << "dataset_player: more than one input path given\n";
      return 2;
    }
    input = args[i];
  }
  Player p;
  return p.run(input);
}
