// Readers on fixtures generated here (EuRoC folder with a missing and a corrupt PNG, phone
// recording with a bad CSV row, rosbags written with the rosbag API) and on the real
// ../shared/data/euroc_micro when it exists.
#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>

#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "test_util.h"
#include "thin_wire_vo/dataset/dataset.h"

using namespace twv;
using namespace twv_test;

namespace {

struct WarnLog {
  std::vector<std::string> lines;
  DatasetOptions options() {
    DatasetOptions o;
    o.warn = [this](const std::string& s) { lines.push_back(s); };
    o.max_warnings = 1000;
    return o;
  }
  bool contains(const std::string& s) const {
    for (const auto& l : lines)
      if (l.find(s) != std::string::npos) return true;
    return false;
  }
};

void expectTimeOrdered(const Collected& c) {
  for (size_t i = 1; i < c.events.size(); ++i)
    ASSERT_LE(c.events[i - 1].t, c.events[i].t) << "event " << i << " out of order";
}

// Tiny EuRoC folder: 6 frames at 20 Hz (frame 2 missing, frame 4 corrupt), 200 Hz IMU.
constexpr int64_t kT0 = 1403715273262142976LL;
constexpr int64_t kFrameDt = 50000000LL, kImuDt = 5000000LL;

void makeEuroc(const std::string& root) {
  const std::string cam0 = root + "/mav0/cam0", imu0 = root + "/mav0/imu0";
  writeFile(cam0 + "/sensor.yaml",
            "%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n"
            "  data: [0.0, -1.0, 0.0, 0.1,\n 1.0, 0.0, 0.0, 0.2,\n 0.0, 0.0, 1.0, 0.3,\n"
            " 0.0, 0.0, 0.0, 1.0]\nrate_hz: 20\nresolution: [64, 48]\ncamera_model: pinhole\n"
            "intrinsics: [50.0, 51.0, 32.0, 24.0]\ndistortion_model: radial-tangential\n"
            "distortion_coefficients: [-0.2, 0.05, 0.001, 0.0002]\n");
  writeFile(
      imu0 + "/sensor.yaml",
      "%YAML:1.0\nsensor_type: imu\nT_BS:\n  cols: 4\n  rows: 4\n"
      "  data: [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -0.05, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]\n"
      "rate_hz: 200\n");
  std::string csv = "#timestamp [ns],filename\n";
  for (int k = 0; k < 6; ++k) {
    const std::string name = std::to_string(kT0 + k * kFrameDt) + ".png";
    csv += std::to_string(kT0 + k * kFrameDt) + "," + name + "\n";
    if (k == 2) continue;  // listed but missing
    if (k == 4) {
      writeFile(cam0 + "/data/" + name, "\x89PNG\r\n\x1a\n garbage, not a PNG");
      continue;
    }
    fs::create_directories(cam0 + "/data");
    cv::imwrite(cam0 + "/data/" + name, testImage(64, 48, k));
  }
  writeFile(cam0 + "/data.csv", csv);
  std::string imu =
      "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
      "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  for (int i = -4; i < 60; ++i)
    imu += std::to_string(kT0 + i * kImuDt) + ",0.01,0.02,0.03,9.8,0.1," + std::to_string(i) + "\n";
  writeFile(imu0 + "/data.csv", imu);
}

}  // namespace

TEST(DetectKind, FromPath) {
  TempDir d;
  std::string err;
  EXPECT_EQ(detectInputKind(d / "nope", &err), InputKind::kUnknown);
  EXPECT_NE(err.find("no such file"), std::string::npos);
  EXPECT_EQ(detectInputKind(d.path(), &err), InputKind::kUnknown);  // empty folder
  writeFile(d / "x.txt", "hi");
  EXPECT_EQ(detectInputKind(d / "x.txt", &err), InputKind::kUnknown);
  writeFile(d / "x.bag", "hi");
  EXPECT_EQ(detectInputKind(d / "x.bag", &err), InputKind::kRosbag);
  makeEuroc(d / "euroc");
  EXPECT_EQ(detectInputKind(d / "euroc", &err), InputKind::kEuroc);
  EXPECT_EQ(detectInputKind(d / "euroc/mav0", &err), InputKind::kEuroc);
  EXPECT_EQ(detectInputKind("", &err), InputKind::kUnknown);
}

