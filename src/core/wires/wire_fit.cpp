#include "thin_wire_vo/core/wires/wire_fit.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace twv {
namespace {

constexpr double kHuberK = 1.5;          // Huber threshold, in robust-scale units
constexpr int kIrlsIterations = 6;
constexpr double kRidge = 1e-6;          // relative Tikhonov weight toward a fronto-parallel plane
constexpr double kMinSagExtentM = 1.0;   // m, below this extent a sag cannot be told from noise

double medianOf(std::vector<double>* v) {
  if (v->empty()) return 0.0;
  const size_t mid = v->size() / 2;
  std::nth_element(v->begin(), v->begin() + mid, v->end());
  return (*v)[mid];
}

}  // namespace

double PlaneDepthFit::sigma(const Eigen::Vector3d& ray) const {
  const double var = ray.dot(cov * ray);
  return var > 0.0 ? std::sqrt(var) : 0.0;
}

bool fitPlaneInverseDepth(const std::vector<DepthSample>& samples, const Eigen::Vector3d* up_cam,
                          double outlier_sigma, double cov_inflation, PlaneDepthFit* fit) {
  // Parameters theta with n = B theta: B = [e_fwd e_lat] (vertical plane) or identity.
  // Fixed 3-vectors throughout; with 2 parameters the third is pinned at 0.
  Eigen::Matrix3d B = Eigen::Matrix3d::Identity();
  int np = 3;
  if (up_cam) {
    const Eigen::Vector3d u = up_cam->normalized();
    Eigen::Vector3d e1 = Eigen::Vector3d::UnitZ() - u.z() * u;  // optical axis, horizontal part
    if (e1.norm() < 0.2) e1 = Eigen::Vector3d::UnitX() - u.x() * u;
    e1.normalize();
    B.col(0) = e1;
    B.col(1) = u.cross(e1);
    B.col(2).setZero();
    np = 2;
  }
  const int n = static_cast<int>(samples.size());
  fit->used = n;
  fit->inliers = 0;
  fit->inlier.assign(n, 0);
  if (n < np + 2) return false;

  // Design rows a_i = B^T ray_i, so rho_i ~ a_i . theta.
  std::vector<Eigen::Vector3d> A(n);
  std::vector<double> y(n), w0(n), sw0(n), h(n, 1.0), absr(n), tmp(n);
  double sw = 0.0, swr = 0.0;
  for (int i = 0; i < n; ++i) {
    const DepthSample& s = samples[i];
    if (!(s.sigma > 0.0) || !std::isfinite(s.rho) || !s.ray.allFinite()) return false;
    A[i] = B.transpose() * s.ray;
    y[i] = s.rho;
    w0[i] = 1.0 / (s.sigma * s.sigma);
    sw0[i] = 1.0 / s.sigma;
    sw += w0[i];
    swr += w0[i] * s.rho;
  }
  // Weak prior: a fronto-parallel plane at the mean inverse depth. It only decides the
  // direction a straight chain leaves unobserved; elsewhere its weight is negligible.
  const Eigen::Vector3d theta_prior = B.transpose() * Eigen::Vector3d(0, 0, swr / sw);
  const double lambda = kRidge * sw;
  Eigen::Vector3d theta = theta_prior;
  Eigen::Matrix3d Ninv = Eigen::Matrix3d::Zero();

  // use: 0 = rejected, else weight multiplier.
  auto solve = [&](const std::vector<double>& mult) -> bool {
    Eigen::Matrix3d N = lambda * Eigen::Matrix3d::Identity();
    Eigen::Vector3d b = lambda * theta_prior;
    for (int i = 0; i < n; ++i) {
      const double wi = w0[i] * mult[i];
      if (wi <= 0.0) continue;
      N.noalias() += wi * A[i] * A[i].transpose();
      b.noalias() += wi * y[i] * A[i];
    }
    if (np == 2) {
      const Eigen::Matrix2d N2 = N.topLeftCorner<2, 2>();
      const double det = N2.determinant();
      if (!(std::abs(det) > 1e-300)) return false;
      const Eigen::Matrix2d N2inv = N2.inverse();
      theta.head<2>() = N2inv * b.head<2>();
      theta.z() = 0.0;
      Ninv.setZero();
      Ninv.topLeftCorner<2, 2>() = N2inv;
    } else {
      Eigen::LDLT<Eigen::Matrix3d> ldlt(N);
      if (ldlt.info() != Eigen::Success) return false;
      theta = ldlt.solve(b);
      Ninv = ldlt.solve(Eigen::Matrix3d::Identity());
    }
    return theta.allFinite();
  };
  auto residuals = [&]() {
    for (int i = 0; i < n; ++i) absr[i] = std::abs(y[i] - A[i].dot(theta)) * sw0[i];
    tmp = absr;
    return 1.4826 * medianOf(&tmp);
  };

  double scale = 1.0;
  for (int it = 0; it < kIrlsIterations; ++it) {
    if (!solve(h)) return false;
    scale = residuals();
    const double k = kHuberK * std::max(1.0, scale);
    for (int i = 0; i < n; ++i) h[i] = absr[i] <= k ? 1.0 : k / absr[i];
  }
  // Hard rejection, then the final least squares on the inliers.
  const double thr = outlier_sigma * std::max(1.0, scale);
  int inl = 0;
  for (int i = 0; i < n; ++i) {
    const bool in = absr[i] <= thr;
    fit->inlier[i] = in ? 1 : 0;
    h[i] = in ? 1.0 : 0.0;
    inl += in ? 1 : 0;
  }
  if (inl < np + 2) return false;
  if (!solve(h)) return false;
  scale = residuals();
  fit->inliers = inl;
  fit->residual_scale = scale;
  fit->n_cam = B * theta;
  const double s2 = std::max(1.0, scale * scale) * std::max(1.0, cov_inflation);
  fit->cov = s2 * (B * Ninv * B.transpose());
  return fit->n_cam.allFinite();
}

