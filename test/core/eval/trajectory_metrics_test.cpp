// Trajectory metrics on constructed cases: identical trajectories, similarity copies,
// timestamp association, RPE and gravity error with known answers.
#include "thin_wire_vo/core/eval/trajectory_metrics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace twv {
namespace eval {
namespace {

// A gently curving walk at 30 Hz with gait bobbing, camera looking along the walk.
Trajectory makeWalk(int frames = 300, double fps = 30.0) {
  Trajectory tr;
  for (int k = 0; k < frames; ++k) {
    const double t = 100.0 + k / fps;
    const double s = t - 100.0;
    StampedPose p;
    p.t = t;
    const double yaw = 0.05 * s;  // rad
    // Arc of radius 24 m at 1.2 m/s, gait bobbing 3 cm at 2 Hz.
    p.p = Eigen::Vector3d(24.0 * std::sin(yaw), 24.0 * (1 - std::cos(yaw)),
                          1.4 + 0.03 * std::sin(2 * M_PI * 2.0 * s));
    // Optical frame: z forward along yaw, x right, y down.
    Eigen::Matrix3d R_world_cam;
    const Eigen::Vector3d fwd(std::cos(yaw), std::sin(yaw), 0),
        left(-std::sin(yaw), std::cos(yaw), 0);
    R_world_cam.col(0) = -left;
    R_world_cam.col(1) = -Eigen::Vector3d::UnitZ();
    R_world_cam.col(2) = fwd;
    p.q = Eigen::Quaterniond(R_world_cam);
    tr.push_back(p);
  }
  return tr;
}

Trajectory transformed(const Trajectory& in, double s, const Eigen::Matrix3d& R,
                       const Eigen::Vector3d& t) {
  Trajectory out = in;
  for (auto& p : out) {
    p.p = s * R * p.p + t;
    p.q = Eigen::Quaterniond(R * p.q.toRotationMatrix());
  }
  return out;
}

TEST(Umeyama, RecoversKnownSimilarity) {
  std::vector<Eigen::Vector3d> src, dst;
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized())).toRotationMatrix();
  const Eigen::Vector3d t(4, -1, 2);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d x(std::sin(i), std::cos(3 * i), 0.1 * i);
    src.push_back(x);
    dst.push_back(2.5 * R * x + t);
  }
  Sim3 a;
  ASSERT_TRUE(umeyamaAlign(src, dst, true, &a));
  EXPECT_NEAR(a.s, 2.5, 1e-9);
  EXPECT_LT((a.R - R).norm(), 1e-9);
  EXPECT_LT((a.t - t).norm(), 1e-9);
  EXPECT_NEAR(a.R.determinant(), 1.0, 1e-12);
  Sim3 rigid;
  ASSERT_TRUE(umeyamaAlign(src, dst, false, &rigid));
  EXPECT_EQ(rigid.s, 1.0);
  EXPECT_LT((rigid.R - R).norm(), 1e-9);  // rotation is independent of scale
}

TEST(Umeyama, RejectsDegenerateInput) {
  Sim3 a;
  EXPECT_FALSE(umeyamaAlign({}, {}, true, &a));
  const std::vector<Eigen::Vector3d> same(5, Eigen::Vector3d(1, 1, 1));
  EXPECT_FALSE(umeyamaAlign(same, same, true, &a));
}

TEST(Umeyama, ReflectionIsNotReturned) {
  // Mirror image: the best proper rotation must be returned, never det = -1.
  std::vector<Eigen::Vector3d> src, dst;
  for (int i = 0; i < 10; ++i) {
    const Eigen::Vector3d x(i % 3, i / 3.0, std::sin(i));
    src.push_back(x);
    dst.push_back(Eigen::Vector3d(-x.x(), x.y(), x.z()));
  }
  Sim3 a;
  ASSERT_TRUE(umeyamaAlign(src, dst, true, &a));
  EXPECT_NEAR(a.R.determinant(), 1.0, 1e-9);
}

TEST(TrajectoryMetrics, IdenticalTrajectoriesGiveZeroErrors) {
  const Trajectory gt = makeWalk();
  const TrajectoryMetrics m = computeTrajectoryMetrics(gt, gt, 0.5 / 30, TrajectoryParams());
  EXPECT_EQ(m.associated, 300);
  ASSERT_TRUE(m.sim3_valid);
  EXPECT_NEAR(m.ate_sim3_rmse_m, 0.0, 1e-9);
  EXPECT_NEAR(m.ate_se3_rmse_m, 0.0, 1e-9);
  EXPECT_NEAR(m.scale_error_percent, 0.0, 1e-7);
  EXPECT_NEAR(m.rpe_trans_percent, 0.0, 1e-7);
  EXPECT_NEAR(m.rpe_rot_deg, 0.0, 1e-5);
  EXPECT_NEAR(m.gravity_error_deg, 0.0, 1e-5);
  EXPECT_EQ(m.rpe_pairs, 300 - 30);
  EXPECT_GT(m.path_length_m, 10.0);
}

