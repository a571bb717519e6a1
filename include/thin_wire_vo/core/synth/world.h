// The realised synthetic world of a walk: analytic primitives (vertical facade quads,
// vertical cylinders, yawed boxes, ellipsoids) on a ground plane z = 0 under a sky, and
// catenary wires as dense world polylines. Built deterministically from a SceneConfig
// (layout from the seed), with every wire's level/hazard derived from its geometry.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "thin_wire_vo/core/synth/ground_truth.h"
#include "thin_wire_vo/core/synth/scene_config.h"
#include "thin_wire_vo/core/synth/trajectory.h"

namespace twv::synth {

enum class Shape : uint8_t { kQuad, kCylinder, kBox, kEllipsoid };
enum class Material : uint8_t {
  kFacade,    // plaster or brick with optional windows
  kPole,      // painted metal / wood pole
  kTrunk,     // bark
  kFoliage,   // leaves (ellipsoids, hedges)
  kCarBody,   // painted metal
  kGlass,     // dark glass with sky reflection
  kConcrete,  // bins, benches, walls, bollards
};

struct Primitive {
  Shape shape = Shape::kBox;
  Material material = Material::kConcrete;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // world, m
  double yaw = 0;                                    // local x axis azimuth, rad
  Eigen::Vector3d half = Eigen::Vector3d::Zero();    // local half extents, m
  // (cylinder: radius, radius, half height; quad: half length, 0, half height; its normal
  //  is the local y axis)
  float albedo = 0.3f;
  uint32_t tex_seed = 0;
  // Facades: texture coordinate of the quad's start along its block, m, and the look.
  float u_offset = 0;
  bool brick = false, windows = false;
  float floor_h = 3.0f, win_w = 1.2f, win_h = 1.5f, win_pitch = 3.0f, win_sill = 1.0f;
};

struct WorldWire {
  WireGroundTruth gt;
  float albedo = 0.1f;
};

struct World {
  SceneConfig config;
  WalkTrajectory traj;
  std::vector<Primitive> prims;
  std::vector<WorldWire> wires;
  int frames = 0;                  // number of frames
  double end_t = 0;                // walk time of the last frame, s
  double kerb_lateral_m = -1.8;    // street: lateral offset of the kerb (road beyond), m
  double path_half_width_m = 1.3;  // park: half width of the gravel path, m
  explicit World(const SceneConfig& c) : config(c), traj(c) {}
};

// Builds the world. Throws std::runtime_error (one-line reason) when the configuration
// cannot be realised (e.g. a wire whose geometry contradicts its level).
World buildWorld(const SceneConfig& config);

// Level of a wire polyline from its geometry: "head"/"torso"/"overhead"/"low" for wires
// that enter the walking corridor (by their lowest height inside it), else "side" (lowest
// point <= 2.3 m) or "overhead".
std::string classifyWire(const WalkTrajectory& traj, double corridor_half_width_m,
                         const std::vector<Eigen::Vector3d>& points, double* min_height_m);

}  // namespace twv::synth
