#include "thin_wire_vo/core/wires/wire_stage.h"

#include <algorithm>
#include <bitset>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <iterator>
#include <sstream>

#include "thin_wire_vo/core/common/timing.h"
#include "thin_wire_vo/core/wires/wire_fit.h"

namespace twv {
namespace {

constexpr int kObsSamples = 12;     // curve samples an observation leaves in its track
constexpr int kGateSamples = 9;     // curve samples used by the merge/association gates
constexpr int kOutputSamples = 32;  // polyline of a reported wire
constexpr size_t kMaxTracks = 64;
constexpr size_t kMaxFitSamples = 64;      // depth samples per plane fit (strided beyond)
constexpr size_t kMaxCurvePoints = 64;     // back-projected points per curve fit
constexpr size_t kMaxIsolationScans = 48;  // scan lines across a fragment
constexpr size_t kRaysPerView = 16;        // rays a chain contributes to a view (triangulation)
constexpr size_t kGatePoints = 16;         // image points of a chain tested by the image gate
constexpr int kProjSamples = 48;         // samples of a track's curve projected for the image gate
constexpr double kIsolationDecay = 0.9;  // per observation, of the behind/same counts
constexpr size_t kMaxTentatives = 32;
constexpr double kTentativeMinLengthPx =
    30.0;                                   // px, image extent of a chain that starts a tentative
constexpr double kTentativeMaxSlope = 0.7;  // |dy/dx| in the image (35 deg)
constexpr double kTentativeGateGrowthPxps = 60.0;  // px/s, gate growth while a tentative is unseen
constexpr size_t kTentativeMinViews = 6;
constexpr double kTentativeMinBaselineM = 0.2;  // m, camera travel over the views
constexpr double kTentativeRetryS = 0.1;        // s, between triangulation attempts
constexpr double kTentativeTimeoutS = 0.3;      // s, unseen
constexpr double kTentativeMaxAgeS = 5.0;       // s, without triangulating
constexpr double kTentativeMaxChi2 = 9.0;       // normalised ray cost of an accepted triangulation
constexpr double kTentativeMaxSigmaRel =
    0.1;  // plane-offset sigma / range of an accepted triangulation
constexpr int kMaxAttemptsPerFrame = 3;
constexpr double kRetriangulateM = 0.12;  // m of camera travel between track triangulations

// A group of candidate chains believed to be one wire, fitted in 3D.
struct Fragment {
  std::vector<int> points;           // all point ids of its chains
  std::vector<DepthSample> samples;  // usable depths
  std::vector<int> sample_points;    // point id of each sample
  PlaneDepthFit plane;
  WireCurve curve;
  std::vector<int> pts_point;  // ids of the chain points on the fitted plane (outliers dropped)
  double range_m = 0.0;        // median depth, m
  double rel_sigma = 0.0;      // relative depth sigma of the fit at the median point
  int behind = 0, same = 0;    // isolation evidence (background edges behind / on the same surface)
  bool has_depth = false;      // false: a chain seen in the image only (no usable depth fit)
  bool ground = false;         // its depth fit puts it entirely near the ground (kerb, rail, paint)
  bool joined = false;         // made of several chains joined end to end by the 2D label
  RayBundle rays;              // its view: camera centre + rays (triangulation)
  std::vector<Eigen::Vector2f> img_px, img_tan;  // subsampled ideal-image points + unit tangents
};

struct ObsRecord {
  double stamp = 0.0;
  double weight = 0.0;  // 1/m^2
  std::vector<Eigen::Vector3d> samples;
};

struct Track {
  uint32_t id = 0;
  Eigen::Matrix3d R_odom_model = Eigen::Matrix3d::Identity();
  WireCurve curve;        // best estimate (triangulated when possible)
  WireCurve curve_depth;  // from the per-point depths of the recent observations
  bool triangulated = false;
  double sigma_d = 0.0;        // m, plane-offset sigma of the triangulation
  bool tri_attempted = false;  // a triangulation was tried
  Eigen::Vector3d last_tri_center = Eigen::Vector3d::Zero();  // camera centre at the last attempt
  std::deque<ObsRecord> obs;
  std::deque<RayBundle> views;
  uint32_t hits = 0;  // bit i: observed i frames ago
  double last_seen = 0.0, last_out_of_view = -1e300;
  double iso_behind = 0.0, iso_same = 0.0;
  double rel_sigma = 1.0, range_m = 0.0;
  double epipolar_sin = 1.0;  // median |sin| of its edges' image angle to the epipolar lines
  bool confirmed_once = false, confirmed = false;
  bool observed_now = false;
  std::vector<int> frame_points;             // point ids observed this frame (labelling)
  std::vector<const Fragment*> frame_loose;  // depth-free chains observed this frame
  AlertStateMachine alert;
  HazardGeometry geo;
  int alert_block = 0;  // debug dump: why a hazardous track did not alert (bits, see hazards())

  double isolationScore() const { return (iso_behind + 1.0) / (iso_behind + iso_same + 2.0); }
  int recentHits(int window) const {
    const int w = std::min(std::max(window, 1), 31);
    return static_cast<int>(std::bitset<32>(hits & ((1u << w) - 1u)).count());
  }
};

// A candidate chain followed in the image only (no depth yet).
struct Tentative {
  std::deque<RayBundle> views;                          // one per frame seen
  std::vector<std::vector<Eigen::Vector3d>> last_dirs;  // last view's rays, per chain (prediction)
  double first_stamp = 0.0, last_stamp = 0.0;
  uint32_t hits = 0;  // bit i: seen i frames ago
  double next_attempt = 0.0;
  std::vector<const struct Fragment*> frame_chains;  // chains seen this frame
};

double medianOf(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

double cosDeg(double deg) { return std::cos(deg * M_PI / 180.0); }
double sinDeg(double deg) { return std::sin(deg * M_PI / 180.0); }

double groundZ(const WireFrameInput& in, const WireParams& p) {
  const double from_height = in.T_odom_cam.translation().z() - in.camera_height_m;
  if (!std::isfinite(in.ground_z_m) || !(in.camera_height_m > 0.0)) return from_height;
  return std::abs(in.ground_z_m - from_height) <= p.max_ground_disagreement_m ? in.ground_z_m
                                                                              : from_height;
}

}  // namespace

bool checkWireParams(const WireParams& p, std::string* error) {
  std::ostringstream e;
  auto positive = [&](const char* name, double v) {
    if (!(v > 0.0) && e.tellp() == 0) e << "wires/" << name << " must be > 0 (got " << v << ")";
  };
  auto nonneg = [&](const char* name, double v) {
    if (!(v >= 0.0) && e.tellp() == 0) e << "wires/" << name << " must be >= 0 (got " << v << ")";
  };
  positive("max_rel_inv_depth_sigma", p.max_rel_inv_depth_sigma);
  positive("min_depth_m", p.min_depth_m);
  positive("outlier_sigma", p.outlier_sigma);
  positive("max_residual_scale", p.max_residual_scale);
  positive("depth_correlation_points", p.depth_correlation_points);
  positive("max_slope_deg", p.max_slope_deg);
  positive("isolation_sample_step", p.isolation_sample_step);
  positive("track_memory_s", p.track_memory_s);
  positive("track_max_observations", p.track_max_observations);
  positive("corridor_half_width_m", p.corridor_half_width_m);
  positive("alert_window", p.alert_window);
  positive("confirm_window", p.confirm_window);
  nonneg("min_matches", p.min_matches);
  nonneg("corridor_margin_m", p.corridor_margin_m);
  nonneg("height_margin_m", p.height_margin_m);
  nonneg("alert_hold_s", p.alert_hold_s);
  nonneg("alert_unseen_hold_s", p.alert_unseen_hold_s);
  nonneg("alert_duplicate_px", p.alert_duplicate_px);
  nonneg("contact_hold_s", p.contact_hold_s);
  nonneg("untriangulated_alert_min_distance_m", p.untriangulated_alert_min_distance_m);
  nonneg("isolation_exclude_px", p.isolation_exclude_px);
  positive("track_gate_px", p.track_gate_px);
  positive("ray_angle_sigma_rad", p.ray_angle_sigma_rad);
  positive("ray_window_s", p.ray_window_s);
  positive("depth_prior_rel", p.depth_prior_rel);
  nonneg("min_alert_length_m", p.min_alert_length_m);
  nonneg("min_crossing_angle_deg", p.min_crossing_angle_deg);
  nonneg("min_alert_crossing_angle_deg", p.min_alert_crossing_angle_deg);
  nonneg("min_alert_epipolar_angle_deg", p.min_alert_epipolar_angle_deg);
  nonneg("max_alert_rel_sigma", p.max_alert_rel_sigma);
  nonneg("max_alert_start_ttc_s", p.max_alert_start_ttc_s);
  positive("max_ground_disagreement_m", p.max_ground_disagreement_m);
  if (e.tellp() == 0) {
    if (!(p.max_depth_m > p.min_depth_m))
      e << "wires/max_depth_m must exceed wires/min_depth_m";
    else if (p.min_fit_points < 4)
      e << "wires/min_fit_points must be >= 4";
    else if (!(p.torso_min_height_m < p.head_min_height_m &&
               p.head_min_height_m < p.head_max_height_m))
      e << "wires: need torso_min_height_m < head_min_height_m < head_max_height_m";
    else if (p.confirm_hits > p.confirm_window || p.confirm_window > 31)
      e << "wires: need confirm_hits <= confirm_window <= 31";
    else if (p.alert_start_hits > p.alert_window || p.alert_window > 31)
      e << "wires: need alert_start_hits <= alert_window <= 31";
    else if (!(p.min_inlier_fraction >= 0.0 && p.min_inlier_fraction <= 1.0))
      e << "wires/min_inlier_fraction must be in [0, 1]";
    else if (p.ray_views < 2)
      e << "wires/ray_views must be >= 2";
    else if (p.isolation_search_px <= p.isolation_exclude_px)
      e << "wires/isolation_search_px must exceed wires/isolation_exclude_px";
  }
  if (e.tellp() == 0) return true;
  if (error) *error = e.str();
  return false;
}

struct WireStage::Impl {
  explicit Impl(const WireParams& p) : params(p) {}