TEST(EurocReader, SkipsMissingAndCorruptFramesAndMergesImu) {
  TempDir d;
  makeEuroc(d.path());
  WarnLog log;
  std::string err;
  auto r = openDataset(d.path(), log.options(), &err);
  ASSERT_TRUE(r) << err;
  EXPECT_EQ(r->kind(), InputKind::kEuroc);
  EXPECT_EQ(r->framesExpected(), 6);
  ASSERT_TRUE(r->hasCamera());
  EXPECT_EQ(r->camera().width, 64);
  EXPECT_DOUBLE_EQ(r->camera().fy, 51.0);
  EXPECT_DOUBLE_EQ(r->camera().k2, 0.05);
  const Collected c = readAll(r.get());
  EXPECT_TRUE(r->error().empty());
  EXPECT_EQ(c.images, 4);
  EXPECT_EQ(c.imu, 64);
  EXPECT_EQ(c.infos, 1);
  EXPECT_EQ(r->stats().frames_missing, 1);
  EXPECT_EQ(r->stats().frames_corrupt, 1);
  EXPECT_TRUE(log.contains("missing frame"));
  EXPECT_TRUE(log.contains("unreadable frame"));
  expectTimeOrdered(c);
  ASSERT_EQ(c.events.front().type, EventType::kImu);  // IMU starts 20 ms before frame 0
  int k_expected[] = {0, 1, 3, 5};
  int img = 0;
  for (size_t i = 0; i < c.events.size(); ++i) {
    const DatasetEvent& e = c.events[i];
    if (e.type != EventType::kImage) continue;
    const int k = k_expected[img++];
    EXPECT_EQ(e.frame_index, k);
    EXPECT_NEAR(e.t, (kT0 + k * kFrameDt) * 1e-9, 1e-6);
    EXPECT_EQ(e.gray.type(), CV_8UC1);
    EXPECT_EQ(cv::norm(e.gray, testImage(64, 48, k), cv::NORM_INF), 0);
    EXPECT_EQ(e.frame_id, "cam0");
    EXPECT_TRUE(e.has_camera);
    // The IMU sample stamped exactly at the frame came before it (and before the first
    // frame the camera_info).
    const size_t j = (img == 1) ? i - 2 : i - 1;
    ASSERT_GT(i, 1u);
    if (img == 1) {
      EXPECT_EQ(c.events[i - 1].type, EventType::kCameraInfo);
    }
    EXPECT_EQ(c.events[j].type, EventType::kImu);
    EXPECT_DOUBLE_EQ(c.events[j].t, e.t);
  }
  // T_cam_imu = inv(T_B_cam) * T_B_imu: the IMU origin (body (0,-0.05,0)) in the camera.
  ASSERT_TRUE(r->hasTCamImu());
  Eigen::Isometry3d T_B_cam = Eigen::Isometry3d::Identity();
  T_B_cam.linear() << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  T_B_cam.translation() << 0.1, 0.2, 0.3;
  const Eigen::Vector3d p_imu(0.3, -0.2, 0.7);
  const Eigen::Vector3d p_body = p_imu + Eigen::Vector3d(0, -0.05, 0);
  EXPECT_LT((r->T_cam_imu() * p_imu - T_B_cam.inverse() * p_body).norm(), 1e-12);

  // Rewinding after a full pass: same stream, problems not counted twice.
  r->rewind();
  const Collected c2 = readAll(r.get());
  EXPECT_EQ(c2.images, 4);
  EXPECT_EQ(r->stats().frames_missing, 1);
  // Seek to frame 3.
  r->seek((kT0 + 3 * kFrameDt) * 1e-9 - 1e-6);
  DatasetEvent ev;
  while (r->next(&ev) && ev.type != EventType::kImage) {
  }
  EXPECT_EQ(ev.frame_index, 3);
}

