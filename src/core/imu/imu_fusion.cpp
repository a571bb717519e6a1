#include "thin_wire_vo/core/imu/imu_fusion.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "thin_wire_vo/core/common/lie.h"

namespace twv {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
// Without known gravity "up" is a guess (camera -y, then the last ground normal): allow this
// much tilt of the ground relative to it.
constexpr double kNoGravityMaxTiltDeg = 30.0;
// A still-looking IMU window is not used for the bias while vision sees the camera turn.
constexpr double kStillMaxVisualRateRadps = 0.02;

}  // namespace

ImuFusion::ImuFusion(const ImuParams& imu, const GroundParams& ground, const ImuFusionOptions& opt)
    : ip_(imu),
      gp_(ground),
      opt_(opt),
      buf_(imu),
      init_(imu),
      bias_(imu),
      scale_(imu),
      ground_(ground),
      vel_(imu) {
  st_.R_odom_vis = levelOdom();
  Eigen::Isometry3d T;
  std::string err;
  if (parsePose(ip_.T_cam_imu, &T, &err)) {
    setExtrinsic(T);
  } else {
    config_warning_ = "imu/T_cam_imu ignored: " + err;
  }
}

void ImuFusion::setExtrinsic(const Eigen::Isometry3d& T_cam_imu) {
  config_warning_.clear();  // a dataset/tf extrinsic replaces a malformed imu/T_cam_imu
  T_cam_imu_ = T_cam_imu;
  T_cam_imu_.linear() = Eigen::Quaterniond(T_cam_imu.linear()).normalized().toRotationMatrix();
  scale_.setExtrinsic(T_cam_imu_);
}

void ImuFusion::addSample(const ImuSample& s) {
  if (opt_.use_imu) buf_.insert(s);
}

Eigen::Vector3d ImuFusion::gyroBias() const {
  if (bias_.initialised()) return bias_.bias();
  return Eigen::Vector3d::Zero();
}

bool ImuFusion::rotationPrior(double t_prev, double t_cur, Eigen::Matrix3d* R_prev_cur,
                              ImuDeltaStatus* status) const {
  if (!opt_.use_imu) {
    if (status) *status = ImuDeltaStatus::kNoData;
    return false;
  }
  const ImuDelta d = buf_.integrate(t_prev, t_cur, gyroBias(), Eigen::Vector3d::Zero());
  if (status) *status = d.status;
  if (!d.valid() || d.gyro_saturated > 0) return false;
  *R_prev_cur = d.rotationCam(T_cam_imu_.linear());
  return true;
}

Eigen::Matrix3d ImuFusion::levelOdom() {
  // Until gravity is known: the first camera assumed level (image up = -y_cam is up, x the
  // optical axis), so that odom is z-up from the first frame in every mode.
  return gravityAlignedRotation(Eigen::Vector3d(0, -1, 0));
}

void ImuFusion::tiltOdomToUp(const Eigen::Vector3d& up_vis) {
  // Smallest rotation of odom that puts "up" (in the VO frame) on odom z: yaw untouched.
  st_.R_odom_vis =
      Eigen::Quaterniond::FromTwoVectors(st_.R_odom_vis * up_vis, Eigen::Vector3d::UnitZ())
          .toRotationMatrix() *
      st_.R_odom_vis;
}

bool ImuFusion::alignGravity(double t_cam, const Eigen::Matrix3d& R_vis_cam) {
  const GravityInit& g = init_.result();
  const double t_imu = buf_.toImuTime(t_cam);
  // "up" at the frame time: propagate the init's up with the gyro (forwards or backwards).
  Eigen::Vector3d up_imu;
  if (t_imu >= g.t_imu) {
    const ImuDelta d = buf_.integrateImuTime(g.t_imu, t_imu, gyroBias(), Eigen::Vector3d::Zero());
    if (!d.valid()) return false;
    up_imu = d.dR.transpose() * g.up_imu;
  } else {
    const ImuDelta d = buf_.integrateImuTime(t_imu, g.t_imu, gyroBias(), Eigen::Vector3d::Zero());
    if (!d.valid()) return false;
    up_imu = d.dR * g.up_imu;
  }
  const Eigen::Vector3d up_vis = R_vis_cam * T_cam_imu_.linear() * up_imu;
  // Smallest rotation that puts the measured "up" on odom z: odom was already z-up for a
  // level first camera (levelOdom), so the alignment only corrects the tilt (the camera's
  // pitch and roll) and odom stays continuous in heading (REP 105).
  tiltOdomToUp(up_vis);
  up_imu_ = up_imu.normalized();
  attitude_ok_ = true;
  {
    // Still: up from the averaged accelerometer, good to a fraction of a degree; moving: the
    // mean walking acceleration over the window tilts it by a few degrees.
    const double s0 = (g.from_still ? 0.5 : 3.0) * M_PI / 180.0;
    P_up_.setZero();
    P_up_.topLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() * s0 * s0;
    P_up_.bottomRightCorner<3, 3>() = bias_.covariance();
  }
  have_c_ = have_c_scale_ = false;
  st_.gravity_known = true;
  st_.gravity_from_still = g.from_still;
  // The ground filter and the scale trajectory were in the unaligned frame.
  ground_.reset();
  scale_.breakTrajectory();
  return true;
}