  WireParams params;
  std::vector<Track> tracks;
  uint32_t next_id = 1;
  double last_stamp = std::numeric_limits<double>::quiet_NaN();
  bool last_gravity = false;
  Eigen::Vector3d v_filtered = Eigen::Vector3d::Zero();
  bool have_v = false;
  WalkingFrame walk;
  bool have_walk = false;

  // Per-frame context.
  const WireFrameInput* in = nullptr;
  const CameraModel* cam = nullptr;
  EdgeMap* edges = nullptr;
  Eigen::Matrix3d R_odom_model_now = Eigen::Matrix3d::Identity();
  Eigen::Vector3d up_cam = Eigen::Vector3d::UnitZ();
  double ground_z = 0.0;
  WireStageStats* stats = nullptr;

  // Debug dump (TWV_WIRE_DUMP=file): per-chain status of this frame.
  struct ChainDbg {
    int chain, status, npts, nsamp, nmatch;
    double rho_med, rel_med;
  };
  std::vector<ChainDbg> dbg;
  FILE* dump = nullptr;

  // Scratch (reused).
  std::vector<int> chain_slot;  // chain id -> fragment index this frame
  std::vector<Tentative> tentatives;
  std::vector<uint8_t> loose_used;
  std::vector<uint8_t> point_flag;  // per edge point, all 0 between uses
  std::vector<double> wbuf, depth;
  std::vector<int> outliers;
  std::vector<DepthSample> sub_samples;
  std::vector<Eigen::Vector3d> curve_pts;

  void resetTracks() {
    tracks.clear();
    tentatives.clear();
    have_v = false;
    have_walk = false;
  }

  bool usableDepth(const EdgePoint& e, double max_rel, double* rho, double* sig) const {
    if (e.matches < params.min_matches) return false;
    const double r = e.inv_depth * in->inv_depth_scale;
    const double s = e.inv_depth_sigma * in->inv_depth_scale;
    if (!std::isfinite(r) || !std::isfinite(s) || !(r > 0.0) || !(s > 0.0)) return false;
    if (s > max_rel * r) return false;
    const double z = 1.0 / r;
    if (z < params.min_depth_m || z > params.max_depth_m) return false;
    *rho = r;
    *sig = s;
    return true;
  }

  Eigen::Vector3d rayOf(const EdgePoint& e) const {
    const Eigen::Vector2d xn = cam->pixelToNormalized(e.pos_undist_px.cast<double>());
    return {xn.x(), xn.y(), 1.0};
  }

  // Plane fit, back-projection, curve fit and the shape tests of a fragment whose points
  // and samples are set. Returns false (and counts why) if it is not a wire-like curve.
  bool build(Fragment* f, bool count) {
    const WireParams& p = params;
    const bool vertical = in->gravity_known;
    // A few hundred samples pin a plane down; longer chains are strided (their depths are
    // correlated along the chain anyway, so the inflation shrinks with the stride).
    const size_t ns = f->samples.size();
    const size_t stride = (ns + kMaxFitSamples - 1) / kMaxFitSamples;
    const std::vector<DepthSample>* fit_samples = &f->samples;
    if (stride > 1) {
      sub_samples.clear();
      for (size_t i = 0; i < ns; i += stride) sub_samples.push_back(f->samples[i]);
      fit_samples = &sub_samples;
    }
    const double inflation = std::max(1.0, p.depth_correlation_points / stride);
    if (!fitPlaneInverseDepth(*fit_samples, vertical ? &up_cam : nullptr, p.outlier_sigma,
                              inflation, &f->plane) ||
        f->plane.inliers < p.min_inlier_fraction * f->plane.used ||
        f->plane.residual_scale > p.max_residual_scale) {
      if (count) ++stats->rejected_shape;
      return false;
    }
    // Outliers (all samples, same threshold as the fit) are not part of the wire; every
    // other chain point gets the fitted depth.
    const double thr = p.outlier_sigma * std::max(1.0, f->plane.residual_scale);
    outliers.clear();
    for (size_t i = 0; i < ns; ++i) {
      const DepthSample& d = f->samples[i];
      if (std::abs(d.rho - f->plane.rho(d.ray)) > thr * d.sigma) {
        outliers.push_back(f->sample_points[i]);
        point_flag[f->sample_points[i]] = 1;
      }
    }
    f->pts_point.clear();
    for (int pid : f->points)
      if (!point_flag[pid]) f->pts_point.push_back(pid);
    for (int pid : outliers) point_flag[pid] = 0;
    // Shape tests on a strided subset of the chain points, back-projected with the fitted
    // depth (chains are dense, ~1 point per pixel: a subset pins the curve down as well).
    const Eigen::Isometry3d& T = in->T_odom_cam;
    const size_t np = f->pts_point.size();
    const size_t cstride = (np + kMaxCurvePoints - 1) / kMaxCurvePoints;
    curve_pts.clear();
    depth.clear();
    size_t i_near = 0;  // subset point nearest the median depth
    for (size_t i = 0; i < np; i += cstride) {
      const Eigen::Vector3d ray = rayOf(edges->points[f->pts_point[i]]);
      const double rho = f->plane.rho(ray);
      if (!(rho > 0.0)) continue;
      const double z = 1.0 / rho;
      if (z < 0.5 * p.min_depth_m || z > 2.0 * p.max_depth_m) continue;
      curve_pts.push_back(T * (ray * z));
      depth.push_back(z);
    }
    if (static_cast<int>(curve_pts.size()) < p.min_fit_points) {
      if (count) ++stats->rejected_shape;
      return false;
    }
    {
      // Median depth and the relative depth sigma there.
      std::vector<double> tmp = depth;
      f->range_m = medianOf(tmp);
      for (size_t i = 0; i < depth.size(); ++i)
        if (std::abs(depth[i] - f->range_m) < std::abs(depth[i_near] - f->range_m)) i_near = i;
      const Eigen::Vector3d p_cam = T.inverse() * curve_pts[i_near];
      const Eigen::Vector3d ray = p_cam / p_cam.z();
      f->rel_sigma = f->plane.sigma(ray) / std::max(1e-9, f->plane.rho(ray));
    }
    if (in->gravity_known && in->metric_scale) {
      double max_h = -1e300;
      for (const auto& q : curve_pts) max_h = std::max(max_h, q.z() - ground_z);
      if (max_h < p.min_height_above_ground_m) {
        if (count) ++stats->rejected_ground;
        f->ground = true;
        return false;
      }
    }
    wbuf.assign(curve_pts.size(), 1.0);
    if (principalSlope(curve_pts, wbuf, R_odom_model_now) > p.max_slope_deg * M_PI / 180.0) {
      if (count) ++stats->rejected_vertical;
      return false;
    }
    double rms_z = 0.0, rms_lat = 0.0;
    if (!fitWireCurve(curve_pts, wbuf, R_odom_model_now, &f->curve, &rms_z, &rms_lat) ||
        f->curve.length() < p.min_length_m) {
      if (count) ++stats->rejected_shape;
      return false;
    }
    const double tol = p.max_curve_rms_m + p.max_curve_rms_rel * f->range_m;
    if (rms_z > tol || rms_lat > tol || f->curve.z_poly[2] < p.min_sag_curvature ||
        f->curve.z_poly[2] > p.max_sag_curvature) {
      if (count) ++stats->rejected_shape;
      return false;
    }
    f->has_depth = true;
    makeView(f, f->pts_point);
    return true;
  }

  // The view of a fragment: rays (triangulation) and image samples (image gate).
  void makeView(Fragment* f, const std::vector<int>& ids) const {
    f->rays.stamp = in->stamp_s;
    f->rays.center_odom = in->T_odom_cam.translation();
    f->rays.dirs_odom.clear();
    f->rays.ridge_odom.clear();
    f->img_px.clear();
    f->img_tan.clear();
    if (ids.empty()) return;
    const Eigen::Matrix3d R = in->T_odom_cam.linear();
    const size_t nr = std::min(ids.size(), kRaysPerView);
    for (size_t k = 0; k < nr; ++k) {
      const EdgePoint& e = edges->points[ids[(k * (ids.size() - 1)) / std::max<size_t>(1, nr - 1)]];
      const Eigen::Vector3d r = rayOf(e);
      const double rn = r.norm();
      f->rays.dirs_odom.push_back(R * (r / rn));
      // Ray change per pixel along the unit gradient (ridge offset model of the triangulation);
      // none for a thin line's centre point, which lies on the centre line itself.
      const float gn = e.centre_line ? 0.f : e.grad.norm();
      const Eigen::Vector3d g =
          gn > 0.f ? Eigen::Vector3d(e.grad.x() / (gn * cam->fx), e.grad.y() / (gn * cam->fy), 0.0)
                   : Eigen::Vector3d::Zero();
      f->rays.ridge_odom.push_back(R * (g / rn));
    }
    const size_t ng = std::min(ids.size(), kGatePoints);
    for (size_t k = 0; k < ng; ++k) {
      const EdgePoint& e = edges->points[ids[(k * (ids.size() - 1)) / std::max<size_t>(1, ng - 1)]];
      f->img_px.push_back(e.pos_undist_px);
      const float gn = e.grad.norm();
      f->img_tan.push_back(gn > 0.f ? Eigen::Vector2f(-e.grad.y() / gn, e.grad.x() / gn)
                                    : Eigen::Vector2f(1.f, 0.f));
    }
  }

