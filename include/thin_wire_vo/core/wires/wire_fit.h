// Geometry of one wire: robust inverse-depth fit of an edge chain on a plane, and the 3D
// curve model (a horizontal line carrying a parabola of height, i.e. a catenary hanging in
// a vertical plane, sag included).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace twv {

// One edge point with depth, in the camera frame.
struct DepthSample {
  Eigen::Vector3d ray{0, 0, 1};  // (x_n, y_n, 1), normalised ideal coordinates
  double rho = 0.0;              // inverse depth, 1/m
  double sigma = 0.0;            // its standard deviation, 1/m
};

// Inverse depth of every ray hitting the plane n.X = 1 (camera frame) is rho = n.ray:
// exact for any curve lying in a plane, so a catenary in its vertical plane, a straight
// line, or a line on the ground plane all fit with 2-3 parameters.
struct PlaneDepthFit {
  Eigen::Vector3d n_cam = Eigen::Vector3d::Zero();  // 1/m
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();    // of n_cam, (1/m)^2
  int used = 0;                                     // samples given
  int inliers = 0;
  double residual_scale = 0.0;  // robust scale of the normalised residuals (1 = as reported)
  std::vector<uint8_t> inlier;  // per sample

  double rho(const Eigen::Vector3d& ray) const { return n_cam.dot(ray); }
  double sigma(const Eigen::Vector3d& ray) const;  // 1/m
};

// Robust (Huber IRLS, then hard rejection at outlier_sigma x max(1, robust scale)) fit of
// rho = n.ray. If up_cam is given (unit "up" in the camera frame), the plane is
// constrained to be vertical (n orthogonal to up_cam): the plane of a hanging wire.
// cov_inflation multiplies the covariance (correlated samples). false if too few samples
// or degenerate.
bool fitPlaneInverseDepth(const std::vector<DepthSample>& samples, const Eigen::Vector3d* up_cam,
                          double outlier_sigma, double cov_inflation, PlaneDepthFit* fit);

// A wire curve in a model frame whose z axis is "up" (odom z once gravity is known):
// horizontal line origin_xy + s dir_xy, height z(s) = z_poly[0] + z_poly[1] s + z_poly[2] s^2.
struct WireCurve {
  Eigen::Matrix3d R_odom_model = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_odom_model = Eigen::Vector3d::Zero();  // m, keeps model coordinates small
  Eigen::Vector2d origin_xy = Eigen::Vector2d::Zero();     // m, model frame
  Eigen::Vector2d dir_xy = Eigen::Vector2d::UnitX();       // unit, model frame
  double s_min = 0.0, s_max = 0.0;                         // m, observed extent
  Eigen::Vector3d z_poly = Eigen::Vector3d::Zero();        // m, m/m, 1/m

  double length() const { return s_max - s_min; }
  // Height at s; outside [s_min, s_max] continued linearly (a parabola would diverge).
  double zAt(double s) const;
  Eigen::Vector3d pointModel(double s) const;
  Eigen::Vector3d pointOdom(double s) const;
  Eigen::Vector3d toModel(const Eigen::Vector3d& p_odom) const;
  // Unit horizontal direction in odom.
  Eigen::Vector3d directionOdom() const;
  // Line parameter and (lateral, vertical) offsets of an odom point, model frame.
  double project(const Eigen::Vector3d& p_odom, double* lateral_m, double* dz_m) const;
  // Distance (m) of an odom point to the curve; the curve is extended by extend_m at both
  // ends and any overshoot beyond the extension counts as distance.
  double distance(const Eigen::Vector3d& p_odom, double extend_m) const;
  // n >= 2 samples from s_min to s_max, odom.
  void sample(int n, std::vector<Eigen::Vector3d>* out) const;
};

// Weighted fit of a WireCurve to odom points: horizontal direction by weighted PCA of the
// model-frame xy, height by weighted least squares (parabola if the extent allows,
// otherwise a line). rms_z_m / rms_lat_m: weighted residuals. false if degenerate.
bool fitWireCurve(const std::vector<Eigen::Vector3d>& pts_odom, const std::vector<double>& w,
                  const Eigen::Matrix3d& R_odom_model, WireCurve* curve, double* rms_z_m,
                  double* rms_lat_m);

// One view of a wire: the camera centre and unit rays through points of its image.
struct RayBundle {
  double stamp = 0.0;                                     // s
  Eigen::Vector3d center_odom = Eigen::Vector3d::Zero();  // m
  std::vector<Eigen::Vector3d> dirs_odom;                 // unit
  // Optional, one per ray (else empty): change of the ray direction (odom, per pixel) when
  // its image point moves one pixel along the edge's unit image gradient. With it the
  // triangulation estimates the offset of a ridge's two edges from its centre line, so views
  // holding one, the other or both edges of a thin wire agree.
  std::vector<Eigen::Vector3d> ridge_odom;
};

// Multi-view triangulation of a hanging wire: the vertical plane (of the model frame of
// `init`) and the parabola of height in it that best explain the rays of several views.
// Depth comes from parallax (forward motion, gait bob), not from per-point depth filters:
// for a plane n.x = d the rays of every view, cut with the plane, must give one curve
// z(s). Variable projection: Levenberg-Marquardt over (plane angle, d) from `init`, linear
// least squares for the parabola (and the ridge offset, see RayBundle), Huber weights; ray
// residuals have sigma range * sigma_ang_rad. `prior` (same model rotation as init) pulls the plane
// with sigmas prior_sigma_d_m / prior_sigma_angle_rad. On success the extent of *out spans the
// views' cuts, *sigma_d_m is the plane-offset sigma and *chi2 the normalised ray cost (1 = as
// expected from sigma_ang_rad).
bool triangulateWireCurve(const std::vector<const RayBundle*>& views, const WireCurve& init,
                          const WireCurve& prior, double sigma_ang_rad, double prior_sigma_d_m,
                          double prior_sigma_angle_rad, WireCurve* out, double* sigma_d_m,
                          double* chi2);

// Rotation odom <- model whose z is the given up vector (odom), x as close as possible to
// the given forward direction.
Eigen::Matrix3d modelFrameFromUp(const Eigen::Vector3d& up_odom, const Eigen::Vector3d& fwd_odom);

// Slope (rad) of the 3D principal direction of a point set w.r.t. the model xy plane.
double principalSlope(const std::vector<Eigen::Vector3d>& pts_odom, const std::vector<double>& w,
                      const Eigen::Matrix3d& R_odom_model);

}  // namespace twv