void ImuFusion::propagateUpCov(const ImuDelta& d) {
  typedef Eigen::Matrix<double, 6, 6> Mat6;
  // Fold the bias tracker's own work since the last frame into the joint covariance: its
  // random walk adds noise (cross terms unchanged); its still/visual updates shrink the bias
  // covariance from the predicted Pb to Pn, which maps the cross terms by Pb^-1 Pn (exact
  // for a measurement of the bias alone; keeps P positive definite).
  const double dt = d.dt_s;
  const double q_b = ip_.gyro_bias_walk_radps_sqrts * ip_.gyro_bias_walk_radps_sqrts * dt;
  const Eigen::Matrix3d Pb = P_up_.bottomRightCorner<3, 3>() + Eigen::Matrix3d::Identity() * q_b;
  const Eigen::Matrix3d Pn = bias_.covariance();
  const Eigen::Matrix3d C = P_up_.topRightCorner<3, 3>() * Pb.inverse() * Pn;
  P_up_.topRightCorner<3, 3>() = C;
  P_up_.bottomLeftCorner<3, 3>() = C.transpose();
  P_up_.bottomRightCorner<3, 3>() = Pn;
  // phi1 = dR^T phi0 + J_R_bg * (bias error): the bias error integrates into the tilt.
  Mat6 F = Mat6::Identity();
  F.topLeftCorner<3, 3>() = d.dR.transpose();
  F.topRightCorner<3, 3>() = d.J_R_bg;
  P_up_ = F * P_up_ * F.transpose();
  // Gyro white noise: per-sample variance x sample period x interval.
  const double ts = d.samples > 1 ? dt / (d.samples - 1) : dt;
  P_up_.topLeftCorner<3, 3>() +=
      Eigen::Matrix3d::Identity() * ip_.gyro_noise_radps * ip_.gyro_noise_radps * ts * dt;
  P_up_ = 0.5 * (P_up_ + P_up_.transpose());
  bias_.set(bias_.bias(), P_up_.bottomRightCorner<3, 3>());
}

Eigen::Vector3d ImuFusion::tiltResidual(const Eigen::Vector3d& z) const {
  Eigen::Vector3d r = z - up_imu_;
  r -= r.dot(up_imu_) * up_imu_;  // the magnitude carries no tilt
  return r;
}

double ImuFusion::measuredTiltVar(const Eigen::Vector3d& z, double dt_s, double* var) const {
  // Running mean of the per-axis residual variance (2 dof), over gravity_noise_avg_s.
  const double a = std::min(1.0, dt_s / std::max(1e-3, ip_.gravity_noise_avg_s));
  *var += a * (0.5 * tiltResidual(z).squaredNorm() - *var);
  return std::max(*var, ip_.gravity_noise_floor * ip_.gravity_noise_floor);
}

void ImuFusion::correctUp(const Eigen::Vector3d& z, double var) {
  typedef Eigen::Matrix<double, 6, 6> Mat6;
  const Eigen::Vector3d u = up_imu_;
  const Eigen::Vector3d r = tiltResidual(z);
  Eigen::Matrix<double, 3, 6> H = Eigen::Matrix<double, 3, 6>::Zero();
  H.leftCols<3>() = skew(u);
  const Eigen::Matrix3d S = H * P_up_ * H.transpose() + Eigen::Matrix3d::Identity() * var;
  const Eigen::Matrix3d S_inv = S.inverse();
  if (!r.allFinite() || r.dot(S_inv * r) > 13.8) return;  // 2-dof gate at 99.9 %
  const Eigen::Matrix<double, 6, 3> K = P_up_ * H.transpose() * S_inv;
  const Eigen::Matrix<double, 6, 1> dx = K * r;
  up_imu_ = (u + u.cross(dx.head<3>())).normalized();
  const Mat6 IKH = Mat6::Identity() - K * H;
  P_up_ = IKH * P_up_ * IKH.transpose() + var * K * K.transpose();
  P_up_ = 0.5 * (P_up_ + P_up_.transpose());
  bias_.set(bias_.bias() + dx.tail<3>(), P_up_.bottomRightCorner<3, 3>());
}