  // Image polylines (ideal px) a chain is compared with; ok=false marks breaks.
  struct Polyline {
    // Segments between consecutive valid points, in order: start, direction, squared length.
    std::vector<Eigen::Vector2f> seg_a, seg_d;
    std::vector<float> seg_l2;
    Eigen::Vector2f last{0.f, 0.f};  // the point added last, and whether it was valid
    bool last_ok = false;
    float xmin = 1e30f, xmax = -1e30f, ymin = 1e30f, ymax = -1e30f;
    void add(const Eigen::Vector2f& q, bool valid) {
      if (valid && last_ok) {
        seg_a.push_back(last);
        seg_d.push_back(q - last);
        seg_l2.push_back(seg_d.back().squaredNorm());
      }
      last = q;
      last_ok = valid;
      if (!valid) return;
      xmin = std::min(xmin, q.x());
      xmax = std::max(xmax, q.x());
      ymin = std::min(ymin, q.y());
      ymax = std::max(ymax, q.y());
    }
    // Lowers *best_sq (px^2) to the squared distance of q to the nearest segment where that
    // is nearer, and then sets *dir (if given) to that segment's unit direction.
    void nearest(const Eigen::Vector2f& q, float* best_sq, Eigen::Vector2f* dir) const {
      for (size_t i = 0; i < seg_l2.size(); ++i) {
        const Eigen::Vector2f& a = seg_a[i];
        const Eigen::Vector2f& d = seg_d[i];
        const float l2 = seg_l2[i];
        const float u = l2 > 0.f ? std::min(1.f, std::max(0.f, (q - a).dot(d) / l2)) : 0.f;
        const float dd = (a + u * d - q).squaredNorm();
        if (dd < *best_sq) {
          *best_sq = dd;
          if (dir && l2 > 0.f) *dir = d / std::sqrt(l2);
        }
      }
    }
  };

  // Projection of odom points (or directions at infinity if `at_infinity`) into the image.
  void projectInto(const std::vector<Eigen::Vector3d>& p_odom, bool at_infinity,
                   Polyline* pl) const {
    const Eigen::Isometry3d T_cam_odom = in->T_odom_cam.inverse();
    for (const auto& q : p_odom) {
      const Eigen::Vector3d pc =
          at_infinity ? Eigen::Vector3d(T_cam_odom.linear() * q) : T_cam_odom * q;
      Eigen::Vector2d px;
      const bool v = pc.z() > (at_infinity ? 1e-3 : 0.2) && cam->project(pc, &px);
      pl->add(v ? Eigen::Vector2f(px.cast<float>()) : Eigen::Vector2f(0.f, 0.f), v);
    }
  }

  // Median image distance (px) of a fragment's points to a set of polylines; +inf if the
  // directions disagree (< 70 % aligned within assoc_max_angle_deg), and +inf as soon as the
  // median is certain to exceed reject_above_px (the callers only use smaller values: the
  // early exits change no decision).
  double polylineGate(const std::vector<Polyline>& lines, const Fragment& f, double gate_px,
                      double reject_above_px) const {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    if (f.img_px.empty() || lines.empty()) return kInf;
    const float g = static_cast<float>(3.0 * gate_px);
    const size_t n = f.img_px.size();
    // medianOf takes element n/2 of the sorted distances: it exceeds the bound once
    // n - n/2 of them do. Alignment fails once more than 30 % of the points are not aligned.
    const size_t max_above = n - n / 2;
    const double min_aligned = 0.7 * n;
    size_t above = 0, not_aligned = 0;
    std::vector<double> dist;
    dist.reserve(n);
    const float cmin = static_cast<float>(cosDeg(params.assoc_max_angle_deg));
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector2f& q = f.img_px[k];
      float best = 1e30f;
      Eigen::Vector2f best_dir(1.f, 0.f);
      for (const Polyline& pl : lines) {
        if (q.x() < pl.xmin - g || q.x() > pl.xmax + g || q.y() < pl.ymin - g ||
            q.y() > pl.ymax + g)
          continue;
        pl.nearest(q, &best, &best_dir);
      }
      const double dk = best < 1e29f ? std::sqrt(best) : 1e9;
      dist.push_back(dk);
      if (!(best < 1e29f && std::abs(best_dir.dot(f.img_tan[k])) >= cmin)) ++not_aligned;
      if (dk > reject_above_px) ++above;
      if (above >= max_above || static_cast<double>(n - not_aligned) < min_aligned) return kInf;
    }
    return medianOf(dist);
  }

  // The track's curve (extended by 1 m at both ends) projected into the current image.
  void trackPolyline(const Track& t, std::vector<Polyline>* out) const {
    std::vector<Eigen::Vector3d> pts;
    const double s0 = t.curve.s_min - 1.0, s1 = t.curve.s_max + 1.0;
    for (int i = 0; i < kProjSamples; ++i)
      pts.push_back(t.curve.pointOdom(s0 + (s1 - s0) * i / (kProjSamples - 1)));
    out->assign(1, Polyline());
    projectInto(pts, false, &(*out)[0]);
  }

  double imageGate(const Track& t, const Fragment& f, double reject_above_px) const {
    std::vector<Polyline> pl;
    trackPolyline(t, &pl);
    return polylineGate(pl, f, params.track_gate_px, reject_above_px);
  }

  // Background edges across the chain: a wire has what lies around it in the image far
  // behind it; a facade/window/kerb line has its surface's texture at the same depth.
  // Run once per merged wire (its ridge edges share one neighbourhood); the scan skips all
  // candidate chains, the wire's own included.
  template <class RhoFn>
  void isolationScan(const std::vector<int>& ids, RhoFn rho_wire, int* behind, int* same) const {
    const WireParams& p = params;
    const EdgeMap& m = *edges;
    if (m.index.size() != static_cast<size_t>(m.width) * m.height || m.width <= 0) return;
    const int step = std::max<int>(std::max(1, p.isolation_sample_step),
                                   static_cast<int>(ids.size() / kMaxIsolationScans));
    for (size_t k = 0; k < ids.size(); k += step) {
      const EdgePoint& e = m.points[ids[k]];
      if (!(e.grad_norm > 0.f)) continue;
      const Eigen::Vector2f nrm = e.grad / e.grad_norm;
      const double rho_w = rho_wire(e);
      if (!(rho_w > 0.0)) continue;
      for (int sgn = -1; sgn <= 1; sgn += 2) {
        for (int d = p.isolation_exclude_px + 1; d <= p.isolation_search_px; ++d) {
          const float xf = e.pos_px.x() + sgn * d * nrm.x() + 0.5f;
          const float yf = e.pos_px.y() + sgn * d * nrm.y() + 0.5f;
          if (xf < 0.f || yf < 0.f) break;  // left the image
          const int id = m.at(static_cast<int>(xf), static_cast<int>(yf));
          if (id < 0 || id >= static_cast<int>(m.points.size())) continue;
          const EdgePoint& q = m.points[id];
          if (q.label != kLabelEdge) continue;
          double rho_q, sig_q;
          if (!usableDepth(q, p.neighbour_max_rel_sigma, &rho_q, &sig_q)) continue;
          if (rho_q < (1.0 - p.isolation_behind_ratio) * rho_w)
            ++*behind;
          else if (std::abs(rho_q - rho_w) < p.same_surface_ratio * rho_w)
            ++*same;
          break;  // first informative neighbour on this side
        }
      }
    }
  }
  void isolation(Fragment* f) {
    isolationScan(
        f->pts_point, [&](const EdgePoint& e) { return f->plane.rho(rayOf(e)); }, &f->behind,
        &f->same);
  }
  // Inverse depth (1/m, optical axis) where the ray of e meets the vertical plane of c.
  double rhoOnCurve(const WireCurve& c, const EdgePoint& e) const {
    const Eigen::Vector3d r_cam = rayOf(e);  // z = 1
    const Eigen::Vector3d r_m = c.R_odom_model.transpose() * (in->T_odom_cam.linear() * r_cam);
    const Eigen::Vector3d c_m = c.toModel(in->T_odom_cam.translation());
    const Eigen::Vector2d nrm(-c.dir_xy.y(), c.dir_xy.x());
    const double den = nrm.dot(r_m.head<2>());
    if (std::abs(den) < 1e-6) return -1.0;
    const double z = nrm.dot(c.origin_xy - c_m.head<2>()) / den;  // depth along the optical axis
    return z > 0.0 ? 1.0 / z : -1.0;
  }

  // Normalised distance of curve b's samples to curve a (median; > 1 = outside the gate).
  // The gate is anisotropic: depth errors are along the viewing ray, which for a point at
  // height dz above the camera has a vertical part of only ~dz / range.
  double gateDistance(const WireCurve& a, const WireCurve& b, double abs_m, double rel,
                      double extend_m) const {
    std::vector<Eigen::Vector3d> s;
    b.sample(kGateSamples, &s);
    const Eigen::Vector3d c = in->T_odom_cam.translation();
    const Eigen::Vector3d up = R_odom_model_now.col(2);
    std::vector<double> d;
    d.reserve(s.size());
    for (const auto& q : s) {
      double lat, dz;
      const double sp = a.project(q, &lat, &dz);
      const double over = std::max(0.0, std::max(a.s_min - extend_m - sp, sp - a.s_max - extend_m));
      const double range = (q - c).norm();
      const double tl = abs_m + rel * range;
      const double tz = abs_m + rel * std::abs((q - c).dot(up));
      d.push_back(std::sqrt((lat / tl) * (lat / tl) + (dz / tz) * (dz / tz)) + over / abs_m);
    }
    return medianOf(d);
  }

  static double directionCos(const WireCurve& a, const WireCurve& b) {
    return std::abs(a.directionOdom().dot(b.directionOdom()));
  }

