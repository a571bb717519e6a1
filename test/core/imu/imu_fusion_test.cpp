// ImuFusion end to end on a simulated walk: VO poses in the VO's own frame (first camera frame,
// arbitrary scale), a noisy IMU, and 3D edge points of the floor and walls.
#include "thin_wire_vo/core/imu/imu_fusion.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include "synthetic_motion.h"

namespace twv {
namespace {

using namespace testing_imu;

constexpr double kScale = 2.7;   // m per visual unit
constexpr double kHeight = 1.6;  // m, camera height in walking()

struct Sim {
  Motion motion;
  Eigen::Isometry3d T_cam_imu = Eigen::Isometry3d::Identity();
  double duration = 15.0;
  double fps = 30.0;
  ImuNoise noise;
  bool with_imu = true;
  bool with_points = true;
  double gap_from = -1.0, gap_to = -1.0;  // s, IMU samples removed
  double vis_pos_sigma_m = 0.001;
  unsigned seed = 1;
  // Monocular VO drift: the VO frame tilts about the first camera's x axis at this rate, and
  // the visual unit grows (m per visual unit = kScale * (1 + scale_rate * t), increments
  // integrated at the scale of their time).
  double vis_tilt_drift_radps = 0.0;
  double scale_rate_per_s = 0.0;
  // A gyro bias change (e.g. warming up) added to the samples from gyro_bias_step_t on.
  Eigen::Vector3d gyro_bias_step_radps = Eigen::Vector3d::Zero();
  double gyro_bias_step_t = 1e9;
};

double trueScale(const Sim& s, double t) { return kScale * (1.0 + s.scale_rate_per_s * t); }

struct Frame {
  double t;
  ImuFusionState st;
  bool prior_ok;
  double prior_err_deg;  // gyro prior vs true relative rotation
  Eigen::Matrix3d R_w_vis;
  Eigen::Isometry3d T_w_vis;  // true VO frame (metric)
  Eigen::Isometry3d T_w_cam;  // true camera pose
};

Sim defaultSim() {
  Sim s;
  // Stand still 1.5 s, then start walking smoothly.
  const Motion walk = walking(0.005, kHeight);
  s.motion = [walk](double t) {
    const double t0 = 1.5, T = 0.5;
    const double tau = t < t0 ? 0.0 : (t - t0) - T * (1.0 - std::exp(-(t - t0) / T));
    return walk(tau);
  };
  // Camera looking forward: optical z = IMU x, x = -IMU y, y = -IMU z; small misalignment.
  Eigen::Matrix3d R_imu_cam;
  R_imu_cam << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  s.T_cam_imu.linear() = (R_imu_cam * ypr(0.01, -0.02, 0.015)).transpose();
  s.T_cam_imu.translation() = Eigen::Vector3d(0.02, 0.03, -0.01);
  s.noise.gyro_sigma = 0.005;
  s.noise.accel_sigma = 0.05;
  s.noise.gyro_bias = Eigen::Vector3d(0.01, -0.02, 0.015);
  s.noise.accel_bias = Eigen::Vector3d(0.08, -0.05, 0.1);
  return s;
}

std::vector<Frame> run(const Sim& s, ImuFusion* f) {
  f->setExtrinsic(s.T_cam_imu);
  std::vector<ImuSample> imu;
  if (s.with_imu) imu = simulateImu(s.motion, 0.0, s.duration + 0.2, 200.0, s.noise, s.seed);
  for (ImuSample& m : imu)
    if (m.t >= s.gyro_bias_step_t) m.gyro += s.gyro_bias_step_radps;
  std::mt19937 rng(s.seed + 7);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Eigen::Isometry3d T_imu_cam = s.T_cam_imu.inverse();
  auto T_w_cam = [&](double t) {
    const Pose P = s.motion(t);
    Eigen::Isometry3d T_w_imu = Eigen::Isometry3d::Identity();
    T_w_imu.linear() = P.R_w_imu;
    T_w_imu.translation() = P.p_w_imu;
    return T_w_imu * T_imu_cam;
  };
  const double t_first = 0.1;
  const Eigen::Isometry3d T_w_vis = T_w_cam(t_first);  // the VO frame = first camera frame
  std::vector<Frame> out;
  size_t next = 0;
  double t_prev = -1.0;
  Eigen::Vector3d p_vis = Eigen::Vector3d::Zero(), p_true_prev = Eigen::Vector3d::Zero();
  for (int k = 0;; ++k) {
    const double t = t_first + k / s.fps;
    if (t > s.duration) break;
    while (next < imu.size() && imu[next].t <= t + 0.006) {
      if (!(imu[next].t > s.gap_from && imu[next].t < s.gap_to)) f->addSample(imu[next]);
      ++next;
    }
    Frame fr;
    fr.t = t;
    fr.R_w_vis = T_w_vis.linear();
    fr.T_w_vis = T_w_vis;
    fr.T_w_cam = T_w_cam(t);
    fr.prior_ok = false;
    fr.prior_err_deg = 0.0;
    if (t_prev > 0.0) {
      Eigen::Matrix3d R;
      fr.prior_ok = f->rotationPrior(t_prev, t, &R);
      if (fr.prior_ok) {
        const Eigen::Matrix3d R_true = T_w_cam(t_prev).linear().transpose() * T_w_cam(t).linear();
        fr.prior_err_deg = rotationAngle(R_true.transpose() * R) * 180.0 / M_PI;
      }
    }
    // VO pose: relative to the first camera, in visual units, with noise.
    Eigen::Isometry3d T_vis_cam = T_w_vis.inverse() * T_w_cam(t);
    const double s_t = trueScale(s, t);
    p_vis += (T_vis_cam.translation() - p_true_prev) / s_t;
    p_true_prev = T_vis_cam.translation();
    const Eigen::Matrix3d R_drift =
        expSO3(Eigen::Vector3d(s.vis_tilt_drift_radps * (t - t_first), 0, 0));
    Eigen::Isometry3d T_vis_cam_clean = T_vis_cam;
    T_vis_cam_clean.linear() = R_drift * T_vis_cam.linear();
    T_vis_cam_clean.translation() = p_vis;
    T_vis_cam.translation() =
        p_vis + s.vis_pos_sigma_m * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)) / s_t;
    T_vis_cam.linear() = R_drift * T_vis_cam.linear() *
                         expSO3(0.0017 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)));
    // Edge points: floor ahead and walls, depth noise along the rays, in the VO frame.
    std::vector<Eigen::Vector3d> pts;
    if (s.with_points) {
      const Eigen::Isometry3d Tc = T_w_cam(t);
      const Eigen::Vector3d c = Tc.translation();
      for (int i = 0; i < 1000; ++i) {
        Eigen::Vector3d p;
        if (i < 700)
          p = Eigen::Vector3d(c.x() + 1.0 + 7.0 * u(rng), -3.0 + 6.0 * u(rng), 0.0);
        else
          p = Eigen::Vector3d(c.x() + 1.0 + 7.0 * u(rng), u(rng) < 0.5 ? -3.0 : 3.0, 3.0 * u(rng));
        const Eigen::Vector3d noisy = c + (p - c) * (1.0 + 0.02 * n01(rng));
        // Same drifted frame and scale as the VO pose (without its noise).
        const Eigen::Vector3d rel = T_w_cam(t).inverse() * noisy;  // in the camera
        pts.push_back(T_vis_cam_clean * (rel / s_t));
      }
    }
    fr.st = f->update(t, T_vis_cam, true, s.with_points ? &pts : nullptr);
    out.push_back(fr);
    t_prev = t;
  }
  return out;
}

