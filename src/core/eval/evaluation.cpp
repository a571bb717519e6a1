#include "thin_wire_vo/core/eval/evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace twv {
namespace eval {

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

bool isStampColumn(const std::string& c) {
  return c == "stamp" || c == "t" || c == "stamp_s" || c == "time" || c == "timestamp";
}

// Minimal ordered JSON emitter; NaN/inf become null.
class Json {
 public:
  Json& beginObject(const char* key = nullptr) { return open(key, '{'); }
  Json& beginArray(const char* key = nullptr) { return open(key, '['); }
  Json& end() {
    const char c = stack_.back() == '{' ? '}' : ']';
    stack_.pop_back();
    newline();
    out_ << c;
    first_ = false;
    return *this;
  }
  Json& num(const char* key, double v, int precision = 10) {
    prefix(key);
    if (!std::isfinite(v)) {
      out_ << "null";
    } else {
      char buf[64];
      std::snprintf(buf, sizeof(buf), "%.*g", precision, v);
      out_ << buf;
    }
    return *this;
  }
  Json& integer(const char* key, long long v) {
    prefix(key);
    out_ << v;
    return *this;
  }
  Json& boolean(const char* key, bool v) {
    prefix(key);
    out_ << (v ? "true" : "false");
    return *this;
  }
  Json& str(const char* key, const std::string& s) {
    prefix(key);
    out_ << '"';
    for (char c : s) {
      if (c == '"' || c == '\\')
        out_ << '\\' << c;
      else if (c == '\n')
        out_ << "\\n";
      else if (static_cast<unsigned char>(c) < 0x20)
        out_ << ' ';
      else
        out_ << c;
    }
    out_ << '"';
    return *this;
  }
  std::string text() const { return out_.str() + "\n"; }

 private:
  Json& open(const char* key, char c) {
    prefix(key);
    out_ << c;
    stack_.push_back(c);
    first_ = true;
    return *this;
  }
  void newline() { out_ << '\n' << std::string(2 * stack_.size(), ' '); }
  void prefix(const char* key) {
    if (!stack_.empty()) {
      if (!first_) out_ << ',';
      newline();
    }
    first_ = false;
    if (key) out_ << '"' << key << "\": ";
  }
  std::ostringstream out_;
  std::string stack_;
  bool first_ = true;
};

std::string fmt(double v, int decimals, const char* unit = "") {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f%s", decimals, v, unit);
  return buf;
}

}  // namespace

