// Renderer self-checks: the analytic pixel coverage, the wire masks against an independent
// projection of wires.yaml through groundtruth.tum (files written and read back), and
// determinism (same seed -> identical bytes, any thread count; other seed -> different).
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core/utility.hpp>

#include "thin_wire_vo/core/synth/ground_truth.h"
#include "thin_wire_vo/core/synth/renderer.h"
#include "thin_wire_vo/core/synth/world.h"

using namespace twv;
using namespace twv::synth;

namespace {

std::string tmpPath(const std::string& name) {
  return std::string(TWV_BINARY_DIR) + "/test_synth_" + name;
}

// Open ground + sky with three free-hanging wires (no supports, nothing to occlude them):
// every wire pixel is visible, so the mask must equal the projected coverage exactly.
SceneConfig openScene() {
  SceneConfig c = builtinScene("street_head_wire", 4);
  c.name = "open_test";
  c.world.environment = "open";
  c.world.overhead_lines = 0;
  c.camera.width = 188;
  c.camera.height = 120;
  c.walk.duration_s = 14;
  c.wires.clear();
  const double diam[3] = {0.003, 0.012, 0.0015};
  const char* level[3] = {"head", "torso", "overhead"};
  const double height[3] = {1.8, 1.2, 3.0};
  for (int k = 0; k < 3; ++k) {
    WireSpec s;
    s.level = level[k];
    s.height_m = height[k];
    s.diameter_m = diam[k];
    s.along_m = 6.0 + 3.5 * k;
    s.angle_deg = 70 + 15 * k;
    s.sag_m = 0.3;
    s.left_anchor = s.right_anchor = "none";
    c.wires.push_back(s);
  }
  return c;
}

// Reference coverage by stratified jittered supersampling (48 x 48 samples per pixel): a
// sample is covered if it lies within w/2 of the projected centre polyline of a wire, with
// w = f d / Z at the nearest point (union over the segments of one wire, flat ends).
cv::Mat referenceCoverage(const CameraModel& cam, const TumPose& pose,
                          const std::vector<WireGroundTruth>& wires) {
  constexpr int kS = 48;
  cv::Mat cov(cam.height, cam.width, CV_32F, cv::Scalar(0));
  const Eigen::Matrix3d R_cw = pose.q.toRotationMatrix().transpose();
  uint32_t rng = 12345;
  auto jitter = [&rng]() {
    rng = rng * 1664525u + 1013904223u;
    return (rng >> 8) * (1.0 / 16777216.0);
  };
  for (const WireGroundTruth& w : wires) {
    struct Seg {
      Eigen::Vector2d a, b;
      double ia, ib;
    };
    std::vector<Seg> segs;
    for (size_t k = 0; k + 1 < w.points.size(); ++k) {
      const Eigen::Vector3d a = R_cw * (w.points[k] - pose.p),
                            b = R_cw * (w.points[k + 1] - pose.p);
      if (a.z() < 0.05 || b.z() < 0.05) continue;
      Seg s;
      cam.project(a, &s.a);
      cam.project(b, &s.b);
      s.ia = 1 / a.z();
      s.ib = 1 / b.z();
      segs.push_back(s);
    }
    // Candidate segments per pixel.
    std::vector<std::vector<int>> cand(cam.width * cam.height);
    for (size_t k = 0; k < segs.size(); ++k) {
      const Seg& s = segs[k];
      const double m = 0.5 * cam.fx * w.diameter_m * std::max(s.ia, s.ib) + 1.0;
      const int u0 = std::max(0, static_cast<int>(std::floor(std::min(s.a.x(), s.b.x()) - m)));
      const int u1 =
          std::min(cam.width - 1, static_cast<int>(std::ceil(std::max(s.a.x(), s.b.x()) + m)));
      const int v0 = std::max(0, static_cast<int>(std::floor(std::min(s.a.y(), s.b.y()) - m)));
      const int v1 =
          std::min(cam.height - 1, static_cast<int>(std::ceil(std::max(s.a.y(), s.b.y()) + m)));
      for (int v = v0; v <= v1; ++v)
        for (int u = u0; u <= u1; ++u) cand[v * cam.width + u].push_back(static_cast<int>(k));
    }
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const auto& c = cand[v * cam.width + u];
        if (c.empty()) continue;
        int hits = 0;
        for (int sy = 0; sy < kS; ++sy)
          for (int sx = 0; sx < kS; ++sx) {
            const Eigen::Vector2d q(u - 0.5 + (sx + jitter()) / kS, v - 0.5 + (sy + jitter()) / kS);
            for (int k : c) {
              const Seg& s = segs[k];
              const Eigen::Vector2d e = s.b - s.a;
              const double t_raw = (q - s.a).dot(e) / e.squaredNorm();
              // Flat cut at the two ends of the wire, round joints inside.
              if ((k == 0 && t_raw < 0) || (k + 1 == static_cast<int>(segs.size()) && t_raw > 1))
                continue;
              const double t = std::clamp(t_raw, 0.0, 1.0);
              const double wpx = cam.fx * w.diameter_m * (s.ia + t * (s.ib - s.ia));
              if ((q - (s.a + t * e)).squaredNorm() <= 0.25 * wpx * wpx) {
                ++hits;
                break;
              }
            }
          }
        float& o = cov.at<float>(v, u);
        o = 1 - (1 - o) * (1 - hits / float(kS * kS));
      }
  }
  return cov;
}

}  // namespace

