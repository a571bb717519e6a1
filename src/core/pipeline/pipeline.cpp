#include "thin_wire_vo/core/pipeline/pipeline.h"

#include <cmath>

#include "thin_wire_vo/core/common/timing.h"

namespace twv {

// First version: input hygiene + edge stage. Tracking, mapping, IMU and wires are added by
// their stages.
struct Pipeline::Impl {
  explicit Impl(const PipelineParams& p) : params(p), detector(p.edges) {}
  PipelineParams params;
  CameraModel cam;
  bool have_cam = false;
  EdgeDetector detector;
  EdgeMap edges;
  double last_stamp = std::numeric_limits<double>::quiet_NaN();
  std::string pending_reset;
};

Pipeline::Pipeline(const PipelineParams& params) : impl_(new Impl(params)) {}
Pipeline::~Pipeline() = default;

bool Pipeline::setCamera(const CameraModel& cam, std::string* error) {
  if (!cam.valid()) {
    if (error) *error = "invalid camera model (size, focal length or distortion not finite/positive)";
    return false;
  }
  const CameraModel& c = impl_->cam;
  const bool changed = !impl_->have_cam || c.width != cam.width || c.height != cam.height ||
                       c.fx != cam.fx || c.fy != cam.fy || c.cx != cam.cx || c.cy != cam.cy;
  impl_->cam = cam;
  impl_->have_cam = true;
  if (changed) reset("camera model changed");
  return true;
}

const CameraModel& Pipeline::camera() const { return impl_->cam; }

void Pipeline::addImu(const ImuSample&) {}

FrameStatus Pipeline::processFrame(double stamp_s, const cv::Mat& gray, FrameResult* out) {
  Impl& m = *impl_;
  if (!m.have_cam) return FrameStatus::kSkippedNoCamera;
  if (gray.empty() || gray.type() != CV_8UC1 || gray.cols != m.cam.width ||
      gray.rows != m.cam.height)
    return FrameStatus::kSkippedBadImage;
  if (!std::isfinite(stamp_s)) return FrameStatus::kSkippedBadImage;
  if (!std::isnan(m.last_stamp)) {
    const double dt = stamp_s - m.last_stamp;
    if (dt == 0.0) return FrameStatus::kSkippedDuplicate;
    if (dt < 0.0) reset("timestamp went backwards");
    else if (dt > m.params.general.max_time_gap_s) reset("timestamp jumped forward");
  }
  m.last_stamp = stamp_s;

  *out = FrameResult();
  out->stamp = stamp_s;
  out->reset_reason = m.pending_reset;
  m.pending_reset.clear();
  Stopwatch total;
  Stopwatch sw;
  m.detector.detect(gray, m.edges);
  m.edges.stamp = stamp_s;
  out->times.edges = sw.ms();
  const EdgeStats& st = m.detector.stats();
  out->edge_points = st.kept_points;
  out->chains = st.chains;
  out->wire_candidate_points = st.wire_candidate_points;
  out->edge_threshold = st.threshold;
  out->state = TrackState::kInit;
  out->times.total = total.ms();
  return FrameStatus::kProcessed;
}

void Pipeline::reset(const std::string& reason) {
  impl_->pending_reset = reason;
  impl_->last_stamp = std::numeric_limits<double>::quiet_NaN();
}

const EdgeMap& Pipeline::edges() const { return impl_->edges; }
const PipelineParams& Pipeline::params() const { return impl_->params; }

}  // namespace twv