void ImuFusion::trackUp(const ImuDelta& d, bool skip_accel) {
  // Gyro: "up" (fixed in the world) seen from the IMU frame at the end of the interval.
  up_imu_ = (d.dR.transpose() * up_imu_).normalized();
  if (ip_.gravity_kalman) propagateUpCov(d);
  if (skip_accel) return;
  if (!(ip_.gravity_track_s > 0.0) || !(d.dt_s > 0.0) || d.accel_saturated > 0) return;
  // Accelerometer: the mean specific force points up on average (walking accelerations
  // average out over strides); a complementary filter with time constant gravity_track_s
  // removes the slow gyro drift. Intervals far from 1 g count less.
  Eigen::Vector3d f = d.dR.transpose() * d.dv / d.dt_s;
  if (st_.imu_scale.valid) f -= st_.imu_scale.accel_bias;
  const double fn = f.norm();
  if (!(fn > 0.5 * ip_.gravity_mps2) || !(fn < 1.5 * ip_.gravity_mps2)) return;
  const double e = (fn - ip_.gravity_mps2) / 2.0;
  if (ip_.gravity_kalman) {
    // Walking accelerations: the residual's measured variance, inflated for their
    // correlation over gravity_corr_s (frames within it are not independent).
    const Eigen::Vector3d z = f / fn;
    const double corr = std::max(1.0, ip_.gravity_corr_s / d.dt_s);
    correctUp(z, measuredTiltVar(z, d.dt_s, &var_plain_) * corr * (1.0 + e * e));
    return;
  }
  const double k = std::min(1.0, d.dt_s / ip_.gravity_track_s / (1.0 + e * e));
  up_imu_ = (up_imu_ + k * (f / fn - up_imu_)).normalized();
}

void ImuFusion::aidUpWindow(const ImuDelta& d, const Eigen::Matrix3d& R_odom_imu) {
  const double s = st_.imu_scale.scale_long;
  const int n = static_cast<int>(aid_hist_.size());
  if (n < 5 || !(s > 0.0) || !std::isfinite(s) || !(d.dt_s > 0.0)) return;
  // Visual IMU velocities from positions two frames apart, centred on the middle frame: at
  // frames k-1 (k = newest) and j-1, with t[k-1] - t[j-1] >= the span.
  const int k = n - 1;
  int j = -1;
  for (int i = k - 1; i >= 2; --i) {
    if (aid_hist_[k - 1].t - aid_hist_[i - 1].t >= ip_.gravity_aided_span_s) {
      j = i;
      break;
    }
  }
  if (j < 0) return;
  auto vel = [&](int i) {
    const AidFrame& a = aid_hist_[i - 2];
    const AidFrame& b = aid_hist_[i];
    return Eigen::Vector3d((s * (b.c_odom_vis - a.c_odom_vis) + b.lever_odom_m - a.lever_odom_m) /
                           (b.t - a.t));
  };
  Eigen::Vector3d dv_imu = Eigen::Vector3d::Zero();  // over (t[j-1], t[k-1]]
  for (int i = j; i <= k - 1; ++i) dv_imu += aid_hist_[i].dv_imu_odom;
  if (!dv_imu.allFinite()) return;
  const double T = aid_hist_[k - 1].t - aid_hist_[j - 1].t;
  // v1 = v0 + g T + sum R dv: the IMU's velocity change minus the visual one is -g T = up |g| T,
  // in odom as the filter now has it; its tilt from odom z is the filter's tilt error.
  const Eigen::Vector3d m_odom = (dv_imu - (vel(k) - vel(j))) / (T * ip_.gravity_mps2);
  const Eigen::Vector3d z = R_odom_imu.transpose() * m_odom;
  // Consecutive windows share all but one frame: one independent measurement per span.
  const double corr = std::max(1.0, T / d.dt_s);
  correctUp(z, measuredTiltVar(z, d.dt_s, &var_aided_) * corr);
}