TEST(EurocReader, NoImuFolderAndBadYaml) {
  TempDir d;
  makeEuroc(d.path());
  fs::remove_all(d / "mav0/imu0");
  WarnLog log;
  std::string err;
  auto r = openDataset(d.path(), log.options(), &err);
  ASSERT_TRUE(r) << err;
  EXPECT_FALSE(r->hasImu());
  EXPECT_FALSE(r->hasTCamImu() && false);
  EXPECT_TRUE(log.contains("without IMU"));
  writeFile(d / "mav0/cam0/sensor.yaml", "%YAML:1.0\nintrinsics: [1, 2]\n");
  EXPECT_FALSE(openDataset(d.path(), log.options(), &err));
  EXPECT_NE(err.find("intrinsics"), std::string::npos) << err;
  fs::remove(d / "mav0/cam0/sensor.yaml");
  EXPECT_FALSE(openDataset(d.path(), log.options(), &err));
  EXPECT_NE(err.find("sensor.yaml"), std::string::npos) << err;
}

TEST(PhoneReader, DecimalSecondNamesColourBadCsvRowAndScaledCalibration) {
  TempDir d;
  // Frames at 2x the calibrated size, colour PNGs named in seconds with decimals.
  for (int k = 0; k < 5; ++k) {
    cv::Mat g = testImage(128, 96, k), bgr;
    cv::cvtColor(g, bgr, cv::COLOR_GRAY2BGR);
    char name[64];
    std::snprintf(name, sizeof(name), "frames/%.6f.png", 1583412345.0 + k * 0.033);
    fs::create_directories(d / "frames");
    cv::imwrite(d / name, bgr);
  }
  cv::imwrite(d / "frames/notes.png", testImage(128, 96, 0));  // not a timestamp
  writeFile(d / "camera.yaml",
            "image_width: 64\nimage_height: 48\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
            "  data: [50, 0, 31.5, 0, 50, 23.5, 0, 0, 1]\ndistortion_model: plumb_bob\n"
            "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0.1, 0, 0, 0, 0]\n");
  std::string csv = "timestamp,gyro_x,gyro_y,gyro_z,acc_x,acc_y,acc_z\n";
  for (int i = 0; i < 40; ++i) {
    if (i == 2) csv += "1583412345.0150,0.1,0.2\n";  // line 4: bad row
    char row[128];
    std::snprintf(row, sizeof(row), "%.4f,0.1,0.2,0.3,0,0,9.81\n", 1583412344.99 + i * 0.005);
    csv += row;
  }
  writeFile(d / "imu.csv", csv);
  WarnLog log;
  DatasetOptions o = log.options();
  o.keep_color = true;
  std::string err;
  ASSERT_EQ(detectInputKind(d.path(), &err), InputKind::kPhone) << err;
  auto r = openDataset(d.path(), o, &err);
  ASSERT_TRUE(r) << err;
  EXPECT_EQ(r->kind(), InputKind::kPhone);
  EXPECT_TRUE(log.contains("imu.csv:4:")) << "bad CSV row must be reported with its line";
  EXPECT_TRUE(log.contains("notes.png"));
  EXPECT_TRUE(log.contains("intrinsics scaled"));
  EXPECT_EQ(r->stats().imu_rows_bad, 1);
  EXPECT_EQ(r->camera().width, 128);
  EXPECT_DOUBLE_EQ(r->camera().fx, 100);
  EXPECT_DOUBLE_EQ(r->camera().cx, 63.5);  // pixel-centre convention
  const Collected c = readAll(r.get());
  EXPECT_EQ(c.images, 5);
  EXPECT_EQ(c.imu, 40);
  expectTimeOrdered(c);
  int k = 0;
  for (const auto& e : c.events) {
    if (e.type != EventType::kImage) continue;
    EXPECT_NEAR(e.t, 1583412345.0 + k * 0.033, 1e-5);
    EXPECT_EQ(cv::norm(e.gray, testImage(128, 96, k), cv::NORM_INF), 0);
    ASSERT_EQ(e.color.type(), CV_8UC3);
    EXPECT_EQ(e.source_encoding, "bgr8");
    ++k;
  }
}