  void buildFragments(std::vector<Fragment>* frags, std::vector<Fragment>* loose) {
    const WireParams& p = params;
    EdgeMap& m = *edges;
    // Group candidate points by chain in one pass (chains are few, points many).
    std::vector<Fragment> chains;
    chain_slot.clear();
    point_flag.assign(m.points.size(), 0);
    for (int i = 0; i < static_cast<int>(m.points.size()); ++i) {
      EdgePoint& e = m.points[i];
      if (e.label == kLabelWire) e.label = kLabelWireCandidate;  // recomputed every frame
      if (e.filtered || e.chain < 0) continue;
      bool c = e.label == kLabelWireCandidate;
      if (!c && e.chain < static_cast<int>(m.chains.size())) c = m.chains[e.chain].wire_candidate;
      if (!c) continue;
      // Chains joined end to end by the 2D label (one wire broken in the image) make one
      // fragment.
      const bool joined =
          e.chain < static_cast<int>(m.chains.size()) && m.chains[e.chain].wire_group >= 0;
      const int key = joined ? m.chains[e.chain].wire_group : e.chain;
      if (key >= static_cast<int>(chain_slot.size())) chain_slot.resize(key + 1, -1);
      int& slot = chain_slot[key];
      if (slot < 0) {
        slot = static_cast<int>(chains.size());
        chains.emplace_back();
        chains.back().joined = joined;
        if (e.chain < static_cast<int>(m.chains.size())) {
          const size_t np = static_cast<size_t>(std::max(0, m.chains[e.chain].num_points));
          chains.back().points.reserve(np);
          chains.back().samples.reserve(np);
          chains.back().sample_points.reserve(np);
        }
      }
      Fragment& f = chains[slot];
      f.points.push_back(i);
      double rho, sig;
      if (usableDepth(e, p.max_rel_inv_depth_sigma, &rho, &sig)) {
        DepthSample s;
        s.ray = rayOf(e);
        s.rho = rho;
        s.sigma = sig;
        f.samples.push_back(s);
        f.sample_points.push_back(i);
      }
    }
    // A joined fragment's points come chain by chain in id order: order them along the wire
    // (the image axis it extends most along), as a single chain's are, for its image ends.
    for (Fragment& f : chains) {
      if (!f.joined || f.points.size() < 2) continue;
      float x0 = 1e30f, x1 = -1e30f, y0 = 1e30f, y1 = -1e30f;
      for (int pid : f.points) {
        const Eigen::Vector2f& q = m.points[pid].pos_undist_px;
        x0 = std::min(x0, q.x()), x1 = std::max(x1, q.x());
        y0 = std::min(y0, q.y()), y1 = std::max(y1, q.y());
      }
      const int ax = x1 - x0 >= y1 - y0 ? 0 : 1;
      std::stable_sort(f.points.begin(), f.points.end(), [&](int a, int b) {
        return m.points[a].pos_undist_px[ax] < m.points[b].pos_undist_px[ax];
      });
    }
    stats->candidate_chains = static_cast<int>(chains.size());
    dbg.clear();
    for (Fragment& f : chains) {
      ChainDbg d{m.points[f.points[0]].chain,
                 0,
                 static_cast<int>(f.points.size()),
                 static_cast<int>(f.samples.size()),
                 0,
                 0.0,
                 0.0};
      if (dump) {
        std::vector<double> r, rs;
        for (int pid : f.points) {
          const EdgePoint& e = m.points[pid];
          if (e.matches >= p.min_matches) ++d.nmatch;
          if (std::isfinite(e.inv_depth) && e.inv_depth > 0 && e.matches >= 1) {
            r.push_back(e.inv_depth * in->inv_depth_scale);
            rs.push_back(e.inv_depth_sigma / e.inv_depth);
          }
        }
        d.rho_med = medianOf(r);
        d.rel_med = medianOf(rs);
      }
      const int rs0 = stats->rejected_shape, rg0 = stats->rejected_ground,
                rv0 = stats->rejected_vertical;
      const bool enough = static_cast<int>(f.samples.size()) >= p.min_fit_points;
      const bool ok = enough && build(&f, true);
      d.status = ok                               ? 0
                 : !enough                        ? 4
                 : stats->rejected_ground > rg0   ? 2
                 : stats->rejected_vertical > rv0 ? 3
                 : stats->rejected_shape > rs0    ? 1
                                                  : 5;
      dbg.push_back(d);
      if (ok) {
        ++stats->fitted_chains;
        frags->push_back(std::move(f));
      } else if (!f.ground && static_cast<int>(f.points.size()) >= p.min_chain_points) {
        // No usable 3D fit: may still be a known wire, recognised in the image. (A chain
        // whose depths put it on the ground is a ground line, not a chain without depth.)
        f.has_depth = false;
        makeView(&f, f.points);
        loose->push_back(std::move(f));
      }
    }
  }

  // Agglomerative merging of fragments of the same wire (the ridge's two edges, pieces
  // broken by occlusion or low contrast): any compatible pair is merged, verified by a
  // joint refit, until no pair is left. Fragments per frame are few (< ~20).
  void mergeFragments(std::vector<Fragment>* frags) {
    const WireParams& p = params;
    std::vector<Fragment>& g = *frags;
    std::sort(g.begin(), g.end(), [](const Fragment& a, const Fragment& b) {
      return a.points.size() > b.points.size();
    });
    const double cmin = cosDeg(p.merge_max_angle_deg);
    bool changed = true;
    while (changed) {
      changed = false;
      for (size_t i = 0; i < g.size() && !changed; ++i) {
        for (size_t j = i + 1; j < g.size() && !changed; ++j) {
          if (directionCos(g[i].curve, g[j].curve) < cmin) continue;
          // The smaller fragment is the probe: its samples must lie on the larger's curve.
          const bool i_big = g[i].points.size() >= g[j].points.size();
          const Fragment& big = i_big ? g[i] : g[j];
          const Fragment& small = i_big ? g[j] : g[i];
          if (gateDistance(big.curve, small.curve, p.merge_dist_abs_m, p.merge_dist_rel,
                           p.merge_max_gap_m) > 1.0)
            continue;
          Fragment u;
          u.points = g[i].points;
          u.points.insert(u.points.end(), g[j].points.begin(), g[j].points.end());
          u.samples = g[i].samples;
          u.samples.insert(u.samples.end(), g[j].samples.begin(), g[j].samples.end());
          u.sample_points = g[i].sample_points;
          u.sample_points.insert(u.sample_points.end(), g[j].sample_points.begin(),
                                 g[j].sample_points.end());
          if (!build(&u, false)) continue;
          g[i] = std::move(u);
          g.erase(g.begin() + j);
          changed = true;
        }
      }
    }
  }

  void refitTrack(Track* t, double stamp) {
    std::vector<Eigen::Vector3d> pts;
    std::vector<double> w;
    for (const ObsRecord& r : t->obs) {
      const double a = std::exp(-(stamp - r.stamp) / params.track_memory_s);
      const double wi = a * r.weight / r.samples.size();
      for (const auto& q : r.samples) {
        pts.push_back(q);
        w.push_back(wi);
      }
    }
    // Extent: samples that still carry weight (old far-away views fade out).
    double wmax = 0.0;
    for (double x : w) wmax = std::max(wmax, x);
    for (double& x : w)
      if (x < 0.01 * wmax) x = 0.0;
    WireCurve c;
    if (fitWireCurve(pts, w, t->R_odom_model, &c, nullptr, nullptr)) t->curve_depth = c;
  }

  // Multi-view refinement of a track from the rays of its recent views. The per-point depth
  // estimate is the prior while it is recent; otherwise only a weak pull to the last
  // solution. An update turning the wire by more than 25 deg is refused (mis-association).
  void triangulateTrack(Track* t, double stamp) {
    const WireParams& p = params;
    while (!t->views.empty() && stamp - t->views.front().stamp > p.ray_window_s)
      t->views.pop_front();
    const bool depth_recent = !t->obs.empty() && stamp - t->obs.back().stamp < p.ray_window_s;
    if (!t->triangulated) t->curve = t->curve_depth;
    if (!p.triangulate || t->views.size() < 2) {
      if (depth_recent) t->curve = t->curve_depth;
      return;
    }
    // Parallax grows slowly: re-solve when the camera moved kRetriangulateM since the last
    // attempt, accepted or refused (a refused solution only changes as the parallax grows).
    const Eigen::Vector3d c_now = in->T_odom_cam.translation();
    if (t->tri_attempted && (c_now - t->last_tri_center).norm() < kRetriangulateM) return;
    if ((t->views.back().center_odom - t->views.front().center_odom).norm() <
        kTentativeMinBaselineM)
      return;  // not enough parallax yet: keep the per-point-depth estimate
    t->tri_attempted = true;
    t->last_tri_center = c_now;
    std::vector<const RayBundle*> sel;
    const size_t n = t->views.size(), m = std::min<size_t>(n, std::max(2, p.ray_views));
    for (size_t k = 0; k < m; ++k) sel.push_back(&t->views[(k * (n - 1)) / (m - 1)]);
    const double range = std::max(0.5, t->range_m);
    const WireCurve& prior = depth_recent ? t->curve_depth : t->curve;
    const double prior_sd = depth_recent ? p.depth_prior_rel * range + 0.05 : 0.5 * range + 0.5;
    WireCurve c;
    double sigma_d = 0.0, chi2 = 0.0;
    if (!triangulateWireCurve(sel, t->curve, prior, p.ray_angle_sigma_rad, prior_sd, 0.3, &c,
                              &sigma_d, &chi2))
      return;
    // Refuse solutions that are not a plausible wire (mixed-up rays): poor fit, too short,
    // arched, or turning the wire.
    if (chi2 > kTentativeMaxChi2 || c.length() < p.min_length_m ||
        c.z_poly[2] < p.min_sag_curvature || c.z_poly[2] > p.max_sag_curvature)
      return;
    // (Also the first solution against the per-point-depth fit: a triangulation that turns
    // the wire is most often a degenerate one, e.g. a line near the camera's own height
    // stretched into a long oblique line that reaches into the corridor.)
    if (directionCos(c, t->curve) < cosDeg(25.0)) return;
    // With a recent per-point depth estimate the rays must add information (cut its
    // sigma to 30 %) and may not move the wire beyond 3 prior sigmas; without, a jump beyond
    // 3 x (sigma + 10 % of the range) from the last solution is a mix-up.
    const Eigen::Vector3d c_mid = c.pointOdom(0.5 * (c.s_min + c.s_max));
    if (depth_recent) {
      if (sigma_d > 0.3 * prior_sd || prior.distance(c_mid, p.merge_max_gap_m) > 3.0 * prior_sd)
        return;
    } else if (t->triangulated &&
               t->curve.distance(c_mid, p.merge_max_gap_m) > 3.0 * (t->sigma_d + 0.1 * range)) {
      return;
    }
    t->curve = c;
    t->triangulated = true;
    t->sigma_d = sigma_d;
    if (!depth_recent) t->curve_depth = c;
  }

