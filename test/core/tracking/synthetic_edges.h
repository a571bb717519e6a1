// Test helper: edge maps of a known 3D scene of curves (segments and arcs), projected
// analytically into an ideal pinhole camera. Points are emitted every ~1 px of image arc
// length (like a real detector: at most one point per pixel cell), with the gradient
// normal to the projected curve, chained along each curve, and the true inverse depth.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/tracking/vo_frame.h"

namespace twv {
namespace test {

struct SynthCurve {
  // p(s) = a + b*s (segment) or center + r*(cos(s) u + sin(s) v) (arc), s in [s0, s1].
  bool arc = false;
  Eigen::Vector3d a, b;          // segment
  Eigen::Vector3d center, u, v;  // arc (u, v orthonormal)
  double r = 0, s0 = 0, s1 = 1;
  float grad_norm = 40.f;  // grey/px
  Eigen::Vector3d at(double s) const {
    if (!arc) return a + b * s;
    return center + r * (std::cos(s) * u + std::sin(s) * v);
  }
};

struct SynthScene {
  std::vector<SynthCurve> curves;
};

inline CameraModel testCamera(int w = 752, int h = 480) {
  CameraModel c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = 450.0 * w / 752.0;
  c.cx = 0.5 * w;
  c.cy = 0.5 * h;
  return c;
}

inline Eigen::Vector3d randomUnit(std::mt19937& rng) {
  std::normal_distribution<double> N(0, 1);
  Eigen::Vector3d v(N(rng), N(rng), N(rng));
  return v.normalized();
}

// Curves spread over a frustum `fov_scale` times wider than cam's, at depths [zmin, zmax]
// in the frame of the world (= camera 0).
inline SynthScene randomScene(unsigned seed, int n_curves, const CameraModel& cam,
                              double zmin = 2.0, double zmax = 12.0, double fov_scale = 1.3) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  SynthScene sc;
  for (int k = 0; k < n_curves; ++k) {
    SynthCurve c;
    const double z = zmin + (zmax - zmin) * U(rng);
    const double px = cam.cx + (U(rng) - 0.5) * cam.width * fov_scale;
    const double py = cam.cy + (U(rng) - 0.5) * cam.height * fov_scale;
    const Eigen::Vector3d center((px - cam.cx) / cam.fx * z, (py - cam.cy) / cam.fy * z, z);
    c.grad_norm = static_cast<float>(15.0 + 60.0 * U(rng));
    const double size = (0.08 + 0.12 * U(rng)) * z;  // ~ 36-90 px on screen
    if (k % 2 == 0) {
      const Eigen::Vector3d d = randomUnit(rng);
      c.a = center - 0.5 * size * d;
      c.b = size * d;
      c.s0 = 0;
      c.s1 = 1;
    } else {
      c.arc = true;
      c.center = center;
      const Eigen::Vector3d nrm = (Eigen::Vector3d(0, 0, -1) + 0.5 * randomUnit(rng)).normalized();
      c.u = nrm.unitOrthogonal();
      c.v = nrm.cross(c.u);
      c.r = 0.5 * size;
      c.s0 = 2 * M_PI * U(rng);
      c.s1 = c.s0 + (0.5 + 1.2 * U(rng)) * M_PI;
    }
    sc.curves.push_back(c);
  }
  return sc;
}

// Projects the scene seen from T_cam_world into f (edges, normals, true depth with sigma
// `sigma_rho`, index with `levels`). noise_px: Gaussian noise on the positions.
inline void renderEdges(const SynthScene& sc, const CameraModel& cam,
                        const Eigen::Isometry3d& T_cam_world, float sigma_rho, VoFrame* f,
                        int levels = 3, double noise_px = 0.0, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0, 1);
  EdgeMap& m = f->edges;
  m.width = cam.width;
  m.height = cam.height;
  m.points.clear();
  m.chains.clear();
  m.index.assign(static_cast<size_t>(cam.width) * cam.height, -1);
  const int kSamples = 3000;
  for (size_t ci = 0; ci < sc.curves.size(); ++ci) {
    const SynthCurve& c = sc.curves[ci];
    Eigen::Vector2d u_last;
    double arc = 0.0;
    bool have_last = false;
    int prev_id = -1;
    int chain_first = -1, chain_n = 0;
    for (int k = 0; k <= kSamples; ++k) {
      const double s = c.s0 + (c.s1 - c.s0) * k / kSamples;
      const Eigen::Vector3d X = T_cam_world * c.at(s);
      Eigen::Vector2d u;
      if (X.z() < 0.2 || !cam.project(X, &u)) {
        have_last = false;
        prev_id = -1;
        continue;
      }
      if (have_last) arc += (u - u_last).norm();
      u_last = u;
      const bool first = !have_last;
      have_last = true;
      if (!first && arc < 1.0) continue;
      arc = 0.0;
      // Tangent from a small parameter step.
      const double ds = (c.s1 - c.s0) * 1e-4;
      const Eigen::Vector3d X2 = T_cam_world * c.at(s + ds);
      Eigen::Vector2d u2;
      if (X2.z() < 0.2 || !cam.project(X2, &u2)) continue;
      Eigen::Vector2d tg = u2 - u;
      if (tg.norm() < 1e-12) continue;
      tg.normalize();
      Eigen::Vector2d up = u;
      if (noise_px > 0) up += noise_px * Eigen::Vector2d(N(rng), N(rng));
      if (!(up.x() >= 1 && up.y() >= 1 && up.x() < cam.width - 1 && up.y() < cam.height - 1)) {
        prev_id = -1;
        continue;
      }
      const int cell = static_cast<int>(up.y()) * cam.width + static_cast<int>(up.x());
      if (m.index[cell] >= 0) {  // one point per pixel, as the detector
        continue;
      }
      EdgePoint p;
      p.pos_px = up.cast<float>();
      p.pos_undist_px = p.pos_px;
      const Eigen::Vector2d nrm(-tg.y(), tg.x());
      p.grad = (nrm * c.grad_norm).cast<float>();
      p.grad_norm = c.grad_norm;
      p.inv_depth = static_cast<float>(1.0 / X.z());
      p.inv_depth_sigma = sigma_rho;
      p.chain = static_cast<int>(ci);
      const int id = static_cast<int>(m.points.size());
      p.prev = prev_id;
      if (prev_id >= 0) m.points[prev_id].next = id;
      if (chain_first < 0) chain_first = id;
      ++chain_n;
      m.points.push_back(p);
      m.index[cell] = id;
      prev_id = id;
    }
    if (chain_n > 0) {
      EdgeChain ch;
      ch.id = static_cast<int>(ci);
      ch.first = chain_first;
      ch.num_points = chain_n;
      m.chains.push_back(ch);
    }
  }
  f->normalsFromGradient();
  f->buildIndex(levels);
  f->has_depth = true;
}

inline double rotationErrorDeg(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  const Eigen::AngleAxisd aa(A * B.transpose());
  return std::abs(aa.angle()) * 180.0 / M_PI;
}

inline double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double c = a.normalized().dot(b.normalized());
  return std::acos(std::max(-1.0, std::min(1.0, c))) * 180.0 / M_PI;
}

}  // namespace test
}  // namespace twv
