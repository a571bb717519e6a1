// Parameters of the IMU module (buffer, initialisation, bias tracking, metric scale) and of
// the ground-plane estimator. Every field is reflected by visit() with its unit.
#pragma once

#include <string>

namespace twv {

struct ImuParams {
  // Time and buffer.
  double time_offset_s = 0.0;         // t_imu = t_cam + time_offset_s
  double gap_threshold_s = 0.1;       // s, larger spacing between samples invalidates an interval
  double max_extrapolation_s = 0.02;  // s, hold the first/last sample this far beyond the data
  double duplicate_tolerance_s =
      1e-6;                         // s, samples closer than this to a stored one are duplicates
  double buffer_duration_s = 20.0;  // s of samples kept (older ones are dropped)
  int buffer_max_samples = 20000;   // hard cap on stored samples
  // Saturation: explicit limits, plus detection of clipped plateaus (equal values in a row).
  double gyro_saturation_radps = 34.9;   // rad/s, |axis| at or above is saturated (2000 deg/s)
  double accel_saturation_mps2 = 156.9;  // m/s^2, |axis| at or above is saturated (16 g)
  double clip_min_gyro_radps = 8.7;      // rad/s, plateaus above this are clipping
  double clip_min_accel_mps2 = 19.6;     // m/s^2, plateaus above this are clipping (2 g)
  int clip_run_samples = 3;              // equal consecutive values that make a plateau
  // Stillness and initialisation.
  double still_window_s = 1.0;         // s, window analysed for stillness
  double still_block_s = 0.1;          // s, spreads are taken over block means (ignores vibration)
  double still_gyro_std_radps = 0.02;  // rad/s, max spread of the gyro block means when still
  double still_accel_std_mps2 = 0.15;  // m/s^2, max spread of the accel block means when still
  double still_max_gyro_radps = 0.1;   // rad/s, max |mean gyro| (bias) accepted when still
  double still_accel_norm_tol_mps2 = 0.8;  // m/s^2, | |mean accel| - gravity | when still
  double gravity_mps2 = 9.80665;           // m/s^2, magnitude of gravity
  double gravity_track_s = 30.0;        // s, accelerometer correction of "up" (0: fixed after init)
  double gravity_track_aided_s = 10.0;  // s, the same once the metric scale is valid, with the
                                        // visual linear acceleration removed (0: not aided)
  // Kalman filter of "up" and the gyro bias (instead of the two fixed time constants above,
  // which then only switch the corrections on): the accelerometer's tilt measurements also
  // correct the horizontal gyro bias, which a still start knows only to ~noise/sqrt(T).
  bool gravity_kalman = true;
  double gravity_corr_s = 0.25;       // s, correlation time of walking accelerations (plain)
  double gravity_aided_span_s = 0.5;  // s, window of the aided measurement (velocity change)
  double gravity_noise_avg_s = 2.0;   // s, averaging time of the measured residual variance
  double gravity_noise_floor = 0.01;  // rad, floor of one frame's tilt measurement noise
  double init_timeout_s = 3.0;        // s of data without stillness before a moving init
  // Gyro bias tracking (3-state Kalman filter).
  double gyro_bias_sigma_radps = 0.02;  // rad/s, prior sigma of the bias without a still period
  double gyro_bias_walk_radps_sqrts = 2e-4;  // rad/s/sqrt(s), bias random walk
  double gyro_noise_radps = 0.01;            // rad/s, per-sample gyro noise (still updates)
  // x the gyro prior's information against the edges (see below). 100 until session 9; 10
  // together with mapping/scale_consistency: a strong gyro prior makes the tracked
  // translation absorb the edges' misfit, and its length error is what drives the VO's scale
  // drift (bench/scale/oracle_parts.sh).
  double gyro_prior_gain = 10.0;
  double visual_rotation_sigma_rad = 0.004;  // rad, noise of one frame-to-frame visual rotation
  double bias_outlier_rad = 0.035;           // rad, larger gyro-vs-visual disagreement is ignored
  // Metric scale (exponentially forgetting least squares over velocity-difference triplets).
  double scale_span_min_s = 0.15;  // s, shortest span of a triplet
  double scale_span_max_s = 0.6;   // s, longest span of a triplet
  int scale_span_count = 3;        // spans, geometrically spaced in [min, max]
  double scale_forget_s = 8.0;     // s of excited motion, forgetting time constant
  // s, the same for the short window (0: long window only). It was off by default until
  // session 7 (at 3 s the wire alerts got worse: hazard wires alerted 12 -> 9 of 16, false-
  // alert events 11 -> 19). With tracking's depth_noise_correction, which removed the
  // systematic part of the VO's scale drift, 3 s is better on seeds 1-4 (32 walks):
  // |scale error| 12.8 -> 11.6 % [16.3 -> 13.9 %], metric ATE 5.2 -> 4.6 % [6.2 -> 5.6 %],
  // hazard wires alerted >= 2 s ahead 9 -> 11, false-alert events 31 -> 28; but the median
  // distance error rose 17.4 -> 19.0 % [24.3 -> 29.2 %]. Session 13, 2 s against 3 s (seeds
  // 1-6 [held out 7-10]): wscale 8.8 -> 8.4 % [7.7 -> 7.1 %], distance error 11.3 -> 10.3 %
  // [12.7 -> 10.9 %], but false-alert events 32 -> 38 [18 -> 29]: kept at 3 s.
  double scale_short_forget_s = 3.0;
  // 1/s of excited motion, prior sigma of the relative drift rate of the VO's scale in the
  // long window (0: constant scale in the window; see ScaleEstimator). Off by default: at
  // 0.05 the suite's walking scale error fell 16.1 -> 15.7 % [22.2 -> 16.8 %] but the scale
  // then follows the VO's random drift with more noise: metric ATE 5.2 -> 6.6 % [6.2 ->
  // 7.2 %], false-alert events 14 -> 19 [17 -> 22] (seeds 1 2 [3 4], with the tracking's
  // depth_noise_correction, which removed the systematic part of the drift). Session 13,
  // seeds 1-6 at 0.02 / 0.05: wscale 8.8 -> 14.5 / 14.2 %, metric ATE 3.8 -> 6.3 / 6.4 %.
  double scale_drift_sigma_per_s = 0.0;
  // Disagreement (sigmas) at which the short window takes over. Session 13, 1 instead of 2
  // (seeds 1-6): wscale 8.8 -> 9.0 %, alerted >= 2 s ahead 28 -> 25 of 48.
  double scale_switch_sigmas = 2.0;
  double scale_meas_sigma_mps2 = 0.15;     // m/s^2, assumed noise of one triplet equation
  double scale_min_excitation_mps2 = 0.3;  // m/s^2, rms linear acceleration for full confidence
  double scale_target_rel_sigma = 0.03;    // relative sigma of the scale counted as converged
  double scale_min_time_s = 2.0;           // s of constraints before the scale is reported valid
  double accel_bias_sigma_mps2 = 0.2;      // m/s^2, prior sigma of the accelerometer bias
  bool scale_refine_gravity = true;        // estimate a small tilt of gravity in odom
  double gravity_tilt_sigma_deg = 2.0;     // deg, prior sigma of that tilt
  // Tight coupling of the translation (VelocityFilter): the metric IMU velocity, propagated by
  // the accelerometer and corrected by the visual displacements, predicts each frame's
  // translation as a prior for tracking (off: constant-velocity guess, no prior).
  bool velocity_prior = false;
  double velocity_random_walk_mps_sqrts = 0.1;  // m/s/sqrt(s), accel error (noise, bias, tilt)
  double velocity_meas_sigma_rel = 0.2;         // x |v|, noise of one frame's visual velocity
  double velocity_meas_sigma_mps = 0.05;        // m/s, floor of that noise
  double velocity_max_dead_reckoning_s = 0.5;   // s without a visual measurement -> reset
  double motion_prior_sigma_gain = 1.0;         // x the predicted displacement's sigma
  double motion_prior_min_sigma_m = 0.001;      // m, floor of the prior's sigma per frame
  // s, the prior converts metres to visual units with a reference scale that follows the
  // estimate with this time constant (0: the current estimate). A prior in the current
  // estimate only smooths (the estimate follows the map); a held reference pulls the map
  // back to it, which is what stops the scale from drifting.
  double motion_prior_scale_follow_s = 0.0;
  // Extrinsic as a parameter (used when neither the dataset nor tf gives one).
  std::string T_cam_imu =
      "";  // "x y z qx qy qz qw": IMU pose in the camera frame; empty = identity

