#include "thin_wire_vo/core/synth/world.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "thin_wire_vo/core/synth/rng.h"

namespace twv::synth {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kWireStep = 0.1;  // m, polyline spacing (chord error < 0.1 mm)

double round4(double v) { return std::round(v * 1e4) / 1e4; }

struct Builder {
  World& w;
  Rng rng;
  const WalkTrajectory& traj;
  double along_min = -25, along_max = 0;  // range to furnish, m
  struct Block {
    double a0, a1, lateral, height;
  };
  std::vector<Block> left_blocks, right_blocks;
  double kerb = -1.8;              // lateral of the kerb (street), m
  double path_half = 1.3;          // park path half width, m
  std::vector<double> pole_along;  // poles of the street/park row
  double pole_lateral = 0;

  Builder(World& world)
      : w(world), rng(static_cast<uint64_t>(world.config.seed), 7), traj(world.traj) {}

  Eigen::Vector2d at(double along, double lateral) const {
    const double x = traj.xAtArcLength(along);
    return traj.pathPoint(x) + lateral * traj.pathNormal(x);
  }
  Eigen::Vector2d tangentAt(double along) const {
    return traj.pathTangent(traj.xAtArcLength(along));
  }
  double yawAt(double along) const {
    const Eigen::Vector2d t = tangentAt(along);
    return std::atan2(t.y(), t.x());
  }
  uint32_t texSeed() { return static_cast<uint32_t>(rng.next() >> 32); }

  void addCylinder(const Eigen::Vector2d& xy, double radius, double z0, double z1, Material m,
                   float albedo) {
    Primitive p;
    p.shape = Shape::kCylinder;
    p.material = m;
    p.center = {xy.x(), xy.y(), 0.5 * (z0 + z1)};
    p.half = {radius, radius, 0.5 * (z1 - z0)};
    p.albedo = albedo;
    p.tex_seed = texSeed();
    w.prims.push_back(p);
  }
  void addBox(const Eigen::Vector2d& xy, double yaw, double hx, double hy, double z0, double z1,
              Material m, float albedo) {
    Primitive p;
    p.shape = Shape::kBox;
    p.material = m;
    p.center = {xy.x(), xy.y(), 0.5 * (z0 + z1)};
    p.yaw = yaw;
    p.half = {hx, hy, 0.5 * (z1 - z0)};
    p.albedo = albedo;
    p.tex_seed = texSeed();
    w.prims.push_back(p);
  }
  void addEllipsoid(const Eigen::Vector3d& c, double r, double rz, Material m, float albedo) {
    Primitive p;
    p.shape = Shape::kEllipsoid;
    p.material = m;
    p.center = c;
    p.half = {r, r, rz};
    p.albedo = albedo;
    p.tex_seed = texSeed();
    w.prims.push_back(p);
  }

  // A facade block [a0, a1] at `lateral`, split into <= 5 m quads that follow the path.
  void addFacadeBlock(double a0, double a1, double lateral, double height) {
    Primitive proto;
    proto.shape = Shape::kQuad;
    proto.material = Material::kFacade;
    proto.brick = !rng.chance(w.config.world.low_texture);
    proto.windows = rng.chance(0.8);
    proto.albedo = static_cast<float>(proto.brick ? rng.uniform(0.2, 0.45) : rng.uniform(0.3, 0.7));
    proto.tex_seed = texSeed();
    proto.floor_h = static_cast<float>(rng.uniform(2.8, 3.6));
    proto.win_w = static_cast<float>(rng.uniform(0.8, 1.6));
    proto.win_h = static_cast<float>(rng.uniform(1.2, 1.9));
    proto.win_pitch = static_cast<float>(proto.win_w + rng.uniform(0.8, 2.5));
    proto.win_sill = static_cast<float>(rng.uniform(0.7, 1.1));
    const int n = std::max(1, static_cast<int>(std::ceil((a1 - a0) / 5.0)));
    for (int i = 0; i < n; ++i) {
      const double s0 = a0 + (a1 - a0) * i / n, s1 = a0 + (a1 - a0) * (i + 1) / n;
      const Eigen::Vector2d p0 = at(s0, lateral), p1 = at(s1, lateral);
      Primitive p = proto;
      const Eigen::Vector2d mid = 0.5 * (p0 + p1), d = p1 - p0;
      p.center = {mid.x(), mid.y(), 0.5 * height};
      p.yaw = std::atan2(d.y(), d.x());
      p.half = {0.5 * d.norm(), 0.0, 0.5 * height};
      p.u_offset = static_cast<float>(s0 - a0);
      w.prims.push_back(p);
    }
  }

