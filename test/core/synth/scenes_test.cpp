// Built-in scenes: every name builds for several seeds, with the wire content its
// description promises; validation rejects out-of-range parameters.
#include <gtest/gtest.h>

#include <cmath>

#include "thin_wire_vo/core/synth/scene_config.h"
#include "thin_wire_vo/core/synth/world.h"

using namespace twv::synth;

namespace {

int countLevel(const World& w, const std::string& level) {
  int n = 0;
  for (const auto& ww : w.wires) n += ww.gt.level == level;
  return n;
}

// Horizontal distance between the camera at walk time t and the wire's crossing.
double distanceToWire(const World& w, const WireGroundTruth& g, double t) {
  const Eigen::Vector2d p = w.traj.state(t).p_world_cam.head<2>();
  double d = 1e9;
  for (const auto& q : g.points) d = std::min(d, (q.head<2>() - p).norm());
  return d;
}

}  // namespace

TEST(SynthScenes, AllBuiltinScenesBuildWithTheirContent) {
  for (const std::string& name : builtinSceneNames()) {
    for (int seed = 0; seed < 6; ++seed) {
      SCOPED_TRACE(name + " seed " + std::to_string(seed));
      const SceneConfig c = builtinScene(name, seed);
      ASSERT_EQ(validateConfig(c), "");
      const World w = buildWorld(c);
      EXPECT_GT(w.prims.size(), 0u);
      const double dur = w.end_t;
      if (name == "demo") {
        EXPECT_GE(dur, 8.0);
        EXPECT_LE(dur, 10.0);
      } else {
        EXPECT_GE(dur, 19.9);
        EXPECT_LE(dur, 40.0);
      }
      int hazards = 0;
      for (const auto& ww : w.wires) {
        const WireGroundTruth& g = ww.gt;
        EXPECT_EQ(g.hazard, g.level == "head" || g.level == "torso");
        EXPECT_GT(g.diameter_m, 0.0009);
        EXPECT_LT(g.diameter_m, 0.0151);
        if (!g.hazard) continue;
        ++hazards;
        // Every hazard is reached during the walk, at least 1.5 s before its end, and is
        // approached from >= 8 m (the demo is short: >= 6 m).
        ASSERT_TRUE(g.contact_time_s.has_value());
        const double tc = *g.contact_time_s - c.walk.start_time_s;
        EXPECT_LT(tc, dur - 1.5);
        EXPECT_GE(distanceToWire(w, g, c.walk.still_s), name == "demo" ? 6.0 : 8.0);
      }
      if (name == "no_wires") {
        EXPECT_EQ(w.wires.size(), 0u);
      }
      if (name == "side_wires_only") {
        EXPECT_EQ(hazards, 0);
        EXPECT_GE(countLevel(w, "side"), 2);
      }
      if (name == "street_head_wire" || name == "dim_evening" || name == "demo") {
        EXPECT_EQ(hazards, 1);
        EXPECT_EQ(countLevel(w, "head"), 1);
      }
      if (name == "park_torso_wire") {
        EXPECT_EQ(hazards, 1);
        EXPECT_EQ(countLevel(w, "torso"), 1);
      }
      if (name == "alley_two_wires" || name == "fast_walk") {
        EXPECT_EQ(countLevel(w, "head"), 1);
        EXPECT_EQ(countLevel(w, "torso"), 1);
      }
      if (name == "fast_walk") {
        EXPECT_GE(c.walk.speed_mps, 1.6);
      }
    }
  }
}

TEST(SynthScenes, SeedChangesTheSceneAndIsReproducible) {
  const SceneConfig a = builtinScene("street_head_wire", 1),
                    b = builtinScene("street_head_wire", 1);
  const SceneConfig c = builtinScene("street_head_wire", 2);
  EXPECT_EQ(a.camera.height_m, b.camera.height_m);
  EXPECT_EQ(a.wires[0].along_m, b.wires[0].along_m);
  EXPECT_NE(a.camera.height_m, c.camera.height_m);
  EXPECT_NE(a.wires[0].along_m, c.wires[0].along_m);
  const World wa = buildWorld(a), wb = buildWorld(b), wc = buildWorld(c);
  ASSERT_EQ(wa.prims.size(), wb.prims.size());
  for (size_t i = 0; i < wa.prims.size(); ++i) EXPECT_EQ(wa.prims[i].center, wb.prims[i].center);
  EXPECT_NE(wa.wires[0].gt.points.front(), wc.wires[0].gt.points.front());
}

