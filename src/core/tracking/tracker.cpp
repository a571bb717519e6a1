#include "thin_wire_vo/core/tracking/tracker.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace twv {
namespace {

constexpr double kPi = 3.14159265358979323846;

// d t / d [v, w] of the translation t of a pose under a left perturbation exp([v, w]) T.
Eigen::Matrix<double, 3, 6> translationJacobian(const Eigen::Vector3d& t) {
  Eigen::Matrix<double, 3, 6> J;
  J.leftCols<3>().setIdentity();
  J.rightCols<3>() = -skew(t);
  return J;
}

inline double huberCost(double r, double k) {
  const double a = std::abs(r);
  return a <= k ? 0.5 * r * r : k * (a - 0.5 * k);
}

// h += w j j^T on the upper triangle only (21 entries, row-major), half the work of a full
// 6x6 rank-one update; mirrored into a full matrix once per evaluation.
inline void addOuterUpper(double w, const double* j, double* h) {
  int k = 0;
  for (int r = 0; r < 6; ++r) {
    const double wr = w * j[r];
    for (int c = r; c < 6; ++c) h[k++] += wr * j[c];
  }
}

// Cap of the errors-in-variables correction per point, as a fraction of rho^2.
constexpr double kMaxEivRel = 0.5;

}  // namespace

Tracker::Tracker(const TrackingParams& params) : params_(params) {
  cos_max_angle_ = std::cos(params_.max_grad_angle_deg * kPi / 180.0);
}

void Tracker::select(const VoFrame& prev) {
  const std::vector<EdgePoint>& pts = prev.edges.points;
  // Candidates: kept points with a usable inverse depth. Thin-line centre points serve the
  // wire stage only: the tracked motion stays that of the DoG edge map (their density and
  // weights are what the tracker is tuned for).
  auto candidate = [](const EdgePoint& p) {
    return !p.filtered && !p.centre_line && std::isfinite(p.inv_depth) &&
           std::isfinite(p.inv_depth_sigma) && p.inv_depth_sigma > 0.f && p.inv_depth >= 0.f;
  };
  keys_.clear();
  for (const EdgePoint& p : pts)
    if (candidate(p)) keys_.push_back(p.inv_depth_sigma);
  sel_.clear();
  coarse_count_ = 0;
  if (keys_.empty()) return;
  // Better-constrained points only: sigma within a factor of the best quartile. The
  // absolute inverse-depth sigma (not the relative one) is what drives the reprojection
  // error (~ |t| * sigma), so far points with small sigma are kept for rotation.
  std::vector<float>& tmp = tmp_;
  tmp = keys_;
  const size_t q = tmp.size() / 4;
  std::nth_element(tmp.begin(), tmp.begin() + q, tmp.end());
  const float sigma_max = tmp[q] * static_cast<float>(params_.min_track_sigma_ratio);
  std::vector<float>& rhos = rhos_;
  rhos.clear();

  scratch_.clear();
  for (const EdgePoint& p : pts) {
    if (!candidate(p) || p.inv_depth_sigma > sigma_max) continue;
    const float gn = p.grad_norm;
    if (!(gn > 0.f)) continue;
    Sel s;
    const Eigen::Vector2d xn = cam_.pixelToNormalized(p.pos_undist_px.cast<double>());
    s.ray = Eigen::Vector3d(xn.x(), xn.y(), 1.0);
    s.n = prev.normal[&p - pts.data()];
    s.grad_norm = gn;
    s.rho = p.inv_depth;
    s.sigma = p.inv_depth_sigma;
    scratch_.push_back(s);
    rhos.push_back(p.inv_depth);
  }
  if (!rhos.empty()) {
    std::nth_element(rhos.begin(), rhos.begin() + rhos.size() / 2, rhos.end());
    median_rho_ = rhos[rhos.size() / 2];
  }
  // Uniform stride subsampling to the budget keeps the spatial spread (points are stored
  // in image order); then reorder so that a strided coarse subset comes first.
  const int n_all = static_cast<int>(scratch_.size());
  const int budget = std::max(1, params_.max_points);
  std::vector<Sel>& fine = fine_;
  fine.clear();
  if (n_all <= budget) {
    fine = scratch_;
  } else {
    const double step = static_cast<double>(n_all) / budget;
    for (int k = 0; k < budget; ++k) fine.push_back(scratch_[static_cast<int>(k * step)]);
  }
  const int nf = static_cast<int>(fine.size());
  const int nc = std::max(1, std::min(nf, params_.coarse_max_points));
  std::vector<char>& taken = taken_;
  taken.assign(nf, 0);
  const double cstep = static_cast<double>(nf) / nc;
  for (int k = 0; k < nc; ++k) {
    const int i = std::min(nf - 1, static_cast<int>(k * cstep));
    if (taken[i]) continue;
    taken[i] = 1;
    sel_.push_back(fine[i]);
  }
  coarse_count_ = static_cast<int>(sel_.size());
  for (int i = 0; i < nf; ++i)
    if (!taken[i]) sel_.push_back(fine[i]);
}

