// Tracking on edges from the real detector (rendered images) with ray-cast true depth:
// isolates the tracker + detector accuracy from the depth filter.
#include <gtest/gtest.h>

#include <cstdio>

#include "render_scene.h"
#include "thin_wire_vo/core/edges/edge_detector.h"
#include "thin_wire_vo/core/tracking/tracker.h"

namespace twv {
namespace {
// Supersampling of the rendered images: with 2x2 samples the rendered edge positions are
// aliased by up to ~0.1 px (axis-aligned texture edges all share one sub-pixel phase),
// which alone biases the motion by more than the tolerance; 6x6 renders edges accurate to
// a few hundredths of a pixel so that the test measures the detector + tracker.
constexpr int kSupersampling = 6;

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
  for (int warm = 0; warm < 5; ++warm)
    detect(det, test::render(sc, cam, test::walkPose(0.3), 1), &a);
  double worst_rot = 0, worst_dir = 0;
  for (int k = 10; k < 40; k += 3) {
    const Eigen::Isometry3d Ta = test::walkPose(k / 30.0), Tb = test::walkPose((k + 1) / 30.0);
    detect(det, test::render(sc, cam, Ta, 2 * k, kSupersampling), &a);
    for (EdgePoint& p : a.edges.points) {
      const Eigen::Vector3d d =
          Ta.linear() *
          Eigen::Vector3d((p.pos_px.x() - cam.cx) / cam.fx, (p.pos_px.y() - cam.cy) / cam.fy, 1.0);
      p.inv_depth = 1.0 / sc.hit(Ta.translation(), d);
      p.inv_depth_sigma = 0.01f;
    }
    a.has_depth = true;
    detect(det, test::render(sc, cam, Tb, 2 * k + 1, kSupersampling), &b);
    const Eigen::Isometry3d T_true = Tb.inverse() * Ta;  // T_cur_prev
    Tracker tr;
    TrackingResult r;
    ASSERT_TRUE(tr.track(a, b, cam, Eigen::Isometry3d::Identity(), nullptr, &r)) << r.failure;
    const double rot =
        Eigen::AngleAxisd(r.T_cur_prev.linear() * T_true.linear().transpose()).angle() * 180 / M_PI;
    const double dir =
        std::acos(std::min(
            1.0, r.T_cur_prev.translation().normalized().dot(T_true.translation().normalized()))) *
        180 / M_PI;
    printf(
        "k=%d pts %zu used %d inl %d rms %.3f rot err %.4f deg, dir err %.2f deg, |t| %.4f vs "
        "%.4f\n",
        k, a.edges.points.size(), r.used_points, r.inliers, r.rms_px, rot, dir,
        r.T_cur_prev.translation().norm(), T_true.translation().norm());
    worst_rot = std::max(worst_rot, rot);
    worst_dir = std::max(worst_dir, dir);
  }
  EXPECT_LT(worst_rot, 0.05);
  EXPECT_LT(worst_dir, 3.0);
}

}  // namespace
}  // namespace twv