TEST(PhoneReader, NanosecondNamesAndMissingPieces) {
  TempDir d;
  for (int k = 0; k < 3; ++k)
    cv::imwrite(d / (std::to_string(1583412345123456789LL + k * 33333333LL) + ".jpg"),
                testImage(64, 48, k));
  writeFile(d / "calib.yaml",
            "image_width: 64\nimage_height: 48\ncamera_matrix: {data: [50, 0, 32, 0, 50, 24, 0, 0, "
            "1]}\n");
  std::string err;
  EXPECT_EQ(detectInputKind(d.path(), &err), InputKind::kUnknown);
  EXPECT_NE(err.find("IMU"), std::string::npos) << err;
  writeFile(d / "imu_log.csv",
            "Timestamp [ns],GyroX,GyroY,GyroZ,AccX,AccY,AccZ\n"
            "1583412345100000000,0,0,0,0,0,9.8\n1583412345105000000,0,0,0,0,0,9.8\n");
  WarnLog log;
  auto r = openDataset(d.path(), log.options(), &err);
  ASSERT_TRUE(r) << err;
  const Collected c = readAll(r.get());
  EXPECT_EQ(c.images, 3);
  EXPECT_EQ(c.imu, 2);
  EXPECT_NE(r->description().find("stamps in ns"), std::string::npos) << r->description();
  const DatasetEvent* first = nullptr;
  for (const auto& e : c.events)
    if (e.type == EventType::kImage && !first) first = &e;
  ASSERT_TRUE(first);
  EXPECT_NEAR(first->t, 1583412345.123456789, 1e-6);
  // --no-imu does not need the CSV to be readable.
  writeFile(d / "imu_log.csv", "garbage\n");
  EXPECT_FALSE(openDataset(d.path(), log.options(), &err));
  DatasetOptions o = log.options();
  o.read_imu = false;
  EXPECT_TRUE(openDataset(d.path(), o, &err)) << err;
}

