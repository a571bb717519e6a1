// Hazard geometry of a wire relative to the walking user, and the per-wire alert state
// machine (persistence on the way in, hold on the way out).
//
// Walking frame (all in odom, gravity aligned): origin = camera position; forward = unit
// horizontal walking direction (low-passed velocity, or the camera heading while
// standing); left = up x forward. A point p has forward coordinate a = (p - o).forward,
// lateral b = (p - o).left (+ = the user's left) and height h = p.z - ground_z.
// bearing = atan2(b, a): 0 straight ahead, + to the left, rad.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/wires/wire_fit.h"
#include "thin_wire_vo/core/wires/wire_params.h"

namespace twv {

struct WalkingFrame {
  Eigen::Vector3d origin_odom = Eigen::Vector3d::Zero();    // m
  Eigen::Vector3d forward_odom = Eigen::Vector3d::UnitX();  // unit, horizontal
  Eigen::Vector3d left_odom = Eigen::Vector3d::UnitY();     // unit, horizontal
  double speed_mps = 0.0;      // along forward; 0 when the heading fallback is used
  bool from_velocity = false;  // false: camera heading (standing)
};

// Walking frame from the horizontal velocity if |v_xy| >= min_speed_mps, else from the
// camera's optical axis projected on the horizontal plane. false (frame untouched) if
// neither defines a direction (standing and looking straight up/down).
bool makeWalkingFrame(const Eigen::Isometry3d& T_odom_cam, const Eigen::Vector3d& v_odom_mps,
                      double min_speed_mps, WalkingFrame* wf);

struct HazardGeometry {
  bool hazard = false;       // part of the wire is in the corridor, ahead, in a hazard band
  bool passed = false;       // the wire's corridor part at hazard height is behind the user
  bool in_corridor = false;  // some part of the wire's extent is inside the corridor (any height)
  uint8_t level = 0;         // kLevelTorso / kLevelHead (types.h) when hazard
  double distance_m =
      std::numeric_limits<double>::quiet_NaN();  // along forward to the crossing, >= 0
  double bearing_rad = std::numeric_limits<double>::quiet_NaN();  // of the closest hazardous point
  double height_m = std::numeric_limits<double>::quiet_NaN();     // above ground at the crossing
  double time_to_contact_s = std::numeric_limits<double>::infinity();
  // The contact point on the curve (odom, m), NaN unless hazard.
  Eigen::Vector3d contact_odom =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  double min_height_m =
      std::numeric_limits<double>::quiet_NaN();  // lowest corridor point (or whole curve)
};

// Where a wire curve meets the corridor (half width + margin). The contact point is the
// crossing of the walking line (b = 0) when it is at hazard height, else the nearest
// hazardous point ahead; time to contact = distance / speed (+inf when standing or not
// approaching).
HazardGeometry evaluateHazard(const WireCurve& curve, const WalkingFrame& wf, double ground_z_m,
                              const WireParams& p);

// Whether p_cam (camera optical frame, m) lies at least min_depth_m in front of the camera
// and projects inside its image, margin_px away from the borders (false for NaN).
bool pointInImage(const Eigen::Vector3d& p_cam, const CameraModel& cam, double min_depth_m,
                  double margin_px);

// Alert persistence for one wire track.
class AlertStateMachine {
 public:
  // observed_hazard: the wire was observed this frame and its geometry is hazardous.
  // Returns whether the alert is active after this frame.
  bool update(double stamp_s, bool confirmed, bool observed_hazard, const HazardGeometry& geo,
              double confidence, const WireParams& p);
  // The start conditions of update() besides confirmation and hazard geometry that fail for
  // this frame's evidence (after update(), whose history then holds the frame), as bits
  // (0: all met). Values as in the wire stage's debug dump.
  enum StartBlock : uint32_t { kLowConfidence = 16, kFewHits = 32, kTooNear = 64, kTooFar = 512 };
  uint32_t startBlocks(const HazardGeometry& geo, double confidence, const WireParams& p) const;
  bool active() const { return active_; }
  // Geometry reported while active (the last hazardous one during a hold).
  const HazardGeometry& reported() const { return reported_; }
  int recentHits(int window) const;
  void clear() { *this = AlertStateMachine(); }

 private:
  uint32_t history_ = 0;  // bit i: hazardous observation i frames ago
  bool active_ = false;
  double last_hazard_stamp_ = -std::numeric_limits<double>::infinity();
  double at_contact_stamp_ =
      std::numeric_limits<double>::quiet_NaN();  // s, since when the distance told is ~0
  static constexpr double kAtContactM = 0.05;    // m, "at the wire"
  HazardGeometry reported_;
};

}  // namespace twv