TEST(SynthRender, BandCoverageMatchesSupersampling) {
  for (double ang : {0.0, 0.2, 0.7854, 1.1, 1.5708, 2.6}) {
    const float nx = static_cast<float>(std::cos(ang)), ny = static_cast<float>(std::sin(ang));
    for (float w : {0.05f, 0.3f, 1.0f, 2.7f}) {
      for (float d : {-1.7f, -0.6f, -0.2f, 0.f, 0.33f, 0.9f, 1.4f}) {
        int hits = 0;
        const int n = 200;
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < n; ++j) {
            const float x = -0.5f + (i + 0.5f) / n, y = -0.5f + (j + 0.5f) / n;
            hits += std::fabs(nx * x + ny * y + d) <= 0.5f * w;
          }
        EXPECT_NEAR(bandCoverage(d, w, nx, ny), hits / float(n * n), 0.006)
            << "angle " << ang << " w " << w << " d " << d;
      }
    }
  }
  EXPECT_NEAR(bandCoverage(0.f, 0.1f, 1.f, 0.f), 0.1f, 1e-6);  // a 0.1 px wire covers 10 %
}

TEST(SynthRender, MasksAgreeWithProjectedWiresThroughGroundTruthFiles) {
  const SceneConfig c = openScene();
  const World world = buildWorld(c);
  ASSERT_EQ(world.wires.size(), 3u);
  Renderer r(world);
  const CameraModel cam = r.camera();
  // Write the ground truth, read it back, and check the masks against it.
  std::vector<WireGroundTruth> gt_in;
  for (const auto& w : world.wires) gt_in.push_back(w.gt);
  ASSERT_TRUE(writeWiresYaml(tmpPath("mask_wires.yaml"), gt_in));
  std::vector<RenderedFrame> frames;
  std::vector<TumPose> poses;
  for (int i = 0; i < world.frames; i += 40) {
    frames.emplace_back();
    r.render(i, &frames.back());
    TumPose p;
    p.t = frames.back().stamp_ns * 1e-9;
    p.p = frames.back().state.p_world_cam;
    p.q = Eigen::Quaterniond(frames.back().state.R_world_cam);
    poses.push_back(p);
  }
  ASSERT_TRUE(writeTum(tmpPath("mask_gt.tum"), poses));
  std::vector<WireGroundTruth> wires;
  std::vector<TumPose> gt;
  std::string err;
  ASSERT_TRUE(readWiresYaml(tmpPath("mask_wires.yaml"), &wires, &err)) << err;
  ASSERT_TRUE(readTum(tmpPath("mask_gt.tum"), &gt, &err)) << err;
  int mask_px = 0, ref_mask_px = 0, mismatches = 0, borderline = 0;
  double max_cov_err = 0;
  for (const RenderedFrame& f : frames) {
    TumPose pose;
    ASSERT_TRUE(interpolatePose(gt, f.stamp_ns * 1e-9, &pose));
    const cv::Mat ref = referenceCoverage(cam, pose, wires);
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const float rc = ref.at<float>(v, u), mc = f.coverage.at<float>(v, u);
        max_cov_err = std::max(max_cov_err, static_cast<double>(std::fabs(rc - mc)));
        if (std::getenv("TWV_DEBUG") && std::fabs(rc - mc) > 0.03)
          std::printf("frame %d px %d,%d ref %.3f mine %.3f\n", f.index, u, v, rc, mc);
        const bool m = f.mask.at<uint8_t>(v, u) == 255;
        mask_px += m;
        ref_mask_px += rc >= 0.25f;
        if (std::fabs(rc - 0.25f) < 0.02f) {
          ++borderline;  // supersampling resolution: either answer is right
          continue;
        }
        mismatches += m != (rc >= 0.25f);
      }
  }
  EXPECT_GT(mask_px, 200);  // the wires are really in the masks
  EXPECT_EQ(mismatches, 0);
  EXPECT_LE(std::abs(mask_px - ref_mask_px), borderline);
  EXPECT_LT(max_cov_err, 0.03);  // analytic coverage = supersampled coverage
}

