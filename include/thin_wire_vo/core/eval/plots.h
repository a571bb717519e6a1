// Evaluation plots drawn with OpenCV (no Python): trajectory top view and alert timeline.
#pragma once

#include <opencv2/core.hpp>

#include "thin_wire_vo/core/eval/evaluation.h"

namespace twv {
namespace eval {

// Top view (world x-y): GT path, aligned estimate, wires coloured by level (hazard wires
// thick and labelled), alerts marked at the GT camera position where they were raised.
cv::Mat plotTopView(const EvalInput& in, const EvalReport& r);

// Alert distance vs time: per hazard wire its GT crossing-distance curve and contact time,
// alert rows coloured by associated wire (false alerts as black crosses).
cv::Mat plotAlertTimeline(const EvalInput& in, const EvalReport& r, const WireEvalParams& params);

}  // namespace eval
}  // namespace twv