  // A row of facade blocks with occasional gaps, keeping `must_cover` along positions covered.
  void addFacadeRow(double a0, double a1, double lateral, double jitter, double gap_prob,
                    double hmin, double hmax, std::vector<Block>* blocks,
                    const std::vector<double>& must_cover) {
    double a = a0;
    while (a < a1) {
      if (rng.chance(gap_prob)) {
        const double gap = rng.uniform(2.0, 6.0);
        bool blocked = false;
        for (double m : must_cover) blocked |= (m > a - 0.5 && m < a + gap + 0.5);
        if (!blocked) {
          a += gap;
          continue;
        }
      }
      const double len = rng.uniform(8.0, 20.0);
      const double lat = lateral + (lateral > 0 ? 1 : -1) * rng.uniform(0.0, jitter);
      const double h = rng.uniform(hmin, hmax);
      addFacadeBlock(a, a + len, lat, h);
      if (blocks) blocks->push_back({a, a + len, lat, h});
      a += len;
    }
  }

  void addTree(const Eigen::Vector2d& xy, double lateral_abs, bool near_path) {
    const double r = rng.uniform(0.1, 0.22);
    const double trunk_h = rng.uniform(2.4, 3.4);
    addCylinder(xy, r, 0.0, trunk_h + 0.5, Material::kTrunk,
                static_cast<float>(rng.uniform(0.15, 0.3)));
    const int blobs = rng.uniformInt(1, 3);
    for (int b = 0; b < blobs; ++b) {
      double fr = rng.uniform(1.1, 2.2);
      const double frz = fr * rng.uniform(0.7, 1.0);
      Eigen::Vector2d c = xy + Eigen::Vector2d(rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6));
      double cz = trunk_h + 0.6 * frz + rng.uniform(0.0, 0.8);
      // Foliage reaching over the corridor stays above head height.
      if (near_path || lateral_abs - fr < w.config.world.corridor_half_width_m + 1.0)
        cz = std::max(cz, 2.45 + frz);
      addEllipsoid({c.x(), c.y(), cz}, fr, frz, Material::kFoliage,
                   static_cast<float>(rng.uniform(0.18, 0.35)));
    }
  }

