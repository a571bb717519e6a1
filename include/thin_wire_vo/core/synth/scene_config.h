// Parameters of a synthetic pedestrian walk (synth_walk). A SceneConfig is fully concrete:
// the built-in scenes draw their values from the seed within their description, and the
// world builder (world.h) derives the clutter layout and textures from the same seed, so
// (SceneConfig, seed) -> byte-identical output. Every field is reflected through visit()
// (params.h) so the tool can read/write it as YAML (scene.yaml) without a second list.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "thin_wire_vo/core/common/params.h"

namespace twv::synth {

struct CameraSpec {
  int width = 752, height = 480;  // px
  double fps = 30.0;              // Hz
  double hfov_deg = 78.0;         // horizontal field of view, deg (fx = fy)
  double height_m = 1.35;         // optical centre above ground when standing, m
  double pitch_deg = 8.0;         // downward pitch of the optical axis, deg
  double exposure_ms = 8.0;       // exposure time (length of the motion blur), ms

  template <class V>
  void visit(V& v) {
    v("width", width, "image width, px");
    v("height", height, "image height, px");
    v("fps", fps, "frame rate, Hz");
    v("hfov_deg", hfov_deg, "horizontal field of view, deg (square pixels, no distortion)");
    v("height_m", height_m, "camera optical centre above the ground, m (chest mount)");
    v("pitch_deg", pitch_deg, "downward pitch of the optical axis, deg");
    v("exposure_ms", exposure_ms,
      "exposure time, ms; motion blur integrates the image motion over it");
  }
};

struct WalkSpec {
  double start_time_s = 1.0;  // timestamp of the first frame / IMU sample, s
  double duration_s = 30.0;   // s
  double still_s = 1.5;       // standing still at the start, s
  double accel_s = 2.0;       // smooth ramp to walking speed, s
  double speed_mps = 1.2;     // forward walking speed, m/s
  double speed_var = 0.05;    // relative amplitude of slow speed changes
  double speed_var_period_s = 9.0;
  double curve_amp_m = 1.0;  // lateral amplitude of the gentle path curves, m
  double curve_wavelength_m = 45.0;
  double curve_phase_rad = 0.0;
  double step_hz = 1.9;        // step frequency (vertical bob); sway/yaw at half of it, Hz
  double bob_m = 0.03;         // vertical gait bobbing amplitude, m
  double sway_m = 0.02;        // lateral sway amplitude, m
  double surge_m = 0.01;       // forward/backward surge amplitude, m
  double yaw_osc_deg = 1.5;    // yaw oscillation amplitude at stride frequency, deg
  double roll_osc_deg = 1.0;   // deg
  double pitch_osc_deg = 0.8;  // deg, at step frequency
  double gait_phase_rad = 0.0;

  template <class V>
  void visit(V& v) {
    v("start_time_s", start_time_s, "timestamp of the first frame and IMU sample, s");
    v("duration_s", duration_s, "length of the walk, s");
    v("still_s", still_s, "standing still at the start (IMU initialisation), s");
    v("accel_s", accel_s, "smooth acceleration to walking speed, s");
    v("speed_mps", speed_mps, "forward walking speed, m/s");
    v("speed_var", speed_var, "relative amplitude of slow walking-speed changes");
    v("speed_var_period_s", speed_var_period_s, "period of the walking-speed changes, s");
    v("curve_amp_m", curve_amp_m, "lateral amplitude of the gentle path curves, m");
    v("curve_wavelength_m", curve_wavelength_m, "wavelength of the path curves, m");
    v("curve_phase_rad", curve_phase_rad, "phase of the path curves, rad");
    v("step_hz", step_hz, "step frequency (vertical bobbing); sway and yaw at half of it, Hz");
    v("bob_m", bob_m, "vertical gait bobbing amplitude, m");
    v("sway_m", sway_m, "lateral sway amplitude, m");
    v("surge_m", surge_m, "forward surge amplitude, m");
    v("yaw_osc_deg", yaw_osc_deg, "yaw oscillation amplitude (stride frequency), deg");
    v("roll_osc_deg", roll_osc_deg, "roll oscillation amplitude (stride frequency), deg");
    v("pitch_osc_deg", pitch_osc_deg, "pitch oscillation amplitude (step frequency), deg");
    v("gait_phase_rad", gait_phase_rad, "phase of the gait oscillations, rad");
  }
};

struct PhotoSpec {
  double brightness = 1.0;       // exposure x gain scale (1 = well exposed daylight)
  double drift = 0.06;           // relative amplitude of the slow auto-exposure drift
  double drift_period_s = 13.0;  // s
  int steps = 2;                 // number of auto-exposure step changes during the walk
  double step_size = 0.25;       // max relative size of a step change
  double read_noise = 1.2;       // sensor read noise sigma at gain 1, grey levels
  double shot_noise = 2.0;       // shot noise sigma at white, gain 1, grey levels
  double gain = 1.0;             // analogue gain; multiplies the noise
  double vignetting = 0.3;       // relative darkening in the image corners
  double sun_elevation_deg = 40.0;
  double sun_azimuth_deg = 30.0;  // from the world x axis, deg
  double sun = 0.6;               // direct light
  double ambient = 0.45;          // sky light on a horizontal surface
  double sky = 0.9;               // sky radiance near the zenith (1 = white at brightness 1)
  double lit_windows = 0.0;       // fraction of windows lit from inside (evening)

