// wires.yaml / groundtruth.tum writers and the dedicated readers.
#include "thin_wire_vo/core/synth/ground_truth.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

using namespace twv::synth;

namespace {
std::string tmpPath(const std::string& name) {
  return std::string(TWV_BINARY_DIR) + "/test_synth_" + name;
}
void writeText(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
}
}  // namespace

TEST(SynthGroundTruth, WiresYamlRoundTrip) {
  std::vector<WireGroundTruth> in(2);
  in[0].id = 0;
  in[0].diameter_m = 0.004;
  in[0].hazard = true;
  in[0].level = "head";
  in[0].points = {{1.25, -2.5, 1.8}, {1.3, 0.0, 1.75}, {1.35, 2.5, 1.81}};
  in[0].contact_time_s = 12.4;
  in[1].id = 7;
  in[1].diameter_m = 0.012;
  in[1].level = "overhead";
  in[1].points = {{0, 0, 6}, {10, 0.5, 6.2}};
  const std::string p = tmpPath("wires.yaml");
  ASSERT_TRUE(writeWiresYaml(p, in));
  std::vector<WireGroundTruth> out;
  std::string err;
  ASSERT_TRUE(readWiresYaml(p, &out, &err)) << err;
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].id, 0);
  EXPECT_DOUBLE_EQ(out[0].diameter_m, 0.004);
  EXPECT_TRUE(out[0].hazard);
  EXPECT_EQ(out[0].level, "head");
  ASSERT_EQ(out[0].points.size(), 3u);
  EXPECT_NEAR((out[0].points[1] - in[0].points[1]).norm(), 0, 1e-9);
  ASSERT_TRUE(out[0].contact_time_s.has_value());
  EXPECT_NEAR(*out[0].contact_time_s, 12.4, 1e-9);
  EXPECT_EQ(out[1].id, 7);
  EXPECT_FALSE(out[1].hazard);
  EXPECT_FALSE(out[1].contact_time_s.has_value());

  ASSERT_TRUE(writeWiresYaml(p, {}));
  ASSERT_TRUE(readWiresYaml(p, &out, &err)) << err;
  EXPECT_TRUE(out.empty());
}

TEST(SynthGroundTruth, WiresYamlAcceptsMultiLinePointsAndComments) {
  const std::string p = tmpPath("wires_ml.yaml");
  writeText(p,
            "wires:\n"
            "  - id: 3   # a wire\n"
            "    diameter_m: 0.002\n"
            "    hazard: false\n"
            "    level: side\n"
            "    points: [[0, 0, 1],\n"
            "             [1, 0, 1.1]]\n"
            "    contact_time_s: ~\n");
  std::vector<WireGroundTruth> out;
  std::string err;
  ASSERT_TRUE(readWiresYaml(p, &out, &err)) << err;
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].points.size(), 2u);
  EXPECT_EQ(out[0].level, "side");
}

TEST(SynthGroundTruth, WiresYamlRejectsMalformedFiles) {
  std::vector<WireGroundTruth> out;
  std::string err;
  EXPECT_FALSE(readWiresYaml(tmpPath("does_not_exist.yaml"), &out, &err));
  EXPECT_NE(err.find("cannot open"), std::string::npos);
  const std::string p = tmpPath("wires_bad.yaml");
  writeText(p,
            "wires:\n  - id: 0\n    diameter_m: 0.003\n    level: head\n    points: [[0, 0], [1, "
            "1, 1]]\n");
  EXPECT_FALSE(readWiresYaml(p, &out, &err));
  EXPECT_NE(err.find("points"), std::string::npos);
  writeText(p, "wires:\n  - id: 0\n    level: neck\n    points: [[0, 0, 1], [1, 1, 1]]\n");
  EXPECT_FALSE(readWiresYaml(p, &out, &err));
  writeText(p, "cables:\n  - id: 0\n");
  EXPECT_FALSE(readWiresYaml(p, &out, &err));
  writeText(p, "wires:\n  - id: 0\n    diameter_m: 0.003\n    points: [[0, 0, 1]]\n");
  EXPECT_FALSE(readWiresYaml(p, &out, &err));
}

TEST(SynthGroundTruth, TumRoundTripAndInterpolation) {
  std::vector<TumPose> in(3);
  for (int i = 0; i < 3; ++i) {
    in[i].t = 1.0 + i / 30.0;
    in[i].p = {0.1 * i, -0.2 * i, 1.3};
    in[i].q =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d(0.3, 0.4, 0.5).normalized()));
  }
  const std::string p = tmpPath("gt.tum");
  ASSERT_TRUE(writeTum(p, in));
  std::vector<TumPose> out;
  std::string err;
  ASSERT_TRUE(readTum(p, &out, &err)) << err;
  ASSERT_EQ(out.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(out[i].t, in[i].t, 1e-9);
    EXPECT_NEAR((out[i].p - in[i].p).norm(), 0, 1e-6);
    EXPECT_NEAR(out[i].q.angularDistance(in[i].q), 0, 1e-8);
  }
  TumPose mid;
  ASSERT_TRUE(interpolatePose(out, 0.5 * (in[0].t + in[1].t), &mid));
  EXPECT_NEAR((mid.p - 0.5 * (in[0].p + in[1].p)).norm(), 0, 1e-6);
  EXPECT_NEAR(mid.q.angularDistance(in[0].q), 0.05, 1e-6);
  EXPECT_FALSE(interpolatePose(out, 0.5, &mid));
  writeText(p, "# header\n1.0 0 0 0 0 0 0\n");
  EXPECT_FALSE(readTum(p, &out, &err));
  EXPECT_NE(err.find("malformed"), std::string::npos);
}