  void addObservation(Track* t, const Fragment& f, double stamp) {
    if (f.has_depth) {
      ObsRecord r;
      r.stamp = stamp;
      // Lateral position uncertainty ~ range x relative depth sigma (+ 1 cm floor).
      const double sl = f.range_m * f.rel_sigma + 0.01;
      r.weight = 1.0 / (sl * sl);
      f.curve.sample(kObsSamples, &r.samples);
      t->obs.push_back(std::move(r));
      while (static_cast<int>(t->obs.size()) > params.track_max_observations) t->obs.pop_front();
      refitTrack(t, stamp);
      t->iso_behind = kIsolationDecay * t->iso_behind + f.behind;
      t->iso_same = kIsolationDecay * t->iso_same + f.same;
      t->rel_sigma = f.rel_sigma;
      t->range_m = f.range_m;
    } else {
      t->range_m = (t->curve.pointOdom(0.5 * (t->curve.s_min + t->curve.s_max)) -
                    in->T_odom_cam.translation())
                       .norm();
    }
    if (!f.rays.dirs_odom.empty()) {
      // Several chains of one wire in one frame (ridge edges) make one view.
      if (!t->views.empty() && t->views.back().stamp == stamp) {
        RayBundle& v = t->views.back();
        v.dirs_odom.insert(v.dirs_odom.end(), f.rays.dirs_odom.begin(), f.rays.dirs_odom.end());
        v.ridge_odom.insert(v.ridge_odom.end(), f.rays.ridge_odom.begin(), f.rays.ridge_odom.end());
      } else
        t->views.push_back(f.rays);
    }
    if (!f.has_depth) t->frame_loose.push_back(&f);
    t->last_seen = stamp;
    if (!t->observed_now) t->hits |= 1u;
    t->observed_now = true;
    const std::vector<int>& pts = f.has_depth ? f.pts_point : f.points;
    t->frame_points.insert(t->frame_points.end(), pts.begin(), pts.end());
  }

  // Depth-independent plausibility of a fragment for a track: the track's range where the
  // fragment is seen agrees within a factor (per-point depths can be biased by tens of %).
  bool depthCompatible(const Track& t, const Fragment& f) const {
    const Eigen::Vector3d c = in->T_odom_cam.translation();
    const double rt = (t.curve.pointOdom(0.5 * (t.curve.s_min + t.curve.s_max)) - c).norm();
    const double rf = (f.curve.pointOdom(0.5 * (f.curve.s_min + f.curve.s_max)) - c).norm();
    return rf < 1.7 * rt && rt < 1.7 * rf;
  }

  void associate(const std::vector<Fragment>& obs, const std::vector<Fragment>& loose,
                 double stamp) {
    const WireParams& p = params;
    const double cmin = cosDeg(p.assoc_max_angle_deg);
    const size_t n_before = tracks.size();
    for (const Fragment& f : obs) {
      int best = -1;
      double best_d = 1.0;
      for (size_t k = 0; k < tracks.size(); ++k) {
        if (directionCos(tracks[k].curve, f.curve) < cmin) continue;
        const double d = gateDistance(tracks[k].curve, f.curve, p.assoc_dist_abs_m,
                                      p.assoc_dist_rel, p.merge_max_gap_m);
        if (d <= best_d) {
          best_d = d;
          best = static_cast<int>(k);
        }
      }
      if (best < 0) {
        // Second chance in the image: same place as a known wire's projection.
        double best_px = p.track_gate_px;
        for (size_t k = 0; k < n_before; ++k) {
          if (!depthCompatible(tracks[k], f)) continue;
          const double g = imageGate(tracks[k], f, best_px);
          if (g <= best_px) {
            best_px = g;
            best = static_cast<int>(k);
          }
        }
      }
      if (best < 0) {
        if (tracks.size() >= kMaxTracks) {
          // Drop the longest-unseen track to make room.
          auto it = std::min_element(
              tracks.begin(), tracks.end(),
              [](const Track& a, const Track& b) { return a.last_seen < b.last_seen; });
          tracks.erase(it);
        }
        Track t;
        t.id = next_id++;
        t.R_odom_model = R_odom_model_now;
        t.curve = t.curve_depth = f.curve;
        t.range_m = f.range_m;
        tracks.push_back(std::move(t));
        best = static_cast<int>(tracks.size()) - 1;
      }
      addObservation(&tracks[best], f, stamp);
    }
    // Chains without a depth fit continue existing tracks; the rest may start tentatives.
    std::vector<std::vector<Polyline>> proj(tracks.size());
    for (size_t k = 0; k < tracks.size(); ++k) trackPolyline(tracks[k], &proj[k]);
    loose_used.assign(loose.size(), 0);
    for (size_t i = 0; i < loose.size(); ++i) {
      int best = -1;
      double best_px = p.track_gate_px;
      for (size_t k = 0; k < tracks.size(); ++k) {
        const double g = polylineGate(proj[k], loose[i], p.track_gate_px, best_px);
        if (g <= best_px) {
          best_px = g;
          best = static_cast<int>(k);
        }
      }
      if (best >= 0) {
        addObservation(&tracks[best], loose[i], stamp);
        loose_used[i] = 1;
        ++stats->image_associations;
      }
    }
    for (Track& t : tracks) {
      if (!t.observed_now) continue;
      triangulateTrack(&t, stamp);
      if (!t.triangulated) continue;
      for (const Fragment* f : t.frame_loose) {
        int behind = 0, same = 0;
        const WireCurve& c = t.curve;
        isolationScan(
            f->points, [&](const EdgePoint& e) { return rhoOnCurve(c, e); }, &behind, &same);
        t.iso_behind = kIsolationDecay * t.iso_behind + behind;
        t.iso_same = kIsolationDecay * t.iso_same + same;
      }
    }
  }

  // --- Tentative wires: candidate chains followed in the image without any depth, until
  // their rays from several views triangulate (parallax) into a hanging wire.
  static bool startsTentative(const Fragment& f) {
    if (f.img_px.size() < 2) return false;
    const Eigen::Vector2f d = f.img_px.back() - f.img_px.front();
    // Long enough, and near-horizontal: a wire crossing the path ahead at head or torso
    // height is (its vanishing point lies on the horizon far to the side).
    return d.norm() >= kTentativeMinLengthPx &&
           std::abs(d.y()) <= kTentativeMaxSlope * std::abs(d.x());
  }

  void associateTentatives(const std::vector<Fragment>& loose, double stamp) {
    const WireParams& p = params;
    std::vector<std::vector<Polyline>> pred(tentatives.size());
    for (size_t k = 0; k < tentatives.size(); ++k) {
      for (const auto& dirs : tentatives[k].last_dirs) {
        pred[k].emplace_back();
        projectInto(dirs, true, &pred[k].back());  // rotation-compensated; parallax is small
      }
      tentatives[k].frame_chains.clear();
    }
    // Tentatives started in this frame take part too (their prediction is the starting
    // chain itself): the two edges of one ridge must start one tentative, not two, or its
    // views would alternate between the edges (a 1-3 px bias that swamps the parallax).
    for (size_t i = 0; i < loose.size(); ++i) {
      if (loose_used[i]) continue;
      int best = -1;
      double best_px = 1e30;
      for (size_t k = 0; k < tentatives.size(); ++k) {
        const double gate =
            p.track_gate_px + kTentativeGateGrowthPxps * (stamp - tentatives[k].last_stamp);
        const double g = polylineGate(pred[k], loose[i], gate, std::min(best_px, gate));
        if (g <= std::min(best_px, gate)) {
          best_px = g;
          best = static_cast<int>(k);
        }
      }
      if (best < 0 && startsTentative(loose[i]) && tentatives.size() < kMaxTentatives) {
        Tentative t;
        t.first_stamp = t.last_stamp = stamp;
        tentatives.push_back(std::move(t));
        pred.emplace_back(1);
        projectInto(loose[i].rays.dirs_odom, true, &pred.back()[0]);
        best = static_cast<int>(tentatives.size()) - 1;
      }
      if (best >= 0) tentatives[best].frame_chains.push_back(&loose[i]);
    }
    for (Tentative& t : tentatives) {
      t.hits <<= 1;
      if (t.frame_chains.empty()) continue;
      RayBundle v;
      v.stamp = stamp;
      v.center_odom = in->T_odom_cam.translation();
      t.last_dirs.clear();
      for (const Fragment* f : t.frame_chains) {
        v.dirs_odom.insert(v.dirs_odom.end(), f->rays.dirs_odom.begin(), f->rays.dirs_odom.end());
        v.ridge_odom.insert(v.ridge_odom.end(), f->rays.ridge_odom.begin(),
                            f->rays.ridge_odom.end());
        t.last_dirs.push_back(f->rays.dirs_odom);
      }
      t.views.push_back(std::move(v));
      while (!t.views.empty() && stamp - t.views.front().stamp > p.ray_window_s)
        t.views.pop_front();
      t.last_stamp = stamp;
      t.hits |= 1u;
    }
  }

