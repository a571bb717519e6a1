// Wire-alert metrics on constructed walks: a known missed wire, known false alerts and the
// merge gap, lead time and the 2 s recall boundary, the association gate, the track vote,
// distance/level accuracy, and the corridor-crossing geometry.
#include "thin_wire_vo/core/eval/wire_metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "thin_wire_vo/core/eval/evaluation.h"

namespace twv {
namespace eval {
namespace {

constexpr double kFps = 30.0;

Eigen::Quaterniond lookingAlong(double yaw) {
  Eigen::Matrix3d R;
  const Eigen::Vector3d fwd(std::cos(yaw), std::sin(yaw), 0),
      left(-std::sin(yaw), std::cos(yaw), 0);
  R.col(0) = -left;
  R.col(1) = -Eigen::Vector3d::UnitZ();
  R.col(2) = fwd;
  return Eigen::Quaterniond(R);
}

// Straight walk along +x from x = 0 at `speed` m/s, t = t0 + k / 30.
Trajectory straightWalk(double duration_s, double speed = 1.0, double t0 = 0.0) {
  Trajectory tr;
  const int n = static_cast<int>(std::lround(duration_s * kFps)) + 1;
  for (int k = 0; k < n; ++k) {
    StampedPose p;
    p.t = t0 + k / kFps;
    p.p = Eigen::Vector3d(speed * k / kFps, 0, 1.4);
    p.q = lookingAlong(0);
    tr.push_back(p);
  }
  return tr;
}

// A wire across the walk (along y) at x, height z.
GtWire crossWire(int id, double x, double z, WireLevel level, bool hazard, double contact_t) {
  GtWire w;
  w.id = id;
  w.diameter_m = 0.004;
  w.hazard = hazard;
  w.level = level;
  for (int i = -6; i <= 6; ++i) w.points_world.emplace_back(x, 0.5 * i, z);
  w.contact_time_s = contact_t;
  return w;
}

// Alert rows every frame in [ta, tb] for a wire crossing at x_wire on the 1 m/s walk,
// reported distance = factor * truth + offset.
void addAlerts(std::vector<AlertRow>* rows, uint32_t id, int level, double ta, double tb,
               double x_wire, double factor = 1.0, double offset = 0.0) {
  for (int k = static_cast<int>(std::ceil(ta * kFps - 1e-9)); k <= std::floor(tb * kFps + 1e-9);
       ++k) {
    AlertRow a;
    a.t = k / kFps;
    a.id = id;
    a.level = level;
    a.distance_m = factor * (x_wire - a.t) + offset;
    rows->push_back(a);
  }
}

WireMetrics score(const std::vector<GtWire>& wires, const std::vector<AlertRow>& alerts,
                  const Trajectory& gt, const WireEvalParams& p = WireEvalParams()) {
  return computeWireMetrics(wires, alerts, gt, gt.front().t, gt.back().t,
                            gt.back().t - gt.front().t, p);
}

TEST(WireMetrics, KnownMissedWire) {
  const Trajectory gt = straightWalk(12.0);
  const std::vector<GtWire> wires = {crossWire(0, 6.0, 1.8, WireLevel::kHead, true, 6.0),
                                     crossWire(1, 10.0, 1.2, WireLevel::kTorso, true, 10.0)};
  std::vector<AlertRow> alerts;
  addAlerts(&alerts, 3, 2, 2.0, 5.9, 6.0);  // only the head wire is alerted
  const WireMetrics m = score(wires, alerts, gt);
  EXPECT_EQ(m.hazard_wires, 2);
  EXPECT_EQ(m.detected, 1);
  EXPECT_DOUBLE_EQ(m.wire_recall, 0.5);
  EXPECT_DOUBLE_EQ(m.wire_recall_2s, 0.5);
  EXPECT_NEAR(m.mean_lead_time_s, 4.0, 1e-9);
  EXPECT_TRUE(m.wires[0].detected);
  EXPECT_FALSE(m.wires[1].detected);
  EXPECT_TRUE(std::isnan(m.wires[1].lead_time_s));
  EXPECT_EQ(m.false_alert_events, 0);
  EXPECT_EQ(m.associated_rows, m.alert_rows);
  EXPECT_DOUBLE_EQ(m.level_accuracy, 1.0);
  EXPECT_NEAR(m.distance_error_median_percent, 0.0, 1e-6);
  EXPECT_NEAR(m.wires[0].gt_crossing_time_s, 6.0, 1e-9);  // contact time checked from GT
}

TEST(WireMetrics, LeadTimeAndTheTwoSecondBoundary) {
  const Trajectory gt = straightWalk(12.0);
  const std::vector<GtWire> wires = {crossWire(0, 6.0, 1.8, WireLevel::kHead, true, 6.0),
                                     crossWire(1, 10.0, 1.7, WireLevel::kHead, true, 10.0)};
  std::vector<AlertRow> alerts;
  addAlerts(&alerts, 1, 2, 4.1, 5.9, 6.0);   // lead 1.9 s: detected, too late for recall_2s
  addAlerts(&alerts, 2, 2, 7.9, 9.9, 10.0);  // lead 2.1 s
  const WireMetrics m = score(wires, alerts, gt);
  EXPECT_EQ(m.detected, 2);
  EXPECT_EQ(m.detected_2s, 1);
  EXPECT_DOUBLE_EQ(m.wire_recall, 1.0);
  EXPECT_DOUBLE_EQ(m.wire_recall_2s, 0.5);
  EXPECT_NEAR(m.wires[0].lead_time_s, 1.9, 1e-9);
  EXPECT_NEAR(m.wires[1].lead_time_s, 2.1, 1e-9);
  EXPECT_NEAR(m.mean_lead_time_s, 2.0, 1e-9);
}

TEST(WireMetrics, KnownFalseAlertAndMergeGap) {
  const Trajectory gt = straightWalk(12.0);
  const std::vector<GtWire> wires = {crossWire(0, 6.0, 1.8, WireLevel::kHead, true, 6.0)};
  for (double gap : {0.4, 0.6}) {
    std::vector<AlertRow> alerts;
    // Says 1 m while the wire is 5 m ahead: outside the gate max(1 m, 30 %) -> false.
    for (double t : {1.0, 1.0 + 1 / kFps, 1.0 + 2 / kFps, 1.0 + 2 / kFps + gap}) {
      AlertRow a;
      a.t = t;
      a.id = 9;
      a.level = 2;
      a.distance_m = 1.0;
      alerts.push_back(a);
    }
    const WireMetrics m = score(wires, alerts, gt);
    EXPECT_EQ(m.associated_rows, 0);
    EXPECT_EQ(m.false_alert_frames, 4);
    EXPECT_EQ(m.false_alert_events, gap < 0.5 ? 1 : 2) << "gap " << gap;
    EXPECT_NEAR(m.false_alerts_per_10min, m.false_alert_events / 12.0 * 600.0, 1e-9);
    ASSERT_FALSE(m.false_events.empty());
    EXPECT_EQ(m.false_events[0].ids, std::vector<uint32_t>{9});
    EXPECT_DOUBLE_EQ(m.wire_recall, 0.0);
  }
}

TEST(WireMetrics, AlertsOnANonHazardWireAreFalse) {
  const Trajectory gt = straightWalk(12.0);
  const std::vector<GtWire> wires = {crossWire(0, 6.0, 2.8, WireLevel::kOverhead, false, 6.0)};
  std::vector<AlertRow> alerts;
  addAlerts(&alerts, 4, 2, 2.0, 3.0, 6.0);  // exact distance, but the wire is overhead
  const WireMetrics m = score(wires, alerts, gt);
  EXPECT_EQ(m.hazard_wires, 0);
  EXPECT_TRUE(std::isnan(m.wire_recall));
  EXPECT_EQ(m.associated_rows, 0);
  EXPECT_EQ(m.false_alert_events, 1);
}

TEST(WireMetrics, GateAndPostContactGrace) {
  const Trajectory gt = straightWalk(12.0);
  const std::vector<GtWire> wires = {crossWire(0, 6.0, 1.8, WireLevel::kHead, true, 6.0)};
  std::vector<AlertRow> alerts;
  auto add = [&](double t, double d) {
    AlertRow a;
    a.t = t;
    a.id = 1;
    a.level = 2;
    a.distance_m = d;
    alerts.push_back(a);
  };
  add(1.0, 5.0 * 1.29);                                // 29 % long at 5 m: inside max(1 m, 30 %)
  add(1.0 + 1 / kFps, (6.0 - 1.0 - 1 / kFps) * 1.31);  // 31 % long: outside
  add(5.5, 0.5 + 0.99);  // 0.99 m off at 0.5 m: inside the 1 m absolute gate
  add(6.3, 0.0);         // just after contact, within the 0.5 s grace: associated
  add(6.7, 0.0);         // past the grace: false
  const WireMetrics m = score(wires, alerts, gt);
  EXPECT_EQ(m.rows[0].wire, 0);
  EXPECT_EQ(m.rows[1].wire, -1);
  EXPECT_EQ(m.rows[2].wire, 0);
  EXPECT_EQ(m.rows[3].wire, 0);
  EXPECT_NEAR(m.rows[3].gt_distance_m, -0.3, 1e-9);
  EXPECT_EQ(m.rows[4].wire, -1);
  EXPECT_NEAR(m.wires[0].lead_time_s, 5.0, 1e-9);  // first associated row before contact
  EXPECT_EQ(m.false_alert_events, 2);
}

TEST(WireMetrics, TrackVoteResolvesTwoWiresInGate) {
  const Trajectory gt = straightWalk(12.0);
  const std::vector<GtWire> wires = {crossWire(0, 6.0, 1.8, WireLevel::kHead, true, 6.0),
                                     crossWire(1, 6.8, 1.2, WireLevel::kTorso, true, 6.8)};
  std::vector<AlertRow> alerts;
  addAlerts(&alerts, 5, 1, 3.0, 3.3, 6.8);              // exactly wire 1
  addAlerts(&alerts, 5, 1, 3.4, 3.55, 6.8, 1.0, -0.5);  // nearer wire 0 row by row
  const WireMetrics m = score(wires, alerts, gt);
  EXPECT_EQ(m.wires[0].associated_rows, 0);
  EXPECT_EQ(m.wires[1].associated_rows, m.alert_rows);
  EXPECT_DOUBLE_EQ(m.level_accuracy, 1.0);
  // A different track with the same offset rows, alone, goes to the nearer wire 0.
  std::vector<AlertRow> other;
  addAlerts(&other, 6, 2, 3.4, 3.55, 6.8, 1.0, -0.5);
  const WireMetrics m2 = score(wires, other, gt);
  EXPECT_EQ(m2.wires[0].associated_rows, m2.alert_rows);
}

TEST(WireMetrics, DistanceErrorBandAndLevelAccuracy) {
  const Trajectory gt = straightWalk(12.0);
  const std::vector<GtWire> wires = {crossWire(0, 9.0, 1.8, WireLevel::kHead, true, 9.0)};
  std::vector<AlertRow> alerts;
  addAlerts(&alerts, 1, 1, 1.0, 2.0, 9.0,
            1.2);  // GT 7-8 m: 20 % long, outside the band; torso (wrong)
  addAlerts(&alerts, 1, 2, 3.0, 7.0, 9.0, 0.9);  // GT 2-6 m: 10 % short, head (right)
  const WireMetrics m = score(wires, alerts, gt);
  EXPECT_EQ(m.associated_rows, m.alert_rows);
  EXPECT_NEAR(m.distance_error_median_percent, 10.0, 1e-6);
  EXPECT_NEAR(m.distance_bias_median_percent, -10.0, 1e-6);
  EXPECT_EQ(m.distance_error_rows, 121);
  EXPECT_NEAR(m.level_accuracy, 121.0 / (121 + 31), 1e-12);
  EXPECT_NEAR(m.wires[0].lead_time_s, 8.0, 1e-9);
}

TEST(WireMetrics, NoAlertsNoWires) {
  const Trajectory gt = straightWalk(5.0);
  const WireMetrics m = score({}, {}, gt);
  EXPECT_EQ(m.hazard_wires, 0);
  EXPECT_TRUE(std::isnan(m.wire_recall));
  EXPECT_EQ(m.false_alert_events, 0);
  EXPECT_DOUBLE_EQ(m.false_alerts_per_10min, 0.0);
  EXPECT_TRUE(std::isnan(m.level_accuracy));
}

TEST(WalkGeometry, ObliqueWireCurvedPathAndStandingFallback) {
  const WireEvalParams p;
  const Trajectory gt = straightWalk(4.0);
  const WalkGeometry geo(gt, p);
  GtWire w;
  w.points_world = {{5, -2, 1.8}, {7, 2, 1.8}};  // crosses y = 0 at x = 6
  EXPECT_NEAR(geo.crossingDistanceAt(w, 1.0), 5.0, 1e-9);
  EXPECT_NEAR(geo.crossingDistanceAt(w, 0.0), 6.0, 1e-9);    // one-sided window at the start
  EXPECT_TRUE(std::isnan(geo.crossingDistanceAt(w, 10.0)));  // outside the GT

  // Wire ending inside the corridor (0.3 m left of the line): nearest vertex; 1.0 m: none.
  GtWire end_in, end_out;
  end_in.points_world = {{4, 0.3, 1.8}, {4, 5, 1.8}};
  end_out.points_world = {{4, 1.0, 1.8}, {4, 5, 1.8}};
  EXPECT_NEAR(geo.crossingDistanceAt(end_in, 0.0), 4.0, 1e-9);
  EXPECT_TRUE(std::isnan(geo.crossingDistanceAt(end_out, 0.0)));

  // Walking at 45 deg: distance measured along that direction.
  Trajectory diag = gt;
  for (auto& q : diag) q.p = Eigen::Vector3d(q.p.x(), q.p.x(), 1.4) / std::sqrt(2.0);
  const WalkGeometry g2(diag, p);
  GtWire across;  // line x + y = 4 (perpendicular to the walk), 4 / sqrt(2) from the origin
  across.points_world = {{4, 0, 1.8}, {0, 4, 1.8}};
  EXPECT_NEAR(g2.crossingDistanceAt(across, 0.0), 4.0 / std::sqrt(2.0), 1e-9);

  // Standing still, camera turned to +y: the optical axis gives the direction.
  Trajectory still = gt;
  for (auto& q : still) {
    q.p = Eigen::Vector3d(0, 0, 1.4);
    q.q = lookingAlong(M_PI / 2);
  }
  const WalkGeometry g3(still, p);
  GtWire ahead_y;
  ahead_y.points_world = {{-2, 3, 1.8}, {2, 3, 1.8}};
  EXPECT_NEAR(g3.crossingDistanceAt(ahead_y, 1.0), 3.0, 1e-9);
}

TEST(FalseAlertEvents, GroupingRule) {
  const auto ev = groupFalseAlertFrames({1.0, 1.1, 1.59, 2.05, 3.0, 10.0}, 0.5);
  ASSERT_EQ(ev.size(), 3u);
  EXPECT_DOUBLE_EQ(ev[0].t_start, 1.0);
  EXPECT_DOUBLE_EQ(ev[0].t_end, 2.05);
  EXPECT_EQ(ev[0].frames, 4);
  EXPECT_EQ(ev[1].frames, 1);
  EXPECT_TRUE(groupFalseAlertFrames({}, 0.5).empty());
}

TEST(EvaluateRun, RunSpanTrackedFractionAndRelativeContactTimes) {
  EvalInput in;
  in.gt = straightWalk(12.0, 1.0, 1.7e9);  // absolute stamps
  for (const auto& p : in.gt) in.gt_frame_stamps.push_back(p.t);
  in.have_wires = true;
  in.wires = {crossWire(0, 6.0, 1.8, WireLevel::kHead, true, 6.0)};         // relative to the start
  for (size_t k = 0; k < in.gt.size(); k += 2) in.est.push_back(in.gt[k]);  // every other frame
  in.have_alerts = true;
  addAlerts(&in.alerts, 1, 2, 2.0, 5.0, 6.0);
  for (auto& a : in.alerts) a.t += 1.7e9;
  const EvalReport r = evaluateRun(in, EvalParams());
  EXPECT_EQ(r.frames, 361);
  EXPECT_NEAR(r.duration_s, 12.0, 1e-5);
  EXPECT_NEAR(r.tracked_fraction, 181.0 / 361.0, 1e-12);
  EXPECT_DOUBLE_EQ(r.wires.wire_recall, 1.0);
  EXPECT_NEAR(r.wires.mean_lead_time_s, 4.0, 1e-5);
  EXPECT_NEAR(r.traj.ate_sim3_rmse_m, 0.0, 1e-9);
  ASSERT_FALSE(r.notes.empty());
  EXPECT_NE(r.notes[0].find("relative"), std::string::npos);

  in.frames_total = 400;
  in.frames_tracked = 300;
  in.have_timing = true;
  in.timing.columns = {"stamp", "total_ms"};
  for (int k = 0; k < 100; ++k) in.timing.rows.push_back({in.gt[k].t, k < 50 ? 10.0 : 30.0});
  const EvalReport r2 = evaluateRun(in, EvalParams());
  EXPECT_DOUBLE_EQ(r2.tracked_fraction, 0.75);  // summary.json wins
  EXPECT_NEAR(r2.duration_s, 99 / kFps, 1e-5);  // span from timing.csv stamps
  EXPECT_EQ(r2.frames, 100);
  EXPECT_DOUBLE_EQ(r2.fps_median, 1000.0 / 20.0);  // median of 10 and 30 ms
  EXPECT_EQ(r2.wires.hazard_wires, 0);             // contact at 6 s is after the 3.3 s run
  const std::string json = reportToJson(r2);
  EXPECT_NE(json.find("\"wire_recall\": null"), std::string::npos);
  EXPECT_NE(json.find("\"fps_median\": 50"), std::string::npos);
}

}  // namespace
}  // namespace eval
}  // namespace twv

