// Pipeline with the IMU on rendered images: gravity-aligned odom and the gyro rotation prior
// from a simulated IMU that follows the rendered motion exactly, and the IMU's bad inputs
// (none at all, gaps, NaN/Inf, duplicates, out of order, clock offset, saturation) never
// blocking or breaking the per-frame output.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "render_scene.h"
#include "thin_wire_vo/core/common/lie.h"
#include "thin_wire_vo/core/pipeline/pipeline.h"

namespace twv {
namespace {

constexpr double kFrameDt = 1.0 / 30.0;  // s
constexpr double kImuDt = 1.0 / 200.0;   // s
constexpr double kStill = 1.0;           // s standing before walking
// World = first camera frame (y down): gravity points along +y.
const Eigen::Vector3d kGravityWorld(0.0, 9.80665, 0.0);

// Walk time: still, then a smooth 1 s ramp up to the walking speed of test::walkPose.
double walkTime(double t) {
  if (t < kStill) return 0.0;
  if (t < kStill + 1.0) return 0.5 * (t - kStill) * (t - kStill);
  return t - kStill - 0.5;
}
Eigen::Isometry3d pose(double t) { return test::walkPose(walkTime(t)); }

// Ideal IMU in the camera frame at t: body rate and specific force (central differences).
ImuSample idealImu(double t) {
  const double h = 1e-3;
  const Eigen::Isometry3d T0 = pose(t - h), T1 = pose(t), T2 = pose(t + h);
  ImuSample s;
  s.t = t;
  s.gyro = logSO3(T0.linear().transpose() * T2.linear()) / (2 * h);
  const Eigen::Vector3d a_world =
      (T2.translation() - 2 * T1.translation() + T0.translation()) / (h * h);
  s.accel = T1.linear().transpose() * (a_world - kGravityWorld);
  return s;
}

// Angle (deg) between the estimated and the true "up" seen from the camera.
double gravityErrorDeg(const FrameResult& r, const Eigen::Isometry3d& T_world_cam) {
  const Eigen::Vector3d up_est = r.T_odom_cam.linear().transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_true = T_world_cam.linear().transpose() * Eigen::Vector3d(0, -1, 0);
  return std::acos(std::max(-1.0, std::min(1.0, up_est.dot(up_true)))) * 180.0 / M_PI;
}

struct ImuRun {
  std::vector<FrameResult> results;
  std::vector<Eigen::Isometry3d> truth;
  int processed = 0;
};

// Renders `seconds` of the walk; before each frame, `feed` is given the IMU samples of the
// interval since the previous frame and decides what the pipeline receives.
template <class Feed>
ImuRun run(const PipelineParams& params, double seconds, Feed feed) {
  test::Corridor scene;
  const CameraModel cam = test::smallCamera();
  Pipeline pipe(params);
  std::string err;
  EXPECT_TRUE(pipe.setCamera(cam, &err)) << err;
  ImuRun out;
  double t_imu = 0.0;
  const int frames = static_cast<int>(seconds / kFrameDt);
  for (int k = 0; k < frames; ++k) {
    const double t = k * kFrameDt;
    std::vector<ImuSample> batch;
    for (; t_imu <= t + 1e-9; t_imu += kImuDt) batch.push_back(idealImu(t_imu));
    feed(t, &batch);
    for (const ImuSample& s : batch) pipe.addImu(s);
    const Eigen::Isometry3d T = pose(t);
    FrameResult r;
    if (pipe.processFrame(t, test::render(scene, cam, T, 300 + k), &r) == FrameStatus::kProcessed) {
      ++out.processed;
      out.results.push_back(r);
      out.truth.push_back(T);
    }
  }
  return out;
}

struct Figures {
  int tracked = 0, with_prior = 0, gravity_frames = 0;
  double max_gravity_err_deg = 0.0, first_gravity_s = -1.0;
};
Figures figures(const ImuRun& r) {
  Figures f;
  for (size_t i = 0; i < r.results.size(); ++i) {
    const FrameResult& x = r.results[i];
    f.tracked += x.state == TrackState::kTracking;
    f.with_prior += x.rotation_prior;
    if (x.gravity_known) {
      if (f.first_gravity_s < 0) f.first_gravity_s = x.stamp;
      ++f.gravity_frames;
      f.max_gravity_err_deg = std::max(f.max_gravity_err_deg, gravityErrorDeg(x, r.truth[i]));
    }
  }
  return f;
}

TEST(PipelineImu, GravityAlignedOdomAndGyroPrior) {
  const ImuRun r = run(PipelineParams(), 4.0, [](double, std::vector<ImuSample>*) {});
  const Figures f = figures(r);
  std::printf(
      "frames %zu tracked %d with prior %d, gravity from %.2f s, max gravity error %.3f deg\n",
      r.results.size(), f.tracked, f.with_prior, f.first_gravity_s, f.max_gravity_err_deg);
  ASSERT_EQ(r.processed, static_cast<int>(4.0 / kFrameDt));
  EXPECT_GE(f.tracked, r.processed - 3);
  EXPECT_GE(f.with_prior, r.processed - 3);  // every tracked frame had the gyro prior
  ASSERT_GT(f.first_gravity_s, 0.0);
  EXPECT_LT(f.first_gravity_s, 1.5);  // still at the start: gravity from the first second
  EXPECT_LT(f.max_gravity_err_deg, 1.0);
  EXPECT_TRUE(r.results.back().imu_active);
  EXPECT_TRUE(r.results.back().imu_warning.empty()) << r.results.back().imu_warning;
}

// imu/velocity_prior: once gravity and the metric scale are known, frames are tracked with
// the velocity filter's translation prior; an IMU gap switches it off (the constant-velocity
// guess takes over) without losing tracking, and it comes back after the gap.
TEST(PipelineImu, VelocityPriorIsUsedAndSurvivesAnImuGap) {
  PipelineParams p;
  p.imu.velocity_prior = true;
  const double gap0 = 5.0, gap1 = 5.4;
  const ImuRun r = run(p, 7.0, [&](double, std::vector<ImuSample>* b) {
    b->erase(std::remove_if(b->begin(), b->end(),
                            [&](const ImuSample& s) { return s.t > gap0 && s.t < gap1; }),
             b->end());
  });
  int tracked = 0, before = 0, frames_before = 0, in_gap = 0, after = 0;
  double first_prior = -1.0;
  for (const FrameResult& x : r.results) {
    tracked += x.state == TrackState::kTracking;
    if (x.motion_prior && first_prior < 0) first_prior = x.stamp;
    if (x.stamp > 4.0 && x.stamp < gap0) {
      ++frames_before;
      before += x.motion_prior;
    }
    if (x.stamp > gap0 + 0.05 && x.stamp < gap1) in_gap += x.motion_prior;
    if (x.stamp > gap1 + 0.5) after += x.motion_prior;
  }
  std::printf(
      "tracked %d/%d, velocity prior from %.2f s, %d/%d frames in 4-5 s, %d in the gap, "
      "%d after\n",
      tracked, r.processed, first_prior, before, frames_before, in_gap, after);
  ASSERT_EQ(r.processed, static_cast<int>(7.0 / kFrameDt));
  EXPECT_GE(tracked, r.processed - 3);
  ASSERT_GT(first_prior, 0.0);
  EXPECT_GE(before, frames_before - 3);
  EXPECT_EQ(in_gap, 0);
  EXPECT_GT(after, 10);
}

TEST(PipelineImu, NoImuAlthoughUseImuRunsVisualOnlyWithWarning) {
  PipelineParams p;
  p.general.use_imu = true;
  const ImuRun r = run(p, 2.5, [](double, std::vector<ImuSample>* b) { b->clear(); });
  const Figures f = figures(r);
  ASSERT_EQ(r.processed, static_cast<int>(2.5 / kFrameDt));
  EXPECT_GE(f.tracked, r.processed - 3);
  EXPECT_EQ(f.with_prior, 0);
  EXPECT_EQ(f.gravity_frames, 0);
  EXPECT_FALSE(r.results.back().imu_active);
  EXPECT_FALSE(r.results.back().imu_warning.empty());
  std::printf("warning: %s\n", r.results.back().imu_warning.c_str());
}

TEST(PipelineImu, BadSamplesAreDroppedAndNeverBlock) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  int fed_bad = 0;
  const ImuRun r = run(PipelineParams(), 4.0, [&](double t, std::vector<ImuSample>* b) {
    std::vector<ImuSample>& v = *b;
    if (v.empty()) return;
    // A 0.5 s gap while walking.
    if (t > 2.4 && t < 2.9) {
      v.clear();
      return;
    }
    // NaN / Inf samples, a duplicated stamp, and the batch delivered out of order.
    ImuSample bad = v.front();
    bad.gyro.x() = nan;
    v.push_back(bad);
    bad = v.back();
    bad.accel.z() = inf;
    bad.gyro.x() = 0.0;
    v.push_back(bad);
    v.push_back(v.front());
    fed_bad += 3;
    std::reverse(v.begin(), v.end());
    // Saturated accelerometer for a few samples once.
    if (t > 3.2 && t < 3.25)
      for (ImuSample& s : v) s.accel = Eigen::Vector3d(160.0, 160.0, 160.0);
  });
  const Figures f = figures(r);
  std::printf(
      "frames %zu tracked %d with prior %d, dropped %d of %d bad, max gravity error %.3f deg\n",
      r.results.size(), f.tracked, f.with_prior, r.results.back().imu_samples_dropped, fed_bad,
      f.max_gravity_err_deg);
  ASSERT_EQ(r.processed, static_cast<int>(4.0 / kFrameDt));  // every frame processed
  EXPECT_GE(f.tracked, r.processed - 5);
  EXPECT_GE(r.results.back().imu_samples_dropped, fed_bad * 2 / 3);  // NaN/Inf (+duplicates)
  // No gyro prior across the gap; back afterwards.
  int prior_in_gap = 0, prior_after = 0;
  for (const FrameResult& x : r.results) {
    if (x.stamp > 2.5 && x.stamp < 2.85) prior_in_gap += x.rotation_prior;
    if (x.stamp > 3.4) prior_after += x.rotation_prior;
  }
  EXPECT_EQ(prior_in_gap, 0);
  EXPECT_GT(prior_after, 10);
  EXPECT_TRUE(r.results.back().gravity_known);
  EXPECT_LT(f.max_gravity_err_deg, 2.0);
}

TEST(PipelineImu, ConstantClockOffsetIsCompensated) {
  // The IMU clock runs 0.35 s ahead of the camera's; imu/time_offset_s says so.
  PipelineParams p;
  p.imu.time_offset_s = 0.35;
  const ImuRun r = run(p, 3.5, [](double, std::vector<ImuSample>* b) {
    for (ImuSample& s : *b) s.t += 0.35;
  });
  const Figures f = figures(r);
  std::printf("offset: tracked %d with prior %d, max gravity error %.3f deg\n", f.tracked,
              f.with_prior, f.max_gravity_err_deg);
  // The newest samples arrive 0.35 s "late" on the camera clock: the prior needs them to
  // cover the frame interval, so it is used on most frames, never with shifted motion.
  EXPECT_GE(f.tracked, r.processed - 3);
  EXPECT_GE(f.with_prior, r.processed - 3);
  EXPECT_LT(f.max_gravity_err_deg, 1.0);
}

}  // namespace
}  // namespace twv
