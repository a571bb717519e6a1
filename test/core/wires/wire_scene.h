// Test/benchmark helper: constructed 3D scenes (wires, facade and ground texture, kerbs)
// projected through a pinhole camera into an EdgeMap with noisy inverse depth, as the
// edge + mapping stages would deliver it. Header-only; used by test_wires and bench_wires.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/common/edge_map.h"

namespace twv {
namespace testing_scene {

inline CameraModel testCamera() {
  CameraModel c;
  c.width = 752;
  c.height = 480;
  c.fx = c.fy = 460.0;
  c.cx = 375.5;
  c.cy = 239.5;
  return c;
}

// Camera optical frame in odom (z up) at `pos`, looking along yaw (rad, from +x toward +y),
// pitched down by pitch_down (rad).
inline Eigen::Isometry3d cameraPose(const Eigen::Vector3d& pos, double yaw = 0.0,
                                    double pitch_down = 0.0) {
  const double c = std::cos(pitch_down), s = std::sin(pitch_down);
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0, -1, 0);  // x right
  R.col(2) = Eigen::Vector3d(c, 0, -s);  // z forward
  R.col(1) = R.col(2).cross(R.col(0));   // y down
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R;
  T.translation() = pos;
  return T;
}

// Catenary hanging between two attachment points (odom), lowest point `sag` below the
// chord's midpoint; n samples.
inline std::vector<Eigen::Vector3d> catenary(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                             double sag, int n = 80) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / (n - 1);
    Eigen::Vector3d p = a + t * (b - a);
    p.z() -= 4.0 * sag * t * (1.0 - t);  // parabola: within 1 mm of a catenary for these sags
    pts.push_back(p);
  }
  return pts;
}

inline std::vector<Eigen::Vector3d> segment(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return {a, b};
}

struct SceneObject {
  std::vector<Eigen::Vector3d> pts;  // polyline, odom, m
  bool candidate = false;            // labelled a 2D wire candidate (thin ridge)
  bool ridge = false;                // rendered as the two opposite-polarity edges of a ridge
};

struct Scene {
  std::vector<SceneObject> objects;
  void add(std::vector<Eigen::Vector3d> pts, bool candidate, bool ridge = false) {
    objects.push_back({std::move(pts), candidate, ridge});
  }
  // Random short horizontal/vertical strokes on a rectangle spanned by u, v from origin.
  void addTexture(const Eigen::Vector3d& origin, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
                  int count, double stroke_m, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    for (int i = 0; i < count; ++i) {
      const Eigen::Vector3d p = origin + U(rng) * u + U(rng) * v;
      const Eigen::Vector3d d = (i % 2 ? u.normalized() : v.normalized()) * stroke_m;
      add(segment(p, p + d), false);
    }
  }
};

struct RenderOptions {
  double rel_noise = 0.05;     // relative inverse-depth noise per point
  double rel_sigma = 0.08;     // reported sigma / rho
  double chain_bias = 0.03;    // relative inverse-depth bias common to a chain (per frame)
  double outlier_rate = 0.03;  // fraction of points with a wrong depth
  int matches = 8;
  double ridge_half_width_px = 1.5;
  double bg_rel_sigma = 0.1;  // reported sigma / rho of non-candidate edges
};

