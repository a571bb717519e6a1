#include "thin_wire_vo/core/common/camera.h"

#include <cmath>

namespace twv {

bool CameraModel::valid() const {
  return width > 0 && height > 0 && std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0 &&
         std::isfinite(cx) && std::isfinite(cy) && std::isfinite(k1) && std::isfinite(k2) &&
         std::isfinite(p1) && std::isfinite(p2) && std::isfinite(k3);
}

Eigen::Vector2d CameraModel::distortNormalized(const Eigen::Vector2d& xn) const {
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

Eigen::Vector2d CameraModel::undistortPixel(const Eigen::Vector2d& px) const {
  if (!hasDistortion()) return px;
  const Eigen::Vector2d xd = pixelToNormalized(px);
  // Fixed-point iteration x = xd - (distort(x) - x); converges for the mild distortion of
  // real lenses within the image. A few Gauss-Newton-free steps are enough (< 1e-4 px).
  Eigen::Vector2d x = xd;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector2d err = distortNormalized(x) - xd;
    x -= err;
    if (err.squaredNorm() < 1e-16) break;
  }
  return normalizedToPixel(x);
}

bool CameraModel::project(const Eigen::Vector3d& p_cam, Eigen::Vector2d* px) const {
  if (!(p_cam.z() > 1e-9)) return false;
  *px = normalizedToPixel({p_cam.x() / p_cam.z(), p_cam.y() / p_cam.z()});
  return true;
}

bool CameraModel::projectDistorted(const Eigen::Vector3d& p_cam, Eigen::Vector2d* px) const {
  if (!(p_cam.z() > 1e-9)) return false;
  *px = normalizedToPixel(distortNormalized({p_cam.x() / p_cam.z(), p_cam.y() / p_cam.z()}));
  return true;
}

CameraModel CameraModel::scaled(double sx, double sy) const {
  CameraModel c = *this;
  c.width = static_cast<int>(std::lround(width * sx));
  c.height = static_cast<int>(std::lround(height * sy));
  c.fx *= sx;
  c.fy *= sy;
  // Pixel centres: (u + 0.5) * s - 0.5
  c.cx = (cx + 0.5) * sx - 0.5;
  c.cy = (cy + 0.5) * sy - 0.5;
  return c;
}

}  // namespace twv
