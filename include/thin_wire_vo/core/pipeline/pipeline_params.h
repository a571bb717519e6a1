// All parameters of the pipeline, one group per stage (config/default.yaml layout).
#pragma once

#include "thin_wire_vo/core/common/params.h"
#include "thin_wire_vo/core/edges/edge_detector.h"
#include "thin_wire_vo/core/imu/imu_params.h"
#include "thin_wire_vo/core/mapping/bootstrap.h"
#include "thin_wire_vo/core/mapping/depth_mapper.h"
#include "thin_wire_vo/core/tracking/tracker.h"
#include "thin_wire_vo/core/wires/wire_params.h"

namespace twv {

struct GeneralParams {
  bool use_imu = true;                 // fuse the IMU when samples arrive (never blocks without)
  double max_time_gap_s = 1.0;         // s, a larger forward jump between frames resets
  double camera_height_m = 1.3;        // m, nominal camera height above ground (scale fallback)
  double camera_height_sigma_m = 0.1;  // m, how well that height is known (person, posture)
  bool camera_height_scale = true;     // without IMU scale, fix the scale from the ground plane
  double no_imu_warning_s = 1.0;       // s of frames without IMU data (use_imu on) before warning

  template <class V>
  void visit(V& v) {
    v("use_imu", use_imu, "fuse the IMU when samples arrive; without samples runs visual-only");
    v("max_time_gap_s", max_time_gap_s, "s, a forward time jump larger than this resets tracking");
    v("camera_height_m", camera_height_m,
      "m, nominal camera height above the ground (scale fallback without IMU)");
    v("camera_height_sigma_m", camera_height_sigma_m,
      "m, uncertainty of camera_height_m (person, posture)");
    v("camera_height_scale", camera_height_scale,
      "without an IMU scale, take the metric scale from the ground plane and camera_height_m "
      "(false: visual units)");
    v("no_imu_warning_s", no_imu_warning_s,
      "s of frames without IMU samples (use_imu true) before a warning");
  }
};

// Visual-odometry policy of the pipeline: keyframes and what to do when tracking fails.
// Each image is tracked against the current keyframe; every image gets a full depth map
// (propagated from the keyframe and updated with the keyframe -> image observation), but
// only a keyframe's map is carried on. kf_max_translation_rel = 0 makes every tracked image
// the next keyframe (frame-to-frame, as REBVO): every observation then enters the depth
// filter. Measured on the synthetic suite (seeds 1+2, monocular): mean Sim(3) ATE 3.6 %
// at 0, 5.9 % at 0.003, 11.2 % at 0.01, 9.9 % at 0.03 (the small 320x240 corridor test of
// pipeline_test prefers 0.03: 1.9 % against 6.0 %).
struct VoParams {
  double kf_max_translation_rel =
      0.0;  // new keyframe when |t| x median inverse depth exceeds this (0: every frame)
  double kf_max_rotation_deg =
      5.0;  // deg, new keyframe when the rotation from the keyframe exceeds this
  // A still camera keeps its keyframe below this |t| x median inverse depth and rotation.
  // Off by default: at 0.002 / 0.2 deg the static EuRoC drift halves (0.23 -> 0.12 deg and
  // 9.6 -> 4.6 mm over 3.8 s) but the suite's monocular Sim(3) ATE rises 3.6 -> 4.6 %.
  double kf_still_translation_rel = 0.0;
  double kf_still_rotation_deg = 0.2;  // deg
  double kf_min_quality = 0.45;        // new keyframe when the tracking quality falls below this
  double kf_max_age_s = 3.0;           // s, new keyframe at least this often
  int min_init_points = 150;           // edge points a frame needs to (re)initialise the map
  double recover_window_s =
      0.5;  // s, after a failure keep trying against the last good map this long
  double extrapolate_window_s =
      0.25;  // s, while lost the pose follows the constant-velocity model this long, then holds
  bool retry_without_prior =
      true;  // on failure retry tracking from zero motion before declaring loss

  template <class V>
  void visit(V& v) {
    v("kf_max_translation_rel", kf_max_translation_rel,
      "a new keyframe is taken when the translation from the keyframe x median inverse depth "
      "exceeds this");
    v("kf_max_rotation_deg", kf_max_rotation_deg,
      "deg, a new keyframe is taken when the rotation from the keyframe exceeds this");
    v("kf_still_translation_rel", kf_still_translation_rel,
      "the keyframe is kept while the translation from it x median inverse depth stays below "
      "this and the rotation below kf_still_rotation_deg (a still camera does not drift; 0 = "
      "off, e.g. 0.002 for long stationary use)");
    v("kf_still_rotation_deg", kf_still_rotation_deg,
      "deg, rotation from the keyframe below which a still camera keeps it");
    v("kf_min_quality", kf_min_quality,
      "0..1, a new keyframe is taken when the tracking quality falls below this");
    v("kf_max_age_s", kf_max_age_s, "s, a new keyframe is taken at least this often");
    v("min_init_points", min_init_points,
      "edge points a frame needs to (re)initialise the depth map");
    v("recover_window_s", recover_window_s,
      "s, after a tracking failure the last good map is tried this long before re-initialising");
    v("extrapolate_window_s", extrapolate_window_s,
      "s, while lost the pose follows the constant-velocity model this long, then holds");
    v("retry_without_prior", retry_without_prior,
      "on failure retry tracking from zero motion before declaring the frame lost");
  }
};

struct PipelineParams {
  GeneralParams general;
  EdgeParams edges;
  TrackingParams tracking;
  MappingParams mapping;
  BootstrapParams bootstrap;
  VoParams vo;
  ImuParams imu;
  GroundParams ground;
  WireParams wires;

  template <class V>
  void visit(V& v) {
    visitGroup(v, "general", general);
    visitGroup(v, "edges", edges);
    visitGroup(v, "tracking", tracking);
    visitGroup(v, "mapping", mapping);
    visitGroup(v, "bootstrap", bootstrap);
    visitGroup(v, "vo", vo);
    visitGroup(v, "imu", imu);
    visitGroup(v, "ground", ground);
    visitGroup(v, "wires", wires);
  }
};

}  // namespace twv