  // Tries to triangulate tentatives with enough views and baseline; a success becomes a
  // track (or joins the track of the same wire).
  void promoteTentatives(double stamp) {
    const WireParams& p = params;
    if (!p.triangulate) return;
    int attempts = 0;
    for (size_t k = 0; k < tentatives.size() && attempts < kMaxAttemptsPerFrame;) {
      Tentative& t = tentatives[k];
      const bool ready = !t.frame_chains.empty() && t.views.size() >= kTentativeMinViews &&
                         stamp >= t.next_attempt &&
                         (t.views.back().center_odom - t.views.front().center_odom).norm() >=
                             kTentativeMinBaselineM;
      if (!ready) {
        ++k;
        continue;
      }
      ++attempts;
      WireCurve c;
      if (!triangulateTentative(t, &c)) {
        t.next_attempt = stamp + kTentativeRetryS;
        ++k;
        continue;
      }
      // The same wire may already be tracked (from per-point depths, possibly biased): join
      // it if the curves agree in 3D or the track projects onto the tentative's chains.
      int same = -1;
      for (size_t j = 0; j < tracks.size() && same < 0; ++j) {
        if (directionCos(tracks[j].curve, c) < cosDeg(p.assoc_max_angle_deg)) continue;
        if (gateDistance(tracks[j].curve, c, p.assoc_dist_abs_m, p.assoc_dist_rel,
                         p.merge_max_gap_m) <= 1.0) {
          same = static_cast<int>(j);
          break;
        }
        for (const Fragment* f : t.frame_chains)
          if (imageGate(tracks[j], *f, p.track_gate_px) <= p.track_gate_px)
            same = static_cast<int>(j);
      }
      Track* tr;
      if (same >= 0) {
        tr = &tracks[same];
        if (tr->observed_now) {  // already updated this frame: nothing to add
          tentatives.erase(tentatives.begin() + k);
          continue;
        }
      } else {
        if (tracks.size() >= kMaxTracks) {
          auto it = std::min_element(
              tracks.begin(), tracks.end(),
              [](const Track& a, const Track& b) { return a.last_seen < b.last_seen; });
          tracks.erase(it);
        }
        tracks.emplace_back();
        tr = &tracks.back();
        tr->id = next_id++;
        tr->R_odom_model = c.R_odom_model;
        tr->curve = tr->curve_depth = c;
        tr->triangulated = tr->tri_attempted = true;
        tr->last_tri_center = in->T_odom_cam.translation();
        tr->views = t.views;
        tr->hits = t.hits;
        tr->range_m =
            (c.pointOdom(0.5 * (c.s_min + c.s_max)) - in->T_odom_cam.translation()).norm();
        ++stats->promoted;
      }
      tr->last_seen = stamp;
      tr->observed_now = true;
      tr->hits |= 1u;
      for (const Fragment* f : t.frame_chains) {
        tr->frame_points.insert(tr->frame_points.end(), f->points.begin(), f->points.end());
        int behind = 0, same_n = 0;
        const WireCurve& cc = tr->curve;
        isolationScan(
            f->points, [&](const EdgePoint& e) { return rhoOnCurve(cc, e); }, &behind, &same_n);
        tr->iso_behind = kIsolationDecay * tr->iso_behind + behind;
        tr->iso_same = kIsolationDecay * tr->iso_same + same_n;
      }
      tentatives.erase(tentatives.begin() + k);
    }
    // Forget tentatives not seen for a while or that never triangulate.
    tentatives.erase(std::remove_if(tentatives.begin(), tentatives.end(),
                                    [&](const Tentative& t) {
                                      return stamp - t.last_stamp > kTentativeTimeoutS ||
                                             stamp - t.first_stamp > kTentativeMaxAgeS;
                                    }),
                     tentatives.end());
    stats->tentatives = static_cast<int>(tentatives.size());
  }

  // Multi-start triangulation of a tentative from its views; shape tests as for fragments.
  bool triangulateTentative(const Tentative& t, WireCurve* out) {
    const WireParams& p = params;
    std::vector<const RayBundle*> sel;
    const size_t n = t.views.size(), m = std::min<size_t>(n, std::max(2, p.ray_views));
    for (size_t k = 0; k < m; ++k) sel.push_back(&t.views[(k * (n - 1)) / (m - 1)]);
    const RayBundle& last = t.views.back();
    double best_chi2 = 1e300;
    WireCurve best;
    double best_sd = 0.0;
    for (double r0 : {3.0, 8.0}) {
      std::vector<Eigen::Vector3d> pts;
      for (const auto& d : last.dirs_odom) pts.push_back(last.center_odom + r0 * d);
      std::vector<double> w(pts.size(), 1.0);
      WireCurve init;
      if (!fitWireCurve(pts, w, R_odom_model_now, &init, nullptr, nullptr)) continue;
      WireCurve c;
      double sd = 0.0, chi2 = 0.0;
      if (!triangulateWireCurve(sel, init, init, p.ray_angle_sigma_rad, 100.0, 3.0, &c, &sd, &chi2))
        continue;
      if (chi2 < best_chi2) {
        best_chi2 = chi2;
        best = c;
        best_sd = sd;
      }
    }
    if (best_chi2 > kTentativeMaxChi2) return false;
    const Eigen::Vector3d cam_c = in->T_odom_cam.translation();
    const double range = (best.pointOdom(0.5 * (best.s_min + best.s_max)) - cam_c).norm();
    if (range < p.min_depth_m || range > p.max_depth_m) return false;
    if (best_sd > kTentativeMaxSigmaRel * range + 0.05) return false;  // depth not yet observable
    if (best.length() < p.min_length_m || best.z_poly[2] < p.min_sag_curvature ||
        best.z_poly[2] > p.max_sag_curvature)
      return false;
    const double mid = 0.5 * (best.s_min + best.s_max);
    if (std::abs(best.z_poly[1] + 2.0 * best.z_poly[2] * mid) >
        std::tan(p.max_slope_deg * M_PI / 180.0))
      return false;
    if (in->gravity_known && in->metric_scale) {
      double max_h = -1e300;
      for (int i = 0; i <= 10; ++i)
        max_h =
            std::max(max_h, best.pointOdom(best.s_min + best.length() * i / 10.0).z() - ground_z);
      if (max_h < p.min_height_above_ground_m) return false;
    }
    *out = best;
    return true;
  }

  // Tracks of one wire (its pieces, seen as separate chains at first, or a tentative
  // triangulated beside a track) are merged once their curves agree as fragments of one
  // wire would (same gates): one wire, one id, one extent for the hazard. The keeper is the
  // track with a running alert, else the confirmed one, else the older.
  void mergeTracks(double stamp) {
    const WireParams& p = params;
    const double cmin = cosDeg(p.merge_max_angle_deg);
    auto rank = [](const Track& t) {
      return (t.alert.active() ? 4 : 0) + (t.confirmed_once ? 2 : 0);
    };
    bool changed = true;
    while (changed) {
      changed = false;
      for (size_t i = 0; i < tracks.size() && !changed; ++i) {
        for (size_t j = i + 1; j < tracks.size() && !changed; ++j) {
          Track& a = tracks[i];
          Track& b = tracks[j];
          if (!a.observed_now && !b.observed_now) continue;  // both unchanged since last check
          if (directionCos(a.curve, b.curve) < cmin) continue;
          const bool a_long = a.curve.length() >= b.curve.length();
          const WireCurve& big = a_long ? a.curve : b.curve;
          const WireCurve& small = a_long ? b.curve : a.curve;
          if (gateDistance(big, small, p.merge_dist_abs_m, p.merge_dist_rel, p.merge_max_gap_m) >
              1.0)
            continue;
          const bool keep_a = rank(a) != rank(b) ? rank(a) > rank(b) : a.id < b.id;
          absorb(keep_a ? &a : &b, keep_a ? b : a, stamp);
          tracks.erase(tracks.begin() + (keep_a ? j : i));
          changed = true;
        }
      }
    }
  }

  void absorb(Track* k, const Track& o, double stamp) {
    // Observations and views, in time order (views of one frame are one view).
    std::deque<ObsRecord> obs;
    std::merge(k->obs.begin(), k->obs.end(), o.obs.begin(), o.obs.end(), std::back_inserter(obs),
               [](const ObsRecord& x, const ObsRecord& y) { return x.stamp < y.stamp; });
    while (static_cast<int>(obs.size()) > 2 * params.track_max_observations) obs.pop_front();
    k->obs = std::move(obs);
    std::deque<RayBundle> views;
    std::deque<RayBundle>::const_iterator vi = k->views.cbegin(), vj = o.views.cbegin();
    while (vi != k->views.cend() || vj != o.views.cend()) {
      const RayBundle* next;
      if (vj == o.views.cend() || (vi != k->views.cend() && vi->stamp <= vj->stamp))
        next = &*vi++;
      else
        next = &*vj++;
      if (!views.empty() && views.back().stamp == next->stamp) {
        RayBundle& v = views.back();
        v.dirs_odom.insert(v.dirs_odom.end(), next->dirs_odom.begin(), next->dirs_odom.end());
        v.ridge_odom.insert(v.ridge_odom.end(), next->ridge_odom.begin(), next->ridge_odom.end());
      } else {
        views.push_back(*next);
      }
    }
    k->views = std::move(views);
    k->hits |= o.hits;
    k->last_seen = std::max(k->last_seen, o.last_seen);
    k->iso_behind += o.iso_behind;
    k->iso_same += o.iso_same;
    k->confirmed_once = k->confirmed_once || o.confirmed_once;
    k->observed_now = k->observed_now || o.observed_now;
    k->rel_sigma = std::min(k->rel_sigma, o.rel_sigma);
    k->frame_points.insert(k->frame_points.end(), o.frame_points.begin(), o.frame_points.end());
    k->frame_loose.insert(k->frame_loose.end(), o.frame_loose.begin(), o.frame_loose.end());
    if (!k->alert.active() && o.alert.active()) k->alert = o.alert;
    // Curve: refit from the joint per-point observations; a triangulated curve is kept and
    // only extended over the other's extent.
    const double s0 = k->curve.project(o.curve.pointOdom(o.curve.s_min), nullptr, nullptr);
    const double s1 = k->curve.project(o.curve.pointOdom(o.curve.s_max), nullptr, nullptr);
    if (!k->obs.empty()) refitTrack(k, stamp);
    if (k->triangulated) {
      k->curve.s_min = std::min(k->curve.s_min, std::min(s0, s1));
      k->curve.s_max = std::max(k->curve.s_max, std::max(s0, s1));
    } else if (!k->obs.empty()) {
      k->curve = k->curve_depth;
    }
  }

  double visibleFraction(const Track& t) const {
    std::vector<Eigen::Vector3d> s;
    t.curve.sample(16, &s);
    const Eigen::Isometry3d T_cam_odom = in->T_odom_cam.inverse();
    int vis = 0;
    for (const auto& q : s) vis += pointInImage(T_cam_odom * q, *cam, params.min_depth_m, 2.0);
    return static_cast<double>(vis) / s.size();
  }

  void lifecycle(double stamp) {
    const WireParams& p = params;
    for (Track& t : tracks) {
      if (!t.observed_now && visibleFraction(t) < p.min_visible_fraction)
        t.last_out_of_view = stamp;
      if (t.recentHits(p.confirm_window) >= p.confirm_hits) t.confirmed_once = true;
      t.confirmed = t.confirmed_once && t.isolationScore() >= p.min_isolation_score;
    }
    tracks.erase(std::remove_if(tracks.begin(), tracks.end(),
                                [&](const Track& t) {
                                  const double unseen_in_view =
                                      stamp - std::max(t.last_seen, t.last_out_of_view);
                                  const double timeout = t.confirmed_once
                                                             ? p.confirmed_track_timeout_s
                                                             : p.track_timeout_s;
                                  return unseen_in_view > timeout ||
                                         stamp - t.last_seen > p.out_of_view_timeout_s;
                                }),
                 tracks.end());
  }