  template <class V>
  void visit(V& v) {
    v("brightness", brightness, "exposure x gain scale (1 = well exposed daylight)");
    v("drift", drift, "relative amplitude of the slow auto-exposure drift");
    v("drift_period_s", drift_period_s, "period of the auto-exposure drift, s");
    v("steps", steps, "number of auto-exposure step changes during the walk");
    v("step_size", step_size, "maximal relative size of one step change");
    v("read_noise", read_noise, "read noise sigma at gain 1, grey levels");
    v("shot_noise", shot_noise, "shot noise sigma at full white and gain 1, grey levels");
    v("gain", gain, "analogue gain (multiplies the noise)");
    v("vignetting", vignetting, "relative darkening in the image corners (0 = none)");
    v("sun_elevation_deg", sun_elevation_deg, "sun elevation, deg");
    v("sun_azimuth_deg", sun_azimuth_deg, "sun azimuth from the world x axis, deg");
    v("sun", sun, "direct sun light intensity");
    v("ambient", ambient, "sky light on a horizontal surface");
    v("sky", sky, "sky radiance near the zenith");
    v("lit_windows", lit_windows, "fraction of windows lit from inside (evening scenes)");
  }
};

struct ImuSpec {
  double rate_hz = 200.0;
  double gyro_noise_density = 0.005;  // rad/s/sqrt(Hz)
  double gyro_random_walk = 2e-4;     // rad/s^2/sqrt(Hz)
  double accel_noise_density = 0.05;  // m/s^2/sqrt(Hz)
  double accel_random_walk = 2e-3;    // m/s^3/sqrt(Hz)
  double gyro_bias_sigma = 0.005;     // initial bias sigma per axis, rad/s
  double accel_bias_sigma = 0.05;     // initial bias sigma per axis, m/s^2

  template <class V>
  void visit(V& v) {
    v("rate_hz", rate_hz, "IMU rate, Hz");
    v("gyro_noise_density", gyro_noise_density, "gyro white noise, rad/s/sqrt(Hz)");
    v("gyro_random_walk", gyro_random_walk, "gyro bias random walk, rad/s^2/sqrt(Hz)");
    v("accel_noise_density", accel_noise_density, "accelerometer white noise, m/s^2/sqrt(Hz)");
    v("accel_random_walk", accel_random_walk, "accelerometer bias random walk, m/s^3/sqrt(Hz)");
    v("gyro_bias_sigma", gyro_bias_sigma, "initial gyro bias sigma per axis, rad/s");
    v("accel_bias_sigma", accel_bias_sigma, "initial accelerometer bias sigma per axis, m/s^2");
  }
};

struct WorldSpec {
  std::string environment = "street";  // street | park | alley | open
  double corridor_half_width_m = 0.4;  // half width of the walking corridor, m
  double facade_left_m = 4.0;          // lateral distance of the left facades (street/alley), m
  double facade_right_m = 14.0;        // right facades (across the road / alley), m
  double pole_spacing_m = 24.0;        // utility / lamp poles along the path, m
  double tree_spacing_m = 14.0;        // m (0 = no trees)
  double parked_spacing_m = 9.0;       // parked cars / bins / benches, m (0 = none)
  int overhead_lines = 2;              // power/telecom lines along the street between poles
  double low_texture = 0.4;            // fraction of plain (untextured) facades