  void furnishStreet() {
    const WorldSpec& ws = w.config.world;
    kerb = -rng.uniform(1.5, 2.2);
    w.kerb_lateral_m = kerb;
    pole_lateral = kerb + 0.35;
    // Poles along the kerb.
    if (ws.pole_spacing_m > 0) {
      for (double a = along_min + rng.uniform(0, ws.pole_spacing_m); a < along_max;
           a += ws.pole_spacing_m * rng.uniform(0.85, 1.15)) {
        pole_along.push_back(a);
        addCylinder(at(a, pole_lateral), rng.uniform(0.1, 0.14), 0.0, rng.uniform(7.5, 9.0),
                    Material::kPole, static_cast<float>(rng.uniform(0.2, 0.5)));
      }
    }
    // Trees in pits between the poles.
    if (ws.tree_spacing_m > 0) {
      for (double a = along_min + rng.uniform(0, ws.tree_spacing_m); a < along_max;
           a += ws.tree_spacing_m * rng.uniform(0.7, 1.4)) {
        bool clash = false;
        for (double p : pole_along) clash |= std::fabs(p - a) < 3.0;
        if (!clash) addTree(at(a, kerb + 0.6), std::fabs(kerb + 0.6), true);
      }
    }
    // Parked cars on the road.
    if (ws.parked_spacing_m > 0) {
      for (double a = along_min + rng.uniform(0, 6); a < along_max;
           a += ws.parked_spacing_m * rng.uniform(0.6, 1.5)) {
        if (rng.chance(0.25)) continue;
        const double yaw = yawAt(a);
        const Eigen::Vector2d c = at(a, kerb - 1.05);
        const float alb = static_cast<float>(rng.uniform(0.05, 0.7));
        addBox(c, yaw, rng.uniform(1.9, 2.3), 0.88, 0.18, rng.uniform(0.85, 1.0),
               Material::kCarBody, alb);
        const double z1 = w.prims.back().center.z() + w.prims.back().half.z();
        addBox(at(a - 0.2, kerb - 1.05), yaw, rng.uniform(1.0, 1.4), 0.78, z1,
               z1 + rng.uniform(0.4, 0.55), Material::kGlass, 0.1f);
        a += 4.5;
      }
      // Bins and bollards by the facades.
      for (double a = along_min + rng.uniform(0, 10); a < along_max; a += rng.uniform(8, 25)) {
        const Eigen::Vector2d c = at(a, ws.facade_left_m - 0.45);
        addBox(c, yawAt(a), 0.3, 0.3, 0.0, rng.uniform(0.9, 1.2), Material::kConcrete,
               static_cast<float>(rng.uniform(0.1, 0.5)));
      }
    }
  }

  void furnishPark() {
    const WorldSpec& ws = w.config.world;
    path_half = rng.uniform(1.1, 1.5);
    w.path_half_width_m = path_half;
    pole_lateral = -(path_half + 0.4);
    if (ws.pole_spacing_m > 0) {
      for (double a = along_min + rng.uniform(0, ws.pole_spacing_m); a < along_max;
           a += ws.pole_spacing_m * rng.uniform(0.85, 1.15)) {
        pole_along.push_back(a);
        addCylinder(at(a, pole_lateral), 0.07, 0.0, rng.uniform(5.5, 7.0), Material::kPole,
                    static_cast<float>(rng.uniform(0.15, 0.4)));
      }
    }
    if (ws.tree_spacing_m > 0) {
      for (int side = -1; side <= 1; side += 2) {
        for (double a = along_min + rng.uniform(0, ws.tree_spacing_m); a < along_max + 40;
             a += ws.tree_spacing_m * rng.uniform(0.4, 1.2)) {
          const double lat = side * rng.uniform(path_half + 1.2, 14.0);
          addTree(at(a, lat), std::fabs(lat), false);
        }
      }
    }
    // Bushes and benches beside the path.
    for (double a = along_min + rng.uniform(0, 6); a < along_max; a += rng.uniform(4, 12)) {
      const double side = rng.sign();
      const double r = rng.uniform(0.4, 0.9);
      const Eigen::Vector2d c = at(a, side * (path_half + 0.9 + r + rng.uniform(0, 2)));
      addEllipsoid({c.x(), c.y(), r * 0.6}, r, r * 0.8, Material::kFoliage,
                   static_cast<float>(rng.uniform(0.1, 0.25)));
    }
    if (ws.parked_spacing_m > 0) {
      for (double a = along_min + rng.uniform(0, 10); a < along_max;
           a += ws.parked_spacing_m * rng.uniform(1.5, 3.0)) {
        const double side = rng.sign();
        const double yaw = yawAt(a);
        const Eigen::Vector2d c = at(a, side * (path_half + 0.55));
        const float alb = static_cast<float>(rng.uniform(0.2, 0.5));
        addBox(c, yaw, 0.9, 0.25, 0.4, 0.48, Material::kConcrete, alb);  // seat
        addBox(at(a, side * (path_half + 0.78)), yaw, 0.9, 0.04, 0.5, 0.9, Material::kConcrete,
               alb);
      }
    }
    // Distant buildings and tree line: texture-poor background.
    addFacadeRow(along_min, along_max + 150, 40.0, 8.0, 0.4, 8, 25, nullptr, {});
    addFacadeRow(along_min, along_max + 150, -45.0, 8.0, 0.4, 8, 25, nullptr, {});
  }