EvalReport evaluateRun(const EvalInput& in_const, const EvalParams& params) {
  EvalReport r;
  EvalInput in = in_const;  // contact times may be shifted to the GT clock below
  if (in.gt.empty()) {
    r.notes.push_back("ground truth has no poses");
    return r;
  }

  // Frame period: camera frame list, else the estimate's rate, else the GT's.
  r.frame_period_s = medianPeriod(in.gt_frame_stamps);
  if (!std::isfinite(r.frame_period_s)) r.frame_period_s = medianPeriod(stampsOf(in.est));
  if (!std::isfinite(r.frame_period_s)) r.frame_period_s = medianPeriod(stampsOf(in.gt));
  if (!std::isfinite(r.frame_period_s)) {
    r.frame_period_s = 1.0 / 30.0;
    r.notes.push_back("frame period unknown (fewer than 2 stamps): assumed 1/30 s");
  }
  const double tol = 0.5 * r.frame_period_s;

  // Run span: stamps of processed frames (timing.csv) if given, else the camera frames,
  // else the estimate and alerts; always clipped to the ground truth.
  std::vector<double> span;
  if (in.have_timing) {
    for (size_t c = 0; c < in.timing.columns.size() && span.empty(); ++c)
      if (isStampColumn(in.timing.columns[c])) span = in.timing.values(static_cast<int>(c));
    if (!span.empty()) r.span_source = "timing.csv stamps";
  }
  if (span.empty() && !in.gt_frame_stamps.empty()) {
    span = in.gt_frame_stamps;
    r.span_source = "ground-truth camera frames";
  }
  if (span.empty()) {
    span = stampsOf(in.est);
    for (const auto& a : in.alerts) span.push_back(a.t);
    if (!span.empty()) r.span_source = "trajectory and alerts";
  }
  if (span.empty()) {
    span = stampsOf(in.gt);
    r.span_source = "ground truth";
  }
  const auto mm = std::minmax_element(span.begin(), span.end());
  r.t_begin = std::max(*mm.first, in.gt.front().t);
  r.t_end = std::min(*mm.second, in.gt.back().t);
  if (r.t_end < r.t_begin) {
    r.notes.push_back("run span does not overlap the ground truth");
    r.t_end = r.t_begin;
  }
  r.duration_s = r.t_end - r.t_begin;

  // Camera frames inside the span.
  const double gt_period = medianPeriod(stampsOf(in.gt));
  auto inSpan = [&](double t) { return t >= r.t_begin - tol && t <= r.t_end + tol; };
  if (!in.gt_frame_stamps.empty()) {
    r.frames = static_cast<int>(
        std::count_if(in.gt_frame_stamps.begin(), in.gt_frame_stamps.end(), inSpan));
  } else if (std::isfinite(gt_period) && gt_period / r.frame_period_s > 0.75 &&
             gt_period / r.frame_period_s < 1.33) {
    r.frames = static_cast<int>(std::count_if(in.gt.begin(), in.gt.end(),
                                              [&](const StampedPose& p) { return inSpan(p.t); }));
  } else {
    r.frames = static_cast<int>(std::lround(r.duration_s / r.frame_period_s)) + 1;
  }

  // Trajectory.
  if (in.est.empty()) r.notes.push_back("trajectory has no poses: trajectory metrics are null");
  r.traj = computeTrajectoryMetrics(in.est, in.gt, tol, params.traj);
  if (!in.est.empty() && r.traj.associated == 0)
    r.notes.push_back("no estimated pose within half a frame period of a ground-truth stamp");
  if (r.traj.associated > 0 && !r.traj.sim3_valid)
    r.notes.push_back("ground-truth motion too small for a Sim3 scale: sim3 metrics are null");
  // Gravity error only where the run says odom is gravity aligned (DESIGN: odom is z-up
  // once the IMU has given gravity), when timing.csv reports it per frame.
  const int c_stamp = [&] {
    for (size_t c = 0; c < in.timing.columns.size(); ++c)
      if (isStampColumn(in.timing.columns[c])) return static_cast<int>(c);
    return -1;
  }();
  const int c_grav = in.have_timing ? in.timing.column("gravity_known") : -1;
  if (c_stamp >= 0 && c_grav >= 0 && !in.est.empty()) {
    std::vector<std::pair<double, bool>> known;  // (stamp, gravity_known), sorted
    for (const auto& row : in.timing.rows)
      if (std::isfinite(row[c_stamp])) known.emplace_back(row[c_stamp], row[c_grav] > 0.5);
    std::sort(known.begin(), known.end());
    std::vector<char> mask(in.est.size(), 0);
    for (size_t i = 0; i < in.est.size(); ++i) {
      auto it =
          std::lower_bound(known.begin(), known.end(), std::make_pair(in.est[i].t - tol, false));
      mask[i] = it != known.end() && std::abs(it->first - in.est[i].t) <= tol && it->second;
    }
    r.traj.gravity_error_deg = gravityErrorDeg(
        in.est, in.gt, r.traj.pairs, &mask, &r.traj.gravity_error_max_deg, &r.traj.gravity_pairs);
    r.gravity_source = "frames with gravity_known = 1 (timing.csv)";
    if (r.traj.gravity_pairs == 0 && r.traj.associated > 0)
      r.notes.push_back("the run never reports gravity_known: gravity_error_deg is null");
  } else if (r.traj.associated > 0) {
    r.gravity_source = "all associated frames";
  }
  if (in.frames_total > 0 && in.frames_tracked >= 0) {
    r.tracked_fraction = static_cast<double>(in.frames_tracked) / in.frames_total;
    r.tracked_source = "summary.json";
  } else if (r.frames > 0) {
    r.tracked_fraction = std::min(1.0, static_cast<double>(r.traj.associated) / r.frames);
    r.tracked_source = "associated poses / ground-truth frames";
  }

  // Camera height above the ground, where the run reports it.
  const int c_height = in.have_timing ? in.timing.column("camera_height_m") : -1;
  if (c_stamp >= 0 && c_height >= 0 && !in.gt.empty()) {
    const TrajectoryInterpolator gt_at(in.gt);
    std::vector<double> err;
    int scored = 0;
    for (const auto& row : in.timing.rows) {
      StampedPose g;
      if (!std::isfinite(row[c_stamp]) || !gt_at.pose(row[c_stamp], &g, tol)) continue;
      ++scored;
      if (std::isfinite(row[c_height])) err.push_back(std::abs(row[c_height] - g.p.z()));
    }
    r.camera_height_rows = static_cast<int>(err.size());
    if (scored > 0) r.camera_height_valid_fraction = static_cast<double>(err.size()) / scored;
    if (!err.empty()) r.camera_height_error_median_m = median(err);
  }

  // Timing.
  if (in.have_timing) {
    for (size_t c = 0; c < in.timing.columns.size(); ++c) {
      const std::string& name = in.timing.columns[c];
      // Only per-stage times (the file may also carry counts and states).
      if (name.size() < 3 || name.compare(name.size() - 3, 3, "_ms") != 0) continue;
      r.timing_median_ms.emplace_back(name, median(in.timing.values(static_cast<int>(c))));
    }
    const double total = median(in.timing.values(in.timing.column("total_ms")));
    if (total > 0)
      r.fps_median = 1000.0 / total;
    else
      r.notes.push_back("timing.csv has no total_ms column: fps_median is null");
  }

  // Wires.
  r.have_wires = in.have_wires;
  if (in.have_wires) {
    // contact_time_s written relative to the walk start while the GT uses absolute stamps.
    bool all_relative = in.gt.front().t > 1e6;
    bool any = false;
    for (const auto& w : in.wires)
      if (std::isfinite(w.contact_time_s)) {
        any = true;
        if (w.contact_time_s >= 1e5) all_relative = false;
      }
    if (any && all_relative) {
      for (auto& w : in.wires) w.contact_time_s += in.gt.front().t;
      r.notes.push_back("contact_time_s read as relative to the first ground-truth stamp");
    }
    r.wires = computeWireMetrics(in.wires, in.alerts, in.gt, r.t_begin, r.t_end, r.duration_s,
                                 params.wire);
    for (const auto& w : r.wires.wires)
      if (w.counted && std::isfinite(w.gt_crossing_time_s) &&
          std::abs(w.gt_crossing_time_s - w.contact_time_s) > 0.25)
        r.notes.push_back("wire " + std::to_string(w.id) + ": contact_time_s " +
                          fmt(w.contact_time_s, 2) + " differs from the GT corridor crossing at " +
                          fmt(w.gt_crossing_time_s, 2));
  }
  return r;
}

