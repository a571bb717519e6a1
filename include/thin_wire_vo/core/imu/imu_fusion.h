// The IMU stage as one object for the pipeline: buffer + initialisation + gyro prior + bias
// tracking + gravity-aligned odom + metric scale (accelerometer, camera height) + ground.
//
// Per frame, in this order:
//   fusion.addSample(s)                      for every IMU sample (any order, any time)
//   fusion.rotationPrior(t_prev, t, &R)      before tracking: gyro R_prev_cur (camera frame);
//                                            false -> track visual-only this frame
//   fusion.update(t, T_vis_cam, ok, &pts)    after tracking: the VO pose in its own frame (first
//                                            camera frame, arbitrary scale); optional 3D edge
//                                            points in that frame for the ground plane
//   fusion.state()                           gravity, R_odom_vis, scale (+ source, confidence),
//                                            ground and camera height, counters, warning
// Nothing here blocks or waits: without IMU samples every IMU output is simply unavailable and
// the scale falls back to the camera height. IMU samples that arrive after their image (ROS
// latency) are covered up to max_extrapolation_s; beyond that the prior is refused for that
// frame. Not thread-safe: feed samples and frames from one thread or under one mutex.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "thin_wire_vo/core/imu/ground_plane.h"
#include "thin_wire_vo/core/imu/imu_buffer.h"
#include "thin_wire_vo/core/imu/imu_init.h"
#include "thin_wire_vo/core/imu/imu_params.h"
#include "thin_wire_vo/core/imu/scale_estimator.h"
#include "thin_wire_vo/core/imu/velocity_filter.h"
#include "thin_wire_vo/core/pipeline/types.h"

namespace twv {

struct ImuFusionState {
  double t_cam = 0.0;       // s, stamp of the last update
  bool imu_active = false;  // samples cover the last frame interval
  bool gravity_known = false;
  bool gravity_from_still = false;
  // Rotation from the VO frame (first camera frame) to the gravity-aligned odom (x forward =
  // first camera heading, z up). Until gravity is known the first camera is assumed level
  // (ImuFusion::levelOdom); the gravity alignment then corrects only the tilt, and
  // afterwards the tilt follows the IMU's "up" every frame (the VO's rotation drifts), its
  // yaw stays.
  Eigen::Matrix3d R_odom_vis = Eigen::Matrix3d::Identity();
  Eigen::Vector3d gyro_bias_radps = Eigen::Vector3d::Zero();
  double gyro_bias_sigma_radps = 0.0;
  ImuDeltaStatus last_delta = ImuDeltaStatus::kNoData;  // IMU coverage of the last frame interval

  ScaleEstimate imu_scale;  // accelerometer cue
  GroundEstimate ground;    // ground plane (visual units, in odom)
  double scale_from_height = std::numeric_limits<double>::quiet_NaN();  // m per visual unit
  double median_range_vis = std::numeric_limits<double>::quiet_NaN();   // of the edge points
  double height_to_imu_ratio =
      std::numeric_limits<double>::quiet_NaN();  // scale_from_height / imu scale
  bool scales_consistent = true;                 // false if both cues exist and disagree

  ScaleSource scale_source = ScaleSource::kNone;  // the scale in use
  double scale = 1.0;                             // m per visual unit (held when no cue)
  double scale_confidence = 0.0;
  double camera_height_m = std::numeric_limits<double>::quiet_NaN();  // with the scale in use
  double ground_height_m = std::numeric_limits<double>::quiet_NaN();  // odom z of the ground, m
  // Camera position in odom, visual units, integrated from the VO increments (R_odom_vis of
  // each frame), the frame of the ground estimate and of the scale estimator.
  Eigen::Vector3d camera_odom_vis = Eigen::Vector3d::Zero();

  // Velocity filter (ImuParams::velocity_prior): IMU velocity in odom (m/s) at this frame.
  bool velocity_valid = false;
  Eigen::Vector3d v_imu_odom_mps = Eigen::Vector3d::Zero();
  VelocityFilterStats velocity;

