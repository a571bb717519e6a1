// Scoring of one run against ground truth: gathers the trajectory and wire metrics, the
// run span and timing, and renders them as JSON and a text table. Definitions:
// docs/metrics.md.
#pragma once

#include <string>
#include <vector>

#include "thin_wire_vo/core/common/params.h"
#include "thin_wire_vo/core/eval/io.h"
#include "thin_wire_vo/core/eval/trajectory_metrics.h"
#include "thin_wire_vo/core/eval/wire_metrics.h"

namespace twv {
namespace eval {

struct EvalInput {
  // Ground truth.
  Trajectory gt;                        // camera optical frame in world (z up)
  std::vector<double> gt_frame_stamps;  // camera frame stamps (s), empty if unknown
  bool have_wires = false;              // wires.yaml present (else wire metrics are null)
  std::vector<GtWire> wires;
  // Run.
  Trajectory est;  // camera optical frame in odom
  bool have_alerts = false;
  std::vector<AlertRow> alerts;
  bool have_timing = false;
  TimingTable timing;
  int frames_total = -1;  // from summary.json, -1 if absent
  int frames_tracked = -1;
};

struct EvalParams {
  TrajectoryParams traj;
  WireEvalParams wire;
  template <class V>
  void visit(V& v);
};

struct EvalReport {
  double t_begin = kNaN, t_end = kNaN;  // run span, s
  double duration_s = kNaN;
  double frame_period_s = kNaN;
  int frames = 0;  // GT camera frames inside the run span
  double tracked_fraction = kNaN;
  std::string span_source, tracked_source, gravity_source;
  TrajectoryMetrics traj;
  bool have_wires = false;
  WireMetrics wires;
  double fps_median = kNaN;
  // Camera height above the ground (timing.csv camera_height_m, metric, with the scale in
  // use) against the ground-truth camera z (flat scenes: the ground is z = 0): the error of
  // the ground height under the camera that the wire heights are measured from.
  double camera_height_error_median_m = kNaN;  // median |estimate - truth|, m
  double camera_height_valid_fraction = kNaN;  // frames with an estimate / frames scored
  int camera_height_rows = 0;
  std::vector<std::pair<std::string, double>> timing_median_ms;  // per timing.csv column
  std::vector<std::string> notes;                                // caveats found while scoring
};

// Never throws; degenerate inputs give NaN (JSON null) metrics and a note.
EvalReport evaluateRun(const EvalInput& in, const EvalParams& params);

std::string reportToJson(const EvalReport& r);
std::string reportToTable(const EvalReport& r);

template <class V>
void EvalParams::visit(V& v) {
  visitGroup(v, "traj", traj);
  visitGroup(v, "wire", wire);
}

}  // namespace eval
}  // namespace twv
