// Benchmark of the edge stage (EdgeDetector::detect) on a textured synthetic frame, single
// thread. Prints the time per frame and, as counters, the per-sub-stage ms from stats()
// averaged over the timed iterations. Run: bench_edges [--benchmark_repetitions=5]
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>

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
  double dog = 0, detect = 0, link = 0, label = 0;
  for (auto _ : state) {
    det.detect(img, map);
    benchmark::DoNotOptimize(map.points.data());
    const twv::EdgeStats& s = det.stats();
    dog += s.dog_ms;
    detect += s.detect_ms;
    link += s.link_ms;
    label += s.label_ms;
  }
  const double n = static_cast<double>(state.iterations());
  const twv::EdgeStats& s = det.stats();
  state.counters["dog_ms"] = dog / n;
  state.counters["zc_ms"] = detect / n;
  state.counters["link_ms"] = link / n;
  state.counters["label_ms"] = label / n;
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