double WireCurve::zAt(double s) const {
  auto poly = [&](double x) { return z_poly[0] + x * (z_poly[1] + x * z_poly[2]); };
  auto slope = [&](double x) { return z_poly[1] + 2.0 * x * z_poly[2]; };
  if (s < s_min) return poly(s_min) + (s - s_min) * slope(s_min);
  if (s > s_max) return poly(s_max) + (s - s_max) * slope(s_max);
  return poly(s);
}

Eigen::Vector3d WireCurve::pointModel(double s) const {
  const Eigen::Vector2d xy = origin_xy + s * dir_xy;
  return {xy.x(), xy.y(), zAt(s)};
}

Eigen::Vector3d WireCurve::pointOdom(double s) const {
  return R_odom_model * pointModel(s) + t_odom_model;
}

Eigen::Vector3d WireCurve::toModel(const Eigen::Vector3d& p_odom) const {
  return R_odom_model.transpose() * (p_odom - t_odom_model);
}

Eigen::Vector3d WireCurve::directionOdom() const {
  return R_odom_model * Eigen::Vector3d(dir_xy.x(), dir_xy.y(), 0.0);
}

double WireCurve::project(const Eigen::Vector3d& p_odom, double* lateral_m, double* dz_m) const {
  const Eigen::Vector3d q = toModel(p_odom);
  const Eigen::Vector2d d = q.head<2>() - origin_xy;
  const double s = d.dot(dir_xy);
  if (lateral_m) *lateral_m = d.x() * -dir_xy.y() + d.y() * dir_xy.x();
  if (dz_m) *dz_m = q.z() - zAt(s);
  return s;
}

double WireCurve::distance(const Eigen::Vector3d& p_odom, double extend_m) const {
  double lat, dz;
  const double s = project(p_odom, &lat, &dz);
  const double sc = std::min(std::max(s, s_min - extend_m), s_max + extend_m);
  const double over = s - sc;
  return std::sqrt(lat * lat + dz * dz + over * over);
}

void WireCurve::sample(int n, std::vector<Eigen::Vector3d>* out) const {
  out->clear();
  n = std::max(n, 2);
  out->reserve(n);
  for (int i = 0; i < n; ++i) out->push_back(pointOdom(s_min + (s_max - s_min) * i / (n - 1)));
}

