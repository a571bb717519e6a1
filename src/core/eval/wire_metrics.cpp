#include "thin_wire_vo/core/eval/wire_metrics.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

namespace twv {
namespace eval {

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const size_t n = v.size();
  std::nth_element(v.begin(), v.begin() + n / 2, v.end());
  const double hi = v[n / 2];
  if (n % 2) return hi;
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + n / 2));
}

struct Candidate {
  int wire;
  double gt_distance_m;
  double err_m;
};

}  // namespace

const char* wireLevelName(WireLevel l) {
  switch (l) {
    case WireLevel::kHead:
      return "head";
    case WireLevel::kTorso:
      return "torso";
    case WireLevel::kOverhead:
      return "overhead";
    case WireLevel::kLow:
      return "low";
    case WireLevel::kSide:
      return "side";
    default:
      return "unknown";
  }
}

WireLevel parseWireLevel(const std::string& s) {
  if (s == "head") return WireLevel::kHead;
  if (s == "torso") return WireLevel::kTorso;
  if (s == "overhead") return WireLevel::kOverhead;
  if (s == "low") return WireLevel::kLow;
  if (s == "side") return WireLevel::kSide;
  return WireLevel::kUnknown;
}

int alertLevelCode(WireLevel l) {
  if (l == WireLevel::kHead) return 2;
  if (l == WireLevel::kTorso) return 1;
  return 0;
}

bool WalkGeometry::at(double t, Eigen::Vector3d* p_world, Eigen::Vector3d* dir_world) const {
  StampedPose now;
  if (!interp_.pose(t, &now)) return false;
  *p_world = now.p;
  // Walking direction from a centred difference over heading_window_s: long enough to
  // average out gait sway (~1 Hz lateral), short enough to follow gentle curves.
  const double ta = std::max(interp_.t0(), t - 0.5 * params_.heading_window_s);
  const double tb = std::min(interp_.t1(), t + 0.5 * params_.heading_window_s);
  StampedPose pa, pb;
  if (tb - ta > 1e-6 && interp_.pose(ta, &pa) && interp_.pose(tb, &pb)) {
    Eigen::Vector3d d = pb.p - pa.p;
    d.z() = 0;
    if (d.norm() / (tb - ta) >= params_.min_walk_speed_mps) {
      *dir_world = d.normalized();
      return true;
    }
  }
  // Standing: the camera's optical axis projected on the ground.
  Eigen::Vector3d fwd = now.q * Eigen::Vector3d::UnitZ();
  fwd.z() = 0;
  if (fwd.norm() < 0.1) return false;
  *dir_world = fwd.normalized();
  return true;
}

double WalkGeometry::crossingDistance(const GtWire& w, const Eigen::Vector3d& p,
                                      const Eigen::Vector3d& u) const {
  const Eigen::Vector3d lat(-u.y(), u.x(), 0.0);  // to the walker's left
  double best = kNaN;
  auto consider = [&best](double s) {
    if (std::isnan(best) || std::abs(s) < std::abs(best)) best = s;
  };
  const auto& P = w.points_world;
  for (size_t k = 0; k + 1 < P.size(); ++k) {
    const Eigen::Vector3d a = P[k] - p, b = P[k + 1] - p;
    const double oa = a.dot(lat), ob = b.dot(lat);
    const double sa = a.x() * u.x() + a.y() * u.y(), sb = b.x() * u.x() + b.y() * u.y();
    if (oa == 0 && ob == 0) {
      consider(sa);
      consider(sb);
    } else if ((oa <= 0 && ob >= 0) || (oa >= 0 && ob <= 0)) {
      const double f = oa / (oa - ob);
      consider(sa + f * (sb - sa));
    }
  }
  if (!std::isnan(best)) return best;
  // No crossing of the walking line (e.g. the wire ends inside the corridor): nearest vertex.
  double best_o = params_.corridor_half_width_m + params_.corridor_margin_m;
  for (const auto& q : P) {
    const Eigen::Vector3d a = q - p;
    const double o = std::abs(a.dot(lat));
    if (o <= best_o) {
      best_o = o;
      best = a.x() * u.x() + a.y() * u.y();
    }
  }
  return best;
}

