// Data exchanged between the pipeline and its users (ROS layer, process_dataset).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace twv {

// One IMU sample in the IMU frame. gyro rad/s, accel m/s^2 (specific force, includes -g).
struct ImuSample {
  double t = 0.0;  // s
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
};

enum class TrackState : uint8_t { kInit = 0, kTracking = 1, kLost = 2 };
enum class ScaleSource : uint8_t { kNone = 0, kCameraHeight = 1, kImu = 2 };

enum AlertLevel : uint8_t { kLevelTorso = 1, kLevelHead = 2 };

struct WireAlertInfo {
  uint32_t id = 0;  // persistent wire track id
  uint8_t level = kLevelTorso;
  float distance_m = 0.f;   // along the walking direction to the corridor crossing
  float bearing_rad = 0.f;  // closest hazardous point; + = user's left
  float height_m = 0.f;     // above the estimated ground
  float time_to_contact_s = std::numeric_limits<float>::infinity();
  float confidence = 0.f;                    // 0..1
  std::vector<Eigen::Vector3d> points_odom;  // polyline, m
};

struct WireTrack3D {
  uint32_t id = 0;
  std::vector<Eigen::Vector3d> points_odom;  // fitted curve samples, m
  float height_m = 0.f;                      // lowest point above ground, m
  uint8_t level = 0;                         // 0 none, kLevelTorso, kLevelHead
  bool hazard = false;                       // currently in the corridor at torso/head height
  float confidence = 0.f;
};

struct StageTimes {  // ms
  double edges = 0, tracking = 0, mapping = 0, imu = 0, wires = 0, total = 0;
};

struct FrameResult {
  double stamp = 0.0;  // s
  TrackState state = TrackState::kInit;
  std::string reset_reason;  // non-empty on the frame where a reset happened

  // Camera optical frame in odom (odom is gravity aligned once gravity is known).
  Eigen::Isometry3d T_odom_cam = Eigen::Isometry3d::Identity();
  Eigen::Vector3d v_odom_mps = Eigen::Vector3d::Zero();   // linear velocity in odom, m/s
  Eigen::Vector3d w_cam_radps = Eigen::Vector3d::Zero();  // angular velocity in cam, rad/s
  Eigen::Matrix<double, 6, 6> pose_cov = Eigen::Matrix<double, 6, 6>::Identity();  // [t, r] in odom
  Eigen::Matrix<double, 6, 6> twist_cov = Eigen::Matrix<double, 6, 6>::Identity();  // [v, w]

  StageTimes times;
  int edge_points = 0, chains = 0, wire_candidate_points = 0;
  int tracked_points = 0, matched_points = 0;  // tracking: old points warped / inlier matches
  int map_matched_points = 0;  // mapping: new points matched along the epipolar line
  int depth_updates = 0;       // mapping: of which updated by a depth observation
  double median_inv_depth = std::numeric_limits<double>::quiet_NaN();  // 1/visual unit, of the map
  double tracking_rms_px = 0.0;  // px, RMS residual of the tracking inliers
  bool keyframe = false;         // this frame became the VO keyframe
  bool bootstrapped = false;     // the young map was re-solved by the bootstrap bundle here
  double edge_threshold = 0.0;
  double tracking_quality = 0.0;  // 0..1

  ScaleSource scale_source = ScaleSource::kNone;
  double scale = 1.0;             // m per visual unit
  double scale_confidence = 0.0;  // 0..1
  bool gravity_known = false;
  bool imu_active = false;
  int imu_samples_dropped = 0;
  double camera_height_m = std::numeric_limits<double>::quiet_NaN();
  double ground_height_m = std::numeric_limits<double>::quiet_NaN();  // ground z in odom, m
  // Both scale cues (m per visual unit), NaN when unavailable; the one in use is `scale`.
  double scale_imu = std::numeric_limits<double>::quiet_NaN();
  double scale_imu_confidence = 0.0;
  double scale_height = std::numeric_limits<double>::quiet_NaN();
  bool scales_consistent = true;  // false when both cues exist and disagree
  bool rotation_prior = false;    // tracking used the gyro rotation prior this frame
  bool motion_prior = false;      // tracking used the IMU velocity's translation prior
  // Camera displacement (VO frame, visual units) from the last tracked frame (stamp
  // visual_from_s) to this one as the edges alone measure it (without the translation
  // prior), for the velocity filter; valid only when visual_displacement_valid.
  bool visual_displacement_valid = false;
  double visual_from_s = 0.0;
  Eigen::Vector3d visual_displacement_vis = Eigen::Vector3d::Zero();
  std::string imu_warning;  // one line when the IMU is expected but unusable

  std::vector<WireTrack3D> wires;
  std::vector<WireAlertInfo> alerts;  // hazards now (empty = clear)
};

}  // namespace twv