void ImuFusion::aidUp(const ImuDelta& d, const Eigen::Matrix3d& R_odom_imu) {
  if (aid_hist_.size() < 3 || !(d.dt_s > 0.0) || d.accel_saturated > 0) return;
  const AidFrame& a = aid_hist_[aid_hist_.size() - 3];
  const AidFrame& b = aid_hist_[aid_hist_.size() - 2];
  const AidFrame& c = aid_hist_.back();
  // The long window's scale: the per-frame noise below telescopes only with a steady gain, and
  // the short window's scale moves from frame to frame; its lag is a small gain error on a
  // zero-mean linear acceleration.
  const double s = st_.imu_scale.scale_long;
  if (!(s > 0.0) || !std::isfinite(s) || !(b.t > a.t) || !(c.t > b.t)) return;
  // Metric velocity change of the IMU between the mid-points of the last two frame intervals
  // (half a frame behind d: the lag is a zero-mean error that the low-pass averages out).
  const Eigen::Vector3d dv_odom = s * ((c.c_odom_vis - b.c_odom_vis) / (c.t - b.t) -
                                       (b.c_odom_vis - a.c_odom_vis) / (b.t - a.t)) +
                                  (c.lever_odom_m - b.lever_odom_m) / (c.t - b.t) -
                                  (b.lever_odom_m - a.lever_odom_m) / (b.t - a.t);
  // Mean specific force in the IMU frame at the end of d minus the linear acceleration:
  // -gravity, i.e. up * |g| (v1 = v0 + g dt + R0 dv).
  // The scale estimator's accelerometer bias is not subtracted: a horizontal bias and a tilt
  // of odom explain its equations alike, so the bias estimate absorbs tilt errors, and
  // subtracting it would hold "up" where it is (a bias b tilts "up" by only b / g).
  Eigen::Vector3d f = d.dR.transpose() * d.dv / d.dt_s;
  f -= R_odom_imu.transpose() * dv_odom / d.dt_s;
  const double fn = f.norm();
  if (!(fn > 0.5 * ip_.gravity_mps2) || !(fn < 1.5 * ip_.gravity_mps2)) return;
  // Linear in f with a constant gain (no per-frame normalisation or magnitude weighting): the
  // visual acceleration's noise is a second difference of position noise, large per frame
  // (metres per frame^2) but telescoping to nothing over the low-pass, as long as every frame
  // gets the same weight.
  const double k = std::min(1.0, d.dt_s / ip_.gravity_track_aided_s);
  up_imu_ = (up_imu_ + k * (f / ip_.gravity_mps2 - up_imu_)).normalized();
}