TEST(TrajectoryMetrics, SimilarityCopyHasZeroSim3AteAndTheRightScaleError) {
  const Trajectory gt = makeWalk();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  // Estimate = 0.8 x the world: scale error -20 % (estimate too small).
  const Trajectory est = transformed(gt, 0.8, R, Eigen::Vector3d(5, -3, 0.2));
  const TrajectoryMetrics m = computeTrajectoryMetrics(est, gt, 0.5 / 30, TrajectoryParams());
  ASSERT_TRUE(m.sim3_valid);
  EXPECT_NEAR(m.ate_sim3_rmse_m, 0.0, 1e-8);
  EXPECT_NEAR(m.ate_sim3_percent, 0.0, 1e-7);
  EXPECT_NEAR(m.scale_error_percent, -20.0, 1e-7);
  EXPECT_NEAR(m.T_gt_est_sim3.s, 1.25, 1e-9);
  EXPECT_GT(m.ate_se3_rmse_m, 0.1);              // rigid alignment cannot absorb the scale
  EXPECT_NEAR(m.rpe_trans_percent, 20.0, 1e-6);  // relative motions 20 % short
  EXPECT_NEAR(m.rpe_rot_deg, 0.0, 1e-5);
  EXPECT_NEAR(m.gravity_error_deg, 0.0, 1e-5);  // rotation about z keeps the up axis
  // Aligned estimate lies on the GT.
  for (size_t k = 0; k < gt.size(); ++k) EXPECT_LT((m.est_aligned[k] - gt[k].p).norm(), 1e-8);
}

