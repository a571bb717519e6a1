// Wire stage per frame at 752x480 on a constructed street frame: ~6000 edge points
// (facade, ground and far texture) and a few wire-candidate chains (a head-height catenary,
// a torso-height cable, a facade strip and a kerb, each a two-edge ridge), with noisy
// inverse depth as the mapping would give. Rendering is done up front; only
// WireStage::process is timed. Target: <= 0.5 ms per frame. Arg 1: the same frames with the
// cable's depths not converged (image association, tentatives, triangulation from parallax).
#include <benchmark/benchmark.h>

#include <cstdio>

#include "../test/core/wires/wire_scene.h"
#include "thin_wire_vo/core/wires/wire_stage.h"

namespace {

using namespace twv;
using testing_scene::cameraPose;
using testing_scene::catenary;
using testing_scene::Scene;
using testing_scene::segment;

constexpr double kDt = 1.0 / 30.0;
constexpr double kSpeed = 1.4;  // m/s

struct Sequence {
  CameraModel cam = testing_scene::testCamera();
  std::vector<EdgeMap> maps;
  std::vector<EdgeMap> maps_no_cable_depth;  // same, the cable's depths not converged
  std::vector<Eigen::Isometry3d> poses;
  double mean_points = 0.0, mean_candidates = 0.0;
};

const Sequence& sequence() {
  static Sequence seq = [] {
    Sequence s;
    Scene scene;
    scene.addTexture({12, -6, 0}, {0, 12, 0}, {0, 0, 5}, 130, 0.4, 1);      // facade ahead
    scene.addTexture({3, -6, 0}, {9, 0, 0}, {0, 0, 5}, 35, 0.4, 2);         // facade, right side
    scene.addTexture({3, 6, 0}, {9, 0, 0}, {0, 0, 5}, 35, 0.4, 3);          // facade, left side
    scene.addTexture({1.5, -6, 0}, {10.5, 0, 0}, {0, 12, 0}, 210, 0.3, 4);  // ground
    scene.add(catenary({6, -3, 2.1}, {6, 3, 2.1}, 0.2), true, true);        // head-height wire
    const int cable_object = static_cast<int>(scene.objects.size());
    scene.add(catenary({8, -2.5, 1.5}, {8.5, 2.5, 1.5}, 0.1), true, true);  // torso-height cable
    scene.add(segment({12, -2, 2.5}, {12, 2, 2.5}), true, true);            // facade strip
    scene.add(segment({5, -3, 0.12}, {5, 3, 0.12}), true, true);            // kerb
    const int n = 60;
    for (int k = 0; k < n; ++k) {
      const Eigen::Isometry3d T =
          cameraPose({kSpeed * kDt * k, 0.0, 1.3 + 0.02 * std::sin(4 * M_PI * kDt * k)}, 0.0, 0.08);
      EdgeMap m;
      std::vector<int> chain_object;
      testing_scene::renderScene(scene, s.cam, T, 100 + k, testing_scene::RenderOptions(), &m,
                                 &chain_object);
      EdgeMap m2 = m;
      for (EdgePoint& e : m2.points)
        if (chain_object[e.chain] == cable_object) e.inv_depth_sigma = 1.5f * e.inv_depth;
      s.maps_no_cable_depth.push_back(std::move(m2));
      int cand = 0;
      for (const auto& e : m.points) cand += e.label != kLabelEdge ? 1 : 0;
      s.mean_points += m.points.size();
      s.mean_candidates += cand;
      s.maps.push_back(std::move(m));
      s.poses.push_back(T);
    }
    s.mean_points /= n;
    s.mean_candidates /= n;
    return s;
  }();
  return seq;
}

// state.range(0) == 1: the cable has no usable depth (found by image tracking and
// triangulation from parallax instead).
void BM_WireStage(benchmark::State& state) {
  const Sequence& seq = sequence();
  std::vector<EdgeMap> maps =
      state.range(0) ? seq.maps_no_cable_depth : seq.maps;  // labels are written
  WireStage stage;
  WireFrameOutput out;
  WireFrameInput in;
  in.gravity_known = true;
  in.metric_scale = true;
  in.ground_z_m = 0.0;
  const int n = static_cast<int>(maps.size());
  long frame = 0;
  double tracks = 0, alerts = 0, wire_points = 0, tentatives = 0, stage_ms = 0;
  for (auto _ : state) {
    // Walk forward and back (ping-pong) so the motion stays continuous.
    const int c = static_cast<int>(frame % (2 * n - 2));
    const int k = c < n ? c : 2 * n - 2 - c;
    const bool forward = c < n - 1;
    in.stamp_s = 10.0 + frame * kDt;
    in.T_odom_cam = seq.poses[k];
    in.v_odom_mps = Eigen::Vector3d(forward ? kSpeed : -kSpeed, 0, 0);
    stage.process(in, seq.cam, maps[k], &out);
    tracks += out.stats.tracks;
    alerts += out.stats.alerts;
    wire_points += out.stats.wire_points;
    tentatives += out.stats.tentatives;
    stage_ms += out.stats.ms;
    ++frame;
  }
  state.counters["edge_points"] = seq.mean_points;
  state.counters["candidate_points"] = seq.mean_candidates;
  state.counters["tracks"] = tracks / frame;
  state.counters["alerts"] = alerts / frame;
  state.counters["wire_points"] = wire_points / frame;
  state.counters["tentatives"] = tentatives / frame;
  state.counters["stage_ms"] = stage_ms / frame;  // WireStageStats::ms (wall, inside process)
}
BENCHMARK(BM_WireStage)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