const ImuFusionState& ImuFusion::update(double t, const Eigen::Isometry3d& T_vis_cam, bool ok,
                                        const std::vector<Eigen::Vector3d>* points_vis,
                                        const std::vector<double>* weights) {
  st_.warning = config_warning_;
  if (!std::isfinite(t) || !T_vis_cam.matrix().allFinite()) ok = false;
  if (!std::isfinite(t) || (have_prev_ && t <= t_prev_)) {
    st_.buffer = buf_.stats();
    return st_;  // stale or duplicated frame: nothing to do
  }
  st_.t_cam = t;
  if (!have_first_frame_) {
    t_first_frame_ = t;
    have_first_frame_ = true;
  }

  // IMU over the frame interval (bias-corrected gyro, zero accel bias: the scale estimator
  // solves for it).
  ImuDelta d;
  const bool have_interval = have_prev_ && opt_.use_imu;
  if (have_interval) d = buf_.integrate(t_prev_, t, gyroBias(), Eigen::Vector3d::Zero());
  st_.last_delta = have_interval ? d.status : ImuDeltaStatus::kNoData;
  st_.imu_active = have_interval && d.valid();
  if (st_.imu_active) t_last_imu_seen_cam_ = t;
  if (opt_.use_imu && t - std::max(t_first_frame_, t_last_imu_seen_cam_) > opt_.no_imu_warning_s) {
    if (!st_.warning.empty()) st_.warning += "; ";
    st_.warning += buf_.empty() ? "use_imu is set but no IMU samples arrive: running visual-only"
                                : std::string("IMU data do not cover the frames (") +
                                      toString(st_.last_delta) + "): running visual-only";
  }

  // Initialisation (bias, gravity) and bias tracking.
  if (opt_.use_imu && !init_.initialised()) {
    GravityInit g;
    if (init_.update(buf_, &g)) {
      bias_.init(g.gyro_bias, std::max(1e-5, g.gyro_bias_sigma_radps));
      last_still_update_imu_ = g.t_imu;
      if (have_interval)
        d = buf_.integrate(t_prev_, t, gyroBias(), Eigen::Vector3d::Zero());  // new bias
    }
  }
  if (have_interval) bias_.propagate(t - t_prev_);
  const Eigen::Matrix3d R_ci = T_cam_imu_.linear();
  double visual_rate = 0.0;
  if (ok && prev_ok_ && have_prev_) {
    const Eigen::Matrix3d R_vis = T_vis_cam_prev_.linear().transpose() * T_vis_cam.linear();
    visual_rate = rotationAngle(R_vis) / (t - t_prev_);
    if (opt_.track_bias_visual && bias_.initialised() && d.valid())
      bias_.updateVisual(d, R_ci.transpose() * R_vis * R_ci);
  }
  if (init_.initialised() && !buf_.empty() && visual_rate < kStillMaxVisualRateRadps) {
    const double tn = std::min(buf_.toImuTime(t), buf_.newestImu());
    if (tn < last_still_update_imu_) last_still_update_imu_ = -1e300;  // clock went back
    ImuWindowStats w;
    if (tn - last_still_update_imu_ >= ip_.still_window_s &&
        imuWindowStats(buf_, tn - ip_.still_window_s, tn, ip_.still_block_s, &w) &&
        isStill(w, ip_, ip_.still_window_s)) {
      bias_.updateStill(w.mean_gyro, w.n, gyroSampleSigma(w, ip_));
      last_still_update_imu_ = tn;
    }
  }

  // Gravity alignment of this VO frame, then "up" tracked by the IMU (the VO's rotation
  // drifts in tilt; odom stays gravity-aligned), then the metric scale.
  bool aligned_now = false;
  if (init_.initialised() && !st_.gravity_known && ok)
    aligned_now = alignGravity(t, T_vis_cam.linear());
  // With a valid metric scale the accelerometer is corrected for the visual linear
  // acceleration (aidUp below, after this frame's position is known).
  const bool aided = ip_.gravity_track_aided_s > 0.0 && st_.imu_scale.valid && ok && prev_ok_ &&
                     have_interval && d.valid() && d.gyro_saturated == 0;
  bool tracked_up = false;
  if (st_.gravity_known && attitude_ok_ && !aligned_now) {
    if (have_interval && d.valid() && d.gyro_saturated == 0) {
      trackUp(d, aided);
      tracked_up = true;
    } else if (ok && prev_ok_ && have_prev_) {
      // IMU gap: carry "up" with the visual rotation.
      const Eigen::Matrix3d R_vis = T_vis_cam_prev_.linear().transpose() * T_vis_cam.linear();
      up_imu_ = (R_ci.transpose() * R_vis.transpose() * R_ci * up_imu_).normalized();
      P_up_.topLeftCorner<3, 3>() += Eigen::Matrix3d::Identity() * ip_.visual_rotation_sigma_rad *
                                     ip_.visual_rotation_sigma_rad;
    } else {
      attitude_ok_ = false;  // neither IMU nor vision: keep R_odom_vis as it is
    }
  }
  if (st_.gravity_known && attitude_ok_ && ok && ip_.gravity_track_s > 0.0) {
    tiltOdomToUp(T_vis_cam.linear() * R_ci * up_imu_);
  }
  // Camera position in odom (visual units) integrated from the VO increments, so that a tilt
  // correction of R_odom_vis does not move the past (the pipeline integrates odom the same way).
  const Eigen::Vector3d c_prev_odom = c_odom_;
  // The edges' own displacement from the last frame (translation prior removed), if given.
  const bool vis_disp = have_vis_disp_ && have_prev_ && std::abs(vis_disp_from_ - t_prev_) < 1e-9;
  have_vis_disp_ = false;
  if (ok) {
    const Eigen::Vector3d p = T_vis_cam.translation();
    if (have_c_ && prev_ok_ && have_prev_) {
      c_odom_ += st_.R_odom_vis * (p - T_vis_cam_prev_.translation());
    } else {
      c_odom_ = st_.R_odom_vis * p;
      aid_hist_.clear();
    }
    have_c_ = true;
    st_.camera_odom_vis = c_odom_;
    const Eigen::Matrix3d R_odom_cam = st_.R_odom_vis * T_vis_cam.linear();
    Eigen::Vector3d dv_odom = Eigen::Vector3d::Constant(kNan);
    if (prev_ok_ && have_interval && d.valid() && d.accel_saturated == 0)
      dv_odom = st_.R_odom_vis * T_vis_cam_prev_.linear() * R_ci * d.dv;
    aid_hist_.push_back({t, c_odom_, R_odom_cam * T_cam_imu_.translation(), dv_odom});
    // The plain filter needs 3 frames; the Kalman window its span plus two frames.
    const double keep_s = ip_.gravity_kalman ? ip_.gravity_aided_span_s + 0.2 : 0.0;
    while (aid_hist_.size() > 3 && aid_hist_[1].t < t - keep_s) aid_hist_.erase(aid_hist_.begin());
    if (aided && tracked_up) {
      if (ip_.gravity_kalman)
        aidUpWindow(d, R_odom_cam * R_ci);
      else
        aidUp(d, R_odom_cam * R_ci);
    }
  } else {
    aid_hist_.clear();
  }
  // This frame's camera displacement (odom, visual units) as the edges alone measured it.
  const Eigen::Vector3d dc_edges_odom = vis_disp ? Eigen::Vector3d(st_.R_odom_vis * vis_disp_)
                                                 : Eigen::Vector3d(c_odom_ - c_prev_odom);
  // With the translation prior the tracked poses follow the IMU's own prediction (in the
  // scale in use): the scale estimator must see what the edges alone measured, else it only
  // confirms its estimate. It integrates the visual displacements instead.
  if (ip_.velocity_prior) {
    if (ok && prev_ok_ && have_prev_ && have_c_scale_)
      c_scale_ += dc_edges_odom;
    else
      c_scale_ = c_odom_;
    have_c_scale_ = ok;
  }
  if (st_.gravity_known && ok) {
    const Eigen::Matrix3d R_odom_cam = st_.R_odom_vis * T_vis_cam.linear();
    scale_.addFrame(t, ip_.velocity_prior ? c_scale_ : c_odom_, R_odom_cam,
                    (prev_ok_ && have_interval) ? d : ImuDelta());
  } else if (!ok) {
    scale_.breakTrajectory();
  }
  st_.imu_scale = scale_.estimate();
  updateVelocity(t, T_vis_cam, ok && have_c_, have_interval ? d : ImuDelta(), dc_edges_odom);

  // Ground plane.
  if (points_vis && ok) {
    GroundParams gp = gp_;
    Eigen::Matrix3d R = st_.R_odom_vis;
    Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
    if (!st_.gravity_known) {
      R.setIdentity();
      up = up_vis_guess_;
      gp.max_tilt_deg = std::max(gp.max_tilt_deg, kNoGravityMaxTiltDeg);
    }
    ground_.setParams(gp);
    std::vector<Eigen::Vector3d> pts;
    pts.reserve(points_vis->size());
    // Points relative to the camera, placed at its integrated odom position.
    const Eigen::Vector3d cam =
        st_.gravity_known ? c_odom_ : Eigen::Vector3d(R * T_vis_cam.translation());
    for (const auto& p : *points_vis) pts.push_back(cam + R * (p - T_vis_cam.translation()));
    std::vector<double> range;
    range.reserve(points_vis->size());
    for (const auto& p : *points_vis) range.push_back((p - T_vis_cam.translation()).norm());
    if (!range.empty()) {
      std::nth_element(range.begin(), range.begin() + range.size() / 2, range.end());
      st_.median_range_vis = range[range.size() / 2];
    }
    st_.ground = ground_.update(t, pts, cam, weights, up);
    if (!st_.gravity_known && st_.ground.valid && st_.ground.inliers > 0 &&
        st_.ground.confidence > 0.5)
      up_vis_guess_ = st_.ground.normal_odom;  // better "up" for the next frame
  } else {
    st_.ground = ground_.current();
  }
  chooseScale();

  // TWV_UP_DEBUG: one line per frame on stderr (t, up in the camera frame, gyro bias, tilt
  // sigma deg, measured plain/aided noise rad, aided, tracked) for offline analysis.
  static const bool dbg = std::getenv("TWV_UP_DEBUG") != nullptr;
  if (dbg && st_.gravity_known) {
    const Eigen::Vector3d uc = R_ci * up_imu_;
    const Eigen::Vector3d b = gyroBias();
    std::fprintf(stderr, "UPDBG %.4f %.6f %.6f %.6f %.6f %.6f %.6f %.3f %.4f %.4f %d %d\n", t,
                 uc.x(), uc.y(), uc.z(), b.x(), b.y(), b.z(),
                 std::sqrt(P_up_.topLeftCorner<3, 3>().trace() / 3.0) * 180.0 / M_PI,
                 std::sqrt(var_plain_), std::sqrt(var_aided_), aided ? 1 : 0, tracked_up ? 1 : 0);
  }
  st_.gyro_bias_radps = gyroBias();
  st_.gyro_bias_sigma_radps = bias_.initialised() ? bias_.sigma() : 0.0;
  st_.buffer = buf_.stats();
  have_prev_ = true;
  t_prev_ = t;
  T_vis_cam_prev_ = T_vis_cam;
  prev_ok_ = ok;
  return st_;
}

