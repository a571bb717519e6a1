// ImuBuffer: hygiene (order, duplicates, NaN/Inf, saturation, bounds) and preintegration
// against analytic motion.
#include "thin_wire_vo/core/imu/imu_buffer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "thin_wire_vo/core/common/lie.h"

namespace twv {
namespace {

constexpr double kRate = 200.0;  // Hz

ImuSample sample(double t, const Eigen::Vector3d& w, const Eigen::Vector3d& f) {
  ImuSample s;
  s.t = t;
  s.gyro = w;
  s.accel = f;
  return s;
}

// Fills [t0, t1] at kRate with gyro(t), accel(t).
template <class G, class A>
void fill(ImuBuffer* b, double t0, double t1, G gyro, A accel) {
  const int n = static_cast<int>(std::round((t1 - t0) * kRate));
  for (int i = 0; i <= n; ++i) {
    const double t = t0 + i / kRate;
    b->insert(sample(t, gyro(t), accel(t)));
  }
}

// Angle of A^T B via the quaternion (acos of the trace loses precision below ~1e-8 rad).
double angleBetween(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  const Eigen::Quaterniond q(A.transpose() * B);
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
}

TEST(ImuBuffer, ConstantRateRotationIsExact) {
  ImuBuffer b;
  const Eigen::Vector3d w(0.3, -1.2, 2.0);  // rad/s
  fill(
      &b, 0.0, 2.0, [&](double) { return w; }, [](double) { return Eigen::Vector3d(0, 0, 9.81); });
  // On sample stamps and between them (interpolated ends).
  for (double t0 : {0.1, 0.1234, 0.5017}) {
    for (double dt : {0.005, 0.0333, 0.25, 1.0}) {
      const ImuDelta d =
          b.integrateImuTime(t0, t0 + dt, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
      ASSERT_TRUE(d.valid()) << toString(d.status);
      EXPECT_NEAR(d.dt_s, dt, 1e-12);
      EXPECT_LT(angleBetween(d.dR, expSO3(w * dt)), 1e-9) << t0 << " " << dt;
      EXPECT_LT((d.meanRateImu() - w).norm(), 1e-7);
    }
  }
}

TEST(ImuBuffer, GyroBiasIsSubtracted) {
  ImuBuffer b;
  const Eigen::Vector3d w(0.0, 0.5, 0.0), bg(0.01, -0.02, 0.03);
  fill(
      &b, 0.0, 1.0, [&](double) { return Eigen::Vector3d(w + bg); },
      [](double) { return Eigen::Vector3d::Zero(); });
  const ImuDelta d = b.integrateImuTime(0.2, 0.7, bg, Eigen::Vector3d::Zero());
  ASSERT_TRUE(d.valid());
  EXPECT_LT(angleBetween(d.dR, expSO3(w * 0.5)), 1e-9);
}

TEST(ImuBuffer, ConstantAccelerationIsExact) {
  ImuBuffer b;
  const Eigen::Vector3d f(0.7, -0.2, 9.81 + 1.5);  // specific force, m/s^2
  fill(
      &b, 0.0, 2.0, [](double) { return Eigen::Vector3d::Zero(); }, [&](double) { return f; });
  for (double t0 : {0.0, 0.3141}) {
    const double T = 0.77;
    const ImuDelta d =
        b.integrateImuTime(t0, t0 + T, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    ASSERT_TRUE(d.valid());
    EXPECT_LT((d.dv - f * T).norm(), 1e-12);
    EXPECT_LT((d.dp - 0.5 * f * T * T).norm(), 1e-12);
    EXPECT_LT(angleBetween(d.dR, Eigen::Matrix3d::Identity()), 1e-12);
  }
}

// Rotating at a constant rate while accelerating uniformly in the world: the body sees a
// rotating specific force. With the interval on sample stamps the trapezoid is exact.
TEST(ImuBuffer, RotatingWithConstantWorldAcceleration) {
  ImuBuffer b;
  const Eigen::Vector3d w(0.0, 0.0, 1.5);    // rad/s
  const Eigen::Vector3d a_w(1.0, 0.5, 0.0);  // m/s^2 world acceleration
  const Eigen::Vector3d g_w(0.0, 0.0, -9.81);
  auto R_w_imu = [&](double t) { return expSO3(w * t); };  // R_w_imu(0) = I
  fill(
      &b, 0.0, 2.0, [&](double) { return w; },
      [&](double t) { return Eigen::Vector3d(R_w_imu(t).transpose() * (a_w - g_w)); });
  const double t0 = 0.5, T = 0.6;
  const ImuDelta d =
      b.integrateImuTime(t0, t0 + T, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  ASSERT_TRUE(d.valid());
  // dv, dp in imu0 = R_w_imu(t0)^T * world integrals.
  const Eigen::Matrix3d R0t = R_w_imu(t0).transpose();
  EXPECT_LT((d.dv - R0t * (a_w - g_w) * T).norm(), 1e-9);
  EXPECT_LT((d.dp - R0t * 0.5 * (a_w - g_w) * T * T).norm(), 1e-9);
  // Off-stamp ends: the linear interpolation of a rotating vector costs O((w dt)^2).
  const ImuDelta e =
      b.integrateImuTime(0.5023, 1.1071, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  const double Te = 1.1071 - 0.5023;
  EXPECT_LT((e.dv - R_w_imu(0.5023).transpose() * (a_w - g_w) * Te).norm(), 1e-4);
}

// A rate that is linear in time around a fixed axis: linear interpolation at the image stamps
// and the trapezoid are both exact, so the angle equals the analytic integral.
TEST(ImuBuffer, InterpolationAtImageStamps) {
  ImuBuffer b;
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, -1).normalized();
  auto rate = [](double t) { return 0.4 + 1.3 * t; };  // rad/s
  fill(
      &b, 0.0, 2.0, [&](double t) { return Eigen::Vector3d(rate(t) * axis); },
      [](double) { return Eigen::Vector3d::Zero(); });
  auto angle = [](double t) { return 0.4 * t + 0.65 * t * t; };
  // Image stamps at ~30 Hz, not aligned with the 200 Hz samples.
  for (double tc = 0.0137; tc + 0.0333 < 2.0; tc += 0.0333) {
    const ImuDelta d =
        b.integrateImuTime(tc, tc + 0.0333, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    ASSERT_TRUE(d.valid());
    const double expected = angle(tc + 0.0333) - angle(tc);
    EXPECT_LT(angleBetween(d.dR, expSO3(expected * axis)), 1e-10) << tc;
  }
  ImuSample s;
  ASSERT_TRUE(b.interpolate(0.73217, &s));
  EXPECT_NEAR(s.gyro.dot(axis), rate(0.73217), 1e-12);
}

TEST(ImuBuffer, ConstantTimeOffset) {
  ImuParams p;
  p.time_offset_s = 0.0371;  // IMU clock ahead of the camera clock
  ImuBuffer b(p);
  auto rate = [](double t) { return Eigen::Vector3d(0.0, 2.0 * std::sin(3.0 * t), 0.5); };
  fill(&b, 10.0, 12.0, rate, [](double) { return Eigen::Vector3d::Zero(); });
  const double tc0 = 10.5, tc1 = 10.55;  // camera stamps
  const ImuDelta via_cam = b.integrate(tc0, tc1);
  const ImuDelta via_imu = b.integrateImuTime(tc0 + p.time_offset_s, tc1 + p.time_offset_s,
                                              Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  ASSERT_TRUE(via_cam.valid());
  EXPECT_NEAR(via_cam.t0_imu, tc0 + 0.0371, 1e-12);
  EXPECT_LT(angleBetween(via_cam.dR, via_imu.dR), 1e-15);
  // Ignoring the offset would give a visibly different rotation.
  const ImuDelta wrong =
      b.integrateImuTime(tc0, tc1, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  EXPECT_GT(angleBetween(via_cam.dR, wrong.dR), 1e-3);
}

TEST(ImuBuffer, OutOfOrderAndDuplicatesGiveTheSameResult) {
  std::vector<ImuSample> v;
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 0.3);
  for (int i = 0; i <= 400; ++i) {
    const double t = 5.0 + i / kRate;
    v.push_back(sample(t, Eigen::Vector3d(n(rng), n(rng), n(rng)),
                       Eigen::Vector3d(n(rng), n(rng), 9.8 + n(rng))));
  }
  ImuBuffer ordered, shuffled;
  for (const auto& s : v) ordered.insert(s);
  std::vector<ImuSample> w = v;
  // Duplicates: same stamp (and a stamp within the tolerance) with different values.
  for (int i = 0; i < 400; i += 7) {
    ImuSample d = v[i];
    d.gyro *= 5.0;
    w.push_back(d);
    d.t += 1e-7;
    w.push_back(d);
  }
  std::shuffle(w.begin(), w.end(), rng);
  // The first sample must be the original when its duplicate comes first: keep originals
  // first among equal stamps by inserting them before the shuffled copy.
  for (const auto& s : v) shuffled.insert(s);
  for (const auto& s : w) EXPECT_NE(shuffled.insert(s), ImuBuffer::Insert::kAdded);
  EXPECT_EQ(shuffled.size(), v.size());
  EXPECT_EQ(shuffled.stats().dropped_duplicate, static_cast<long>(w.size()));

  // Genuinely out of order: insert the original samples shuffled into an empty buffer.
  ImuBuffer b3;
  std::vector<ImuSample> u = v;
  std::shuffle(u.begin(), u.end(), rng);
  for (const auto& s : u) EXPECT_EQ(b3.insert(s), ImuBuffer::Insert::kAdded);
  EXPECT_GT(b3.stats().out_of_order, 100);
  ASSERT_EQ(b3.size(), v.size());
  for (size_t i = 1; i < b3.size(); ++i) EXPECT_LT(b3.samples()[i - 1].s.t, b3.samples()[i].s.t);
  const ImuDelta a =
      ordered.integrateImuTime(5.1, 6.7, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  const ImuDelta c =
      b3.integrateImuTime(5.1, 6.7, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  ASSERT_TRUE(a.valid() && c.valid());
  EXPECT_LT(angleBetween(a.dR, c.dR), 1e-15);
  EXPECT_LT((a.dv - c.dv).norm(), 1e-15);
}

TEST(ImuBuffer, NonFiniteSamplesAreDroppedAndCounted) {
  ImuBuffer b;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  int bad = 0;
  for (int i = 0; i <= 200; ++i) {
    const double t = i / kRate;
    ImuSample s = sample(t, Eigen::Vector3d(0, 0, 1.0), Eigen::Vector3d(0, 0, 9.81));
    if (i % 10 == 3) s.gyro.x() = nan, ++bad;
    if (i % 10 == 6) s.accel.z() = -inf, ++bad;
    if (i == 50) s.t = nan, ++bad;
    EXPECT_EQ(b.insert(s) == ImuBuffer::Insert::kNonFinite, i % 10 == 3 || i % 10 == 6 || i == 50);
  }
  EXPECT_EQ(b.stats().dropped_nonfinite, bad);
  EXPECT_EQ(b.size(), static_cast<size_t>(201 - bad));
  for (const auto& s : b.samples()) EXPECT_TRUE(s.s.gyro.allFinite() && s.s.accel.allFinite());
  const ImuDelta d = b.integrateImuTime(0.1, 0.9, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  ASSERT_TRUE(d.valid());
  EXPECT_LT(angleBetween(d.dR, expSO3(Eigen::Vector3d(0, 0, 0.8))), 1e-12);
}

TEST(ImuBuffer, GapMakesTheIntervalInvalid) {
  ImuBuffer b;
  auto w = [](double) { return Eigen::Vector3d(0, 1.0, 0); };
  auto f = [](double) { return Eigen::Vector3d(0, 0, 9.81); };
  fill(&b, 0.0, 1.0, w, f);
  fill(&b, 1.5, 3.0, w, f);  // 0.5 s without samples
  const ImuDelta across = b.integrate(0.95, 1.55);
  EXPECT_EQ(across.status, ImuDeltaStatus::kGap);
  EXPECT_FALSE(across.valid());
  EXPECT_NEAR(across.max_gap_s, 0.5, 1e-9);
  // Both ends inside the gap, and a frame interval entirely inside it.
  EXPECT_EQ(b.integrate(1.1, 1.14).status, ImuDeltaStatus::kGap);
  ImuSample s;
  EXPECT_FALSE(b.interpolate(1.2, &s));
  // Intervals on either side are fine.
  EXPECT_TRUE(b.integrate(0.5, 0.95).valid());
  EXPECT_TRUE(b.integrate(1.5, 2.9).valid());
  // Before the data and after the newest sample.
  EXPECT_EQ(b.integrate(-1.0, 0.5).status, ImuDeltaStatus::kNoData);
  EXPECT_EQ(b.integrate(2.9, 3.5).status, ImuDeltaStatus::kPending);
  EXPECT_EQ(b.integrate(2.0, 1.0).status, ImuDeltaStatus::kBadInterval);
  EXPECT_EQ(ImuBuffer().integrate(0.0, 1.0).status, ImuDeltaStatus::kNoData);
  // Within max_extrapolation_s of the newest sample the last value is held.
  EXPECT_TRUE(b.integrate(2.9, 3.01).valid());
}

TEST(ImuBuffer, SaturationIsFlaggedAndCounted) {
  ImuParams p;
  p.accel_saturation_mps2 = 78.4;  // 8 g sensor
  ImuBuffer b(p);
  for (int i = 0; i <= 400; ++i) {
    const double t = i / kRate;
    Eigen::Vector3d f(0.1 * std::sin(7 * t), 0.2 * std::cos(5 * t), 9.81 + 0.3 * std::sin(11 * t));
    if (i >= 100 && i < 105) f.z() = 80.0;  // over the configured limit
    if (i >= 200 && i < 210) f.x() = 39.2;  // clipped plateau of a 4 g range
    Eigen::Vector3d w(0.01 * std::sin(3 * t), 0.0, 0.0);
    if (i >= 300 && i < 304) w.y() = 50.0;  // gyro over the limit
    b.insert(sample(t, w, f));
  }
  EXPECT_EQ(b.stats().accel_saturated, 15);
  EXPECT_EQ(b.stats().gyro_saturated, 4);
  const ImuDelta d = b.integrateImuTime(0.9, 1.1, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  EXPECT_EQ(d.accel_saturated, 10);
  EXPECT_EQ(d.gyro_saturated, 0);
  const ImuDelta clean =
      b.integrateImuTime(1.1, 1.4, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  EXPECT_EQ(clean.accel_saturated + clean.gyro_saturated, 0);
  // A plateau below the clipping magnitude (gravity on a quantised sensor) is not clipping.
  ImuBuffer q(p);
  for (int i = 0; i < 50; ++i)
    q.insert(sample(i / kRate, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81)));
  EXPECT_EQ(q.stats().accel_saturated, 0);
}

TEST(ImuBuffer, MemoryIsBounded) {
  ImuParams p;
  p.buffer_duration_s = 5.0;
  ImuBuffer b(p);
  fill(
      &b, 0.0, 100.0, [](double) { return Eigen::Vector3d::Zero(); },
      [](double) { return Eigen::Vector3d::Zero(); });
  EXPECT_LE(b.size(), static_cast<size_t>(5.0 * kRate + 2));
  EXPECT_GE(b.oldestImu(), 100.0 - 5.0 - 1e-9);
  // Samples older than the window are refused.
  EXPECT_EQ(b.insert(sample(10.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero())),
            ImuBuffer::Insert::kTooOld);
  p.buffer_max_samples = 100;
  ImuBuffer c(p);
  fill(
      &c, 0.0, 10.0, [](double) { return Eigen::Vector3d::Zero(); },
      [](double) { return Eigen::Vector3d::Zero(); });
  EXPECT_EQ(c.size(), 100u);
}

TEST(ImuBuffer, ClockJumpBackwardsResetsTheBuffer) {
  ImuParams p;
  p.buffer_duration_s = 5.0;
  ImuBuffer b(p);
  fill(
      &b, 100.0, 110.0, [](double) { return Eigen::Vector3d::Zero(); },
      [](double) { return Eigen::Vector3d::Zero(); });
  fill(
      &b, 0.0, 2.0, [](double) { return Eigen::Vector3d(0, 0, 1); },
      [](double) { return Eigen::Vector3d::Zero(); });
  EXPECT_EQ(b.stats().clock_resets, 1);
  EXPECT_LT(b.newestImu(), 3.0);
  EXPECT_TRUE(b.integrate(1.0, 1.5).valid());
}

TEST(ImuBuffer, ComposeEqualsDirectIntegration) {
  ImuBuffer b;
  fill(
      &b, 0.0, 2.0,
      [](double t) { return Eigen::Vector3d(std::sin(2 * t), 0.5 * std::cos(3 * t), 0.3); },
      [](double t) { return Eigen::Vector3d(std::cos(t), 0.2, 9.81 + std::sin(9 * t)); });
  const Eigen::Vector3d bg(0.01, 0.0, -0.02), ba(0.05, -0.1, 0.02);
  const ImuDelta ab = b.integrateImuTime(0.2, 0.73, bg, ba);
  const ImuDelta bc = b.integrateImuTime(0.73, 1.4, bg, ba);
  const ImuDelta ac = b.integrateImuTime(0.2, 1.4, bg, ba);
  const ImuDelta c = compose(ab, bc);
  ASSERT_TRUE(c.valid());
  EXPECT_LT(angleBetween(c.dR, ac.dR), 1e-12);
  EXPECT_LT((c.dv - ac.dv).norm(), 1e-12);
  EXPECT_LT((c.dp - ac.dp).norm(), 1e-12);
  EXPECT_LT((c.J_v_ba - ac.J_v_ba).norm(), 1e-12);
  EXPECT_LT((c.J_p_ba - ac.J_p_ba).norm(), 1e-12);
  EXPECT_LT((c.J_R_bg - ac.J_R_bg).norm(), 1e-9);
}

TEST(ImuBuffer, BiasJacobians) {
  ImuBuffer b;
  fill(
      &b, 0.0, 2.0, [](double t) { return Eigen::Vector3d(0.8 * std::sin(2 * t), 0.5, -0.4 * t); },
      [](double t) { return Eigen::Vector3d(std::cos(t), 0.2, 9.81 + std::sin(9 * t)); });
  const Eigen::Vector3d z = Eigen::Vector3d::Zero();
  const Eigen::Vector3d dba(0.1, -0.2, 0.05), dbg(0.002, -0.001, 0.003);
  const ImuDelta d0 = b.integrateImuTime(0.3, 1.3, z, z);
  const ImuDelta da = b.integrateImuTime(0.3, 1.3, z, dba);
  EXPECT_LT((da.dv - (d0.dv + d0.J_v_ba * dba)).norm(), 1e-12);  // exactly linear
  EXPECT_LT((da.dp - (d0.dp + d0.J_p_ba * dba)).norm(), 1e-12);
  const ImuDelta dg = b.integrateImuTime(0.3, 1.3, dbg, z);
  const Eigen::Matrix3d predicted = d0.dR * expSO3(d0.J_R_bg * dbg);
  const double err = angleBetween(dg.dR, predicted);
  const double effect = angleBetween(dg.dR, d0.dR);
  EXPECT_GT(effect, 3e-3);
  EXPECT_LT(err, 0.01 * effect);  // first order: error is second order in the bias change
}

TEST(ImuBuffer, ParsePose) {
  Eigen::Isometry3d T;
  std::string err;
  ASSERT_TRUE(parsePose("", &T, &err));
  EXPECT_TRUE(T.isApprox(Eigen::Isometry3d::Identity()));
  ASSERT_TRUE(parsePose("0.1 -0.2 0.3 0 0 0.70710678 0.70710678", &T, &err)) << err;
  EXPECT_NEAR(T.translation().y(), -0.2, 1e-12);
  EXPECT_NEAR(rotationAngle(T.linear()), M_PI / 2, 1e-6);
  EXPECT_FALSE(parsePose("1 2 3", &T, &err));
  EXPECT_FALSE(err.empty());
  EXPECT_FALSE(parsePose("0 0 0 0 0 0 2", &T, &err));
  EXPECT_FALSE(parsePose("0 0 0 0 0 0 1 5", &T, &err));
  EXPECT_FALSE(parsePose("0 0 x 0 0 0 1", &T, &err));
}

}  // namespace
}  // namespace twv
