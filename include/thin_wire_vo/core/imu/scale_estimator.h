// Metric scale of the visual trajectory from the accelerometer.
//
// For three frames i, j, k (spans dt1 = t_j - t_i, dt2 = t_k - t_j of ~0.15-0.6 s) the exact
// kinematics of the IMU position P = s * c + l (c: camera position in visual units in the
// gravity-aligned odom, l = R_odom_cam * t_cam_imu the lever arm in m) give, with the
// preintegrated deltas of the IMU (no gravity inside),
//   s * [(c_k - c_j)/dt2 - (c_j - c_i)/dt1] + [(l_k - l_j)/dt2 - (l_j - l_i)/dt1]
//     = g (dt1 + dt2)/2 + R_i dv_ij + R_j dp_jk/dt2 - R_i dp_ij/dt1   (+ accel-bias terms),
// i.e. "difference of mean visual velocities = integrated inertial acceleration": velocity
// free, robust to noise (no double differentiation of single frames), exact for any motion.
// Divided by (dt1 + dt2)/2 each triplet is 3 equations in m/s^2, linear in
// [1/s, accel bias/s (IMU frame, 3), gravity tilt about odom x/y /s (2, optional)] when the
// noisy visual side is the dependent variable (see solve() for why).
//
// Every frame adds one triplet per span (several spans so that no gait period cancels); the
// normal equations are accumulated with exponential forgetting (time constant
// scale_forget_s, advanced only while the IMU sees linear acceleration, so the estimate holds
// when the user stands still), Huber-weighted against the current estimate, and regularised
// by priors on bias and tilt. Triplets whose IMU data is invalid (gap) or saturated are
// skipped. sigma comes from the information matrix scaled by the observed residuals.
//
// Two windows: the same equations are accumulated twice, with a long (scale_forget_s) and a
// short (scale_short_forget_s) forgetting time. A monocular VO's scale drifts, which the long
// window follows with a lag of about drift rate x forgetting time; on a constant scale it is
// the more precise one. The long estimate is reported unless the two disagree beyond what
// their noise explains: z = |s_short - s_long| / sd(s_short - s_long), with the variance of the
// difference of two nested exponential windows over the same data,
//   var(d) = (v_s + v_l)/2 - 2 v_s v_l / (v_s + v_l)   (v: the reported variances),
// and the short estimate takes over linearly between z = scale_switch_sigmas and that + 1.
// Accelerometer bias and gravity tilt are constant or slow: they always come from the long
// window, and the short one solves for the scale alone given them.
// The reported sigma is the mixture's: (1-w) v_l + w v_s + w (1-w) d^2.
//
// Drift model (scale_drift_sigma_per_s > 0): a monocular VO's scale drifts steadily while
// walking (on the synthetic suite by 1-6 %/s, up to x2.5 over 20 s), and any window of
// constant scale then lags behind it by about drift rate x forgetting time: the reported
// scale was 10-30 % too small for the current frame. The long window therefore fits
// 1/s(tau) = 1/s_now + c (tau - tau_now), linear in the excited-motion clock tau (the VO's
// scale drifts with motion, not with time), with a prior of width
// scale_drift_sigma_per_s on the relative rate -c s. The normal equations are kept with
// their origin at the newest frame (shifted exactly as tau advances), so 1/s_now is the
// first unknown and its variance includes the extrapolation.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <deque>
#include <limits>
#include <vector>

#include "thin_wire_vo/core/imu/imu_delta.h"
#include "thin_wire_vo/core/imu/imu_params.h"

namespace twv {

struct ScaleEstimate {
  bool valid = false;      // enough excited data and a positive, well-determined solution
  bool converged = false;  // valid, rel_sigma <= target and excitation >= min
  double scale = 1.0;      // m per visual unit
  double sigma = std::numeric_limits<double>::infinity();      // 1-sigma of scale
  double rel_sigma = std::numeric_limits<double>::infinity();  // sigma / scale
  double confidence = 0.0;         // 0..1, from excitation and rel_sigma
  double excitation_mps2 = 0.0;    // rms spread of the inertial linear acceleration (window)
  double residual_rms_mps2 = 0.0;  // rms residual of the triplet equations
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();        // m/s^2, IMU frame
  Eigen::Vector2d gravity_tilt_rad = Eigen::Vector2d::Zero();  // about odom x and y
  double excited_time_s = 0.0;  // s of frames that added excited triplets
  long triplets = 0;            // accepted triplets
  long skipped = 0;             // triplets skipped (invalid or saturated IMU data)
  long outliers = 0;            // triplets down-weighted by the Huber weight
  // Two windows (see above): their scales, and the weight of the short one in the estimate.
  double scale_long = 1.0;
  double scale_short = 1.0;
  double short_weight = 0.0;  // 0: long window, 1: short window
  double switch_z = 0.0;      // disagreement of the windows in sigmas of their difference
  double drift_per_s = 0.0;   // d(scale)/d(tau) / scale of the drift model, 1/s of excited motion
};

class ScaleEstimator {
 public:
  explicit ScaleEstimator(const ImuParams& params = ImuParams());