namespace twv {
namespace eval {
namespace {

TEST(EvaluateRun, GravityErrorOnlyWhereTheRunKnowsGravity) {
  EvalInput in;
  in.gt = straightWalk(4.0);
  in.est = in.gt;
  // First half: odom = first camera frame (not gravity aligned, 90 deg off); then aligned.
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()));
  const size_t half = in.est.size() / 2;
  for (size_t k = 0; k < half; ++k) in.est[k].q = tilt * in.est[k].q;
  const EvalReport all = evaluateRun(in, EvalParams());
  EXPECT_NEAR(all.traj.gravity_error_deg, 90.0 * half / in.est.size(), 1e-6);

  in.have_timing = true;
  in.timing.columns = {"stamp", "total_ms", "gravity_known"};
  for (size_t k = 0; k < in.est.size(); ++k)
    in.timing.rows.push_back({in.est[k].t, 10.0, k < half ? 0.0 : 1.0});
  const EvalReport masked = evaluateRun(in, EvalParams());
  EXPECT_NEAR(masked.traj.gravity_error_deg, 0.0, 1e-6);
  EXPECT_EQ(masked.traj.gravity_pairs, static_cast<int>(in.est.size() - half));
  ASSERT_EQ(masked.timing_median_ms.size(), 1u);  // gravity_known is not a time
  EXPECT_EQ(masked.timing_median_ms[0].first, "total_ms");