  void furnishAlley(const std::vector<double>& left_cover, const std::vector<double>& right_cover) {
    const WorldSpec& ws = w.config.world;
    addFacadeRow(along_min, along_max, ws.facade_left_m, 0.0, 0.08, 7, 15, &left_blocks,
                 left_cover);
    addFacadeRow(along_min, along_max, -ws.facade_right_m, 0.0, 0.08, 7, 15, &right_blocks,
                 right_cover);
    // Far building closing the view.
    {
      const double a = along_max + 5;
      Primitive p;
      const Eigen::Vector2d c = at(a, 0);
      p.shape = Shape::kQuad;
      p.material = Material::kFacade;
      p.center = {c.x(), c.y(), 9};
      p.yaw = yawAt(a) + M_PI / 2;
      p.half = {12, 0, 9};
      p.albedo = 0.45f;
      p.windows = true;
      p.tex_seed = texSeed();
      w.prims.push_back(p);
    }
    for (double a = along_min + rng.uniform(0, 5); a < along_max; a += rng.uniform(5, 15)) {
      const double side = rng.sign();
      const double wall = side > 0 ? ws.facade_left_m : -ws.facade_right_m;
      if (rng.chance(0.5)) {
        addBox(at(a, wall - side * 0.4), yawAt(a), 0.35, 0.3, 0.0, rng.uniform(0.9, 1.2),
               Material::kConcrete, static_cast<float>(rng.uniform(0.1, 0.5)));
      } else {  // drain pipe on the wall
        addCylinder(at(a, wall - side * 0.06), 0.04, 0.0, rng.uniform(6, 10), Material::kPole,
                    static_cast<float>(rng.uniform(0.2, 0.6)));
      }
    }
  }

  // Lateral reach along direction u from X where the lateral offset equals `target`.
  double reachAlong(const Eigen::Vector2d& X, const Eigen::Vector2d& u, double target,
                    double guess) const {
    double xi = guess;
    for (int it = 0; it < 30; ++it) {
      double lat0, lat1;
      traj.project(X + xi * u, &lat0);
      traj.project(X + (xi + 1e-3) * u, &lat1);
      const double slope = (lat1 - lat0) / 1e-3;
      if (std::fabs(slope) < 1e-3) break;
      const double step = (lat0 - target) / slope;
      xi -= step;
      if (std::fabs(step) < 1e-7) break;
    }
    return xi;
  }

  double facadeLateral(int side, double along) const {
    const auto& blocks = side > 0 ? left_blocks : right_blocks;
    for (const Block& b : blocks)
      if (along >= b.a0 && along <= b.a1) return b.lateral;
    return side > 0 ? w.config.world.facade_left_m : -w.config.world.facade_right_m;
  }

  bool hasFacades(int side) const {
    const std::string& env = w.config.world.environment;
    return env == "alley" || (env == "street" && side != 0);
  }

