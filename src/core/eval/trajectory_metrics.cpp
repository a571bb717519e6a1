#include "thin_wire_vo/core/eval/trajectory_metrics.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "thin_wire_vo/core/common/lie.h"

namespace twv {
namespace eval {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

Eigen::Isometry3d toIso(const StampedPose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = p.q.toRotationMatrix();
  T.translation() = p.p;
  return T;
}

double rms(const std::vector<double>& sq) {
  if (sq.empty()) return kNaN;
  double s = 0;
  for (double v : sq) s += v;
  return std::sqrt(s / sq.size());
}

}  // namespace

bool umeyamaAlign(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                  bool with_scale, Sim3* out) {
  const size_t n = src.size();
  if (n < 3 || dst.size() != n) return false;
  Eigen::Vector3d mu_src = Eigen::Vector3d::Zero(), mu_dst = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    mu_src += src[i];
    mu_dst += dst[i];
  }
  mu_src /= n;
  mu_dst /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();  // (1/n) sum (dst - mu)(src - mu)^T
  double var_src = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d a = src[i] - mu_src, b = dst[i] - mu_dst;
    cov += b * a.transpose();
    var_src += a.squaredNorm();
  }
  cov /= n;
  var_src /= n;
  if (!(var_src > 1e-18)) return false;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  // Reflection guard: force det(R) = +1.
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) S(2, 2) = -1;
  Sim3 r;
  r.R = svd.matrixU() * S * svd.matrixV().transpose();
  r.s = with_scale ? (svd.singularValues().asDiagonal() * S).trace() / var_src : 1.0;
  r.t = mu_dst - r.s * r.R * mu_src;
  if (!std::isfinite(r.s) || !(r.s > 0)) return false;
  *out = r;
  return true;
}

std::vector<PosePair> associateByTime(const Trajectory& est, const Trajectory& gt,
                                      double max_dt_s) {
  std::vector<PosePair> pairs;
  if (est.empty() || gt.empty() || !(max_dt_s >= 0)) return pairs;
  std::vector<int> owner(gt.size(), -1);  // index into pairs
  for (size_t i = 0; i < est.size(); ++i) {
    const double t = est[i].t;
    auto it = std::lower_bound(gt.begin(), gt.end(), t,
                               [](const StampedPose& p, double v) { return p.t < v; });
    int best = -1;
    double best_dt = max_dt_s;
    for (auto c : {it, it == gt.begin() ? gt.end() : it - 1}) {
      if (c == gt.end()) continue;
      const double dt = std::abs(c->t - t);
      if (dt <= best_dt) {
        // On an exact tie prefer the earlier GT pose (deterministic).
        if (best >= 0 && dt == best_dt && (c - gt.begin()) > best) continue;
        best_dt = dt;
        best = static_cast<int>(c - gt.begin());
      }
    }
    if (best < 0) continue;
    if (owner[best] >= 0) {
      PosePair& other = pairs[owner[best]];
      if (std::abs(est[other.est].t - gt[best].t) <= best_dt) continue;
      other.est = -1;  // loser dropped below
    }
    owner[best] = static_cast<int>(pairs.size());
    pairs.push_back({static_cast<int>(i), best});
  }
  pairs.erase(
      std::remove_if(pairs.begin(), pairs.end(), [](const PosePair& p) { return p.est < 0; }),
      pairs.end());
  return pairs;
}