std::string reportToJson(const EvalReport& r) {
  const TrajectoryMetrics& t = r.traj;
  const WireMetrics& w = r.wires;
  const bool hw = r.have_wires;
  Json j;
  j.beginObject();
  j.num("duration_s", r.duration_s).integer("frames", r.frames);
  j.num("frame_period_s", r.frame_period_s);
  j.num("t_begin", r.t_begin, 15).num("t_end", r.t_end, 15);
  j.num("path_length_m", t.path_length_m);
  j.num("tracked_fraction", r.tracked_fraction);
  j.integer("poses_estimated", t.est_poses).integer("poses_associated", t.associated);
  j.num("ate_sim3_rmse_m", t.ate_sim3_rmse_m).num("ate_sim3_percent", t.ate_sim3_percent);
  j.num("ate_se3_rmse_m", t.ate_se3_rmse_m);
  j.num("ate_se3_percent", t.ate_se3_percent);
  j.num("scale_error_percent", t.scale_error_percent);
  j.num("scale_error_walking_percent", t.scale_error_walking_percent)
      .integer("scale_walking_windows", t.scale_walking_windows);
  j.num("rpe_1s_trans_percent", t.rpe_trans_percent).num("rpe_1s_trans_m", t.rpe_trans_m);
  j.num("rpe_1s_rot_deg", t.rpe_rot_deg).integer("rpe_pairs", t.rpe_pairs);
  j.num("gravity_error_deg", t.gravity_error_deg)
      .num("gravity_error_max_deg", t.gravity_error_max_deg);
  j.integer("gravity_pairs", t.gravity_pairs);
  if (hw)
    j.integer("hazard_wires", w.hazard_wires);
  else
    j.num("hazard_wires", kNaN);
  j.num("wire_recall", hw ? w.wire_recall : kNaN)
      .num("wire_recall_2s", hw ? w.wire_recall_2s : kNaN);
  j.integer("hazard_detected", w.detected).integer("hazard_detected_2s", w.detected_2s);
  j.num("mean_lead_time_s", hw ? w.mean_lead_time_s : kNaN);
  if (hw)
    j.integer("false_alert_events", w.false_alert_events);
  else
    j.num("false_alert_events", kNaN);
  j.num("false_alerts_per_10min", hw ? w.false_alerts_per_10min : kNaN);
  j.num("distance_error_median_percent", hw ? w.distance_error_median_percent : kNaN);
  j.num("distance_bias_median_percent", hw ? w.distance_bias_median_percent : kNaN);
  j.integer("distance_error_rows", hw ? w.distance_error_rows : 0);
  j.num("level_accuracy", hw ? w.level_accuracy : kNaN);
  j.integer("alert_rows", w.alert_rows).integer("alert_rows_associated", w.associated_rows);
  j.integer("false_alert_frames", w.false_alert_frames);
  j.num("camera_height_error_median_m", r.camera_height_error_median_m);
  j.num("camera_height_valid_fraction", r.camera_height_valid_fraction);
  j.integer("camera_height_rows", r.camera_height_rows);
  j.num("fps_median", r.fps_median);
  j.beginObject("timing_median_ms");
  for (const auto& [name, v] : r.timing_median_ms) j.num(name.c_str(), v);
  j.end();
  j.str("span_source", r.span_source).str("tracked_source", r.tracked_source);
  j.str("gravity_source", r.gravity_source);
  j.beginObject("alignment");
  j.boolean("sim3_valid", t.sim3_valid).num("sim3_scale", t.sim3_valid ? t.T_gt_est_sim3.s : kNaN);
  j.end();
  j.beginArray("wires");
  for (const WireResult& x : w.wires) {
    j.beginObject();
    j.integer("id", x.id).num("diameter_m", x.diameter_m).str("level", wireLevelName(x.level));
    j.boolean("hazard", x.hazard).boolean("counted", x.counted);
    j.num("contact_time_s", x.contact_time_s, 15)
        .num("gt_crossing_time_s", x.gt_crossing_time_s, 15);
    j.boolean("detected", x.detected).num("first_alert_t", x.first_alert_t, 15);
    j.num("lead_time_s", x.lead_time_s).integer("associated_rows", x.associated_rows);
    j.integer("level_correct_rows", x.level_correct_rows);
    j.num("distance_error_median_percent", x.distance_error_median_percent);
    j.end();
  }
  j.end();
  j.beginArray("false_events");
  for (const FalseAlertEvent& e : w.false_events) {
    j.beginObject();
    j.num("t_start", e.t_start, 15).num("t_end", e.t_end, 15).integer("frames", e.frames);
    j.beginArray("ids");
    for (uint32_t id : e.ids) j.integer(nullptr, id);
    j.end();
    j.end();
  }
  j.end();
  j.beginArray("notes");
  for (const auto& n : r.notes) j.str(nullptr, n);
  j.end();
  j.end();
  return j.text();
}