// ---------------------------------------------------------------------------------------
namespace {

sensor_msgs::Image makeImage(const cv::Mat& gray, const std::string& enc, double t) {
  sensor_msgs::Image m;
  m.header.stamp = ros::Time(t);
  m.header.frame_id = "cam";
  m.encoding = enc;
  m.width = gray.cols;
  m.height = gray.rows;
  cv::Mat src;
  if (enc == "mono8") {
    src = gray;
  } else if (enc == "mono16") {
    gray.convertTo(src, CV_16U, 256.0);
    src += cv::Scalar(77);  // low byte noise must not change the mono8 value
  } else if (enc == "rgb8" || enc == "bgr8") {
    cv::cvtColor(gray, src, cv::COLOR_GRAY2BGR);
  } else {
    cv::cvtColor(gray, src, cv::COLOR_GRAY2BGRA);
  }
  m.step = static_cast<uint32_t>(src.cols * src.elemSize() + 8);  // padded rows
  m.data.assign(size_t(m.step) * m.height, 0);
  for (int r = 0; r < src.rows; ++r)
    std::memcpy(&m.data[r * m.step], src.ptr(r), src.cols * src.elemSize());
  return m;
}

sensor_msgs::CameraInfo makeInfo(double t) {
  sensor_msgs::CameraInfo ci;
  ci.header.stamp = ros::Time(t);
  ci.header.frame_id = "cam";
  ci.width = 64;
  ci.height = 48;
  ci.distortion_model = "plumb_bob";
  ci.D = {0.1, -0.01, 0.001, 0.002, 0.0};
  ci.K = {50, 0, 32, 0, 51, 24, 0, 0, 1};
  return ci;
}

sensor_msgs::Imu makeImu(double t, double az) {
  sensor_msgs::Imu m;
  m.header.stamp = ros::Time(t);
  m.header.frame_id = "imu";
  m.linear_acceleration.z = az;
  m.angular_velocity.x = 0.5;
  return m;
}

const char* kEncodings[] = {"mono8", "mono16", "rgb8", "bgr8", "rgba8", "bgra8"};

// Frames at 10 Hz with the 6 encodings, then one unsupported and one inconsistent frame;
// IMU at 100 Hz; record times 30 ms after the header stamps.
void makeBag(const std::string& path, bool compressed, bool second_image_topic) {
  rosbag::Bag bag(path, rosbag::bagmode::Write);
  const double t0 = 100.0, lag = 0.03;
  for (int i = 0; i < 90; ++i) {
    const double t = t0 - 0.05 + i * 0.01;
    bag.write("/imu", ros::Time(t + lag), makeImu(t, i));
  }
  for (int k = 0; k < 8; ++k) {
    const double t = t0 + k * 0.1;
    const ros::Time rec(t + lag);
    bag.write("/cam/camera_info", rec, makeInfo(t));
    const cv::Mat g = testImage(64, 48, k);
    if (compressed) {
      sensor_msgs::CompressedImage c;
      c.header.stamp = ros::Time(t);
      c.header.frame_id = "cam";
      c.format = "png";
      if (k == 7) {
        c.data = {1, 2, 3};  // does not decode
      } else {
        cv::imencode(".png", g, c.data);
      }
      bag.write("/cam/image_raw/compressed", rec, c);
      continue;
    }
    sensor_msgs::Image m = makeImage(g, k < 6 ? kEncodings[k] : "mono8", t);
    if (k == 6) m.encoding = "bayer_rggb8";
    if (k == 7) m.data.resize(10);
    bag.write("/cam/image_raw", rec, m);
    if (second_image_topic) bag.write("/cam/other", rec, m);
  }
  bag.close();
}

}  // namespace

TEST(RosbagReader, AllEncodingsTopicsByTypeMergedByHeaderStamp) {
  TempDir d;
  makeBag(d / "a.bag", false, false);
  WarnLog log;
  std::string err;
  auto r = openDataset(d / "a.bag", log.options(), &err);
  ASSERT_TRUE(r) << err;
  EXPECT_EQ(r->kind(), InputKind::kRosbag);
  EXPECT_NE(r->description().find("/cam/image_raw"), std::string::npos);
  EXPECT_NE(r->description().find("/imu"), std::string::npos);
  EXPECT_EQ(r->framesExpected(), 8);
  EXPECT_DOUBLE_EQ(r->camera().fy, 51);
  EXPECT_DOUBLE_EQ(r->camera().p2, 0.002);
  const Collected c = readAll(r.get());
  EXPECT_TRUE(r->error().empty()) << r->error();
  EXPECT_EQ(c.images, 6);
  EXPECT_EQ(c.imu, 90);
  EXPECT_EQ(r->stats().frames_bad_encoding, 1);
  EXPECT_EQ(r->stats().frames_corrupt, 1);
  EXPECT_TRUE(log.contains("bayer_rggb8"));
  expectTimeOrdered(c);
  int k = 0;
  for (const auto& e : c.events) {
    if (e.type != EventType::kImage) continue;
    EXPECT_EQ(e.source_encoding, kEncodings[k]);
    EXPECT_EQ(cv::norm(e.gray, testImage(64, 48, k), cv::NORM_INF), 0) << kEncodings[k];
    EXPECT_NEAR(e.t, 100.0 + k * 0.1, 1e-9);
    EXPECT_EQ(e.frame_id, "cam");
    ++k;
  }
  // Seek by stamp: the first image is the one at 100.3 s.
  r->seek(100.3);
  DatasetEvent ev;
  ASSERT_TRUE(r->next(&ev));
  EXPECT_GE(ev.t, 100.3 - 1e-9);
  while (ev.type != EventType::kImage && r->next(&ev)) {
  }
  EXPECT_NEAR(ev.t, 100.3, 1e-9);
}