double medianPeriod(const std::vector<double>& stamps) {
  if (stamps.size() < 2) return kNaN;
  std::vector<double> d;
  d.reserve(stamps.size() - 1);
  for (size_t i = 1; i < stamps.size(); ++i) {
    const double dt = stamps[i] - stamps[i - 1];
    if (dt > 0) d.push_back(dt);
  }
  if (d.empty()) return kNaN;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

std::vector<double> stampsOf(const Trajectory& traj) {
  std::vector<double> s;
  s.reserve(traj.size());
  for (const auto& p : traj) s.push_back(p.t);
  return s;
}

double pathLength(const Trajectory& traj, double t0, double t1) {
  double len = 0;
  const StampedPose* prev = nullptr;
  for (const auto& p : traj) {
    if (p.t < t0 || p.t > t1) continue;
    if (prev) len += (p.p - prev->p).norm();
    prev = &p;
  }
  return len;
}

double gravityErrorDeg(const Trajectory& est, const Trajectory& gt,
                       const std::vector<PosePair>& pairs, const std::vector<char>* est_mask,
                       double* max_deg, int* n) {
  double sum = 0, mx = 0;
  int used = 0;
  for (const auto& pr : pairs) {
    if (est_mask && (pr.est >= static_cast<int>(est_mask->size()) || !(*est_mask)[pr.est]))
      continue;
    // The fixed frame's up axis expressed in the camera, for both.
    const Eigen::Vector3d up_est = est[pr.est].q.conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d up_gt = gt[pr.gt].q.conjugate() * Eigen::Vector3d::UnitZ();
    const double a = std::acos(std::max(-1.0, std::min(1.0, up_est.dot(up_gt)))) * kRadToDeg;
    sum += a;
    mx = std::max(mx, a);
    ++used;
  }
  if (n) *n = used;
  if (max_deg) *max_deg = used ? mx : kNaN;
  return used ? sum / used : kNaN;
}

TrajectoryMetrics computeTrajectoryMetrics(const Trajectory& est, const Trajectory& gt,
                                           double max_dt_s, const TrajectoryParams& params) {
  TrajectoryMetrics m;
  m.est_poses = static_cast<int>(est.size());
  m.pairs = associateByTime(est, gt, max_dt_s);
  m.associated = static_cast<int>(m.pairs.size());
  if (m.pairs.empty()) return m;

  const double t0 = gt[m.pairs.front().gt].t, t1 = gt[m.pairs.back().gt].t;
  m.path_length_m = pathLength(gt, t0, t1);
  const bool path_ok = m.path_length_m >= params.min_path_for_percent_m;

  std::vector<Eigen::Vector3d> src, dst;
  for (const auto& pr : m.pairs) {
    src.push_back(est[pr.est].p);
    dst.push_back(gt[pr.gt].p);
  }

  // Gravity (tilt) error: needs no alignment since both fixed frames are meant to be z-up.
  m.gravity_error_deg =
      gravityErrorDeg(est, gt, m.pairs, nullptr, &m.gravity_error_max_deg, &m.gravity_pairs);

  // Rigid alignment.
  if (m.pairs.size() < 3 || !umeyamaAlign(src, dst, false, &m.T_gt_est_se3)) {
    // Degenerate (too few pairs or no spread): translation only, centroid onto centroid.
    m.T_gt_est_se3 = Sim3();
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < src.size(); ++k) d += dst[k] - src[k];
    m.T_gt_est_se3.t = d / src.size();
  }
  {
    std::vector<double> sq;
    for (size_t k = 0; k < src.size(); ++k)
      sq.push_back((m.T_gt_est_se3.apply(src[k]) - dst[k]).squaredNorm());
    m.ate_se3_rmse_m = rms(sq);
    if (path_ok) m.ate_se3_percent = 100.0 * m.ate_se3_rmse_m / m.path_length_m;
  }

  // Similarity: only when the GT motion has extent (a still camera gives no scale).
  double gt_spread = 0;
  {
    Eigen::Vector3d mu = Eigen::Vector3d::Zero();
    for (const auto& d : dst) mu += d;
    mu /= dst.size();
    for (const auto& d : dst) gt_spread += (d - mu).squaredNorm();
    gt_spread = std::sqrt(gt_spread / dst.size());
  }
  if (gt_spread >= params.min_sim3_extent_m && umeyamaAlign(src, dst, true, &m.T_gt_est_sim3)) {
    m.sim3_valid = true;
    std::vector<double> sq;
    for (size_t k = 0; k < src.size(); ++k)
      sq.push_back((m.T_gt_est_sim3.apply(src[k]) - dst[k]).squaredNorm());
    m.ate_sim3_rmse_m = rms(sq);
    if (path_ok) m.ate_sim3_percent = 100.0 * m.ate_sim3_rmse_m / m.path_length_m;
    m.scale_error_percent = 100.0 * (1.0 / m.T_gt_est_sim3.s - 1.0);
  }
  const Sim3& A = m.sim3_valid ? m.T_gt_est_sim3 : m.T_gt_est_se3;
  for (const auto& p : est) m.est_aligned.push_back(A.apply(p.p));

  // RPE over rpe_delta_s: relative motion in the first camera's frame, unscaled estimate.
  double sum_err = 0, sum_gt = 0, sum_rot = 0;
  double t_walk = kNaN;                // start of the first walking window
  std::vector<double> walk_scale_err;  // percent
  size_t j = 0;
  for (size_t i = 0; i < m.pairs.size(); ++i) {
    const double ti = gt[m.pairs[i].gt].t;
    if (j <= i) j = i + 1;
    while (j < m.pairs.size() && gt[m.pairs[j].gt].t < ti + params.rpe_delta_s - max_dt_s) ++j;
    if (j >= m.pairs.size()) break;
    if (std::abs(gt[m.pairs[j].gt].t - ti - params.rpe_delta_s) > max_dt_s) continue;
    const Eigen::Isometry3d G = toIso(gt[m.pairs[i].gt]).inverse() * toIso(gt[m.pairs[j].gt]);
    const Eigen::Isometry3d S = toIso(est[m.pairs[i].est]).inverse() * toIso(est[m.pairs[j].est]);
    const Eigen::Isometry3d E = G.inverse() * S;
    sum_err += E.translation().norm();
    const double d_gt = G.translation().norm();
    sum_gt += d_gt;
    sum_rot += rotationAngle(E.linear()) * kRadToDeg;
    ++m.rpe_pairs;
    if (d_gt >= params.walk_min_displacement_m) {
      if (!std::isfinite(t_walk)) t_walk = ti;
      if (ti >= t_walk + params.walk_settle_s)
        walk_scale_err.push_back(100.0 * std::abs(S.translation().norm() / d_gt - 1.0));
    }
  }
  if (!walk_scale_err.empty()) {
    m.scale_walking_windows = static_cast<int>(walk_scale_err.size());
    std::nth_element(walk_scale_err.begin(), walk_scale_err.begin() + walk_scale_err.size() / 2,
                     walk_scale_err.end());
    m.scale_error_walking_percent = walk_scale_err[walk_scale_err.size() / 2];
  }
  if (m.rpe_pairs > 0) {
    m.rpe_trans_m = sum_err / m.rpe_pairs;
    m.rpe_rot_deg = sum_rot / m.rpe_pairs;
    // A still camera has no meaningful percentage.
    if (sum_gt / m.rpe_pairs >= params.min_path_for_percent_m)
      m.rpe_trans_percent = 100.0 * sum_err / sum_gt;
  }
  return m;
}

bool TrajectoryInterpolator::pose(double t, StampedPose* out, double tol_s) const {
  if (traj_.empty() || !std::isfinite(t)) return false;
  if (t < traj_.front().t - tol_s || t > traj_.back().t + tol_s) return false;
  if (t <= traj_.front().t) {
    *out = traj_.front();
  } else if (t >= traj_.back().t) {
    *out = traj_.back();
  } else {
    auto it = std::lower_bound(traj_.begin(), traj_.end(), t,
                               [](const StampedPose& p, double v) { return p.t < v; });
    const StampedPose& b = *it;
    const StampedPose& a = *(it - 1);
    const double f = (b.t > a.t) ? (t - a.t) / (b.t - a.t) : 0.0;
    out->p = a.p + f * (b.p - a.p);
    out->q = a.q.slerp(f, b.q);
  }
  out->t = t;
  return true;
}

}  // namespace eval
}  // namespace twv
