// Pinhole camera with radial-tangential (plumb_bob / radtan) distortion.
#pragma once

#include <Eigen/Core>

namespace twv {

struct CameraModel {
  int width = 0, height = 0;                      // px
  double fx = 0, fy = 0, cx = 0, cy = 0;          // px
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;  // radtan

  bool valid() const;  // finite positive focal lengths, size > 0
  bool hasDistortion() const { return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0; }

  // Normalised ideal coordinates -> distorted normalised coordinates.
  Eigen::Vector2d distortNormalized(const Eigen::Vector2d& xn) const;
  // Distorted pixel -> ideal (undistorted) pixel, iterative inversion.
  Eigen::Vector2d undistortPixel(const Eigen::Vector2d& px) const;
  // Ideal pixel <-> normalised coordinates.
  Eigen::Vector2d pixelToNormalized(const Eigen::Vector2d& px) const {
    return {(px.x() - cx) / fx, (px.y() - cy) / fy};
  }
  Eigen::Vector2d normalizedToPixel(const Eigen::Vector2d& xn) const {
    return {fx * xn.x() + cx, fy * xn.y() + cy};
  }
  // 3D point in the camera optical frame -> ideal pixel. Returns false behind the camera.
  bool project(const Eigen::Vector3d& p_cam, Eigen::Vector2d* px) const;
  // Same, with distortion applied (for rendering / drawing on the raw image).
  bool projectDistorted(const Eigen::Vector3d& p_cam, Eigen::Vector2d* px) const;
  // Scale intrinsics for a resized image.
  CameraModel scaled(double sx, double sy) const;
};

}  // namespace twv
