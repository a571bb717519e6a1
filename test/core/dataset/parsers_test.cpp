// Text parsers: IMU CSV column detection and units, EuRoC csv/yaml, camera_calibration YAML,
// stamps in file names. Bad rows must be reported with their line number.
#include "thin_wire_vo/dataset/parsers.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace twv;

namespace {

bool anyIssueContains(const ParseReport& r, const std::string& s) {
  for (const auto& i : r.issues)
    if (i.find(s) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(ImuCsv, EurocHeaderNanoseconds) {
  const std::string text =
      "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m "
      "s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\r\n"
      "1403715273262142976,-0.002,0.017,0.077,9.087,0.130,-3.693\r\n"
      "1403715273267142912,-0.001,0.019,0.078,9.079,0.122,-3.694\r\n";
  std::vector<ImuSample> s;
  ParseReport rep;
  ImuCsvLayout L;
  std::string err;
  ASSERT_TRUE(parseImuCsv(text, "imu.csv", &s, &rep, &L, &err)) << err;
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(L.time_unit, TimeUnit::kNs);
  EXPECT_NEAR(s[0].t, 1403715273.262142976, 1e-6);
  // double s at 1.4e9 s resolves 2.4e-7 s: that is the precision of ImuSample::t.
  EXPECT_NEAR(s[1].t - s[0].t, 0.004999936, 3e-7);
  EXPECT_DOUBLE_EQ(s[0].gyro.x(), -0.002);
  EXPECT_DOUBLE_EQ(s[0].accel.z(), -3.693);
  EXPECT_EQ(rep.bad_rows, 0);
}

TEST(ImuCsv, PhoneAppReorderedColumnsDegreesAndG) {
  // Accel first, gyro in deg/s, accel in g, seconds with decimals, semicolons.
  const std::string text =
      "time(s);accX(g);accY(g);accZ(g);gyroX(deg/s);gyroY(deg/s);gyroZ(deg/s);magX\n"
      "10.000;0;0;1;90;0;0;5\n"
      "10.010;0;0.5;1;0;180;0;5\n";
  std::vector<ImuSample> s;
  ParseReport rep;
  ImuCsvLayout L;
  std::string err;
  ASSERT_TRUE(parseImuCsv(text, "p.csv", &s, &rep, &L, &err)) << err;
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(L.separator, ';');
  EXPECT_NEAR(s[0].t, 10.0, 1e-12);
  EXPECT_NEAR(s[0].accel.z(), 9.80665, 1e-9);
  EXPECT_NEAR(s[1].accel.y(), 0.5 * 9.80665, 1e-9);
  EXPECT_NEAR(s[0].gyro.x(), M_PI / 2, 1e-12);
  EXPECT_NEAR(s[1].gyro.y(), M_PI, 1e-12);
}

TEST(ImuCsv, ShortNamesAutoUnitFromSpacing) {
  // Integer stamps since boot (not epoch): the unit comes from the 5 ms spacing.
  const std::string text =
      "t,ax,ay,az,wx,wy,wz\n"
      "123456000000,1,2,3,4,5,6\n"
      "123461000000,1,2,3,4,5,6\n"
      "123466000000,1,2,3,4,5,6\n";
  std::vector<ImuSample> s;
  ParseReport rep;
  ImuCsvLayout L;
  std::string err;
  ASSERT_TRUE(parseImuCsv(text, "p.csv", &s, &rep, &L, &err)) << err;
  EXPECT_EQ(L.time_unit, TimeUnit::kNs);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_NEAR(s[1].t - s[0].t, 0.005, 1e-9);
  EXPECT_EQ(s[0].accel, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(s[0].gyro, Eigen::Vector3d(4, 5, 6));
}

TEST(ImuCsv, AndroidStyleNamesAndMillisecondHeader) {
  const std::string text =
      "timestamp_ms,angular_velocity_x,angular_velocity_y,angular_velocity_z,"
      "linear_acceleration_x,linear_acceleration_y,linear_acceleration_z\n"
      "1000,0.1,0.2,0.3,1,2,3\n"
      "1010,0.1,0.2,0.3,1,2,3\n";
  std::vector<ImuSample> s;
  ParseReport rep;
  ImuCsvLayout L;
  std::string err;
  ASSERT_TRUE(parseImuCsv(text, "a.csv", &s, &rep, &L, &err)) << err;
  EXPECT_EQ(L.time_unit, TimeUnit::kMs);
  EXPECT_NEAR(s[1].t - s[0].t, 0.010, 1e-12);
  EXPECT_NEAR(s[0].gyro.z(), 0.3, 1e-12);
}

TEST(ImuCsv, BadRowsReportedWithLineNumbersAndSkipped) {
  const std::string text =
      "timestamp,gyro_x,gyro_y,gyro_z,acc_x,acc_y,acc_z\n"  // line 1
      "1.000,0,0,0,0,0,9.8\n"                               // 2
      "1.005,0,zero,0,0,0,9.8\n"                            // 3: not a number
      "1.010,0,0,0\n"                                       // 4: too few fields
      "\n"                                                  // 5: blank
      "0.995,0,0,0,0,0,9.8\n"                               // 6: goes backwards
      "1.015,0,0,nan,0,0,9.8\n"                             // 7: nan
      "1.015,0,0,0,0,0,9.8\n"                               // 8
      "1.015,0,0,0,0,0,9.7\n";                              // 9: duplicate stamp
  std::vector<ImuSample> s;
  ParseReport rep;
  std::string err;
  ASSERT_TRUE(parseImuCsv(text, "imu.csv", &s, &rep, nullptr, &err)) << err;
  EXPECT_EQ(rep.bad_rows, 3);
  EXPECT_EQ(rep.non_monotonic, 1);
  EXPECT_EQ(rep.duplicates, 1);
  EXPECT_TRUE(anyIssueContains(rep, "imu.csv:3:"));
  EXPECT_TRUE(anyIssueContains(rep, "imu.csv:4:"));
  EXPECT_TRUE(anyIssueContains(rep, "imu.csv:6: timestamp earlier"));
  EXPECT_TRUE(anyIssueContains(rep, "imu.csv:7:"));
  EXPECT_TRUE(anyIssueContains(rep, "imu.csv:9: duplicated"));
  ASSERT_EQ(s.size(), 3u);  // 0.995, 1.000, 1.015 (sorted, duplicate dropped)
  EXPECT_NEAR(s[0].t, 0.995, 1e-12);
  EXPECT_NEAR(s[2].accel.z(), 9.8, 1e-12);  // first of the duplicates kept
}

TEST(ImuCsv, MissingColumnsAndNoHeaderAreErrors) {
  std::vector<ImuSample> s;
  ParseReport rep;
  std::string err;
  EXPECT_FALSE(
      parseImuCsv("timestamp,acc_x,acc_y,acc_z\n1,0,0,9.8\n", "x.csv", &s, &rep, nullptr, &err));
  EXPECT_NE(err.find("gyro_x"), std::string::npos) << err;
  EXPECT_FALSE(parseImuCsv("1,2,3,4,5,6,7\n", "x.csv", &s, &rep, nullptr, &err));
  EXPECT_NE(err.find("no header"), std::string::npos) << err;
  EXPECT_FALSE(parseImuCsv("", "x.csv", &s, &rep, nullptr, &err));
  EXPECT_FALSE(parseImuCsv("t,gx,gy,gz,ax,ay,az\nfoo\n", "x.csv", &s, &rep, nullptr, &err));
  EXPECT_NE(err.find("no readable"), std::string::npos) << err;
}

TEST(TimeUnits, ResolveFromSpacingAndMagnitude) {
  EXPECT_EQ(resolveTimeUnit({1e18L, 1e18L + 50e6L}, false, 1e-3, 5), TimeUnit::kNs);
  EXPECT_EQ(resolveTimeUnit({1583412345123LL, 1583412345156LL}, false, 1e-3, 5), TimeUnit::kMs);
  // 1 ms or 1 s spacing: epoch-plausible magnitude decides; else the finer unit.
  EXPECT_EQ(resolveTimeUnit({1583412345, 1583412346, 1583412347}, false, 1e-3, 5), TimeUnit::kS);
  EXPECT_EQ(resolveTimeUnit({100, 101, 102}, false, 1e-3, 5), TimeUnit::kMs);
  EXPECT_EQ(resolveTimeUnit({1.5L, 1.55L}, true, 1e-3, 5), TimeUnit::kS);
  EXPECT_EQ(resolveTimeUnit({1583412345123456789LL}, false, 1e-3, 5), TimeUnit::kNs);
  long double v;
  bool frac;
  ASSERT_TRUE(parseStampFromStem("1583412345123456789", &v, &frac));
  EXPECT_FALSE(frac);
  EXPECT_EQ(static_cast<long long>(v), 1583412345123456789LL);  // exact
  ASSERT_TRUE(parseStampFromStem("1583412345.123456", &v, &frac));
  EXPECT_TRUE(frac);
  EXPECT_FALSE(parseStampFromStem("frame_001", &v, &frac));
  EXPECT_FALSE(parseStampFromStem("1.2.3", &v, &frac));
  EXPECT_FALSE(parseNumber("0x10", &v, &frac));
  EXPECT_FALSE(parseNumber("inf", &v, &frac));
  EXPECT_FALSE(parseNumber("1e99999", &v, &frac));
}

TEST(EurocCsv, RowsParsedBadRowsReported) {
  const std::string text =
      "#timestamp [ns],filename\n"
      "1403715273262142976,1403715273262142976.png\n"
      "garbage\n"
      "1403715273312143104,1403715273312143104.png\n"
      "1403715273312143104,dup.png\n"
      "1403715273212143104,early.png\n";
  std::vector<EurocImageRow> rows;
  ParseReport rep;
  std::string err;
  ASSERT_TRUE(parseEurocImageCsv(text, "data.csv", &rows, &rep, &err)) << err;
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].filename, "early.png");  // sorted by stamp
  EXPECT_EQ(rows[1].stamp_ns, 1403715273262142976LL);
  EXPECT_EQ(rep.bad_rows, 1);
  EXPECT_EQ(rep.duplicates, 1);
  EXPECT_EQ(rep.non_monotonic, 1);
  EXPECT_TRUE(anyIssueContains(rep, "data.csv:3:"));
  EXPECT_TRUE(anyIssueContains(rep, "data.csv:5:"));
  EXPECT_TRUE(anyIssueContains(rep, "data.csv:6:"));
  EXPECT_FALSE(parseEurocImageCsv("#timestamp [ns],filename\n", "d.csv", &rows, &rep, &err));
}

TEST(EurocYaml, CameraSensorWithOpenCvDirective) {
  const std::string text =
      "%YAML:1.0\n"
      "sensor_type: camera\n"
      "T_BS:\n  cols: 4\n  rows: 4\n"
      "  data: [0.0, -1.0, 0.0, 0.1,\n         1.0, 0.0, 0.0, 0.2,\n"
      "         0.0, 0.0, 1.0, 0.3,\n         0.0, 0.0, 0.0, 1.0]\n"
      "rate_hz: 20\nresolution: [752, 480]\ncamera_model: pinhole\n"
      "intrinsics: [458.654, 457.296, 367.215, 248.375] #fu, fv, cu, cv\n"
      "distortion_model: radial-tangential\n"
      "distortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]\n";
  EurocSensor s;
  std::string err;
  ASSERT_TRUE(parseEurocSensorYaml(text, &s, &err)) << err;
  EXPECT_EQ(s.sensor_type, "camera");
  ASSERT_TRUE(s.has_camera);
  EXPECT_EQ(s.camera.width, 752);
  EXPECT_EQ(s.camera.height, 480);
  EXPECT_DOUBLE_EQ(s.camera.fx, 458.654);
  EXPECT_DOUBLE_EQ(s.camera.cy, 248.375);
  EXPECT_DOUBLE_EQ(s.camera.k1, -0.28340811);
  EXPECT_DOUBLE_EQ(s.camera.p2, 1.76187114e-05);
  EXPECT_DOUBLE_EQ(s.rate_hz, 20);
  ASSERT_TRUE(s.has_T_BS);
  EXPECT_NEAR(s.T_BS.linear()(0, 1), -1.0, 1e-12);
  EXPECT_NEAR(s.T_BS.translation().z(), 0.3, 1e-12);
}

TEST(EurocYaml, BadFilesGiveErrors) {
  EurocSensor s;
  std::string err;
  EXPECT_FALSE(parseEurocSensorYaml("%YAML:1.0\nT_BS: {data: [1, 2, 3]}\n", &s, &err));
  EXPECT_NE(err.find("16"), std::string::npos) << err;
  EXPECT_FALSE(parseEurocSensorYaml("T_BS: {data: [2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}\n", &s,
                                    &err));  // not a rotation
  EXPECT_FALSE(parseEurocSensorYaml("intrinsics: [1, 1, 1]\nresolution: [10, 10]\n", &s, &err));
  EXPECT_FALSE(parseEurocSensorYaml(
      "intrinsics: [1, 1, 1, 1]\nresolution: [10, 10]\ndistortion_model: equidistant\n"
      "distortion_coefficients: [0.1, 0, 0, 0]\n",
      &s, &err));
  EXPECT_NE(err.find("equidistant"), std::string::npos) << err;
  EXPECT_FALSE(parseEurocSensorYaml("a: [unclosed\n", &s, &err));
  EXPECT_FALSE(parseEurocSensorYaml(std::string(100, '[') + std::string(100, ']'), &s, &err));
  EXPECT_NE(err.find("deeply"), std::string::npos) << err;
}

TEST(CameraYaml, CameraCalibrationFormat) {
  const std::string text =
      "image_width: 752\nimage_height: 480\ncamera_name: phone\n"
      "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [500, 0, 376, 0, 501, 240, 0, 0, 1]\n"
      "distortion_model: plumb_bob\n"
      "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [-0.1, 0.01, 0.001, 0.002, 0.0005]\n"
      "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
      "T_cam_imu: [[0, -1, 0, 0.01], [-1, 0, 0, 0.02], [0, 0, -1, 0.03], [0, 0, 0, 1]]\n";
  CameraYaml c;
  std::string err;
  ASSERT_TRUE(parseCameraCalibrationYaml(text, &c, &err)) << err;
  EXPECT_EQ(c.camera.width, 752);
  EXPECT_DOUBLE_EQ(c.camera.fy, 501);
  EXPECT_DOUBLE_EQ(c.camera.cx, 376);
  EXPECT_DOUBLE_EQ(c.camera.k3, 0.0005);
  EXPECT_DOUBLE_EQ(c.camera.p1, 0.001);
  EXPECT_EQ(c.camera_name, "phone");
  ASSERT_TRUE(c.has_T_cam_imu);
  EXPECT_NEAR(c.T_cam_imu.translation().y(), 0.02, 1e-12);
  EXPECT_NEAR(c.T_cam_imu.linear()(2, 2), -1, 1e-12);
}

TEST(CameraYaml, KalibrAndErrors) {
  CameraYaml c;
  std::string err;
  ASSERT_TRUE(parseCameraCalibrationYaml(
      "cam0:\n  camera_model: pinhole\n  intrinsics: [400, 401, 320, 240]\n"
      "  distortion_model: radtan\n  distortion_coeffs: [0.1, -0.01, 0, 0]\n"
      "  resolution: [640, 480]\n",
      &c, &err))
      << err;
  EXPECT_EQ(c.camera.width, 640);
  EXPECT_DOUBLE_EQ(c.camera.k1, 0.1);
  EXPECT_FALSE(c.has_T_cam_imu);
  EXPECT_FALSE(parseCameraCalibrationYaml("image_width: 10\n", &c, &err));
  EXPECT_FALSE(parseCameraCalibrationYaml(
      "image_width: 10\nimage_height: 10\ncamera_matrix: {data: [1, 0.5, 5, 0, 1, 5, 0, 0, 1]}\n",
      &c, &err));
  EXPECT_NE(err.find("skew"), std::string::npos) << err;
  EXPECT_FALSE(parseCameraCalibrationYaml(
      "image_width: 10\nimage_height: 10\ncamera_matrix: {data: [0, 0, 5, 0, 1, 5, 0, 0, 1]}\n", &c,
      &err));
  EXPECT_FALSE(parseCameraCalibrationYaml(
      "image_width: 10\nimage_height: 10\ncamera_matrix: {data: [9, 0, 5, 0, 9, 5, 0, 0, 1]}\n"
      "distortion_model: fisheye\ndistortion_coefficients: {data: [0.1, 0, 0, 0]}\n",
      &c, &err));
  EXPECT_FALSE(parseCameraCalibrationYaml("- just\n- a list\n", &c, &err));
}
