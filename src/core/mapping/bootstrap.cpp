#include "thin_wire_vo/core/mapping/bootstrap.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <opencv2/core/utility.hpp>

namespace twv {
namespace {

constexpr double kPi = 3.14159265358979323846;

inline double huberCost(double r, double k) {
  const double a = std::abs(r);
  return a <= k ? 0.5 * r * r : k * (a - 0.5 * k);
}

struct Pt {
  int id;               // keyframe point id
  Eigen::Vector3d ray;  // [xn, yn, 1]
  Eigen::Vector2f n;
  float grad_norm;
  double rho;
  double rho_prior;
  int obs = 0;
};

// Residual of keyframe point p in frame f under T (T_f_kf). Returns false if not matched.
struct Obs {
  double r;
  Eigen::Matrix<double, 1, 6> Jp;
  double Jd;
};

}  // namespace

Bootstrap::Bootstrap(const BootstrapParams& params) : params_(params) {}

void Bootstrap::start(const VoFrame& kf, double rho_median) {
  kf_ = kf;
  rho_median_ = rho_median > 0 ? rho_median : 0.25;
  frames_.clear();
  poses_.clear();
  t_last_stored_.setZero();
  active_ = params_.enable;
}

bool Bootstrap::offer(const VoFrame& f, const Eigen::Isometry3d& T_f_kf) {
  if (!active_) return false;
  const double moved = (T_f_kf.translation() - t_last_stored_).norm() * rho_median_;
  const double total = T_f_kf.translation().norm() * rho_median_;
  const bool trigger = total >= params_.trigger_parallax_rel &&
                       static_cast<int>(frames_.size()) + 1 >= params_.min_frames;
  if (moved >= params_.store_parallax_rel || trigger) {
    if (static_cast<int>(frames_.size()) >= params_.max_frames) {
      // Keep the spread: drop the second oldest (the oldest anchors the short baselines).
      frames_.erase(frames_.begin() + 1);
      poses_.erase(poses_.begin() + 1);
    }
    frames_.push_back(f);
    poses_.push_back(T_f_kf);
    t_last_stored_ = T_f_kf.translation();
  }
  return trigger;
}

bool Bootstrap::solve(const CameraModel& cam, BootstrapResult* res) {
  *res = BootstrapResult();
  active_ = false;
  const int K = static_cast<int>(frames_.size());
  if (K < params_.min_frames) return false;
  const float cmin = static_cast<float>(std::cos(params_.max_grad_angle_deg * kPi / 180.0));
  const float ratio = static_cast<float>(params_.max_grad_ratio);
  const double sl = 0.5;  // px, normalisation of residuals (relative weights only)
  const double hk = params_.huber_px;
  const int range = std::max(1, static_cast<int>(std::ceil(params_.search_range_px)));
  const double penalty = huberCost(params_.search_range_px + hk, hk);

  // Residual of point p in frame k at (T, rho); fills o when matched. *match: in = the
  // match to keep (>= 0) or -1 to search, out = the match used.
  auto observe = [&](const Pt& p, int k, const Eigen::Isometry3d& T, double rho, Obs* o,
                     int* match = nullptr) {
    const Eigen::Vector3d q = T.linear() * p.ray + T.translation() * rho;
    if (q.z() < 1e-6) return false;
    const double iz = 1.0 / q.z();
    const double ux = cam.fx * q.x() * iz + cam.cx, uy = cam.fy * q.y() * iz + cam.cy;
    const VoFrame& f = frames_[k];
    if (!(ux >= 1 && uy >= 1 && ux < f.edges.width - 1 && uy < f.edges.height - 1)) return false;
    const int id = match && *match >= 0
                       ? *match
                       : searchAlongNormal(f, 0, static_cast<float>(ux), static_cast<float>(uy),
                                           p.n, p.grad_norm, range, cmin, ratio);
    if (match) *match = id;
    if (id < 0) return false;
    if (!o) return true;
    const Eigen::Vector2d n = f.normal[id].cast<double>();
    const Eigen::Vector2f& m = f.edges.points[id].pos_undist_px;
    o->r = n.x() * (ux - m.x()) + n.y() * (uy - m.y());
    const Eigen::Vector3d gq(n.x() * cam.fx * iz, n.y() * cam.fy * iz,
                             -(n.x() * cam.fx * q.x() + n.y() * cam.fy * q.y()) * iz * iz);
    o->Jp.head<3>() = rho * gq.transpose();
    o->Jp.tail<3>() = q.cross(gq).transpose();
    o->Jd = gq.dot(T.translation());
    return true;
  };

  // Candidate points: kept keyframe points, stride-subsampled.
  std::vector<Pt> all;
  for (int i = 0; i < kf_.numPoints(); ++i) {
    const EdgePoint& e = kf_.edges.points[i];
    if (e.filtered || e.centre_line || !(e.grad_norm > 0.f)) continue;
    Pt p;
    p.id = i;
    const Eigen::Vector2d xn = cam.pixelToNormalized(e.pos_undist_px.cast<double>());
    p.ray = Eigen::Vector3d(xn.x(), xn.y(), 1.0);
    p.n = kf_.normal[i];
    p.grad_norm = e.grad_norm;
    p.rho = p.rho_prior = rho_median_;
    all.push_back(p);
  }
  if (all.empty()) return false;

  // Plane sweep: the inverse depth minimising the summed robust cost over the frames.
  const int S = std::max(8, params_.sweep_steps);
  const double rho_max = params_.sweep_max_rel * rho_median_;
  auto sweep = [&](Pt* p, const std::vector<Eigen::Isometry3d>& T) {
    double best = 1e30, best_rho = rho_median_;
    int best_obs = 0;
    Obs o;
    for (int s = 0; s < S; ++s) {
      const double rho = (s + 0.5) / S * rho_max;
      double c = 0;
      int nobs = 0;
      for (int k = 0; k < K; ++k) {
        if (observe(*p, k, T[k], rho, &o)) {
          c += huberCost(o.r, hk);
          ++nobs;
        } else {
          c += penalty;
        }
      }
      if (c < best) {
        best = c;
        best_rho = rho;
        best_obs = nobs;
      }
    }
    p->rho = p->rho_prior = best_rho;
    p->obs = best_obs;
  };
  std::vector<Pt> pts;
  {
    const int budget = std::max(50, params_.max_points);
    const double step = std::max(1.0, static_cast<double>(all.size()) / budget);
    std::vector<Pt> cand;
    for (double x = 0; x < all.size(); x += step) cand.push_back(all[static_cast<size_t>(x)]);
    cv::parallel_for_(cv::Range(0, static_cast<int>(cand.size())), [&](const cv::Range& range) {
      for (int i = range.start; i < range.end; ++i) sweep(&cand[i], poses_);
    });
    for (const Pt& p : cand)
      if (p.obs >= params_.min_observations) pts.push_back(p);
  }
  const int N = static_cast<int>(pts.size());
  if (N < 30) return false;

  // Gauss-Newton / LM on poses (6K) and inverse depths (N), depths eliminated (Schur).
  std::vector<Eigen::Isometry3d> T = poses_;
  const double prior_sigma = 2.0 * rho_median_;  // weak pull to the sweep value
  const double wprior = 1.0 / (prior_sigma * prior_sigma);
  struct Lin {
    double cost = 0;
    int obs = 0, inl = 0;
    double sq = 0;
  };
  const int P = 6 * K;
  Eigen::MatrixXd Hpp(P, P), S_(P, P);
  Eigen::VectorXd bp(P), bs(P);
  std::vector<double> Hdd(N), bd(N);
  std::vector<Eigen::Matrix<double, 6, Eigen::Dynamic>> Hpd(N);  // 6 x K per point
  // Correspondences: searched when `rematch`, else the stored ones are kept so that the
  // LM acceptance test compares costs of the same residuals.
  std::vector<int> match(static_cast<size_t>(N) * K, -1);
  auto linearise = [&](const std::vector<Eigen::Isometry3d>& Tx, const std::vector<Pt>& px,
                       bool build, Lin* L, bool rematch) {
    *L = Lin();
    if (build) {
      Hpp.setZero();
      bp.setZero();
    }
    Obs o;
    for (int j = 0; j < N; ++j) {
      const Pt& p = px[j];
      if (build) {
        Hdd[j] = wprior;
        bd[j] = wprior * (p.rho - p.rho_prior);
        Hpd[j].setZero(6, K);
      }
      L->cost += 0.5 * wprior * (p.rho - p.rho_prior) * (p.rho - p.rho_prior);
      for (int k = 0; k < K; ++k) {
        int* mk = &match[static_cast<size_t>(j) * K + k];
        if (!rematch && *mk < 0) {
          L->cost += penalty;
          continue;
        }
        if (rematch) *mk = -1;
        if (!observe(p, k, Tx[k], p.rho, &o, mk)) {
          L->cost += penalty;
          continue;
        }
        ++L->obs;
        const double a = std::abs(o.r);
        L->cost += huberCost(o.r, hk);
        if (a <= hk) {
          ++L->inl;
          L->sq += o.r * o.r;
        }
        if (!build) continue;
        const double w = (a <= hk ? 1.0 : hk / a) / (sl * sl);
        Hpp.block<6, 6>(6 * k, 6 * k).noalias() += w * o.Jp.transpose() * o.Jp;
        bp.segment<6>(6 * k).noalias() += w * o.Jp.transpose() * o.r;
        Hpd[j].col(k).noalias() += w * o.Jp.transpose() * o.Jd;
        Hdd[j] += w * o.Jd * o.Jd;
        bd[j] += w * o.Jd * o.r;
      }
    }
  };
  auto normaliseScale = [&](std::vector<Eigen::Isometry3d>* Tx, std::vector<Pt>* px) {
    std::vector<double> r(px->size());
    for (size_t j = 0; j < px->size(); ++j) r[j] = (*px)[j].rho;
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    const double med = r[r.size() / 2];
    if (!(med > 0)) return;
    const double s = rho_median_ / med;  // rho *= s, t /= s
    for (Pt& p : *px) {
      p.rho *= s;
      p.rho_prior *= s;
    }
    for (Eigen::Isometry3d& t : *Tx) t.translation() /= s;
  };
  normaliseScale(&T, &pts);
  Lin L, Ln;
  linearise(T, pts, true, &L, true);
  if (getenv("TWV_BS_DEBUG"))
    fprintf(stderr, "bs start cost %.2f obs %d inl %d N %d K %d\n", L.cost, L.obs, L.inl, N, K);
  double lambda = 1e-4;
  for (int it = 0; it < params_.iterations; ++it) {
    // Schur complement on the depths.
    S_ = Hpp;
    bs = bp;
    for (int j = 0; j < N; ++j) {
      const double inv = 1.0 / (Hdd[j] * (1.0 + lambda));
      for (int k = 0; k < K; ++k) {
        const Eigen::Matrix<double, 6, 1> a = Hpd[j].col(k);
        if (a.isZero(0)) continue;
        for (int l = 0; l < K; ++l) {
          const Eigen::Matrix<double, 6, 1> b = Hpd[j].col(l);
          if (b.isZero(0)) continue;
          S_.block<6, 6>(6 * k, 6 * l).noalias() -= inv * a * b.transpose();
        }
        bs.segment<6>(6 * k) -= inv * a * bd[j];
      }
    }
    for (int d = 0; d < P; ++d) S_(d, d) += lambda * S_(d, d) + 1e-9;
    const Eigen::VectorXd dp = S_.ldlt().solve(-bs);
    if (!dp.allFinite()) break;
    std::vector<Eigen::Isometry3d> Tn = T;
    std::vector<Pt> pn = pts;
    for (int k = 0; k < K; ++k) Tn[k] = expSE3(dp.segment<6>(6 * k)) * T[k];
    for (int j = 0; j < N; ++j) {
      double hd = 0;
      for (int k = 0; k < K; ++k) hd += Hpd[j].col(k).dot(dp.segment<6>(6 * k));
      const double dr = -(bd[j] + hd) / (Hdd[j] * (1.0 + lambda));
      pn[j].rho = std::min(rho_max * 2, std::max(1e-4, pts[j].rho + dr));
    }
    if (!getenv("TWV_BS_NONORM")) normaliseScale(&Tn, &pn);
    linearise(Tn, pn, false, &Ln, false);
    if (getenv("TWV_BS_DEBUG"))
      fprintf(stderr, "bs it %d lambda %g cost %.2f -> %.2f |dp| %g obs %d inl %d\n", it, lambda,
              L.cost, Ln.cost, dp.norm(), Ln.obs, Ln.inl);
    if (Ln.cost < L.cost) {
      T.swap(Tn);
      pts.swap(pn);
      lambda = std::max(1e-7, lambda * 0.3);
      linearise(T, pts, true, &L, true);  // re-match at the new estimate
    } else {
      lambda *= 10.0;
      if (lambda > 1e3) break;
    }
  }
  res->points = N;
  res->observations = L.obs;
  res->inlier_fraction = L.obs > 0 ? static_cast<double>(L.inl) / L.obs : 0.0;
  res->rms_px = L.inl > 0 ? std::sqrt(L.sq / L.inl) : 0.0;
  if (res->inlier_fraction < params_.min_inlier_fraction) return false;

  // Write the keyframe map: bundle points with their sigma, the others re-swept with the
  // refined poses (their depth given the now-consistent motion).
  std::vector<char> done(kf_.numPoints(), 0);
  for (int j = 0; j < N; ++j) {
    EdgePoint& e = kf_.edges.points[pts[j].id];
    e.inv_depth = static_cast<float>(pts[j].rho);
    const double sig = std::sqrt(1.0 / std::max(Hdd[j], 1e-12));
    e.inv_depth_sigma = static_cast<float>(std::max(sig, 0.02 * pts[j].rho + 1e-4));
    int nobs = 0;
    for (int k = 0; k < K; ++k) nobs += observe(pts[j], k, T[k], pts[j].rho, nullptr);
    e.matches = nobs;
    done[pts[j].id] = 1;
  }
  // The points are independent (each writes only its own EdgePoint): the sweep, most of this
  // once-per-map stall (~85 ms on one core for ~9000 points at 752x480), runs on all cores;
  // the result does not depend on the thread count.
  cv::parallel_for_(cv::Range(0, static_cast<int>(all.size())), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) {
      Pt& p = all[i];
      if (done[p.id]) continue;
      EdgePoint& e = kf_.edges.points[p.id];
      sweep(&p, T);
      e.matches = 0;
      if (p.obs >= params_.min_observations) {
        e.inv_depth = static_cast<float>(p.rho);
        // Resolution of the sweep as the uncertainty.
        e.inv_depth_sigma = static_cast<float>(std::max(rho_max / S, 0.05 * p.rho));
        e.matches = p.obs;
      } else {
        e.inv_depth = static_cast<float>(rho_median_);
        e.inv_depth_sigma = static_cast<float>(rho_median_);
      }
    }
  });
  kf_.has_depth = true;
  res->T_frame_kf = T;
  for (const VoFrame& f : frames_) res->stamps.push_back(f.stamp);
  res->ok = true;
  frames_.clear();
  poses_.clear();
  return true;
}

}  // namespace twv
