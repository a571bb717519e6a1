#include "thin_wire_vo/core/imu/imu_init.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "thin_wire_vo/core/common/lie.h"

namespace twv {

bool imuWindowStats(const ImuBuffer& buf, double t0_imu, double t1_imu, double block_s,
                    ImuWindowStats* out) {
  *out = ImuWindowStats();
  const auto [first, last] = buf.range(t0_imu, t1_imu);
  if (last - first < 2) return false;
  const auto& s = buf.samples();
  Eigen::Vector3d sg = Eigen::Vector3d::Zero(), sa = Eigen::Vector3d::Zero();
  for (size_t i = first; i < last; ++i) {
    sg += s[i].s.gyro;
    sa += s[i].s.accel;
    if (s[i].flags) ++out->saturated;
    if (i > first) out->max_gap_s = std::max(out->max_gap_s, s[i].s.t - s[i - 1].s.t);
  }
  const double n = static_cast<double>(last - first);
  out->n = static_cast<int>(last - first);
  out->t0_imu = s[first].s.t;
  out->t1_imu = s[last - 1].s.t;
  out->mean_gyro = sg / n;
  out->mean_accel = sa / n;
  double vg = 0.0, va = 0.0;
  for (size_t i = first; i < last; ++i) {
    vg += (s[i].s.gyro - out->mean_gyro).squaredNorm();
    va += (s[i].s.accel - out->mean_accel).squaredNorm();
  }
  out->gyro_std_radps = std::sqrt(vg / (n - 1.0));
  out->accel_std_mps2 = std::sqrt(va / (n - 1.0));

  // Block means, and the spread of the samples within their block. The variance of the block
  // means contains within-block noise / n: removing it (one-way ANOVA) leaves the
  // low-frequency part, i.e. body motion, whatever the sensor's white noise or vibration.
  const double bs = block_s > 0.0 ? block_s : (t1_imu - t0_imu);
  std::vector<Eigen::Vector3d> bg, ba;
  std::vector<int> bn;
  double within_g = 0.0, within_a = 0.0;  // sum of squared deviations from the block means
  size_t blk_first = first;
  auto flush = [&](size_t end) {
    const int cnt = static_cast<int>(end - blk_first);
    if (cnt == 0) return;
    Eigen::Vector3d g = Eigen::Vector3d::Zero(), a = Eigen::Vector3d::Zero();
    for (size_t i = blk_first; i < end; ++i) g += s[i].s.gyro, a += s[i].s.accel;
    g /= cnt;
    a /= cnt;
    for (size_t i = blk_first; i < end; ++i) {
      within_g += (s[i].s.gyro - g).squaredNorm();
      within_a += (s[i].s.accel - a).squaredNorm();
    }
    bg.push_back(g);
    ba.push_back(a);
    bn.push_back(cnt);
    blk_first = end;
  };
  long cur = static_cast<long>(std::floor((s[first].s.t - out->t0_imu) / bs));
  for (size_t i = first; i < last; ++i) {
    const long blk = static_cast<long>(std::floor((s[i].s.t - out->t0_imu) / bs));
    if (blk != cur) flush(i);
    cur = blk;
  }
  flush(last);
  out->blocks = static_cast<int>(bg.size());
  if (bg.size() >= 2) {
    Eigen::Vector3d mg = Eigen::Vector3d::Zero(), ma = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < bg.size(); ++k) mg += bg[k], ma += ba[k];
    mg /= bg.size();
    ma /= ba.size();
    double sg = 0.0, sa = 0.0, inv_n = 0.0;
    for (size_t k = 0; k < bg.size(); ++k) {
      sg += (bg[k] - mg).squaredNorm();
      sa += (ba[k] - ma).squaredNorm();
      inv_n += 1.0 / bn[k];
    }
    const double nb = static_cast<double>(bg.size());
    inv_n /= nb;  // mean of 1/n over the blocks
    const double dof_within = std::max(1.0, n - nb);
    const double noise_g = within_g / dof_within * inv_n;  // expected noise in a block mean
    const double noise_a = within_a / dof_within * inv_n;
    out->gyro_block_std_radps = std::sqrt(std::max(0.0, sg / (nb - 1.0) - noise_g));
    out->accel_block_std_mps2 = std::sqrt(std::max(0.0, sa / (nb - 1.0) - noise_a));
  }
  return true;
}