bool fitWireCurve(const std::vector<Eigen::Vector3d>& pts_odom, const std::vector<double>& w,
                  const Eigen::Matrix3d& R_odom_model, WireCurve* curve, double* rms_z_m,
                  double* rms_lat_m) {
  const size_t n = pts_odom.size();
  if (n < 3 || w.size() != n) return false;
  double sw = 0.0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    if (!(w[i] > 0.0)) continue;
    sw += w[i];
    c += w[i] * pts_odom[i];
  }
  if (!(sw > 0.0)) return false;
  c /= sw;
  WireCurve cv;
  cv.R_odom_model = R_odom_model;
  cv.t_odom_model = c;
  // Horizontal direction: principal axis of the model-frame xy.
  Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
  for (size_t i = 0; i < n; ++i) {
    if (!(w[i] > 0.0)) continue;
    const Eigen::Vector2d q = cv.toModel(pts_odom[i]).head<2>();
    C += w[i] * q * q.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C / sw);
  if (es.info() != Eigen::Success) return false;
  Eigen::Vector2d d = es.eigenvectors().col(1);
  if (d.x() < 0.0 || (d.x() == 0.0 && d.y() < 0.0)) d = -d;  // a fixed orientation
  cv.origin_xy.setZero();
  cv.dir_xy = d;
  // Line parameter, extent and height fit.
  double smin = 1e300, smax = -1e300;
  std::vector<double> s(n), z(n), lat(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d q = cv.toModel(pts_odom[i]);
    s[i] = q.head<2>().dot(d);
    lat[i] = q.x() * -d.y() + q.y() * d.x();
    z[i] = q.z();
    if (w[i] > 0.0) {
      smin = std::min(smin, s[i]);
      smax = std::max(smax, s[i]);
    }
  }
  cv.s_min = smin;
  cv.s_max = smax;
  const double extent = smax - smin;
  const int order = extent >= kMinSagExtentM && n >= 6 ? 2 : (extent > 0.05 ? 1 : 0);
  Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    if (!(w[i] > 0.0)) continue;
    const Eigen::Vector3d phi(1.0, s[i], s[i] * s[i]);
    N += w[i] * phi * phi.transpose();
    b += w[i] * z[i] * phi;
  }
  Eigen::Vector3d coef = Eigen::Vector3d::Zero();
  if (order == 2) {
    Eigen::LDLT<Eigen::Matrix3d> ldlt(N);
    if (ldlt.info() != Eigen::Success) return false;
    coef = ldlt.solve(b);
  } else if (order == 1) {
    const Eigen::Matrix2d N2 = N.topLeftCorner<2, 2>();
    if (!(std::abs(N2.determinant()) > 1e-300)) return false;
    coef.head<2>() = N2.inverse() * b.head<2>();
  } else {
    coef[0] = b[0] / N(0, 0);
  }
  if (!coef.allFinite()) return false;
  cv.z_poly = coef;
  double ez = 0.0, el = 0.0;
  for (size_t i = 0; i < n; ++i) {
    if (!(w[i] > 0.0)) continue;
    const double r = z[i] - cv.zAt(s[i]);
    ez += w[i] * r * r;
    el += w[i] * lat[i] * lat[i];
  }
  if (rms_z_m) *rms_z_m = std::sqrt(ez / sw);
  if (rms_lat_m) *rms_lat_m = std::sqrt(el / sw);
  *curve = cv;
  return true;
}

Eigen::Matrix3d modelFrameFromUp(const Eigen::Vector3d& up_odom, const Eigen::Vector3d& fwd_odom) {
  const Eigen::Vector3d z = up_odom.normalized();
  Eigen::Vector3d x = fwd_odom - fwd_odom.dot(z) * z;
  if (x.norm() < 1e-6) {
    x = Eigen::Vector3d::UnitX() - z.x() * z;
    if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY() - z.y() * z;
  }
  x.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

double principalSlope(const std::vector<Eigen::Vector3d>& pts_odom, const std::vector<double>& w,
                      const Eigen::Matrix3d& R_odom_model) {
  double sw = 0.0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < pts_odom.size(); ++i) {
    sw += w[i];
    c += w[i] * pts_odom[i];
  }
  if (!(sw > 0.0)) return 0.0;
  c /= sw;
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < pts_odom.size(); ++i) {
    const Eigen::Vector3d q = R_odom_model.transpose() * (pts_odom[i] - c);
    C += w[i] * q * q.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  const Eigen::Vector3d v = es.eigenvectors().col(2);
  return std::atan2(std::abs(v.z()), v.head<2>().norm());
}

}  // namespace twv