void ImuFusion::chooseScale() {
  const ScaleEstimate& is = st_.imu_scale;
  const GroundEstimate& g = st_.ground;
  // Plausibility: the ground is not a scale cue when it lies implausibly close below the
  // camera compared with the edges' ranges (e.g. a fresh, unconverged map).
  const bool plausible = !std::isfinite(st_.median_range_vis) ||
                         g.camera_height_vis >= gp_.min_height_to_range * st_.median_range_vis;
  st_.scale_from_height = g.valid && g.camera_height_vis > 0.0 && plausible
                              ? opt_.camera_height_m / g.camera_height_vis
                              : kNan;
  const bool have_h = std::isfinite(st_.scale_from_height);
  const double rel_h = opt_.camera_height_sigma_m / std::max(1e-3, opt_.camera_height_m);
  const double conf_h = have_h ? g.confidence * std::min(1.0, 0.03 / std::max(1e-6, rel_h)) : 0.0;

  st_.height_to_imu_ratio = kNan;
  st_.scales_consistent = true;
  if (is.valid && have_h) {
    st_.height_to_imu_ratio = st_.scale_from_height / is.scale;
    const double tol = std::max(0.05, 3.0 * std::sqrt(is.rel_sigma * is.rel_sigma + rel_h * rel_h +
                                                      g.spread_rel * g.spread_rel));
    st_.scales_consistent = std::abs(st_.height_to_imu_ratio - 1.0) <= tol;
    if (!st_.scales_consistent && is.converged) {
      if (!st_.warning.empty()) st_.warning += "; ";
      char buf[160];
      std::snprintf(
          buf, sizeof(buf),
          "camera-height scale is %.2fx the IMU scale: camera_height_m wrong or ground misdetected",
          st_.height_to_imu_ratio);
      st_.warning += buf;
    }
  }
  // The accelerometer measures the scale of the VO's translation; the camera height measures
  // the scale of its depths near the feet, which a monocular VO gets wrong in its own way (new
  // near points start at the median depth and leave the view before converging). A valid IMU
  // scale wins at any confidence: on the synthetic suite the height cue was off by up to
  // 2.6x (park, seed 1) while the IMU scale was within 20 %, and switching between the cues
  // made the odom scale jump.
  if (is.valid) {
    st_.scale_source = ScaleSource::kImu;
    st_.scale = is.scale;
    st_.scale_confidence = is.confidence;
  } else if (have_h && conf_h > 0.1) {
    st_.scale_source = ScaleSource::kCameraHeight;
    st_.scale = st_.scale_from_height;
    st_.scale_confidence = conf_h;
  } else {
    st_.scale_source = ScaleSource::kNone;  // keep the last scale, no confidence
    st_.scale_confidence = 0.0;
  }
  st_.camera_height_m = g.valid ? st_.scale * g.camera_height_vis : kNan;
  st_.ground_height_m = g.valid ? st_.scale * g.ground_z_vis : kNan;
}