int Tracker::search(const VoFrame& cur, int level, const Eigen::Vector2d& u,
                    const Eigen::Vector2f& n, float grad_norm, int range_cells) const {
  return searchAlongNormal(cur, level, static_cast<float>(u.x()), static_cast<float>(u.y()), n,
                           grad_norm, range_cells, static_cast<float>(cos_max_angle_),
                           static_cast<float>(params_.max_grad_ratio));
}

void Tracker::matchAll(const VoFrame& cur, const Eigen::Isometry3d& T, int level, int count,
                       double range_px) {
  match_.assign(count, -2);
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Vector3d t = T.translation();
  const double fx = cam_.fx, fy = cam_.fy, cx = cam_.cx, cy = cam_.cy;
  const double margin = params_.image_margin_px;
  const double xmax = cur.edges.width - 1 - margin, ymax = cur.edges.height - 1 - margin;
  const int range_cells = std::max(0, static_cast<int>(std::ceil(range_px / (1 << level))));
  for (int i = 0; i < count; ++i) {
    const Sel& s = sel_[i];
    const Eigen::Vector3d q = R * s.ray + t * s.rho;
    if (q.z() < 1e-6) continue;  // behind the camera: not used
    const double iz = 1.0 / q.z();
    const Eigen::Vector2d u(fx * q.x() * iz + cx, fy * q.y() * iz + cy);
    if (!(u.x() >= margin && u.y() >= margin && u.x() <= xmax && u.y() <= ymax)) continue;
    match_[i] = search(cur, level, u, s.n, s.grad_norm, range_cells);
  }
}

