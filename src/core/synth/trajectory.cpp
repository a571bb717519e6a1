#include "thin_wire_vo/core/synth/trajectory.h"

#include <algorithm>
#include <cmath>

namespace twv::synth {
namespace {

// Second-order forward-mode jet: value and first/second derivative in time.
struct Jet {
  double v = 0, d = 0, dd = 0;
};
Jet operator+(Jet a, Jet b) { return {a.v + b.v, a.d + b.d, a.dd + b.dd}; }
Jet operator+(Jet a, double c) { return {a.v + c, a.d, a.dd}; }
Jet operator*(double c, Jet a) { return {c * a.v, c * a.d, c * a.dd}; }
Jet operator*(Jet a, Jet b) {
  return {a.v * b.v, a.d * b.v + a.v * b.d, a.dd * b.v + 2 * a.d * b.d + a.v * b.dd};
}
Jet sin(Jet a) {
  const double s = std::sin(a.v), c = std::cos(a.v);
  return {s, c * a.d, c * a.dd - s * a.d * a.d};
}
Jet cos(Jet a) {
  const double s = std::sin(a.v), c = std::cos(a.v);
  return {c, -s * a.d, -s * a.dd - c * a.d * a.d};
}
Jet atan(Jet a) {
  const double q = 1.0 / (1.0 + a.v * a.v);
  return {std::atan(a.v), q * a.d, q * a.dd - 2.0 * a.v * q * q * a.d * a.d};
}

Eigen::Matrix3d rotX(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
}
Eigen::Matrix3d rotY(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
}
Eigen::Matrix3d rotZ(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// Camera optical axes expressed in the body frame (x fwd, y left, z up).
Eigen::Matrix3d R_body_cam() {
  Eigen::Matrix3d R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return R;
}

constexpr double kXMin = -60.0;  // path table start, m

}  // namespace

WalkTrajectory::WalkTrajectory(const SceneConfig& config) : cfg_(config) {
  const WalkSpec& w = cfg_.walk;
  const double lambda = std::max(w.curve_wavelength_m, 1.0);
  a1_ = w.curve_amp_m;
  k1_ = 2 * M_PI / lambda;
  ph1_ = w.curve_phase_rad;
  a2_ = 0.35 * w.curve_amp_m;
  k2_ = 2 * M_PI / (0.57 * lambda);
  ph2_ = 1.7 * w.curve_phase_rad + 1.0;
  // Arc-length table over every x the world may use (behind the start to far ahead).
  const double x_max = w.speed_mps * (1 + std::fabs(w.speed_var)) * w.duration_s + 400.0;
  const int n = static_cast<int>((x_max - kXMin) / kArcStep) + 2;
  arc_table_.resize(n);
  double s = 0;
  arc_table_[0] = 0;
  for (int i = 1; i < n; ++i) {
    const double xm = kXMin + (i - 0.5) * kArcStep;  // midpoint rule
    const double fp = pathSlope(xm);
    s += kArcStep * std::sqrt(1 + fp * fp);
    arc_table_[i] = s;
  }
  // Re-reference to x = 0.
  const double s0 = arcLength(0.0);
  for (double& v : arc_table_) v -= s0;
}

double WalkTrajectory::pathY(double x) const {
  return a1_ * (std::sin(k1_ * x + ph1_) - std::sin(ph1_)) +
         a2_ * (std::sin(k2_ * x + ph2_) - std::sin(ph2_));
}
double WalkTrajectory::pathSlope(double x) const {
  return a1_ * k1_ * std::cos(k1_ * x + ph1_) + a2_ * k2_ * std::cos(k2_ * x + ph2_);
}
Eigen::Vector2d WalkTrajectory::pathTangent(double x) const {
  return Eigen::Vector2d(1.0, pathSlope(x)).normalized();
}
Eigen::Vector2d WalkTrajectory::pathNormal(double x) const {
  const Eigen::Vector2d t = pathTangent(x);
  return {-t.y(), t.x()};
}

double WalkTrajectory::arcLength(double x) const {
  const double fi = (x - kXMin) / kArcStep;
  const int n = static_cast<int>(arc_table_.size());
  const int i = std::clamp(static_cast<int>(std::floor(fi)), 0, n - 2);
  const double a = fi - i;
  return arc_table_[i] + a * (arc_table_[i + 1] - arc_table_[i]);
}

double WalkTrajectory::xAtArcLength(double along_m) const {
  auto it = std::lower_bound(arc_table_.begin(), arc_table_.end(), along_m);
  int i = static_cast<int>(it - arc_table_.begin());
  i = std::clamp(i, 1, static_cast<int>(arc_table_.size()) - 1);
  const double s0 = arc_table_[i - 1], s1 = arc_table_[i];
  const double a = s1 > s0 ? (along_m - s0) / (s1 - s0) : 0.0;
  return kXMin + (i - 1 + a) * kArcStep;
}

double WalkTrajectory::project(const Eigen::Vector2d& p, double* lateral_m) const {
  double x = p.x();
  for (int it = 0; it < 20; ++it) {
    const double f = pathY(x), fp = pathSlope(x);
    const double fpp =
        -a1_ * k1_ * k1_ * std::sin(k1_ * x + ph1_) - a2_ * k2_ * k2_ * std::sin(k2_ * x + ph2_);
    const double g = (x - p.x()) + (f - p.y()) * fp;
    const double dg = 1 + fp * fp + (f - p.y()) * fpp;
    const double step = g / (dg > 0.2 ? dg : 0.2);
    x -= step;
    if (std::fabs(step) < 1e-10) break;
  }
  if (lateral_m) *lateral_m = (p - pathPoint(x)).dot(pathNormal(x));
  return x;
}

namespace {
struct Profile {
  Jet e;  // gait / walking envelope 0..1 (C2 smootherstep)
  Jet s;  // forward progress along x, m
};

Profile profile(const WalkSpec& w, double t) {
  const double t0 = w.still_s, ta = std::max(w.accel_s, 1e-3);
  const double u = std::clamp((t - t0) / ta, 0.0, 1.0);
  Profile p;
  if (u <= 0.0) return p;
  if (u < 1.0) {
    p.e = {u * u * u * (10 + u * (-15 + 6 * u)), 30 * u * u * (1 - u) * (1 - u) / ta,
           60 * u * (1 - u) * (1 - 2 * u) / (ta * ta)};
  } else {
    p.e = {1, 0, 0};
  }
  // Integral of the envelope.
  double E;
  if (u < 1.0)
    E = ta * u * u * u * u * (2.5 + u * (-3 + u));
  else
    E = 0.5 * ta + (t - t0 - ta);
  const Jet Ej{E, p.e.v, p.e.d};
  const double om = 2 * M_PI / std::max(w.speed_var_period_s, 0.5);
  const Jet T{t - t0, 1, 0};
  p.s = w.speed_mps * (Ej + (w.speed_var / om) * (p.e * sin(om * T)));
  return p;
}
}  // namespace

double WalkTrajectory::progressX(double t) const { return profile(cfg_.walk, t).s.v; }

CameraState WalkTrajectory::state(double t) const {
  const WalkSpec& w = cfg_.walk;
  const Profile pr = profile(w, t);
  const Jet T{t, 1, 0};
  const double step = 2 * M_PI * w.step_hz, stride = M_PI * w.step_hz, ph = w.gait_phase_rad;
  const Jet s = pr.s, e = pr.e;
  // Path terms through the progress jet.
  const Jet fy = a1_ * (sin(k1_ * s + ph1_) + (-std::sin(ph1_))) +
                 a2_ * (sin(k2_ * s + ph2_) + (-std::sin(ph2_)));
  const Jet fslope = (a1_ * k1_) * cos(k1_ * s + ph1_) + (a2_ * k2_) * cos(k2_ * s + ph2_);

  const Jet x = s + w.surge_m * (e * sin(step * T + (ph + 0.5)));
  const Jet y = fy + w.sway_m * (e * sin(stride * T + ph));
  const Jet z = w.bob_m * (e * sin(step * T + ph)) + cfg_.camera.height_m;
  const double deg = M_PI / 180.0;
  const Jet yaw = atan(fslope) + (w.yaw_osc_deg * deg) * (e * sin(stride * T + (ph + 0.3)));
  const Jet pitch =
      (w.pitch_osc_deg * deg) * (e * sin(step * T + (ph + 1.1))) + cfg_.camera.pitch_deg * deg;
  const Jet roll = (w.roll_osc_deg * deg) * (e * sin(stride * T + (ph + 2.0)));

  CameraState st;
  st.t = t;
  const Eigen::Matrix3d Rz = rotZ(yaw.v), Ry = rotY(pitch.v), Rx = rotX(roll.v);
  const Eigen::Matrix3d R_world_body = Rz * Ry * Rx;
  st.R_world_cam = R_world_body * R_body_cam();
  st.p_world_cam = {x.v, y.v, z.v};
  st.v_world = {x.d, y.d, z.d};
  st.a_world = {x.dd, y.dd, z.dd};
  const Eigen::Vector3d w_body =
      Rx.transpose() * Ry.transpose() * Eigen::Vector3d::UnitZ() * yaw.d +
      Rx.transpose() * Eigen::Vector3d::UnitY() * pitch.d + Eigen::Vector3d::UnitX() * roll.d;
  st.w_cam = R_body_cam().transpose() * w_body;
  return st;
}

}  // namespace twv::synth
