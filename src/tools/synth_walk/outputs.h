// Output writers of synth_walk: rosbag, EuRoC/ASL folder, contact sheet.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/synth/imu_sim.h"
#include "thin_wire_vo/core/synth/scene_config.h"

namespace twv::synth {

class BagOutput {
 public:
  // Throws std::runtime_error when the bag cannot be opened.
  BagOutput(const std::string& path, const CameraModel& cam, const ImuSpec& imu);
  ~BagOutput();
  void writeImu(const SynthImuSample& s);
  void writeFrame(int64_t stamp_ns, const cv::Mat& mono8);
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class EurocOutput {
 public:
  // root = DIR (creates DIR/mav0/...). Throws std::runtime_error on I/O failure.
  EurocOutput(const std::string& root, const CameraModel& cam, const SceneConfig& config);
  void writeImu(const SynthImuSample& s);
  void writeFrame(int64_t stamp_ns, const cv::Mat& mono8);
  void close();

 private:
  std::string cam_dir_;
  std::FILE* cam_csv_ = nullptr;
  std::FILE* imu_csv_ = nullptr;
};

// Grid of thumbnails (label strings drawn on each).
cv::Mat contactSheet(const std::vector<cv::Mat>& frames, const std::vector<std::string>& labels,
                     int columns);

}  // namespace twv::synth