void Tracker::evaluate(const VoFrame& cur, const Eigen::Isometry3d& T, int count, double huber_px,
                       const Eigen::Vector3d& t_weight, Eval* e) const {
  *e = Eval();
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Vector3d t = T.translation();
  const Eigen::Vector3d& tw = t_weight;
  const double fx = cam_.fx, fy = cam_.fy, cx = cam_.cx, cy = cam_.cy;
  const double sl2 = params_.localization_sigma_px * params_.localization_sigma_px;
  const double sl = params_.localization_sigma_px;
  const double ke = huber_px / sl;  // Huber threshold on the normalised residual
  const bool marginal = params_.marginal_depth_likelihood;
  Eigen::Matrix<double, 1, 6> J;
  double h[21] = {0.0};
  for (int i = 0; i < count; ++i) {
    const int id = match_[i];
    if (id == -2) continue;  // not warped into the image at matching time
    ++e->used;
    if (id < 0) continue;
    const Sel& s = sel_[i];
    const Eigen::Vector3d q = R * s.ray + t * s.rho;  // rho * point in cur frame
    if (q.z() < 1e-6) continue;
    const double iz = 1.0 / q.z();
    const Eigen::Vector2d u(fx * q.x() * iz + cx, fy * q.y() * iz + cy);
    // d u / d q  (2x3)
    const double a00 = fx * iz, a02 = -fx * q.x() * iz * iz;
    const double a11 = fy * iz, a12 = -fy * q.y() * iz * iz;
    const Eigen::Vector2d nrm = cur.normal[id].cast<double>();  // residual direction
    // Depth uncertainty moves the warped point by (du/drho) sigma = (gq . t) sigma along
    // the residual direction. Marginalising the depth gives the residual variance
    // s2 = sl2 + (gq . t)^2 sigma^2 and the cost huber(r / s) + log(s / sl): the log term
    // keeps weights that shrink with t from rewarding spurious translation, so while depth
    // is uncertain ambiguous image motion is explained by rotation.
    const Eigen::Vector3d gq(nrm.x() * a00, nrm.y() * a11, nrm.x() * a02 + nrm.y() * a12);
    const Eigen::Vector3d& tt = marginal ? t : tw;
    const double d = gq.dot(tt);
    const double sig2 = s.sigma * s.sigma;
    const double s2 = sl2 + d * d * sig2;
    ++e->matched;
    const Eigen::Vector2f& m = cur.edges.points[id].pos_undist_px;
    // Point-to-tangent-line distance of the warped point to the matched new edge.
    const double r = nrm.x() * (u.x() - m.x()) + nrm.y() * (u.y() - m.y());
    const double sd = std::sqrt(s2);
    const double en = r / sd;  // normalised residual
    const double aen = std::abs(en);
    e->cost += huberCost(en, ke) + 0.5 * std::log(s2 / sl2);
    const double psi = aen <= ke ? en : (en > 0 ? ke : -ke);
    const double wh = aen <= ke ? 1.0 : ke / aen;
    if (std::abs(r) <= huber_px) {
      ++e->inliers;
      e->sq_inlier += r * r;
    }
    e->chi2 += wh * en * en;
    // J = n^T du/dq dq/dxi, dq/dxi = [rho I, -[q]x] for a left perturbation [v, w].
    J.head<3>() = s.rho * gq.transpose();
    J.tail<3>() = q.cross(gq).transpose();  // gq^T (-[q]x) = (q x gq)^T
    addOuterUpper(wh / s2, J.data(), h);
    e->g.noalias() += (psi / sd) * J.transpose();
    if (!((eiv_ > 0.0 || marginal) && sig2 > 0.0)) continue;
    // Influence of rho on the residual at the current t, gq . t, and its derivative
    // d (gq . t) / d xi = [gq, t x gq] (gq held fixed), used by both terms below.
    Eigen::Matrix<double, 1, 6> Jd;
    Jd.head<3>() = gq.transpose();
    Jd.tail<3>() = t.cross(gq).transpose();
    if (eiv_ > 0.0) {
      // Corrected score: remove the expected cost that noise of rho adds along the
      // direction of its influence (capped below the point's own translation information,
      // rho^2, so that the corrected Hessian stays positive).
      const double c2 = eiv_ * std::min(sig2, kMaxEivRel * static_cast<double>(s.rho) * s.rho);
      const double dc = gq.dot(t);
      const double wc = wh * c2 / s2;
      e->cost -= 0.5 * wc * dc * dc;
      e->g.noalias() -= (wc * dc) * Jd.transpose();
      addOuterUpper(-wc, Jd.data(), h);
    }
    if (marginal) {
      // d s2 / d xi = 2 sigma^2 d Jd (here d = gq . t as well: tt is t).
      const Eigen::Matrix<double, 1, 6> Js = (2.0 * sig2 * d) * Jd;
      e->g.noalias() += (0.5 * (1.0 - psi * en) / s2) * Js.transpose();
      addOuterUpper(0.5 / (s2 * s2), Js.data(), h);
    }
  }
  for (int r = 0, k = 0; r < 6; ++r)
    for (int c = r; c < 6; ++c, ++k) e->H(r, c) = e->H(c, r) = h[k];
}

