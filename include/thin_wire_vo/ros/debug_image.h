// Debug overlay for ~debug_image (OpenCV only; built only when someone subscribes).
#pragma once

#include <opencv2/core.hpp>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/common/edge_map.h"
#include "thin_wire_vo/core/pipeline/types.h"

namespace twv {

// gray (CV_8UC1) -> BGR overlay: edge points coloured by depth (red near .. blue far, log
// scale 0.5-20 m) or, without depth, by chain; 2D wire candidates yellow, confirmed wire
// points magenta; 3D wires projected with their level colour; alert text on top, a status
// line at the bottom.
void drawDebugImage(const cv::Mat& gray, const EdgeMap& edges, const FrameResult& result,
                    const CameraModel& cam, cv::Mat* bgr);

}  // namespace twv
