// Tracking on edges from the real detector (rendered images) with ray-cast true depth:
// isolates the tracker + detector accuracy from the depth filter.
#include <gtest/gtest.h>

#include <cstdio>

#include "render_scene.h"
#include "thin_wire_vo/core/edges/edge_detector.h"
#include "thin_wire_vo/core/tracking/tracker.h"

namespace twv {
namespace {

void detect(EdgeDetector& det, const cv::Mat& img, VoFrame* f) {
  det.detect(img, f->edges);
  for (EdgePoint& p : f->edges.points) p.pos_undist_px = p.pos_px;
  f->normalsFromGradient();
  f->buildIndex(3);
}

TEST(DetectorTracking, TrueDepthRecoversMotion) {
  test::Corridor sc;
  const CameraModel cam = test::smallCamera();
  EdgeDetector det;
  VoFrame a, b;
  for (int warm = 0; warm < 5; ++warm) detect(det, test::render(sc, cam, test::walkPose(0.3), 1), &a);
  double worst_rot = 0, worst_dir = 0;
  for (int k = 10; k < 40; k += 3) {
    const Eigen::Isometry3d Ta = test::walkPose(k / 30.0), Tb = test::walkPose((k + 1) / 30.0);
    detect(det, test::render(sc, cam, Ta, 2 * k), &a);
    for (EdgePoint& p : a.edges.points) {
      const Eigen::Vector3d d = Ta.linear() * Eigen::Vector3d((p.pos_px.x() - cam.cx) / cam.fx,
                                                             (p.pos_px.y() - cam.cy) / cam.fy, 1.0);
      p.inv_depth = 1.0 / sc.hit(Ta.translation(), d);
      p.inv_depth_sigma = 0.01f;
    }
    a.has_depth = true;
    detect(det, test::render(sc, cam, Tb, 2 * k + 1), &b);
    const Eigen::Isometry3d T_true = Tb.inverse() * Ta;  // T_cur_prev
    TrackingParams tp;
    if (getenv("TP_IT")) tp.fine_iterations = atoi(getenv("TP_IT"));
    if (getenv("TP_N")) tp.max_points = atoi(getenv("TP_N"));
    if (getenv("TP_H")) tp.huber_px = atof(getenv("TP_H"));
    if (getenv("TP_R")) tp.search_range_px = atof(getenv("TP_R"));
    Tracker tr(tp);
    TrackingResult r;
    ASSERT_TRUE(tr.track(a, b, cam, getenv("TP_TRUE") ? T_true : Eigen::Isometry3d::Identity(), nullptr, &r)) << r.failure;
    const double rot = Eigen::AngleAxisd(r.T_cur_prev.linear() * T_true.linear().transpose()).angle() * 180 / M_PI;
    const double dir = std::acos(std::min(1.0, r.T_cur_prev.translation().normalized().dot(
                           T_true.translation().normalized()))) * 180 / M_PI;
    printf("k=%d pts %zu used %d inl %d rms %.3f rot err %.4f deg, dir err %.2f deg, |t| %.4f vs %.4f\n", k,
           a.edges.points.size(), r.used_points, r.inliers, r.rms_px, rot, dir,
           r.T_cur_prev.translation().norm(), T_true.translation().norm());
    worst_rot = std::max(worst_rot, rot);
    worst_dir = std::max(worst_dir, dir);
  }
  EXPECT_LT(worst_rot, 0.05);
  EXPECT_LT(worst_dir, 3.0);
}

}  // namespace
}  // namespace twv
namespace twv {
namespace {
float m_x(const VoFrame& f, int j) { return f.edges.points[j].pos_px.x(); }
float m_y(const VoFrame& f, int j) { return f.edges.points[j].pos_px.y(); }
TEST(DetectorTracking, DebugResiduals) {
  test::Corridor sc;
  const CameraModel cam = test::smallCamera();
  EdgeDetector det;
  VoFrame a, b;
  for (int warm = 0; warm < 5; ++warm) detect(det, test::render(sc, cam, test::walkPose(0.3), 1), &a);
  for (int k = 28; k < 35; k += 6) {
    const Eigen::Isometry3d Ta = test::walkPose(k / 30.0), Tb = test::walkPose((k + 1) / 30.0);
    detect(det, test::render(sc, cam, Ta, 2 * k), &a);
    for (EdgePoint& p : a.edges.points) {
      const Eigen::Vector3d d = Ta.linear() * Eigen::Vector3d((p.pos_px.x() - cam.cx) / cam.fx,
                                                             (p.pos_px.y() - cam.cy) / cam.fy, 1.0);
      p.inv_depth = 1.0 / sc.hit(Ta.translation(), d);
      p.inv_depth_sigma = 0.01f;
    }
    a.has_depth = true;
    detect(det, test::render(sc, cam, Tb, 2 * k + 1), &b);
    const Eigen::Isometry3d T = Tb.inverse() * Ta;
    int dbg = 0; int dh[10] = {0}; int near_any=0, near_dir=0, near_ok=0; int hist[10] = {0}; int none = 0, n = 0; double sr = 0; int nin = 0;
    for (size_t i = 0; i < a.edges.points.size(); ++i) {
      const EdgePoint& p = a.edges.points[i];
      if (p.filtered) continue;
      Eigen::Vector3d X = Eigen::Vector3d((p.pos_px.x() - cam.cx) / cam.fx, (p.pos_px.y() - cam.cy) / cam.fy, 1.0) / p.inv_depth;
      Eigen::Vector3d Y = T * X;
      Eigen::Vector2d u(cam.fx * Y.x() / Y.z() + cam.cx, cam.fy * Y.y() / Y.z() + cam.cy);
      if (u.x() < 3 || u.y() < 3 || u.x() > cam.width - 4 || u.y() > cam.height - 4) continue;
      ++n;
      int id = searchAlongNormal(b, 0, u.x(), u.y(), a.normal[i], p.grad_norm, 4, 0.766f, 2.5f);
      if (id < 0) {
        ++none;
        // brute force nearest
        double best = 1e9; int bj = -1;
        for (size_t j = 0; j < b.edges.points.size(); ++j) {
          if (b.edges.points[j].filtered) continue;
          double dd = (b.edges.points[j].pos_px.cast<double>() - u).norm();
          if (dd < best) { best = dd; bj = j; }
        }
        dh[std::min(9, (int)(best / 0.5))]++;
        if (best < 0.5 && dbg++ < 6) {
          const int cid = b.index.at(0, m_x(b, bj), m_y(b, bj));
          printf("u %.2f %.2f m %.2f %.2f na %.2f %.2f nb %.2f %.2f ga %.1f gb %.1f cellm %d (bj %d) cellu %d\n", u.x(), u.y(),
                 b.edges.points[bj].pos_px.x(), b.edges.points[bj].pos_px.y(), a.normal[i].x(), a.normal[i].y(),
                 b.normal[bj].x(), b.normal[bj].y(), p.grad_norm, b.edges.points[bj].grad_norm, cid, bj, b.index.at(0, u.x(), u.y()));
          if (cid >= 0) printf("  cell owner %.2f %.2f g %.1f\n", b.edges.points[cid].pos_px.x(), b.edges.points[cid].pos_px.y(), b.edges.points[cid].grad_norm);
        }
        if (best < 1.5) {
          ++near_any;
          if (b.normal[bj].dot(a.normal[i]) > 0.766f) ++near_dir;
          float gr = b.edges.points[bj].grad_norm / p.grad_norm;
          if (b.normal[bj].dot(a.normal[i]) > 0.766f && gr < 2.5f && gr > 0.4f) ++near_ok;
        }
        continue;
      }
      const Eigen::Vector2f& m = b.edges.points[id].pos_px;
      double r = b.normal[id].x() * (u.x() - m.x()) + b.normal[id].y() * (u.y() - m.y());
      int bin = std::min(9, (int)(std::abs(r) / 0.25));
      hist[bin]++;
      if (std::abs(r) < 1) { sr += r; ++nin; }
    }
    printf("k=%d n=%d none=%d (near %d dir %d ok %d) mean_in=%.3f hist:", k, n, none, near_any, near_dir, near_ok, sr / nin);
    for (int h = 0; h < 10; ++h) printf(" %d", hist[h]);
    printf("\n misses nearest dist hist (0.5px):");
    for (int h = 0; h < 10; ++h) printf(" %d", dh[h]);
    printf("\n");
  }
}
}  // namespace
}  // namespace twv