  ImuBufferStats buffer;
  std::string warning;  // empty when all is well; one line otherwise
};

struct ImuFusionOptions {
  bool use_imu = true;
  double camera_height_m = 1.3;        // m, nominal height of the camera above the ground
  double camera_height_sigma_m = 0.1;  // m, how well that height is known (person, posture)
  bool track_bias_visual = true;       // refine the gyro bias from visual rotations
  double no_imu_warning_s = 1.0;       // s of frames without IMU data before warning
};

class ImuFusion {
 public:
  ImuFusion(const ImuParams& imu, const GroundParams& ground, const ImuFusionOptions& opt);

  // IMU pose in the camera frame (from EuRoC T_BS, tf, or ImuParams::T_cam_imu).
  void setExtrinsic(const Eigen::Isometry3d& T_cam_imu);
  const Eigen::Isometry3d& extrinsic() const { return T_cam_imu_; }

  void addSample(const ImuSample& s);

  // Gyro rotation between two camera stamps, R_cam(t_prev)_cam(t_cur), using the current bias.
  // false when the IMU does not cover the interval (gap, not yet received, no data).
  bool rotationPrior(double t_prev_cam, double t_cur_cam, Eigen::Matrix3d* R_prev_cur,
                     ImuDeltaStatus* status = nullptr) const;

  // Translation prior for tracking the image at t_cur_cam from the last updated frame
  // (stamp t_prev_cam, must be the last update() and tracked): the camera displacement in the
  // VO frame (visual units) predicted by the velocity filter, and its 1-sigma per axis
  // (visual units). false when velocity_prior is off or the filter, the scale or the IMU
  // interval is not available.
  bool motionPrior(double t_prev_cam, double t_cur_cam, Eigen::Vector3d* dc_vis,
                   double* sigma_vis) const;
  // Before update(): the camera displacement (VO frame, visual units) from the frame at
  // t_from_cam to the one about to be updated as the edges alone measured it (without the
  // translation prior); the velocity filter uses it instead of the pose difference.
  void setVisualDisplacement(double t_from_cam, const Eigen::Vector3d& dc_vis);

  // After tracking a frame. T_vis_cam: camera pose in the VO frame; tracking_ok false when
  // the pose is not usable (lost, re-initialising). points_vis: optional 3D edge points in
  // the VO frame (visual units) for the ground plane, with optional weights.
  const ImuFusionState& update(double t_cam, const Eigen::Isometry3d& T_vis_cam, bool tracking_ok,
                               const std::vector<Eigen::Vector3d>* points_vis = nullptr,
                               const std::vector<double>* weights = nullptr);

  const ImuFusionState& state() const { return st_; }
  const ImuBuffer& buffer() const { return buf_; }

  // The VO re-initialised with a new frame/scale: keep gravity knowledge of the IMU, bias and
  // scale history, but forget the trajectory (the next update starts a new VO frame; gravity
  // alignment is redone for it).
  void resetVisual();
  // The VO rescaled its map/trajectory by factor (visual units multiplied by factor).
  void rescaleVisual(double factor);
  // Forget everything but the extrinsic.
  void reset();

  // Convenience: the fusion outputs of FrameResult (scale, gravity, IMU flags, heights).
  void fill(FrameResult* out) const;

 private:
  bool alignGravity(double t_cam, const Eigen::Matrix3d& R_vis_cam);
  static Eigen::Matrix3d levelOdom();
  void tiltOdomToUp(const Eigen::Vector3d& up_vis);
  // Gyro propagation of "up" over d, then (unless skip_accel) the accelerometer correction
  // with time constant gravity_track_s that assumes zero mean linear acceleration.
  void trackUp(const ImuDelta& d, bool skip_accel);
  // Accelerometer correction of "up" with the linear acceleration removed: the last three
  // frames of aid_hist_ give the metric velocity change over d (time constant
  // gravity_track_aided_s). R_odom_imu: IMU orientation at the end of d.
  void aidUp(const ImuDelta& d, const Eigen::Matrix3d& R_odom_imu);
  // Kalman filter of "up" and the gyro bias (ImuParams::gravity_kalman): error state
  // [tilt phi (IMU frame, true up = up + up x phi), rad; gyro bias error, rad/s]. The bias
  // part is the GyroBiasTracker's estimate; its own updates (still, visual) are folded in.
  void propagateUpCov(const ImuDelta& d);
  // z: measured up in the IMU frame (about unit); var: per-axis noise variance of z.
  void correctUp(const Eigen::Vector3d& z, double var);
  // z - up without its part along up (the magnitude carries no tilt).
  Eigen::Vector3d tiltResidual(const Eigen::Vector3d& z) const;
  // Updates the running residual variance *var with z and returns the noise variance to use
  // (at least gravity_noise_floor^2), before any correlation inflation.
  double measuredTiltVar(const Eigen::Vector3d& z, double dt_s, double* var) const;
  void chooseScale();
  Eigen::Vector3d gyroBias() const;

