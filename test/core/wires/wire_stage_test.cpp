// The wire stage end to end on constructed walks: 3D scenes projected into edge maps with
// noisy inverse depth (wire_scene.h), a camera walking at 1.4 m/s, 30 Hz.
#include "thin_wire_vo/core/wires/wire_stage.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <set>

#include "wire_scene.h"

namespace twv {
namespace {

using testing_scene::cameraPose;
using testing_scene::catenary;
using testing_scene::Scene;
using testing_scene::segment;

constexpr double kDt = 1.0 / 30.0;
constexpr double kSpeed = 1.4;  // m/s along +x
constexpr double kCamZ = 1.3;   // m, camera height (ground at z = 0)

// Distance of p to a densely sampled polyline.
double distToPolyline(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& line) {
  double best = 1e300;
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    const Eigen::Vector3d d = line[i + 1] - line[i];
    const double t = std::min(1.0, std::max(0.0, (p - line[i]).dot(d) / d.squaredNorm()));
    best = std::min(best, (line[i] + t * d - p).norm());
  }
  return best;
}

struct Frame {
  double x_cam = 0.0;
  WireFrameOutput out;
  int wire_points_on_wire = 0, wire_points_elsewhere = 0;  // kLabelWire points by origin
};

struct WalkOptions {
  bool gravity = true;
  bool metric = true;
  double speed = kSpeed;
  double x0 = 0.0;
  uint32_t seed = 1;
  double ground_z = 0.0;  // ground estimate handed to the stage (true ground: z = 0)
  double scale_confidence = 0.9;
};

// Runs `frames` frames; scene_at(k) gives the scene of frame k and the index of the wire
// object whose points may legitimately be labelled kLabelWire (-1: none).
std::vector<Frame> walk(int frames, const std::function<Scene(int, std::set<int>*)>& scene_at,
                        const WalkOptions& o = WalkOptions(), const WireParams& p = WireParams()) {
  WireStage stage(p);
  const CameraModel cam = testing_scene::testCamera();
  std::vector<Frame> log;
  EdgeMap map;
  std::vector<int> chain_object;
  for (int k = 0; k < frames; ++k) {
    std::set<int> wire_objects;
    const Scene scene = scene_at(k, &wire_objects);
    Frame f;
    f.x_cam = o.x0 + o.speed * kDt * k;
    // Gait bob (2 Hz, 2 cm) so the pose is not trivially constant in height.
    const double z = kCamZ + 0.02 * std::sin(2 * M_PI * 2.0 * kDt * k);
    const Eigen::Isometry3d T = cameraPose({f.x_cam, 0.0, z}, 0.0, 0.08);
    testing_scene::renderScene(scene, cam, T, o.seed * 1000 + k, testing_scene::RenderOptions(),
                               &map, &chain_object);
    WireFrameInput in;
    in.stamp_s = 100.0 + k * kDt;
    in.T_odom_cam = T;
    in.gravity_known = o.gravity;
    in.metric_scale = o.metric;
    in.scale_confidence = o.scale_confidence;
    in.ground_z_m = o.ground_z;
    in.camera_height_m = kCamZ;
    in.v_odom_mps = Eigen::Vector3d(o.speed, 0, 0);
    stage.process(in, cam, map, &f.out);
    for (const EdgePoint& e : map.points) {
      if (e.label != kLabelWire) continue;
      if (wire_objects.count(chain_object[e.chain]))
        ++f.wire_points_on_wire;
      else
        ++f.wire_points_elsewhere;
    }
    log.push_back(std::move(f));
  }
  return log;
}

// Background: far buildings/trees 30 m ahead and textured ground.
void addBackground(Scene* s, bool far = true) {
  if (far) s->addTexture({30, -22, 0}, {0, 44, 0}, {0, 0, 12}, 220, 1.0, 11);
  s->addTexture({1.5, -4, 0}, {10, 0, 0}, {0, 8, 0}, 260, 0.3, 12);
}

std::vector<Eigen::Vector3d> headWire(double x, double sway_x = 0.0, double sway_z = 0.0) {
  auto w = catenary({x, -4.0, 2.0}, {x, 4.0, 2.0}, 0.2);
  for (size_t i = 0; i < w.size(); ++i) {
    const double t = static_cast<double>(i) / (w.size() - 1);
    const double bump = 4.0 * t * (1.0 - t);  // attachments fixed, the middle sways
    w[i].x() += sway_x * bump;
    w[i].z() += sway_z * bump;
  }
  return w;
}

// The textured background and a head-level wire 5 m ahead (the wire's object id in *wires).
Scene headWireScene(int, std::set<int>* wires) {
  Scene s;
  addBackground(&s);
  wires->insert(static_cast<int>(s.objects.size()));
  s.add(headWire(5.0), true, true);
  return s;
}

// A walk with a textured background and one hanging line, and the frames that carry an alert.
std::vector<Frame> walkPast(const std::vector<Eigen::Vector3d>& wire, int frames,
                            const WireParams& p) {
  auto scene_at = [&](int, std::set<int>* wires) {
    Scene s;
    addBackground(&s);
    wires->insert(static_cast<int>(s.objects.size()));
    s.add(wire, true, true);
    return s;
  };
  return walk(frames, scene_at, WalkOptions(), p);
}
int alertFrames(const std::vector<Eigen::Vector3d>& wire, int frames, const WireParams& p) {
  int n = 0;
  for (const Frame& f : walkPast(wire, frames, p)) n += f.out.alerts.empty() ? 0 : 1;
  return n;
}

TEST(WireStage, OnlyTheCatenaryBecomesAWireNotTheFacadeLineOrTheKerb) {
  const auto wire = headWire(5.0);
  auto scene_at = [&](int, std::set<int>* wires) {
    Scene s;
    // A facade 9 m ahead with its texture and a head-height horizontal strip (window sill).
    s.addTexture({9, -5, 0}, {0, 10, 0}, {0, 0, 4}, 260, 0.4, 21);
    addBackground(&s, false);
    wires->insert(static_cast<int>(s.objects.size()));
    s.add(wire, true, true);
    s.add(segment({9, -4, 1.7}, {9, 4, 1.7}), true, true);        // facade line
    s.add(segment({4.5, -4, 0.12}, {4.5, 4, 0.12}), true, true);  // kerb across the path
    return s;
  };
  const auto log = walk(40, scene_at);
  std::set<uint32_t> wire_ids, alert_ids;
  int alert_frames = 0, checked_distances = 0;
  for (size_t k = 0; k < log.size(); ++k) {
    const Frame& f = log[k];
    EXPECT_EQ(f.wire_points_elsewhere, 0) << "frame " << k;
    EXPECT_LE(f.out.wires.size(), 1u) << "frame " << k;
    for (const WireTrack3D& w : f.out.wires) {
      wire_ids.insert(w.id);
      // Where it crosses the path (what the alert is about) within 15 cm (3 % of the range:
      // the rendered depths carry a 3 % bias per chain and frame); out at the ends of the 8 m
      // span, where the early triangulation still turns the wire a few degrees, within 40 cm.
      for (const auto& q : w.points_odom) {
        EXPECT_LT(distToPolyline(q, wire), 0.4) << "frame " << k;
      }
      EXPECT_LT(distToPolyline(Eigen::Vector3d(5.0, 0.0, 1.8), w.points_odom), 0.15)
          << "frame " << k;
      EXPECT_NEAR(w.height_m, 1.8, 0.1);
    }
    for (const WireAlertInfo& a : f.out.alerts) {
      alert_ids.insert(a.id);
      ++alert_frames;
      EXPECT_EQ(a.level, kLevelHead);
      const double d_true = 5.0 - f.x_cam;
      EXPECT_NEAR(a.distance_m, d_true, 0.1 * d_true) << "frame " << k;
      EXPECT_NEAR(a.height_m, 1.8, 0.1);
      EXPECT_NEAR(a.bearing_rad, 0.0, 0.1);
      EXPECT_NEAR(a.time_to_contact_s, a.distance_m / kSpeed, 1e-3);
      EXPECT_GT(a.confidence, 0.2f);
      EXPECT_LE(a.confidence, 1.0f);
      ++checked_distances;
    }
    if (k >= 5) {
      EXPECT_GT(f.wire_points_on_wire, 200) << "frame " << k;
      EXPECT_EQ(f.out.alerts.size(), 1u) << "frame " << k;
    }
    // The kerb never reaches tracking (ground line); the facade line is a fine smooth 3D
    // line and gets tracked, but its surroundings at the same depth keep it unconfirmed.
    EXPECT_GE(f.out.stats.rejected_ground, 2) << "frame " << k;  // the kerb's two ridge edges
    EXPECT_EQ(f.out.stats.tracks, 2) << "frame " << k;
  }
  EXPECT_EQ(wire_ids.size(), 1u);
  EXPECT_EQ(alert_ids, wire_ids);
  EXPECT_GE(alert_frames, 35);
  EXPECT_GT(checked_distances, 0);
}

TEST(WireStage, MergesFragmentsOfOneWire) {
  const auto wire = headWire(5.0);
  auto scene_at = [&](int, std::set<int>* wires) {
    Scene s;
    addBackground(&s);
    // Three pieces (occlusion / low contrast gaps of 0.3 m), each a two-edge ridge.
    std::vector<Eigen::Vector3d> a, b, c;
    for (const auto& q : wire) {
      if (q.y() < -1.5)
        a.push_back(q);
      else if (q.y() > -1.2 && q.y() < 0.8)
        b.push_back(q);
      else if (q.y() > 1.1)
        c.push_back(q);
    }
    for (auto* piece : {&a, &b, &c}) {
      wires->insert(static_cast<int>(s.objects.size()));
      s.add(*piece, true, true);
    }
    return s;
  };
  const auto log = walk(20, scene_at);
  std::set<uint32_t> ids;
  for (size_t k = 0; k < log.size(); ++k) {
    const Frame& f = log[k];
    EXPECT_EQ(f.out.stats.fitted_chains, 6) << "frame " << k;  // 3 pieces x 2 edges
    EXPECT_EQ(f.out.stats.observations, 1) << "frame " << k;   // merged into one wire
    EXPECT_EQ(f.out.stats.tracks, 1) << "frame " << k;
    for (const auto& w : f.out.wires) {
      ids.insert(w.id);
      // The merged curve spans the pieces.
      const double span = (w.points_odom.front() - w.points_odom.back()).norm();
      EXPECT_GT(span, 6.0);
    }
    EXPECT_EQ(f.wire_points_elsewhere, 0);
  }
  EXPECT_EQ(ids.size(), 1u);
}

TEST(WireStage, TracksOfOneWireMergeIntoTheOlderId) {
  // Frames 0..11 only the left end of the wire is seen (a short track); from frame 12 the
  // whole wire: a longer observation that the short track's gate does not take (most of it
  // lies beyond the short track's end), so it starts a second track first. The two are one
  // wire: one track, with the older id, spanning the wire.
  const auto wire = headWire(6.0);
  std::vector<Eigen::Vector3d> left;
  for (const auto& q : wire)
    if (q.y() < -2.2) left.push_back(q);
  auto scene_at = [&](int k, std::set<int>* wires) {
    Scene s;
    addBackground(&s);
    wires->insert(static_cast<int>(s.objects.size()));
    s.add(k < 12 ? left : wire, true, true);
    return s;
  };
  const auto log = walk(30, scene_at);
  ASSERT_EQ(log[11].out.wires.size(), 1u);
  const uint32_t first_id = log[11].out.wires[0].id;
  for (size_t k = 14; k < log.size(); ++k) {
    const Frame& f = log[k];
    EXPECT_EQ(f.out.stats.tracks, 1) << "frame " << k;
    ASSERT_EQ(f.out.wires.size(), 1u) << "frame " << k;
    EXPECT_EQ(f.out.wires[0].id, first_id) << "frame " << k;
    EXPECT_GT((f.out.wires[0].points_odom.front() - f.out.wires[0].points_odom.back()).norm(), 6.0)
        << "frame " << k;
  }
}

TEST(WireStage, LowScaleConfidenceScalesTheReportedConfidenceButStillAlerts) {
  const auto scene_at = headWireScene;
  WalkOptions sure, unsure;
  unsure.scale_confidence = 0.05;  // below min_alert_confidence
  const auto a = walk(30, scene_at, sure), b = walk(30, scene_at, unsure);
  for (int k = 10; k < 30; ++k) {
    ASSERT_EQ(a[k].out.alerts.size(), 1u) << "frame " << k;
    ASSERT_EQ(b[k].out.alerts.size(), 1u) << "frame " << k;
    EXPECT_NEAR(b[k].out.alerts[0].confidence, a[k].out.alerts[0].confidence * 0.05 / 0.9, 1e-5);
    EXPECT_NEAR(b[k].out.alerts[0].distance_m, a[k].out.alerts[0].distance_m, 1e-6);
  }
}

TEST(WireStage, TrackIdSurvivesMissedFramesAndSway) {
  // Wind: the middle of the wire sways 6 cm along x and 3 cm in height, period 0.8 s;
  // frames 12..15 the wire is not detected at all.
  auto scene_at = [&](int k, std::set<int>* wires) {
    Scene s;
    addBackground(&s);
    const double ph = 2 * M_PI * k * kDt / 0.8;
    if (k < 12 || k > 15) {
      wires->insert(static_cast<int>(s.objects.size()));
      s.add(headWire(6.0, 0.06 * std::sin(ph), 0.03 * std::cos(ph)), true, true);
    }
    return s;
  };
  // The wire is 4.3 s ahead at the start: the time-to-contact start limit (tested on its
  // own below) is set above that, so the alert's start shows the evidence logic alone.
  WireParams p;
  p.max_alert_start_ttc_s = 5.0;
  const auto log = walk(45, scene_at, WalkOptions(), p);
  std::set<uint32_t> ids;
  int first_alert = -1;
  for (size_t k = 0; k < log.size(); ++k) {
    const Frame& f = log[k];
    EXPECT_LE(f.out.stats.tracks, 1) << "frame " << k;
    for (const auto& w : f.out.wires) ids.insert(w.id);
    for (const auto& a : f.out.alerts) ids.insert(a.id);
    if (first_alert < 0 && !f.out.alerts.empty()) first_alert = static_cast<int>(k);
    // Once on, the alert does not drop: neither on the sway nor on the 4 missed frames.
    if (first_alert >= 0) {
      EXPECT_EQ(f.out.alerts.size(), 1u) << "frame " << k;
    }
  }
  EXPECT_EQ(ids.size(), 1u);
  EXPECT_GE(first_alert, 2);
  EXPECT_LE(first_alert, 5);
}

TEST(WireStage, AlertStartsAfterEvidenceHoldsThroughDropoutAndEndsAfterPassing) {
  const auto wire = headWire(3.0);
  auto scene_at = [&](int k, std::set<int>* wires) {
    Scene s;
    addBackground(&s);
    if (k != 15) {  // a single-frame dropout
      wires->insert(static_cast<int>(s.objects.size()));
      s.add(wire, true, true);
    }
    return s;
  };
  const int frames = 90;  // 4.2 m of walking: the wire (3 m ahead) is passed at frame ~64
  const auto log = walk(frames, scene_at);
  bool seen_active = false;
  for (int k = 0; k < frames; ++k) {
    const Frame& f = log[k];
    const double d_true = 3.0 - f.x_cam;
    if (k < 2) {
      EXPECT_TRUE(f.out.alerts.empty()) << "needs consistent evidence, frame " << k;
    }
    if (k >= 4 && d_true > 0.15) {
      // On from the 5th frame up to contact, including the dropout at 15 and the last
      // ~0.7 s when the wire is above the field of view (tracked in odom).
      ASSERT_EQ(f.out.alerts.size(), 1u) << "frame " << k << " d " << d_true;
      EXPECT_NEAR(f.out.alerts[0].distance_m, d_true, 0.1 * d_true + 0.05) << "frame " << k;
      seen_active = true;
    }
    if (d_true < -0.2) {
      EXPECT_TRUE(f.out.alerts.empty()) << "behind the user, frame " << k;
    }
  }
  EXPECT_TRUE(seen_active);
}

TEST(WireStage, LineAlongTheWalkingDirectionDoesNotAlert) {
  // A hanging line at head height running 12 deg off the walking direction through the
  // corridor (seen end-on: its image lies along the epipolar lines of the forward motion),
  // and, in a second walk, the same line turned to cross the path at 40 deg.
  auto run = [&](double angle_deg, const WireParams& p) {
    const double a = angle_deg * M_PI / 180.0;
    const Eigen::Vector3d c(6.0, 0.0, 1.9), d(std::cos(a), std::sin(a), 0.0);
    return alertFrames(catenary(c - 3.0 * d, c + 3.0 * d, 0.1), 60, p);
  };
  WireParams p;
  ASSERT_GT(p.min_alert_crossing_angle_deg, 12.0);
  ASSERT_LT(p.min_alert_crossing_angle_deg, 40.0);
  EXPECT_EQ(run(12.0, p), 0);
  EXPECT_GT(run(40.0, p), 20);
  // Without the gate the end-on line would alert (so the gate, not the scene, decides).
  p.min_alert_crossing_angle_deg = 0.0;
  EXPECT_GT(run(12.0, p), 20);
}

TEST(WireStage, WireOnTheEpipolarLinesDoesNotAlert) {
  // A straight line across the path at the camera's own height: its image is the horizon
  // through the focus of expansion, so walking slides it along itself and parallax cannot
  // measure its depth (on real images its map depths are the prior's). Facade lines and
  // kerbs towards the vanishing point look the same in the image. The depths handed to the
  // stage here are exact, so the 3D tests would pass: only the image-angle gate can stop it.
  auto run = [&](double z, const WireParams& p) {
    return alertFrames(segment({6.0, -4.0, z}, {6.0, 4.0, z}), 50, p);
  };
  WireParams p;
  ASSERT_GT(p.min_alert_epipolar_angle_deg, 3.0);
  EXPECT_EQ(run(kCamZ, p), 0);
  EXPECT_GT(run(kCamZ - 0.3, p), 20);  // torso height, 0.3 m below the camera: told
  p.min_alert_epipolar_angle_deg = 0.0;
  EXPECT_GT(run(kCamZ, p), 20);  // without the gate it would be told
}

TEST(WireStage, WireBelowTheCameraNeedsBackgroundBehindIt) {
  // Without any background there is no isolation evidence. Above the camera (sky behind)
  // that is no reason to stay silent; below it (the ground behind) it is.
  auto run = [&](double z, bool background, const WireParams& p = WireParams()) {
    auto scene_at = [&](int, std::set<int>* wires) {
      Scene s;
      if (background) addBackground(&s);
      wires->insert(static_cast<int>(s.objects.size()));
      s.add(catenary({5.0, -4.0, z}, {5.0, 4.0, z}, 0.05), true, true);
      return s;
    };
    int alert_frames = 0;
    for (const Frame& f : walk(40, scene_at, WalkOptions(), p))
      alert_frames += f.out.alerts.empty() ? 0 : 1;
    return alert_frames;
  };
  EXPECT_GT(run(2.0, false), 20);  // head height, nothing behind
  EXPECT_EQ(run(1.1, false), 0);   // torso height below the camera, nothing behind
  EXPECT_GT(run(1.1, true), 20);   // the same with the far background behind it
  WireParams no_gate;
  no_gate.min_isolation_below_camera = 0.0;
  EXPECT_GT(run(1.1, false, no_gate), 20);  // the gate, not the scene, silences it
}

TEST(WireStage, HeightBandsAndCorridorDecideTheAlerts) {
  struct Case {
    const char* name;
    std::vector<Eigen::Vector3d> wire;
    bool alert;
    uint8_t level;
  };
  std::vector<Case> cases = {
      {"torso 1.2 m", catenary({4.5, -4, 1.3}, {4.5, 4, 1.3}, 0.1), true, kLevelTorso},
      {"head 1.9 m", catenary({4.5, -4, 2.0}, {4.5, 4, 2.0}, 0.1), true, kLevelHead},
      {"overhead 2.6 m", catenary({4.5, -4, 2.7}, {4.5, 4, 2.7}, 0.1), false, 0},
      {"low 0.6 m", catenary({4.5, -4, 0.7}, {4.5, 4, 0.7}, 0.1), false, 0},
      {"beside the path", catenary({4.5, 1.2, 1.8}, {4.5, 5, 1.8}, 0.05), false, 0},
      {"along the path, 1.5 m left", catenary({2.0, 1.5, 1.9}, {12.0, 1.5, 1.9}, 0.1), false, 0},
  };
  for (const Case& c : cases) {
    auto scene_at = [&](int, std::set<int>* wires) {
      Scene s;
      addBackground(&s);
      wires->insert(static_cast<int>(s.objects.size()));
      s.add(c.wire, true, true);
      return s;
    };
    const auto log = walk(25, scene_at);
    int alerts = 0, confirmed = 0;
    for (size_t k = 0; k < log.size(); ++k) {
      const Frame& f = log[k];
      for (const auto& a : f.out.alerts) {
        ++alerts;
        EXPECT_EQ(a.level, c.level) << c.name;
      }
      confirmed += f.out.wires.empty() ? 0 : 1;
      EXPECT_EQ(f.wire_points_elsewhere, 0) << c.name;
    }
    // Every case is a real wire (tracked and confirmed); only hazards alert.
    EXPECT_GE(confirmed, 20) << c.name;
    if (c.alert) {
      EXPECT_GE(alerts, 20) << c.name;
    } else {
      EXPECT_EQ(alerts, 0) << c.name;
    }
  }
}

// A ground estimate off by a monocular scale error (the camera 2.2 m or 0.7 m above it
// instead of its 1.3 m mount height) must not move a head wire out of the head band: the
// bands are body-relative, so the configured mount height wins over a disagreeing ground.
TEST(WireStage, GroundEstimateDisagreeingWithMountHeightIsNotTrusted) {
  for (double ground_z : {kCamZ - 2.2, kCamZ - 0.7, 0.2}) {
    auto scene_at = [&](int, std::set<int>* wires) {
      Scene s;
      addBackground(&s);
      wires->insert(static_cast<int>(s.objects.size()));
      s.add(catenary({4.5, -4, 2.0}, {4.5, 4, 2.0}, 0.1), true, true);
      return s;
    };
    WalkOptions o;
    o.ground_z = ground_z;
    const auto log = walk(25, scene_at, o);
    int alerts = 0;
    for (const Frame& f : log)
      for (const auto& a : f.out.alerts) {
        ++alerts;
        EXPECT_EQ(a.level, kLevelHead) << ground_z;
        // Height above the ground actually used: 0.2 m is within the tolerance (trusted),
        // the others fall back to the mount height.
        const double expect_h = ground_z == 0.2 ? 1.9 - 0.2 : 1.9;
        EXPECT_NEAR(a.height_m, expect_h, 0.2) << ground_z;
      }
    EXPECT_GE(alerts, 15) << ground_z;
  }
}

// A short confirmed fragment at head height in the corridor (0.5 m of a wire seen end to
// end, e.g. a piece of clutter) does not alert: a wire crossing the path spans the corridor.
TEST(WireStage, ShortFragmentsDoNotAlert) {
  auto scene_at = [&](int, std::set<int>* wires) {
    Scene s;
    addBackground(&s);
    wires->insert(static_cast<int>(s.objects.size()));
    s.add(catenary({4.5, -0.25, 1.9}, {4.5, 0.25, 1.9}, 0.0, 20), true, true);
    return s;
  };
  const auto log = walk(25, scene_at);
  for (const Frame& f : log) EXPECT_TRUE(f.out.alerts.empty());
  WireParams p;
  p.min_alert_length_m = 0.0;  // the same fragment alerts without the length gate
  const auto log2 = walk(25, scene_at, WalkOptions(), p);
  int alerts = 0;
  for (const Frame& f : log2) alerts += static_cast<int>(f.out.alerts.size());
  EXPECT_GT(alerts, 0);
}

// Ground-level lines that the 2D stage may well label thin-ridge candidates: tram rails
// running along the path inside the corridor, a painted stop line across it and a kerb
// beside it. None may alert, be confirmed as a wire or have its points labelled a wire.
TEST(WireStage, GroundLinesNeverAlert) {
  auto scene_at = [&](int, std::set<int>*) {
    Scene s;
    addBackground(&s);
    s.add(segment({2.0, -0.72, 0.0}, {16.0, -0.72, 0.0}), true, true);  // rails
    s.add(segment({2.0, 0.72, 0.0}, {16.0, 0.72, 0.0}), true, true);
    s.add(segment({4.0, -3.0, 0.0}, {4.0, 3.0, 0.0}), true, true);    // painted line
    s.add(segment({2.0, 1.6, 0.12}, {16.0, 1.6, 0.12}), true, true);  // kerb along the path
    return s;
  };
  const auto log = walk(45, scene_at);
  int rejected = 0;
  for (size_t k = 0; k < log.size(); ++k) {
    const Frame& f = log[k];
    EXPECT_TRUE(f.out.alerts.empty()) << "frame " << k;
    EXPECT_TRUE(f.out.wires.empty()) << "frame " << k;
    EXPECT_EQ(f.wire_points_elsewhere, 0) << "frame " << k;
    EXPECT_EQ(f.out.stats.tentatives, 0)
        << "frame " << k;  // ground lines are not depth-free chains
    rejected += f.out.stats.rejected_ground;
  }
  EXPECT_GT(rejected, 45 * 4);  // most ridge edges of the four lines, every frame
}

// The user walks toward a head-level wire, then turns left by 90 deg (over 0.5 s) and walks
// along it: the wire leaves the corridor and the alert must end (after the hold and the
// low-pass of the walking direction), and not come back.
TEST(WireStage, AlertEndsWhenTheWireLeavesTheCorridor) {
  const CameraModel cam = testing_scene::testCamera();
  Scene s;
  addBackground(&s);
  s.addTexture({-4, 9, 0}, {16, 0, 0}, {0, 0, 4}, 200, 0.4, 31);  // facade seen after the turn
  s.add(headWire(5.0), true, true);
  WireStage stage;
  EdgeMap map;
  Eigen::Vector3d pos(0.0, 0.0, kCamZ);
  double yaw = 0.0;
  const int turn_start = 25, turn_frames = 15;
  int last_alert = -1, first_alert = -1;
  for (int k = 0; k < 120; ++k) {
    if (k >= turn_start && k < turn_start + turn_frames) yaw += 0.5 * M_PI / turn_frames;
    const Eigen::Vector3d v(kSpeed * std::cos(yaw), kSpeed * std::sin(yaw), 0.0);
    pos += v * kDt;
    const Eigen::Isometry3d T = cameraPose(
        {pos.x(), pos.y(), kCamZ + 0.02 * std::sin(2 * M_PI * 2.0 * kDt * k)}, yaw, 0.08);
    testing_scene::renderScene(s, cam, T, 900 + k, testing_scene::RenderOptions(), &map);
    WireFrameInput in;
    in.stamp_s = 20.0 + k * kDt;
    in.T_odom_cam = T;
    in.gravity_known = in.metric_scale = true;
    in.ground_z_m = 0.0;
    in.v_odom_mps = v;
    WireFrameOutput out;
    stage.process(in, cam, map, &out);
    if (!out.alerts.empty()) {
      if (first_alert < 0) first_alert = k;
      last_alert = k;
      EXPECT_EQ(out.alerts[0].level, kLevelHead);
    }
  }
  EXPECT_GE(first_alert, 2);
  EXPECT_LE(first_alert, 6);
  // Before the turn the wire is 5 - 0.05 k m ahead: alerted all the way to the turn.
  EXPECT_GE(last_alert, turn_start);
  // Ends within 1 s of the end of the turn (0.4 s hold + the 1 s walking-direction
  // low-pass) and stays off: the wire now runs along the path ~3.8 m to the right.
  EXPECT_LE(last_alert, turn_start + turn_frames + 30) << "alert still on long after the turn";
}

TEST(WireStage, NoGravityOrNoScaleMeansNoAlertsButTracks) {
  const auto scene_at = headWireScene;
  WalkOptions no_gravity;
  no_gravity.gravity = false;
  auto log = walk(20, scene_at, no_gravity);
  int tracked = 0;
  for (const Frame& f : log) {
    EXPECT_TRUE(f.out.alerts.empty());
    tracked += f.out.stats.tracks > 0 ? 1 : 0;
    for (const auto& w : f.out.wires) {
      EXPECT_TRUE(std::isnan(w.height_m));
    }
  }
  EXPECT_GE(tracked, 18);
  EXPECT_GT(log.back().out.wires.size(), 0u);
  EXPECT_GT(log.back().wire_points_on_wire, 100);

  WalkOptions no_scale;
  no_scale.metric = false;
  log = walk(20, scene_at, no_scale);
  for (const Frame& f : log) {
    EXPECT_TRUE(f.out.alerts.empty());
  }
  EXPECT_GT(log.back().out.stats.tracks, 0);
}

TEST(WireStage, StandingStillAlertsWithInfiniteTimeToContact) {
  auto scene_at = [&](int, std::set<int>* wires) {
    Scene s;
    addBackground(&s);
    wires->insert(static_cast<int>(s.objects.size()));
    s.add(headWire(3.0), true, true);
    return s;
  };
  WalkOptions o;
  o.speed = 0.0;
  const auto log = walk(15, scene_at, o);
  ASSERT_EQ(log.back().out.alerts.size(), 1u);
  const WireAlertInfo& a = log.back().out.alerts[0];
  EXPECT_TRUE(std::isinf(a.time_to_contact_s));
  EXPECT_NEAR(a.distance_m, 3.0, 0.3);
}

TEST(WireStage, BadInputNeverCrashes) {
  WireStage stage;
  EdgeMap map;
  WireFrameOutput out;
  WireFrameInput in;
  in.gravity_known = true;
  in.metric_scale = true;
  // Invalid camera.
  stage.process(in, CameraModel(), map, &out);
  EXPECT_TRUE(out.alerts.empty());
  // Empty map, NaN pose / scale.
  const CameraModel cam = testing_scene::testCamera();
  stage.process(in, cam, map, &out);
  EXPECT_EQ(out.stats.candidate_chains, 0);
  in.T_odom_cam.translation().x() = std::nan("");
  stage.process(in, cam, map, &out);
  in.T_odom_cam = cameraPose({0, 0, 1.3});
  in.inv_depth_scale = std::nan("");
  stage.process(in, cam, map, &out);
  EXPECT_TRUE(out.wires.empty());
  // A map whose index does not match its size, with NaN depths and dangling chain ids.
  in.inv_depth_scale = 1.0;
  EdgeMap bad;
  bad.width = 10;
  bad.height = 10;
  for (int i = 0; i < 50; ++i) {
    EdgePoint e;
    e.pos_px = e.pos_undist_px = Eigen::Vector2f(i, 5);
    e.chain = 7;
    e.label = kLabelWireCandidate;
    e.matches = 10;
    e.inv_depth = i % 2 ? std::nanf("") : 0.2f;
    e.inv_depth_sigma = 0.01f;
    bad.points.push_back(e);
  }
  stage.process(in, cam, bad, &out);
  EXPECT_TRUE(out.alerts.empty());
  // Parameter validation.
  std::string err;
  EXPECT_TRUE(checkWireParams(WireParams(), &err));
  WireParams p;
  p.head_max_height_m = 1.0;
  EXPECT_FALSE(checkWireParams(p, &err));
  EXPECT_FALSE(err.empty());
  p = WireParams();
  p.confirm_hits = 9;
  EXPECT_FALSE(checkWireParams(p, &err));
}

TEST(WireStage, StampGoingBackwardsStartsFreshTracks) {
  const CameraModel cam = testing_scene::testCamera();
  Scene s;
  addBackground(&s);
  s.add(headWire(5.0), true, true);
  WireStage stage;
  EdgeMap map;
  WireFrameOutput out;
  WireFrameInput in;
  in.gravity_known = in.metric_scale = true;
  in.ground_z_m = 0.0;
  std::set<uint32_t> ids_before;
  for (int k = 0; k < 6; ++k) {
    in.stamp_s = 10.0 + k * kDt;
    in.T_odom_cam = cameraPose({kSpeed * kDt * k, 0, kCamZ});
    testing_scene::renderScene(s, cam, in.T_odom_cam, k, {}, &map);
    stage.process(in, cam, map, &out);
    for (const auto& w : out.wires) ids_before.insert(w.id);
  }
  ASSERT_EQ(ids_before.size(), 1u);
  in.stamp_s = 5.0;  // backwards
  testing_scene::renderScene(s, cam, in.T_odom_cam, 99, {}, &map);
  stage.process(in, cam, map, &out);
  EXPECT_TRUE(out.wires.empty());  // a new, not yet confirmed track
  EXPECT_EQ(out.stats.tracks, 1);
}

// alert_unseen_hold_s: a wire that stops being seen while it is still well inside the field
// of view (here it vanishes from the scene 5 m ahead) is no longer measured, and its alert
// ends after the hold; without the hold only the track's 3 s timeout would end it.
TEST(WireStage, AlertOfAWireNoLongerSeenInViewEnds) {
  constexpr int kVanish = 20;  // frame; the wire is then ~5.1 m ahead
  auto scene_at = [&](int k, std::set<int>* wires) {
    Scene s;
    addBackground(&s);
    if (k < kVanish) {
      wires->insert(static_cast<int>(s.objects.size()));
      s.add(headWire(6.0), true, true);
    }
    return s;
  };
  auto alerts_in = [&](const WireParams& p, int from, int to) {
    const auto log = walk(to, scene_at, WalkOptions(), p);
    int n = 0;
    for (int k = from; k < to; ++k) n += log[k].out.alerts.empty() ? 0 : 1;
    return n;
  };
  WireParams p;
  ASSERT_NEAR(p.alert_unseen_hold_s, 1.0, 0.5);
  EXPECT_GT(alerts_in(p, kVanish - 5, kVanish), 3);  // told while seen
  // Held over the first frames without it (no flicker on a dropout)...
  EXPECT_EQ(alerts_in(p, kVanish, kVanish + 10), 10);
  // ... and ended once unseen longer than the hold (1 s = 30 frames).
  EXPECT_EQ(alerts_in(p, kVanish + 40, kVanish + 60), 0);
  p.alert_unseen_hold_s = 0.0;  // the hold, not the track timeout, ended it
  EXPECT_EQ(alerts_in(p, kVanish + 40, kVanish + 60), 20);
}

TEST(WireStage, OneWireSeenAtTwoDepthsIsToldOnce) {
  // A head wire 6 m ahead, and from frame kGhost on a second line lying just beside its image
  // (9 px lower) at 60 % of its depth, rebuilt every frame from the current camera: one
  // wire's image fitted at two depths (as a thick cable's two edges, or pieces of one wire,
  // can be). Per-point depths only (no triangulation, which would put both on one set of
  // rays). Without the duplicate gate both are told; with it, only the first.
  constexpr int kGhost = 8;
  const auto wire = headWire(6.0);
  auto scene_at = [&](int k, std::set<int>* wires) {
    Scene s;
    addBackground(&s);
    wires->insert(static_cast<int>(s.objects.size()));
    s.add(wire, true, true);
    if (k >= kGhost) {
      // The walk's camera centre at frame k (walk() below).
      const Eigen::Vector3d c(kSpeed * kDt * k, 0.0,
                              kCamZ + 0.02 * std::sin(2 * M_PI * 2.0 * kDt * k));
      std::vector<Eigen::Vector3d> ghost;
      for (const auto& q : wire) {
        const Eigen::Vector3d g = c + 0.6 * (q - c);
        ghost.push_back(g - Eigen::Vector3d(0, 0, 9.0 / 460.0 * (g - c).x()));
      }
      wires->insert(static_cast<int>(s.objects.size()));
      s.add(ghost, true, true);
    }
    return s;
  };
  auto count = [&](const WireParams& p, int* two, int* any) {
    *two = *any = 0;
    for (const Frame& f : walk(50, scene_at, WalkOptions(), p)) {
      *any += f.out.alerts.empty() ? 0 : 1;
      *two += f.out.alerts.size() >= 2 ? 1 : 0;
    }
  };
  WireParams p;
  p.triangulate = false;
  p.alert_duplicate_px = 0.0;
  int two = 0, any = 0;
  count(p, &two, &any);
  ASSERT_GT(two, 5) << "the scene must give two alerts without the gate";
  p.alert_duplicate_px = 12.0;
  int two_gated = 0, any_gated = 0;
  count(p, &two_gated, &any_gated);
  EXPECT_EQ(two_gated, 0);
  EXPECT_GE(any_gated, any - 2);  // the wire is still told
}

}  // namespace
}  // namespace twv