TEST(SynthRender, MasksInAClutteredSceneLieOnTheProjectedWires) {
  SceneConfig c = builtinScene("alley_two_wires", 2);
  c.camera.width = 188;
  c.camera.height = 120;
  const World world = buildWorld(c);
  Renderer r(world);
  const CameraModel cam = r.camera();
  std::vector<WireGroundTruth> wires;
  for (const auto& w : world.wires) wires.push_back(w.gt);
  int mask_px = 0, off_wire = 0, expected = 0;
  RenderedFrame f;
  for (int i = 0; i < world.frames; i += 60) {
    r.render(i, &f);
    TumPose pose;
    pose.p = f.state.p_world_cam;
    pose.q = Eigen::Quaterniond(f.state.R_world_cam);
    const cv::Mat ref = referenceCoverage(cam, pose, wires);
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const bool m = f.mask.at<uint8_t>(v, u) == 255;
        mask_px += m;
        expected += ref.at<float>(v, u) >= 0.27f;
        off_wire += m && ref.at<float>(v, u) < 0.23f;  // occlusion may hide, never add
      }
  }
  EXPECT_GT(mask_px, 100);
  EXPECT_EQ(off_wire, 0);
  EXPECT_GT(mask_px, expected / 2);  // most of the wire is visible in an alley
}

TEST(SynthRender, DeterministicForSeedAndThreadCount) {
  SceneConfig c = builtinScene("street_head_wire", 5);
  c.camera.width = 160;
  c.camera.height = 100;
  const World w1 = buildWorld(c), w2 = buildWorld(c);
  RenderedFrame a, b;
  const int old_threads = cv::getNumThreads();
  cv::setNumThreads(1);
  Renderer(w1).render(200, &a);
  cv::setNumThreads(2);
  Renderer(w2).render(200, &b);
  cv::setNumThreads(old_threads);
  ASSERT_EQ(a.image.size(), b.image.size());
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.mask, b.mask, cv::NORM_INF), 0.0);
  SceneConfig d = builtinScene("street_head_wire", 6);
  d.camera.width = 160;
  d.camera.height = 100;
  const World w3 = buildWorld(d);
  RenderedFrame e;
  Renderer(w3).render(200, &e);
  EXPECT_GT(cv::norm(a.image, e.image, cv::NORM_L1) / a.image.total(), 5.0);
}

TEST(SynthRender, ImageStatisticsArePlausible) {
  SceneConfig c = builtinScene("street_head_wire", 1);
  c.camera.width = 188;
  c.camera.height = 120;
  const World w = buildWorld(c);
  Renderer r(w);
  RenderedFrame f;
  r.render(100, &f);
  cv::Scalar mean, sd;
  cv::meanStdDev(f.image, mean, sd);
  EXPECT_GT(mean[0], 60);
  EXPECT_LT(mean[0], 200);
  EXPECT_GT(sd[0], 15);  // not a flat image
  // Sensor noise: two renders of a still frame differ only by noise of the stated size.
  SceneConfig dim = builtinScene("dim_evening", 1);
  dim.camera.width = 188;
  dim.camera.height = 120;
  const World wd = buildWorld(dim);
  Renderer rd(wd);
  RenderedFrame g0, g1;
  rd.render(0, &g0);
  rd.render(1, &g1);  // still standing: same scene, new noise
  cv::Mat diff;
  cv::subtract(g0.image, g1.image, diff, cv::noArray(), CV_32F);
  cv::meanStdDev(diff, mean, sd);
  // Noise sigma per frame >= gain * read noise; the difference of two frames is sqrt(2) larger.
  EXPECT_GT(sd[0], std::sqrt(2.0) * dim.photo.gain * dim.photo.read_noise * 0.8);
  EXPECT_LT(std::fabs(mean[0]), 1.0);
}
