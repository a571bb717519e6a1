#include "outputs.h"

#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>

#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace twv::synth {
namespace {
ros::Time toRos(int64_t ns) {
  ros::Time t;
  t.fromNSec(static_cast<uint64_t>(ns));
  return t;
}
}  // namespace

struct BagOutput::Impl {
  rosbag::Bag bag;
  sensor_msgs::CameraInfo info;
  double gyro_var = 0, accel_var = 0;
  uint32_t seq = 0, imu_seq = 0;
};

BagOutput::BagOutput(const std::string& path, const CameraModel& cam, const ImuSpec& imu)
    : impl_(new Impl) {
  try {
    impl_->bag.open(path, rosbag::bagmode::Write);
    impl_->bag.setCompression(rosbag::compression::LZ4);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot write bag '" + path + "': " + e.what());
  }
  sensor_msgs::CameraInfo& ci = impl_->info;
  ci.header.frame_id = "cam0";
  ci.width = cam.width;
  ci.height = cam.height;
  ci.distortion_model = "plumb_bob";
  ci.D = {cam.k1, cam.k2, cam.p1, cam.p2, cam.k3};
  ci.K = {cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1};
  ci.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  ci.P = {cam.fx, 0, cam.cx, 0, 0, cam.fy, cam.cy, 0, 0, 0, 1, 0};
  impl_->gyro_var = imu.gyro_noise_density * imu.gyro_noise_density * imu.rate_hz;
  impl_->accel_var = imu.accel_noise_density * imu.accel_noise_density * imu.rate_hz;
}

BagOutput::~BagOutput() { close(); }

void BagOutput::writeImu(const SynthImuSample& s) {
  sensor_msgs::Imu m;
  m.header.stamp = toRos(s.stamp_ns);
  m.header.frame_id = "cam0";
  m.header.seq = impl_->imu_seq++;
  m.orientation.w = 1.0;
  m.orientation_covariance[0] = -1.0;  // no orientation estimate
  m.angular_velocity.x = s.gyro.x();
  m.angular_velocity.y = s.gyro.y();
  m.angular_velocity.z = s.gyro.z();
  m.linear_acceleration.x = s.accel.x();
  m.linear_acceleration.y = s.accel.y();
  m.linear_acceleration.z = s.accel.z();
  for (int k = 0; k < 3; ++k) {
    m.angular_velocity_covariance[4 * k] = impl_->gyro_var;
    m.linear_acceleration_covariance[4 * k] = impl_->accel_var;
  }
  impl_->bag.write("/imu0", m.header.stamp, m);
}

void BagOutput::writeFrame(int64_t stamp_ns, const cv::Mat& mono8) {
  sensor_msgs::Image img;
  img.header.stamp = toRos(stamp_ns);
  img.header.frame_id = "cam0";
  img.header.seq = impl_->seq;
  img.height = mono8.rows;
  img.width = mono8.cols;
  img.encoding = "mono8";
  img.is_bigendian = 0;
  img.step = mono8.cols;
  img.data.resize(static_cast<size_t>(mono8.rows) * mono8.cols);
  for (int r = 0; r < mono8.rows; ++r)
    std::copy(mono8.ptr<uint8_t>(r), mono8.ptr<uint8_t>(r) + mono8.cols,
              img.data.begin() + static_cast<size_t>(r) * mono8.cols);
  sensor_msgs::CameraInfo ci = impl_->info;
  ci.header.stamp = img.header.stamp;
  ci.header.seq = impl_->seq++;
  impl_->bag.write("/cam0/image_raw", img.header.stamp, img);
  impl_->bag.write("/cam0/camera_info", ci.header.stamp, ci);
}

void BagOutput::close() {
  if (impl_ && impl_->bag.isOpen()) impl_->bag.close();
}