  template <class V>
  void visit(V& v) {
    v("time_offset_s", time_offset_s, "s, IMU clock minus camera clock: t_imu = t_cam + offset");
    v("gap_threshold_s", gap_threshold_s,
      "s, a larger spacing between IMU samples makes the frame interval invalid (visual-only)");
    v("max_extrapolation_s", max_extrapolation_s,
      "s, the first/last IMU sample is held this far beyond the data");
    v("duplicate_tolerance_s", duplicate_tolerance_s,
      "s, a sample this close to a stored stamp is a duplicate and dropped");
    v("buffer_duration_s", buffer_duration_s, "s of IMU samples kept in memory");
    v("buffer_max_samples", buffer_max_samples, "samples, hard cap of the IMU buffer");
    v("gyro_saturation_radps", gyro_saturation_radps,
      "rad/s, a gyro axis at or above this magnitude is saturated");
    v("accel_saturation_mps2", accel_saturation_mps2,
      "m/s^2, an accelerometer axis at or above this magnitude is saturated");
    v("clip_min_gyro_radps", clip_min_gyro_radps,
      "rad/s, runs of equal gyro values above this magnitude are clipping");
    v("clip_min_accel_mps2", clip_min_accel_mps2,
      "m/s^2, runs of equal accel values above this magnitude are clipping");
    v("clip_run_samples", clip_run_samples,
      "samples, length of a run of equal values that counts as clipping");
    v("still_window_s", still_window_s,
      "s, window analysed for stillness (bias and gravity initialisation)");
    v("still_block_s", still_block_s,
      "s, stillness spreads are measured on means over blocks of this length (vibration averages "
      "out)");
    v("still_gyro_std_radps", still_gyro_std_radps,
      "rad/s, max standard deviation of the gyro block means in a still window");
    v("still_accel_std_mps2", still_accel_std_mps2,
      "m/s^2, max standard deviation of the accelerometer block means in a still window");
    v("still_max_gyro_radps", still_max_gyro_radps,
      "rad/s, max mean gyro magnitude (bias) of a still window");
    v("still_accel_norm_tol_mps2", still_accel_norm_tol_mps2,
      "m/s^2, max difference of the mean accel norm from gravity when still");
    v("gravity_mps2", gravity_mps2, "m/s^2, magnitude of gravity");
    v("gravity_track_s", gravity_track_s,
      "s, time constant of the accelerometer correction of the gyro-tracked up direction; odom "
      "tilt follows it every frame (0: odom fixed at the initial alignment)");
    v("gravity_track_aided_s", gravity_track_aided_s,
      "s, time constant of that correction while the IMU scale is valid: the linear acceleration "
      "(visual acceleration x scale, plus the lever arm) is removed from the specific force first, "
      "so a short time constant can cancel the gyro drift (0: never aided)");
    v("gravity_kalman", gravity_kalman,
      "track up and the gyro bias with a Kalman filter whose accelerometer tilt measurements also "
      "correct the horizontal gyro bias (the time constants above then only switch corrections "
      "on)");
    v("gravity_corr_s", gravity_corr_s,
      "s, correlation time of walking accelerations: the plain tilt measurement's noise (measured "
      "online) is inflated by this over the frame interval");
    v("gravity_aided_span_s", gravity_aided_span_s,
      "s, window of the aided tilt measurement: the IMU's velocity change over it minus the "
      "visual one (per-frame visual accelerations are too noisy to weigh one by one)");
    v("gravity_noise_avg_s", gravity_noise_avg_s,
      "s, averaging time of the measured tilt-residual variance");
    v("gravity_noise_floor", gravity_noise_floor,
      "rad, floor of one frame's tilt measurement noise");
    v("init_timeout_s", init_timeout_s,
      "s of IMU data without a still period before gravity is initialised while moving");
    v("gyro_bias_sigma_radps", gyro_bias_sigma_radps,
      "rad/s, prior sigma of the gyro bias when initialised while moving");
    v("gyro_bias_walk_radps_sqrts", gyro_bias_walk_radps_sqrts,
      "rad/s/sqrt(s), gyro bias random walk of the bias tracker");
    v("gyro_noise_radps", gyro_noise_radps,
      "rad/s, per-sample gyro noise (weight of still-period bias updates)");
    v("gyro_prior_gain", gyro_prior_gain,
      "factor on the information of the gyro rotation prior in tracking: the edge residuals are "
      "not independent (depth errors are shared along chains and across the map), so their "
      "summed information overstates the visual rotation's precision by about this much");
    v("visual_rotation_sigma_rad", visual_rotation_sigma_rad,
      "rad, noise of a frame-to-frame visual rotation (bias tracking)");
    v("bias_outlier_rad", bias_outlier_rad,
      "rad, gyro-vs-visual rotation disagreements above this are ignored");
    v("scale_span_min_s", scale_span_min_s,
      "s, shortest span of the velocity-difference triplets of the scale estimator");
    v("scale_span_max_s", scale_span_max_s, "s, longest span of the velocity-difference triplets");
    v("scale_span_count", scale_span_count,
      "number of spans, geometrically spaced between min and max");
    v("scale_forget_s", scale_forget_s,
      "s of excited motion, time constant of the scale estimator's forgetting");
    v("scale_short_forget_s", scale_short_forget_s,
      "s of excited motion, forgetting time constant of the second, short window that follows a "
      "drifting VO scale; it is used only where it disagrees with the long window (0: long only)");
    v("scale_drift_sigma_per_s", scale_drift_sigma_per_s,
      "1/s of excited motion, prior sigma of the relative drift rate of the VO's scale, "
      "fitted in the long window so that the scale does not lag behind a drifting VO (0: "
      "constant scale in the window; off by default, see imu_params.h)");
    v("scale_switch_sigmas", scale_switch_sigmas,
      "sigmas of the difference of the two windows' scales beyond which the short window takes "
      "over (linearly over the next sigma)");
    v("scale_meas_sigma_mps2", scale_meas_sigma_mps2,
      "m/s^2, assumed noise of one triplet equation");
    v("scale_min_excitation_mps2", scale_min_excitation_mps2,
      "m/s^2, rms linear acceleration needed for full scale confidence");
    v("scale_target_rel_sigma", scale_target_rel_sigma,
      "relative scale sigma below which the scale counts as converged");
    v("scale_min_time_s", scale_min_time_s, "s of excited motion before the scale is reported");
    v("accel_bias_sigma_mps2", accel_bias_sigma_mps2,
      "m/s^2, prior sigma of the accelerometer bias");
    v("scale_refine_gravity", scale_refine_gravity,
      "estimate a small tilt of gravity together with the scale");
    v("gravity_tilt_sigma_deg", gravity_tilt_sigma_deg, "deg, prior sigma of the gravity tilt");
    v("velocity_prior", velocity_prior,
      "track each frame with a translation prior from the IMU velocity filter (accelerometer-"
      "propagated metric velocity corrected by the visual displacements) instead of constant "
      "velocity");
    v("velocity_random_walk_mps_sqrts", velocity_random_walk_mps_sqrts,
      "m/s/sqrt(s), velocity random walk of the filter (accelerometer noise, bias, gravity tilt)");
    v("velocity_meas_sigma_rel", velocity_meas_sigma_rel,
      "noise of one frame's visual velocity relative to the speed");
    v("velocity_meas_sigma_mps", velocity_meas_sigma_mps,
      "m/s, floor of the noise of one frame's visual velocity");
    v("velocity_max_dead_reckoning_s", velocity_max_dead_reckoning_s,
      "s without an accepted visual measurement after which the velocity filter resets");
    v("motion_prior_sigma_gain", motion_prior_sigma_gain,
      "factor on the sigma of the predicted displacement used as the tracking prior");
    v("motion_prior_min_sigma_m", motion_prior_min_sigma_m,
      "m, floor of the tracking prior's sigma per frame");
    v("motion_prior_scale_follow_s", motion_prior_scale_follow_s,
      "s, time constant with which the tracking prior's reference scale (m per visual unit) "
      "follows the scale estimate; a held reference pulls a drifting map back; 0 = the current "
      "estimate");
    v("T_cam_imu", T_cam_imu,
      "IMU pose in the camera frame 'x y z qx qy qz qw' (m), used when no dataset/tf extrinsic; "
      "empty = identity");
  }
};

struct GroundParams {
  double min_depression_deg = 8.0;  // deg below the horizon a point must be seen at
  double max_range_ratio = 8.0;     // horizontal distance / height beyond which points are ignored
  double cell_rel = 0.05;       // voxel size / typical drop: points are thinned to one per voxel
  double bin_rel = 0.02;        // relative width of a height histogram bin
  double inlier_rel = 0.05;     // relative height tolerance of a ground inlier
  double max_tilt_deg = 8.0;    // deg, max angle between the fitted normal and up
  int ransac_iterations = 128;  // tilted-plane hypotheses per frame
  int min_inliers = 30;         // voxels on the plane for a valid estimate
  double min_inlier_fraction = 0.15;  // of the candidate voxels below the horizon
  double max_below_fraction = 0.2;    // voxels clearly below the plane / inliers (ground is lowest)
  double smoothing_s = 0.5;           // s, time constant of the ground-height filter
  double max_jump_rel = 0.05;         // relative change accepted at once (larger: re-acquire)
  int reacquire_frames = 5;           // consistent frames needed to accept a jump
  double min_height_to_range = 0.02;  // camera height / median edge range below which the
                                      // ground is implausible as a scale cue