TEST(TrajectoryMetrics, TiltedOdomGivesThatGravityError) {
  const Trajectory gt = makeWalk();
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(5.0 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Trajectory est = transformed(gt, 1.0, R, Eigen::Vector3d::Zero());
  const TrajectoryMetrics m = computeTrajectoryMetrics(est, gt, 0.5 / 30, TrajectoryParams());
  EXPECT_NEAR(m.gravity_error_deg, 5.0, 1e-6);
  EXPECT_NEAR(m.gravity_error_max_deg, 5.0, 1e-6);
  EXPECT_NEAR(m.ate_se3_rmse_m, 0.0, 1e-8);  // a rigid rotation: SE3 alignment absorbs it
}

TEST(TrajectoryMetrics, RpeMeasuresAConstantYawDrift) {
  const Trajectory gt = makeWalk();
  Trajectory est = gt;
  // Heading error growing by 2 deg/s, applied about the camera's own y (vertical) axis.
  for (auto& p : est)
    p.q = p.q * Eigen::Quaterniond(
                    Eigen::AngleAxisd(2.0 * M_PI / 180 * (p.t - 100.0), Eigen::Vector3d::UnitY()));
  const TrajectoryMetrics m = computeTrajectoryMetrics(est, gt, 0.5 / 30, TrajectoryParams());
  EXPECT_NEAR(m.rpe_rot_deg, 2.0, 1e-3);
  // Positions are untouched, but the motion seen from the (wrongly turned) first camera is
  // rotated by the heading error th_i about cam y: |t_err| = 2 sin(th_i / 2) |t_gt without y|.
  double err = 0, len = 0;
  for (size_t i = 0; i + 30 < gt.size(); ++i) {
    const Eigen::Vector3d t_gt = gt[i].q.conjugate() * (gt[i + 30].p - gt[i].p);
    const double th = 2.0 * M_PI / 180 * (gt[i].t - 100.0);
    err += 2 * std::sin(th / 2) * Eigen::Vector2d(t_gt.x(), t_gt.z()).norm();
    len += t_gt.norm();
  }
  EXPECT_NEAR(m.rpe_trans_percent, 100.0 * err / len, 1e-6);
  EXPECT_GT(m.rpe_trans_percent, 5.0);
}

// The metric scale in use while walking: 1.5x during the first 5 s of walking (before the
// IMU scale converges), then 1.1x. The walking scale error sees only the settled 10 %; the
// whole-trajectory Sim(3) scale mixes both.
TEST(TrajectoryMetrics, WalkingScaleErrorSkipsTheFirstSecondsOfWalking) {
  const Trajectory gt = makeWalk(600);
  Trajectory est = gt;
  for (size_t k = 1; k < gt.size(); ++k) {
    const double s = gt[k].t < gt.front().t + 5.0 ? 1.5 : 1.1;
    est[k].p = est[k - 1].p + s * (gt[k].p - gt[k - 1].p);
  }
  const TrajectoryMetrics m = computeTrajectoryMetrics(est, gt, 0.5 / 30, TrajectoryParams());
  EXPECT_NEAR(m.scale_error_walking_percent, 10.0, 1e-6);
  EXPECT_GT(m.scale_walking_windows, 300);
  EXPECT_GT(m.scale_error_percent, 15.0);
  // A still camera never walks: no value.
  Trajectory still = makeWalk(60);
  for (auto& p : still) p.p = Eigen::Vector3d(1, 2, 1.4);
  EXPECT_TRUE(std::isnan(computeTrajectoryMetrics(still, still, 0.5 / 30, TrajectoryParams())
                             .scale_error_walking_percent));
}

TEST(TrajectoryMetrics, StillCameraHasNoSim3Scale) {
  Trajectory gt = makeWalk(60);
  for (auto& p : gt) p.p = Eigen::Vector3d(1, 2, 1.4) + 1e-4 * Eigen::Vector3d(std::sin(p.t), 0, 0);
  Trajectory est = gt;
  for (auto& p : est) p.p += Eigen::Vector3d(0.01, 0, 0);
  const TrajectoryMetrics m = computeTrajectoryMetrics(est, gt, 0.5 / 30, TrajectoryParams());
  EXPECT_FALSE(m.sim3_valid);
  EXPECT_TRUE(std::isnan(m.ate_sim3_rmse_m));
  EXPECT_TRUE(std::isnan(m.scale_error_percent));
  EXPECT_TRUE(std::isnan(m.rpe_trans_percent));  // no motion: no percentage
  EXPECT_NEAR(m.ate_se3_rmse_m, 0.0, 1e-6);
}

TEST(Association, WithinHalfAFrameOnly) {
  Trajectory gt, est;
  for (int k = 0; k < 10; ++k) {
    StampedPose p;
    p.t = k * 0.1;
    gt.push_back(p);
  }
  // 0.02 in; 0.331 out (0.031 > 0.03); 0.49 and 0.5 both claim GT 0.5 (the later, closer
  // one must win); 0.871 in; 1.5 past the end.
  for (double t : {0.02, 0.331, 0.49, 0.5, 0.871, 1.5}) {
    StampedPose p;
    p.t = t;
    est.push_back(p);
  }
  const auto pairs = associateByTime(est, gt, 0.03);
  ASSERT_EQ(pairs.size(), 3u);
  EXPECT_EQ(pairs[0].est, 0);
  EXPECT_EQ(pairs[0].gt, 0);
  EXPECT_EQ(pairs[1].est, 3);
  EXPECT_EQ(pairs[1].gt, 5);
  EXPECT_EQ(pairs[2].est, 4);
  EXPECT_EQ(pairs[2].gt, 9);
}

TEST(Interpolator, LinearPositionAndClampedEnds) {
  const Trajectory gt = makeWalk(10);
  const TrajectoryInterpolator it(gt);
  StampedPose p;
  ASSERT_TRUE(it.pose(0.5 * (gt[3].t + gt[4].t), &p));
  EXPECT_LT((p.p - 0.5 * (gt[3].p + gt[4].p)).norm(), 1e-12);
  EXPECT_FALSE(it.pose(gt.back().t + 1.0, &p));
  ASSERT_TRUE(it.pose(gt.back().t + 0.01, &p));
  EXPECT_LT((p.p - gt.back().p).norm(), 1e-12);
}

TEST(PathLength, SumsSegmentsInsideTheWindow) {
  Trajectory tr;
  for (int k = 0; k < 5; ++k) {
    StampedPose p;
    p.t = k;
    p.p = Eigen::Vector3d(k * k, 0, 0);
    tr.push_back(p);
  }
  EXPECT_DOUBLE_EQ(pathLength(tr, 0, 4), 16.0);
  EXPECT_DOUBLE_EQ(pathLength(tr, 1, 3), 8.0);
  EXPECT_DOUBLE_EQ(medianPeriod(stampsOf(tr)), 1.0);
}

}  // namespace
}  // namespace eval
}  // namespace twv