std::string reportToTable(const EvalReport& r) {
  const TrajectoryMetrics& t = r.traj;
  const WireMetrics& w = r.wires;
  std::ostringstream o;
  char buf[256];
  auto row = [&](const char* name, const std::string& v, const char* note = "") {
    std::snprintf(buf, sizeof(buf), "  %-32s %14s  %s\n", name, v.c_str(), note);
    o << buf;
  };
  o << "Run: " << fmt(r.duration_s, 2, " s") << ", " << r.frames << " frames (span from "
    << r.span_source << ")\n";
  o << "Trajectory\n";
  row("path_length_m", fmt(t.path_length_m, 2));
  row("tracked_fraction", fmt(r.tracked_fraction, 3), r.tracked_source.c_str());
  row("ate_sim3_rmse_m", fmt(t.ate_sim3_rmse_m, 4));
  row("ate_sim3_percent", fmt(t.ate_sim3_percent, 2), "of path length");
  row("ate_se3_rmse_m", fmt(t.ate_se3_rmse_m, 4));
  row("ate_se3_percent", fmt(t.ate_se3_percent, 2), "of path length, metric");
  row("scale_error_percent", fmt(t.scale_error_percent, 2), "> 0: estimate too large");
  row("scale_error_walking_percent", fmt(t.scale_error_walking_percent, 2),
      "median |1 s displacement ratio - 1| from 5 s of walking on");
  row("rpe_1s_trans_percent", fmt(t.rpe_trans_percent, 2));
  row("rpe_1s_rot_deg", fmt(t.rpe_rot_deg, 3));
  row("gravity_error_deg", fmt(t.gravity_error_deg, 3), "mean tilt error");
  row("camera_height_error_median_m", fmt(r.camera_height_error_median_m, 3),
      ("|est - GT z| on " + fmt(r.camera_height_valid_fraction, 2) + " of the frames").c_str());
  row("fps_median", fmt(r.fps_median, 1));
  if (!r.have_wires) {
    o << "Wires: no wires.yaml in the ground truth (wire metrics null)\n";
  } else {
    o << "Wires\n";
    row("hazard_wires", std::to_string(w.hazard_wires));
    row("wire_recall", fmt(w.wire_recall, 3));
    row("wire_recall_2s", fmt(w.wire_recall_2s, 3));
    row("mean_lead_time_s", fmt(w.mean_lead_time_s, 2));
    row("false_alert_events", std::to_string(w.false_alert_events));
    row("false_alerts_per_10min", fmt(w.false_alerts_per_10min, 2));
    row("distance_error_median_percent", fmt(w.distance_error_median_percent, 1),
        "GT distance 2-6 m");
    row("level_accuracy", fmt(w.level_accuracy, 3));
    row("alert rows (associated)",
        std::to_string(w.alert_rows) + " (" + std::to_string(w.associated_rows) + ")");
    if (!w.wires.empty()) {
      o << "  id  diam_mm  level     hazard  contact_s  first_alert_s  lead_s  rows  detected\n";
      for (const auto& x : w.wires) {
        std::snprintf(buf, sizeof(buf), "  %2d  %7s  %-8s  %-6s  %9s  %13s  %6s  %4d  %s\n", x.id,
                      fmt(1000.0 * x.diameter_m, 1).c_str(), wireLevelName(x.level),
                      x.hazard ? "yes" : "no", fmt(x.contact_time_s - r.t_begin, 2).c_str(),
                      fmt(x.first_alert_t - r.t_begin, 2).c_str(), fmt(x.lead_time_s, 2).c_str(),
                      x.associated_rows,
                      !x.hazard ? "-" : (x.counted ? (x.detected ? "yes" : "NO") : "not reached"));
        o << buf;
      }
      o << "  (times relative to the run start)\n";
    }
  }
  for (const auto& n : r.notes) o << "note: " << n << "\n";
  return o.str();
}

}  // namespace eval
}  // namespace twv
