#include "thin_wire_vo/core/wires/wire_fit.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace twv {
namespace {

constexpr double kHuberK = 1.5;  // Huber threshold, in robust-scale units
constexpr int kIrlsIterations = 6;
constexpr double kRidge = 1e-6;         // relative Tikhonov weight toward a fronto-parallel plane
constexpr double kMinSagExtentM = 1.0;  // m, below this extent a sag cannot be told from noise
constexpr size_t kMaxRays = 320;        // rays used per triangulation
constexpr double kRidgePriorPx = 3.0;   // px, prior sigma of a ridge's edge offset (half width)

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
    double change = 0.0;
    for (int i = 0; i < n; ++i) {
      const double hi = absr[i] <= k ? 1.0 : k / absr[i];
      change = std::max(change, std::abs(hi - h[i]));
      h[i] = hi;
    }
    if (change < 1e-3) break;  // weights settled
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

bool triangulateWireCurve(const std::vector<const RayBundle*>& views, const WireCurve& init,
                          const WireCurve& prior, double sigma_ang_rad, double prior_sigma_d_m,
                          double prior_sigma_angle_rad, WireCurve* out, double* sigma_d_m,
                          double* chi2_out) {
  // Rays in the model frame of `init`.
  const Eigen::Matrix3d Rt = init.R_odom_model.transpose();
  std::vector<Eigen::Vector3d> C, D, O;
  int nviews = 0;
  int ridge_pos = 0, ridge_neg = 0;  // rays whose gradient points up / down (model frame)
  Eigen::Vector3d cmin = Eigen::Vector3d::Constant(1e300), cmax = -cmin;
  // At most ~kMaxRays rays (evenly strided within every view: the views' geometry, not
  // the ray count, carries the parallax).
  size_t total = 0;
  for (const RayBundle* v : views)
    if (v) total += v->dirs_odom.size();
  const size_t stride = std::max<size_t>(1, (total + kMaxRays - 1) / kMaxRays);
  for (const RayBundle* v : views) {
    if (!v || v->dirs_odom.empty()) continue;
    ++nviews;
    const Eigen::Vector3d c = Rt * (v->center_odom - init.t_odom_model);
    cmin = cmin.cwiseMin(c);
    cmax = cmax.cwiseMax(c);
    const bool has_ridge = v->ridge_odom.size() == v->dirs_odom.size();
    for (size_t i = 0; i < v->dirs_odom.size(); i += stride) {
      C.push_back(c);
      D.push_back(Rt * v->dirs_odom[i]);
      O.push_back(has_ridge ? Eigen::Vector3d(Rt * v->ridge_odom[i]) : Eigen::Vector3d::Zero());
      if (O.back().z() > 1e-6) ++ridge_pos;
      if (O.back().z() < -1e-6) ++ridge_neg;
    }
  }
  const int n = static_cast<int>(D.size());
  if (nviews < 2 || n < 10 || (cmax - cmin).norm() < 0.02) return false;  // no parallax

  // Plane n(phi).q_xy = d with n = (cos phi, sin phi); the wire runs along t = (-sin, cos).
  // Start from init; the prior's plane expressed in init's model coordinates.
  const double phi_start = std::atan2(-init.dir_xy.x(), init.dir_xy.y());
  const double d_start =
      Eigen::Vector2d(std::cos(phi_start), std::sin(phi_start)).dot(init.origin_xy);
  const Eigen::Vector2d dir_p = (Rt * prior.directionOdom()).head<2>().normalized();
  const double phi0 = std::atan2(-dir_p.x(), dir_p.y());
  const Eigen::Vector3d q_p =
      Rt * (prior.pointOdom(0.5 * (prior.s_min + prior.s_max)) - init.t_odom_model);
  const double d0 = Eigen::Vector2d(std::cos(phi0), std::sin(phi0)).dot(q_p.head<2>());
  std::vector<double> sw(n, 0.0), h(n, 1.0), ss(n), zz(n), aa(n, 0.0);
  std::vector<uint8_t> valid(n, 0);
  // Linear part: z = c0 + c1 s + c2 s^2 + kappa a_i. kappa (px) is the offset of the edges
  // from the ridge's centre line along their image gradient: a thin wire gives two edges of
  // opposite gradient 2 kappa apart, and which of them a view holds changes from frame to
  // frame. Unmodelled, that switch is a bias of ~kappa/f rad per view, as large as the
  // parallax a metre of walking gives at 6 m. Estimated only if rays of both gradient
  // directions are present (else it is confounded with depth), with a weak prior.
  const bool fit_kappa = ridge_pos >= 3 && ridge_neg >= 3;
  Eigen::Vector4d coef = Eigen::Vector4d::Zero();
  int order = 1;

  // Cuts the rays with the plane.
  auto cut = [&](double phi, double d, bool) {
    const Eigen::Vector2d nn(std::cos(phi), std::sin(phi)), tt(-std::sin(phi), std::cos(phi));
    for (int i = 0; i < n; ++i) {
      const double den = nn.dot(D[i].head<2>());
      const double lam = std::abs(den) > 1e-3 ? (d - nn.dot(C[i].head<2>())) / den : -1.0;
      valid[i] = lam > 0.2 && lam < 80.0;  // m, in front, not grazing
      if (!valid[i]) continue;
      const Eigen::Vector3d q = C[i] + lam * D[i];
      ss[i] = tt.dot(q.head<2>());
      zz[i] = q.z();
      // d(cut z)/d(kappa) for the ray moved by kappa O_i, the cut staying on the plane.
      aa[i] = fit_kappa ? lam * (O[i].z() - D[i].z() * nn.dot(O[i].head<2>()) / den) : 0.0;
      // Angular residuals: the sigma follows the cut distance at every evaluation (weights
      // frozen at the previous iterate would make planes nearer the camera look cheaper).
      const double sg = lam * sigma_ang_rad;
      sw[i] = 1.0 / (sg * sg);
    }
  };
  // Parabola (or line) fit of the cut points; residual vector incl. priors; returns cost.
  auto residuals = [&](double phi, double d, Eigen::VectorXd* e) {
    double smin = 1e300, smax = -1e300;
    for (int i = 0; i < n; ++i)
      if (valid[i]) smin = std::min(smin, ss[i]), smax = std::max(smax, ss[i]);
    Eigen::Matrix4d N = Eigen::Matrix4d::Zero();
    Eigen::Vector4d b = Eigen::Vector4d::Zero();
    for (int i = 0; i < n; ++i) {
      if (!valid[i]) continue;
      const double w = sw[i] * h[i];
      const Eigen::Vector4d f(1.0, ss[i], ss[i] * ss[i], aa[i]);
      N += w * f * f.transpose();
      b += w * zz[i] * f;
    }
    order = smax - smin >= kMinSagExtentM ? 2 : 1;
    // Unknowns c0, c1, (c2), (kappa); unused ones are pinned at 0.
    N(3, 3) += 1.0 / (kRidgePriorPx * kRidgePriorPx);
    const double reg = 1e-12 * N.trace();
    for (int j = 0; j < 4; ++j) {
      if ((j == 2 && order != 2) || (j == 3 && !fit_kappa)) {
        N.row(j).setZero();
        N.col(j).setZero();
        N(j, j) = 1.0;
        b(j) = 0.0;
      } else {
        N(j, j) += reg;
      }
    }
    coef = N.ldlt().solve(b);
    e->resize(n + 3);
    for (int i = 0; i < n; ++i) {
      const double r =
          valid[i] ? zz[i] - (coef[0] + ss[i] * (coef[1] + ss[i] * coef[2]) + coef[3] * aa[i])
                   : 0.0;
      (*e)(i) = std::sqrt(sw[i] * h[i]) * r;
    }
    double dphi = phi - phi0;
    dphi = std::atan2(std::sin(dphi), std::cos(dphi));
    (*e)(n) = (d - d0) / prior_sigma_d_m;
    (*e)(n + 1) = dphi / prior_sigma_angle_rad;
    (*e)(n + 2) = coef[3] / kRidgePriorPx;
    return e->squaredNorm();
  };

  // One evaluation: cut at (phi, d), linear fit, residual vector; returns the cost. The
  // cut buffers (ss, zz, aa, valid, sw) then describe (phi, d).
  auto eval = [&](double ph, double dd, Eigen::VectorXd* ev) {
    cut(ph, dd, false);
    return residuals(ph, dd, ev);
  };
  double phi = phi_start, d = d_start;
  Eigen::VectorXd e, e1, e2, et;
  Eigen::Matrix<double, Eigen::Dynamic, 2> J(n + 3, 2);
  auto jacobian = [&]() {  // forward differences about (phi, d), e at (phi, d)
    const double hp = 1e-4, hd = 1e-3 * std::max(1.0, std::abs(d));
    eval(phi + hp, d, &e1);
    eval(phi, d + hd, &e2);
    J.col(0) = (e1 - e) / hp;
    J.col(1) = (e2 - e) / hd;
  };
  double mu = 1e-6;
  double cost0 = eval(phi, d, &e);
  for (int it = 0; it < 8; ++it) {
    if (it >= 1) {  // Huber weights once the solution is close (e is at (phi, d))
      for (int i = 0; i < n; ++i) {
        const double a = std::abs(e(i)) / std::sqrt(h[i]);
        h[i] = a <= 2.0 ? 1.0 : 2.0 / a;
      }
      cost0 = eval(phi, d, &e);
    }
    jacobian();
    const Eigen::Matrix2d H = J.transpose() * J;
    const Eigen::Vector2d g = J.transpose() * e;
    bool improved = false, converged = false;
    for (int tries = 0; tries < 5 && !improved; ++tries) {
      const Eigen::Vector2d step = -(H + mu * H.diagonal().asDiagonal().toDenseMatrix() +
                                     1e-12 * Eigen::Matrix2d::Identity())
                                        .ldlt()
                                        .solve(g);
      if (!step.allFinite()) return false;
      const double c1 = eval(phi + step(0), d + step(1), &et);
      if (c1 <= cost0) {
        phi += step(0);
        d += step(1);
        e.swap(et);
        cost0 = c1;
        mu = std::max(1e-9, mu * 0.3);
        improved = true;
        // Converged (well below any sigma: 0.01 mrad, 1 mm) once Huber weights are on.
        converged = it >= 1 && std::abs(step(0)) < 1e-5 && std::abs(step(1)) < 1e-3;
      } else {
        mu *= 10.0;
      }
    }
    if (!improved || converged) break;
  }
  // Final state, covariance of (phi, d).
  const double cost = eval(phi, d, &e);
  int nv = 0;
  for (int i = 0; i < n; ++i) nv += valid[i];
  if (nv < 10) return false;
  jacobian();
  eval(phi, d, &e);  // buffers back at the solution (extent below)
  const Eigen::Matrix2d H = J.transpose() * J;
  if (!(std::abs(H.determinant()) > 0.0)) return false;
  const double chi2 = (cost - e(n) * e(n) - e(n + 1) * e(n + 1) - e(n + 2) * e(n + 2)) /
                      std::max(1, nv - 5 - (fit_kappa ? 1 : 0));
  const Eigen::Matrix2d cov = H.inverse() * std::max(1.0, chi2);
  if (sigma_d_m) *sigma_d_m = std::sqrt(std::max(0.0, cov(1, 1)));
  if (chi2_out) *chi2_out = chi2;

  WireCurve c = init;
  const Eigen::Vector2d nn(std::cos(phi), std::sin(phi)), tt(-std::sin(phi), std::cos(phi));
  c.origin_xy = d * nn;
  c.dir_xy = tt;
  c.z_poly = coef.head<3>();
  double smin = 1e300, smax = -1e300;
  for (int i = 0; i < n; ++i)
    if (valid[i] && h[i] > 0.5) smin = std::min(smin, ss[i]), smax = std::max(smax, ss[i]);
  if (!(smax > smin)) return false;
  c.s_min = smin;
  c.s_max = smax;
  if (!c.origin_xy.allFinite() || !c.z_poly.allFinite()) return false;
  *out = c;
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
