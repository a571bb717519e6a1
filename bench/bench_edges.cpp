// Benchmark of the edge stage (EdgeDetector::detect) on a textured synthetic frame, single
// thread. Prints the time per frame and, as counters, the per-sub-stage ms from stats()
// (blur = both Gaussians + DoG, zc = prefilter + zero crossings + histogram, link =
// linking incl. lazy weak points + chains + filter + controller, label = 2D wire label),
// mean and minimum over the timed iterations, and the point counts.
// Run: bench_edges [--benchmark_repetitions=3]
#include <benchmark/benchmark.h>

#include <algorithm>
#include <opencv2/core.hpp>
#include <string>

#include "../test/core/edges/synthetic.h"
#include "thin_wire_vo/core/edges/edge_detector.h"

namespace {

void BM_EdgeDetect(benchmark::State& state) {
  cv::setNumThreads(0);  // OpenCV runs everything on the calling thread
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const cv::Mat img = twv::synth_test::toGray8(twv::synth_test::texture(w, h, 30, 200), 2.0);
  twv::EdgeDetector det;
  twv::EdgeMap map;
  for (int i = 0; i < 10; ++i) det.detect(img, map);  // settle the threshold controller
  // Per-stage wall-clock ms from stats(): the mean, and the minimum over the iterations
  // (the minimum is the least disturbed by other processes on a shared machine).
  double sum[5] = {0, 0, 0, 0, 0}, mn[5] = {1e9, 1e9, 1e9, 1e9, 1e9};
  for (auto _ : state) {
    det.detect(img, map);
    benchmark::DoNotOptimize(map.points.data());
    const twv::EdgeStats& s = det.stats();
    const double v[5] = {s.dog_ms, s.detect_ms, s.link_ms, s.label_ms, s.total_ms};
    for (int k = 0; k < 5; ++k) {
      sum[k] += v[k];
      mn[k] = std::min(mn[k], v[k]);
    }
  }
  const double n = static_cast<double>(state.iterations());
  const twv::EdgeStats& s = det.stats();
  const char* names[5] = {"blur", "zc", "link", "label", "total"};
  for (int k = 0; k < 5; ++k) {
    state.counters[std::string(names[k]) + "_ms"] = sum[k] / n;
    state.counters[std::string(names[k]) + "_min_ms"] = mn[k];
  }
  state.counters["prefiltered"] = s.prefiltered;
  state.counters["candidates"] = s.candidates;
  state.counters["raw_pts"] = s.raw_points;
  state.counters["kept_pts"] = s.kept_points;
  state.counters["chains"] = s.chains;
  state.counters["wire_pts"] = s.wire_candidate_points;
}

BENCHMARK(BM_EdgeDetect)
    ->Args({320, 240})
    ->Args({752, 480})
    ->Args({1280, 720})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