ImuFusionOptions options() {
  ImuFusionOptions o;
  o.camera_height_m = kHeight;  // the user's height is configured correctly
  return o;
}

TEST(ImuFusion, WalkWithImu) {
  const Sim s = defaultSim();
  ImuFusion f(ImuParams(), GroundParams(), options());
  const auto r = run(s, &f);
  double t_gravity = -1, worst_scale_after = 0, worst_prior = 0;
  for (const auto& fr : r) {
    if (t_gravity < 0 && fr.st.gravity_known) t_gravity = fr.t;
    if (fr.t > 0.2) {
      EXPECT_TRUE(fr.prior_ok) << fr.t;
      worst_prior = std::max(worst_prior, fr.prior_err_deg);
    }
    if (fr.t >= 1.5 + 5.0) {
      EXPECT_EQ(fr.st.scale_source, ScaleSource::kImu) << fr.t;
      worst_scale_after =
          std::max(worst_scale_after, std::abs(fr.st.imu_scale.scale / kScale - 1.0));
    }
  }
  const ImuFusionState& st = r.back().st;
  ASSERT_TRUE(st.gravity_known);
  EXPECT_TRUE(st.gravity_from_still);
  EXPECT_LT(t_gravity, 1.3);
  // Gravity: odom z must be world up, and odom x the first camera's heading.
  const Eigen::Vector3d up_vis_true = r.back().R_w_vis.transpose() * Eigen::Vector3d::UnitZ();
  const double grav_err = angleDeg(st.R_odom_vis * up_vis_true, Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d fwd = st.R_odom_vis * Eigen::Vector3d::UnitZ();
  const double ratio = st.height_to_imu_ratio;
  std::printf(
      "gravity error %.3f deg after %.2f s; worst gyro prior error %.4f deg; worst scale error "
      "from 5 s of walking %.2f %%; final scale %.4f (conf %.2f); height/IMU ratio %.3f; camera "
      "height %.3f m; "
      "ground z in odom %.3f m; bias err %.2e rad/s\n",
      grav_err, t_gravity, worst_prior, 100 * worst_scale_after, st.scale, st.scale_confidence,
      ratio, st.camera_height_m, st.ground_height_m,
      (st.gyro_bias_radps - s.noise.gyro_bias).norm());
  EXPECT_LT(grav_err, 1.0);
  // Exact at the alignment; the tilt corrections that follow the IMU's up leak a little yaw.
  EXPECT_NEAR(fwd.y(), 0.0, 2e-3);
  EXPECT_LT(worst_prior, 0.1);
  EXPECT_LT(worst_scale_after, 0.03);
  EXPECT_TRUE(st.imu_scale.converged);
  EXPECT_TRUE(st.scales_consistent);
  EXPECT_NEAR(ratio, 1.0, 0.05);
  // Camera height and ground height under the camera in metres with the IMU scale, against
  // the truth expressed in this odom (whose gravity alignment is off by grav_err: over 15 m of
  // walking that alone moves the ground by ~0.15 m in odom z).
  const Eigen::Isometry3d& Tc = r.back().T_w_cam;
  EXPECT_NEAR(st.camera_height_m, Tc.translation().z(), 0.05);
  const Eigen::Vector3d ground_w(Tc.translation().x(), Tc.translation().y(), 0.0);
  // Ground z in odom: odom positions are integrated from the VO increments (the pipeline's
  // odom, and the fusion's camera_odom_vis), the ground lies the camera height below.
  (void)ground_w;
  EXPECT_NEAR(st.ground_height_m, st.scale * st.camera_odom_vis.z() - Tc.translation().z(), 0.05);
  EXPECT_LT((st.gyro_bias_radps - s.noise.gyro_bias).norm(), 3e-3);
  EXPECT_TRUE(st.warning.empty()) << st.warning;
  FrameResult fr;
  f.fill(&fr);
  EXPECT_EQ(fr.scale_source, ScaleSource::kImu);
  EXPECT_TRUE(fr.gravity_known && fr.imu_active);
  EXPECT_EQ(fr.imu_samples_dropped, 0);
}

// A gyro bias change (0.24 deg/s) after the still initialisation that the bias tracker's still
// and visual updates cannot see: "up" drifts with the gyro. The gravity Kalman filter's
// accelerometer tilt measurements (aided: with the visual linear acceleration removed) also
// estimate the horizontal bias, so the tilt stays within a degree and the bias is learned;
// the complementary filter (30 s, which must not follow walking accelerations) lags by
// rate x time constant, degrees, and never learns the bias.
TEST(ImuFusion, GravityFilterLearnsGyroBiasChange) {
  Sim s = defaultSim();
  s.gyro_bias_step_radps = Eigen::Vector3d(0.003, -0.002, 0.002);  // 0.24 deg/s
  s.gyro_bias_step_t = 3.0;
  // No accelerometer bias here: a horizontal bias b tilts "up" by b / g whatever the filter.
  s.noise.accel_bias.setZero();
  ImuFusionOptions o = options();
  o.track_bias_visual = false;
  double worst[2] = {0, 0}, bias_err[2] = {0, 0};
  for (int kalman = 0; kalman < 2; ++kalman) {
    ImuParams ip;
    ip.gravity_kalman = kalman != 0;
    if (!kalman) ip.gravity_track_aided_s = 0.0;  // plain complementary filter
    ImuFusion f(ip, GroundParams(), o);
    const auto r = run(s, &f);
    for (const auto& fr : r) {
      if (fr.t < s.duration - 5.0) continue;
      // Camera tilt error, as the evaluation measures it.
      const Eigen::Matrix3d R_odom_cam =
          fr.st.R_odom_vis * fr.T_w_vis.linear().transpose() * fr.T_w_cam.linear();
      const double e = angleDeg(R_odom_cam.transpose() * Eigen::Vector3d::UnitZ(),
                                fr.T_w_cam.linear().transpose() * Eigen::Vector3d::UnitZ());
      worst[kalman] = std::max(worst[kalman], e);
    }
    // Bias error at the end without its part about the vertical (unobservable from gravity).
    const Frame& last = r.back();
    const Eigen::Vector3d up_imu = s.T_cam_imu.linear().transpose() *
                                   last.T_w_cam.linear().transpose() * Eigen::Vector3d::UnitZ();
    Eigen::Vector3d e = last.st.gyro_bias_radps - (s.noise.gyro_bias + s.gyro_bias_step_radps);
    e -= e.dot(up_imu) * up_imu;
    bias_err[kalman] = e.norm();
  }
  Eigen::Vector3d step = s.gyro_bias_step_radps;
  {
    const Pose P = s.motion(s.duration);
    const Eigen::Vector3d up_imu = P.R_w_imu.transpose() * Eigen::Vector3d::UnitZ();
    step -= step.dot(up_imu) * up_imu;
  }
  std::printf(
      "last 5 s: worst camera tilt error complementary %.2f deg, Kalman %.2f deg; horizontal "
      "gyro bias error at the end %.5f / %.5f rad/s (step %.5f)\n",
      worst[0], worst[1], bias_err[0], bias_err[1], step.norm());
  EXPECT_GT(worst[0], 2.0);
  EXPECT_LT(worst[1], 1.0);
  EXPECT_GT(bias_err[0], 0.7 * step.norm());
  EXPECT_LT(bias_err[1], 0.5 * step.norm());
}

// A "ground" just under the camera while the edges lie tens of camera heights away (a fresh,
// unconverged map) is no scale cue: with it the scale would be 100x off. The same scene with
// the floor a plausible 1 unit below the camera is one.
TEST(ImuFusion, ImplausiblyCloseGroundIsNoScaleCue) {
  for (double h : {0.01, 1.0}) {
    ImuFusionOptions o = options();
    o.use_imu = false;
    ImuFusion f(ImuParams(), GroundParams(), o);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    ImuFusionState st;
    for (int k = 0; k < 40; ++k) {
      // Camera frame = VO frame (x right, y down, z forward), level camera, not moving.
      std::vector<Eigen::Vector3d> pts;
      for (int i = 0; i < 600; ++i)  // floor h below, 0.5 h .. 6 h ahead
        pts.emplace_back(h * (-2.0 + 4.0 * u(rng)), h, h * (0.5 + 5.5 * u(rng)));
      for (int i = 0; i < 900; ++i)  // walls and objects 4 .. 12 units away, above the floor
        pts.emplace_back(-3.0 + 6.0 * u(rng), -2.0 + 2.0 * u(rng), 4.0 + 8.0 * u(rng));
      st = f.update(0.1 + k / 30.0, Eigen::Isometry3d::Identity(), true, &pts);
    }
    std::printf(
        "floor %.2f below: ground valid %d, camera height %.3f units, median range %.2f, "
        "scale from height %.3f\n",
        h, st.ground.valid, st.ground.camera_height_vis, st.median_range_vis, st.scale_from_height);
    ASSERT_TRUE(st.ground.valid);  // the plane itself is found either way
    EXPECT_NEAR(st.ground.camera_height_vis, h, 0.05 * h);
    if (h < 0.1) {
      EXPECT_FALSE(std::isfinite(st.scale_from_height));
      EXPECT_NE(st.scale_source, ScaleSource::kCameraHeight);
    } else {
      EXPECT_NEAR(st.scale_from_height, kHeight / h, 0.05 * kHeight / h);
      EXPECT_EQ(st.scale_source, ScaleSource::kCameraHeight);
    }
  }
}

// use_imu but no IMU at all: never blocks, warns, and the camera height gives the scale.
TEST(ImuFusion, NoImuFallsBackToCameraHeight) {
  Sim s = defaultSim();
  s.with_imu = false;
  ImuFusion f(ImuParams(), GroundParams(), options());
  const auto r = run(s, &f);
  double worst = 0.0;
  for (const auto& fr : r) {
    EXPECT_FALSE(fr.prior_ok);
    EXPECT_FALSE(fr.st.gravity_known);
    EXPECT_FALSE(fr.st.imu_active);
    if (fr.t > 1.0) {
      EXPECT_EQ(fr.st.scale_source, ScaleSource::kCameraHeight) << fr.t;
      worst = std::max(worst, std::abs(fr.st.scale / kScale - 1.0));
    }
    if (fr.t > 1.2) {
      EXPECT_FALSE(fr.st.warning.empty()) << fr.t;
    }
  }
  std::printf("no IMU: worst camera-height scale error %.2f %%; warning: %s\n", 100 * worst,
              r.back().st.warning.c_str());
  EXPECT_LT(worst, 0.05);
}

// 0.5 s IMU gap while walking: the prior is refused across it, nothing crashes, and the
// scale stays within 3 %.
TEST(ImuFusion, ImuGap) {
  Sim s = defaultSim();
  s.gap_from = 8.0;
  s.gap_to = 8.5;
  ImuFusion f(ImuParams(), GroundParams(), options());
  const auto r = run(s, &f);
  int refused = 0;
  for (const auto& fr : r) {
    if (fr.t > 8.05 && fr.t < 8.45) {
      EXPECT_FALSE(fr.prior_ok) << fr.t;
      EXPECT_FALSE(fr.st.imu_active) << fr.t;
    }
    refused += !fr.prior_ok;
    if (fr.t > 9.0) {
      EXPECT_TRUE(fr.prior_ok) << fr.t;
      EXPECT_LT(std::abs(fr.st.scale / kScale - 1.0), 0.03) << fr.t;
    }
  }
  EXPECT_GE(refused, 15);
}

// The VO's rotation drifts in tilt (1 deg/s) and its scale grows by 2 %/s (monocular drift):
// odom stays gravity-aligned (the IMU's up, not the VO's rotation), and the accelerometer
// scale follows the current scale.
TEST(ImuFusion, FollowsVisualDrift) {
  Sim s = defaultSim();
  s.duration = 20.0;
  s.vis_tilt_drift_radps = 1.0 * M_PI / 180.0;
  s.scale_rate_per_s = 0.02;
  ImuFusion f(ImuParams(), GroundParams(), options());
  const auto r = run(s, &f);
  double worst_grav = 0.0, worst_scale = 0.0, worst_height = 0.0;
  for (const auto& fr : r) {
    worst_scale = std::max(worst_scale, std::abs(fr.st.scale / trueScale(s, fr.t) - 1.0));
    worst_height =
        std::max(worst_height, std::abs(fr.st.camera_height_m - fr.T_w_cam.translation().z()));
  }
  // Gravity of the last frame: the VO pose has drifted 20 deg in tilt by now.
  const Frame& last = r.back();
  Eigen::Isometry3d T_vis_cam = last.T_w_vis.inverse() * last.T_w_cam;
  T_vis_cam.linear() =
      expSO3(Eigen::Vector3d(s.vis_tilt_drift_radps * (last.t - 0.1), 0, 0)) * T_vis_cam.linear();
  const Eigen::Vector3d up_cam_true = last.T_w_cam.linear().transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Matrix3d R_odom_cam = last.st.R_odom_vis * T_vis_cam.linear();
  worst_grav = angleDeg(R_odom_cam * up_cam_true, Eigen::Vector3d::UnitZ());
  std::printf(
      "VO drift: gravity error %.3f deg (VO tilt drift %.1f deg); worst scale error "
      "%.2f %% (true scale %.2f -> %.2f); worst camera height error %.3f m\n",
      worst_grav, s.vis_tilt_drift_radps * last.t * 180 / M_PI, 100 * worst_scale, trueScale(s, 0),
      trueScale(s, last.t), worst_height);
  EXPECT_LT(worst_grav, 1.0);
  // The scale follows with a lag of about rate x forgetting time (15 s forgetting: 11 %).
  EXPECT_LT(worst_scale, 0.10);
  EXPECT_EQ(last.st.scale_source, ScaleSource::kImu);
}

// The VO re-initialises (new frame, same scale): gravity is re-aligned at once from the IMU.
TEST(ImuFusion, VisualResetRealigns) {
  Sim s = defaultSim();
  s.duration = 4.0;
  ImuFusion f(ImuParams(), GroundParams(), options());
  run(s, &f);
  ASSERT_TRUE(f.state().gravity_known);
  f.resetVisual();
  EXPECT_FALSE(f.state().gravity_known);
  // Next frame: a new VO frame equal to the current camera (identity pose).
  Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  const ImuFusionState& st = f.update(4.01, I, true);
  EXPECT_TRUE(st.gravity_known);
  f.reset();
  EXPECT_FALSE(f.state().gravity_known);
  EXPECT_EQ(f.buffer().size(), 0u);
}

TEST(ImuFusion, BadExtrinsicParameterIsReported) {
  ImuParams p;
  p.T_cam_imu = "1 2 3";
  ImuFusion f(p, GroundParams(), options());
  const ImuFusionState& st = f.update(0.0, Eigen::Isometry3d::Identity(), true);
  EXPECT_NE(st.warning.find("T_cam_imu"), std::string::npos);
  EXPECT_TRUE(f.extrinsic().isApprox(Eigen::Isometry3d::Identity()));
}

// Real data: EuRoC V1_01 start (vehicle standing on the ground, rotors vibrating), IMU at
// 200 Hz, cam0 stamps at 20 Hz, and a VO that reports "no motion" (identity poses). The IMU
// must initialise, the gyro prior must say "not rotating", and no scale may be claimed.
TEST(ImuFusion, EurocMicroStatic) {
  const std::string root = std::string(TWV_SOURCE_DIR) + "/../shared/data/euroc_micro/mav0/";
  std::ifstream fi(root + "imu0/data.csv"), fc(root + "cam0/data.csv");
  if (!fi || !fc) GTEST_SKIP() << "no " << root << " (shared data not present)";
  std::vector<ImuSample> imu;
  std::string line;
  while (std::getline(fi, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string tok;
    double v[7];
    for (int i = 0; i < 7 && std::getline(ss, tok, ','); ++i) v[i] = std::stod(tok);
    ImuSample s;
    s.t = v[0] * 1e-9;
    s.gyro = Eigen::Vector3d(v[1], v[2], v[3]);
    s.accel = Eigen::Vector3d(v[4], v[5], v[6]);
    imu.push_back(s);
  }
  std::vector<double> frames;
  while (std::getline(fc, line)) {
    if (line.empty() || line[0] == '#') continue;
    frames.push_back(std::stod(line.substr(0, line.find(','))) * 1e-9);
  }
  ASSERT_GT(frames.size(), 90u);
  // Extrinsic from cam0/sensor.yaml T_BS (camera in body = IMU frame): T_cam_imu = T_BS^-1.
  Eigen::Matrix4d T_BS;
  T_BS << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975, 0.999557249008,
      0.0149672133247, 0.025715529948, -0.064676986768, -0.0257744366974, 0.00375618835797,
      0.999660727178, 0.00981073058949, 0, 0, 0, 1;
  Eigen::Isometry3d T_imu_cam(T_BS);
  ImuFusion f{ImuParams(), GroundParams(), ImuFusionOptions()};
  f.setExtrinsic(T_imu_cam.inverse());
  size_t next = 0;
  double max_prior_deg = 0.0;
  Eigen::Matrix3d R_acc = Eigen::Matrix3d::Identity();
  double t_grav = -1.0;
  for (size_t k = 0; k < frames.size(); ++k) {
    const double t = frames[k];
    while (next < imu.size() && imu[next].t <= t + 0.006) f.addSample(imu[next++]);
    if (k > 0) {
      Eigen::Matrix3d R;
      ASSERT_TRUE(f.rotationPrior(frames[k - 1], t, &R)) << k;
      if (f.state().gravity_known) {  // bias initialised
        max_prior_deg = std::max(max_prior_deg, rotationAngle(R) * 180.0 / M_PI);
        R_acc = R_acc * R;
      }
    }
    const ImuFusionState& st = f.update(t, Eigen::Isometry3d::Identity(), true);
    if (t_grav < 0 && st.gravity_known) t_grav = t - frames[0];
  }
  const ImuFusionState& st = f.state();
  const double drift_deg = rotationAngle(R_acc) * 180.0 / M_PI;
  std::printf(
      "EuRoC micro (%zu frames, %.2f s): gravity after %.2f s (still: %d), bias [%.4f %.4f %.4f] "
      "rad/s "
      "(sigma %.1e), gyro prior max %.4f deg/frame, accumulated %.3f deg; IMU scale valid %d "
      "(excitation %.3f m/s^2), dropped %ld, warning '%s'\n",
      frames.size(), frames.back() - frames[0], t_grav, st.gravity_from_still,
      st.gyro_bias_radps.x(), st.gyro_bias_radps.y(), st.gyro_bias_radps.z(),
      st.gyro_bias_sigma_radps, max_prior_deg, drift_deg, st.imu_scale.valid,
      st.imu_scale.excitation_mps2, st.buffer.dropped(), st.warning.c_str());
  EXPECT_TRUE(st.gravity_known);
  EXPECT_TRUE(st.gravity_from_still);
  EXPECT_LT(t_grav, 1.1);
  // Ground truth: < 0.2 deg over the whole sequence. The rotors shake the gyro (0.08 rad/s
  // rms at 200 Hz): ~0.07 deg of noise per 50 ms frame and ~0.6 deg (1 sigma) of angle random
  // walk over 3.9 s, so these bounds are what a correct bias allows, not zero.
  EXPECT_LT(max_prior_deg, 0.2);
  EXPECT_LT(drift_deg, 0.6);
  EXPECT_FALSE(st.imu_scale.valid);  // standing still: no scale information
  EXPECT_LT(st.imu_scale.excitation_mps2, 0.15);
  EXPECT_EQ(st.buffer.dropped(), 0);
  EXPECT_TRUE(st.warning.empty()) << st.warning;
  // odom z is up: the camera looks roughly horizontally (EuRoC cam0 faces forward).
  const Eigen::Vector3d fwd_odom = st.R_odom_vis * Eigen::Vector3d::UnitZ();
  EXPECT_LT(std::abs(fwd_odom.z()), 0.5);
}

}  // namespace
}  // namespace twv
