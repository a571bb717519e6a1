#include "thin_wire_vo/ros/conversions.h"

#include <sensor_msgs/image_encodings.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "thin_wire_vo/core/common/lie.h"

namespace twv {
namespace {

namespace enc = sensor_msgs::image_encodings;

bool hostIsBigEndian() {
  const uint16_t one = 1;
  uint8_t b;
  std::memcpy(&b, &one, 1);
  return b == 0;
}

sensor_msgs::PointField field(const std::string& name, uint32_t offset, uint8_t type) {
  sensor_msgs::PointField f;
  f.name = name;
  f.offset = offset;
  f.datatype = type;
  f.count = 1;
  return f;
}

void initCloud(const std_msgs::Header& header, size_t n, uint32_t point_step,
               std::vector<sensor_msgs::PointField> fields, sensor_msgs::PointCloud2* cloud) {
  cloud->header = header;
  cloud->height = 1;
  cloud->width = static_cast<uint32_t>(n);
  cloud->fields = std::move(fields);
  cloud->is_bigendian = hostIsBigEndian();
  cloud->point_step = point_step;
  cloud->row_step = point_step * static_cast<uint32_t>(n);
  cloud->is_dense = false;  // inv_depth may be NaN
  cloud->data.resize(static_cast<size_t>(cloud->row_step));
}

template <class T>
void put(uint8_t* p, uint32_t offset, T v) {
  std::memcpy(p + offset, &v, sizeof(T));
}

std_msgs::ColorRGBA rgba(float r, float g, float b, float a = 1.f) {
  std_msgs::ColorRGBA c;
  c.r = r;
  c.g = g;
  c.b = b;
  c.a = a;
  return c;
}

std_msgs::ColorRGBA levelColor(uint8_t level) {
  if (level == kLevelHead) return rgba(1.f, 0.f, 0.f);
  if (level == kLevelTorso) return rgba(1.f, 0.55f, 0.f);
  return rgba(0.6f, 0.6f, 0.6f);
}

geometry_msgs::Point toPoint(const Eigen::Vector3d& p) {
  geometry_msgs::Point q;
  q.x = p.x();
  q.y = p.y();
  q.z = p.z();
  return q;
}

void copyCov(const Eigen::Matrix<double, 6, 6>& c, boost::array<double, 36>* out) {
  for (int r = 0; r < 6; ++r)
    for (int k = 0; k < 6; ++k) (*out)[r * 6 + k] = c(r, k);
}

}  // namespace

bool ImageToMono8::convert(const sensor_msgs::Image& msg, cv::Mat* gray, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (msg.width == 0 || msg.height == 0) {
    std::ostringstream os;
    os << "zero-size image (" << msg.width << "x" << msg.height << ")";
    return fail(os.str());
  }
  int cv_type, bytes_pp, code = -1;
  const std::string& e = msg.encoding;
  if (e == enc::MONO8) {
    cv_type = CV_8UC1, bytes_pp = 1;
  } else if (e == enc::MONO16) {
    cv_type = CV_16UC1, bytes_pp = 2;
  } else if (e == enc::RGB8) {
    cv_type = CV_8UC3, bytes_pp = 3, code = cv::COLOR_RGB2GRAY;
  } else if (e == enc::BGR8) {
    cv_type = CV_8UC3, bytes_pp = 3, code = cv::COLOR_BGR2GRAY;
  } else if (e == enc::RGBA8) {
    cv_type = CV_8UC4, bytes_pp = 4, code = cv::COLOR_RGBA2GRAY;
  } else if (e == enc::BGRA8) {
    cv_type = CV_8UC4, bytes_pp = 4, code = cv::COLOR_BGRA2GRAY;
  } else {
    return fail("unsupported image encoding '" + e +
                "' (accepted: mono8, mono16, rgb8, bgr8, rgba8, bgra8)");
  }
  const size_t row_bytes = static_cast<size_t>(msg.width) * bytes_pp;
  if (msg.step < row_bytes) {
    std::ostringstream os;
    os << "image step " << msg.step << " < width*bytes_per_pixel " << row_bytes;
    return fail(os.str());
  }
  if (msg.data.size() < static_cast<size_t>(msg.step) * msg.height) {
    std::ostringstream os;
    os << "image data has " << msg.data.size()
       << " bytes, expected step*height = " << static_cast<size_t>(msg.step) * msg.height;
    return fail(os.str());
  }
  const cv::Mat src(static_cast<int>(msg.height), static_cast<int>(msg.width), cv_type,
                    const_cast<uint8_t*>(msg.data.data()), msg.step);
  try {
    if (cv_type == CV_8UC1) {
      *gray = src;  // zero copy; valid while msg lives
    } else if (cv_type == CV_16UC1) {
      cv::Mat v = src;
      if (static_cast<bool>(msg.is_bigendian) != hostIsBigEndian()) {
        v = src.clone();
        for (int y = 0; y < v.rows; ++y) {
          uint16_t* row = v.ptr<uint16_t>(y);
          for (int x = 0; x < v.cols; ++x)
            row[x] = static_cast<uint16_t>((row[x] >> 8) | (row[x] << 8));
        }
      }
      int shift = fixed_shift_;
      if (shift < 0) {
        double max_v = 0;
        cv::minMaxLoc(v, nullptr, &max_v);
        max_seen_ = std::max<uint16_t>(max_seen_, static_cast<uint16_t>(max_v));
        int bits = 0;
        while (bits < 16 && (max_seen_ >> bits) != 0) ++bits;
        shift = std::max(0, bits - 8);
      }
      shift = std::min(shift, 15);
      last_shift_ = shift;
      v.convertTo(scratch_, CV_8U, 1.0 / static_cast<double>(1 << shift));
      *gray = scratch_;
    } else {
      cv::cvtColor(src, scratch_, code);
      *gray = scratch_;
    }
  } catch (const cv::Exception& ex) {
    return fail(std::string("image conversion failed: ") + ex.what());
  }
  return true;
}

bool cameraModelFromInfo(const sensor_msgs::CameraInfo& info, CameraModel* cam,
                         std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (info.width == 0 || info.height == 0) {
    std::ostringstream os;
    os << "camera_info has zero image size (" << info.width << "x" << info.height << ")";
    return fail(os.str());
  }
  const double fx = info.K[0], fy = info.K[4], cx = info.K[2], cy = info.K[5];
  if (!std::isfinite(fx) || !std::isfinite(fy) || fx <= 0 || fy <= 0) {
    std::ostringstream os;
    os << "camera_info has invalid focal length (fx=" << fx << ", fy=" << fy << ")";
    return fail(os.str());
  }
  if (!std::isfinite(cx) || !std::isfinite(cy))
    return fail("camera_info has a non-finite principal point");
  for (double d : info.D)
    if (!std::isfinite(d)) return fail("camera_info has non-finite distortion coefficients");

  CameraModel c;
  const std::string& model = info.distortion_model;
  auto D = [&](size_t i) { return i < info.D.size() ? info.D[i] : 0.0; };
  if (model == "plumb_bob" || model == "radtan" || model.empty() ||
      model == "rational_polynomial") {
    if (model == "rational_polynomial" && (D(5) != 0 || D(6) != 0 || D(7) != 0))
      return fail("camera_info: rational_polynomial with k4..k6 != 0 is not supported");
    c.k1 = D(0), c.k2 = D(1), c.p1 = D(2), c.p2 = D(3), c.k3 = D(4);
  } else {
    for (double d : info.D)
      if (d != 0) return fail("camera_info: distortion model '" + model + "' is not supported");
  }

  // Binning and ROI as in image_geometry: the delivered image is the ROI, binned.
  const double bx = info.binning_x > 1 ? info.binning_x : 1;
  const double by = info.binning_y > 1 ? info.binning_y : 1;
  const bool roi = info.roi.width != 0 && info.roi.height != 0;
  const double full_w = roi ? info.roi.width : info.width;
  const double full_h = roi ? info.roi.height : info.height;
  c.width = static_cast<int>(full_w / bx);
  c.height = static_cast<int>(full_h / by);
  c.fx = fx / bx;
  c.fy = fy / by;
  c.cx = (cx - (roi ? info.roi.x_offset : 0)) / bx;
  c.cy = (cy - (roi ? info.roi.y_offset : 0)) / by;
  if (!c.valid()) return fail("camera_info gives an invalid camera model");
  *cam = c;
  return true;
}

bool sameCamera(const CameraModel& a, const CameraModel& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy &&
         a.cx == b.cx && a.cy == b.cy && a.k1 == b.k1 && a.k2 == b.k2 && a.p1 == b.p1 &&
         a.p2 == b.p2 && a.k3 == b.k3;
}

ImuSample imuFromMsg(const sensor_msgs::Imu& msg) {
  ImuSample s;
  s.t = msg.header.stamp.toSec();
  const Eigen::Vector3d w(msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z);
  const Eigen::Vector3d a(msg.linear_acceleration.x, msg.linear_acceleration.y,
                          msg.linear_acceleration.z);
  s.gyro = w;
  s.accel = a;
  return s;
}

geometry_msgs::Pose toPoseMsg(const Eigen::Isometry3d& T) {
  geometry_msgs::Pose p;
  p.position = toPoint(T.translation());
  Eigen::Quaterniond q(T.rotation());
  q.normalize();
  p.orientation.x = q.x();
  p.orientation.y = q.y();
  p.orientation.z = q.z();
  p.orientation.w = q.w();
  return p;
}

Eigen::Isometry3d fromPoseMsg(const geometry_msgs::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  Eigen::Quaterniond q(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
  if (q.norm() < 1e-9) q = Eigen::Quaterniond::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return T;
}

void toStatusMsg(const FrameResult& r, uint32_t frames_dropped, const std_msgs::Header& header,
                 thin_wire_vo::TrackingStatus* m) {
  m->header = header;
  m->state = static_cast<uint8_t>(r.state);
  m->reset_reason = r.reset_reason;
  m->edges_ms = static_cast<float>(r.times.edges);
  m->tracking_ms = static_cast<float>(r.times.tracking);
  m->mapping_ms = static_cast<float>(r.times.mapping);
  m->imu_ms = static_cast<float>(r.times.imu);
  m->wires_ms = static_cast<float>(r.times.wires);
  m->total_ms = static_cast<float>(r.times.total);
  auto u = [](int v) { return static_cast<uint32_t>(std::max(0, v)); };
  m->edge_points = u(r.edge_points);
  m->chains = u(r.chains);
  m->wire_candidate_points = u(r.wire_candidate_points);
  m->tracked_points = u(r.tracked_points);
  m->matched_points = u(r.matched_points);
  m->frames_dropped = frames_dropped;
  m->edge_threshold = static_cast<float>(r.edge_threshold);
  m->tracking_quality = static_cast<float>(r.tracking_quality);
  m->scale_source = static_cast<uint8_t>(r.scale_source);
  m->scale = static_cast<float>(r.scale);
  m->scale_confidence = static_cast<float>(r.scale_confidence);
  m->gravity_known = r.gravity_known;
  m->camera_height_m = static_cast<float>(r.camera_height_m);
  m->ground_height_m = static_cast<float>(r.ground_height_m);
  m->imu_active = r.imu_active;
  m->imu_samples_dropped = u(r.imu_samples_dropped);
  m->map_matched_points = u(r.map_matched_points);
  m->depth_updates = u(r.depth_updates);
  m->median_inv_depth = static_cast<float>(r.median_inv_depth);
  m->tracking_rms_px = static_cast<float>(r.tracking_rms_px);
  m->keyframe = r.keyframe;
  m->rotation_prior = r.rotation_prior;
  m->scale_imu = static_cast<float>(r.scale_imu);
  m->scale_imu_confidence = static_cast<float>(r.scale_imu_confidence);
  m->scale_camera_height = static_cast<float>(r.scale_height);
  m->scales_consistent = r.scales_consistent;
  m->imu_warning = r.imu_warning;
  m->wires = static_cast<uint32_t>(r.wires.size());
  m->alerts = static_cast<uint32_t>(r.alerts.size());
}

void toAlertArrayMsg(const FrameResult& r, const std_msgs::Header& header_odom,
                     thin_wire_vo::WireAlertArray* msg) {
  msg->header = header_odom;
  msg->alerts.clear();
  msg->alerts.reserve(r.alerts.size());
  for (const WireAlertInfo& a : r.alerts) {
    thin_wire_vo::WireAlert w;
    w.id = a.id;
    w.level = a.level;
    w.distance = a.distance_m;
    w.bearing = a.bearing_rad;
    w.height = a.height_m;
    w.time_to_contact = a.time_to_contact_s;
    w.confidence = a.confidence;
    w.points.reserve(a.points_odom.size());
    for (const auto& p : a.points_odom) w.points.push_back(toPoint(p));
    msg->alerts.push_back(std::move(w));
  }
}

void toOdometryMsg(const FrameResult& r, const Eigen::Isometry3d& T_cam_base,
                   const std_msgs::Header& header_odom, const std::string& child_frame,
                   nav_msgs::Odometry* msg) {
  using Mat3 = Eigen::Matrix3d;
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  const Eigen::Isometry3d T_odom_base = r.T_odom_cam * T_cam_base;
  const Mat3 R_odom_cam = r.T_odom_cam.rotation();
  const Mat3 R_base_odom = T_odom_base.rotation().transpose();
  const Mat3 R_base_cam = T_cam_base.rotation().transpose();
  // Lever arm camera -> base origin, in odom (m).
  const Eigen::Vector3d l_odom = R_odom_cam * T_cam_base.translation();

  msg->header = header_odom;
  msg->child_frame_id = child_frame;
  msg->pose.pose = toPoseMsg(T_odom_base);
  // Pose perturbation [dt; dtheta] in odom: dp_base = dt - [l]x dtheta.
  Mat6 Jp = Mat6::Identity();
  Jp.block<3, 3>(0, 3) = -skew(l_odom);
  copyCov(Jp * r.pose_cov * Jp.transpose(), &msg->pose.covariance);

  // Twist of the base in base coordinates (nav_msgs convention: child frame).
  const Eigen::Vector3d w_odom = R_odom_cam * r.w_cam_radps;
  const Eigen::Vector3d v_base_odom = r.v_odom_mps + w_odom.cross(l_odom);
  const Eigen::Vector3d v = R_base_odom * v_base_odom;
  const Eigen::Vector3d w = R_base_cam * r.w_cam_radps;
  msg->twist.twist.linear.x = v.x();
  msg->twist.twist.linear.y = v.y();
  msg->twist.twist.linear.z = v.z();
  msg->twist.twist.angular.x = w.x();
  msg->twist.twist.angular.y = w.y();
  msg->twist.twist.angular.z = w.z();
  Mat6 Jt = Mat6::Zero();
  Jt.block<3, 3>(0, 0) = R_base_odom;
  Jt.block<3, 3>(0, 3) = -R_base_odom * skew(l_odom) * R_odom_cam;
  Jt.block<3, 3>(3, 3) = R_base_cam;
  copyCov(Jt * r.twist_cov * Jt.transpose(), &msg->twist.covariance);
}

void edgesToCloud(const EdgeMap& edges, const CameraModel& cam, const std_msgs::Header& header_cam,
                  sensor_msgs::PointCloud2* cloud) {
  using PF = sensor_msgs::PointField;
  size_t n = 0;
  for (const EdgePoint& p : edges.points) n += p.filtered ? 0 : 1;
  initCloud(header_cam, n, 28,
            {field("x", 0, PF::FLOAT32), field("y", 4, PF::FLOAT32), field("z", 8, PF::FLOAT32),
             field("inv_depth", 12, PF::FLOAT32), field("inv_depth_sigma", 16, PF::FLOAT32),
             field("matches", 20, PF::UINT32), field("label", 24, PF::UINT8)},
            cloud);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const bool distorted = cam.hasDistortion();
  uint8_t* out = cloud->data.data();
  for (const EdgePoint& p : edges.points) {
    if (p.filtered) continue;
    Eigen::Vector2d px = p.pos_px.cast<double>();
    if (distorted) px = cam.undistortPixel(px);
    const Eigen::Vector2d xn = cam.pixelToNormalized(px);
    const bool has_depth = std::isfinite(p.inv_depth) && p.inv_depth > 0.f;
    const double depth = has_depth ? 1.0 / p.inv_depth : 1.0;
    put<float>(out, 0, static_cast<float>(xn.x() * depth));
    put<float>(out, 4, static_cast<float>(xn.y() * depth));
    put<float>(out, 8, static_cast<float>(depth));
    put<float>(out, 12, has_depth ? p.inv_depth : nan);
    put<float>(out, 16, has_depth ? p.inv_depth_sigma : nan);
    put<uint32_t>(out, 20, static_cast<uint32_t>(std::max(0, p.matches)));
    put<uint8_t>(out, 24, p.label);
    std::memset(out + 25, 0, 3);
    out += 28;
  }
}

void wiresToCloud(const std::vector<WireTrack3D>& wires, const std_msgs::Header& header_odom,
                  sensor_msgs::PointCloud2* cloud) {
  using PF = sensor_msgs::PointField;
  size_t n = 0;
  for (const WireTrack3D& w : wires) n += w.points_odom.size();
  initCloud(header_odom, n, 20,
            {field("x", 0, PF::FLOAT32), field("y", 4, PF::FLOAT32), field("z", 8, PF::FLOAT32),
             field("id", 12, PF::UINT32), field("level", 16, PF::UINT8)},
            cloud);
  cloud->is_dense = true;
  uint8_t* out = cloud->data.data();
  for (const WireTrack3D& w : wires) {
    for (const Eigen::Vector3d& p : w.points_odom) {
      put<float>(out, 0, static_cast<float>(p.x()));
      put<float>(out, 4, static_cast<float>(p.y()));
      put<float>(out, 8, static_cast<float>(p.z()));
      put<uint32_t>(out, 12, w.id);
      put<uint8_t>(out, 16, w.level);
      std::memset(out + 17, 0, 3);
      out += 20;
    }
  }
}

void toMarkers(const FrameResult& r, const std_msgs::Header& header_odom,
               visualization_msgs::MarkerArray* msg) {
  using visualization_msgs::Marker;
  msg->markers.clear();
  Marker clear;
  clear.header = header_odom;
  clear.action = Marker::DELETEALL;
  clear.pose.orientation.w = 1.0;
  msg->markers.push_back(clear);
  for (const WireTrack3D& w : r.wires) {
    if (w.points_odom.size() < 2) continue;
    Marker m;
    m.header = header_odom;
    m.ns = "wires";
    m.id = static_cast<int32_t>(w.id);
    m.type = Marker::LINE_STRIP;
    m.action = Marker::ADD;
    m.pose.orientation.w = 1.0;
    m.scale.x = 0.02;  // m, line width (drawn much thicker than the wire to be visible)
    m.color = levelColor(w.level);
    for (const auto& p : w.points_odom) m.points.push_back(toPoint(p));
    msg->markers.push_back(std::move(m));
  }
  int text_id = 0;
  for (const WireAlertInfo& a : r.alerts) {
    Marker t;
    t.header = header_odom;
    t.ns = "alerts";
    t.id = text_id++;
    t.type = Marker::TEXT_VIEW_FACING;
    t.action = Marker::ADD;
    t.pose.orientation.w = 1.0;
    Eigen::Vector3d at = r.T_odom_cam.translation();
    if (!a.points_odom.empty()) at = a.points_odom[a.points_odom.size() / 2];
    t.pose.position = toPoint(at + Eigen::Vector3d(0, 0, 0.15));
    t.scale.z = 0.2;  // m, text height
    t.color = levelColor(a.level);
    std::ostringstream os;
    os.setf(std::ios::fixed);
    os.precision(1);
    os << (a.level == kLevelHead ? "HEAD " : "TORSO ") << a.distance_m << " m";
    if (std::isfinite(a.time_to_contact_s)) os << " " << a.time_to_contact_s << " s";
    t.text = os.str();
    msg->markers.push_back(std::move(t));
  }
}

}  // namespace twv