void ImuFusion::setVisualDisplacement(double t_from, const Eigen::Vector3d& dc_vis) {
  have_vis_disp_ = std::isfinite(t_from) && dc_vis.allFinite();
  vis_disp_from_ = t_from;
  vis_disp_ = dc_vis;
}

void ImuFusion::updateVelocity(double t, const Eigen::Isometry3d& T_vis_cam, bool ok,
                               const ImuDelta& d, const Eigen::Vector3d& dc_odom) {
  const ScaleEstimate& se = st_.imu_scale;
  if (!ip_.velocity_prior || !ok || !prev_ok_ || !have_prev_ || !d.valid() ||
      d.accel_saturated > 0 || !st_.gravity_known || !se.valid || !(se.scale > 0.0)) {
    vel_.reset();
  } else {
    const Eigen::Matrix3d R_ci = T_cam_imu_.linear();
    const Eigen::Vector3d t_ci = T_cam_imu_.translation();
    const Eigen::Matrix3d R_odom_cam_j = st_.R_odom_vis * T_vis_cam_prev_.linear();
    const Eigen::Matrix3d R_odom_cam_k = st_.R_odom_vis * T_vis_cam.linear();
    // IMU displacement = metric camera displacement + change of the lever arm.
    const Eigen::Vector3d dp_imu = se.scale * dc_odom + (R_odom_cam_k - R_odom_cam_j) * t_ci;
    vel_.step(R_odom_cam_j * R_ci, d, scale_.gravityOdom(), se.accel_bias, &dp_imu);
    const double tau = ip_.motion_prior_scale_follow_s;
    if (!(s_ref_ > 0.0) || !(tau > 0.0))
      s_ref_ = se.scale;
    else
      s_ref_ *= std::exp(std::min(1.0, d.dt_s / tau) * std::log(se.scale / s_ref_));
    R_odom_cam_vel_ = R_odom_cam_k;
    t_vel_ = t;
  }
  st_.velocity_valid = vel_.valid();
  st_.v_imu_odom_mps = vel_.velocity();
  st_.velocity = vel_.stats();
}

