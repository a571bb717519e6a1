#include "thin_wire_vo/core/imu/velocity_filter.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace twv {
namespace {

// Innovation gate (chi-square, 3 dof, 99.9 %): a visual displacement this far from the
// prediction is a tracking glitch, not a velocity change the accelerometer missed.
constexpr double kGateChi2 = 16.3;
// This many rejected measurements in a row mean the filter, not the VO, is wrong: restart.
constexpr int kMaxRejectedRun = 5;

}  // namespace

VelocityFilter::VelocityFilter(const ImuParams& p) : p_(p) {}

void VelocityFilter::reset() {
  valid_ = false;
  v_.setZero();
  P_.setZero();
  dead_s_ = 0.0;
  rejected_run_ = 0;
}

void VelocityFilter::step(const Eigen::Matrix3d& R_j, const ImuDelta& d, const Eigen::Vector3d& g,
                          const Eigen::Vector3d& ba, const Eigen::Vector3d* dp_meas) {
  const double dt = d.dt_s;
  if (!d.valid() || !(dt > 0.0) || !R_j.allFinite() || !g.allFinite() || !ba.allFinite()) {
    reset();
    return;
  }
  const Eigen::Vector3d dv = d.dv + d.J_v_ba * ba;
  const Eigen::Vector3d dp = d.dp + d.J_p_ba * ba;
  if (dp_meas && dp_meas->allFinite()) {
    const Eigen::Vector3d z = (*dp_meas - 0.5 * g * dt * dt - R_j * dp) / dt;
    // Visual noise grows with speed (a fraction of the displacement per frame; the filter's
    // speed once known, so that a glitch does not widen its own gate); the floor covers sync
    // and extrinsic errors at walking pace.
    const double speed = valid_ ? v_.norm() : z.norm();
    const double sig = p_.velocity_meas_sigma_rel * speed + p_.velocity_meas_sigma_mps;
    const Eigen::Matrix3d Rm = Eigen::Matrix3d::Identity() * (sig * sig);
    // (Re)start from the measurement alone.
    auto restart = [&] {
      v_ = z;
      P_ = Rm;
      valid_ = true;
      dead_s_ = 0.0;
      rejected_run_ = 0;
      ++stats_.restarts;
    };
    if (!valid_) {
      restart();
    } else {
      const Eigen::Matrix3d S = P_ + Rm;
      const Eigen::LDLT<Eigen::Matrix3d> ldlt(S);
      const Eigen::Vector3d r = z - v_;
      const double chi2 = r.dot(ldlt.solve(r));
      if (chi2 <= kGateChi2) {
        const Eigen::Matrix3d K = ldlt.solve(P_).transpose();  // P S^-1 (both symmetric)
        v_ += K * r;
        P_ = (Eigen::Matrix3d::Identity() - K) * P_;
        P_ = 0.5 * (P_ + P_.transpose());
        dead_s_ = 0.0;
        rejected_run_ = 0;
        ++stats_.updates;
      } else if (++rejected_run_ >= kMaxRejectedRun) {
        restart();
      } else {
        ++stats_.rejected;
      }
    }
  }
  if (!valid_) return;
  dead_s_ += dt;
  if (dead_s_ > p_.velocity_max_dead_reckoning_s) {
    reset();
    return;
  }
  v_ += g * dt + R_j * dv;
  const double q = p_.velocity_random_walk_mps_sqrts;
  P_ += Eigen::Matrix3d::Identity() * (q * q * dt);
}

bool VelocityFilter::predictDisplacement(const Eigen::Matrix3d& R, const ImuDelta& d,
                                         const Eigen::Vector3d& g, const Eigen::Vector3d& ba,
                                         Eigen::Vector3d* dp_out, double* sigma_m) const {
  const double dt = d.dt_s;
  if (!valid_ || !d.valid() || !(dt > 0.0)) return false;
  *dp_out = v_ * dt + 0.5 * g * dt * dt + R * (d.dp + d.J_p_ba * ba);
  // Velocity uncertainty over the interval plus the random walk inside it (~dt^3 / 3).
  const double q = p_.velocity_random_walk_mps_sqrts;
  const double var = P_.trace() / 3.0 * dt * dt + q * q * dt * dt * dt / 3.0;
  *sigma_m = std::sqrt(std::max(0.0, var));
  return dp_out->allFinite();
}

}  // namespace twv
