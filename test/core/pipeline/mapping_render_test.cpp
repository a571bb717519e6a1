// The depth filter alone on rendered images through the real edge detector, fed the true
// motion: isolates mapping errors from tracking errors. The inverse depths must become
// metric (the motion is metric) and consistent with their sigmas.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <vector>

#include "render_scene.h"
#include "thin_wire_vo/core/edges/edge_detector.h"
#include "thin_wire_vo/core/mapping/depth_mapper.h"
#include "thin_wire_vo/core/tracking/tracker.h"

namespace twv {
namespace {

using namespace test;  // rendered corridor walk: Corridor, render, smallCamera, walkPose, kDt

struct DepthStats {
  int n = 0;
  double ratio_p10 = NAN, ratio_p50 = NAN, ratio_p90 = NAN;  // rho_est * z_true
  double z_p50 = NAN;                                        // |rho - rho_true| / sigma
};

double pct(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * v.size()));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

DepthStats depthStats(const VoFrame& f, const Corridor& sc, const CameraModel& cam,
                      const Eigen::Isometry3d& T_world_cam, int min_matches) {
  std::vector<double> ratio, z;
  for (const EdgePoint& p : f.edges.points) {
    if (p.filtered || !std::isfinite(p.inv_depth) || p.matches < min_matches) continue;
    const Eigen::Vector2d xn = cam.pixelToNormalized(p.pos_undist_px.cast<double>());
    const Eigen::Vector3d d = T_world_cam.linear() * Eigen::Vector3d(xn.x(), xn.y(), 1.0);
    const double depth = sc.hit(T_world_cam.translation(), d);
    if (!(depth < 1e3)) continue;
    ratio.push_back(p.inv_depth * depth);
    z.push_back(std::abs(p.inv_depth - 1.0 / depth) / p.inv_depth_sigma);
  }
  DepthStats s;
  s.n = static_cast<int>(ratio.size());
  s.ratio_p10 = pct(ratio, 0.1);
  s.ratio_p50 = pct(ratio, 0.5);
  s.ratio_p90 = pct(ratio, 0.9);
  s.z_p50 = pct(z, 0.5);
  return s;
}

// No distortion: the ideal image is the image.
void prepare(VoFrame* f) {
  for (EdgePoint& p : f->edges.points) p.pos_undist_px = p.pos_px;
  f->normalsFromGradient();
  f->buildIndex(4);
}

// Maps n frames with the true motion, each frame from the previous one (keyframe_every =
// 1) or from a keyframe renewed every keyframe_every frames; returns the stats of the last.
DepthStats runTrueMotion(int n, int keyframe_every, bool print) {
  Corridor sc;
  const CameraModel cam = smallCamera();
  EdgeDetector det{EdgeParams()};
  MappingParams mp;
  DepthMapper mapper(mp);
  VoFrame kf, cur;
  int kf_index = 0;
  DepthStats st;
  for (int k = 0; k < n; ++k) {
    const Eigen::Isometry3d T = walkPose(k * kDt);
    det.detect(render(sc, cam, T, 100 + k), cur.edges);
    prepare(&cur);
    if (k == 0) {
      mapper.initialize(mp.init_inv_depth, &cur);
    } else {
      MappingStats ms;
      mapper.update(kf, walkPose(k * kDt).inverse() * walkPose(kf_index * kDt), cam, &cur, &ms);
      st = depthStats(cur, sc, cam, T, 3);
      if (print)
        printf(
            "k=%2d matched %4d/%4d upd %4d incons %3d | m>=3 %4d rho*z p10 %.3f p50 %.3f p90 "
            "%.3f |err|/sigma p50 %.2f\n",
            k, ms.matched, ms.points, ms.updated, ms.inconsistent, st.n, st.ratio_p10, st.ratio_p50,
            st.ratio_p90, st.z_p50);
    }
    if (k == 0 || k - kf_index >= keyframe_every) {
      std::swap(kf, cur);
      kf_index = k;
    }
  }
  return st;
}

// The true-motion depths must be metric and their errors within their sigmas.
void expectMetric(const DepthStats& s, const char* what) {
  printf(
      "%s: %d points matched >= 3 times, rho*z p10 %.3f p50 %.3f p90 %.3f, |err|/sigma p50 %.2f\n",
      what, s.n, s.ratio_p10, s.ratio_p50, s.ratio_p90, s.z_p50);
  EXPECT_GT(s.n, 300);
  EXPECT_NEAR(s.ratio_p50, 1.0, 0.05);
  EXPECT_GT(s.ratio_p10, 0.8);
  EXPECT_LT(s.ratio_p90, 1.25);
  EXPECT_LT(s.z_p50, 1.5);
}

TEST(MappingOnRenderedWalk, TrueMotionFrameToFrameBecomesMetric) {
  expectMetric(runTrueMotion(45, 1, getenv("TWV_DEBUG") != nullptr), "frame-to-frame");
}

TEST(MappingOnRenderedWalk, TrueMotionKeyframesBecomesMetric) {
  expectMetric(runTrueMotion(45, 4, getenv("TWV_DEBUG") != nullptr), "keyframe every 4");
}

// Tracking + mapping loop (as the VO, frame-to-frame or with keyframes; no failure
// handling) started from the TRUE depth of frame 0 (init_mode 0), a constant prior (1) or
// the ground prior (2), optionally with the true rotation as a gyro-like prior
// (prior_weight, 1/rad^2). From true depth the loop must hold: the VO's errors then come
// from the depth initialisation.
struct LoopResult {
  double max_rot_err_deg = 0, max_pos_err_m = 0;
  double scaled_err_percent = 0;  // RMS position error after the best scale, % of path
};
LoopResult runLoop(int n, int keyframe_every, int init_mode, double prior_weight, bool print) {
  Corridor sc;
  const CameraModel cam = smallCamera();
  EdgeDetector det{EdgeParams()};
  MappingParams mp;
  DepthMapper mapper(mp);
  Tracker tracker{TrackingParams()};
  VoFrame kf, cur;
  Eigen::Isometry3d T_w_true_kf = walkPose(0);
  Eigen::Isometry3d T_w_kf = walkPose(0), T_kf_last = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  int kf_age = 0;
  double max_rot = 0, max_pos = 0;
  std::vector<Eigen::Vector3d> pe, pt;
  for (int k = 0; k < n; ++k) {
    const Eigen::Isometry3d T = walkPose(k * kDt);
    det.detect(render(sc, cam, T, 100 + k), cur.edges);
    prepare(&cur);
    if (k == 0) {
      if (init_mode == 0) {
        for (EdgePoint& p : cur.edges.points) {
          const Eigen::Vector2d xn = cam.pixelToNormalized(p.pos_undist_px.cast<double>());
          const Eigen::Vector3d d(xn.x(), xn.y(), 1.0);
          p.inv_depth = static_cast<float>(1.0 / sc.hit(T.translation(), T.linear() * d));
          p.inv_depth_sigma = 0.05f * p.inv_depth;
          p.matches = 3;
        }
        cur.has_depth = true;
      } else if (init_mode == 1) {
        mapper.initialize(0.25, &cur);
      } else {
        mapper.setGround(Eigen::Vector3d::UnitY(), 1.3);
        mapper.initializeGround(cam, 0.0, &cur);
      }
      std::swap(kf, cur);
      continue;
    }
    TrackingResult tr;
    const Eigen::Isometry3d T_kf_guess = T_kf_last * motion;
    RotationPrior rp;
    rp.R_prev_cur = (T_w_true_kf.inverse() * T).linear();
    rp.weight = prior_weight;
    Eigen::Isometry3d guess = T_kf_guess.inverse();
    if (rp.weight > 0) guess.linear() = rp.R_prev_cur.transpose();
    const bool ok = tracker.track(kf, cur, cam, guess, rp.weight > 0 ? &rp : nullptr, &tr);
    const Eigen::Isometry3d T_cur_kf = tr.T_cur_prev;
    MappingStats ms;
    if (init_mode == 2)
      mapper.setGround(T_w_kf.linear().transpose() * Eigen::Vector3d::UnitY(), 1.3);
    mapper.update(kf, T_cur_kf, cam, &cur, &ms);
    const Eigen::Isometry3d T_w_cur = T_w_kf * T_cur_kf.inverse();
    const Eigen::Isometry3d T_kf_cur = T_cur_kf.inverse();
    motion = T_kf_last.inverse() * T_kf_cur;  // last -> cur, in last's frame
    T_kf_last = T_kf_cur;
    const double rot =
        Eigen::AngleAxisd(T_w_cur.linear() * T.linear().transpose()).angle() * 180 / M_PI;
    const double pos = (T_w_cur.translation() - T.translation()).norm();
    max_rot = std::max(max_rot, rot);
    max_pos = std::max(max_pos, pos);
    pe.push_back(T_w_cur.translation() - walkPose(0).translation());
    pt.push_back(T.translation() - walkPose(0).translation());
    if (print) {
      const DepthStats st = depthStats(cur, sc, cam, T, 3);
      printf(
          "k=%2d ok %d inl %4d rms %.2f rot_err %.3f pos_err %.4f | map %4d upd %4d m>=3 %4d "
          "rho*z p10 %.3f p50 %.3f p90 %.3f\n",
          k, ok, tr.inliers, tr.rms_px, rot, pos, ms.matched, ms.updated, st.n, st.ratio_p10,
          st.ratio_p50, st.ratio_p90);
    }
    if (++kf_age >= keyframe_every) {
      std::swap(kf, cur);
      T_w_kf = T_w_cur;
      T_w_true_kf = T;
      // motion stays "last -> cur" (cur is now the keyframe, at identity)
      T_kf_last = Eigen::Isometry3d::Identity();
      kf_age = 0;
    }
  }
  LoopResult res;
  res.max_rot_err_deg = max_rot;
  res.max_pos_err_m = max_pos;
  res.scaled_err_percent = test::scaledPositionErrorPercent(pe, pt);
  return res;
}

// Diagnostic (not a target): the same loop from a constant or a ground-plane depth prior,
// with and without a gyro-like rotation prior. Measured (75 frames, 2.5 m), frame-to-frame:
// constant prior 15.5 deg / 21.7 % scaled position error, ground prior (sigma 0.5) 13.0 deg /
// 19.5 % (keyframes every 4 without a prior diverge: this loop has no failure handling);
// with the true rotation at 1e6/rad^2 all 1.1-1.6 deg / 2.8-4.5 %, at 1e8 0.02-0.04 deg /
// 1.5-2.1 %: a wrong initial structure is not forgotten, the rotation prior helps most.
TEST(MappingOnRenderedWalk, DISABLED_TrackedFromPriorDepth) {
  const bool print = getenv("TWV_DEBUG") != nullptr;
  for (double w : {0.0, 1e6, 1e8})
    for (int mode : {1, 2})
      for (int kfe : {1, 4}) {
        const LoopResult r = runLoop(75, kfe, mode, w, print);
        printf(
            "init %s, keyframe every %d, rotation prior %.0e: max rotation error %.3f deg, "
            "scaled position error %.2f %% of path\n",
            mode == 1 ? "constant" : "ground", kfe, w, r.max_rot_err_deg, r.scaled_err_percent);
      }
}

TEST(MappingOnRenderedWalk, TrackedFromTrueDepthHolds) {
  const bool print = getenv("TWV_DEBUG") != nullptr;
  // Frame-to-frame without a prior, and keyframes every 4 frames with a gyro-like prior.
  const LoopResult a = runLoop(75, 1, 0, 0.0, print);
  const LoopResult b = runLoop(75, 4, 0, 1e6, print);
  printf(
      "from true depth, 75 frames (2.5 m): frame-to-frame %.3f deg %.3f m (%.2f %%), "
      "keyframes + rotation prior %.3f deg %.3f m (%.2f %%)\n",
      a.max_rot_err_deg, a.max_pos_err_m, a.scaled_err_percent, b.max_rot_err_deg, b.max_pos_err_m,
      b.scaled_err_percent);
  EXPECT_LT(a.max_rot_err_deg, 0.5);
  EXPECT_LT(a.max_pos_err_m, 0.05);
  EXPECT_LT(b.max_rot_err_deg, 0.5);
  EXPECT_LT(b.max_pos_err_m, 0.05);
}

}  // namespace
}  // namespace twv