double WalkGeometry::crossingDistanceAt(const GtWire& w, double t) const {
  Eigen::Vector3d p, u;
  if (!at(t, &p, &u)) return kNaN;
  return crossingDistance(w, p, u);
}

std::vector<FalseAlertEvent> groupFalseAlertFrames(const std::vector<double>& stamps,
                                                   double merge_gap_s) {
  std::vector<FalseAlertEvent> ev;
  for (double t : stamps) {
    if (ev.empty() || t - ev.back().t_end >= merge_gap_s) {
      ev.push_back({t, t, 1, {}});
    } else {
      ev.back().t_end = t;
      ++ev.back().frames;
    }
  }
  return ev;
}

WireMetrics computeWireMetrics(const std::vector<GtWire>& wires,
                               const std::vector<AlertRow>& alerts, const Trajectory& gt,
                               double t_begin, double t_end, double duration_s,
                               const WireEvalParams& params) {
  WireMetrics m;
  const WalkGeometry geo(gt, params);
  const int nw = static_cast<int>(wires.size());

  for (const GtWire& w : wires) {
    WireResult r;
    r.id = w.id;
    r.diameter_m = w.diameter_m;
    r.level = w.level;
    r.hazard = w.hazard;
    r.contact_time_s = w.contact_time_s;
    r.counted = w.hazard && std::isfinite(w.contact_time_s) && w.contact_time_s >= t_begin &&
                w.contact_time_s <= t_end + params.post_contact_grace_s;
    if (w.hazard) {  // independent check of contact_time_s: GT crossing distance reaching 0
      double prev = kNaN;
      for (const auto& g : gt) {
        const double d = geo.crossingDistanceAt(w, g.t);
        if (prev > 0 && d <= 0) {
          r.gt_crossing_time_s = g.t;
          break;
        }
        prev = d;
      }
    }
    if (r.counted) ++m.hazard_wires;
    m.wires.push_back(r);
  }

  // 1. Per-row candidates: hazard wires whose GT crossing distance agrees with the alert's.
  const size_t na = alerts.size();
  std::vector<std::vector<Candidate>> cand(na);
  for (size_t i = 0; i < na; ++i) {
    const AlertRow& a = alerts[i];
    if (!std::isfinite(a.distance_m)) continue;
    for (int k = 0; k < nw; ++k) {
      const GtWire& w = wires[k];
      if (!w.hazard) continue;
      if (std::isfinite(w.contact_time_s) && a.t > w.contact_time_s + params.post_contact_grace_s)
        continue;
      const double d_gt = geo.crossingDistanceAt(w, a.t);
      if (!std::isfinite(d_gt)) continue;
      const double err = std::abs(a.distance_m - d_gt);
      if (err <= std::max(params.dist_tol_abs_m, params.dist_tol_rel * std::abs(d_gt)))
        cand[i].push_back({k, d_gt, err});
    }
  }
  // 2. Track vote: a track id takes the wire that is a candidate for most of its rows
  //    (ties: smaller summed error), which resolves rows where two wires are both in gate.
  std::map<uint32_t, std::map<int, std::pair<int, double>>> votes;
  for (size_t i = 0; i < na; ++i)
    for (const Candidate& c : cand[i]) {
      auto& v = votes[alerts[i].id][c.wire];
      ++v.first;
      v.second += c.err_m;
    }
  std::map<uint32_t, int> track_wire;
  for (const auto& [id, per_wire] : votes) {
    int best = -1;
    std::pair<int, double> bv{0, 0.0};
    for (const auto& [k, v] : per_wire)
      if (best < 0 || v.first > bv.first || (v.first == bv.first && v.second < bv.second)) {
        best = k;
        bv = v;
      }
    track_wire[id] = best;
  }
  // 3. Assign: the track's wire if in gate for this row, else the row's nearest candidate.
  m.rows.resize(na);
  m.alert_rows = static_cast<int>(na);
  std::vector<std::vector<double>> dist_err(nw);
  std::vector<double> all_err, all_bias;
  int level_ok = 0;
  std::vector<double> false_stamps;
  std::map<double, std::set<uint32_t>> false_ids;
  for (size_t i = 0; i < na; ++i) {
    const AlertRow& a = alerts[i];
    const Candidate* pick = nullptr;
    auto tw = track_wire.find(a.id);
    for (const Candidate& c : cand[i]) {
      if (tw != track_wire.end() && c.wire == tw->second) {
        pick = &c;
        break;
      }
    }
    if (!pick)
      for (const Candidate& c : cand[i])
        if (!pick || c.err_m < pick->err_m) pick = &c;
    if (!pick) {
      false_stamps.push_back(a.t);
      false_ids[a.t].insert(a.id);
      continue;
    }
    m.rows[i] = {pick->wire, pick->gt_distance_m};
    ++m.associated_rows;
    WireResult& r = m.wires[pick->wire];
    const GtWire& w = wires[pick->wire];
    ++r.associated_rows;
    if (a.level == alertLevelCode(w.level)) {
      ++r.level_correct_rows;
      ++level_ok;
    }
    const bool before_contact = !std::isfinite(w.contact_time_s) || a.t < w.contact_time_s;
    if (before_contact && (std::isnan(r.first_alert_t) || a.t < r.first_alert_t))
      r.first_alert_t = a.t;
    const double d_gt = pick->gt_distance_m;
    if (d_gt >= params.dist_err_min_m && d_gt <= params.dist_err_max_m) {
      const double e = 100.0 * (a.distance_m - d_gt) / d_gt;
      dist_err[pick->wire].push_back(std::abs(e));
      all_err.push_back(std::abs(e));
      all_bias.push_back(e);
    }
  }

  double lead_sum = 0;
  for (int k = 0; k < nw; ++k) {
    WireResult& r = m.wires[k];
    r.distance_error_median_percent = median(dist_err[k]);
    if (!r.counted || std::isnan(r.first_alert_t)) continue;
    r.detected = true;
    r.lead_time_s = r.contact_time_s - r.first_alert_t;
    ++m.detected;
    lead_sum += r.lead_time_s;
    if (r.lead_time_s >= params.recall_lead_s) ++m.detected_2s;
  }
  if (m.hazard_wires > 0) {
    m.wire_recall = static_cast<double>(m.detected) / m.hazard_wires;
    m.wire_recall_2s = static_cast<double>(m.detected_2s) / m.hazard_wires;
  }
  if (m.detected > 0) m.mean_lead_time_s = lead_sum / m.detected;
  if (m.associated_rows > 0) m.level_accuracy = static_cast<double>(level_ok) / m.associated_rows;
  m.distance_error_median_percent = median(all_err);
  m.distance_bias_median_percent = median(all_bias);
  m.distance_error_rows = static_cast<int>(all_err.size());

  // False-alert events over the distinct frame stamps that carry an unassociated row.
  std::sort(false_stamps.begin(), false_stamps.end());
  false_stamps.erase(std::unique(false_stamps.begin(), false_stamps.end()), false_stamps.end());
  m.false_alert_frames = static_cast<int>(false_stamps.size());
  m.false_events = groupFalseAlertFrames(false_stamps, params.false_merge_gap_s);
  for (FalseAlertEvent& e : m.false_events) {
    std::set<uint32_t> ids;
    for (auto it = false_ids.lower_bound(e.t_start); it != false_ids.end() && it->first <= e.t_end;
         ++it)
      ids.insert(it->second.begin(), it->second.end());
    e.ids.assign(ids.begin(), ids.end());
  }
  m.false_alert_events = static_cast<int>(m.false_events.size());
  if (duration_s > 0) m.false_alerts_per_10min = m.false_alert_events / duration_s * 600.0;
  return m;
}

}  // namespace eval
}  // namespace twv
