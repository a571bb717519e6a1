// Wire-alert metrics: association of alert rows with ground-truth hazard wires, recall,
// lead time, false-alert events, distance and level accuracy. Definitions: docs/metrics.md.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "thin_wire_vo/core/eval/trajectory_metrics.h"

namespace twv {
namespace eval {

enum class WireLevel { kHead, kTorso, kOverhead, kLow, kSide, kUnknown };
const char* wireLevelName(WireLevel l);
WireLevel parseWireLevel(const std::string& s);  // kUnknown if not recognised
// Alert level code of a hazard level (2 head, 1 torso), 0 otherwise.
int alertLevelCode(WireLevel l);

struct GtWire {
  int id = 0;
  double diameter_m = kNaN;
  bool hazard = false;
  WireLevel level = WireLevel::kUnknown;
  std::vector<Eigen::Vector3d> points_world;  // polyline, m
  double contact_time_s = kNaN;               // NaN = never reached
};

// One row of alerts.csv.
struct AlertRow {
  double t = 0.0;   // s
  uint32_t id = 0;  // persistent track id
  int level = 0;    // 1 torso, 2 head
  double distance_m = kNaN;
  double bearing_rad = kNaN;
  double height_m = kNaN;
  double time_to_contact_s = kNaN;
  double confidence = kNaN;
};

struct WireEvalParams {
  double corridor_half_width_m = 0.5;  // m
  double corridor_margin_m = 0.25;     // m, added to the half width for the GT crossing
  double heading_window_s = 1.0;       // s, window of the GT walking-direction difference
  double min_walk_speed_mps = 0.2;     // m/s, below it the camera heading is used
  double dist_tol_abs_m = 1.0;         // m, association gate: |d - d_gt| <= max(abs, rel d_gt)
  double dist_tol_rel = 0.3;           // fraction of the GT distance
  double post_contact_grace_s = 0.5;   // s, alerts this long after contact still associate
  double false_merge_gap_s = 0.5;      // s, false-alert frames closer than this are one event
  double recall_lead_s = 2.0;          // s, lead required by wire_recall_2s
  double dist_err_min_m = 2.0;         // m, GT distance band of the distance error
  double dist_err_max_m = 6.0;         // m
  template <class V>
  void visit(V& v) {
    v("corridor_half_width_m", corridor_half_width_m, "half width of the walking corridor (m)");
    v("corridor_margin_m", corridor_margin_m, "margin added to the corridor half width (m)");
    v("heading_window_s", heading_window_s, "window of the GT walking direction (s)");
    v("min_walk_speed_mps", min_walk_speed_mps, "below it the camera heading is used (m/s)");
    v("dist_tol_abs_m", dist_tol_abs_m, "absolute distance gate of the association (m)");
    v("dist_tol_rel", dist_tol_rel, "relative distance gate of the association (fraction)");
    v("post_contact_grace_s", post_contact_grace_s,
      "alerts after contact that still associate (s)");
    v("false_merge_gap_s", false_merge_gap_s, "false-alert frames closer than this merge (s)");
    v("recall_lead_s", recall_lead_s, "lead time required by wire_recall_2s (s)");
    v("dist_err_min_m", dist_err_min_m, "lower GT distance of the distance error band (m)");
    v("dist_err_max_m", dist_err_max_m, "upper GT distance of the distance error band (m)");
  }
};

// Ground-truth walking geometry: position and horizontal walking direction at any time.
class WalkGeometry {
 public:
  WalkGeometry(const Trajectory& gt, const WireEvalParams& params) : interp_(gt), params_(params) {}
  // Camera position (world) and unit horizontal walking direction at t. False outside the
  // GT span or if no direction is defined (standing and camera looking straight down/up).
  bool at(double t, Eigen::Vector3d* p_world, Eigen::Vector3d* dir_world) const;
  // Signed horizontal distance (m) along dir from p to where the wire crosses the walking
  // line; fallback when it does not cross: the along-track distance of the wire vertex
  // nearest to the line if it lies inside the corridor (+ margin). NaN if none.
  double crossingDistance(const GtWire& w, const Eigen::Vector3d& p_world,
                          const Eigen::Vector3d& dir_world) const;
  // Same at time t (NaN outside the GT span).
  double crossingDistanceAt(const GtWire& w, double t) const;

 private:
  TrajectoryInterpolator interp_;
  WireEvalParams params_;
};

struct AlertAssociation {
  int wire = -1;                // index into the wire list, -1 = not associated (false alert)
  double gt_distance_m = kNaN;  // GT crossing distance of the associated wire at t
};

struct WireResult {
  int id = 0;
  double diameter_m = kNaN;
  WireLevel level = WireLevel::kUnknown;
  bool hazard = false;
  bool counted = false;  // hazard with a contact time inside the run: in the recall denominator
  double contact_time_s = kNaN;
  double gt_crossing_time_s = kNaN;  // first time the GT crossing distance reaches 0
  bool detected = false;
  double first_alert_t = kNaN;
  double lead_time_s = kNaN;
  int associated_rows = 0;
  int level_correct_rows = 0;
  double distance_error_median_percent = kNaN;
};

struct FalseAlertEvent {
  double t_start = 0.0, t_end = 0.0;  // s
  int frames = 0;
  std::vector<uint32_t> ids;
};

// Groups sorted frame stamps into events: a new event starts when the gap to the previous
// stamp is >= merge_gap_s.
std::vector<FalseAlertEvent> groupFalseAlertFrames(const std::vector<double>& sorted_stamps,
                                                   double merge_gap_s);

struct WireMetrics {
  int hazard_wires = 0;  // counted hazard wires
  int detected = 0;
  int detected_2s = 0;
  double wire_recall = kNaN;
  double wire_recall_2s = kNaN;
  double mean_lead_time_s = kNaN;
  int alert_rows = 0;
  int associated_rows = 0;
  int false_alert_frames = 0;
  int false_alert_events = 0;
  double false_alerts_per_10min = kNaN;
  double distance_error_median_percent = kNaN;
  double distance_bias_median_percent = kNaN;  // signed: > 0 = alerts say farther than truth
  int distance_error_rows = 0;
  double level_accuracy = kNaN;
  std::vector<WireResult> wires;
  std::vector<FalseAlertEvent> false_events;
  std::vector<AlertAssociation> rows;  // one per input alert row
};

// alerts need not be sorted. [t_begin, t_end] is the run span (s); duration_s its length.
WireMetrics computeWireMetrics(const std::vector<GtWire>& wires,
                               const std::vector<AlertRow>& alerts, const Trajectory& gt,
                               double t_begin, double t_end, double duration_s,
                               const WireEvalParams& params);

}  // namespace eval
}  // namespace twv