  for (auto& row : in.timing.rows) row[2] = 0.0;
  const EvalReport never = evaluateRun(in, EvalParams());
  EXPECT_TRUE(std::isnan(never.traj.gravity_error_deg));
}

TEST(EvaluateRun, CameraHeightAgainstGroundTruthZAndMetricAte) {
  EvalInput in;
  in.gt = straightWalk(4.0);  // camera 1.4 m above the ground (z = 0)
  in.est = in.gt;
  for (auto& p : in.est) p.p.x() *= 0.9;  // 10 % short: metric ATE > 0, Sim(3) none
  in.have_timing = true;
  in.timing.columns = {"stamp", "camera_height_m"};
  // First quarter without a ground estimate, then 1.3 m (0.1 m low), last frame 2.4 m.
  const size_t n = in.gt.size();
  for (size_t k = 0; k < n; ++k) {
    const double h = k < n / 4 ? NAN : (k + 1 == n ? 2.4 : 1.3);
    in.timing.rows.push_back({in.gt[k].t, h});
  }
  const EvalReport r = evaluateRun(in, EvalParams());
  EXPECT_NEAR(r.camera_height_error_median_m, 0.1, 1e-9);
  EXPECT_EQ(r.camera_height_rows, static_cast<int>(n - n / 4));
  EXPECT_NEAR(r.camera_height_valid_fraction, static_cast<double>(n - n / 4) / n, 1e-9);
  EXPECT_GT(r.traj.ate_se3_percent, 1.0);
  EXPECT_LT(r.traj.ate_sim3_percent, 1e-6);
  EXPECT_NE(reportToJson(r).find("\"camera_height_error_median_m\": 0.1"), std::string::npos);

  in.timing.columns = {"stamp", "total_ms"};  // a run that does not report a height
  const EvalReport none = evaluateRun(in, EvalParams());
  EXPECT_TRUE(std::isnan(none.camera_height_error_median_m));
  EXPECT_EQ(none.camera_height_rows, 0);
}

}  // namespace
}  // namespace eval
}  // namespace twv