TEST(SynthScenes, UnknownSceneThrows) {
  EXPECT_THROW(builtinScene("no_such_scene", 0), std::invalid_argument);
  EXPECT_FALSE(isBuiltinScene("no_such_scene"));
}

TEST(SynthScenes, ValidationRejectsOutOfRange) {
  SceneConfig c = builtinScene("demo", 0);
  EXPECT_EQ(validateConfig(c), "");
  auto expectBad = [](SceneConfig s, const std::string& key) {
    const std::string e = validateConfig(s);
    EXPECT_NE(e.find(key), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos);
  };
  {
    SceneConfig s = c;
    s.camera.width = 10;
    expectBad(s, "camera/width");
  }
  {
    SceneConfig s = c;
    s.camera.fps = 0;
    expectBad(s, "camera/fps");
  }
  {
    SceneConfig s = c;
    s.walk.speed_mps = 5;
    expectBad(s, "walk/speed_mps");
  }
  {
    SceneConfig s = c;
    s.camera.exposure_ms = 50;
    expectBad(s, "camera/exposure_ms");
  }
  {
    SceneConfig s = c;
    s.world.environment = "moon";
    expectBad(s, "world/environment");
  }
  {
    SceneConfig s = c;
    s.wires[0].level = "knee";
    expectBad(s, "wires[0]/level");
  }
  {
    SceneConfig s = c;
    s.wires[0].height_m = 2.2;
    expectBad(s, "wires[0]/height_m");
  }
  {
    SceneConfig s = c;
    s.wires[0].diameter_m = 0.5;
    expectBad(s, "wires[0]/diameter_m");
  }
  {
    SceneConfig s = c;
    s.walk.duration_s = std::nan("");
    expectBad(s, "walk/duration_s");
  }
  SceneConfig s = c;
  s.camera.width = 10;
  EXPECT_THROW(buildWorld(s), std::runtime_error);
}

TEST(SynthScenes, WireGeometryMustMatchItsLevel) {
  SceneConfig c = builtinScene("demo", 0);
  // A low wire sloping down 3 m towards its left anchor: that anchor would be underground.
  c.wires[0].level = "low";
  c.wires[0].height_m = 0.3;
  c.wires[0].sag_m = 0.05;
  c.wires[0].slope_m = 3.0;
  ASSERT_EQ(validateConfig(c), "");
  EXPECT_THROW(buildWorld(c), std::runtime_error);
  // A side wire inside the corridor is rejected by validation.
  SceneConfig d = builtinScene("demo", 0);
  WireSpec s;
  s.level = "side";
  s.lateral_m = 0.2;
  d.wires.push_back(s);
  EXPECT_NE(validateConfig(d), "");
}

TEST(SynthScenes, ClassifyWireByCorridorHeight) {
  SceneConfig c;
  c.walk.curve_amp_m = 0;  // straight path along x
  const WalkTrajectory traj(c);
  auto line = [](double y0, double y1, double z) {
    std::vector<Eigen::Vector3d> p;
    for (int i = 0; i <= 40; ++i) p.emplace_back(10.0, y0 + (y1 - y0) * i / 40.0, z);
    return p;
  };
  double h;
  EXPECT_EQ(classifyWire(traj, 0.4, line(-3, 3, 1.8), &h), "head");
  EXPECT_NEAR(h, 1.8, 1e-9);
  EXPECT_EQ(classifyWire(traj, 0.4, line(-3, 3, 1.2), &h), "torso");
  EXPECT_EQ(classifyWire(traj, 0.4, line(-3, 3, 0.5), &h), "low");
  EXPECT_EQ(classifyWire(traj, 0.4, line(-3, 3, 4.0), &h), "overhead");
  EXPECT_EQ(classifyWire(traj, 0.4, line(1, 3, 1.8), &h), "side");
  EXPECT_EQ(classifyWire(traj, 0.4, line(1, 3, 5.0), &h), "overhead");
}
