// The whole per-frame pipeline, shared by the nodelet and process_dataset:
// edges -> tracking -> mapping -> IMU fusion -> wires -> alerts.
// Input hygiene (timestamps, image sanity) lives here so both front ends behave alike.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/common/edge_map.h"
#include "thin_wire_vo/core/common/params.h"
#include "thin_wire_vo/core/edges/edge_detector.h"
#include "thin_wire_vo/core/pipeline/types.h"

namespace twv {

struct GeneralParams {
  bool use_imu = true;               // fuse the IMU when samples arrive (never blocks without)
  double max_time_gap_s = 1.0;       // s, a larger forward jump between frames resets
  double camera_height_m = 1.3;      // m, nominal camera height above ground (scale fallback)

  template <class V>
  void visit(V& v) {
    v("use_imu", use_imu, "fuse the IMU when samples arrive; without samples runs visual-only");
    v("max_time_gap_s", max_time_gap_s, "s, a forward time jump larger than this resets tracking");
    v("camera_height_m", camera_height_m, "m, nominal camera height above the ground (scale fallback without IMU)");
  }
};

struct PipelineParams {
  GeneralParams general;
  EdgeParams edges;
  // Further stage groups (tracking, mapping, imu, wires) are added by their stages.

  template <class V>
  void visit(V& v) {
    visitGroup(v, "general", general);
    visitGroup(v, "edges", edges);
  }
};

enum class FrameStatus {
  kProcessed,         // FrameResult filled; publish everything (alerts included)
  kSkippedDuplicate,  // same stamp as the previous frame
  kSkippedBadImage,   // empty / wrong type image
  kSkippedNoCamera,   // no valid camera model yet
};

class Pipeline {
 public:
  explicit Pipeline(const PipelineParams& params);
  ~Pipeline();

  // Sets intrinsics; a change of size or intrinsics re-initialises. false + reason if invalid.
  bool setCamera(const CameraModel& cam, std::string* error);
  const CameraModel& camera() const;

  // IMU sample in the IMU frame; any order, validated (NaN/Inf dropped and counted).
  void addImu(const ImuSample& s);

  // gray: CV_8UC1. Fills *out when kProcessed.
  FrameStatus processFrame(double stamp_s, const cv::Mat& gray, FrameResult* out);

  // Forget motion and depth (keeps camera, IMU calibration and edge threshold).
  void reset(const std::string& reason);

  // Edge map of the last processed frame (points with depth, labels).
  const EdgeMap& edges() const;
  const PipelineParams& params() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace twv
