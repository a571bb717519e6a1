#include "thin_wire_vo/core/imu/ground_plane.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

namespace twv {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct Candidate {
  Eigen::Vector2d h;  // horizontal offset from the camera (visual units)
  double z;           // height relative to the camera along up (negative below)
  double w;
};

// Weighted LS fit of z = a.h + c to the inliers of a plane (relative tolerance tol of the
// height), iterated from (a0, c0); tilt limited to max_tilt (else horizontal). false if too
// few inliers.
bool fitPlane(const std::vector<Candidate>& cands, const Eigen::Vector2d& a0, double c0, double tol,
              double max_tilt, int min_inliers, int iterations, Eigen::Vector2d* a_out,
              double* c_out, int* n_in, double* rms) {
  Eigen::Vector2d a = a0;
  double c = c0;
  int n = 0;
  for (int it = 0; it < iterations; ++it) {
    const double h = std::max(1e-12, -c);
    Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
    Eigen::Vector3d r = Eigen::Vector3d::Zero();
    double sw = 0.0, swz = 0.0;
    n = 0;
    for (const Candidate& q : cands) {
      const double res = q.z - (a.dot(q.h) + c);
      if (std::abs(res) > tol * h) continue;
      const Eigen::Vector3d x(q.h.x(), q.h.y(), 1.0);
      N += q.w * x * x.transpose();
      r += q.w * x * q.z;
      sw += q.w;
      swz += q.w * q.z;
      ++n;
    }
    if (n < min_inliers || sw <= 0.0) return false;
    Eigen::Vector3d sol = N.ldlt().solve(r);
    if (!sol.allFinite() || std::atan(sol.head<2>().norm()) > max_tilt)
      sol = Eigen::Vector3d(0, 0, swz / sw);
    a = sol.head<2>();
    c = sol.z();
    if (c >= 0.0) return false;  // plane not below the camera
  }
  double s2 = 0.0, sw = 0.0;
  n = 0;
  for (const Candidate& q : cands) {
    const double res = q.z - (a.dot(q.h) + c);
    if (std::abs(res) > tol * (-c)) continue;
    s2 += q.w * res * res;
    sw += q.w;
    ++n;
  }
  *a_out = a;
  *c_out = c;
  *n_in = n;
  *rms = sw > 0.0 ? std::sqrt(s2 / sw) : 0.0;
  return n >= min_inliers;
}

}  // namespace

GroundPlaneEstimator::GroundPlaneEstimator(const GroundParams& params) : p_(params) {}

void GroundPlaneEstimator::reset() {
  filtered_ = GroundEstimate();
  have_ = false;
  jump_count_ = 0;
}

void GroundPlaneEstimator::rescaleVisual(double factor) {
  if (!std::isfinite(factor) || factor <= 0.0) return;
  z_f_ *= factor;
  jump_z_ *= factor;
  filtered_.camera_height_vis *= factor;
  filtered_.ground_z_vis *= factor;
}