  // Catenary through two anchors (xy along u, heights), sampled every kWireStep.
  static std::vector<Eigen::Vector3d> catenary(const Eigen::Vector2d& A, const Eigen::Vector2d& B,
                                               double hA, double hB, double sag) {
    const double L = (B - A).norm();
    const Eigen::Vector2d u = (B - A) / L;
    const int n = std::max(2, static_cast<int>(std::ceil(L / kWireStep)));
    std::vector<Eigen::Vector3d> pts;
    pts.reserve(n + 1);
    double a = 0;
    if (sag > 1e-6) {
      double lo = L / 50, hi = 1e7;  // catenary parameter; sag decreases with it
      for (int it = 0; it < 200; ++it) {
        const double mid = std::sqrt(lo * hi);
        const double s = mid * (std::cosh(L / (2 * mid)) - 1);
        (s > sag ? lo : hi) = mid;
      }
      a = std::sqrt(lo * hi);
    }
    const double dh = hB - hA;
    double xm = 0.5 * L, c = 0;
    if (a > 0) {
      xm = 0.5 * L - a * std::asinh(dh / (2 * a * std::sinh(L / (2 * a))));
      c = hA - a * std::cosh(xm / a);
    }
    for (int i = 0; i <= n; ++i) {
      const double xi = L * i / n;
      const double z = a > 0 ? a * std::cosh((xi - xm) / a) + c : hA + dh * xi / L;
      const Eigen::Vector2d p = A + xi * u;
      pts.emplace_back(p.x(), p.y(), z);
    }
    return pts;
  }

  // Height of the lowest in-corridor point (crossing wires) or lowest point (side wires).
  void shiftTo(std::vector<Eigen::Vector3d>* pts, double target, bool corridor_only) const {
    double zmin = 1e9;
    for (const auto& p : *pts) {
      double lat;
      traj.project(p.head<2>(), &lat);
      if (!corridor_only || std::fabs(lat) <= w.config.world.corridor_half_width_m)
        zmin = std::min(zmin, p.z());
    }
    if (zmin > 1e8) throw std::runtime_error("a crossing wire does not cross the corridor");
    for (auto& p : *pts) p.z() += target - zmin;
  }

  void addSupport(const std::string& kind, const Eigen::Vector3d& end, const Eigen::Vector2d& out) {
    if (kind == "pole") {
      const double r = end.z() > 3.5 ? 0.12 : 0.05;
      addCylinder(end.head<2>() + r * out, r, 0.0, end.z() + rng.uniform(0.1, 0.4), Material::kPole,
                  static_cast<float>(rng.uniform(0.2, 0.5)));
    } else if (kind == "tree") {
      double lat;
      traj.project(end.head<2>(), &lat);
      const Eigen::Vector2d c = end.head<2>() + 0.18 * out;
      addCylinder(c, 0.18, 0.0, std::max(end.z() + 0.6, 2.6), Material::kTrunk, 0.22f);
      const double fr = 1.6;
      addEllipsoid({c.x(), c.y(), std::max(end.z() + 0.6, 2.6) + 1.2}, fr, 1.3, Material::kFoliage,
                   0.2f);
    }  // facade: the wall is there; none: free end (tests)
  }

