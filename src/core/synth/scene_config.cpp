// Built-in scenes (each randomised by the seed within its description) and validation.
#include "thin_wire_vo/core/synth/scene_config.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "thin_wire_vo/core/synth/rng.h"

namespace twv::synth {
namespace {

// Common randomisation: a chest-mounted camera on a walking pedestrian in daylight.
void randomiseCommon(SceneConfig* c, Rng& r) {
  c->camera.height_m = r.uniform(1.2, 1.5);
  c->camera.pitch_deg = r.uniform(3.0, 13.0);
  c->camera.exposure_ms = r.uniform(5.0, 12.0);
  WalkSpec& w = c->walk;
  w.still_s = r.uniform(1.2, 1.8);
  w.accel_s = r.uniform(1.5, 2.5);
  w.speed_mps = r.uniform(1.0, 1.4);
  w.speed_var = r.uniform(0.02, 0.07);
  w.speed_var_period_s = r.uniform(7.0, 13.0);
  w.curve_amp_m = r.uniform(0.3, 1.5);
  w.curve_wavelength_m = r.uniform(60.0, 100.0);
  w.curve_phase_rad = r.uniform(0.0, 2 * M_PI);
  w.step_hz = r.uniform(1.7, 2.1);
  w.bob_m = r.uniform(0.012, 0.02);
  w.sway_m = r.uniform(0.01, 0.025);
  w.surge_m = r.uniform(0.005, 0.015);
  w.yaw_osc_deg = r.uniform(1.0, 2.5);
  w.roll_osc_deg = r.uniform(0.5, 1.5);
  w.pitch_osc_deg = r.uniform(0.4, 1.2);
  w.gait_phase_rad = r.uniform(0.0, 2 * M_PI);
  PhotoSpec& p = c->photo;
  p.brightness = r.uniform(0.9, 1.1);
  p.drift = r.uniform(0.03, 0.08);
  p.drift_period_s = r.uniform(8.0, 16.0);
  p.steps = r.uniformInt(1, 3);
  p.step_size = r.uniform(0.1, 0.3);
  p.read_noise = r.uniform(0.8, 1.5);
  p.shot_noise = r.uniform(1.5, 2.5);
  p.vignetting = r.uniform(0.2, 0.4);
  p.sun_elevation_deg = r.uniform(25.0, 60.0);
  p.sun_azimuth_deg = r.uniform(0.0, 360.0);
  p.sky = r.uniform(0.7, 0.95);
  c->world.low_texture = r.uniform(0.25, 0.55);
}

// Distance walked by time t (walk clock), approximately (ignores curves and speed changes).
double walkedBy(const SceneConfig& c, double t) {
  const WalkSpec& w = c.walk;
  if (t <= w.still_s) return 0;
  if (t <= w.still_s + w.accel_s) {
    const double u = (t - w.still_s) / w.accel_s;
    return w.speed_mps * w.accel_s * u * u * u * u * (2.5 + u * (-3 + u));
  }
  return w.speed_mps * (0.5 * w.accel_s + (t - w.still_s - w.accel_s));
}

double diameter(Rng& r) {
  return r.chance(0.75) ? r.uniform(0.001, 0.005) : r.uniform(0.008, 0.015);
}
double albedo(Rng& r) { return r.chance(0.65) ? r.uniform(0.04, 0.15) : r.uniform(0.55, 0.85); }

WireSpec crossingWire(Rng& r, const std::string& level, double along) {
  WireSpec s;
  s.level = level;
  s.along_m = along;
  if (level == "head")
    s.height_m = r.uniform(1.55, 2.05);
  else if (level == "torso")
    s.height_m = r.uniform(0.95, 1.45);
  else if (level == "overhead")
    s.height_m = r.uniform(3.0, 6.0);
  else
    s.height_m = r.uniform(0.3, 0.75);  // low
  s.diameter_m = diameter(r);
  s.sag_m = r.uniform(0.05, 0.5);
  s.angle_deg = r.uniform(65.0, 115.0);
  s.left_m = r.uniform(2.0, 5.0);
  s.right_m = r.uniform(1.6, 4.0);
  s.slope_m = r.uniform(-0.4, 0.4);
  s.albedo = albedo(r);
  return s;
}

WireSpec sideWire(Rng& r, double along, double lateral) {
  WireSpec s;
  s.level = "side";
  s.along_m = along;
  s.lateral_m = lateral;
  s.height_m = r.uniform(0.6, 2.2);
  s.span_m = r.uniform(6.0, 14.0);
  s.diameter_m = diameter(r);
  s.sag_m = r.uniform(0.05, 0.4);
  s.slope_m = r.uniform(-0.3, 0.3);
  s.albedo = albedo(r);
  return s;
}

// Along-path position for a hazard wire: at least `min_along` from the start and reached
// at least `margin_s` before the end of the walk.
double hazardAlong(Rng& r, const SceneConfig& c, double min_along, double margin_s, double frac_lo,
                   double frac_hi) {
  const double end = walkedBy(c, c.walk.duration_s - margin_s);
  const double lo = std::min(min_along, end), hi = end;
  return lo + (hi - lo) * r.uniform(frac_lo, frac_hi);
}

}  // namespace

std::vector<std::string> builtinSceneNames() {
  return {"street_head_wire", "park_torso_wire", "alley_two_wires", "side_wires_only",
          "no_wires",         "dim_evening",     "fast_walk",       "demo"};
}

bool isBuiltinScene(const std::string& name) {
  for (const auto& n : builtinSceneNames())
    if (n == name) return true;
  return false;
}

SceneConfig builtinScene(const std::string& name, int seed) {
  if (!isBuiltinScene(name)) throw std::invalid_argument("unknown scene '" + name + "'");
  SceneConfig c;
  c.name = name;
  c.seed = seed;
  // Stream keyed by the scene name so scenes with the same seed differ.
  uint64_t key = 1469598103934665603ull;
  for (char ch : name) key = (key ^ static_cast<unsigned char>(ch)) * 1099511628211ull;
  Rng r(static_cast<uint64_t>(seed), key);
  randomiseCommon(&c, r);
  auto street = [&]() {
    c.world.environment = "street";
    c.world.facade_left_m = r.uniform(3.5, 5.0);
    c.world.facade_right_m = r.uniform(12.0, 16.0);
    c.world.pole_spacing_m = r.uniform(20.0, 28.0);
    c.world.tree_spacing_m = r.uniform(10.0, 20.0);
    c.world.parked_spacing_m = r.uniform(7.0, 12.0);
    c.world.overhead_lines = r.uniformInt(1, 3);
  };
  auto park = [&]() {
    c.world.environment = "park";
    c.world.pole_spacing_m = r.uniform(22.0, 30.0);
    c.world.tree_spacing_m = r.uniform(8.0, 14.0);
    c.world.parked_spacing_m = r.uniform(10.0, 20.0);
    c.world.overhead_lines = r.uniformInt(0, 1);
  };
  auto overheadCrossing = [&](double along) {
    WireSpec s = crossingWire(r, "overhead", along);
    s.left_anchor = c.world.environment == "street" ? "facade" : "pole";
    c.wires.push_back(s);
  };
  if (name == "street_head_wire") {
    street();
    c.walk.duration_s = r.uniform(22.0, 28.0);
    WireSpec s = crossingWire(r, "head", hazardAlong(r, c, 14.0, 2.5, 0.0, 1.0));
    s.left_anchor = r.chance(0.5) ? "facade" : "pole";
    c.wires.push_back(s);
    overheadCrossing(r.uniform(5.0, walkedBy(c, c.walk.duration_s) + 20.0));
  } else if (name == "park_torso_wire") {
    park();
    c.walk.duration_s = r.uniform(22.0, 28.0);
    WireSpec s = crossingWire(r, "torso", hazardAlong(r, c, 14.0, 2.5, 0.0, 1.0));
    s.left_anchor = r.chance(0.5) ? "tree" : "pole";
    s.right_anchor = r.chance(0.5) ? "tree" : "pole";
    s.left_m = r.uniform(2.5, 5.0);
    s.right_m = r.uniform(2.5, 5.0);
    c.wires.push_back(s);
    WireSpec low = crossingWire(r, "low", r.uniform(6.0, walkedBy(c, c.walk.duration_s) + 10.0));
    if (std::fabs(low.along_m - s.along_m) < 3.0) low.along_m = s.along_m + 5.0;
    c.wires.push_back(low);
  } else if (name == "alley_two_wires") {
    c.world.environment = "alley";
    c.world.facade_left_m = r.uniform(1.8, 2.6);
    c.world.facade_right_m = r.uniform(1.8, 2.6);
    c.world.tree_spacing_m = 0;
    c.world.parked_spacing_m = 0;
    c.world.pole_spacing_m = 0;
    c.world.overhead_lines = 0;
    c.walk.duration_s = r.uniform(26.0, 32.0);
    c.walk.curve_amp_m = r.uniform(0.2, 0.6);
    const bool head_first = r.chance(0.5);
    const double a1 = hazardAlong(r, c, 12.0, 2.5, 0.0, 0.35);
    const double a2 = hazardAlong(r, c, 12.0, 2.5, 0.6, 1.0);
    for (int k = 0; k < 2; ++k) {
      const bool head = (k == 0) == head_first;
      WireSpec s = crossingWire(r, head ? "head" : "torso", k == 0 ? a1 : a2);
      s.left_anchor = s.right_anchor = "facade";
      c.wires.push_back(s);
    }
    for (int k = 0, n = r.uniformInt(1, 2); k < n; ++k) {
      WireSpec s =
          crossingWire(r, "overhead", r.uniform(4.0, walkedBy(c, c.walk.duration_s) + 15.0));
      s.left_anchor = s.right_anchor = "facade";
      c.wires.push_back(s);
    }
  } else if (name == "side_wires_only") {
    street();
    c.walk.duration_s = r.uniform(20.0, 26.0);
    const double D = walkedBy(c, c.walk.duration_s);
    for (int k = 0, n = r.uniformInt(2, 3); k < n; ++k) {
      const bool left = (k % 2 == 0);
      const double lat = left ? r.uniform(1.3, c.world.facade_left_m - 0.8) : -r.uniform(1.0, 1.3);
      c.wires.push_back(sideWire(r, r.uniform(8.0, D + 5.0), lat));
    }
    overheadCrossing(r.uniform(8.0, D + 10.0));
  } else if (name == "no_wires") {
    if (r.chance(0.5))
      street();
    else
      park();
    c.world.overhead_lines = 0;
    c.walk.duration_s = r.uniform(20.0, 26.0);
  } else if (name == "dim_evening") {
    street();
    c.walk.duration_s = r.uniform(22.0, 28.0);
    c.camera.exposure_ms = r.uniform(18.0, 30.0);
    c.photo.brightness = r.uniform(0.35, 0.5);
    c.photo.gain = r.uniform(3.0, 5.0);
    c.photo.sky = r.uniform(0.45, 0.6);
    c.photo.sun = r.uniform(0.05, 0.15);
    c.photo.ambient = r.uniform(0.3, 0.4);
    c.photo.sun_elevation_deg = r.uniform(3.0, 10.0);
    c.photo.lit_windows = r.uniform(0.15, 0.35);
    WireSpec s = crossingWire(r, "head", hazardAlong(r, c, 14.0, 2.5, 0.0, 1.0));
    s.left_anchor = r.chance(0.5) ? "facade" : "pole";
    c.wires.push_back(s);
  } else if (name == "fast_walk") {
    if (r.chance(0.5))
      street();
    else
      park();
    c.walk.duration_s = r.uniform(20.0, 24.0);
    c.walk.speed_mps = r.uniform(1.6, 1.8);
    c.walk.step_hz = r.uniform(2.1, 2.4);
    c.walk.bob_m = r.uniform(0.018, 0.025);
    c.walk.sway_m = r.uniform(0.025, 0.035);
    c.walk.yaw_osc_deg = r.uniform(2.5, 4.0);
    c.walk.roll_osc_deg = r.uniform(1.5, 2.5);
    c.walk.pitch_osc_deg = r.uniform(1.2, 2.0);
    const double a1 = hazardAlong(r, c, 14.0, 2.5, 0.0, 0.4);
    const double a2 = hazardAlong(r, c, 14.0, 2.5, 0.65, 1.0);
    const bool head_first = r.chance(0.5);
    c.wires.push_back(crossingWire(r, head_first ? "head" : "torso", a1));
    c.wires.push_back(crossingWire(r, head_first ? "torso" : "head", a2));
    const double side_along = r.uniform(8.0, walkedBy(c, c.walk.duration_s));
    const double side_lat = r.uniform(1.4, 2.5);
    c.wires.push_back(sideWire(r, side_along, side_lat));
  } else if (name == "demo") {
    street();
    c.walk.duration_s = 10.0;
    c.walk.still_s = 1.2;
    c.walk.accel_s = 1.5;
    c.walk.speed_mps = r.uniform(1.2, 1.35);
    c.world.overhead_lines = 1;
    WireSpec s = crossingWire(r, "head", walkedBy(c, 8.3));
    s.height_m = r.uniform(1.7, 1.9);
    s.diameter_m = r.uniform(0.003, 0.005);
    s.albedo = r.uniform(0.05, 0.1);
    s.left_anchor = "facade";
    c.wires.push_back(s);
  }
  // On a street the right-hand anchor pole stands on the sidewalk, before the kerb (>= 1.5 m).
  if (c.world.environment == "street")
    for (WireSpec& s : c.wires)
      if (s.level != "side" && s.right_anchor == "pole") s.right_m = r.uniform(1.1, 1.4);
  return c;
}

int frameCount(const SceneConfig& c) {
  return std::max(1, static_cast<int>(std::floor(c.walk.duration_s * c.camera.fps + 1e-6)));
}

int64_t frameStampNs(const SceneConfig& c, int i) {
  return std::llround(c.walk.start_time_s * 1e9) + std::llround(i * 1e9 / c.camera.fps);
}

namespace {
struct RangeCheck {
  std::ostringstream err;
  bool ok = true;
  void check(bool cond, const std::string& name, double v, const std::string& range) {
    if (ok && !(cond && std::isfinite(v))) {
      err << "parameter '" << name << "' = " << v << " is out of range (" << range << ")";
      ok = false;
    }
  }
  void in(const std::string& name, double v, double lo, double hi) {
    std::ostringstream r;
    r << lo << " .. " << hi;
    check(v >= lo && v <= hi, name, v, r.str());
  }
  void oneOf(const std::string& name, const std::string& v,
             std::initializer_list<const char*> opts) {
    if (!ok) return;
    std::string list;
    for (const char* o : opts) {
      if (v == o) return;
      list += (list.empty() ? "" : " | ") + std::string(o);
    }
    err << "parameter '" << name << "' = '" << v << "' must be one of " << list;
    ok = false;
  }
};
}  // namespace

std::string validateConfig(const SceneConfig& c) {
  RangeCheck r;
  r.in("seed", c.seed, 0, 2147483647.0);
  const CameraSpec& cam = c.camera;
  r.in("camera/width", cam.width, 32, 4096);
  r.in("camera/height", cam.height, 24, 4096);
  r.in("camera/fps", cam.fps, 1, 240);
  r.in("camera/hfov_deg", cam.hfov_deg, 20, 150);
  r.in("camera/height_m", cam.height_m, 0.3, 2.5);
  r.in("camera/pitch_deg", cam.pitch_deg, -30, 60);
  r.in("camera/exposure_ms", cam.exposure_ms, 0, std::min(100.0, 1000.0 / cam.fps));
  const WalkSpec& w = c.walk;
  r.in("walk/start_time_s", w.start_time_s, 0, 4e9);
  r.in("walk/duration_s", w.duration_s, 0.1, 600);
  r.in("walk/still_s", w.still_s, 0, 600);
  r.in("walk/accel_s", w.accel_s, 0.1, 20);
  r.in("walk/speed_mps", w.speed_mps, 0, 3);
  r.in("walk/speed_var", w.speed_var, 0, 0.5);
  r.in("walk/speed_var_period_s", w.speed_var_period_s, 0.5, 1000);
  r.in("walk/curve_amp_m", w.curve_amp_m, 0, 10);
  r.in("walk/curve_wavelength_m", w.curve_wavelength_m, 20, 10000);
  r.in("walk/curve_phase_rad", w.curve_phase_rad, -100, 100);
  r.in("walk/step_hz", w.step_hz, 0.3, 4);
  r.in("walk/bob_m", w.bob_m, 0, 0.1);
  r.in("walk/sway_m", w.sway_m, 0, 0.1);
  r.in("walk/surge_m", w.surge_m, 0, 0.1);
  r.in("walk/yaw_osc_deg", w.yaw_osc_deg, 0, 15);
  r.in("walk/roll_osc_deg", w.roll_osc_deg, 0, 15);
  r.in("walk/pitch_osc_deg", w.pitch_osc_deg, 0, 15);
  r.in("walk/gait_phase_rad", w.gait_phase_rad, -100, 100);
  const PhotoSpec& p = c.photo;
  r.in("photo/brightness", p.brightness, 0.01, 10);
  r.in("photo/drift", p.drift, 0, 0.5);
  r.in("photo/drift_period_s", p.drift_period_s, 0.5, 1000);
  r.in("photo/steps", p.steps, 0, 50);
  r.in("photo/step_size", p.step_size, 0, 0.9);
  r.in("photo/read_noise", p.read_noise, 0, 50);
  r.in("photo/shot_noise", p.shot_noise, 0, 50);
  r.in("photo/gain", p.gain, 0.1, 64);
  r.in("photo/vignetting", p.vignetting, 0, 0.9);
  r.in("photo/sun_elevation_deg", p.sun_elevation_deg, -10, 90);
  r.in("photo/sun_azimuth_deg", p.sun_azimuth_deg, -360, 720);
  r.in("photo/sun", p.sun, 0, 5);
  r.in("photo/ambient", p.ambient, 0, 5);
  r.in("photo/sky", p.sky, 0, 5);
  r.in("photo/lit_windows", p.lit_windows, 0, 1);
  const ImuSpec& m = c.imu;
  r.in("imu/rate_hz", m.rate_hz, 10, 2000);
  r.in("imu/gyro_noise_density", m.gyro_noise_density, 0, 10);
  r.in("imu/gyro_random_walk", m.gyro_random_walk, 0, 10);
  r.in("imu/accel_noise_density", m.accel_noise_density, 0, 10);
  r.in("imu/accel_random_walk", m.accel_random_walk, 0, 10);
  r.in("imu/gyro_bias_sigma", m.gyro_bias_sigma, 0, 10);
  r.in("imu/accel_bias_sigma", m.accel_bias_sigma, 0, 10);
  const WorldSpec& ws = c.world;
  r.oneOf("world/environment", ws.environment, {"street", "park", "alley", "open"});
  r.in("world/corridor_half_width_m", ws.corridor_half_width_m, 0.1, 2);
  r.in("world/facade_left_m", ws.facade_left_m, 1, 100);
  r.in("world/facade_right_m", ws.facade_right_m, 1, 100);
  r.in("world/pole_spacing_m", ws.pole_spacing_m, 0, 1000);
  if (ws.pole_spacing_m > 0) r.in("world/pole_spacing_m", ws.pole_spacing_m, 5, 1000);
  r.in("world/tree_spacing_m", ws.tree_spacing_m, 0, 1000);
  if (ws.tree_spacing_m > 0) r.in("world/tree_spacing_m", ws.tree_spacing_m, 3, 1000);
  r.in("world/parked_spacing_m", ws.parked_spacing_m, 0, 1000);
  if (ws.parked_spacing_m > 0) r.in("world/parked_spacing_m", ws.parked_spacing_m, 3, 1000);
  r.in("world/overhead_lines", ws.overhead_lines, 0, 6);
  r.in("world/low_texture", ws.low_texture, 0, 1);
  for (size_t i = 0; i < c.wires.size() && r.ok; ++i) {
    const WireSpec& s = c.wires[i];
    const std::string pre = "wires[" + std::to_string(i) + "]/";
    r.oneOf(pre + "level", s.level, {"head", "torso", "overhead", "low", "side"});
    r.in(pre + "along_m", s.along_m, 0, 5000);
    r.in(pre + "height_m", s.height_m, 0.1, 30);
    if (s.level == "head") r.in(pre + "height_m", s.height_m, 1.5, 2.1);
    if (s.level == "torso")
      r.check(s.height_m >= 0.9 && s.height_m < 1.5, pre + "height_m", s.height_m,
              "0.9 .. <1.5 for torso");
    if (s.level == "overhead")
      r.check(s.height_m > 2.3, pre + "height_m", s.height_m, "> 2.3 for overhead");
    if (s.level == "low") r.check(s.height_m < 0.9, pre + "height_m", s.height_m, "< 0.9 for low");
    if (s.level == "side") r.in(pre + "height_m", s.height_m, 0.1, 2.3);
    r.in(pre + "diameter_m", s.diameter_m, 0.0002, 0.05);
    r.in(pre + "sag_m", s.sag_m, 0, 20);
    r.in(pre + "angle_deg", s.angle_deg, 20, 160);
    r.in(pre + "left_m", s.left_m, 0.5, 100);
    r.in(pre + "right_m", s.right_m, 0.5, 100);
    r.in(pre + "slope_m", s.slope_m, -10, 10);
    r.in(pre + "span_m", s.span_m, 0.5, 200);
    if (s.level == "side")
      r.check(std::fabs(s.lateral_m) > ws.corridor_half_width_m, pre + "lateral_m", s.lateral_m,
              "|lateral_m| > world/corridor_half_width_m for side wires");
    r.in(pre + "albedo", s.albedo, 0, 1);
    r.oneOf(pre + "left_anchor", s.left_anchor, {"pole", "facade", "tree", "none"});
    r.oneOf(pre + "right_anchor", s.right_anchor, {"pole", "facade", "tree", "none"});
  }
  return r.ok ? std::string() : r.err.str();
}

}  // namespace twv::synth
