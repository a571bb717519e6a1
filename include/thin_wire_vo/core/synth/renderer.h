// Per-pixel ray casting of a synthetic World, plus analytic anti-aliased wires:
//  1. world ray per pixel (unnormalised, z_cam = 1, so the ray parameter is the z-depth),
//  2. ground plane, then every primitive inside its screen-space bound (clipped against the
//     near plane), depth-tested,
//  3. procedural shading (textures filtered by the pixel footprint, sun + sky light, haze),
//  4. wires: for each polyline segment the projected width w = f d / Z (1/Z interpolated
//     linearly on screen) and the exact box-filter coverage of each pixel by the band of
//     width w around the projected centre line, depth-tested against the scene; coverage
//     gives the wire mask (>= 0.25) before blur,
//  5. motion blur along each pixel's image motion over the exposure time,
//  6. auto-exposure drift/steps, vignetting, gamma, shot + read noise (gain), 8-bit.
// Deterministic for (World, frame index), independent of the number of threads.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/synth/world.h"

namespace twv::synth {

struct WireFrameStats {
  int id = 0;
  int visible_pixels = 0;  // pixels with visible coverage > 0
  int mask_pixels = 0;     // pixels with this wire's coverage >= 0.25
  float max_width_px = 0;  // projected diameter at the closest visible point, px
  float min_width_px = 0;  // ... at the farthest visible point, px
};

struct RenderedFrame {
  int index = 0;
  int64_t stamp_ns = 0;
  double t = 0;  // walk time, s
  CameraState state;
  cv::Mat image;     // CV_8UC1
  cv::Mat mask;      // CV_8UC1, 255 where visible wire coverage >= 0.25
  cv::Mat coverage;  // CV_32FC1, visible wire coverage 0..1 (before blur)
  std::vector<WireFrameStats> wires;
};

struct RenderOptions {
  bool motion_blur = true;
  bool noise = true;  // sensor noise (the photometric model stays on)
};

// Pinhole camera of a scene (no distortion): fx = fy from hfov, principal point at the centre.
CameraModel sceneCamera(const SceneConfig& config);

// Exact coverage of a unit pixel by a band of width w around a line at signed distance
// `dist` (px) from the pixel centre, with unit normal (nx, ny). Exposed for tests.
float bandCoverage(float dist, float w, float nx, float ny);

class Renderer {
 public:
  explicit Renderer(const World& world, const RenderOptions& options = RenderOptions());
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;
  const CameraModel& camera() const { return cam_; }
  // Renders frame `index` (0-based) into `out` (buffers reused).
  void render(int index, RenderedFrame* out);
  // Camera exposure factor (auto-exposure drift and steps) at walk time t.
  double exposureFactor(double t) const;

 private:
  struct Impl;
  Impl* impl_;
  CameraModel cam_;
};

}  // namespace twv::synth
