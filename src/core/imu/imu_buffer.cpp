#include "thin_wire_vo/core/imu/imu_buffer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "thin_wire_vo/core/common/lie.h"

namespace twv {
namespace {

// This many consecutive too-old samples mean the IMU clock jumped back (bag loop, device
// restart): the buffer is cleared instead of rejecting the new timeline forever.
constexpr int kClockResetRun = 50;

bool finiteSample(const ImuSample& s) {
  return std::isfinite(s.t) && s.gyro.allFinite() && s.accel.allFinite();
}

struct Knot {
  double t;
  Eigen::Vector3d gyro, accel;
};

}  // namespace

const char* toString(ImuDeltaStatus s) {
  switch (s) {
    case ImuDeltaStatus::kOk:
      return "ok";
    case ImuDeltaStatus::kBadInterval:
      return "bad interval";
    case ImuDeltaStatus::kNoData:
      return "no IMU data for the interval start";
    case ImuDeltaStatus::kPending:
      return "IMU data not yet received for the interval end";
    case ImuDeltaStatus::kGap:
      return "gap in the IMU data";
  }
  return "?";
}

Eigen::Vector3d ImuDelta::meanRateImu() const {
  if (dt_s <= 0.0) return Eigen::Vector3d::Zero();
  return logSO3(dR) / dt_s;
}

ImuDelta compose(const ImuDelta& ab, const ImuDelta& bc) {
  ImuDelta d;
  d.status = !ab.valid() ? ab.status : bc.status;
  d.t0_imu = ab.t0_imu;
  d.t1_imu = bc.t1_imu;
  d.dt_s = ab.dt_s + bc.dt_s;
  const double dt_bc = bc.dt_s;
  d.dR = ab.dR * bc.dR;
  d.dv = ab.dv + ab.dR * bc.dv;
  d.dp = ab.dp + ab.dv * dt_bc + ab.dR * bc.dp;
  d.J_v_ba = ab.J_v_ba + ab.dR * bc.J_v_ba;
  d.J_p_ba = ab.J_p_ba + ab.J_v_ba * dt_bc + ab.dR * bc.J_p_ba;
  // dRab Exp(Jab e) dRbc Exp(Jbc e) = dRab dRbc Exp(dRbc^T Jab e) Exp(Jbc e).
  d.J_R_bg = bc.dR.transpose() * ab.J_R_bg + bc.J_R_bg;
  d.bias_gyro = ab.bias_gyro;
  d.bias_accel = ab.bias_accel;
  d.samples = ab.samples + bc.samples;
  d.gyro_saturated = ab.gyro_saturated + bc.gyro_saturated;
  d.accel_saturated = ab.accel_saturated + bc.accel_saturated;
  d.max_gap_s = std::max(ab.max_gap_s, bc.max_gap_s);
  return d;
}

bool parsePose(const std::string& text, Eigen::Isometry3d* T, std::string* error) {
  *T = Eigen::Isometry3d::Identity();
  std::istringstream is(text);
  double v[7];
  int n = 0;
  double x;
  while (is >> x) {
    if (n == 7) {
      if (error) *error = "pose '" + text + "' has more than 7 numbers (x y z qx qy qz qw)";
      return false;
    }
    v[n++] = x;
  }
  if (!is.eof()) {
    if (error) *error = "pose '" + text + "' contains a non-number";
    return false;
  }
  if (n == 0) return true;
  if (n != 7) {
    if (error) *error = "pose '" + text + "' needs 7 numbers (x y z qx qy qz qw)";
    return false;
  }
  for (double c : v) {
    if (!std::isfinite(c)) {
      if (error) *error = "pose '" + text + "' contains a non-finite number";
      return false;
    }
  }
  Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (std::abs(q.norm() - 1.0) > 1e-3) {
    if (error) *error = "pose '" + text + "' quaternion is not unit length";
    return false;
  }
  q.normalize();
  T->linear() = q.toRotationMatrix();
  T->translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return true;
}

ImuBuffer::ImuBuffer(const ImuParams& params) : p_(params) {}

void ImuBuffer::clear() {
  buf_.clear();
  consecutive_too_old_ = 0;
}

double ImuBuffer::oldestImu() const {
  return buf_.empty() ? std::numeric_limits<double>::quiet_NaN() : buf_.front().s.t;
}
double ImuBuffer::newestImu() const {
  return buf_.empty() ? std::numeric_limits<double>::quiet_NaN() : buf_.back().s.t;
}

ImuBuffer::Insert ImuBuffer::insert(const ImuSample& s) {
  if (!finiteSample(s)) {
    ++stats_.dropped_nonfinite;
    return Insert::kNonFinite;
  }
  if (!buf_.empty() && s.t < buf_.back().s.t - p_.buffer_duration_s) {
    if (++consecutive_too_old_ < kClockResetRun) {
      ++stats_.dropped_too_old;
      return Insert::kTooOld;
    }
    clear();
    ++stats_.clock_resets;
  }
  consecutive_too_old_ = 0;

  size_t idx;
  if (buf_.empty() || s.t > buf_.back().s.t + p_.duplicate_tolerance_s) {
    idx = buf_.size();
    buf_.push_back({s, 0});
  } else {
    auto it = std::lower_bound(buf_.begin(), buf_.end(), s.t,
                               [](const StoredImu& a, double t) { return a.s.t < t; });
    const bool dup_next = it != buf_.end() && it->s.t - s.t <= p_.duplicate_tolerance_s;
    const bool dup_prev =
        it != buf_.begin() && s.t - std::prev(it)->s.t <= p_.duplicate_tolerance_s;
    if (dup_next || dup_prev) {
      ++stats_.dropped_duplicate;
      return Insert::kDuplicate;
    }
    idx = static_cast<size_t>(it - buf_.begin());
    buf_.insert(it, {s, 0});
    ++stats_.out_of_order;
  }
  ++stats_.inserted;
  flagSaturation(idx);
  flagPlateaus(idx);
  trim();
  return Insert::kAdded;
}

void ImuBuffer::setFlag(size_t idx, uint8_t flag) {
  uint8_t& f = buf_[idx].flags;
  if (f & flag) return;
  f |= flag;
  if (flag == kImuGyroSaturated) ++stats_.gyro_saturated;
  if (flag == kImuAccelSaturated) ++stats_.accel_saturated;
}

void ImuBuffer::flagSaturation(size_t idx) {
  const ImuSample& s = buf_[idx].s;
  if (s.gyro.cwiseAbs().maxCoeff() >= p_.gyro_saturation_radps) setFlag(idx, kImuGyroSaturated);
  if (s.accel.cwiseAbs().maxCoeff() >= p_.accel_saturation_mps2) setFlag(idx, kImuAccelSaturated);
}

// A sensor at its range limit repeats the same extreme value: a run of equal values above a
// plausible magnitude is clipping even when the configured limit is unknown or wrong.
void ImuBuffer::flagPlateaus(size_t idx) {
  const int run_needed = std::max(2, p_.clip_run_samples);
  for (int which = 0; which < 2; ++which) {
    const double min_mag = which == 0 ? p_.clip_min_gyro_radps : p_.clip_min_accel_mps2;
    const uint8_t flag = which == 0 ? kImuGyroSaturated : kImuAccelSaturated;
    for (int a = 0; a < 3; ++a) {
      auto val = [&](size_t i) { return which == 0 ? buf_[i].s.gyro[a] : buf_[i].s.accel[a]; };
      const double v = val(idx);
      if (std::abs(v) < min_mag) continue;
      size_t lo = idx, hi = idx;
      while (lo > 0 && val(lo - 1) == v) --lo;
      while (hi + 1 < buf_.size() && val(hi + 1) == v) ++hi;
      if (static_cast<int>(hi - lo + 1) < run_needed) continue;
      for (size_t i = lo; i <= hi; ++i) setFlag(i, flag);
    }
  }
}

void ImuBuffer::trim() {
  const size_t cap = static_cast<size_t>(std::max(2, p_.buffer_max_samples));
  while (buf_.size() > cap) buf_.pop_front();
  const double t_min = buf_.back().s.t - p_.buffer_duration_s;
  while (buf_.size() > 2 && buf_.front().s.t < t_min) buf_.pop_front();
}

std::pair<size_t, size_t> ImuBuffer::range(double t0_imu, double t1_imu) const {
  auto cmp_lo = [](const StoredImu& a, double t) { return a.s.t < t; };
  auto cmp_hi = [](double t, const StoredImu& a) { return t < a.s.t; };
  const size_t first = static_cast<size_t>(
      std::lower_bound(buf_.begin(), buf_.end(), t0_imu, cmp_lo) - buf_.begin());
  const size_t last = static_cast<size_t>(
      std::upper_bound(buf_.begin(), buf_.end(), t1_imu, cmp_hi) - buf_.begin());
  return {first, std::max(first, last)};
}

bool ImuBuffer::interpolate(double t, ImuSample* out, uint8_t* flags) const {
  if (buf_.empty() || !std::isfinite(t)) return false;
  const StoredImu* a = nullptr;
  const StoredImu* b = nullptr;
  if (t <= buf_.front().s.t) {
    if (buf_.front().s.t - t > p_.max_extrapolation_s) return false;
    a = b = &buf_.front();
  } else if (t >= buf_.back().s.t) {
    if (t - buf_.back().s.t > p_.max_extrapolation_s) return false;
    a = b = &buf_.back();
  } else {
    auto it = std::lower_bound(buf_.begin(), buf_.end(), t,
                               [](const StoredImu& x, double tt) { return x.s.t < tt; });
    b = &*it;
    a = &*std::prev(it);
    if (b->s.t - a->s.t > p_.gap_threshold_s) return false;
  }
  out->t = t;
  if (a == b || b->s.t == t) {
    const StoredImu* c = b->s.t == t ? b : a;
    out->gyro = c->s.gyro;
    out->accel = c->s.accel;
    if (flags) *flags = c->flags;
    return true;
  }
  const double alpha = (t - a->s.t) / (b->s.t - a->s.t);
  out->gyro = (1.0 - alpha) * a->s.gyro + alpha * b->s.gyro;
  out->accel = (1.0 - alpha) * a->s.accel + alpha * b->s.accel;
  if (flags) *flags = a->flags | b->flags;
  return true;
}

ImuDelta ImuBuffer::integrate(double t0_cam, double t1_cam, const Eigen::Vector3d& bias_gyro,
                              const Eigen::Vector3d& bias_accel) const {
  return integrateImuTime(toImuTime(t0_cam), toImuTime(t1_cam), bias_gyro, bias_accel);
}

ImuDelta ImuBuffer::integrateImuTime(double t0, double t1, const Eigen::Vector3d& bias_gyro,
                                     const Eigen::Vector3d& bias_accel) const {
  ImuDelta d;
  d.t0_imu = t0;
  d.t1_imu = t1;
  d.bias_gyro = bias_gyro;
  d.bias_accel = bias_accel;
  if (!std::isfinite(t0) || !std::isfinite(t1) || t1 < t0) {
    d.status = ImuDeltaStatus::kBadInterval;
    return d;
  }
  d.dt_s = t1 - t0;
  if (buf_.empty() || t0 < buf_.front().s.t - p_.max_extrapolation_s) {
    d.status = ImuDeltaStatus::kNoData;
    return d;
  }
  if (t1 > buf_.back().s.t + p_.max_extrapolation_s) {
    d.status = ImuDeltaStatus::kPending;
    return d;
  }

  // Raw samples that shape the interval: from the last one at/before t0 to the first one
  // at/after t1 (clamped to the buffer when extrapolating).
  auto lb = [&](double t) {
    return static_cast<size_t>(
        std::lower_bound(buf_.begin(), buf_.end(), t,
                         [](const StoredImu& a, double tt) { return a.s.t < tt; }) -
        buf_.begin());
  };
  size_t lo = lb(t0);
  if (lo == buf_.size() || (buf_[lo].s.t > t0 && lo > 0)) lo = lo == 0 ? 0 : lo - 1;
  lo = std::min(lo, buf_.size() - 1);
  size_t hi = std::min(lb(t1), buf_.size() - 1);
  double max_gap = std::max(0.0, std::max(buf_.front().s.t - t0, t1 - buf_.back().s.t));
  for (size_t i = lo; i <= hi; ++i) {
    ++d.samples;
    if (buf_[i].flags & kImuGyroSaturated) ++d.gyro_saturated;
    if (buf_[i].flags & kImuAccelSaturated) ++d.accel_saturated;
    if (i > lo) max_gap = std::max(max_gap, buf_[i].s.t - buf_[i - 1].s.t);
  }
  d.max_gap_s = max_gap;

  // Knots: interpolated ends plus every sample strictly inside. Interpolation at the ends is
  // done here (not with interpolate()) so that gaps are reported, not silently refused.
  auto valueAt = [&](double t, Knot* k) {
    k->t = t;
    if (t <= buf_.front().s.t) {
      k->gyro = buf_.front().s.gyro;
      k->accel = buf_.front().s.accel;
    } else if (t >= buf_.back().s.t) {
      k->gyro = buf_.back().s.gyro;
      k->accel = buf_.back().s.accel;
    } else {
      const size_t j = lb(t);
      const StoredImu& b = buf_[j];
      const StoredImu& a = buf_[j - 1];
      const double alpha = (t - a.s.t) / (b.s.t - a.s.t);
      k->gyro = (1.0 - alpha) * a.s.gyro + alpha * b.s.gyro;
      k->accel = (1.0 - alpha) * a.s.accel + alpha * b.s.accel;
    }
  };
  Knot prev;
  valueAt(t0, &prev);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  auto step = [&](const Knot& next) {
    const double dt = next.t - prev.t;
    if (dt <= 0.0) return;
    // Trapezoidal rule: exact for a constant rate and for a constant acceleration in the
    // start frame.
    const Eigen::Vector3d w = 0.5 * (prev.gyro + next.gyro) - bias_gyro;
    const Eigen::Vector3d phi = w * dt;
    const Eigen::Matrix3d E = expSO3(phi);
    const Eigen::Matrix3d R_a = d.dR;
    const Eigen::Matrix3d R_b = d.dR * E;
    const Eigen::Vector3d acc =
        0.5 * (R_a * (prev.accel - bias_accel) + R_b * (next.accel - bias_accel));
    const Eigen::Matrix3d dacc_dba = -0.5 * (R_a + R_b);
    d.dp += d.dv * dt + 0.5 * acc * dt * dt;
    d.J_p_ba += d.J_v_ba * dt + 0.5 * dacc_dba * dt * dt;
    d.dv += acc * dt;
    d.J_v_ba += dacc_dba * dt;
    // Right Jacobian of SO(3) to first order.
    d.J_R_bg = E.transpose() * d.J_R_bg - (I - 0.5 * skew(phi)) * dt;
    d.dR = R_b;
    prev = next;
  };
  for (size_t i = lo; i <= hi; ++i) {
    const double ti = buf_[i].s.t;
    if (ti <= t0 || ti >= t1) continue;
    step(Knot{ti, buf_[i].s.gyro, buf_[i].s.accel});
  }
  Knot end;
  valueAt(t1, &end);
  step(end);
  // Re-orthonormalise against round-off over long intervals.
  Eigen::Quaterniond q(d.dR);
  d.dR = q.normalized().toRotationMatrix();

  d.status = max_gap > p_.gap_threshold_s ? ImuDeltaStatus::kGap : ImuDeltaStatus::kOk;
  return d;
}

}  // namespace twv