  void writeDump(const WireFrameOutput* out) {
    const Eigen::Isometry3d& T = in->T_odom_cam;
    std::fprintf(dump, "F %.6f %d %d %.5f %.4f %d %d", in->stamp_s, static_cast<int>(dbg.size()),
                 static_cast<int>(tracks.size()), in->inv_depth_scale, ground_z,
                 in->gravity_known ? 1 : 0, in->metric_scale ? 1 : 0);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) std::fprintf(dump, " %.5f", T.matrix()(r, c));
    std::fprintf(dump, "\n");
    for (const ChainDbg& d : dbg) {
      std::fprintf(dump, "C %d %d %d %d %d %.4f %.3f", d.chain, d.status, d.npts, d.nsamp, d.nmatch,
                   d.rho_med, d.rel_med);
      if (d.chain < 0 || d.chain >= static_cast<int>(edges->chains.size())) {
        std::fprintf(dump, "\n");
        continue;
      }
      const EdgeChain& ch = edges->chains[d.chain];
      for (int k = 0; k < 6; ++k) {
        const EdgePoint& e = edges->points[ch.first + (k * (ch.num_points - 1)) / 5];
        std::fprintf(dump, " %.1f %.1f", e.pos_undist_px.x(), e.pos_undist_px.y());
      }
      std::fprintf(dump, "\n");
    }
    // Long non-candidate chains (2D label misses).
    for (const EdgeChain& ch : edges->chains) {
      if (ch.wire_candidate || ch.num_points < 25 || ch.first < 0) continue;
      const EdgePoint& a = edges->points[ch.first];
      const EdgePoint& b = edges->points[ch.first + ch.num_points - 1];
      std::fprintf(dump, "N %d %d %.1f %.1f %.1f %.1f %.1f %.1f %d\n", ch.id, ch.num_points,
                   a.pos_undist_px.x(), a.pos_undist_px.y(),
                   edges->points[ch.first + ch.num_points / 2].pos_undist_px.x(),
                   edges->points[ch.first + ch.num_points / 2].pos_undist_px.y(),
                   b.pos_undist_px.x(), b.pos_undist_px.y(), ch.wire_reject);
    }
    for (const Track& t : tracks) {
      const Eigen::Vector3d mid = t.curve.pointOdom(0.5 * (t.curve.s_min + t.curve.s_max));
      const Eigen::Vector3d a = t.curve.pointOdom(t.curve.s_min),
                            b = t.curve.pointOdom(t.curve.s_max);
      bool act = false;
      for (const auto& al : out->alerts) act |= al.id == t.id;
      int chain0 = t.frame_points.empty() ? -1 : edges->points[t.frame_points[0]].chain;
      int centre = 0;  // this frame's points of the track that are thin-line centres
      for (int id : t.frame_points) centre += edges->points[id].centre_line;
      // ... the last fields: image distance (px) of the projected contact point to the
      // track's observed edges (-1: no hazard), planeSin (-1: no walking direction), and the
      // fraction of this frame's points that are thin-line centres (-1: none observed).
      std::fprintf(dump,
                   "T %u %d %d %d %d %.2f %.3f %.2f %d %.2f %.2f %d %.2f %d %.3f %.3f %.3f %.3f "
                   "%.3f %.3f %.3f %.3f %.3f %d %d %d %.3f %.3f %.1f %.4f %.2f\n",
                   t.id, t.confirmed ? 1 : 0, t.observed_now ? 1 : 0, t.recentHits(5),
                   t.triangulated ? 1 : 0, t.isolationScore(), t.curve.length(), t.range_m,
                   t.geo.hazard ? 1 : 0, t.geo.distance_m, t.geo.height_m, t.geo.level, t.rel_sigma,
                   act ? 1 : 0, mid.x(), mid.y(), mid.z(), a.x(), a.y(), a.z(), b.x(), b.y(), b.z(),
                   chain0, t.alert.recentHits(5), t.alert_block, confidence(t), t.epipolar_sin,
                   t.geo.hazard ? std::min(999.0, contactGapPx(t)) : -1.0,
                   have_walk ? planeSin(t) : -1.0,
                   t.frame_points.empty() ? -1.0 : double(centre) / t.frame_points.size());
    }
  }

  double confidence(const Track& t) const {
    const WireParams& p = params;
    const double c_hits = 0.5 + 0.5 * t.recentHits(p.confirm_window) / p.confirm_window;
    const double c_depth =
        std::min(1.0, std::max(0.2, 1.0 - t.rel_sigma / p.max_rel_inv_depth_sigma));
    const double c_iso = std::min(1.0, t.isolationScore() / 0.75);
    return std::min(1.0, std::max(0.0, c_hits * c_depth * c_iso));
  }

  // Image angle of each observed track's edges to the epipolar lines of walking: the rays
  // from the focus of expansion (FoE, the walking direction's image). An edge along them
  // slides along itself as the user walks: its depth is not measured by parallax, only by
  // the prior and the map's smoothing, and a 3D fit of such a line (a facade line or kerb
  // towards the vanishing point) can pass as a wire crossing ahead; the 3D crossing test
  // cannot catch it, as it relies on that very depth. Only the edges in the corridor's image
  // (at the track's range) count where there are enough: a wire just below or above the
  // camera crosses the epipolar lines steeply there and runs along them only far to the side.
  void updateEpipolarAngles() {
    const WireParams& p = params;
    const Eigen::Matrix3d R_cam_odom = in->T_odom_cam.linear().transpose();
    const Eigen::Vector3d d_cam = R_cam_odom * walk.forward_odom;
    if (d_cam.z() < 0.1 * d_cam.norm()) return;  // walking direction out of view: keep
    const Eigen::Vector2d foe_n(d_cam.x() / d_cam.z(), d_cam.y() / d_cam.z());
    const Eigen::Vector3d l_cam = R_cam_odom * walk.left_odom;
    const Eigen::Vector2d left_img = Eigen::Vector2d(l_cam.x(), l_cam.y()).normalized();
    std::vector<double> all, corridor;
    for (Track& t : tracks) {
      if (!t.observed_now || t.frame_points.size() < 5) continue;
      const double half_n =
          (p.corridor_half_width_m + p.corridor_margin_m) / std::max(0.5, t.range_m);
      all.clear();
      corridor.clear();
      for (int pid : t.frame_points) {
        const EdgePoint& e = edges->points[pid];
        if (e.grad_norm <= 0.f) continue;
        const Eigen::Vector2d r = cam->pixelToNormalized(e.pos_undist_px.cast<double>()) - foe_n;
        if (r.norm() < 1e-6) continue;
        // Square pixels assumed for the gradient direction (fx ~ fy).
        const double sin_a =
            std::abs(r.normalized().dot(e.grad.cast<double>() / static_cast<double>(e.grad_norm)));
        all.push_back(sin_a);
        if (std::abs(r.dot(left_img)) <= half_n) corridor.push_back(sin_a);
      }
      if (corridor.size() >= 5)
        t.epipolar_sin = medianOf(corridor);
      else if (all.size() >= 5)
        t.epipolar_sin = medianOf(all);
    }
  }

  // Image distance (px) from the projected contact point to the nearest edge point the
  // track observed in this frame; infinite if it was not observed or the point is behind.
  double contactGapPx(const Track& t) const {
    double best2 = std::numeric_limits<double>::infinity();
    if (!t.observed_now || t.frame_points.empty()) return best2;
    const Eigen::Vector3d p_cam = in->T_odom_cam.inverse() * t.geo.contact_odom;
    Eigen::Vector2d px;
    if (!(p_cam.z() >= params.min_depth_m) || !cam->project(p_cam, &px)) return best2;
    for (int pid : t.frame_points)
      best2 = std::min(best2, (edges->points[pid].pos_undist_px.cast<double>() - px).squaredNorm());
    return std::sqrt(best2);
  }

  // |sin| of the angle between the walking direction and the plane through the camera centre
  // and the track's 3D line (the plane its image line back-projects to): the parallax of
  // walking that measures the line's depth is proportional to it.
  double planeSin(const Track& t) const {
    const Eigen::Isometry3d T_cam_odom = in->T_odom_cam.inverse();
    const Eigen::Vector3d a = T_cam_odom * t.curve.pointOdom(t.curve.s_min);
    const Eigen::Vector3d b = T_cam_odom * t.curve.pointOdom(t.curve.s_max);
    const Eigen::Vector3d n = a.cross(b);
    if (!(n.norm() > 1e-12)) return 0.0;
    return std::abs(n.normalized().dot(T_cam_odom.linear() * walk.forward_odom));
  }

  // Median image distance (px) from the edge points track t observed this frame to the
  // projected curve of track o (a polyline); infinite if t was not observed or o is not in
  // front of the camera.
  double imageDistancePx(const Track& t, const Track& o) const {
    const double inf = std::numeric_limits<double>::infinity();
    if (!t.observed_now || t.frame_points.empty()) return inf;
    std::vector<Eigen::Vector3d> s;
    o.curve.sample(32, &s);
    Polyline pl;
    projectInto(s, false, &pl);
    if (pl.seg_l2.empty()) return inf;
    std::vector<double> d;
    const size_t step = std::max<size_t>(1, t.frame_points.size() / 24);
    for (size_t k = 0; k < t.frame_points.size(); k += step) {
      float best_sq = 1e30f;
      pl.nearest(edges->points[t.frame_points[k]].pos_undist_px, &best_sq, nullptr);
      d.push_back(std::sqrt(best_sq));
    }
    return medianOf(d);
  }

  // Another track alerting at this level whose image t's observed edges lie on.
  bool duplicatesActiveAlert(const Track& t) const {
    for (const Track& o : tracks) {
      if (&o == &t || !o.alert.active() || o.alert.reported().level != t.geo.level) continue;
      if (imageDistancePx(t, o) <= params.alert_duplicate_px) return true;
    }
    return false;
  }