bool ImuFusion::motionPrior(double t_prev, double t_cur, Eigen::Vector3d* dc_vis,
                            double* sigma_vis) const {
  const ScaleEstimate& se = st_.imu_scale;
  if (!ip_.velocity_prior || !opt_.use_imu || !vel_.valid() || std::abs(t_prev - t_vel_) > 1e-9 ||
      !(t_cur > t_prev) || !se.valid || !(se.scale > 0.0))
    return false;
  const ImuDelta d = buf_.integrate(t_prev, t_cur, gyroBias(), Eigen::Vector3d::Zero());
  if (!d.valid() || d.accel_saturated > 0) return false;
  const Eigen::Matrix3d R_ci = T_cam_imu_.linear();
  const Eigen::Vector3d t_ci = T_cam_imu_.translation();
  Eigen::Vector3d dp_imu;
  double sig_m = 0.0;
  if (!vel_.predictDisplacement(R_odom_cam_vel_ * R_ci, d, scale_.gravityOdom(), se.accel_bias,
                                &dp_imu, &sig_m))
    return false;
  const Eigen::Matrix3d R_odom_cam_cur = R_odom_cam_vel_ * d.rotationCam(R_ci);
  const Eigen::Vector3d dc_m = dp_imu - (R_odom_cam_cur - R_odom_cam_vel_) * t_ci;
  const double s = s_ref_ > 0.0 ? s_ref_ : se.scale;
  *dc_vis = st_.R_odom_vis.transpose() * dc_m / s;
  const double sig = std::max(ip_.motion_prior_min_sigma_m, ip_.motion_prior_sigma_gain * sig_m);
  *sigma_vis = sig / s;
  return dc_vis->allFinite() && std::isfinite(*sigma_vis);
}

void ImuFusion::resetVisual() {
  vel_.reset();
  st_.gravity_known = false;  // R_odom_vis is kept: the VO frame continues (no jump)
  scale_.breakTrajectory();
  ground_.reset();
  have_prev_ = false;
  prev_ok_ = false;
  have_first_frame_ = false;
  t_last_imu_seen_cam_ = -1e300;
  up_vis_guess_ = Eigen::Vector3d(0, -1, 0);
  have_c_ = have_c_scale_ = false;
  aid_hist_.clear();
}

void ImuFusion::rescaleVisual(double factor) {
  if (!std::isfinite(factor) || factor <= 0.0) return;
  scale_.rescaleVisual(factor);
  ground_.rescaleVisual(factor);
  st_.scale /= factor;
  st_.imu_scale = scale_.estimate();
  st_.ground = ground_.current();
  T_vis_cam_prev_.translation() *= factor;
  c_odom_ *= factor;
  c_scale_ *= factor;
  s_ref_ /= factor;
  for (AidFrame& a : aid_hist_) a.c_odom_vis *= factor;
  st_.median_range_vis *= factor;
  st_.camera_odom_vis = c_odom_;
  chooseScale();
}

void ImuFusion::reset() {
  buf_.clear();
  init_.reset();
  bias_ = GyroBiasTracker(ip_);
  scale_.reset();
  ground_.reset();
  st_ = ImuFusionState();
  st_.R_odom_vis = levelOdom();
  have_prev_ = prev_ok_ = have_first_frame_ = false;
  last_still_update_imu_ = -1e300;
  t_last_imu_seen_cam_ = -1e300;
  up_vis_guess_ = Eigen::Vector3d(0, -1, 0);
  attitude_ok_ = have_c_ = have_c_scale_ = false;
  P_up_.setZero();
  var_plain_ = kInitVarPlain;
  var_aided_ = kInitVarAided;
  aid_hist_.clear();
  vel_.reset();
  have_vis_disp_ = false;
  s_ref_ = std::numeric_limits<double>::quiet_NaN();
}

void ImuFusion::fill(FrameResult* out) const {
  out->scale_source = st_.scale_source;
  out->scale = st_.scale;
  out->scale_confidence = st_.scale_confidence;
  out->gravity_known = st_.gravity_known;
  out->imu_active = st_.imu_active;
  out->imu_samples_dropped = static_cast<int>(st_.buffer.dropped());
  out->camera_height_m = st_.camera_height_m;
  out->ground_height_m = st_.ground_height_m;
}

}  // namespace twv
