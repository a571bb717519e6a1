#include "thin_wire_vo/core/wires/hazard.h"

#include <algorithm>
#include <bitset>
#include <cmath>

#include "thin_wire_vo/core/pipeline/types.h"

namespace twv {

bool makeWalkingFrame(const Eigen::Isometry3d& T_odom_cam, const Eigen::Vector3d& v_odom_mps,
                      double min_speed_mps, WalkingFrame* wf) {
  Eigen::Vector3d f(v_odom_mps.x(), v_odom_mps.y(), 0.0);
  double speed = f.norm();
  bool from_velocity = std::isfinite(speed) && speed >= min_speed_mps;
  if (!from_velocity) {
    // Standing: the direction the camera looks, horizontally.
    f = T_odom_cam.linear().col(2);
    f.z() = 0.0;
    if (!(f.norm() > 0.2)) return false;  // looking (almost) straight down or up
    speed = 0.0;
  }
  f.normalize();
  wf->origin_odom = T_odom_cam.translation();
  wf->forward_odom = f;
  wf->left_odom = Eigen::Vector3d::UnitZ().cross(f);
  wf->speed_mps = speed;
  wf->from_velocity = from_velocity;
  return true;
}

HazardGeometry evaluateHazard(const WireCurve& curve, const WalkingFrame& wf, double ground_z_m,
                              const WireParams& p) {
  HazardGeometry g;
  if (!std::isfinite(ground_z_m) || !(curve.s_max >= curve.s_min)) return g;
  const double W = p.corridor_half_width_m + p.corridor_margin_m;
  const double h_lo = p.torso_min_height_m - p.height_margin_m;
  const double h_hi = p.head_max_height_m + p.height_margin_m;
  auto lateral = [&](double s) { return (curve.pointOdom(s) - wf.origin_odom).dot(wf.left_odom); };

  // b(s) is affine in s (the curve's xy is a horizontal line): corridor interval of s.
  const double s0 = curve.s_min, s1 = curve.s_max;
  const double b0 = lateral(s0), b1 = lateral(s1);
  double lo = s0, hi = s1, s_cross = std::numeric_limits<double>::quiet_NaN();
  if (s1 - s0 > 1e-9 && std::abs(b1 - b0) > 1e-9) {
    const double db = (b1 - b0) / (s1 - s0);
    double e1 = s0 + (-W - b0) / db, e2 = s0 + (W - b0) / db;
    if (e1 > e2) std::swap(e1, e2);
    lo = std::max(lo, e1);
    hi = std::min(hi, e2);
    const double sc = s0 - b0 / db;
    if (sc >= s0 && sc <= s1) s_cross = sc;
  } else if (std::abs(b0) > W) {
    lo = 1.0, hi = 0.0;  // parallel to the path, outside the corridor
  }
  constexpr int kSamples = 41;
  if (hi < lo) {
    // Not in the corridor: lowest point of the whole curve for the track summary.
    double mh = std::numeric_limits<double>::infinity();
    for (int i = 0; i < kSamples; ++i)
      mh = std::min(mh, curve.pointOdom(s0 + (s1 - s0) * i / (kSamples - 1)).z() - ground_z_m);
    g.min_height_m = mh;
    return g;
  }
  g.in_corridor = true;

  struct S {
    double s, a, b, h;
    bool band, ahead;
  };
  auto eval = [&](double s) {
    const Eigen::Vector3d d = curve.pointOdom(s) - wf.origin_odom;
    S r;
    r.s = s;
    r.a = d.dot(wf.forward_odom);
    r.b = d.dot(wf.left_odom);
    r.h = d.z() + wf.origin_odom.z() - ground_z_m;
    r.band = r.h >= h_lo && r.h <= h_hi;
    r.ahead = r.a >= -p.passed_margin_m && r.a <= p.max_alert_distance_m;
    return r;
  };
  double min_h = std::numeric_limits<double>::infinity();
  bool any_band = false, any_band_not_behind = false;
  int best_contact = -1, best_close = -1;
  S samples[kSamples + 1];
  const int ns = kSamples + (std::isfinite(s_cross) ? 1 : 0);
  for (int i = 0; i < ns; ++i) {
    const double s = i < kSamples ? (hi > lo ? lo + (hi - lo) * i / (kSamples - 1) : lo) : s_cross;
    samples[i] = eval(s);
    const S& r = samples[i];
    min_h = std::min(min_h, r.h);
    if (!r.band) continue;
    any_band = true;
    if (r.a >= -p.passed_margin_m) any_band_not_behind = true;
    if (!r.ahead) continue;
    if (best_contact < 0 || r.a < samples[best_contact].a) best_contact = i;
    const double dc = std::hypot(std::max(r.a, 0.0), r.b);
    if (best_close < 0 ||
        dc < std::hypot(std::max(samples[best_close].a, 0.0), samples[best_close].b))
      best_close = i;
  }
  g.min_height_m = min_h;
  g.passed = any_band && !any_band_not_behind;
  // Where the wire crosses the walking line at hazard height, that crossing is the contact
  // (the distance told is the distance to it): once it is passed_margin_m behind, the user
  // has passed the wire, even if an oblique wire's far corridor end is still a little ahead.
  if (ns > kSamples && samples[kSamples].band && samples[kSamples].a < -p.passed_margin_m)
    g.passed = true;
  if (g.passed || best_contact < 0) return g;
  // A line running along the path (wall edge, shelf, a wire ending in the corridor) is a
  // hazard at its near end only while that end is ahead: once the user walks beside it, it
  // would otherwise stay "0 m ahead" as long as it runs alongside. It counts as passed.
  const double sin_cross = std::abs(curve.directionOdom().cross(wf.forward_odom).z());
  const int ic = (ns > kSamples && samples[kSamples].band && samples[kSamples].ahead)
                     ? kSamples
                     : best_contact;
  if (sin_cross < std::sin(p.min_crossing_angle_deg * M_PI / 180.0) && samples[ic].a <= 0.0) {
    g.passed = true;
    return g;
  }
  // The crossing of the walking line is the contact point when it is at hazard height.
  if (ns > kSamples && samples[kSamples].band && samples[kSamples].ahead) best_contact = kSamples;
  const S& c = samples[best_contact];
  const S& cl = samples[best_close];
  g.hazard = true;
  g.distance_m = std::max(0.0, c.a);
  g.contact_odom = curve.pointOdom(c.s);
  g.height_m = c.h;
  g.level = c.h >= p.head_min_height_m ? kLevelHead : kLevelTorso;
  g.bearing_rad = std::atan2(cl.b, std::max(cl.a, 1e-3));
  g.time_to_contact_s =
      wf.speed_mps > 0.0 ? g.distance_m / wf.speed_mps : std::numeric_limits<double>::infinity();
  return g;
}

bool pointInImage(const Eigen::Vector3d& p_cam, const CameraModel& cam, double min_depth_m,
                  double margin_px) {
  Eigen::Vector2d px;
  return p_cam.z() >= min_depth_m && cam.project(p_cam, &px) && px.x() >= margin_px &&
         px.y() >= margin_px && px.x() < cam.width - margin_px && px.y() < cam.height - margin_px;
}

int AlertStateMachine::recentHits(int window) const {
  const int w = std::min(std::max(window, 1), 32);
  const uint32_t mask = w >= 32 ? 0xffffffffu : ((1u << w) - 1u);
  return static_cast<int>(std::bitset<32>(history_ & mask).count());
}

uint32_t AlertStateMachine::startBlocks(const HazardGeometry& geo, double confidence,
                                        const WireParams& p) const {
  uint32_t b = 0;
  if (!(confidence >= p.min_alert_confidence)) b |= kLowConfidence;
  if (recentHits(p.alert_window) < p.alert_start_hits) b |= kFewHits;
  if (!(geo.distance_m >= p.min_start_distance_m)) b |= kTooNear;
  // While walking, far crossings (the least certain depths) wait until contact is this near
  // in time; a running alert is not ended by it.
  if (p.max_alert_start_ttc_s > 0.0 && geo.time_to_contact_s > p.max_alert_start_ttc_s &&
      std::isfinite(geo.time_to_contact_s))
    b |= kTooFar;
  return b;
}

bool AlertStateMachine::update(double stamp_s, bool confirmed, bool observed_hazard,
                               const HazardGeometry& geo, double confidence, const WireParams& p) {
  history_ = (history_ << 1) | (observed_hazard ? 1u : 0u);
  if (geo.passed) {
    // Behind the user: end now, and ask for fresh evidence should it come ahead again.
    active_ = false;
    history_ = 0;
    return false;
  }
  if (active_ && confidence < 0.5 * p.min_alert_confidence) {
    // Evidence has faded (no recent hits, poor depth, clutter around it): a stale track's
    // geometry is not told to the user (hysteresis: half the starting threshold).
    active_ = false;
    history_ = 0;
    return false;
  }
  if (active_) {
    if (geo.hazard) {
      last_hazard_stamp_ = stamp_s;
      reported_ = geo;
    } else if (stamp_s - last_hazard_stamp_ > p.alert_hold_s) {
      active_ = false;
    }
    // At the wire ("0 m") for longer than contact_hold_s: the user has reached it; the wire,
    // by then above the field of view, is no longer measured, and a late "passed" (a depth
    // a little too far) would keep telling "0 m". End, and ask for fresh evidence.
    if (active_ && reported_.distance_m <= kAtContactM) {
      if (!std::isfinite(at_contact_stamp_)) at_contact_stamp_ = stamp_s;
      if (stamp_s - at_contact_stamp_ > p.contact_hold_s) {
        active_ = false;
        history_ = 0;
      }
    } else {
      at_contact_stamp_ = std::numeric_limits<double>::quiet_NaN();
    }
  } else if (confirmed && geo.hazard && startBlocks(geo, confidence, p) == 0) {
    // (A wire already at the body does not start an alert: that is a passed wire seen again
    // overhead, or too late to be of use; a running alert continues to contact.)
    active_ = true;
    last_hazard_stamp_ = stamp_s;
    at_contact_stamp_ = std::numeric_limits<double>::quiet_NaN();
    reported_ = geo;
  }
  return active_;
}

}  // namespace twv