  void hazards(double stamp, WireFrameOutput* out) {
    const WireParams& p = params;
    const bool can_alert = in->gravity_known && in->metric_scale;
    // Low-passed horizontal velocity: the gait sways the instantaneous one by several degrees.
    Eigen::Vector3d v = in->v_odom_mps;
    if (!v.allFinite()) v.setZero();
    if (!have_v || !std::isfinite(last_stamp)) {
      v_filtered = v;
    } else {
      const double dt = std::max(0.0, stamp - last_stamp);
      const double a = 1.0 - std::exp(-dt / std::max(1e-3, p.walk_direction_tau_s));
      v_filtered += a * (v - v_filtered);
    }
    have_v = true;
    WalkingFrame wf;
    if (makeWalkingFrame(in->T_odom_cam, v_filtered, p.min_walk_speed_mps, &wf)) {
      walk = wf;
      have_walk = true;
    } else if (have_walk) {
      walk.origin_odom = in->T_odom_cam.translation();  // keep the last direction
      walk.speed_mps = 0.0;
      walk.from_velocity = false;
    }
    // The scale's confidence scales the reported confidence (distances may be off), but
    // does not decide whether a wire is told: that it is there and at head or torso height
    // holds at any plausible scale (heights and the corridor scale with it only by tens of
    // cm), and a wire not told is the costly error. It is often low for the whole walk.
    const double c_scale = std::min(1.0, std::max(0.0, in->scale_confidence));
    if (have_walk) updateEpipolarAngles();
    for (Track& t : tracks) {
      const double evidence = confidence(t);
      const double conf = evidence * c_scale;
      if (!can_alert || !have_walk) {
        t.alert.clear();
        t.geo = HazardGeometry();
      } else {
        t.geo = evaluateHazard(t.curve, walk, ground_z, p);
        // Only a wire long enough to span the corridor may start an alert: short fragments
        // (clutter, a piece of a facade line) are not a hazard the user can be told about.
        // Nor a line running (almost) along the walking direction: seen from a forward-moving
        // camera it lies along the epipolar lines, where parallax does not measure depth.
        const double sin_cross = std::abs(t.curve.directionOdom().cross(walk.forward_odom).z());
        // Below the camera the background is the ground, which has edges: a wire there must
        // have shown background behind it (without, it is as likely a line on a surface).
        const double cam_h = in->T_odom_cam.translation().z() - ground_z;
        const bool below = t.geo.hazard && t.geo.height_m < cam_h;
        const bool long_enough = t.curve.length() >= p.min_alert_length_m;
        const bool crossing = sin_cross >= sinDeg(p.min_alert_crossing_angle_deg);
        const bool background_ok = !below || t.isolationScore() >= p.min_isolation_below_camera;
        const bool parallax = t.epipolar_sin >= sinDeg(p.min_alert_epipolar_angle_deg);
        const bool depth_known =
            t.triangulated || p.max_alert_rel_sigma <= 0.0 || t.rel_sigma <= p.max_alert_rel_sigma;
        const bool contact_seen =
            !t.geo.hazard || !p.alert_contact_in_view ||
            pointInImage(in->T_odom_cam.inverse() * t.geo.contact_odom, *cam, p.min_depth_m, 0.0);
        const bool active_before = t.alert.active();
        const bool unique = active_before || !t.geo.hazard || p.alert_duplicate_px <= 0.0 ||
                            !duplicatesActiveAlert(t);
        const bool alertable = t.confirmed && long_enough && crossing && background_ok &&
                               parallax && depth_known && contact_seen && unique;
        bool on =
            t.alert.update(stamp, alertable, t.observed_now && t.geo.hazard, t.geo, evidence, p);
        // In view but unseen this long (lifecycle() keeps last_out_of_view): the geometry
        // told is no longer measured. End, and ask for fresh evidence.
        if (on && p.alert_unseen_hold_s > 0.0 &&
            stamp - std::max(t.last_seen, t.last_out_of_view) > p.alert_unseen_hold_s) {
          t.alert.clear();
          on = false;
        }
        // Debug dump only: the start conditions a hazardous, not alerted track failed.
        t.alert_block = 0;
        if (dump && t.geo.hazard && !on && !active_before) {
          t.alert_block |= t.confirmed ? 0 : 1;
          t.alert_block |= long_enough ? 0 : 2;
          t.alert_block |= crossing ? 0 : 4;
          t.alert_block |= background_ok ? 0 : 8;
          t.alert_block |= parallax ? 0 : 128;
          t.alert_block |= depth_known ? 0 : 256;
          t.alert_block |= contact_seen ? 0 : 1024;
          t.alert_block |= unique ? 0 : 2048;
          t.alert_block |= static_cast<int>(t.alert.startBlocks(t.geo, evidence, p));
        }
        // Optionally (untriangulated_alert_min_distance_m > 0), near the user an alert is told
        // only once the wire's 3D curve came from the rays of several views: one frame's map
        // depths alone are more often a line on a wall or on the ground behind, or a wire
        // placed too far (still told after the user passed it). A far crossing is told before.
        const bool multi_view =
            t.triangulated || p.untriangulated_alert_min_distance_m <= 0.0 ||
            t.alert.reported().distance_m >= p.untriangulated_alert_min_distance_m;
        if (on && multi_view) {
          const HazardGeometry& g = t.alert.reported();
          WireAlertInfo a;
          a.id = t.id;
          a.level = g.level;
          a.distance_m = static_cast<float>(g.distance_m);
          a.bearing_rad = static_cast<float>(g.bearing_rad);
          a.height_m = static_cast<float>(g.height_m);
          a.time_to_contact_s = static_cast<float>(g.time_to_contact_s);
          a.confidence = static_cast<float>(conf);
          t.curve.sample(kOutputSamples, &a.points_odom);
          out->alerts.push_back(std::move(a));
        }
      }
      if (!t.confirmed) continue;
      WireTrack3D w;
      w.id = t.id;
      t.curve.sample(kOutputSamples, &w.points_odom);
      w.height_m = can_alert
                       ? static_cast<float>(t.geo.hazard ? t.geo.height_m : t.geo.min_height_m)
                       : std::numeric_limits<float>::quiet_NaN();
      w.hazard = t.geo.hazard;
      w.level = t.geo.hazard ? t.geo.level : 0;
      w.confidence = static_cast<float>(conf);
      out->wires.push_back(std::move(w));
    }
    std::sort(
        out->alerts.begin(), out->alerts.end(),
        [](const WireAlertInfo& a, const WireAlertInfo& b) { return a.distance_m < b.distance_m; });
  }
};

WireStage::WireStage(const WireParams& params) : impl_(new Impl(params)) {
  if (const char* f = std::getenv("TWV_WIRE_DUMP")) impl_->dump = std::fopen(f, "w");
}
WireStage::~WireStage() {
  if (impl_->dump) std::fclose(impl_->dump);
}

void WireStage::reset() {
  impl_->resetTracks();
  impl_->last_stamp = std::numeric_limits<double>::quiet_NaN();
}

const WireParams& WireStage::params() const { return impl_->params; }

void WireStage::process(const WireFrameInput& in, const CameraModel& cam, EdgeMap& edges,
                        WireFrameOutput* out) {
  Stopwatch sw;
  Impl& m = *impl_;
  *out = WireFrameOutput();
  const bool pose_ok = in.T_odom_cam.matrix().allFinite() && std::isfinite(in.stamp_s) &&
                       std::isfinite(in.inv_depth_scale) && in.inv_depth_scale > 0.0;
  if (!cam.valid() || !pose_ok) {
    out->stats.ms = sw.ms();
    return;
  }
  if (std::isfinite(m.last_stamp) && in.stamp_s < m.last_stamp) m.resetTracks();
  if (in.gravity_known && !m.last_gravity) m.resetTracks();  // odom re-aligned with gravity
  m.last_gravity = in.gravity_known;

  m.in = &in;
  m.cam = &cam;
  m.edges = &edges;
  m.stats = &out->stats;
  const Eigen::Matrix3d R_odom_cam = in.T_odom_cam.linear();
  if (in.gravity_known) {
    m.R_odom_model_now.setIdentity();
  } else {
    // No gravity yet: the camera's up stands in for it (shape model only, no heights).
    m.R_odom_model_now =
        modelFrameFromUp(R_odom_cam * -Eigen::Vector3d::UnitY(), R_odom_cam.col(2));
  }
  m.up_cam = R_odom_cam.transpose() * m.R_odom_model_now.col(2);
  // Hazard heights are body-relative: the configured mount height below the camera is the
  // ground under the user unless the ground estimate agrees with it. A ground plane fitted
  // in the map's units is off by the map's scale error (monocular drift), and the head and
  // torso bands are narrower than such an error.
  m.ground_z = groundZ(in, m.params);

  for (Track& t : m.tracks) {
    t.hits <<= 1;
    t.observed_now = false;
    t.frame_points.clear();
    t.frame_loose.clear();
  }
  std::vector<Fragment> frags, loose;
  m.buildFragments(&frags, &loose);
  m.mergeFragments(&frags);
  for (Fragment& f : frags) m.isolation(&f);
  out->stats.observations = static_cast<int>(frags.size());
  m.associate(frags, loose, in.stamp_s);
  out->stats.loose_chains = static_cast<int>(loose.size());
  m.associateTentatives(loose, in.stamp_s);
  m.promoteTentatives(in.stamp_s);
  m.mergeTracks(in.stamp_s);
  m.lifecycle(in.stamp_s);
  m.hazards(in.stamp_s, out);
  m.last_stamp = in.stamp_s;

  for (const Track& t : m.tracks) {
    if (!t.confirmed || !t.observed_now) continue;
    for (int pid : t.frame_points) {
      if (edges.points[pid].label != kLabelWire) ++out->stats.wire_points;
      edges.points[pid].label = kLabelWire;
    }
  }
  if (m.dump) m.writeDump(out);
  out->stats.tracks = static_cast<int>(m.tracks.size());
  out->stats.confirmed = static_cast<int>(out->wires.size());
  out->stats.alerts = static_cast<int>(out->alerts.size());
  m.in = nullptr;
  m.cam = nullptr;
  m.edges = nullptr;
  m.stats = nullptr;
  out->stats.ms = sw.ms();
}

}  // namespace twv