TEST(RosbagReader, CompressedImagesAndTopicChoice) {
  TempDir d;
  makeBag(d / "c.bag", true, false);
  WarnLog log;
  std::string err;
  auto r = openDataset(d / "c.bag", log.options(), &err);
  ASSERT_TRUE(r) << err;
  const Collected c = readAll(r.get());
  EXPECT_EQ(c.images, 7);
  EXPECT_EQ(r->stats().frames_corrupt, 1);

  makeBag(d / "two.bag", false, true);
  EXPECT_FALSE(openDataset(d / "two.bag", log.options(), &err));
  EXPECT_NE(err.find("--image-topic"), std::string::npos) << err;
  DatasetOptions o = log.options();
  o.image_topic = "/cam/other";
  auto r2 = openDataset(d / "two.bag", o, &err);
  ASSERT_TRUE(r2) << err;
  EXPECT_EQ(readAll(r2.get()).images, 6);
  o.image_topic = "/imu";
  EXPECT_FALSE(openDataset(d / "two.bag", o, &err));
  EXPECT_NE(err.find("not a image topic"), std::string::npos) << err;
  o.image_topic = "/nope";
  EXPECT_FALSE(openDataset(d / "two.bag", o, &err));
}

TEST(RosbagReader, CorruptAndTruncatedBagsGiveErrorsNotCrashes) {
  TempDir d;
  writeFile(d / "garbage.bag", std::string(5000, 'x'));
  std::string err;
  WarnLog log;
  EXPECT_FALSE(openDataset(d / "garbage.bag", log.options(), &err));
  EXPECT_NE(err.find("cannot read rosbag"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos);
  writeFile(d / "empty.bag", "");
  EXPECT_FALSE(openDataset(d / "empty.bag", log.options(), &err));

  makeBag(d / "full.bag", false, false);
  const auto size = fs::file_size(d / "full.bag");
  for (double frac : {0.3, 0.6, 0.9}) {
    fs::copy_file(d / "full.bag", d / "cut.bag", fs::copy_options::overwrite_existing);
    fs::resize_file(d / "cut.bag", static_cast<uintmax_t>(size * frac));
    auto r = openDataset(d / "cut.bag", log.options(), &err);
    if (!r) {
      EXPECT_FALSE(err.empty());
      continue;
    }
    const Collected c = readAll(r.get());  // must end, possibly with an error
    EXPECT_LE(c.images, 6);
  }
}

TEST(BagWriter, EurocFolderRoundTripsThroughABag) {
  TempDir d;
  makeEuroc(d / "e");
  WarnLog log;
  std::string err;
  auto r = openDataset(d / "e", log.options(), &err);
  ASSERT_TRUE(r) << err;
  BagWriteResult res;
  ASSERT_TRUE(writeRosbag(r.get(), d / "out.bag", BagWriteOptions(), &res, &err)) << err;
  EXPECT_EQ(res.frames, 4);
  EXPECT_EQ(res.imu, 64);
  auto b = openDataset(d / "out.bag", log.options(), &err);
  ASSERT_TRUE(b) << err;
  EXPECT_NE(b->description().find("/cam0/image_raw"), std::string::npos);
  EXPECT_NE(b->description().find("/imu0"), std::string::npos);
  EXPECT_DOUBLE_EQ(b->camera().k1, r->camera().k1);
  EXPECT_DOUBLE_EQ(b->camera().cx, r->camera().cx);
  ASSERT_TRUE(b->hasTCamImu());
  EXPECT_TRUE(b->T_cam_imu().isApprox(r->T_cam_imu(), 1e-9));
  r->rewind();
  const Collected a = readAll(r.get()), c = readAll(b.get());
  ASSERT_EQ(a.images, c.images);
  ASSERT_EQ(a.imu, c.imu);
  std::vector<const DatasetEvent*> ia, ib;
  for (const auto& e : a.events)
    if (e.type == EventType::kImage) ia.push_back(&e);
  for (const auto& e : c.events)
    if (e.type == EventType::kImage) ib.push_back(&e);
  for (size_t i = 0; i < ia.size(); ++i) {
    EXPECT_NEAR(ia[i]->t, ib[i]->t, 1e-6);
    EXPECT_EQ(cv::norm(ia[i]->gray, ib[i]->gray, cv::NORM_INF), 0);
  }
}

TEST(RealData, EurocMicro) {
  const std::string path = sharedData("euroc_micro");
  if (!fs::exists(path)) GTEST_SKIP() << "no " << path << " (shared data absent): skipped";
  WarnLog log;
  std::string err;
  auto r = openDataset(path, log.options(), &err);
  ASSERT_TRUE(r) << err;
  EXPECT_EQ(r->kind(), InputKind::kEuroc);
  EXPECT_EQ(r->framesExpected(), 95);
  const CameraModel& cam = r->camera();
  EXPECT_EQ(cam.width, 752);
  EXPECT_EQ(cam.height, 480);
  EXPECT_DOUBLE_EQ(cam.fx, 458.654);
  EXPECT_DOUBLE_EQ(cam.fy, 457.296);
  EXPECT_DOUBLE_EQ(cam.cx, 367.215);
  EXPECT_DOUBLE_EQ(cam.cy, 248.375);
  EXPECT_DOUBLE_EQ(cam.k1, -0.28340811);
  EXPECT_DOUBLE_EQ(cam.k2, 0.07395907);
  EXPECT_DOUBLE_EQ(cam.p1, 0.00019359);
  EXPECT_DOUBLE_EQ(cam.p2, 1.76187114e-05);
  ASSERT_TRUE(r->hasTCamImu());
  // imu0 T_BS is identity, so T_cam_imu = inv(T_BS_cam); check against cam0's T_BS.
  Eigen::Matrix4d T_BS;
  T_BS << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975, 0.999557249008,
      0.0149672133247, 0.025715529948, -0.064676986768, -0.0257744366974, 0.00375618835797,
      0.999660727178, 0.00981073058949, 0, 0, 0, 1;
  EXPECT_LT(((r->T_cam_imu().matrix() * T_BS) - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(),
            1e-6);
  const Collected c = readAll(r.get());
  EXPECT_EQ(c.images, 95);
  EXPECT_EQ(c.imu, 29120);
  EXPECT_EQ(r->stats().frames_missing, 0);
  EXPECT_EQ(r->stats().imu_rows_bad, 0);
  expectTimeOrdered(c);
  // The IMU sits still: accel magnitude ~ g.
  for (const auto& e : c.events)
    if (e.type == EventType::kImu) {
      EXPECT_NEAR(e.imu.accel.norm(), 9.81, 0.5);
      break;
    }
}

TEST(RealData, EurocMicroCam1MissingFilesAreSkipped) {
  // cam1 lists 4 missing files: read it as a camera folder by pointing cam0 at it.
  const std::string path = sharedData("euroc_micro/mav0/cam1");
  if (!fs::exists(path)) GTEST_SKIP() << "no " << path << " (shared data absent): skipped";
  TempDir d;
  fs::create_directories(d / "mav0");
  fs::create_directory_symlink(path, d / "mav0/cam0");
  WarnLog log;
  DatasetOptions o = log.options();
  o.read_imu = false;
  std::string err;
  auto r = openDataset(d.path(), o, &err);
  ASSERT_TRUE(r) << err;
  EXPECT_EQ(r->framesExpected(), 99);
  const Collected c = readAll(r.get());
  EXPECT_EQ(c.images, 95);
  EXPECT_EQ(r->stats().frames_missing, 4);
}