  ImuParams ip_;
  GroundParams gp_;
  ImuFusionOptions opt_;
  Eigen::Isometry3d T_cam_imu_ = Eigen::Isometry3d::Identity();
  ImuBuffer buf_;
  ImuInitializer init_;
  GyroBiasTracker bias_;
  ScaleEstimator scale_;
  GroundPlaneEstimator ground_;
  ImuFusionState st_;
  std::string config_warning_;

  bool have_prev_ = false;
  double t_prev_ = 0.0;
  Eigen::Isometry3d T_vis_cam_prev_ = Eigen::Isometry3d::Identity();
  bool prev_ok_ = false;
  double t_first_frame_ = 0.0;
  bool have_first_frame_ = false;
  double last_still_update_imu_ = -1e300;
  double t_last_imu_seen_cam_ = -1e300;
  Eigen::Vector3d up_vis_guess_ = Eigen::Vector3d(0, -1, 0);  // without gravity: camera -y
  // "up" in the IMU frame at the last frame (gyro-propagated, accelerometer-corrected).
  Eigen::Vector3d up_imu_ = Eigen::Vector3d::UnitZ();
  bool attitude_ok_ = false;
  Eigen::Matrix<double, 6, 6> P_up_ = Eigen::Matrix<double, 6, 6>::Zero();
  // Measured per-axis variance of the tilt residuals (plain and aided), for the noise of z.
  // Until measured: walking accelerations of ~1.5 m/s^2 rms (plain), ~0.5 m/s^2 of
  // visual-acceleration error (aided), over g.
  static constexpr double kInitVarPlain = 0.15 * 0.15;
  static constexpr double kInitVarAided = 0.05 * 0.05;
  double var_plain_ = kInitVarPlain;
  double var_aided_ = kInitVarAided;
  // Camera position in odom (visual units), integrated from the VO increments.
  Eigen::Vector3d c_odom_ = Eigen::Vector3d::Zero();
  bool have_c_ = false;
  // Last consecutive tracked frames for the aided "up" correction.
  struct AidFrame {
    double t;
    Eigen::Vector3d c_odom_vis;    // camera position, visual units
    Eigen::Vector3d lever_odom_m;  // IMU minus camera position, m
    // IMU velocity change without gravity over the interval ending here (odom, m/s); NaN when
    // the interval had no valid, unsaturated IMU delta.
    Eigen::Vector3d dv_imu_odom;
  };
  // Aided Kalman measurement of "up" over the last gravity_aided_span_s of aid_hist_.
  void aidUpWindow(const ImuDelta& d, const Eigen::Matrix3d& R_odom_imu);
  std::vector<AidFrame> aid_hist_;
  // Velocity filter and what the prediction from the last frame needs.
  // dc_odom: this frame's camera displacement (odom, visual units) as the edges measured it.
  void updateVelocity(double t, const Eigen::Isometry3d& T_vis_cam, bool ok, const ImuDelta& d,
                      const Eigen::Vector3d& dc_odom);
  // Camera position (odom, visual units) integrated from the visual displacements, for the
  // scale estimator when the translation prior is on.
  Eigen::Vector3d c_scale_ = Eigen::Vector3d::Zero();
  bool have_c_scale_ = false;
  VelocityFilter vel_;
  double t_vel_ = 0.0;  // stamp of the filter's state
  Eigen::Matrix3d R_odom_cam_vel_ = Eigen::Matrix3d::Identity();
  double s_ref_ = std::numeric_limits<double>::quiet_NaN();  // prior's scale, m per visual unit
  bool have_vis_disp_ = false;
  double vis_disp_from_ = 0.0;
  Eigen::Vector3d vis_disp_ = Eigen::Vector3d::Zero();
};

}  // namespace twv