double gyroSampleSigma(const ImuWindowStats& w, const ImuParams& p) {
  return std::max(p.gyro_noise_radps, w.gyro_std_radps / std::sqrt(3.0));
}

bool isStill(const ImuWindowStats& w, const ImuParams& p, double window_s) {
  if (w.n < 10 || w.saturated > 0 || w.max_gap_s > p.gap_threshold_s) return false;
  if (w.t1_imu - w.t0_imu < 0.8 * window_s) return false;
  if (w.blocks < 3) return false;
  return w.gyro_block_std_radps <= p.still_gyro_std_radps &&
         w.accel_block_std_mps2 <= p.still_accel_std_mps2 &&
         w.mean_gyro.norm() <= p.still_max_gyro_radps &&
         std::abs(w.mean_accel.norm() - p.gravity_mps2) <= p.still_accel_norm_tol_mps2;
}

void ImuInitializer::reset() {
  result_ = GravityInit();
  have_first_ = false;
  last_checked_t_ = -1e300;
}

bool ImuInitializer::update(const ImuBuffer& buf, GravityInit* out) {
  if (result_.ok) {
    if (out) *out = result_;
    return true;
  }
  if (buf.empty()) return false;
  const double t_new = buf.newestImu();
  // Restart the timeout when the clock jumped back (the buffer was cleared).
  if (!have_first_ || buf.oldestImu() < first_t_ - 1.0 || t_new < first_t_) {
    first_t_ = buf.oldestImu();
    have_first_ = true;
  }
  // Check at most every 1/20 of a window so calling per sample stays cheap.
  if (t_new - last_checked_t_ < 0.05 * p_.still_window_s) return false;
  last_checked_t_ = t_new;

  ImuWindowStats w;
  if (t_new - buf.oldestImu() >= 0.8 * p_.still_window_s &&
      imuWindowStats(buf, t_new - p_.still_window_s, t_new, p_.still_block_s, &w) &&
      isStill(w, p_, p_.still_window_s)) {
    result_.ok = true;
    result_.from_still = true;
    result_.t_imu = w.t1_imu;
    result_.up_imu = w.mean_accel.normalized();
    result_.gyro_bias = w.mean_gyro;
    // Per-axis sigma of a mean of n samples: the white noise measured in the window (per
    // axis; at least the configured one) over sqrt(n), or the residual sway of the block means,
    // whichever is larger. (The configured noise alone made a noisy MEMS gyro's bias look
    // 6x better known than it was, so that neither the tracking prior nor the visual bias
    // updates allowed for its error.)
    result_.gyro_bias_sigma_radps = std::max(w.gyro_block_std_radps / std::sqrt(3.0 * w.blocks),
                                             gyroSampleSigma(w, p_) / std::sqrt(1.0 * w.n));
    result_.accel_norm_mps2 = w.mean_accel.norm();
    if (out) *out = result_;
    return true;
  }

  if (t_new - first_t_ < p_.init_timeout_s) return false;
  // Moving initialisation over the last init_timeout_s.
  const double t0 = std::max(buf.oldestImu(), t_new - p_.init_timeout_s);
  const ImuDelta d =
      buf.integrateImuTime(t0, t_new, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  if (!d.valid() || d.accel_saturated > 0 || d.dt_s < 0.5 * p_.init_timeout_s) return false;
  // dv = integral of R_0t f dt = R_0*(v1 - v0) - g_0 T; with the mean acceleration small,
  // dv/T is the specific force of rest ("up" times g) in the frame at t0.
  const Eigen::Vector3d up0 = d.dv / d.dt_s;
  if (std::abs(up0.norm() - p_.gravity_mps2) > 2.0 * p_.still_accel_norm_tol_mps2) return false;
  result_.ok = true;
  result_.from_still = false;
  result_.t_imu = t_new;
  result_.up_imu = (d.dR.transpose() * up0).normalized();
  result_.gyro_bias.setZero();
  result_.gyro_bias_sigma_radps = p_.gyro_bias_sigma_radps;
  result_.accel_norm_mps2 = up0.norm();
  if (out) *out = result_;
  return true;
}

Eigen::Matrix3d gravityAlignedRotation(const Eigen::Vector3d& up_cam) {
  const Eigen::Vector3d z = up_cam.normalized();
  const Eigen::Vector3d forward(0, 0, 1), image_up(0, -1, 0);
  Eigen::Vector3d x = forward - forward.dot(z) * z;
  if (x.norm() < 0.05) {
    // Looking (nearly) straight down: the top of the image points forward; straight up: the
    // bottom does.
    const double sign = forward.dot(z) < 0.0 ? 1.0 : -1.0;
    x = sign * (image_up - image_up.dot(z) * z);
  }
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R_odom_cam;
  R_odom_cam.row(0) = x.transpose();
  R_odom_cam.row(1) = y.transpose();
  R_odom_cam.row(2) = z.transpose();
  return R_odom_cam;
}

GyroBiasTracker::GyroBiasTracker(const ImuParams& params) : p_(params) {
  P_ = Eigen::Matrix3d::Identity() * p_.gyro_bias_sigma_radps * p_.gyro_bias_sigma_radps;
}

void GyroBiasTracker::init(const Eigen::Vector3d& bias, double sigma) {
  bias_ = bias;
  P_ = Eigen::Matrix3d::Identity() * sigma * sigma;
  init_ = true;
}

void GyroBiasTracker::set(const Eigen::Vector3d& bias, const Eigen::Matrix3d& P) {
  if (!bias.allFinite() || !P.allFinite()) return;
  bias_ = bias;
  P_ = 0.5 * (P + P.transpose());
}

void GyroBiasTracker::propagate(double dt_s) {
  if (!(dt_s > 0.0)) return;
  const double q = p_.gyro_bias_walk_radps_sqrts * p_.gyro_bias_walk_radps_sqrts * dt_s;
  P_ += Eigen::Matrix3d::Identity() * q;
}

void GyroBiasTracker::updateStill(const Eigen::Vector3d& mean_gyro, int n, double sample_sigma) {
  if (n <= 0 || !mean_gyro.allFinite()) return;
  const double sig = sample_sigma > 0.0 ? sample_sigma : p_.gyro_noise_radps;
  const double r = sig * sig / n;
  const Eigen::Matrix3d S = P_ + Eigen::Matrix3d::Identity() * r;
  const Eigen::Matrix3d K = P_ * S.inverse();
  bias_ += K * (mean_gyro - bias_);
  P_ = (Eigen::Matrix3d::Identity() - K) * P_;
  init_ = true;
}

bool GyroBiasTracker::updateVisual(const ImuDelta& d, const Eigen::Matrix3d& R_vis) {
  if (!d.valid() || d.dt_s < 1e-3 || d.gyro_saturated > 0) return false;
  // Residual in the tangent space at the gyro estimate; the measurement model is
  // R_vis = dR Exp(J d_bias) + noise.
  const Eigen::Vector3d r = logSO3(d.dR.transpose() * R_vis);
  if (!r.allFinite() || r.norm() > p_.bias_outlier_rad) return false;
  // The delta was integrated with d.bias_gyro; correct for any change of the estimate since.
  const Eigen::Vector3d r_now = r - d.J_R_bg * (bias_ - d.bias_gyro);
  const Eigen::Matrix3d& H = d.J_R_bg;
  const double s2 = p_.visual_rotation_sigma_rad * p_.visual_rotation_sigma_rad;
  const Eigen::Matrix3d S = H * P_ * H.transpose() + Eigen::Matrix3d::Identity() * s2;
  const Eigen::Matrix3d S_inv = S.inverse();
  // 3-dof chi-square gate at 99.9 %.
  if (r_now.dot(S_inv * r_now) > 16.3) return false;
  const Eigen::Matrix3d K = P_ * H.transpose() * S_inv;
  bias_ += K * r_now;
  P_ = (Eigen::Matrix3d::Identity() - K * H) * P_;
  P_ = 0.5 * (P_ + P_.transpose());
  return true;
}

}  // namespace twv