GroundEstimate GroundPlaneEstimator::estimateFrame(const std::vector<Eigen::Vector3d>& pts,
                                                   const Eigen::Vector3d& cam,
                                                   const std::vector<double>* weights,
                                                   const Eigen::Vector3d& up_in) const {
  GroundEstimate out;
  if (!cam.allFinite() || !up_in.allFinite() || up_in.norm() < 1e-9) return out;
  const Eigen::Vector3d up = up_in.normalized();
  const Eigen::Vector3d e1 = up.unitOrthogonal();
  const Eigen::Vector3d e2 = up.cross(e1);
  const bool use_w = weights && weights->size() == pts.size();
  const double tan_min = std::tan(std::max(0.0, p_.min_depression_deg) * kDeg);

  // 1. Candidates below the horizon, in camera-centred coordinates (h horizontal, z up).
  std::vector<Candidate> raw;
  raw.reserve(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    if (!pts[i].allFinite()) continue;
    const double w = use_w ? (*weights)[i] : 1.0;
    if (!(w > 0.0) || !std::isfinite(w)) continue;
    const Eigen::Vector3d d = pts[i] - cam;
    const double z = d.dot(up);
    if (z >= 0.0) continue;
    const Eigen::Vector2d h(d.dot(e1), d.dot(e2));
    const double r = h.norm();
    if (-z < tan_min * r) continue;  // not far enough below the horizon
    if (r > p_.max_range_ratio * (-z)) continue;
    raw.push_back({h, z, w});
  }
  if (static_cast<int>(raw.size()) < p_.min_inliers) {
    out.candidates = static_cast<int>(raw.size());
    return out;
  }

  // 2. Thin to one point per voxel, so that support means area: a wire or a dense texture
  // patch with thousands of points counts as the few voxels it occupies.
  std::vector<double> drops(raw.size());
  for (size_t i = 0; i < raw.size(); ++i) drops[i] = -raw[i].z;
  std::nth_element(drops.begin(), drops.begin() + drops.size() / 2, drops.end());
  const double vox = std::max(1e-12, p_.cell_rel * drops[drops.size() / 2]);
  struct Acc {
    int64_t key;
    size_t idx;
  };
  std::vector<Acc> keys;
  keys.reserve(raw.size());
  for (size_t i = 0; i < raw.size(); ++i) {
    const int64_t kx = static_cast<int64_t>(std::floor(raw[i].h.x() / vox)) & 0x1FFFFF;
    const int64_t ky = static_cast<int64_t>(std::floor(raw[i].h.y() / vox)) & 0x1FFFFF;
    const int64_t kz = static_cast<int64_t>(std::floor(raw[i].z / vox)) & 0x1FFFFF;
    keys.push_back({(kx << 42) | (ky << 21) | kz, i});
  }
  std::sort(keys.begin(), keys.end(), [](const Acc& a, const Acc& b) { return a.key < b.key; });
  std::vector<Candidate> cands;
  cands.reserve(raw.size());
  for (size_t i = 0; i < keys.size();) {
    size_t j = i;
    Candidate c{Eigen::Vector2d::Zero(), 0.0, 0.0};
    double wsum = 0.0;
    for (; j < keys.size() && keys[j].key == keys[i].key; ++j) {
      const Candidate& q = raw[keys[j].idx];
      c.h += q.w * q.h;
      c.z += q.w * q.z;
      wsum += q.w;
    }
    c.h /= wsum;
    c.z /= wsum;
    c.w = wsum / (j - i);  // mean weight: a voxel is one unit of support
    cands.push_back(c);
    i = j;
  }
  out.candidates = static_cast<int>(cands.size());
  if (out.candidates < p_.min_inliers) return out;

  // 3. Hypotheses z = a.h + c: horizontal ones from the log-drop histogram, tilted ones by
  // RANSAC on three voxels (deterministic seed: same input, same answer).
  struct Hyp {
    Eigen::Vector2d a;
    double c;
    int support;
  };
  std::vector<Hyp> hyps;
  const double tol = p_.inlier_rel;
  // Hypotheses are scored on an even subsample of the voxels (voxels are already area units,
  // so a subsample keeps the proportions); the refinement below uses all of them.
  constexpr size_t kMaxScored = 600;
  const size_t stride = std::max<size_t>(1, cands.size() / kMaxScored);
  const double per_scored =
      static_cast<double>(cands.size()) / ((cands.size() + stride - 1) / stride);
  auto support = [&](const Eigen::Vector2d& a, double c) {
    int n = 0;
    for (size_t i = 0; i < cands.size(); i += stride) {
      const Candidate& q = cands[i];
      n += std::abs(q.z - (a.dot(q.h) + c)) <= tol * (-c);
    }
    return static_cast<int>(n * per_scored);
  };
  {
    const double bw = std::log1p(std::max(1e-4, p_.bin_rel));
    double lmin = 1e300, lmax = -1e300;
    for (const Candidate& q : cands) {
      lmin = std::min(lmin, std::log(-q.z));
      lmax = std::max(lmax, std::log(-q.z));
    }
    const int nb = std::min(4096, static_cast<int>((lmax - lmin) / bw) + 3);
    std::vector<double> hist(nb, 0.0), smooth(nb, 0.0);
    for (const Candidate& q : cands)
      hist[std::clamp(static_cast<int>((std::log(-q.z) - lmin) / bw) + 1, 0, nb - 1)] += 1.0;
    const int half = std::max(1, static_cast<int>(std::round(std::log1p(tol) / bw)));
    for (int b = 0; b < nb; ++b)
      for (int k = -half; k <= half; ++k)
        if (b + k >= 0 && b + k < nb) smooth[b] += hist[b + k] * (half + 1 - std::abs(k));
    std::vector<int> peaks;
    for (int b = 0; b < nb; ++b) {
      const double l = b > 0 ? smooth[b - 1] : 0.0, r = b + 1 < nb ? smooth[b + 1] : 0.0;
      if (smooth[b] > 0.0 && smooth[b] >= l && smooth[b] > r) peaks.push_back(b);
    }
    std::sort(peaks.begin(), peaks.end(), [&](int x, int y) { return smooth[x] > smooth[y]; });
    for (size_t k = 0; k < peaks.size() && k < 4; ++k) {
      const double c = -std::exp(lmin + (peaks[k] - 0.5) * bw);
      hyps.push_back({Eigen::Vector2d::Zero(), c, support(Eigen::Vector2d::Zero(), c)});
    }
  }
  const double max_tilt = p_.max_tilt_deg * kDeg;
  {
    std::mt19937 rng(12345);
    std::uniform_int_distribution<size_t> pick(0, cands.size() - 1);
    std::vector<Hyp> ransac;
    for (int it = 0; it < p_.ransac_iterations; ++it) {
      const Candidate& A = cands[pick(rng)];
      const Candidate& B = cands[pick(rng)];
      const Candidate& C = cands[pick(rng)];
      const Eigen::Vector3d pa(A.h.x(), A.h.y(), A.z), pb(B.h.x(), B.h.y(), B.z),
          pc(C.h.x(), C.h.y(), C.z);
      Eigen::Vector3d n = (pb - pa).cross(pc - pa);
      const double scale = std::max((pb - pa).squaredNorm(), (pc - pa).squaredNorm());
      if (n.norm() < 0.05 * scale || scale <= 0.0) continue;  // degenerate triangle
      n.normalize();
      if (n.z() < 0.0) n = -n;
      if (std::acos(std::min(1.0, n.z())) > max_tilt) continue;
      // n . (x - pa) = 0  ->  z = a.h + c
      const Eigen::Vector2d a(-n.x() / n.z(), -n.y() / n.z());
      const double c = pa.z() - a.dot(pa.head<2>());
      if (c >= 0.0) continue;
      ransac.push_back({a, c, support(a, c)});
    }
    std::sort(ransac.begin(), ransac.end(),
              [](const Hyp& x, const Hyp& y) { return x.support > y.support; });
    int kept = 0;
    for (const Hyp& h : ransac) {
      bool dup = false;
      for (const Hyp& o : hyps)
        dup = dup || (std::abs(h.c - o.c) < tol * (-o.c) && (h.a - o.a).norm() < 0.02);
      if (dup) continue;
      hyps.push_back(h);
      if (++kept >= 4) break;
    }
  }

  // 4. Refine the hypotheses, best supported first, and take the first that is a ground:
  // enough area, not a line, and nothing (much) below it.
  std::stable_sort(hyps.begin(), hyps.end(),
                   [](const Hyp& x, const Hyp& y) { return x.support > y.support; });
  bool found = false;
  Eigen::Vector2d best_a;
  double best_c = 0.0, best_rms = 0.0;
  int best_n = -1;
  for (const Hyp& h0 : hyps) {
    if (h0.support < p_.min_inliers / 2) continue;  // estimated on the subsample
    Eigen::Vector2d a = h0.a;
    double c = h0.c, rms = 0.0;
    int n_in = 0;
    if (!fitPlane(cands, a, c, tol, max_tilt, p_.min_inliers, 3, &a, &c, &n_in, &rms)) continue;
    if (n_in < p_.min_inlier_fraction * out.candidates) continue;
    const double hgt = -c;
    int below = 0;
    Eigen::Vector2d s1 = Eigen::Vector2d::Zero();
    Eigen::Matrix2d s2 = Eigen::Matrix2d::Zero();
    double sw = 0.0;
    for (const Candidate& q : cands) {
      const double res = q.z - (a.dot(q.h) + c);
      if (res < -2.0 * tol * hgt) ++below;
      if (std::abs(res) <= tol * hgt) {
        s1 += q.h;
        s2 += q.h * q.h.transpose();
        sw += 1.0;
      }
    }
    if (below > p_.max_below_fraction * n_in || sw < 2.0) continue;
    const Eigen::Vector2d mean = s1 / sw;
    const Eigen::Matrix2d Cv = s2 / sw - mean * mean.transpose();
    const double minor = std::sqrt(
        std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(Cv).eigenvalues()(0)));
    if (minor < 0.1 * hgt) continue;  // a line (wire, kerb edge), not an area
    // Converge the accepted plane (a tilted ground drifts over several reweightings).
    Eigen::Vector2d a2;
    double c2, rms2;
    int n2;
    if (fitPlane(cands, a, c, tol, max_tilt, p_.min_inliers, 4, &a2, &c2, &n2, &rms2) &&
        n2 >= n_in) {
      a = a2;
      c = c2;
      n_in = n2;
      rms = rms2;
    }
    found = true;
    best_n = n_in;
    best_a = a;
    best_c = c;
    best_rms = rms;
    break;
  }
  if (!found) return out;

  out.valid = true;
  out.camera_height_vis = -best_c;
  out.ground_z_vis = cam.dot(up) + best_c;
  out.normal_odom = (up - best_a.x() * e1 - best_a.y() * e2).normalized();
  out.inliers = best_n;
  out.spread_rel = best_rms / (-best_c);
  const double count_term = std::min(1.0, best_n / (3.0 * p_.min_inliers));
  const double spread_term = std::max(0.0, 1.0 - out.spread_rel / std::max(1e-6, tol));
  const double frac_term = std::min(1.0, static_cast<double>(best_n) / out.candidates / 0.5);
  out.confidence = count_term * (0.5 + 0.5 * spread_term) * (0.5 + 0.5 * frac_term);
  return out;
}

