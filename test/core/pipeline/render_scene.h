// Test helper: a small analytic renderer of a textured corridor (floor, two walls, far
// wall) with ss x ss supersampling anti-aliasing, for pipeline tests on real images through
// the real edge detector. World frame = camera optical frame at t = 0 (x right, y down,
// z forward).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include "thin_wire_vo/core/common/camera.h"

namespace twv {
namespace test {

constexpr double kDt = 1.0 / 30.0;  // s, frame interval of the rendered walks

inline float hash01(int a, int b, int c) {
  uint32_t h = static_cast<uint32_t>(a) * 73856093u ^ static_cast<uint32_t>(b) * 19349663u ^
               static_cast<uint32_t>(c) * 83492791u;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return (h & 0xffffff) / float(0x1000000);
}

// Piecewise-constant texture: a mosaic of 0.8 m cells plus random disks on a 0.4 m grid.
inline float texture(double a, double b, int seed) {
  const int ia = static_cast<int>(std::floor(a / 0.8)), ib = static_cast<int>(std::floor(b / 0.8));
  float v = 50.f + 110.f * hash01(ia, ib, seed);
  const double c = 0.4;
  const int ja = static_cast<int>(std::floor(a / c)), jb = static_cast<int>(std::floor(b / c));
  for (int da = -1; da <= 1; ++da)
    for (int db = -1; db <= 1; ++db) {
      const int ka = ja + da, kb = jb + db;
      if (hash01(ka, kb, seed + 1) > 0.7f) continue;
      const double ca = (ka + hash01(ka, kb, seed + 2)) * c,
                   cb = (kb + hash01(ka, kb, seed + 3)) * c;
      const double r = 0.05 + 0.13 * hash01(ka, kb, seed + 4);
      if ((a - ca) * (a - ca) + (b - cb) * (b - cb) < r * r)
        v = 30.f + 200.f * hash01(ka, kb, seed + 5);
    }
  return v;
}

struct Corridor {
  double floor_y = 1.3, left_x = -2.0, right_x = 2.5, end_z = 40.0;
  int seed = 7;
  // Ray parameter of the first hit along o + s d (world), s > 0; 1e30 if none.
  double hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    double best = 1e30;
    auto h = [&](double s) {
      if (s > 1e-6 && s < best) best = s;
    };
    if (d.y() > 0) h((floor_y - o.y()) / d.y());
    if (d.x() < 0) h((left_x - o.x()) / d.x());
    if (d.x() > 0) h((right_x - o.x()) / d.x());
    if (d.z() > 0) h((end_z - o.z()) / d.z());
    return best;
  }
  // Grey level seen along the ray o + s d (world), s > 0.
  float shade(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    double best = 1e30;
    float v = 200.f;  // nothing hit: bright sky
    auto hit = [&](double s, int plane) {
      if (s <= 1e-6 || s >= best) return;
      best = s;
      const Eigen::Vector3d p = o + s * d;
      switch (plane) {
        case 0:
          v = texture(p.x(), p.z(), seed);
          break;
        case 1:
          v = texture(p.z(), p.y(), seed + 10);
          break;
        case 2:
          v = texture(p.z(), p.y(), seed + 20);
          break;
        default:
          v = texture(p.x(), p.y(), seed + 30);
          break;
      }
    };
    if (d.y() > 0) hit((floor_y - o.y()) / d.y(), 0);
    if (d.x() < 0) hit((left_x - o.x()) / d.x(), 1);
    if (d.x() > 0) hit((right_x - o.x()) / d.x(), 2);
    if (d.z() > 0) hit((end_z - o.z()) / d.z(), 3);
    return v;
  }
};

inline CameraModel smallCamera() {
  CameraModel c;
  c.width = 320;
  c.height = 240;
  c.fx = c.fy = 250.0;
  c.cx = 159.5;
  c.cy = 119.5;
  return c;
}

// Walking forward at 1 m/s with gait bobbing, sway and a small yaw oscillation.
inline Eigen::Isometry3d walkPose(double t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.04 * std::sin(2 * M_PI * 1.0 * t),
                                    0.02 * std::sin(2 * M_PI * 2.0 * t), 1.0 * t);
  T.linear() = Eigen::AngleAxisd(0.05 * std::sin(2 * M_PI * 0.4 * t), Eigen::Vector3d::UnitY())
                   .toRotationMatrix();
  return T;
}

// Renders the corridor seen from T_world_cam (ss x ss supersampling, sensor noise sigma 1).
inline cv::Mat render(const Corridor& sc, const CameraModel& cam,
                      const Eigen::Isometry3d& T_world_cam, unsigned noise_seed, int ss = 2) {
  cv::Mat img(cam.height, cam.width, CV_8UC1);
  std::mt19937 rng(noise_seed);
  std::normal_distribution<float> N(0.f, 1.f);
  const Eigen::Matrix3d R = T_world_cam.linear();
  const Eigen::Vector3d o = T_world_cam.translation();
  for (int y = 0; y < cam.height; ++y) {
    uint8_t* row = img.ptr<uint8_t>(y);
    for (int x = 0; x < cam.width; ++x) {
      float acc = 0.f;
      for (int sy = 0; sy < ss; ++sy)
        for (int sx = 0; sx < ss; ++sx) {
          const double u = x - 0.5 + (sx + 0.5) / ss, v = y - 0.5 + (sy + 0.5) / ss;
          const Eigen::Vector3d d =
              R * Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
          acc += sc.shade(o, d);
        }
      row[x] = cv::saturate_cast<uint8_t>(acc / (ss * ss) + N(rng));
    }
  }
  return img;
}

// RMS position error after the best scale, relative to the path length (%): est[i] and
// truth[i] are positions in frames of the same origin and orientation.
inline double scaledPositionErrorPercent(const std::vector<Eigen::Vector3d>& est,
                                         const std::vector<Eigen::Vector3d>& truth) {
  double num = 0, den = 0, len = 0;
  for (size_t i = 0; i < est.size(); ++i) {
    num += truth[i].dot(est[i]);
    den += est[i].squaredNorm();
    if (i > 0) len += (truth[i] - truth[i - 1]).norm();
  }
  const double s = den > 0 ? num / den : 0.0;
  double e2 = 0;
  for (size_t i = 0; i < est.size(); ++i) e2 += (s * est[i] - truth[i]).squaredNorm();
  return 100.0 * std::sqrt(e2 / est.size()) / len;
}

}  // namespace test
}  // namespace twv