bool Tracker::track(const VoFrame& prev, const VoFrame& cur, const CameraModel& cam,
                    const Eigen::Isometry3d& T_guess, const RotationPrior* rot_prior,
                    TrackingResult* out, double translation_prior_scale,
                    const TranslationPrior* t_prior) {
  *out = TrackingResult();
  cam_ = cam;
  if (!prev.has_depth || prev.normal.size() != prev.edges.points.size() ||
      cur.normal.size() != cur.edges.points.size()) {
    out->failure = "previous frame has no depth";
    return false;
  }
  if (cur.index.levels() < 1 || cur.numPoints() == 0) {
    out->failure = "no edges in the new frame";
    return false;
  }
  select(prev);
  const int n_fine = static_cast<int>(sel_.size());
  if (n_fine < params_.min_matches) {
    out->failure = "too few usable points in the previous frame";
    return false;
  }
  const bool use_prior = rot_prior && rot_prior->weight > 0.0;
  // The correction weakens the translation's information; without a gyro prior the
  // rotation-translation ambiguity then dominates (monocular Sim(3) ATE on the suite
  // 3.5 -> 6.2 % [5.2 -> 9.7 %] with it), so it is applied only with a rotation prior.
  eiv_ = use_prior ? std::max(0.0, std::min(1.0, params_.depth_noise_correction)) : 0.0;
  Eigen::Matrix3d R_cur_prev_prior = Eigen::Matrix3d::Identity();
  if (use_prior) R_cur_prev_prior = rot_prior->R_prev_cur.transpose();

  Eigen::Isometry3d T = T_guess;
  Eigen::Vector3d t_guess = T_guess.translation();
  double w_t = 0.0;  // information of the translation prior, 1/unit^2
  if (t_prior && t_prior->weight > 0.0 && std::isfinite(t_prior->weight) &&
      t_prior->t_cur_prev.allFinite()) {
    t_guess = t_prior->t_cur_prev;
    w_t = t_prior->weight;
  } else if (params_.translation_prior_sigma_rel > 0.0 && median_rho_ > 0.0 &&
             translation_prior_scale > 0.0) {
    const double sig = params_.translation_prior_sigma_rel * translation_prior_scale / median_rho_;
    w_t = 1.0 / (sig * sig);
  }
  const int top = std::min(params_.pyramid_levels, cur.index.levels()) - 1;
  Eval e, en;
  for (int level = std::max(0, top); level >= 0; --level) {
    const bool fine = level == 0;
    const int count = fine ? n_fine : coarse_count_;
    const double cell = 1 << level;
    const double range = fine ? params_.search_range_px : params_.coarse_search_cells * cell;
    const double huber = params_.huber_px * cell;
    const int iters = fine ? params_.fine_iterations : params_.coarse_iterations;
    auto addPrior = [&](const Eigen::Isometry3d& Tx, Eval* ev) {
      if (w_t > 0.0) {
        const Eigen::Vector3d t = Tx.translation();
        const Eigen::Vector3d r = t - t_guess;
        const Eigen::Matrix<double, 3, 6> J = translationJacobian(t);
        ev->cost += 0.5 * w_t * r.squaredNorm();
        ev->H.noalias() += w_t * J.transpose() * J;
        ev->g.noalias() += w_t * J.transpose() * r;
      }
      if (!use_prior) return;
      const Eigen::Vector3d r = logSO3(Tx.linear() * R_cur_prev_prior.transpose());
      ev->cost += 0.5 * rot_prior->weight * r.squaredNorm();
      ev->H.bottomRightCorner<3, 3>() += rot_prior->weight * Eigen::Matrix3d::Identity();
      ev->g.tail<3>() += rot_prior->weight * r;
    };
    // ICP-style: match along the gradients at the current estimate, then Levenberg-
    // Marquardt with the matches held fixed (a smooth cost, so accepted steps really
    // descend), then re-match. Re-matching inside every LM step instead makes the cost
    // jump with each changed match and stalls LM in spurious minima.
    const Eigen::Vector3d t_weight = T.translation();
    const int inner = std::max(1, params_.inner_iterations);
    for (int round = 0; round < iters; ++round) {
      matchAll(cur, T, level, count, range);
      evaluate(cur, T, count, huber, t_weight, &e);
      addPrior(T, &e);
      double lambda = 1e-4;
      bool moved = false, converged = false;
      for (int it = 0; it < inner; ++it) {
        if (e.matched < 6) break;
        Matrix6d A = e.H;
        const double tiny = 1e-9 * (A.trace() / 6.0 + 1e-12);
        for (int k = 0; k < 6; ++k) A(k, k) += lambda * A(k, k) + tiny;
        const Vector6d dx = A.ldlt().solve(-e.g);
        if (!dx.allFinite()) break;
        const Eigen::Isometry3d Tn = expSE3(dx) * T;
        evaluate(cur, Tn, count, huber, t_weight, &en);
        addPrior(Tn, &en);
        ++out->iterations;
        if (en.cost <= e.cost) {
          T = Tn;
          e = en;
          moved = true;
          lambda = std::max(1e-7, lambda * 0.3);
          if (dx.tail<3>().norm() < 1e-6 && dx.head<3>().norm() * (median_rho_ + 1e-9) < 1e-6) {
            converged = true;
            break;
          }
        } else {
          lambda *= 8.0;
          if (lambda > 1e4) break;
        }
      }
      if (!moved || (converged && round > 0)) break;
    }
  }
  // Final statistics at the solution with fresh matches.
  {
    const double range = params_.search_range_px;
    matchAll(cur, T, 0, n_fine, range);
    evaluate(cur, T, n_fine, params_.huber_px, T.translation(), &e);
  }

  out->T_cur_prev = T;
  out->T_cur_prev_visual = T;
  if (w_t > 0.0 && e.matched >= 6) {
    // Remove the translation prior: Newton step of the remaining cost (edges + rotation
    // prior) from the solution, where its gradient is minus the translation prior's.
    const Eigen::Vector3d t = T.translation();
    const Vector6d g_p = w_t * translationJacobian(t).transpose() * (t - t_guess);
    Matrix6d H = e.H;
    if (use_prior) H.bottomRightCorner<3, 3>() += rot_prior->weight * Eigen::Matrix3d::Identity();
    for (int k = 0; k < 6; ++k) H(k, k) += 1e-12 + 1e-9 * H.trace();
    const Vector6d dx = H.ldlt().solve(g_p);
    if (dx.allFinite()) out->T_cur_prev_visual = expSE3(dx) * T;
  }
  out->used_points = e.used;
  out->matched_points = e.matched;
  out->inliers = e.inliers;
  out->rms_px = e.inliers > 0 ? std::sqrt(e.sq_inlier / e.inliers) : 0.0;
  out->quality = n_fine > 0 ? std::min(1.0, static_cast<double>(e.inliers) / n_fine) : 0.0;
  // Covariance from the Gauss-Newton Hessian, inflated when residuals exceed the model.
  Matrix6d H = e.H;
  const double dof = std::max(1, e.matched - 6);
  const double s2 = std::max(1.0, e.chi2 / dof);
  for (int k = 0; k < 6; ++k) H(k, k) += 1e-12 + 1e-9 * H.trace();
  out->cov = H.ldlt().solve(Matrix6d::Identity()) * s2;

  const double rot = rotationAngle(T.linear());
  if (!T.matrix().allFinite()) {
    out->failure = "solution not finite";
  } else if (e.inliers < params_.min_matches) {
    out->failure = "too few matches";
  } else if (out->quality < params_.min_quality) {
    out->failure = "tracking quality too low";
  } else if (rot > params_.max_rotation_rad) {
    out->failure = "rotation diverged";
  } else if (T.translation().norm() * median_rho_ > params_.max_translation_rel) {
    out->failure = "translation diverged";
  } else {
    out->ok = true;
  }
  return out->ok;
}

}  // namespace twv
