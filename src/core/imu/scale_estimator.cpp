#include "thin_wire_vo/core/imu/scale_estimator.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "thin_wire_vo/core/common/lie.h"

namespace twv {
namespace {

constexpr double kMaxFrameGapS = 1.0;       // s, a larger jump between frames breaks the chain
constexpr double kDeltaStampTolS = 1e-4;    // s, delta duration vs frame interval
constexpr double kHuber = 2.5;              // sigmas
constexpr double kMaxValidRelSigma = 0.25;  // beyond this the estimate is not reported

}  // namespace

ScaleEstimator::ScaleEstimator(const ImuParams& params) : p_(params) {
  g_odom_ = Eigen::Vector3d(0, 0, -p_.gravity_mps2);
  const int n = std::max(1, p_.scale_span_count);
  const double lo = std::max(1e-3, std::min(p_.scale_span_min_s, p_.scale_span_max_s));
  const double hi = std::max(lo, p_.scale_span_max_s);
  for (int i = 0; i < n; ++i)
    spans_.push_back(n == 1 ? hi : lo * std::pow(hi / lo, static_cast<double>(i) / (n - 1)));
}

void ScaleEstimator::setGravity(const Eigen::Vector3d& g) {
  if (g.allFinite() && g.norm() > 1.0) g_odom_ = g;
}

void ScaleEstimator::setExtrinsic(const Eigen::Isometry3d& T_cam_imu) {
  R_cam_imu_ = T_cam_imu.linear();
  t_cam_imu_ = T_cam_imu.translation();
}

Eigen::Vector3d ScaleEstimator::gravityOdom() const {
  const Eigen::Vector3d tilt(est_.gravity_tilt_rad.x(), est_.gravity_tilt_rad.y(), 0.0);
  return expSO3(tilt) * g_odom_;
}

void ScaleEstimator::breakTrajectory() { frames_.clear(); }

void ScaleEstimator::Accum::forget(double lambda) {
  info *= lambda;
  eta *= lambda;
  vv *= lambda;
  rows *= lambda;
}

void ScaleEstimator::Accum::rescale(double factor) {
  // The dependent variable (visual acceleration) scales by factor.
  eta *= factor;
  vv *= factor * factor;
}

void ScaleEstimator::Accum::shiftOrigin(double dtau) {
  // 1/s(tau) = a + c (tau - tau0) = a' + c (tau - tau0 - dtau) with a = a' - c dtau:
  // y_old = P y_new, P = I except P(0, 6) = -dtau; info' = P^T info P, eta' = P^T eta.
  if (dtau == 0.0) return;
  info.col(6) -= dtau * info.col(0);
  info.row(6) -= dtau * info.row(0);
  eta(6) -= dtau * eta(0);
}

void ScaleEstimator::reset() {
  frames_.clear();
  long_ = Accum();
  short_ = Accum();
  acc2_ = acc_n_ = 0.0;
  acc_sum_.setZero();
  y_.setZero();
  have_solution_ = false;
  est_ = ScaleEstimate();
}

void ScaleEstimator::rescaleVisual(double factor) {
  if (!std::isfinite(factor) || factor <= 0.0) return;
  for (auto& f : frames_) f.c *= factor;
  // The dependent variable (visual acceleration) scales by factor, and so does y.
  long_.rescale(factor);
  short_.rescale(factor);
  y_ *= factor;
  if (have_solution_) solve();
}

int ScaleEstimator::findFrame(double t_target, int before) const {
  // Closest frame to t_target among [0, before).
  int lo = 0, hi = before;  // first with t >= target in [lo, hi)
  while (lo < hi) {
    const int mid = (lo + hi) / 2;
    if (frames_[mid].t < t_target)
      lo = mid + 1;
    else
      hi = mid;
  }
  int best = -1;
  double best_d = 1e300;
  for (int c : {lo - 1, lo}) {
    if (c < 0 || c >= before) continue;
    const double dd = std::abs(frames_[c].t - t_target);
    if (dd < best_d) best_d = dd, best = c;
  }
  return best;
}

bool ScaleEstimator::deltaBetween(int a, int b, ImuDelta* d) const {
  if (b <= a) return false;
  if (!frames_[a + 1].delta_ok) return false;
  *d = frames_[a + 1].delta;
  for (int q = a + 2; q <= b; ++q) {
    if (!frames_[q].delta_ok) return false;
    *d = compose(*d, frames_[q].delta);
  }
  return true;
}

void ScaleEstimator::addFrame(double t, const Eigen::Vector3d& c, const Eigen::Matrix3d& R_odom_cam,
                              const ImuDelta& delta) {
  if (!std::isfinite(t) || !c.allFinite() || !R_odom_cam.allFinite()) return;
  double dt_frame = 0.0;
  if (!frames_.empty()) {
    dt_frame = t - frames_.back().t;
    if (dt_frame <= 0.0) return;
    if (dt_frame > kMaxFrameGapS) {
      breakTrajectory();
      dt_frame = 0.0;
    }
  }
  Frame f;
  f.t = t;
  f.c = c;
  f.R_odom_imu = R_odom_cam * R_cam_imu_;
  f.l = R_odom_cam * t_cam_imu_;
  if (!frames_.empty()) {
    f.delta = delta;
    // Normalise to zero accel bias (dv, dp are exactly linear in it) so pieces compose.
    f.delta.dv -= delta.J_v_ba * delta.bias_accel;
    f.delta.dp -= delta.J_p_ba * delta.bias_accel;
    f.delta.bias_accel.setZero();
    f.delta_ok = delta.valid() && delta.accel_saturated == 0 &&
                 std::abs(delta.dt_s - dt_frame) < kDeltaStampTolS;
  }
  f.tau = est_.excited_time_s;  // advanced below if this frame is excited
  frames_.push_back(f);
  const double keep_s = 3.0 * spans_.back() + 0.2;
  while (frames_.size() > 2 && frames_.front().t < t - keep_s) frames_.pop_front();

  // Triplets ending at this frame.
  struct Row {
    Eigen::Matrix<double, 3, kN> A;  // [b, M, G, b (tau_j - tau_now)]
    int j = 0;                       // middle frame
    Eigen::Vector3d b;               // inertial side without bias/tilt terms, m/s^2
    Eigen::Vector3d vis;             // visual side, visual units / s^2
    Eigen::Vector3d a_lin;           // estimated linear acceleration of the IMU, m/s^2
  };
  std::vector<Row> rows;
  const int k = static_cast<int>(frames_.size()) - 1;
  const Frame& fk = frames_[k];
  Eigen::Matrix<double, 3, 2> G;  // d g / d tilt (about odom x, y): g(tilt) ~ g - [g]x tilt
  G = -skew(g_odom_).leftCols<2>();
  for (double T : spans_) {
    const int j = findFrame(t - T, k);
    if (j < 0) continue;
    const double dt2 = fk.t - frames_[j].t;
    if (dt2 < 0.5 * T || dt2 > 1.5 * T) continue;
    const int i = findFrame(frames_[j].t - T, j);
    if (i < 0) continue;
    const double dt1 = frames_[j].t - frames_[i].t;
    if (dt1 < 0.5 * T || dt1 > 1.5 * T) continue;
    ImuDelta dij, djk;
    if (!deltaBetween(i, j, &dij) || !deltaBetween(j, k, &djk)) {
      ++est_.skipped;
      continue;
    }
    const Frame& fi = frames_[i];
    const Frame& fj = frames_[j];
    const double Tm = 0.5 * (dt1 + dt2);
    const Eigen::Vector3d vis = ((fk.c - fj.c) / dt2 - (fj.c - fi.c) / dt1) / Tm;
    const Eigen::Vector3d lev = ((fk.l - fj.l) / dt2 - (fj.l - fi.l) / dt1) / Tm;
    const Eigen::Vector3d imu =
        (fi.R_odom_imu * dij.dv + fj.R_odom_imu * djk.dp / dt2 - fi.R_odom_imu * dij.dp / dt1) / Tm;
    const Eigen::Matrix3d M = (fi.R_odom_imu * dij.J_v_ba + fj.R_odom_imu * djk.J_p_ba / dt2 -
                               fi.R_odom_imu * dij.J_p_ba / dt1) /
                              Tm;
    Row r;
    r.b = g_odom_ + imu - lev;  // m/s^2
    r.A.col(0) = r.b;
    r.A.middleCols<3>(1) = M;
    r.A.middleCols<2>(4) = G;
    r.A.col(6).setZero();  // set once the clock of this frame is known
    r.j = j;
    r.vis = vis;  // visual units / s^2
    r.a_lin = r.b;
    if (est_.valid) r.a_lin += M * est_.accel_bias + G * est_.gravity_tilt_rad;
    rows.push_back(r);
  }
  if (rows.empty()) return;

  // Excitation = spread of the linear acceleration about its running mean (constant terms such
  // as an unestimated bias or tilt are no excitation).
  const Eigen::Vector3d acc_mean =
      acc_n_ > 0.0 ? Eigen::Vector3d(acc_sum_ / acc_n_) : Eigen::Vector3d::Zero();
  double acc2 = 0.0;
  for (const Row& r : rows) acc2 += (r.a_lin - acc_mean).squaredNorm();
  const bool excited = std::sqrt(acc2 / rows.size()) >= 0.5 * p_.scale_min_excitation_mps2;
  if (excited) {
    // Forget only while moving: VO scale drifts with motion, not with time.
    const double lambda = std::exp(-dt_frame / std::max(1e-3, p_.scale_forget_s));
    long_.forget(lambda);
    if (twoWindows()) short_.forget(std::exp(-dt_frame / std::max(1e-3, p_.scale_short_forget_s)));
    acc2_ *= lambda;
    acc_sum_ *= lambda;
    acc_n_ *= lambda;
    est_.excited_time_s += dt_frame;
    frames_.back().tau = est_.excited_time_s;
    // Keep the unknowns' origin at the newest frame (1/s_now stays the first unknown).
    long_.shiftOrigin(dt_frame);
    short_.shiftOrigin(dt_frame);
    y_(0) += dt_frame * y_(6);
  }
  for (Row& r : rows) r.A.col(6) = r.b * (frames_[r.j].tau - est_.excited_time_s);

  const double chi_scale = std::max(1.0, est_.residual_rms_mps2 / p_.scale_meas_sigma_mps2);
  for (const Row& r : rows) {
    double w = 1.0;
    if (est_.valid) {
      // Residual in m/s^2.
      const double e = est_.scale * (r.vis - r.A * y_).norm() /
                       (std::sqrt(3.0) * p_.scale_meas_sigma_mps2 * chi_scale);
      if (e > kHuber) {
        w = kHuber / e;
        ++est_.outliers;
      }
    }
    for (Accum* a : {&long_, &short_}) {
      if (a == &short_ && !twoWindows()) continue;
      a->info += w * r.A.transpose() * r.A;
      a->eta += w * r.A.transpose() * r.vis;
      a->vv += w * r.vis.squaredNorm();
      a->rows += 3.0 * w;
    }
    acc2_ += r.a_lin.squaredNorm();
    acc_sum_ += r.a_lin;
    acc_n_ += 1.0;
    ++est_.triplets;
  }
  solve();
}

// Unknowns y = [1/s, ba/s, tilt/s]: the equations are written as
//   vis = (1/s) b + M (ba/s) + G (tilt/s),
// with the noisy visual acceleration as the dependent variable. Regressing the other way
// (vis as regressor) would shrink s by var(noise)/var(signal) of the visual accelerations
// (errors in variables: several % with mm-level VO noise over 0.15 s spans), whereas the
// inertial side is accurate. Rows all carry the metric noise scale_meas_sigma_mps2, i.e.
// (scale_meas_sigma/s) in visual units; the priors on ba and tilt become priors on ba/s and
// tilt/s of width sigma/s, so s cancels from the normal equations.
// Scale from 1/s, residual rms (visual units^2 -> m^2/s^4) from the visual chi2 over `rows`
// equations with `params` unknowns; returns the sigma inflation: reduced chi2 (at least 1)
// times the number of spans (triplets of the different spans share their newest frame:
// counted as one).
double ScaleEstimator::finish(double inv_s, double chi2_vis, double rows, int params,
                              Solution* out) const {
  out->scale = inv_s > 0.0 ? 1.0 / inv_s : std::numeric_limits<double>::infinity();
  out->positive = inv_s > 0.0 && std::isfinite(out->scale);
  const double res2 = out->positive && rows > 0.0 ? chi2_vis * out->scale * out->scale / rows : 0.0;
  out->residual_rms = std::sqrt(res2);
  const double dof_ratio = rows > params ? rows / (rows - params) : 1.0;
  const double s2 = p_.scale_meas_sigma_mps2 * p_.scale_meas_sigma_mps2;
  return std::max(1.0, res2 * dof_ratio / s2) * static_cast<double>(spans_.size());
}

ScaleEstimator::Solution ScaleEstimator::solveWindow(const Accum& a) const {
  Solution out;
  const double s2 = p_.scale_meas_sigma_mps2 * p_.scale_meas_sigma_mps2;
  Mat H = a.info / s2;
  H(0, 0) += 1e-12;  // keeps H invertible before any excitation; negligible afterwards
  const double ib = 1.0 / (p_.accel_bias_sigma_mps2 * p_.accel_bias_sigma_mps2);
  for (int q = 1; q <= 3; ++q) H(q, q) += ib;
  const double sig_t = p_.gravity_tilt_sigma_deg * M_PI / 180.0;
  const double it = p_.scale_refine_gravity ? 1.0 / (sig_t * sig_t) : 1e12;
  H(4, 4) += it;
  H(5, 5) += it;
  // Drift: the relative rate -c s has the prior sigma scale_drift_sigma_per_s (s cancels as
  // for the bias and tilt priors); 0 pins c to zero (constant scale in the window).
  const double sd = p_.scale_drift_sigma_per_s;
  H(6, 6) += sd > 0.0 ? 1.0 / (sd * sd) : 1e12;
  const Eigen::LDLT<Mat> ldlt(H);
  if (ldlt.info() != Eigen::Success) return out;
  const Vec y = ldlt.solve(a.eta / s2);
  if (!y.allFinite()) return out;
  out.ok = true;
  out.y = y;
  const double chi2_vis = std::max(0.0, a.vv - 2.0 * y.dot(a.eta) + y.dot(a.info * y));
  const double inflation = finish(y(0), chi2_vis, a.rows, kN, &out);
  // Information of y in visual units is s^2 H; var(s) = s^4 var(1/s) = s^2 (H^-1)_00.
  const Mat cov = ldlt.solve(Mat::Identity());
  out.rel_sigma = out.positive ? std::sqrt(std::max(0.0, cov(0, 0) * inflation))
                               : std::numeric_limits<double>::infinity();
  return out;
}

ScaleEstimator::Solution ScaleEstimator::solveScaleOnly(const Accum& a, const Vec& u) const {
  // vis = (1/s) (b + M ba + G tilt) with ba, tilt given: the regressor is A u.
  Solution out;
  const double s2 = p_.scale_meas_sigma_mps2 * p_.scale_meas_sigma_mps2;
  const double uu = u.dot(a.info * u), ue = u.dot(a.eta);
  if (!(uu > 0.0) || !std::isfinite(ue)) return out;
  const double inv_s = ue / uu;
  out.ok = true;
  out.y = inv_s * u;
  const double inflation = finish(inv_s, std::max(0.0, a.vv - inv_s * ue), a.rows, 1, &out);
  out.rel_sigma =
      out.positive ? std::sqrt(s2 / uu * inflation) : std::numeric_limits<double>::infinity();
  return out;
}

void ScaleEstimator::solve() {
  const Solution L = solveWindow(long_);
  if (!L.ok) return;
  // The short window estimates the scale only, with the accelerometer bias and the gravity
  // tilt of the long one: those are constant (or slow), only the VO's scale drifts.
  Solution S;
  if (twoWindows() && L.positive) {
    Vec u = L.y * L.scale;  // [1, ba, tilt]
    u(0) = 1.0;
    S = solveScaleOnly(short_, u);
  }
  double w = 0.0, z = 0.0;
  double rel_var = L.rel_sigma * L.rel_sigma;
  double residual = L.residual_rms;
  if (L.positive && S.positive && std::isfinite(S.rel_sigma) && std::isfinite(L.rel_sigma)) {
    // Absolute variances of the two windows and of their difference (nested exponential
    // windows over the same data: cov(s, l) = 2 v_s v_l / (v_s + v_l) of the information-form
    // variances, var(s) = v_s / 2, var(l) = v_l / 2).
    const double vs = std::pow(S.rel_sigma * S.scale, 2), vl = std::pow(L.rel_sigma * L.scale, 2);
    const double vd =
        std::max(0.5 * (vs + vl) - 2.0 * vs * vl / std::max(1e-300, vs + vl), 1e-4 * vs);
    const double d = S.scale - L.scale;
    z = std::abs(d) / std::sqrt(vd);
    w = std::min(1.0, std::max(0.0, z - p_.scale_switch_sigmas));
    if (w > 0.0) {
      const double s = L.scale + w * d;
      rel_var = ((1.0 - w) * vl + w * vs + w * (1.0 - w) * d * d) / (s * s);
      residual = (1.0 - w) * L.residual_rms + w * S.residual_rms;
    }
  }
  have_solution_ = true;
  est_.scale_long = L.scale;
  est_.scale_short = S.positive ? S.scale : est_.scale_long;
  est_.short_weight = w;
  est_.switch_z = z;

  // The blend of the scales (not of 1/s) is reported, bias and tilt are the long window's.
  const bool positive = L.positive;
  if (positive) {
    est_.scale = L.scale + w * (est_.scale_short - L.scale);
    est_.accel_bias = L.y.segment<3>(1) * L.scale;
    est_.gravity_tilt_rad = L.y.segment<2>(4) * L.scale;
    est_.drift_per_s = -L.y(6) * L.scale;
    y_ = L.y * (L.scale / est_.scale);
  } else {
    est_.scale = std::numeric_limits<double>::infinity();
    y_ = L.y;
  }
  est_.residual_rms_mps2 = residual;
  est_.rel_sigma = positive ? std::sqrt(rel_var) : std::numeric_limits<double>::infinity();
  est_.sigma = est_.rel_sigma * est_.scale;
  est_.excitation_mps2 =
      acc_n_ > 0.0 ? std::sqrt(std::max(0.0, acc2_ / acc_n_ - (acc_sum_ / acc_n_).squaredNorm()))
                   : 0.0;
  est_.valid =
      positive && est_.excited_time_s >= p_.scale_min_time_s && est_.rel_sigma < kMaxValidRelSigma;
  const double exc =
      std::min(1.0, est_.excitation_mps2 / std::max(1e-6, p_.scale_min_excitation_mps2));
  const double q = est_.rel_sigma / std::max(1e-6, p_.scale_target_rel_sigma);
  est_.confidence = est_.valid ? exc / (1.0 + q * q) : 0.0;
  est_.converged = est_.valid && est_.rel_sigma <= p_.scale_target_rel_sigma &&
                   est_.excitation_mps2 >= p_.scale_min_excitation_mps2;
}

}  // namespace twv