const GroundEstimate& GroundPlaneEstimator::update(double t,
                                                   const std::vector<Eigen::Vector3d>& pts,
                                                   const Eigen::Vector3d& cam,
                                                   const std::vector<double>* weights,
                                                   const Eigen::Vector3d& up_in) {
  const GroundEstimate m = estimateFrame(pts, cam, weights, up_in);
  const Eigen::Vector3d up =
      up_in.allFinite() && up_in.norm() > 1e-9 ? up_in.normalized() : Eigen::Vector3d::UnitZ();
  const double dt = have_ ? std::max(0.0, t - t_last_) : 0.0;
  if (std::isfinite(t)) t_last_ = t;
  if (m.valid) {
    if (!have_) {
      z_f_ = m.ground_z_vis;
      have_ = true;
      jump_count_ = 0;
      filtered_ = m;
    } else {
      const double h_f = std::max(1e-12, cam.dot(up) - z_f_);
      if (std::abs(m.ground_z_vis - z_f_) > p_.max_jump_rel * h_f) {
        // Candidate jump: accept when reacquire_frames consistent measurements agree.
        if (jump_count_ > 0 && std::abs(m.ground_z_vis - jump_z_) <= p_.max_jump_rel * h_f) {
          jump_z_ += (m.ground_z_vis - jump_z_) / (jump_count_ + 1);
          ++jump_count_;
        } else {
          jump_z_ = m.ground_z_vis;
          jump_count_ = 1;
        }
        if (jump_count_ >= std::max(1, p_.reacquire_frames)) {
          z_f_ = jump_z_;
          jump_count_ = 0;
        }
      } else {
        jump_count_ = 0;
        const double alpha = p_.smoothing_s > 0.0 ? 1.0 - std::exp(-dt / p_.smoothing_s) : 1.0;
        // Weight the update by the measurement confidence.
        z_f_ += std::clamp(alpha * (0.5 + 0.5 * m.confidence), 0.0, 1.0) * (m.ground_z_vis - z_f_);
      }
      filtered_.normal_odom = m.normal_odom;
      filtered_.inliers = m.inliers;
      filtered_.candidates = m.candidates;
      filtered_.spread_rel = m.spread_rel;
      filtered_.confidence = m.confidence;
    }
  } else if (have_) {
    // No measurement: keep the ground, lose confidence with a time constant of 2 s.
    filtered_.confidence *= std::exp(-dt / 2.0);
    filtered_.candidates = m.candidates;
    filtered_.inliers = 0;
  }
  if (have_) {
    filtered_.valid = true;
    filtered_.ground_z_vis = z_f_;
    filtered_.camera_height_vis = cam.dot(up) - z_f_;
    if (!(filtered_.camera_height_vis > 0.0)) filtered_.valid = false;  // camera below the ground?
  }
  return filtered_;
}

void edgePointsToOdom(const EdgeMap& map, const CameraModel& cam,
                      const Eigen::Isometry3d& T_odom_cam, int min_matches, double max_sigma_rel,
                      std::vector<Eigen::Vector3d>* points, std::vector<double>* weights) {
  points->clear();
  if (weights) weights->clear();
  if (!cam.valid()) return;
  for (const EdgePoint& e : map.points) {
    if (e.filtered || e.matches < min_matches) continue;
    const double rho = e.inv_depth, sig = e.inv_depth_sigma;
    if (!std::isfinite(rho) || rho <= 0.0) continue;
    const double rel = std::isfinite(sig) ? sig / rho : 1e9;
    if (rel > max_sigma_rel) continue;
    const Eigen::Vector2d xn = cam.pixelToNormalized(e.pos_undist_px.cast<double>());
    const Eigen::Vector3d p_cam(xn.x() / rho, xn.y() / rho, 1.0 / rho);
    points->push_back(T_odom_cam * p_cam);
    if (weights) weights->push_back(1.0 / (1.0 + (rel / 0.1) * (rel / 0.1)));
  }
}

}  // namespace twv