namespace twv {
namespace {

// What the real mapping gives on a thin wire: inverse depths with huge sigma and a strong
// bias toward far. The stage must find the wire from parallax alone (tentative chains ->
// multi-view triangulation) and still report the right distance. With `switching`, the edge
// detector holds only one of the ridge's two edges in two frames out of three (alternately),
// as it does on a 1-2 px wire.
void runWireWithoutUsableDepth(bool switching, const WireParams& params = WireParams()) {
  const auto wire = headWire(6.0);
  const CameraModel cam = testing_scene::testCamera();
  WireStage stage(params);
  EdgeMap map;
  std::vector<int> chain_object;
  int first_confirmed = -1, first_alert = -1, checked = 0;
  for (int k = 0; k < 60; ++k) {
    Scene s;
    addBackground(&s);
    const int wire_obj = static_cast<int>(s.objects.size());
    s.add(wire, true, true);
    const double x = kSpeed * kDt * k;
    const Eigen::Isometry3d T =
        cameraPose({x, 0.0, kCamZ + 0.02 * std::sin(2 * M_PI * 2.0 * kDt * k)}, 0.0, 0.08);
    testing_scene::renderScene(s, cam, T, 500 + k, testing_scene::RenderOptions(), &map,
                               &chain_object);
    int wire_chain = 0;
    for (size_t c = 0; c < map.chains.size(); ++c) {
      if (chain_object[c] != wire_obj) continue;
      // Ridge chains come in pairs (-offset edge, +offset edge).
      const bool drop = switching && k % 3 != 0 && (wire_chain % 2) == (k % 3 == 1 ? 0 : 1);
      ++wire_chain;
      for (int i = map.chains[c].first; i < map.chains[c].first + map.chains[c].num_points; ++i) {
        EdgePoint& e = map.points[i];
        e.inv_depth *= 0.4f;                     // 2.5 x too far
        e.inv_depth_sigma = 1.5f * e.inv_depth;  // and not converged
        if (drop) e.filtered = true;             // this edge not detected in this frame
      }
    }
    WireFrameInput in;
    in.stamp_s = 50.0 + k * kDt;
    in.T_odom_cam = T;
    in.gravity_known = in.metric_scale = true;
    in.ground_z_m = 0.0;
    in.v_odom_mps = Eigen::Vector3d(kSpeed, 0, 0);
    WireFrameOutput out;
    stage.process(in, cam, map, &out);
    EXPECT_EQ(out.stats.fitted_chains, 0);  // no depth fit on the wire at all
    if (first_confirmed < 0 && !out.wires.empty()) first_confirmed = k;
    for (const auto& w : out.wires) {
      EXPECT_LT(distToPolyline(Eigen::Vector3d(6.0, 0.0, 1.8), w.points_odom), 0.25)
          << "frame " << k;
    }
    if (first_alert < 0 && !out.alerts.empty()) first_alert = k;
    if (first_alert >= 0) {
      ASSERT_EQ(out.alerts.size(), 1u) << "frame " << k;
      const double d_true = 6.0 - x;
      EXPECT_NEAR(out.alerts[0].distance_m, d_true, 0.1 * d_true) << "frame " << k;
      EXPECT_EQ(out.alerts[0].level, kLevelHead);
      ++checked;
    }
    for (const EdgePoint& e : map.points)
      if (e.label == kLabelWire) {
        EXPECT_EQ(chain_object[e.chain], wire_obj);
      }
  }
  // Triangulation needs ~0.2 m of walking (5 frames) plus the 3-frame confirmation.
  EXPECT_GE(first_confirmed, 5);
  EXPECT_LE(first_confirmed, 15);
  EXPECT_LE(first_alert, 18);
  EXPECT_GT(checked, 40);
}

TEST(WireStage, FindsAWireWithoutUsableDepthByTriangulation) { runWireWithoutUsableDepth(false); }

TEST(WireStage, TriangulationCopesWithRidgeEdgesComingAndGoing) { runWireWithoutUsableDepth(true); }

// untriangulated_alert_min_distance_m: a triangulated wire is told all the way to contact.
TEST(WireStage, TriangulatedWireIsToldNearWhenUntriangulatedAlertsAreWithheld) {
  WireParams p;
  p.untriangulated_alert_min_distance_m = 6.0;
  runWireWithoutUsableDepth(false, p);
}

// untriangulated_alert_min_distance_m only withholds alerts, and only near: what is told is
// what the default tells, a crossing at least that far is told as by default, and a wire
// never triangulated (multi-view refinement off here) is not told nearer.
TEST(WireStage, UntriangulatedAlertsAreWithheldOnlyNear) {
  WireParams depth_only;
  depth_only.triangulate = false;
  // Crossings from 7 m (5 s at 1.4 m/s) are told: the time-to-contact start limit is tested
  // on its own below.
  depth_only.max_alert_start_ttc_s = 5.0;
  WireParams withheld = depth_only;
  withheld.untriangulated_alert_min_distance_m = 6.0;
  const int frames = 150;  // 7 m of walking, from 9 m to 2 m before the wire
  const auto told = walkPast(headWire(9.0), frames, depth_only);
  const auto gated = walkPast(headWire(9.0), frames, withheld);
  int far_told = 0;
  for (int k = 0; k < frames; ++k) {
    const auto& a = told[k].out.alerts;
    const auto& b = gated[k].out.alerts;
    ASSERT_LE(b.size(), a.size()) << "frame " << k;
    for (const auto& x : b) {
      bool same = false;
      for (const auto& y : a) same = same || (x.id == y.id && x.distance_m == y.distance_m);
      EXPECT_TRUE(same) << "frame " << k;
    }
    for (const auto& y : a)
      if (y.distance_m >= 6.0) {
        ASSERT_EQ(b.size(), a.size()) << "a far alert must be told, frame " << k;
        ++far_told;
      }
  }
  EXPECT_GT(far_told, 10);
  int near_told = 0, near_gated = 0;
  for (int k = 0; k < frames; ++k) {
    for (const auto& y : told[k].out.alerts) near_told += y.distance_m < 6.0;
    for (const auto& y : gated[k].out.alerts) near_gated += y.distance_m < 6.0;
  }
  EXPECT_GT(near_told, 50);  // the default tells the wire up to the end of the walk
  EXPECT_EQ(near_gated, 0);
}

// max_alert_start_ttc_s: while walking, a far crossing starts its alert only once contact is
// that near in time; without the limit it is told as soon as it is confirmed.
TEST(WireStage, FarCrossingStartsItsAlertWithinTheTimeToContactLimit) {
  const int frames = 120;  // 5.6 m of walking, from 9 m to 3.4 m before the wire
  auto first_alert_distance = [&](const WireParams& p) {
    const auto log = walkPast(headWire(9.0), frames, p);
    for (int k = 0; k < frames; ++k)
      if (!log[k].out.alerts.empty()) {
        for (int j = k; j < frames; ++j)
          EXPECT_EQ(log[j].out.alerts.size(), 1u) << "once started it holds, frame " << j;
        return 9.0 - log[k].x_cam;
      }
    return -1.0;
  };
  WireParams p;
  ASSERT_GT(p.max_alert_start_ttc_s, 2.5);
  const double limit_m = p.max_alert_start_ttc_s * kSpeed;  // m ahead at 1.4 m/s
  const double d_limited = first_alert_distance(p);
  p.max_alert_start_ttc_s = 0.0;
  const double d_free = first_alert_distance(p);
  printf("first alert %.2f m ahead with the limit (%.2f m), %.2f m without\n", d_limited, limit_m,
         d_free);
  EXPECT_LE(d_limited, limit_m + 0.1);
  EXPECT_GT(d_limited, limit_m - 0.5);  // told promptly once within the limit
  EXPECT_GT(d_free, limit_m + 0.5);
}

// max_alert_rel_sigma: a track whose curve rests on the map fit alone (no multi-view
// triangulation) starts an alert only if that fit's relative depth sigma is below the limit.
TEST(WireStage, AlertNeedsAMeasuredDepthOrATriangulation) {
  auto alert_frames = [](const WireParams& p) { return alertFrames(headWire(5.0), 50, p); };
  WireParams p;
  p.triangulate = false;
  p.max_alert_rel_sigma = 0.0;  // no limit
  EXPECT_GT(alert_frames(p), 30);
  p.max_alert_rel_sigma = 1e-4;  // below any fit's sigma: nothing measured well enough
  EXPECT_EQ(alert_frames(p), 0);
  p.triangulate = true;  // the rays of several views measure it: told again
  EXPECT_GT(alert_frames(p), 20);
}

}  // namespace
}  // namespace twv
