// rosbag input: images (raw or compressed), camera_info and IMU topics, read as a file with
// the rosbag C++ API (no master, no ROS runtime).
#include <geometry_msgs/TransformStamped.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <tf2_msgs/TFMessage.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "dataset_internal.h"
#include "thin_wire_vo/dataset/parsers.h"

namespace twv {
namespace {

constexpr const char* kImageType = "sensor_msgs/Image";
constexpr const char* kCompressedType = "sensor_msgs/CompressedImage";
constexpr const char* kInfoType = "sensor_msgs/CameraInfo";
constexpr const char* kImuType = "sensor_msgs/Imu";

std::string oneLine(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

bool cameraFromInfo(const sensor_msgs::CameraInfo& ci, CameraModel* cam, std::string* error) {
  CameraModel c;
  c.width = static_cast<int>(ci.width);
  c.height = static_cast<int>(ci.height);
  c.fx = ci.K[0];
  c.cx = ci.K[2];
  c.fy = ci.K[4];
  c.cy = ci.K[5];
  if (!setDistortion(ci.distortion_model, std::vector<double>(ci.D.begin(), ci.D.end()), &c, error))
    return false;
  if (!c.valid()) {
    *error = "camera_info without a valid calibration (K or size zero)";
    return false;
  }
  *cam = c;
  return true;
}

bool decodeRaw(const sensor_msgs::Image& m, cv::Mat* out, std::string* enc, std::string* error) {
  *enc = m.encoding;
  int type;
  if (m.encoding == "mono8" || m.encoding == "8UC1") {
    type = CV_8UC1;
    *enc = "mono8";
  } else if (m.encoding == "mono16" || m.encoding == "16UC1") {
    type = CV_16UC1;
    *enc = "mono16";
  } else if (m.encoding == "rgb8" || m.encoding == "bgr8") {
    type = CV_8UC3;
  } else if (m.encoding == "rgba8" || m.encoding == "bgra8") {
    type = CV_8UC4;
  } else {
    *error = "unsupported encoding '" + m.encoding + "'";
    return false;
  }
  const uint64_t elem = CV_ELEM_SIZE(type);
  if (m.width == 0 || m.height == 0 || m.width > 100000 || m.height > 100000 ||
      m.step < m.width * elem || uint64_t(m.step) * m.height > m.data.size()) {
    *error = "image message with inconsistent size/step/data";
    return false;
  }
  cv::Mat view(static_cast<int>(m.height), static_cast<int>(m.width), type,
               const_cast<uint8_t*>(m.data.data()), m.step);
  *out = view.clone();
  if (type == CV_16UC1 && m.is_bigendian) {
    for (int r = 0; r < out->rows; ++r) {
      uint16_t* p = out->ptr<uint16_t>(r);
      for (int c = 0; c < out->cols; ++c) p[c] = static_cast<uint16_t>((p[c] >> 8) | (p[c] << 8));
    }
  }
  return true;
}

bool decodeCompressed(const sensor_msgs::CompressedImage& m, cv::Mat* out, std::string* enc,
                      std::string* error) {
  if (m.format.find("compressedDepth") != std::string::npos) {
    *error = "compressedDepth images are not supported";
    return false;
  }
  try {
    *out = cv::imdecode(m.data, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    out->release();
  }
  if (out->empty()) {
    *error = "compressed image does not decode (format '" + m.format + "')";
    return false;
  }
  *enc = out->type() == CV_16UC1 ? "mono16"
         : out->channels() == 1  ? "mono8"
         : out->channels() == 3  ? "bgr8"
                                 : "bgra8";
  return true;
}

class RosbagReader : public DatasetReader {
 public:
  InputKind kind() const override { return InputKind::kRosbag; }
  bool open(const std::string& path, const DatasetOptions& opts, std::string* error);
  bool next(DatasetEvent* ev) override;
  void seek(double t_s) override;

 private:
  struct Pre {  // preloaded IMU sample or camera_info
    double t;
    bool is_imu;
    ImuSample imu;
    CameraModel cam;
    std::string frame_id;
  };
  bool chooseTopic(const std::map<std::string, std::string>& types,
                   std::initializer_list<const char*> wanted, const std::string& given,
                   const char* what, const char* option, bool required, std::string* topic,
                   std::string* error);
  bool loadPending();  // next decodable image into pending_; false when none left
  const CameraModel* cameraAt(double t) const;

  rosbag::Bag bag_;
  std::string image_topic_, info_topic_, imu_topic_;
  std::vector<Pre> pre_;
  std::vector<std::pair<double, CameraModel>> cams_;  // sorted by stamp
  size_t pre_pos_ = 0;
  std::unique_ptr<rosbag::View> view_;
  rosbag::View::iterator it_;
  bool pending_valid_ = false;
  DatasetEvent pending_;
  int image_counter_ = 0;
  double seek_t_ = -1e300;
  double last_image_t_ = -1e300;
  bool warned_zero_stamp_ = false;
};

bool RosbagReader::chooseTopic(const std::map<std::string, std::string>& types,
                               std::initializer_list<const char*> wanted, const std::string& given,
                               const char* what, const char* option, bool required,
                               std::string* topic, std::string* error) {
  auto ok_type = [&](const std::string& t) {
    for (const char* w : wanted)
      if (t == w) return true;
    return false;
  };
  if (!given.empty()) {
    auto it = types.find(given);
    if (it == types.end()) {
      *error = std::string("bag has no topic '") + given + "' (" + option + ")";
      return false;
    }
    if (!ok_type(it->second)) {
      *error = "topic '" + given + "' is " + it->second + ", not a " + what + " topic";
      return false;
    }
    *topic = given;
    return true;
  }
  std::vector<std::string> found;
  for (const auto& kv : types)
    if (ok_type(kv.second)) found.push_back(kv.first);
  if (found.size() == 1) {
    *topic = found[0];
    return true;
  }
  if (found.empty()) {
    if (!required) return true;
    *error = std::string("bag has no ") + what + " topic";
    return false;
  }
  std::string list;
  for (const auto& f : found) list += (list.empty() ? "" : ", ") + f;
  *error = std::string("bag has ") + std::to_string(found.size()) + " " + what + " topics (" +
           list + "): choose one with " + option;
  return false;
}

bool RosbagReader::open(const std::string& path, const DatasetOptions& opts, std::string* error) {
  opts_ = opts;
  try {
    bag_.open(path, rosbag::bagmode::Read);
  } catch (const std::exception& e) {
    *error = path + ": cannot read rosbag: " + oneLine(e.what());
    return false;
  }
  try {
    std::map<std::string, std::string> types;
    {
      rosbag::View all(bag_);
      for (const rosbag::ConnectionInfo* c : all.getConnections()) types[c->topic] = c->datatype;
    }
    if (!chooseTopic(types, {kImageType, kCompressedType}, opts.image_topic, "image",
                     "--image-topic", true, &image_topic_, error) ||
        !chooseTopic(types, {kInfoType}, opts.camera_info_topic, "camera_info",
                     "--camera-info-topic", true, &info_topic_, error))
      return false;
    if (opts.read_imu && !chooseTopic(types, {kImuType}, opts.imu_topic, "IMU", "--imu-topic",
                                      false, &imu_topic_, error))
      return false;

    // IMU and camera_info are small: preload and sort them by header stamp.
    std::vector<std::string> pre_topics{info_topic_};
    if (!imu_topic_.empty()) pre_topics.push_back(imu_topic_);
    double prev_imu = -1e300;
    rosbag::View pv(bag_, rosbag::TopicQuery(pre_topics));
    for (const rosbag::MessageInstance& m : pv) {
      Pre p;
      if (m.getTopic() == imu_topic_) {
        auto msg = m.instantiate<sensor_msgs::Imu>();
        if (!msg) continue;
        p.is_imu = true;
        p.t = msg->header.stamp.isZero() ? m.getTime().toSec() : msg->header.stamp.toSec();
        p.imu.t = p.t;
        p.imu.gyro = {msg->angular_velocity.x, msg->angular_velocity.y, msg->angular_velocity.z};
        p.imu.accel = {msg->linear_acceleration.x, msg->linear_acceleration.y,
                       msg->linear_acceleration.z};
        p.frame_id = msg->header.frame_id;
        if (p.t < prev_imu) ++stats_.imu_non_monotonic;
        if (p.t == prev_imu) {
          ++stats_.imu_duplicates;
          continue;
        }
        prev_imu = std::max(prev_imu, p.t);
        if (imu_frame_id_.empty()) imu_frame_id_ = p.frame_id;
      } else {
        auto msg = m.instantiate<sensor_msgs::CameraInfo>();
        if (!msg) continue;
        std::string e;
        p.is_imu = false;
        p.t = msg->header.stamp.isZero() ? m.getTime().toSec() : msg->header.stamp.toSec();
        if (!cameraFromInfo(*msg, &p.cam, &e)) {
          warn("camera_info at " + std::to_string(p.t) + " s ignored: " + e);
          continue;
        }
        p.frame_id = msg->header.frame_id;
        // Keep only changes: most bags repeat the same camera_info with every frame.
        if (!cams_.empty()) {
          const CameraModel& c = cams_.back().second;
          const CameraModel& n = p.cam;
          if (c.width == n.width && c.height == n.height && c.fx == n.fx && c.fy == n.fy &&
              c.cx == n.cx && c.cy == n.cy && c.k1 == n.k1 && c.k2 == n.k2 && c.p1 == n.p1 &&
              c.p2 == n.p2 && c.k3 == n.k3)
            continue;
        }
        cams_.emplace_back(p.t, p.cam);
      }
      pre_.push_back(p);
    }
    if (stats_.imu_non_monotonic > 0)
      warn(std::to_string(stats_.imu_non_monotonic) + " IMU messages on " + imu_topic_ +
           " have stamps earlier than the previous one (sorted)");
    if (stats_.imu_duplicates > 0)
      warn(std::to_string(stats_.imu_duplicates) + " IMU messages with duplicated stamps dropped");
    std::stable_sort(pre_.begin(), pre_.end(),
                     [](const Pre& a, const Pre& b) { return a.t < b.t; });
    std::stable_sort(cams_.begin(), cams_.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    if (cams_.empty()) {
      *error = path + ": no valid camera_info on " + info_topic_;
      return false;
    }
    has_camera_ = true;
    camera_ = cams_.front().second;
    has_imu_ = std::any_of(pre_.begin(), pre_.end(), [](const Pre& p) { return p.is_imu; });

    rosbag::View iv(bag_, rosbag::TopicQuery(image_topic_));
    frames_expected_ = static_cast<int>(iv.size());
    stats_.frames_listed = frames_expected_;
    if (frames_expected_ == 0) {
      *error = path + ": no messages on " + image_topic_;
      return false;
    }
    for (const rosbag::MessageInstance& m : iv) {  // frame_id of the first image
      if (auto im = m.instantiate<sensor_msgs::Image>()) image_frame_id_ = im->header.frame_id;
      if (auto im = m.instantiate<sensor_msgs::CompressedImage>())
        image_frame_id_ = im->header.frame_id;
      break;
    }
    t_start_ = iv.getBeginTime().toSec();
    t_end_ = iv.getEndTime().toSec();
    if (!pre_.empty()) {
      t_start_ = std::min(t_start_, pre_.front().t);
      t_end_ = std::max(t_end_, pre_.back().t);
    }

    // Camera-IMU extrinsic from /tf_static if the bag carries it (as --to-bag writes it).
    auto tf_it = types.find("/tf_static");
    if (tf_it != types.end() && tf_it->second == "tf2_msgs/TFMessage" && !imu_frame_id_.empty()) {
      rosbag::View tv(bag_, rosbag::TopicQuery("/tf_static"));
      for (const rosbag::MessageInstance& m : tv) {
        auto tf = m.instantiate<tf2_msgs::TFMessage>();
        if (!tf) continue;
        for (const auto& ts : tf->transforms) {
          const bool fwd =
              ts.header.frame_id == image_frame_id_ && ts.child_frame_id == imu_frame_id_;
          const bool rev =
              ts.header.frame_id == imu_frame_id_ && ts.child_frame_id == image_frame_id_;
          if (!fwd && !rev) continue;
          Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
          const auto& q = ts.transform.rotation;
          T.linear() = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
          T.translation() = Eigen::Vector3d(ts.transform.translation.x, ts.transform.translation.y,
                                            ts.transform.translation.z);
          T_cam_imu_ = fwd ? T : T.inverse();  // parent=cam, child=imu maps imu -> cam
          has_T_cam_imu_ = true;
        }
      }
    }
    description_ = "rosbag " + path + " (image " + image_topic_ + ", camera_info " + info_topic_ +
                   (imu_topic_.empty() ? std::string(", no IMU") : ", imu " + imu_topic_) + ")";
    seek(-1e300);
  } catch (const std::exception& e) {
    *error = path + ": cannot read rosbag: " + oneLine(e.what());
    return false;
  }
  return true;
}

const CameraModel* RosbagReader::cameraAt(double t) const {
  auto it = std::upper_bound(cams_.begin(), cams_.end(), t,
                             [](double x, const auto& c) { return x < c.first; });
  if (it == cams_.begin()) return &cams_.front().second;
  return &std::prev(it)->second;
}

void RosbagReader::seek(double t_s) {
  seek_t_ = t_s;
  pre_pos_ = std::lower_bound(pre_.begin(), pre_.end(), t_s,
                              [](const Pre& p, double t) { return p.t < t; }) -
             pre_.begin();
  pending_valid_ = false;
  image_counter_ = 0;
  last_image_t_ = -1e300;
  error_.clear();
  try {
    // Record times lag header stamps a little: start 2 s early and filter by stamp.
    if (t_s - 2.0 > t_start_ && t_s - 2.0 < 4e9)
      view_ = std::make_unique<rosbag::View>(bag_, rosbag::TopicQuery(image_topic_),
                                             ros::Time(t_s - 2.0));
    else
      view_ = std::make_unique<rosbag::View>(bag_, rosbag::TopicQuery(image_topic_));
    it_ = view_->begin();
  } catch (const std::exception& e) {
    error_ = std::string("bag read error: ") + oneLine(e.what());
    view_.reset();
  }
}

bool RosbagReader::loadPending() {
  if (!view_) return false;
  while (it_ != view_->end()) {
    const rosbag::MessageInstance& m = *it_;
    const int index = image_counter_++;
    cv::Mat raw;
    std::string enc, err;
    double t = 0;
    bool ok = false;
    std::string frame_id;
    if (auto im = m.instantiate<sensor_msgs::Image>()) {
      t = im->header.stamp.toSec();
      frame_id = im->header.frame_id;
      if (im->header.stamp.isZero()) t = -1;
      if (t >= seek_t_ || t < 0) ok = decodeRaw(*im, &raw, &enc, &err);
    } else if (auto cm = m.instantiate<sensor_msgs::CompressedImage>()) {
      t = cm->header.stamp.toSec();
      frame_id = cm->header.frame_id;
      if (cm->header.stamp.isZero()) t = -1;
      if (t >= seek_t_ || t < 0) ok = decodeCompressed(*cm, &raw, &enc, &err);
    } else {
      err = "message of unexpected type";
    }
    if (t < 0) {
      t = m.getTime().toSec();
      if (!warned_zero_stamp_) warn("images with a zero header stamp: using the bag's record time");
      warned_zero_stamp_ = true;
    }
    ++it_;
    if (t < seek_t_) continue;
    if (ok &&
        !toMono8(raw, enc, &pending_.gray, opts_.keep_color ? &pending_.color : nullptr, &err))
      ok = false;
    if (!ok) {
      if (err.find("unsupported") != std::string::npos)
        ++stats_.frames_bad_encoding;
      else
        ++stats_.frames_corrupt;
      warn("image " + std::to_string(index) + " at " + std::to_string(t) + " s skipped: " + err);
      continue;
    }
    if (t < last_image_t_) {
      ++stats_.frames_non_monotonic;
      warn("image stamp " + std::to_string(t) + " s is earlier than the previous image's");
    }
    last_image_t_ = t;
    const CameraModel* cam = cameraAt(t);
    if (pending_.gray.cols != cam->width || pending_.gray.rows != cam->height) {
      ++stats_.frames_corrupt;
      warn("image at " + std::to_string(t) + " s is " + std::to_string(pending_.gray.cols) + "x" +
           std::to_string(pending_.gray.rows) + ", camera_info says " + std::to_string(cam->width) +
           "x" + std::to_string(cam->height) + " (skipped)");
      continue;
    }
    pending_.type = EventType::kImage;
    pending_.t = t;
    pending_.frame_id = frame_id;
    pending_.source_encoding = enc;
    pending_.frame_index = index;
    pending_.has_camera = true;
    pending_.camera = *cam;
    if (!opts_.keep_color) pending_.color.release();
    pending_valid_ = true;
    return true;
  }
  return false;
}

bool RosbagReader::next(DatasetEvent* ev) {
  try {
    if (!pending_valid_) loadPending();
  } catch (const std::exception& e) {
    // A chunk that does not decompress or a truncated file: end of usable data.
    error_ = std::string("bag read error: ") + oneLine(e.what());
    view_.reset();
  }
  if (pre_pos_ < pre_.size() && (!pending_valid_ || pre_[pre_pos_].t <= pending_.t)) {
    const Pre& p = pre_[pre_pos_++];
    ev->t = p.t;
    ev->frame_id = p.frame_id;
    if (p.is_imu) {
      ev->type = EventType::kImu;
      ev->imu = p.imu;
      ++stats_.imu_samples;
    } else {
      ev->type = EventType::kCameraInfo;
      ev->has_camera = true;
      ev->camera = p.cam;
      ++stats_.camera_infos;
    }
    return true;
  }
  if (!pending_valid_) return false;
  std::swap(*ev, pending_);
  pending_valid_ = false;
  ++stats_.frames_read;
  return true;
}

}  // namespace

std::unique_ptr<DatasetReader> openRosbag(const std::string& path, const DatasetOptions& opts,
                                          std::string* error) {
  auto r = std::make_unique<RosbagReader>();
  if (!r->open(path, opts, error)) return nullptr;
  return r;
}

}  // namespace twv