EurocOutput::EurocOutput(const std::string& root, const CameraModel& cam,
                         const SceneConfig& config) {
  namespace fs = std::filesystem;
  const std::string mav = root + "/mav0";
  cam_dir_ = mav + "/cam0/data";
  std::error_code ec;
  fs::create_directories(cam_dir_, ec);
  fs::create_directories(mav + "/imu0", ec);
  if (ec) throw std::runtime_error("cannot create '" + mav + "': " + ec.message());
  auto open = [](const std::string& p) {
    std::FILE* f = std::fopen(p.c_str(), "w");
    if (!f) throw std::runtime_error("cannot write '" + p + "'");
    return f;
  };
  std::FILE* body = open(mav + "/body.yaml");
  std::fprintf(
      body, "%%YAML:1.0\ncomment: synth_walk chest-mounted camera; body = camera optical frame\n");
  std::fclose(body);
  std::FILE* cs = open(mav + "/cam0/sensor.yaml");
  std::fprintf(
      cs,
      "%%YAML:1.0\n# General sensor definitions.\nsensor_type: camera\n"
      "comment: synth_walk camera (scene %s, seed %d)\n\n"
      "# Sensor extrinsics wrt. the body-frame.\nT_BS:\n  cols: 4\n  rows: 4\n"
      "  data: [1.0, 0.0, 0.0, 0.0,\n         0.0, 1.0, 0.0, 0.0,\n"
      "         0.0, 0.0, 1.0, 0.0,\n         0.0, 0.0, 0.0, 1.0]\n\n"
      "# Camera specific definitions.\nrate_hz: %g\nresolution: [%d, %d]\n"
      "camera_model: pinhole\nintrinsics: [%.6f, %.6f, %.6f, %.6f] #fu, fv, cu, cv\n"
      "distortion_model: radial-tangential\ndistortion_coefficients: [0.0, 0.0, 0.0, 0.0]\n",
      config.name.c_str(), config.seed, config.camera.fps, cam.width, cam.height, cam.fx, cam.fy,
      cam.cx, cam.cy);
  std::fclose(cs);
  std::FILE* is = open(mav + "/imu0/sensor.yaml");
  const ImuSpec& m = config.imu;
  std::fprintf(
      is,
      "%%YAML:1.0\n#Default imu sensor yaml file\nsensor_type: imu\n"
      "comment: synth_walk IMU (phone grade), axes = camera optical frame\n\n"
      "# Sensor extrinsics wrt. the body-frame.\nT_BS:\n  cols: 4\n  rows: 4\n"
      "  data: [1.0, 0.0, 0.0, 0.0,\n         0.0, 1.0, 0.0, 0.0,\n"
      "         0.0, 0.0, 1.0, 0.0,\n         0.0, 0.0, 0.0, 1.0]\n"
      "rate_hz: %g\n\n# inertial sensor noise model parameters (static)\n"
      "gyroscope_noise_density: %.6e     # [ rad / s / sqrt(Hz) ]   ( gyro \"white noise\" )\n"
      "gyroscope_random_walk: %.6e       # [ rad / s^2 / sqrt(Hz) ] ( gyro bias diffusion )\n"
      "accelerometer_noise_density: %.6e  # [ m / s^2 / sqrt(Hz) ]   ( accel \"white noise\" )\n"
      "accelerometer_random_walk: %.6e  # [ m / s^3 / sqrt(Hz) ].  ( accel bias diffusion )\n",
      m.rate_hz, m.gyro_noise_density, m.gyro_random_walk, m.accel_noise_density,
      m.accel_random_walk);
  std::fclose(is);
  cam_csv_ = open(mav + "/cam0/data.csv");
  std::fprintf(cam_csv_, "#timestamp [ns],filename\n");
  imu_csv_ = open(mav + "/imu0/data.csv");
  std::fprintf(imu_csv_,
               "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
               "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n");
}

void EurocOutput::writeImu(const SynthImuSample& s) {
  std::fprintf(imu_csv_, "%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
               static_cast<long long>(s.stamp_ns), s.gyro.x(), s.gyro.y(), s.gyro.z(), s.accel.x(),
               s.accel.y(), s.accel.z());
}

void EurocOutput::writeFrame(int64_t stamp_ns, const cv::Mat& mono8) {
  const std::string name = std::to_string(stamp_ns) + ".png";
  if (!cv::imwrite(cam_dir_ + "/" + name, mono8))
    throw std::runtime_error("cannot write " + cam_dir_ + "/" + name);
  std::fprintf(cam_csv_, "%lld,%s\n", static_cast<long long>(stamp_ns), name.c_str());
}

void EurocOutput::close() {
  if (cam_csv_) std::fclose(cam_csv_);
  if (imu_csv_) std::fclose(imu_csv_);
  cam_csv_ = imu_csv_ = nullptr;
}

cv::Mat contactSheet(const std::vector<cv::Mat>& frames, const std::vector<std::string>& labels,
                     int columns) {
  if (frames.empty()) return cv::Mat();
  const int tw = frames[0].cols / 2, th = frames[0].rows / 2;
  const int rows = (static_cast<int>(frames.size()) + columns - 1) / columns;
  cv::Mat sheet(rows * (th + 2), columns * (tw + 2), CV_8UC3, cv::Scalar(40, 40, 40));
  for (size_t k = 0; k < frames.size(); ++k) {
    cv::Mat small, color;
    cv::resize(frames[k], small, cv::Size(tw, th), 0, 0, cv::INTER_AREA);
    cv::cvtColor(small, color, cv::COLOR_GRAY2BGR);
    if (k < labels.size()) {
      cv::putText(color, labels[k], cv::Point(4, 14), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                  cv::Scalar(0, 0, 0), 3);
      cv::putText(color, labels[k], cv::Point(4, 14), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                  cv::Scalar(0, 255, 255), 1);
    }
    const int r = static_cast<int>(k) / columns, c = static_cast<int>(k) % columns;
    color.copyTo(sheet(cv::Rect(c * (tw + 2) + 1, r * (th + 2) + 1, tw, th)));
  }
  return sheet;
}

}  // namespace twv::synth