// Projects the scene into `map` (ideal pinhole: pos_px = pos_undist_px). Candidate objects
// are drawn last so they occlude the texture behind them in the index.
inline void renderScene(const Scene& scene, const CameraModel& cam,
                        const Eigen::Isometry3d& T_odom_cam, uint32_t seed,
                        const RenderOptions& opt, EdgeMap* map,
                        std::vector<int>* chain_object = nullptr) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  map->width = cam.width;
  map->height = cam.height;
  map->points.clear();
  map->chains.clear();
  map->index.assign(static_cast<size_t>(cam.width) * cam.height, -1);
  const Eigen::Isometry3d T_cam_odom = T_odom_cam.inverse();
  if (chain_object) chain_object->clear();
  int current_object = -1;

  auto emitChain = [&](const std::vector<Eigen::Vector2d>& px, const std::vector<double>& depth,
                       const std::vector<Eigen::Vector2d>& nrm, bool candidate, double offset,
                       double grad_sign) {
    if (px.size() < 2) return;
    EdgeChain ch;
    ch.id = static_cast<int>(map->chains.size());
    ch.first = static_cast<int>(map->points.size());
    ch.wire_candidate = candidate;
    const double bias = opt.chain_bias * N(rng);
    const double rs = candidate ? opt.rel_sigma : opt.bg_rel_sigma;
    for (size_t i = 0; i < px.size(); ++i) {
      const Eigen::Vector2d q = px[i] + offset * nrm[i];
      const int xi = static_cast<int>(std::lround(q.x())),
                yi = static_cast<int>(std::lround(q.y()));
      if (xi < 0 || yi < 0 || xi >= cam.width || yi >= cam.height) continue;
      EdgePoint e;
      e.pos_px = q.cast<float>();
      e.pos_undist_px = e.pos_px;
      e.grad = (grad_sign * 40.0 * nrm[i]).cast<float>();
      e.grad_norm = 40.f;
      e.chain = ch.id;
      e.label = candidate ? kLabelWireCandidate : kLabelEdge;
      const double rho = 1.0 / depth[i];
      double r = rho * (1.0 + bias + opt.rel_noise * N(rng));
      if (U(rng) < opt.outlier_rate) r = rho * (0.5 + 1.5 * U(rng));
      e.inv_depth = static_cast<float>(r);
      e.inv_depth_sigma = static_cast<float>(rs * rho);
      e.matches = opt.matches;
      const int id = static_cast<int>(map->points.size());
      if (ch.num_points > 0) {
        e.prev = id - 1;
        map->points.back().next = id;
      }
      map->points.push_back(e);
      map->index[static_cast<size_t>(yi) * cam.width + xi] = id;
      ++ch.num_points;
    }
    if (ch.num_points == 0) return;
    ch.length_px = static_cast<float>(ch.num_points);
    map->chains.push_back(ch);
    if (chain_object) chain_object->push_back(current_object);
  };

  for (int pass = 0; pass < 2; ++pass) {
    for (size_t oi = 0; oi < scene.objects.size(); ++oi) {
      const SceneObject& obj = scene.objects[oi];
      if (obj.candidate != (pass == 1)) continue;
      current_object = static_cast<int>(oi);
      // Dense samples ~1 px apart along the projected polyline.
      std::vector<Eigen::Vector2d> px, nrm;
      std::vector<double> depth;
      auto flush = [&]() {
        if (px.size() >= 2) {
          // Normals from the image tangent.
          for (size_t i = 0; i < px.size(); ++i) {
            const Eigen::Vector2d t =
                (px[std::min(i + 1, px.size() - 1)] - px[i == 0 ? 0 : i - 1]).normalized();
            nrm[i] = Eigen::Vector2d(-t.y(), t.x());
          }
          if (obj.ridge) {
            emitChain(px, depth, nrm, obj.candidate, -opt.ridge_half_width_px, -1.0);
            emitChain(px, depth, nrm, obj.candidate, opt.ridge_half_width_px, 1.0);
          } else {
            emitChain(px, depth, nrm, obj.candidate, 0.0, 1.0);
          }
        }
        px.clear();
        nrm.clear();
        depth.clear();
      };
      for (size_t k = 0; k + 1 < obj.pts.size(); ++k) {
        const Eigen::Vector3d a = T_cam_odom * obj.pts[k], b = T_cam_odom * obj.pts[k + 1];
        Eigen::Vector2d pa, pb;
        const bool va = cam.project(a, &pa) && a.z() > 0.3, vb = cam.project(b, &pb) && b.z() > 0.3;
        const int steps =
            va && vb ? std::max(1, static_cast<int>(std::ceil((pb - pa).norm() * 2))) : 200;
        for (int s = 0; s < steps; ++s) {
          const Eigen::Vector3d p = a + (b - a) * (static_cast<double>(s) / steps);
          Eigen::Vector2d q;
          if (p.z() < 0.3 || !cam.project(p, &q) || q.x() < 0 || q.y() < 0 ||
              q.x() > cam.width - 1 || q.y() > cam.height - 1) {
            flush();
            continue;
          }
          if (!px.empty() && (q - px.back()).norm() < 1.0) continue;
          px.push_back(q);
          nrm.emplace_back(0, 0);
          depth.push_back(p.z());
        }
      }
      flush();
    }
  }
}

}  // namespace testing_scene
}  // namespace twv
