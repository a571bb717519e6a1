// Trajectory metrics of an estimated camera trajectory against ground truth: timestamp
// association, Umeyama alignment (Sim3 / SE3), ATE, RPE over a fixed time delta, gravity
// (tilt) error. Definitions: docs/metrics.md.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <vector>

namespace twv {
namespace eval {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One TUM row: camera optical frame in the trajectory's fixed frame (odom or world).
struct StampedPose {
  double t = 0.0;                                         // s
  Eigen::Vector3d p = Eigen::Vector3d::Zero();            // m
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  // rotation fixed <- cam
};
using Trajectory = std::vector<StampedPose>;  // sorted by t

// dst ~ s * R * src + t.
struct Sim3 {
  double s = 1.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector3d apply(const Eigen::Vector3d& x) const { return s * (R * x) + t; }
};

// Least-squares similarity (with_scale) or rigid alignment of corresponding points,
// closed form of Umeyama (1991). Returns false if fewer than 3 points, or the source
// points have no spread (scale undefined).
bool umeyamaAlign(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                  bool with_scale, Sim3* out);

struct PosePair {
  int est = -1;  // index into the estimate
  int gt = -1;   // index into the ground truth
};
// Nearest-stamp association, one-to-one: each estimated pose takes the ground-truth pose
// with the nearest stamp if |dt| <= max_dt_s; if two estimates claim the same ground-truth
// pose the closer one keeps it. Result sorted by estimate index.
std::vector<PosePair> associateByTime(const Trajectory& est, const Trajectory& gt, double max_dt_s);

// Median of consecutive differences (s); NaN with fewer than 2 stamps.
double medianPeriod(const std::vector<double>& stamps);
std::vector<double> stampsOf(const Trajectory& traj);

// Sum of |p_{k+1} - p_k| over the rows with t in [t0, t1], m.
double pathLength(const Trajectory& traj, double t0, double t1);

struct TrajectoryParams {
  double rpe_delta_s = 1.0;        // s, time delta of the relative pose error
  double min_sim3_extent_m = 0.1;  // m, RMS spread of GT positions below which Sim3 is ill-posed
  double min_path_for_percent_m = 0.1;  // m, shorter paths give no percentage metrics
  // Walking scale error: windows of rpe_delta_s whose true displacement is at least this count
  // as walking; the error is taken over those starting walk_settle_s after the first one.
  double walk_min_displacement_m = 0.3;
  double walk_settle_s = 5.0;
  template <class V>
  void visit(V& v) {
    v("rpe_delta_s", rpe_delta_s, "time delta of the relative pose error (s)");
    v("min_sim3_extent_m", min_sim3_extent_m,
      "RMS spread of ground-truth positions below which Sim3 scale is undefined (m)");
    v("walk_min_displacement_m", walk_min_displacement_m,
      "true displacement over rpe_delta_s from which a window counts as walking (m)");
    v("walk_settle_s", walk_settle_s,
      "the walking scale error skips windows starting earlier than this after walking starts (s)");
    v("min_path_for_percent_m", min_path_for_percent_m,
      "shorter ground-truth paths give no percentage metrics (m)");
  }
};

struct TrajectoryMetrics {
  int est_poses = 0;
  int associated = 0;
  double path_length_m = kNaN;  // GT path over the associated span
  bool sim3_valid = false;
  Sim3 T_gt_est_sim3;  // est -> GT similarity
  Sim3 T_gt_est_se3;   // est -> GT rigid (s = 1)
  double ate_sim3_rmse_m = kNaN;
  double ate_sim3_percent = kNaN;
  double ate_se3_rmse_m = kNaN;
  double ate_se3_percent = kNaN;      // of the path length (metric, no scale fit)
  double scale_error_percent = kNaN;  // 100 (1/s - 1): > 0 means the estimate is too large
  // Median over walking windows of rpe_delta_s (walk_settle_s after walking starts) of
  // 100 |estimated / true displacement - 1|: the metric scale in use while walking, unaligned.
  double scale_error_walking_percent = kNaN;
  int scale_walking_windows = 0;
  int rpe_pairs = 0;
  double rpe_trans_m = kNaN;        // mean |t_err| per delta, m
  double rpe_trans_percent = kNaN;  // 100 sum|t_err| / sum|t_gt|
  double rpe_rot_deg = kNaN;        // mean rotation angle of the error, deg
  double gravity_error_deg = kNaN;  // mean angle between estimated and true up, in cam
  double gravity_error_max_deg = kNaN;
  int gravity_pairs = 0;  // pairs the gravity error is computed over
  std::vector<PosePair> pairs;
  std::vector<Eigen::Vector3d> est_aligned;  // estimate positions in GT frame (Sim3, else SE3)
};

// Mean and max angle (deg) between the estimated and the true up axis seen from the camera,
// over the associated pairs whose estimate index has est_mask[i] != 0 (all if no mask).
// NaN if no pair qualifies; *n (optional) receives the number of pairs used.
double gravityErrorDeg(const Trajectory& est, const Trajectory& gt,
                       const std::vector<PosePair>& pairs, const std::vector<char>* est_mask,
                       double* max_deg, int* n);

TrajectoryMetrics computeTrajectoryMetrics(const Trajectory& est, const Trajectory& gt,
                                           double max_dt_s, const TrajectoryParams& params);

// Ground-truth trajectory queried at arbitrary times (linear position, slerp rotation).
class TrajectoryInterpolator {
 public:
  explicit TrajectoryInterpolator(const Trajectory& traj) : traj_(traj) {}
  // False outside [front.t - tol, back.t + tol] (clamped inside that tolerance).
  bool pose(double t, StampedPose* out, double tol_s = 0.1) const;
  double t0() const { return traj_.empty() ? kNaN : traj_.front().t; }
  double t1() const { return traj_.empty() ? kNaN : traj_.back().t; }
  const Trajectory& trajectory() const { return traj_; }

 private:
  const Trajectory& traj_;
};

}  // namespace eval
}  // namespace twv