  // Gravity in odom, m/s^2 (default (0, 0, -gravity_mps2)); e.g. -up * |f| of the still init.
  void setGravity(const Eigen::Vector3d& g_odom_mps2);
  // IMU pose in the camera frame (R_cam_imu, and the IMU origin in the camera frame, m).
  void setExtrinsic(const Eigen::Isometry3d& T_cam_imu);

  // One frame: camera position (visual units) and orientation in the gravity-aligned odom, and
  // the IMU delta from the previous frame given to addFrame to this one (any biases; it is
  // ignored for the first frame and must span exactly the frame interval). Frames must come in
  // increasing time; an older or equal stamp is ignored, a jump > 1 s breaks the trajectory.
  void addFrame(double t_cam, const Eigen::Vector3d& p_odom_cam, const Eigen::Matrix3d& R_odom_cam,
                const ImuDelta& delta_prev_cur);

  // Visual tracking was lost/reset: forget the frame history, keep the estimate.
  void breakTrajectory();
  // The visual units were multiplied by factor (e.g. the map was rescaled to metres):
  // the estimate and the accumulated equations are converted exactly.
  void rescaleVisual(double factor);
  // Forget everything.
  void reset();

  const ScaleEstimate& estimate() const { return est_; }
  // Gravity in odom including the estimated tilt, m/s^2.
  Eigen::Vector3d gravityOdom() const;
  // Spans used for the triplets, s.
  const std::vector<double>& spans() const { return spans_; }

 private:
  static constexpr int kN = 7;  // 1/s, ba(3), tilt(2), drift of 1/s per s of excited motion
  using Mat = Eigen::Matrix<double, kN, kN>;
  using Vec = Eigen::Matrix<double, kN, 1>;

  struct Frame {
    double t;
    Eigen::Vector3d c;  // visual units, odom
    Eigen::Matrix3d R_odom_imu;
    Eigen::Vector3d l;      // m, odom: IMU position minus camera position
    ImuDelta delta;         // from the previous frame, normalised to zero accel bias
    bool delta_ok = false;  // valid, not saturated, consistent with the frame interval
    double tau = 0.0;       // s, excited-motion clock at this frame
  };

  // Forgotten, Huber-weighted sums over the equations vis = A y (see solve()).
  struct Accum {
    Mat info = Mat::Zero();  // sum of A^T A
    Vec eta = Vec::Zero();   // sum of A^T vis
    double vv = 0.0;         // sum of |vis|^2
    double rows = 0.0;       // number of equations
    void forget(double lambda);
    void rescale(double factor);
    // The unknowns' time origin moves forward by dtau (s of excited motion).
    void shiftOrigin(double dtau);
  };
  // Solution of one window.
  struct Solution {
    bool ok = false;        // the normal equations were solved
    bool positive = false;  // and 1/s > 0
    Vec y = Vec::Zero();
    double scale = std::numeric_limits<double>::infinity();
    double rel_sigma = std::numeric_limits<double>::infinity();
    double residual_rms = 0.0;  // m/s^2
  };

  double finish(double inv_s, double chi2_vis, double rows, int params, Solution* out) const;
  int findFrame(double t_target, int before) const;
  bool deltaBetween(int a, int b, ImuDelta* d) const;
  Solution solveWindow(const Accum& a) const;
  // Scale alone with bias and tilt fixed: u = [1, ba (m/s^2), tilt (rad)].
  Solution solveScaleOnly(const Accum& a, const Vec& u) const;
  void solve();
  bool twoWindows() const { return p_.scale_short_forget_s > 0.0; }

  ImuParams p_;
  std::vector<double> spans_;
  Eigen::Vector3d g_odom_;
  Eigen::Matrix3d R_cam_imu_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_cam_imu_ = Eigen::Vector3d::Zero();
  std::deque<Frame> frames_;

  Accum long_, short_;  // long and short forgetting windows
  double acc2_ = 0.0;   // forgotten sum of |linear acceleration|^2 per triplet
  Eigen::Vector3d acc_sum_ = Eigen::Vector3d::Zero();  // forgotten sum of linear accelerations
  double acc_n_ = 0.0;                                 // forgotten number of triplets
  Vec y_ = Vec::Zero();  // [1/s, ba/s, tilt/s] of the estimate (blend of the windows)
  bool have_solution_ = false;
  ScaleEstimate est_;
};

}  // namespace twv
