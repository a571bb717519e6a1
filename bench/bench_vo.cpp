// Benchmark of the visual odometry per frame: edges + tracking + mapping (Pipeline, no
// IMU), single thread, on a rendered synth_walk street sequence at 320x240, 752x480 and
// 1280x720. Frames are pre-rendered and played forwards and backwards (so the motion stays
// continuous). Prints per-stage medians as counters (edges_ms, tracking_ms, mapping_ms,
// wires_ms, total_ms: the whole pipeline) plus the number of edge points and tracking inliers.
//
// Memory: `bench_vo --rss_frames=N [--rss_size=752x480]` instead runs N frames and prints
// the resident set size (VmRSS from /proc/self/status) every 1000 frames (18000 frames =
// 10 minutes of 30 Hz video).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "thin_wire_vo/core/pipeline/pipeline.h"
#include "thin_wire_vo/core/synth/renderer.h"
#include "thin_wire_vo/core/synth/scene_config.h"
#include "thin_wire_vo/core/synth/world.h"

namespace {

struct Sequence {
  twv::CameraModel cam;
  std::vector<cv::Mat> frames;
  double dt = 1.0 / 30.0;
};

// Renders `n` frames of the street scene at w x h, from 2 s into the walk (walking).
const Sequence& sequence(int w, int h, int n = 40) {
  static std::vector<std::pair<std::string, Sequence>> cache;
  const std::string key = std::to_string(w) + "x" + std::to_string(h);
  for (auto& c : cache)
    if (c.first == key) return c.second;
  twv::synth::SceneConfig cfg = twv::synth::builtinScene("street_head_wire", 1);
  cfg.camera.width = w;
  cfg.camera.height = h;
  const twv::synth::World world = twv::synth::buildWorld(cfg);
  twv::synth::Renderer renderer(world);
  Sequence s;
  s.cam = renderer.camera();
  s.dt = 1.0 / cfg.camera.fps;
  twv::synth::RenderedFrame f;
  const int first = std::min(world.frames - n, static_cast<int>(3.0 * cfg.camera.fps));
  for (int i = 0; i < n; ++i) {
    renderer.render(first + i, &f);
    s.frames.push_back(f.image.clone());
  }
  cache.emplace_back(key, std::move(s));
  return cache.back().second;
}

// Ping-pong index: 0 1 .. n-1 n-2 .. 1 0 1 ...
int pingPong(long k, int n) {
  const long p = 2L * (n - 1);
  const long m = k % p;
  return static_cast<int>(m < n ? m : p - m);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

long rssKb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  return -1;
}

void BM_VoFrame(benchmark::State& state) {
  cv::setNumThreads(0);
  const Sequence& seq =
      sequence(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  twv::PipelineParams params;
  params.general.use_imu = false;
  // Arg 2: edge points the threshold controller holds (0: the default configuration).
  if (state.range(2) > 0) params.edges.target_points = static_cast<int>(state.range(2));
  twv::Pipeline pipe(params);
  std::string err;
  if (!pipe.setCamera(seq.cam, &err)) {
    state.SkipWithError(err.c_str());
    return;
  }
  const int n = static_cast<int>(seq.frames.size());
  long k = 0;
  twv::FrameResult r;
  // Warm up: threshold controller, map initialisation and bootstrap.
  for (; k < 2 * n; ++k) pipe.processFrame(k * seq.dt, seq.frames[pingPong(k, n)], &r);
  std::vector<double> e, t, m, w, tot, pts, inl;
  int tracked = 0;
  for (auto _ : state) {
    pipe.processFrame(k * seq.dt, seq.frames[pingPong(k, n)], &r);
    ++k;
    e.push_back(r.times.edges);
    t.push_back(r.times.tracking);
    m.push_back(r.times.mapping);
    w.push_back(r.times.wires);
    tot.push_back(r.times.total);
    pts.push_back(r.edge_points);
    inl.push_back(r.matched_points);
    tracked += r.state == twv::TrackState::kTracking;
  }
  state.counters["edges_ms"] = median(e);
  state.counters["tracking_ms"] = median(t);
  state.counters["mapping_ms"] = median(m);
  state.counters["wires_ms"] = median(w);  // the wire stage (labelling; no alerts: no IMU)
  state.counters["total_ms"] = median(tot);
  state.counters["edge_pts"] = median(pts);
  state.counters["inliers"] = median(inl);
  state.counters["tracked_frac"] = static_cast<double>(tracked) / std::max<size_t>(1, tot.size());
}

BENCHMARK(BM_VoFrame)
    ->ArgNames({"w", "h", "points"})
    ->Args({320, 240, 0})
    ->Args({752, 480, 0})
    ->Args({1280, 720, 0})
    ->Args({752, 480, 6000})  // the speed target of the VO issue is stated at ~6000 points
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

int runRss(long frames, int w, int h) {
  cv::setNumThreads(0);
  const Sequence& seq = sequence(w, h);
  twv::PipelineParams params;
  params.general.use_imu = false;
  twv::Pipeline pipe(params);
  std::string err;
  if (!pipe.setCamera(seq.cam, &err)) {
    std::fprintf(stderr, "bench_vo: %s\n", err.c_str());
    return 1;
  }
  const int n = static_cast<int>(seq.frames.size());
  twv::FrameResult r;
  long lost = 0;
  std::printf("frame  VmRSS_kB  (%dx%d, %ld frames = %.1f min at 30 Hz)\n", w, h, frames,
              frames / 30.0 / 60.0);
  for (long k = 0; k < frames; ++k) {
    pipe.processFrame(k * seq.dt, seq.frames[pingPong(k, n)], &r);
    lost += r.state != twv::TrackState::kTracking;
    if (k % 1000 == 0 || k == frames - 1) {
      std::printf("%6ld  %8ld\n", k, rssKb());
      std::fflush(stdout);
    }
  }
  std::printf("frames not tracking: %ld\n", lost);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  long rss_frames = 0;
  int w = 752, h = 480;
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    if (std::strncmp(argv[i], "--rss_frames=", 13) == 0) {
      rss_frames = std::atol(argv[i] + 13);
    } else if (std::strncmp(argv[i], "--rss_size=", 11) == 0) {
      if (std::sscanf(argv[i] + 11, "%dx%d", &w, &h) != 2 || w < 32 || h < 32) {
        std::fprintf(stderr, "bench_vo: --rss_size must be WxH\n");
        return 2;
      }
    } else {
      rest.push_back(argv[i]);
    }
  }
  if (rss_frames > 0) return runRss(rss_frames, w, h);
  int n = static_cast<int>(rest.size());
  benchmark::Initialize(&n, rest.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
