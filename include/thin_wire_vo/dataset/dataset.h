// Dataset readers: one time-ordered stream of events (image frames, IMU samples,
// camera_info) from a rosbag, an EuRoC/ASL folder or a phone recording (the thesis' form).
// Used by process_dataset and dataset_player; no ROS runtime (rosbag is read as a file).
//
// Ordering: events come in increasing stamp; an IMU sample or camera_info with the same
// stamp as a frame comes before the frame (so a consumer has integrated the IMU up to the
// frame when it sees the frame). Folder readers sort everything by stamp and report rows
// that were out of order; the bag reader preloads IMU and camera_info (small) and merges
// them with the images, which keep the bag's order (out-of-order image stamps are
// reported, not hidden).
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/pipeline/types.h"

namespace twv {

enum class InputKind { kUnknown = 0, kRosbag, kEuroc, kPhone };
const char* inputKindName(InputKind k);  // "rosbag", "euroc", "phone", "unknown"

// From the path alone: a file *.bag -> rosbag; a folder with mav0/ (or that is mav0) ->
// EuRoC; a folder with image files (directly or in one subfolder) + a *.csv + a *.yaml ->
// phone. kUnknown + a one-line reason otherwise.
InputKind detectInputKind(const std::string& path, std::string* error);

struct DatasetOptions {
  // rosbag topics; empty = found by message type when the bag has exactly one topic of it
  // (sensor_msgs/Image or CompressedImage, CameraInfo, Imu).
  std::string image_topic, camera_info_topic, imu_topic;
  bool keep_color = false;  // also fill DatasetEvent::color (bgr8) for colour sources
  bool read_imu = true;     // false: no IMU events (and no IMU file needed)
  // Warnings (skipped frames, bad rows...). Default: "[dataset] warning: ..." on stderr.
  // At most max_warnings are passed on; later ones are only counted in DatasetStats.
  std::function<void(const std::string&)> warn;
  int max_warnings = 30;
};

enum class EventType { kImage, kImu, kCameraInfo };

struct DatasetEvent {
  EventType type = EventType::kImage;
  double t = 0.0;        // s, the data's own stamp (header stamp / file stamp)
  std::string frame_id;  // sensor frame ("cam0", "imu0", or the bag's header frame_id)
  // kImage
  cv::Mat gray;                 // CV_8UC1, always
  cv::Mat color;                // CV_8UC3 bgr8, only with keep_color and a colour source
  std::string source_encoding;  // "mono8", "mono16", "rgb8", "bgr8", "rgba8", "bgra8", "png"...
  int frame_index = 0;          // 0-based index among the frames listed in the dataset
  // kImage: the camera model in force for this frame (has_camera false if none known yet);
  // kCameraInfo: the new camera model.
  bool has_camera = false;
  CameraModel camera;
  // kImu
  ImuSample imu;
};

struct DatasetStats {
  int frames_listed = 0;        // frames named by the dataset (rows, files, messages)
  int frames_read = 0;          // frames delivered as events
  int frames_missing = 0;       // listed file does not exist
  int frames_corrupt = 0;       // unreadable / undecodable / wrong size
  int frames_bad_encoding = 0;  // unsupported image encoding
  int frame_rows_bad = 0;       // unreadable rows in the frame list
  int frames_non_monotonic = 0;
  int frames_duplicate = 0;
  int imu_samples = 0;  // delivered
  int imu_rows_bad = 0;
  int imu_non_monotonic = 0;
  int imu_duplicates = 0;
  int camera_infos = 0;
  int warnings = 0;  // all warnings, including the ones not passed on
};

class DatasetReader {
 public:
  virtual ~DatasetReader() = default;
  virtual InputKind kind() const = 0;
  // Next event; false at the end of the data, or on a fatal read error (then error() is
  // non-empty, e.g. a bag truncated in the middle).
  virtual bool next(DatasetEvent* ev) = 0;
  // Restarts from the first event at or after t_s (s, absolute stamp). Bags seek by record
  // time, so they may start slightly early; consumers filter by stamp if they need exactness.
  virtual void seek(double t_s) = 0;
  void rewind() { seek(-1e300); }

  // Camera model known up front (folders); for bags the one of the first camera_info.
  bool hasCamera() const { return has_camera_; }
  const CameraModel& camera() const { return camera_; }
  // IMU-frame points -> camera frame, if the dataset gives it (EuRoC T_BS, phone YAML).
  bool hasTCamImu() const { return has_T_cam_imu_; }
  const Eigen::Isometry3d& T_cam_imu() const { return T_cam_imu_; }
  int framesExpected() const { return frames_expected_; }  // for progress bars
  double startTime() const { return t_start_; }            // s, first stamp of any event
  double endTime() const { return t_end_; }                // s, last stamp
  bool hasImu() const { return has_imu_; }
  const std::string& imageFrameId() const { return image_frame_id_; }
  const std::string& imuFrameId() const { return imu_frame_id_; }
  // Human-readable description of what is read (folder / topics).
  const std::string& description() const { return description_; }
  const DatasetStats& stats() const { return stats_; }
  const std::string& error() const { return error_; }

 protected:
  void warn(const std::string& msg);
  DatasetOptions opts_;
  DatasetStats stats_;
  bool has_camera_ = false;
  CameraModel camera_;
  bool has_T_cam_imu_ = false;
  Eigen::Isometry3d T_cam_imu_ = Eigen::Isometry3d::Identity();
  bool has_imu_ = false;
  int frames_expected_ = 0;
  double t_start_ = 0.0, t_end_ = 0.0;
  std::string image_frame_id_, imu_frame_id_;
  std::string description_;
  std::string error_;
};

// Opens any supported input (kind detected from the path). nullptr + one-line reason.
std::unique_ptr<DatasetReader> openDataset(const std::string& path, const DatasetOptions& opts,
                                           std::string* error);
std::unique_ptr<DatasetReader> openEuroc(const std::string& path, const DatasetOptions& opts,
                                         std::string* error);
std::unique_ptr<DatasetReader> openPhone(const std::string& path, const DatasetOptions& opts,
                                         std::string* error);
std::unique_ptr<DatasetReader> openRosbag(const std::string& path, const DatasetOptions& opts,
                                          std::string* error);

// Converts a decoded image of any supported encoding to mono8 (and, with color != nullptr,
// to bgr8 when it has colour). src: CV_8UC1, CV_16UC1 (mono16, scaled by 1/256), CV_8UC3 /
// CV_8UC4 in the channel order named by `encoding` ("rgb8", "bgr8", "rgba8", "bgra8").
bool toMono8(const cv::Mat& src, const std::string& encoding, cv::Mat* gray, cv::Mat* color,
             std::string* error);

// Writes a folder dataset (or any reader) into a rosbag: image (sensor_msgs/Image, mono8 or
// bgr8 with keep colour), camera_info and imu topics, header and record times = data stamps.
struct BagWriteOptions {
  std::string image_topic = "/cam0/image_raw";
  std::string camera_info_topic = "/cam0/camera_info";
  std::string imu_topic = "/imu0";
  std::string frame_id;  // override of the image frame_id (empty: the reader's)
  bool mono = true;      // publish mono8 even for colour sources
  std::function<void(int frames_done)> progress;
};
struct BagWriteResult {
  int frames = 0, imu = 0, camera_infos = 0;
};
bool writeRosbag(DatasetReader* reader, const std::string& out_bag, const BagWriteOptions& o,
                 BagWriteResult* result, std::string* error);

}  // namespace twv