  WorldWire makeWire(const WireSpec& s, int id) {
    const WorldSpec& ws = w.config.world;
    const double x = traj.xAtArcLength(s.along_m);
    const Eigen::Vector2d X = traj.pathPoint(x), tau = traj.pathTangent(x),
                          nrm = traj.pathNormal(x);
    std::vector<Eigen::Vector3d> pts;
    std::string left_kind = s.left_anchor, right_kind = s.right_anchor;
    Eigen::Vector2d outL, outR;
    if (s.level == "side") {
      const Eigen::Vector2d C = X + s.lateral_m * nrm;
      const Eigen::Vector2d A = C - 0.5 * s.span_m * tau, B = C + 0.5 * s.span_m * tau;
      pts = catenary(A, B, 0.0, s.slope_m, s.sag_m);
      shiftTo(&pts, s.height_m, false);
      outL = tau;
      outR = -tau;
    } else {
      const double ang = s.angle_deg * kDeg;
      const Eigen::Vector2d u = std::cos(ang) * tau + std::sin(ang) * nrm;  // right -> left
      double targetL = s.left_m, targetR = -s.right_m;
      if (left_kind == "facade") {
        if (!hasFacades(+1))
          throw std::runtime_error("wire " + std::to_string(id) +
                                   ": no facade on the left in this environment");
        targetL = facadeLateral(+1, s.along_m);
      }
      if (right_kind == "facade") {
        if (!hasFacades(-1))
          throw std::runtime_error("wire " + std::to_string(id) +
                                   ": no facade on the right in this environment");
        targetR = facadeLateral(-1, s.along_m);
      }
      const double sa = std::max(std::sin(ang), 0.2);
      const double xiL = reachAlong(X, u, targetL, targetL / sa);
      const double xiR = reachAlong(X, u, targetR, targetR / sa);
      pts = catenary(X + xiR * u, X + xiL * u, 0.0, -s.slope_m, s.sag_m);
      shiftTo(&pts, s.height_m, true);
      outL = u;
      outR = -u;
    }
    for (auto& p : pts) p = {round4(p.x()), round4(p.y()), round4(p.z())};
    if (pts.front().z() < 0.1 || pts.back().z() < 0.1)
      throw std::runtime_error(
          "wire " + std::to_string(id) +
          ": an anchor would be below the ground (reduce sag or raise height_m)");
    double hmin;
    const std::string level = classifyWire(traj, ws.corridor_half_width_m, pts, &hmin);
    if (level != s.level)
      throw std::runtime_error("wire " + std::to_string(id) + ": geometry gives level '" + level +
                               "' (lowest relevant height " + std::to_string(hmin) +
                               " m) but the scene says '" + s.level + "'");
    // Anchors: pts.front() is the right (or rear) end, pts.back() the left (or front) end.
    addSupport(right_kind, pts.front(), outR);
    addSupport(left_kind, pts.back(), outL);
    WorldWire ww;
    ww.gt.id = id;
    ww.gt.diameter_m = s.diameter_m;
    ww.gt.level = level;
    ww.gt.hazard = level == "head" || level == "torso";
    ww.gt.points = std::move(pts);
    ww.albedo = static_cast<float>(s.albedo);
    return ww;
  }

  void addOverheadLines(int first_id) {
    const int n = w.config.world.overhead_lines;
    if (n <= 0 || pole_along.size() < 2) return;
    int id = first_id;
    std::vector<double> dia(n), alb(n), off(n);
    for (int k = 0; k < n; ++k) {
      dia[k] = k == 0 ? rng.uniform(0.008, 0.015) : rng.uniform(0.003, 0.006);
      alb[k] = rng.chance(0.7) ? rng.uniform(0.05, 0.15) : rng.uniform(0.55, 0.8);
      off[k] = 0.35 + 0.45 * k;
    }
    for (size_t i = 0; i + 1 < pole_along.size(); ++i) {
      const Eigen::Vector2d A = at(pole_along[i], pole_lateral),
                            B = at(pole_along[i + 1], pole_lateral);
      for (int k = 0; k < n; ++k) {
        const double top = w.config.world.environment == "park" ? 5.3 : 7.3;
        const double h = top - off[k];
        auto pts = catenary(A, B, h, h, rng.uniform(0.25, 0.6) * (B - A).norm() / 24.0);
        for (auto& p : pts) p = {round4(p.x()), round4(p.y()), round4(p.z())};
        WorldWire ww;
        double hmin;
        ww.gt.id = id++;
        ww.gt.diameter_m = dia[k];
        ww.gt.level = classifyWire(traj, w.config.world.corridor_half_width_m, pts, &hmin);
        ww.gt.hazard = false;
        ww.gt.points = std::move(pts);
        ww.albedo = static_cast<float>(alb[k]);
        w.wires.push_back(std::move(ww));
      }
    }
  }

