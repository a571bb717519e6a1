// The 3D wire stage: from the 2D wire-candidate chains of an edge map with inverse depth
// to confirmed, tracked 3D wires in odom and head/torso hazard alerts.
//
// Per frame: (1) each candidate chain with enough stable depths is fitted robustly on a
// plane (vertical once gravity is known: a hanging wire's plane), which gives every chain
// point a depth, then a horizontal line + parabola of height in odom; (2) fragments that
// are not wires are dropped: too steep (poles), entirely near the ground (kerbs, rails,
// painted lines), not one smooth curve, or with background edges at the same depth
// around them (facade/window lines; a wire is isolated in depth from what lies behind
// it); (3) fragments of one wire are merged; (4) observations are associated with tracks
// by 3D curve distance (persistent ids, weights decaying in time so the curve follows wind
// sway), tracks age out; chains without a usable depth fit continue a track if they lie
// on its projection in the image, or are followed as tentatives until the rays of their
// views triangulate (parallax of walking) into a hanging wire; tracks are refined by the
// same multi-view triangulation, which also models the offset of a ridge's two edges so
// views holding one or both edges agree; (5) confirmed wires get the hazard geometry and
// an alert state machine. Points of confirmed wires are labelled kLabelWire in the edge map.
//
// Diagnostics: with the environment variable TWV_WIRE_DUMP=FILE set, every frame's candidate
// chains (fit result, depth counts, image samples), long non-candidate chains and tracks
// (state, hazard geometry) are written to FILE as text (F/C/N/T lines, see writeDump).
//
// Not thread-safe; one instance per pipeline. Call reset() whenever odom is re-defined
// (tracking reset); a change of gravity_known from false to true resets by itself.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/common/edge_map.h"
#include "thin_wire_vo/core/pipeline/types.h"
#include "thin_wire_vo/core/wires/hazard.h"
#include "thin_wire_vo/core/wires/wire_params.h"

namespace twv {

struct WireFrameInput {
  double stamp_s = 0.0;  // s, image stamp
  // Camera optical frame in odom; translation in metres once metric_scale is true.
  Eigen::Isometry3d T_odom_cam = Eigen::Isometry3d::Identity();
  bool gravity_known = false;  // odom z is up (without it: tracks, but no heights, no alerts)
  // EdgePoint::inv_depth and inv_depth_sigma times this = 1/m (1/FrameResult::scale if the
  // map is in visual units; 1 if already metric).
  double inv_depth_scale = 1.0;
  bool metric_scale = false;      // scale known (IMU or camera height): heights mean metres
  double scale_confidence = 1.0;  // 0..1, multiplies the alert confidence
  double ground_z_m =
      std::numeric_limits<double>::quiet_NaN();  // ground height in odom under the camera
  // m, mount height: ground = camera z - this when ground_z_m is NaN or disagrees with it by
  // more than WireParams::max_ground_disagreement_m.
  double camera_height_m = 1.3;
  Eigen::Vector3d v_odom_mps = Eigen::Vector3d::Zero();  // walking velocity in odom, m/s
};

struct WireStageStats {
  int candidate_chains = 0;  // chains labelled wire candidate
  int fitted_chains = 0;     // with enough depth and a consistent plane fit
  int rejected_ground = 0, rejected_vertical = 0, rejected_shape = 0;
  int observations = 0;        // after fragment merging
  int image_associations = 0;  // chains without depth fit that continued a track (image gate)
  int loose_chains = 0;        // candidate chains without a usable depth fit
  int tentatives = 0;          // chains followed in the image, not yet triangulated
  int promoted = 0;            // tentatives triangulated into new tracks this frame
  int tracks = 0, confirmed = 0, alerts = 0;
  int wire_points = 0;  // points labelled kLabelWire
  double ms = 0.0;      // wall time of process(), ms
};

struct WireFrameOutput {
  std::vector<WireTrack3D> wires;     // confirmed wires (odom curve samples)
  std::vector<WireAlertInfo> alerts;  // active alerts (empty = clear)
  WireStageStats stats;
};

// Checks ranges of the parameters; false + one-line reason if invalid.
bool checkWireParams(const WireParams& p, std::string* error);

class WireStage {
 public:
  explicit WireStage(const WireParams& params = WireParams());
  ~WireStage();
  WireStage(const WireStage&) = delete;
  WireStage& operator=(const WireStage&) = delete;

  // edges: candidate chains are read, labels of confirmed wire points set to kLabelWire
  // (an old kLabelWire is treated as a candidate). An invalid camera gives an empty
  // output. Stamps going backwards reset the tracks.
  void process(const WireFrameInput& in, const CameraModel& cam, EdgeMap& edges,
               WireFrameOutput* out);
  void reset();
  const WireParams& params() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace twv
