// Loading of the ground-truth and run folders scored by `evaluate` (yaml-cpp lives here,
// outside the eval library).
#pragma once

#include <string>

#include "thin_wire_vo/core/eval/evaluation.h"

namespace twv {
namespace eval {

// --groundtruth: a folder with groundtruth.tum [+ wires.yaml, mav0/cam0/data.csv] or a
// .tum file (its folder is searched for the optional files).
bool loadGroundTruth(const std::string& path, EvalInput* in, std::string* error);
// --run: trajectory.tum (required), alerts.csv, timing.csv, summary.json (optional).
bool loadRun(const std::string& dir, EvalInput* in, std::vector<std::string>* notes,
             std::string* error);
// EuRoC sensor.yaml T_BS (sensor -> body; the `%YAML:1.0` directive line is skipped).
bool loadEurocTBS(const std::string& path, Eigen::Isometry3d* T_body_sensor, std::string* error);
// Ground truth of a body (IMU) frame -> camera optical frame: T_world_cam = T_world_body T_BS.
void applyBodyToCamera(const Eigen::Isometry3d& T_body_cam, Trajectory* gt);

// wires.yaml in the synth_walk format.
bool loadWiresYaml(const std::string& path, std::vector<GtWire>* wires, std::string* error);

}  // namespace eval
}  // namespace twv