  template <class V>
  void visit(V& v) {
    v("min_depression_deg", min_depression_deg,
      "deg, a ground candidate is seen at least this far below the horizon");
    v("max_range_ratio", max_range_ratio,
      "ratio, points farther (horizontally) than this times the camera height are ignored");
    v("cell_rel", cell_rel,
      "voxel size relative to the median drop below the camera; candidates are thinned to one per "
      "voxel (support = area, not point density)");
    v("bin_rel", bin_rel, "relative width of a bin of the log-height histogram");
    v("inlier_rel", inlier_rel, "relative height tolerance of a ground-plane inlier");
    v("max_tilt_deg", max_tilt_deg, "deg, max angle between the fitted ground normal and up");
    v("ransac_iterations", ransac_iterations, "tilted-plane hypotheses drawn per frame");
    v("min_inliers", min_inliers, "voxels, minimal ground inliers for a valid estimate");
    v("min_inlier_fraction", min_inlier_fraction,
      "fraction of the candidate voxels below the horizon that must be inliers");
    v("max_below_fraction", max_below_fraction,
      "max voxels clearly below the plane per inlier (the ground is the lowest surface)");
    v("smoothing_s", smoothing_s, "s, time constant of the ground-height low-pass filter");
    v("max_jump_rel", max_jump_rel,
      "relative ground-height change accepted at once; larger ones need confirmation");
    v("reacquire_frames", reacquire_frames,
      "frames, consistent estimates needed to accept a ground-height jump");
    v("min_height_to_range", min_height_to_range,
      "camera height over the median range of the edge points below which a ground estimate is "
      "not used as a scale cue (a body-worn camera sees most edges within ~50 camera heights; a "
      "'ground' just under the camera is a misfit of an unconverged map)");
  }
};

}  // namespace twv