  template <class V>
  void visit(V& v) {
    v("environment", environment, "street | park | alley | open (ground and sky only)");
    v("corridor_half_width_m", corridor_half_width_m, "half width of the walking corridor, m");
    v("facade_left_m", facade_left_m, "lateral distance of the facades on the left, m");
    v("facade_right_m", facade_right_m, "lateral distance of the facades on the right, m");
    v("pole_spacing_m", pole_spacing_m, "spacing of poles along the path, m (0 = none)");
    v("tree_spacing_m", tree_spacing_m, "mean spacing of trees, m (0 = none)");
    v("parked_spacing_m", parked_spacing_m, "mean spacing of parked objects, m (0 = none)");
    v("overhead_lines", overhead_lines,
      "number of power/telecom lines strung along the path between poles");
    v("low_texture", low_texture, "fraction of plain, low-texture facades (0..1)");
  }
};

// One wire the scene must contain. Crossing wires (head, torso, overhead, low) cross the
// path at `along_m`; side wires run alongside it at `lateral_m`. The world builder
// checks that the realised geometry has the stated level and fails otherwise.
struct WireSpec {
  std::string level = "head";         // head | torso | overhead | low | side
  double along_m = 15.0;              // path distance of the crossing (side: of the span centre), m
  double height_m = 1.8;              // lowest height within the corridor (side: lowest point), m
  double diameter_m = 0.003;          // m
  double sag_m = 0.25;                // sag at mid-span below the chord, m
  double angle_deg = 85.0;            // crossing angle to the path direction (90 = perpendicular)
  double left_m = 4.0;                // lateral reach of the left anchor (crossing wires), m
  double right_m = 4.0;               // lateral reach of the right anchor (crossing wires), m
  double slope_m = 0.2;               // anchor height difference right minus left (before sag), m
  double lateral_m = 2.0;             // side wires: signed lateral offset, + = left, m
  double span_m = 10.0;               // side wires: length, m
  double albedo = 0.08;               // reflectance: dark cable ~0.05-0.15, bright/metal ~0.6-0.9
  std::string left_anchor = "pole";   // pole | facade | tree
  std::string right_anchor = "pole";  // pole | facade | tree

  template <class V>
  void visit(V& v) {
    v("level", level, "head | torso | overhead | low | side");
    v("along_m", along_m,
      "distance along the path of the crossing (side wires: of the span centre), m");
    v("height_m", height_m, "lowest height within the corridor (side wires: lowest point), m");
    v("diameter_m", diameter_m, "wire diameter, m");
    v("sag_m", sag_m, "catenary sag at mid-span below the chord, m");
    v("angle_deg", angle_deg, "crossing angle to the path direction, deg (90 = perpendicular)");
    v("left_m", left_m, "lateral reach of the left anchor, m");
    v("right_m", right_m, "lateral reach of the right anchor, m");
    v("slope_m", slope_m, "anchor height difference, right minus left, m");
    v("lateral_m", lateral_m, "side wires: signed lateral offset from the path, + = left, m");
    v("span_m", span_m, "side wires: span length, m");
    v("albedo", albedo, "wire reflectance (dark ~0.05-0.15, bright ~0.6-0.9)");
    v("left_anchor", left_anchor, "pole | facade | tree");
    v("right_anchor", right_anchor, "pole | facade | tree");
  }
};

struct SceneConfig {
  std::string name = "custom";
  int seed = 0;  // 0 .. 2^31-1
  CameraSpec camera;
  WalkSpec walk;
  PhotoSpec photo;
  ImuSpec imu;
  WorldSpec world;
  std::vector<WireSpec> wires;

  // Scalar fields as "group/name" (the wires list is handled separately).
  template <class V>
  void visit(V& v) {
    v("name", name, "scene name");
    v("seed", seed, "random seed (layout, textures, noise)");
    visitGroup(v, "camera", camera);
    visitGroup(v, "walk", walk);
    visitGroup(v, "photo", photo);
    visitGroup(v, "imu", imu);
    visitGroup(v, "world", world);
  }
};

// Names of the built-in scenes (a contract: street_head_wire, park_torso_wire,
// alley_two_wires, side_wires_only, no_wires, dim_evening, fast_walk, demo).
std::vector<std::string> builtinSceneNames();
bool isBuiltinScene(const std::string& name);
// The built-in scene `name` with its parameters drawn from `seed`. Throws
// std::invalid_argument for an unknown name.
SceneConfig builtinScene(const std::string& name, int seed);
// Empty string if every parameter is within its allowed range, else a one-line reason.
std::string validateConfig(const SceneConfig& config);
// Number of frames of the walk.
int frameCount(const SceneConfig& config);
// Timestamp of frame i, ns (integer arithmetic: exact and reproducible).
int64_t frameStampNs(const SceneConfig& config, int i);

}  // namespace twv::synth
