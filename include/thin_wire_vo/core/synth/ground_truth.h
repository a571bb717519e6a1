// Ground-truth files of a synthetic walk, readable without yaml-cpp (core = Eigen + OpenCV):
//   groundtruth.tum : "# timestamp tx ty tz qx qy qz qw" header, then one line per frame,
//                     camera optical frame in the world (z up, origin on the ground below
//                     the start), t in s.
//   wires.yaml      : exactly the schema below (written by writeWiresYaml; readWiresYaml is
//                     a small dedicated parser for this schema, not a general YAML parser).
//       wires:
//         - id: 0
//           diameter_m: 0.004
//           hazard: true
//           level: head          # head | torso | overhead | low | side
//           points: [[x, y, z], ...]
//           contact_time_s: 12.40   # or null
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

namespace twv::synth {

struct WireGroundTruth {
  int id = 0;
  double diameter_m = 0;
  bool hazard = false;
  std::string level;                     // head | torso | overhead | low | side
  std::vector<Eigen::Vector3d> points;   // world polyline, m
  std::optional<double> contact_time_s;  // absolute timestamp (same clock as the data), s
};

struct TumPose {
  double t = 0;  // s
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  // rotation world <- camera
};

// Writers return false on I/O failure. Readers return false (with a one-line reason in
// *error) on an unreadable or malformed file.
bool writeWiresYaml(const std::string& path, const std::vector<WireGroundTruth>& wires);
bool readWiresYaml(const std::string& path, std::vector<WireGroundTruth>* wires,
                   std::string* error = nullptr);
bool writeTum(const std::string& path, const std::vector<TumPose>& poses);
bool readTum(const std::string& path, std::vector<TumPose>* poses, std::string* error = nullptr);

// Pose at time t by linear/slerp interpolation of a time-sorted trajectory; false if t is
// outside [front.t - tol, back.t + tol].
bool interpolatePose(const std::vector<TumPose>& poses, double t, TumPose* out, double tol = 1e-6);

}  // namespace twv::synth
