// camera_node: a small live-camera driver (Debian ships no ROS 1 USB-camera driver).
// OpenCV VideoCapture on a V4L2 device (index or /dev/videoN) or a video file, published
// with image_transport as `image_raw` + `camera_info` (camera_info_manager; calibration
// YAML in camera_calibration format, ~camera_info_url).
#include <camera_info_manager/camera_info_manager.h>
#include <cv_bridge/cv_bridge.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <sensor_msgs/image_encodings.h>
#include <sys/stat.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>

#include "ros_tool_args.h"

namespace {

void printHelp() {
  std::printf(
      "usage: camera_node [ROS remappings and _params]\n"
      "Publishes a V4L2 camera or a video file as image_raw + camera_info (image_transport).\n"
      "  rosrun thin_wire_vo camera_node __ns:=camera _device:=0 \\\n"
      "      _camera_info_url:=file://$(rospack find thin_wire_vo)/config/camera_example.yaml\n"
      "Parameters (private):\n"
      "  ~device           V4L2 index ('0'), device path ('/dev/video0') or video file path\n"
      "  ~fps              frame rate, Hz (default 0 = the device's default / the file's rate)\n"
      "  ~width, ~height   image size (0 = device default / file size; a file is resized)\n"
      "  ~fourcc           V4L2 pixel format to request, e.g. MJPG or YUYV ('' = default)\n"
      "  ~encoding         bgr8 (default) or mono8\n"
      "  ~frame_id         header frame_id (default 'camera_optical')\n"
      "  ~camera_name      name checked against the calibration file (default 'camera')\n"
      "  ~camera_info_url  calibration: file:///path.yaml, package://pkg/path.yaml or a path\n"
      "  ~loop             a file: start again at its end (default false: exit 0 at the end)\n");
}

bool isDigits(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

bool exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

bool isCharDevice(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0 && S_ISCHR(st.st_mode);
}

// Scales a calibration made at another resolution of the same aspect ratio.
bool scaleInfo(sensor_msgs::CameraInfo& ci, int w, int h) {
  if (ci.width == 0 || ci.height == 0) return false;
  const double sx = static_cast<double>(w) / ci.width, sy = static_cast<double>(h) / ci.height;
  if (std::fabs(sx - sy) > 0.01 * sx) return false;
  for (int r = 0; r < 2; ++r) {
    const double s = r == 0 ? sx : sy;
    for (int c = 0; c < 3; ++c) ci.K[3 * r + c] *= s;
    for (int c = 0; c < 4; ++c) ci.P[4 * r + c] *= s;
  }
  ci.width = w;
  ci.height = h;
  return true;
}

class CameraNode {
 public:
  CameraNode(ros::NodeHandle& nh, ros::NodeHandle& pnh) : it_(nh) {
    device_ = "0";
    XmlRpc::XmlRpcValue dev;
    if (pnh.getParam("device", dev)) {  // _device:=0 arrives as an int
      if (dev.getType() == XmlRpc::XmlRpcValue::TypeInt)
        device_ = std::to_string(static_cast<int>(dev));
      else if (dev.getType() == XmlRpc::XmlRpcValue::TypeString)
        device_ = static_cast<std::string>(dev);
      else
        throw std::runtime_error("~device must be a V4L2 index, a device path or a file path");
    }
    pnh.param("fps", fps_, 0.0);
    pnh.param("width", width_, 0);
    pnh.param("height", height_, 0);
    pnh.param<std::string>("fourcc", fourcc_, "");
    pnh.param<std::string>("encoding", encoding_, "bgr8");
    pnh.param<std::string>("frame_id", frame_id_, "camera_optical");
    pnh.param<std::string>("camera_name", camera_name_, "camera");
    pnh.param<std::string>("camera_info_url", info_url_, "");
    pnh.param("loop", loop_, false);
    if (encoding_ != "bgr8" && encoding_ != "mono8")
      throw std::runtime_error("~encoding must be bgr8 or mono8, not '" + encoding_ + "'");
    if (width_ < 0 || height_ < 0 || (width_ > 0) != (height_ > 0))
      throw std::runtime_error("~width and ~height must both be set (> 0) or both be 0");
    if (fps_ < 0.0) throw std::runtime_error("~fps must be >= 0");
    if (!info_url_.empty() && info_url_[0] == '/') info_url_ = "file://" + info_url_;

    openSource();

    cinfo_ = std::make_unique<camera_info_manager::CameraInfoManager>(nh, camera_name_);
    if (!info_url_.empty()) {
      if (!cinfo_->validateURL(info_url_))
        throw std::runtime_error("~camera_info_url '" + info_url_ +
                                 "' is not a file:// or package:// URL");
      if (!cinfo_->loadCameraInfo(info_url_) || !cinfo_->isCalibrated())
        throw std::runtime_error("cannot load the calibration '" + info_url_ +
                                 "' (missing or not in camera_calibration YAML format)");
      ROS_INFO("camera_node: calibration %s", info_url_.c_str());
    } else {
      ROS_WARN(
          "camera_node: no ~camera_info_url: camera_info is uncalibrated (K = 0); the "
          "detector needs a calibration (see config/camera_example.yaml)");
    }
    pub_ = it_.advertiseCamera("image_raw", 2);
  }

  int run() {
    ros::Rate rate(period_hz_ > 0.0 ? period_hz_ : 30.0);
    int failures = 0;
    while (ros::ok()) {
      cv::Mat frame;
      const bool ok = cap_.read(frame) && !frame.empty();
      const ros::Time stamp = ros::Time::now();
      if (!ok) {
        if (is_file_) {
          if (loop_ && frames_ > 0) {
            cap_.set(cv::CAP_PROP_POS_FRAMES, 0);
            if (!cap_.read(frame) || frame.empty()) {
              cap_.release();
              cap_.open(device_, cv::CAP_ANY);
              continue;
            }
          } else {
            ROS_INFO("camera_node: end of %s after %lu frames", device_.c_str(), frames_);
            return frames_ > 0 ? 0 : 1;
          }
        } else {
          if (++failures >= 30) {
            ROS_FATAL("camera_node: %s stopped delivering frames (unplugged?)", device_.c_str());
            return 1;
          }
          ROS_WARN_THROTTLE(2.0, "camera_node: frame grab failed on %s; retrying", device_.c_str());
          ros::Duration(0.05).sleep();
          continue;
        }
      }
      failures = 0;
      publish(frame, stamp);
      ros::spinOnce();
      if (is_file_ || period_hz_ > 0.0) rate.sleep();  // a device paces itself
    }
    return 0;
  }

 private:
  void openSource() {
    std::string dev_path;
    if (isDigits(device_)) {
      dev_path = "/dev/video" + device_;
      if (!exists(dev_path))
        throw std::runtime_error("no camera " + dev_path + " (~device:=" + device_ +
                                 "): is it plugged in? ls /dev/video* lists the cameras");
      cap_.open(std::stoi(device_), cv::CAP_V4L2);
    } else if (!exists(device_)) {
      throw std::runtime_error("~device '" + device_ +
                               "': no such file or device (give a V4L2 index, /dev/videoN or a "
                               "video file)");
    } else if (isCharDevice(device_)) {
      dev_path = device_;
      cap_.open(device_, cv::CAP_V4L2);
    } else {
      is_file_ = true;
      cap_.open(device_, cv::CAP_ANY);
    }
    if (!cap_.isOpened())
      throw std::runtime_error(is_file_ ? "cannot decode video file '" + device_ + "'"
                                        : "cannot open V4L2 device " + dev_path +
                                              " (busy, no permission, or not a camera)");
    if (is_file_) {
      const double file_fps = cap_.get(cv::CAP_PROP_FPS);
      period_hz_ = fps_ > 0.0 ? fps_ : (file_fps > 0.0 && file_fps < 1000.0 ? file_fps : 30.0);
      ROS_INFO("camera_node: file %s (%.0fx%.0f, %.2f fps in the file), publishing at %.2f Hz%s",
               device_.c_str(), cap_.get(cv::CAP_PROP_FRAME_WIDTH),
               cap_.get(cv::CAP_PROP_FRAME_HEIGHT), file_fps, period_hz_, loop_ ? ", looped" : "");
    } else {
      if (fourcc_.size() == 4)
        cap_.set(cv::CAP_PROP_FOURCC,
                 cv::VideoWriter::fourcc(fourcc_[0], fourcc_[1], fourcc_[2], fourcc_[3]));
      else if (!fourcc_.empty())
        ROS_WARN("camera_node: ~fourcc '%s' is not 4 characters; ignored", fourcc_.c_str());
      if (width_ > 0) {
        cap_.set(cv::CAP_PROP_FRAME_WIDTH, width_);
        cap_.set(cv::CAP_PROP_FRAME_HEIGHT, height_);
      }
      if (fps_ > 0.0) cap_.set(cv::CAP_PROP_FPS, fps_);
      period_hz_ = 0.0;  // VideoCapture::read blocks until the device's next frame
      ROS_INFO("camera_node: V4L2 %s: %.0fx%.0f at %.1f fps", dev_path.c_str(),
               cap_.get(cv::CAP_PROP_FRAME_WIDTH), cap_.get(cv::CAP_PROP_FRAME_HEIGHT),
               cap_.get(cv::CAP_PROP_FPS));
    }
  }

  void publish(cv::Mat& frame, const ros::Time& stamp) {
    if (width_ > 0 && (frame.cols != width_ || frame.rows != height_)) {
      if (!warned_resize_)
        ROS_INFO("camera_node: resizing %dx%d frames to %dx%d", frame.cols, frame.rows, width_,
                 height_);
      warned_resize_ = true;
      cv::resize(frame, frame, cv::Size(width_, height_), 0, 0, cv::INTER_AREA);
    }
    cv::Mat out;
    if (encoding_ == "mono8") {
      if (frame.channels() == 3)
        cv::cvtColor(frame, out, cv::COLOR_BGR2GRAY);
      else if (frame.channels() == 4)
        cv::cvtColor(frame, out, cv::COLOR_BGRA2GRAY);
      else
        out = frame;
    } else {
      if (frame.channels() == 1)
        cv::cvtColor(frame, out, cv::COLOR_GRAY2BGR);
      else if (frame.channels() == 4)
        cv::cvtColor(frame, out, cv::COLOR_BGRA2BGR);
      else
        out = frame;
    }
    if (out.depth() != CV_8U) out.convertTo(out, CV_8U);

    std_msgs::Header header;
    header.stamp = stamp;
    header.frame_id = frame_id_;
    sensor_msgs::ImagePtr img = cv_bridge::CvImage(header, encoding_, out).toImageMsg();

    sensor_msgs::CameraInfoPtr ci(new sensor_msgs::CameraInfo(cinfo_->getCameraInfo()));
    if (ci->width != static_cast<uint32_t>(out.cols) ||
        ci->height != static_cast<uint32_t>(out.rows)) {
      if (cinfo_->isCalibrated()) {
        const unsigned cw = ci->width, ch = ci->height;
        if (scaleInfo(*ci, out.cols, out.rows)) {
          if (!warned_info_)
            ROS_WARN("camera_node: calibration is for %ux%u, images are %dx%d: scaling K and P", cw,
                     ch, out.cols, out.rows);
        } else if (!warned_info_) {
          ROS_ERROR(
              "camera_node: calibration is for %ux%u but images are %dx%d (other aspect "
              "ratio): camera_info will not match; recalibrate or set ~width/~height",
              cw, ch, out.cols, out.rows);
        }
        warned_info_ = true;
      } else {
        ci->width = out.cols;
        ci->height = out.rows;
      }
    }
    ci->header = header;
    pub_.publish(img, ci);
    ++frames_;
  }

  image_transport::ImageTransport it_;
  image_transport::CameraPublisher pub_;
  std::unique_ptr<camera_info_manager::CameraInfoManager> cinfo_;
  cv::VideoCapture cap_;
  std::string device_, fourcc_, encoding_, frame_id_, camera_name_, info_url_;
  double fps_ = 0.0, period_hz_ = 30.0;
  int width_ = 0, height_ = 0;
  bool loop_ = false, is_file_ = false, warned_resize_ = false, warned_info_ = false;
  unsigned long frames_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  const int rc = twv::handleRosToolArgs(argc, argv, "camera_node", printHelp);
  if (rc >= 0) return rc;
  ros::init(argc, argv, "camera_node");
  ros::NodeHandle nh, pnh("~");
  try {
    CameraNode node(nh, pnh);
    return node.run();
  } catch (const std::exception& e) {
    ROS_FATAL("camera_node: %s", e.what());
    return 1;
  }
}
