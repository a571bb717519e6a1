// Maps edge points from the raw (distorted) image to the ideal pinhole image: fills
// EdgePoint::pos_undist_px and the unit gradient direction on the ideal image (the
// gradient is a covector, so it maps through the inverse transpose of the undistortion
// Jacobian). Uses a per-pixel lookup table with bilinear interpolation: ~6000 points cost
// a few microseconds instead of an iterative inversion per point.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <vector>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/common/edge_map.h"

namespace twv {

class Undistorter {
 public:
  void setCamera(const CameraModel& cam) {
    distorted_ = cam.hasDistortion();
    w_ = cam.width;
    h_ = cam.height;
    lut_.clear();
    if (!distorted_) return;
    lut_.resize(static_cast<size_t>(w_ + 1) * (h_ + 1));
    for (int y = 0; y <= h_; ++y)
      for (int x = 0; x <= w_; ++x)
        lut_[static_cast<size_t>(y) * (w_ + 1) + x] =
            cam.undistortPixel(Eigen::Vector2d(x, y)).cast<float>();
  }

  void apply(EdgeMap* m, std::vector<Eigen::Vector2f>* normal) const {
    normal->resize(m->points.size());
    for (size_t i = 0; i < m->points.size(); ++i) {
      EdgePoint& p = m->points[i];
      Eigen::Vector2f g = p.grad;
      if (!distorted_) {
        p.pos_undist_px = p.pos_px;
      } else {
        const float x = std::min(std::max(p.pos_px.x(), 0.f), static_cast<float>(w_) - 1e-3f);
        const float y = std::min(std::max(p.pos_px.y(), 0.f), static_cast<float>(h_) - 1e-3f);
        const int ix = static_cast<int>(x), iy = static_cast<int>(y);
        const float ax = x - ix, ay = y - iy;
        const Eigen::Vector2f* row0 = &lut_[static_cast<size_t>(iy) * (w_ + 1) + ix];
        const Eigen::Vector2f* row1 = row0 + (w_ + 1);
        const Eigen::Vector2f &L00 = row0[0], &L10 = row0[1], &L01 = row1[0], &L11 = row1[1];
        p.pos_undist_px = (1 - ay) * ((1 - ax) * L00 + ax * L10) + ay * ((1 - ax) * L01 + ax * L11);
        Eigen::Matrix2f J;  // d undistorted / d distorted
        J.col(0) = (1 - ay) * (L10 - L00) + ay * (L11 - L01);
        J.col(1) = (1 - ax) * (L01 - L00) + ax * (L11 - L10);
        const float det = J.determinant();
        if (std::abs(det) > 1e-6f) g = J.inverse().transpose() * g;
      }
      const float n = g.norm();
      (*normal)[i] = n > 0.f ? Eigen::Vector2f(g / n) : Eigen::Vector2f(1.f, 0.f);
    }
  }

 private:
  bool distorted_ = false;
  int w_ = 0, h_ = 0;
  std::vector<Eigen::Vector2f> lut_;  // (w+1) x (h+1) ideal positions of integer raw pixels
};

}  // namespace twv
