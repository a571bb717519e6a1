// Unit tests of the ROS layer's conversions (no ROS master needed).
#include "thin_wire_vo/ros/conversions.h"

#include <gtest/gtest.h>
#include <sensor_msgs/image_encodings.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "thin_wire_vo/core/common/lie.h"
#include "thin_wire_vo/ros/debug_image.h"

namespace twv {
namespace {

sensor_msgs::Image makeImage(const std::string& enc, int w, int h, int bytes_pp, int pad = 0) {
  sensor_msgs::Image m;
  m.encoding = enc;
  m.width = w;
  m.height = h;
  m.step = w * bytes_pp + pad;
  m.data.assign(static_cast<size_t>(m.step) * h, 0);
  return m;
}

TEST(ImageToMono8, Mono8IsZeroCopyAndHonoursStep) {
  auto m = makeImage("mono8", 5, 3, 1, 3);
  m.data[1 * m.step + 2] = 200;
  ImageToMono8 conv;
  cv::Mat g;
  std::string err;
  ASSERT_TRUE(conv.convert(m, &g, &err)) << err;
  EXPECT_EQ(g.type(), CV_8UC1);
  EXPECT_EQ(g.data, m.data.data());
  EXPECT_EQ(g.cols, 5);
  EXPECT_EQ(g.at<uint8_t>(1, 2), 200);
}

TEST(ImageToMono8, ColourOrderMatters) {
  // One pure red pixel: rgb8 bytes (255,0,0) vs the same bytes read as bgr8 (= blue).
  for (const char* enc : {"rgb8", "bgr8", "rgba8", "bgra8"}) {
    const int bpp = std::strlen(enc) == 5 ? 4 : 3;
    auto m = makeImage(enc, 2, 1, bpp);
    m.data[0] = 255;
    ImageToMono8 conv;
    cv::Mat g;
    std::string err;
    ASSERT_TRUE(conv.convert(m, &g, &err)) << enc << ": " << err;
    const bool red_first = enc[0] == 'r';
    EXPECT_NEAR(g.at<uint8_t>(0, 0), red_first ? 76 : 29, 1) << enc;  // BT.601 weights
    EXPECT_EQ(g.at<uint8_t>(0, 1), 0);
  }
}

TEST(ImageToMono8, Mono16FixedAndAutomaticShift) {
  auto m = makeImage("mono16", 3, 1, 2);
  auto set = [&](int x, uint16_t v) { std::memcpy(&m.data[2 * x], &v, 2); };
  set(0, 4095);  // a 12-bit camera
  set(1, 2048);
  set(2, 0);
  cv::Mat g;
  std::string err;
  ImageToMono8 fixed(8);
  ASSERT_TRUE(fixed.convert(m, &g, &err)) << err;
  EXPECT_EQ(g.at<uint8_t>(0, 0), 16);  // 4095 / 256 rounded
  ImageToMono8 automatic(-1);
  ASSERT_TRUE(automatic.convert(m, &g, &err)) << err;
  EXPECT_EQ(automatic.mono16Shift(), 4);
  EXPECT_EQ(g.at<uint8_t>(0, 0), 255);
  EXPECT_EQ(g.at<uint8_t>(0, 1), 128);
  // A darker frame later keeps the gain (no per-frame stretch).
  set(0, 1000);
  set(1, 500);
  ASSERT_TRUE(automatic.convert(m, &g, &err));
  EXPECT_EQ(automatic.mono16Shift(), 4);
  EXPECT_EQ(g.at<uint8_t>(0, 1), 31);  // 500 / 16 rounded
  // A black first frame is not amplified.
  ImageToMono8 fresh(-1);
  auto black = makeImage("mono16", 4, 4, 2);
  black.data[0] = 3;  // noise value 3
  ASSERT_TRUE(fresh.convert(black, &g, &err));
  EXPECT_EQ(g.at<uint8_t>(0, 0), 3);
}

TEST(ImageToMono8, Mono16BigEndian) {
  auto m = makeImage("mono16", 1, 1, 2);
  m.is_bigendian = 1;
  m.data[0] = 0x12;  // 0x1234 big endian
  m.data[1] = 0x34;
  ImageToMono8 conv(8);
  cv::Mat g;
  std::string err;
  ASSERT_TRUE(conv.convert(m, &g, &err)) << err;
  EXPECT_EQ(g.at<uint8_t>(0, 0), 0x12);
}

TEST(ImageToMono8, RejectsBadImagesWithAReason) {
  ImageToMono8 conv;
  cv::Mat g;
  std::string err;
  for (const char* enc : {"32FC1", "bayer_rggb8", "16UC3", "yuv422", ""}) {
    auto m = makeImage(enc, 4, 4, 4);
    EXPECT_FALSE(conv.convert(m, &g, &err)) << enc;
    EXPECT_NE(err.find("unsupported image encoding"), std::string::npos) << err;
  }
  auto zero = makeImage("mono8", 0, 0, 1);
  EXPECT_FALSE(conv.convert(zero, &g, &err));
  EXPECT_NE(err.find("zero-size"), std::string::npos);
  auto short_step = makeImage("rgb8", 4, 4, 3);
  short_step.step = 8;
  EXPECT_FALSE(conv.convert(short_step, &g, &err));
  EXPECT_NE(err.find("step"), std::string::npos);
  auto short_data = makeImage("mono8", 4, 4, 1);
  short_data.data.resize(10);
  EXPECT_FALSE(conv.convert(short_data, &g, &err));
  EXPECT_NE(err.find("bytes"), std::string::npos);
}

sensor_msgs::CameraInfo makeInfo(double f = 300) {
  sensor_msgs::CameraInfo i;
  i.width = 640;
  i.height = 480;
  i.K = {f, 0, 320, 0, f, 240, 0, 0, 1};
  i.distortion_model = "plumb_bob";
  i.D = {0.1, -0.05, 0.001, 0.002, 0.0};
  return i;
}

TEST(CameraInfo, ValidAndInvalid) {
  CameraModel c;
  std::string err;
  ASSERT_TRUE(cameraModelFromInfo(makeInfo(), &c, &err)) << err;
  EXPECT_EQ(c.width, 640);
  EXPECT_DOUBLE_EQ(c.fx, 300);
  EXPECT_DOUBLE_EQ(c.k1, 0.1);
  EXPECT_DOUBLE_EQ(c.p2, 0.002);
  for (double f : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(),
                   std::numeric_limits<double>::infinity()}) {
    EXPECT_FALSE(cameraModelFromInfo(makeInfo(f), &c, &err)) << f;
    EXPECT_NE(err.find("focal length"), std::string::npos);
  }
  auto zero = makeInfo();
  zero.width = 0;
  EXPECT_FALSE(cameraModelFromInfo(zero, &c, &err));
  EXPECT_NE(err.find("zero image size"), std::string::npos);
  auto nan_d = makeInfo();
  nan_d.D[1] = std::nan("");
  EXPECT_FALSE(cameraModelFromInfo(nan_d, &c, &err));
  auto fisheye = makeInfo();
  fisheye.distortion_model = "equidistant";
  EXPECT_FALSE(cameraModelFromInfo(fisheye, &c, &err));
  fisheye.D.assign(4, 0.0);  // no distortion: the model name does not matter
  EXPECT_TRUE(cameraModelFromInfo(fisheye, &c, &err)) << err;
  auto rational = makeInfo();
  rational.distortion_model = "rational_polynomial";
  rational.D = {0.1, 0, 0, 0, 0, 0.3, 0, 0};
  EXPECT_FALSE(cameraModelFromInfo(rational, &c, &err));
}

TEST(CameraInfo, BinningAndRoi) {
  auto i = makeInfo();
  i.binning_x = i.binning_y = 2;
  i.roi.x_offset = 100;
  i.roi.y_offset = 40;
  i.roi.width = 400;
  i.roi.height = 300;
  CameraModel c;
  std::string err;
  ASSERT_TRUE(cameraModelFromInfo(i, &c, &err)) << err;
  EXPECT_EQ(c.width, 200);
  EXPECT_EQ(c.height, 150);
  EXPECT_DOUBLE_EQ(c.fx, 150);
  EXPECT_DOUBLE_EQ(c.cx, (320 - 100) / 2.0);
  EXPECT_DOUBLE_EQ(c.cy, (240 - 40) / 2.0);
}

TEST(Imu, SampleKeepsImuFrameAndClock) {
  sensor_msgs::Imu m;
  m.header.stamp = ros::Time(10, 250000000);
  m.angular_velocity.x = 1.0;
  m.linear_acceleration.z = 9.81;
  const ImuSample s = imuFromMsg(m);
  EXPECT_DOUBLE_EQ(s.t, 10.25);
  EXPECT_TRUE(s.gyro.isApprox(Eigen::Vector3d(1, 0, 0)));
  EXPECT_TRUE(s.accel.isApprox(Eigen::Vector3d(0, 0, 9.81)));
}

Eigen::Isometry3d makePose(const Eigen::Vector3d& rotvec, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = expSO3(rotvec);
  T.translation() = t;
  return T;
}

TEST(Odometry, BasePoseAndTwistThroughTheMount) {
  FrameResult r;
  r.T_odom_cam = makePose({0.1, -0.2, 0.3}, {1, 2, 0.5});
  r.v_odom_mps = Eigen::Vector3d(0.8, -0.1, 0.05);
  r.w_cam_radps = Eigen::Vector3d(0.2, 0.5, -0.3);
  const Eigen::Isometry3d T_cam_base = makePose({-0.4, 0.2, 0.1}, {0.05, 0.3, -0.1});
  std_msgs::Header h;
  h.frame_id = "odom";
  nav_msgs::Odometry od;
  toOdometryMsg(r, T_cam_base, h, "base_link", &od);
  EXPECT_EQ(od.header.frame_id, "odom");
  EXPECT_EQ(od.child_frame_id, "base_link");
  const Eigen::Isometry3d T_odom_base = fromPoseMsg(od.pose.pose);
  EXPECT_TRUE(T_odom_base.isApprox(r.T_odom_cam * T_cam_base, 1e-9));

  // Finite difference: move the camera for dt with (v_odom, w_cam), compare base motion.
  const double dt = 1e-6;
  Eigen::Isometry3d T1 = r.T_odom_cam;
  T1.linear() = r.T_odom_cam.linear() * expSO3(r.w_cam_radps * dt);
  T1.translation() += r.v_odom_mps * dt;
  const Eigen::Isometry3d B0 = r.T_odom_cam * T_cam_base, B1 = T1 * T_cam_base;
  const Eigen::Vector3d v_base =
      B0.linear().transpose() * (B1.translation() - B0.translation()) / dt;
  const Eigen::Vector3d w_base = logSO3(B0.linear().transpose() * B1.linear()) / dt;
  const auto& tw = od.twist.twist;
  EXPECT_NEAR(tw.linear.x, v_base.x(), 1e-5);
  EXPECT_NEAR(tw.linear.y, v_base.y(), 1e-5);
  EXPECT_NEAR(tw.linear.z, v_base.z(), 1e-5);
  EXPECT_NEAR(tw.angular.x, w_base.x(), 1e-5);
  EXPECT_NEAR(tw.angular.y, w_base.y(), 1e-5);
  EXPECT_NEAR(tw.angular.z, w_base.z(), 1e-5);
}

TEST(Odometry, CovarianceGrowsWithTheLeverArm) {
  FrameResult r;
  r.pose_cov.setZero();
  r.pose_cov.block<3, 3>(3, 3) = 1e-4 * Eigen::Matrix3d::Identity();  // rad^2, rotation only
  Eigen::Isometry3d T_cam_base = Eigen::Isometry3d::Identity();
  T_cam_base.translation() = Eigen::Vector3d(0, 0, -1.0);  // base 1 m behind the camera
  std_msgs::Header h;
  nav_msgs::Odometry od;
  toOdometryMsg(r, T_cam_base, h, "base", &od);
  // x and y of the base move by 1 m * rotation error; z does not.
  EXPECT_NEAR(od.pose.covariance[0], 1e-4, 1e-12);
  EXPECT_NEAR(od.pose.covariance[7], 1e-4, 1e-12);
  EXPECT_NEAR(od.pose.covariance[14], 0.0, 1e-12);
  EXPECT_NEAR(od.pose.covariance[35], 1e-4, 1e-12);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      EXPECT_DOUBLE_EQ(od.pose.covariance[i * 6 + j], od.pose.covariance[j * 6 + i]);
  // Identity mount: covariances copied.
  r.pose_cov = Eigen::Matrix<double, 6, 6>::Identity() * 2.0;
  toOdometryMsg(r, Eigen::Isometry3d::Identity(), h, "cam", &od);
  EXPECT_DOUBLE_EQ(od.pose.covariance[0], 2.0);
  EXPECT_DOUBLE_EQ(od.pose.covariance[1], 0.0);
}

TEST(EdgeCloud, LayoutDepthAndUnknownDepth) {
  CameraModel cam;
  cam.width = 100;
  cam.height = 80;
  cam.fx = cam.fy = 50;
  cam.cx = 50;
  cam.cy = 40;
  EdgeMap em;
  EdgePoint a;
  a.pos_px = Eigen::Vector2f(60, 40);  // depth 2 m
  a.inv_depth = 0.5f;
  a.inv_depth_sigma = 0.01f;
  a.matches = 7;
  a.label = kLabelWire;
  EdgePoint b;
  b.pos_px = Eigen::Vector2f(50, 60);  // no depth
  EdgePoint c;
  c.filtered = true;
  em.points = {a, b, c};
  std_msgs::Header h;
  h.frame_id = "cam";
  sensor_msgs::PointCloud2 pc;
  edgesToCloud(em, cam, h, &pc);
  ASSERT_EQ(pc.width, 2u);
  ASSERT_EQ(pc.point_step, 28u);
  ASSERT_EQ(pc.fields.size(), 7u);
  EXPECT_EQ(pc.fields[5].name, "matches");
  EXPECT_EQ(pc.fields[5].datatype, sensor_msgs::PointField::UINT32);
  EXPECT_EQ(pc.fields[6].name, "label");
  EXPECT_EQ(pc.fields[6].datatype, sensor_msgs::PointField::UINT8);
  auto f = [&](int i, int off) {
    float v;
    std::memcpy(&v, &pc.data[i * 28 + off], 4);
    return v;
  };
  EXPECT_FLOAT_EQ(f(0, 0), 2.0f * 10.f / 50.f);
  EXPECT_FLOAT_EQ(f(0, 4), 0.f);
  EXPECT_FLOAT_EQ(f(0, 8), 2.0f);
  EXPECT_FLOAT_EQ(f(0, 12), 0.5f);
  uint32_t matches;
  std::memcpy(&matches, &pc.data[20], 4);
  EXPECT_EQ(matches, 7u);
  EXPECT_EQ(pc.data[24], kLabelWire);
  EXPECT_FLOAT_EQ(f(1, 4), 20.f / 50.f);  // unit depth on the ray
  EXPECT_FLOAT_EQ(f(1, 8), 1.f);
  EXPECT_TRUE(std::isnan(f(1, 12)));
  EXPECT_TRUE(std::isnan(f(1, 16)));
}

FrameResult resultWithWire() {
  FrameResult r;
  WireTrack3D w;
  w.id = 4;
  w.level = kLevelHead;
  for (int i = -5; i <= 5; ++i) w.points_odom.emplace_back(0.2 * i, -0.3, 3.0);  // in front
  r.wires.push_back(w);
  WireAlertInfo a;
  a.id = 4;
  a.level = kLevelHead;
  a.distance_m = 3.0f;
  a.time_to_contact_s = 2.5f;
  a.points_odom = w.points_odom;
  r.alerts.push_back(a);
  r.edge_points = 123;
  r.reset_reason = "x";
  r.scale_source = ScaleSource::kImu;
  return r;
}

TEST(Messages, AlertsStatusWiresMarkers) {
  const FrameResult r = resultWithWire();
  std_msgs::Header h;
  h.frame_id = "odom";
  h.stamp = ros::Time(5, 0);
  thin_wire_vo::WireAlertArray al;
  toAlertArrayMsg(r, h, &al);
  ASSERT_EQ(al.alerts.size(), 1u);
  EXPECT_EQ(al.header.stamp, h.stamp);
  EXPECT_EQ(al.alerts[0].level, thin_wire_vo::WireAlert::LEVEL_HEAD);
  EXPECT_FLOAT_EQ(al.alerts[0].time_to_contact, 2.5f);
  EXPECT_EQ(al.alerts[0].points.size(), 11u);
  thin_wire_vo::TrackingStatus st;
  toStatusMsg(r, 9, h, &st);
  EXPECT_EQ(st.edge_points, 123u);
  EXPECT_EQ(st.frames_dropped, 9u);
  EXPECT_EQ(st.reset_reason, "x");
  EXPECT_EQ(st.scale_source, thin_wire_vo::TrackingStatus::SCALE_IMU);
  EXPECT_TRUE(std::isnan(st.camera_height_m));
  sensor_msgs::PointCloud2 wc;
  wiresToCloud(r.wires, h, &wc);
  EXPECT_EQ(wc.width, 11u);
  EXPECT_EQ(wc.header.frame_id, "odom");
  visualization_msgs::MarkerArray ma;
  toMarkers(r, h, &ma);
  ASSERT_EQ(ma.markers.size(), 3u);
  EXPECT_EQ(ma.markers[0].action, visualization_msgs::Marker::DELETEALL);
  EXPECT_EQ(ma.markers[1].type, visualization_msgs::Marker::LINE_STRIP);
  EXPECT_FLOAT_EQ(ma.markers[1].color.r, 1.f);
  EXPECT_FLOAT_EQ(ma.markers[1].color.g, 0.f);
  EXPECT_EQ(ma.markers[2].type, visualization_msgs::Marker::TEXT_VIEW_FACING);
  EXPECT_NE(ma.markers[2].text.find("3.0 m"), std::string::npos);
  toMarkers(FrameResult(), h, &ma);
  ASSERT_EQ(ma.markers.size(), 1u);  // nothing: DELETEALL only
}

TEST(DebugImage, DrawsWiresAndAlerts) {
  CameraModel cam;
  cam.width = 160;
  cam.height = 120;
  cam.fx = cam.fy = 100;
  cam.cx = 80;
  cam.cy = 60;
  const cv::Mat gray(120, 160, CV_8UC1, cv::Scalar(100));
  EdgeMap em;
  cv::Mat bgr;
  drawDebugImage(gray, em, resultWithWire(), cam, &bgr);
  ASSERT_EQ(bgr.type(), CV_8UC3);
  ASSERT_EQ(bgr.size(), gray.size());
  // The head-level wire projects to row 60 - 0.3/3*100 = 50: red pixels there.
  const cv::Vec3b p = bgr.at<cv::Vec3b>(50, 80);
  EXPECT_GT(p[2], 200);
  EXPECT_LT(p[1], 60);
}

}  // namespace
}  // namespace twv