  // Time (walk clock) when the camera crosses the wire's vertical plane within its span.
  std::optional<double> contactTime(const std::vector<Eigen::Vector3d>& pts) const {
    const Eigen::Vector2d A = pts.front().head<2>(), B = pts.back().head<2>();
    const Eigen::Vector2d u = (B - A).normalized();
    const double L = (B - A).norm();
    auto g = [&](double t) {
      const Eigen::Vector2d p = traj.state(t).p_world_cam.head<2>() - A;
      return u.x() * p.y() - u.y() * p.x();
    };
    const double dt = 0.01;
    double t0 = 0, g0 = g(0);
    for (double t1 = dt; t1 <= w.end_t + 1e-9; t1 += dt) {
      const double g1 = g(t1);
      if ((g0 < 0) != (g1 < 0)) {
        double lo = t0, hi = t1, glo = g0;
        for (int it = 0; it < 60; ++it) {
          const double mid = 0.5 * (lo + hi), gm = g(mid);
          if ((gm < 0) == (glo < 0)) {
            lo = mid;
            glo = gm;
          } else {
            hi = mid;
          }
        }
        const double tc = 0.5 * (lo + hi);
        const double xi = (traj.state(tc).p_world_cam.head<2>() - A).dot(u);
        if (xi >= 0 && xi <= L) return tc;
      }
      t0 = t1;
      g0 = g1;
    }
    return std::nullopt;
  }
};

}  // namespace

std::string classifyWire(const WalkTrajectory& traj, double corridor_half_width_m,
                         const std::vector<Eigen::Vector3d>& points, double* min_height_m) {
  double zc = 1e9, zall = 1e9;
  for (const auto& p : points) {
    double lat;
    traj.project(p.head<2>(), &lat);
    zall = std::min(zall, p.z());
    if (std::fabs(lat) <= corridor_half_width_m) zc = std::min(zc, p.z());
  }
  if (zc > 1e8) {
    if (min_height_m) *min_height_m = zall;
    return zall <= 2.3 ? "side" : "overhead";
  }
  if (min_height_m) *min_height_m = zc;
  if (zc < 0.9) return "low";
  if (zc < 1.5) return "torso";
  if (zc <= 2.1) return "head";
  return "overhead";
}

World buildWorld(const SceneConfig& config) {
  const std::string err = validateConfig(config);
  if (!err.empty()) throw std::runtime_error(err);
  World w(config);
  w.frames = frameCount(config);
  w.end_t = (w.frames - 1) / config.camera.fps;
  Builder b(w);
  const double walked = w.traj.arcLength(w.traj.progressX(w.end_t));
  b.along_min = -25.0;
  b.along_max = walked + 90.0;
  const std::string& env = config.world.environment;
  // Facade anchors must land on a wall: collect them before laying out the rows.
  std::vector<double> left_cover, right_cover;
  for (const WireSpec& s : config.wires) {
    if (s.left_anchor == "facade") left_cover.push_back(s.along_m);
    if (s.right_anchor == "facade") right_cover.push_back(s.along_m);
  }
  if (env == "street") {
    b.addFacadeRow(b.along_min, b.along_max, config.world.facade_left_m, 0.3, 0.25, 6, 16,
                   &b.left_blocks, left_cover);
    b.addFacadeRow(b.along_min - 10, b.along_max + 60, config.world.facade_left_m + 9.0, 2.0, 0.1,
                   10, 22, nullptr, {});
    b.addFacadeRow(b.along_min, b.along_max + 60, -config.world.facade_right_m, 1.0, 0.2, 8, 20,
                   &b.right_blocks, right_cover);
    b.furnishStreet();
  } else if (env == "park") {
    b.furnishPark();
  } else if (env == "alley") {
    b.furnishAlley(left_cover, right_cover);
  }
  for (size_t i = 0; i < config.wires.size(); ++i)
    w.wires.push_back(b.makeWire(config.wires[i], static_cast<int>(i)));
  b.addOverheadLines(static_cast<int>(config.wires.size()));
  for (WorldWire& ww : w.wires) {
    const auto tc = b.contactTime(ww.gt.points);
    if (tc) ww.gt.contact_time_s = config.walk.start_time_s + *tc;
  }
  return w;
}

}  // namespace twv::synth
