#include "thin_wire_vo/core/pipeline/pipeline.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "thin_wire_vo/core/common/lie.h"
#include "thin_wire_vo/core/common/timing.h"
#include "thin_wire_vo/core/imu/imu_fusion.h"
#include "thin_wire_vo/core/pipeline/visual_odometry.h"
#include "thin_wire_vo/core/wires/wire_stage.h"

namespace twv {
namespace {

ImuFusionOptions fusionOptions(const PipelineParams& p) {
  ImuFusionOptions o;
  o.use_imu = p.general.use_imu;
  o.camera_height_m = p.general.camera_height_m;
  o.camera_height_sigma_m = p.general.camera_height_sigma_m;
  o.no_imu_warning_s = p.general.no_imu_warning_s;
  return o;
}

}  // namespace

// Per frame: input hygiene -> gyro rotation prior -> visual odometry (vis frame, visual
// units) -> IMU fusion (gravity-aligned odom, metric scale, ground) -> wires + alerts.
// The VO stays in its own frame and units: odom orientation = R_odom_vis * R_vis_cam, and
// odom positions integrate the visual increments at the current scale (m per visual unit).
// Integrating, rather than re-expressing the whole trajectory with the latest scale, keeps
// odom continuous (no jumps when the scale estimate moves) and follows the slow scale drift
// of monocular VO: each stretch of the path gets the scale measured while it was walked.
struct Pipeline::Impl {
  explicit Impl(const PipelineParams& p)
      : params(p), vo(p), fusion(p.imu, p.ground, fusionOptions(p)), wires(p.wires) {}
  PipelineParams params;
  CameraModel cam;
  bool have_cam = false;
  VisualOdometry vo;
  ImuFusion fusion;
  WireStage wires;
  double last_stamp = std::numeric_limits<double>::quiet_NaN();
  std::string pending_reset;
  bool have_odom_prev = false;
  Eigen::Vector3d p_vis_prev = Eigen::Vector3d::Zero();   // visual units, last VO position
  Eigen::Vector3d p_odom_prev = Eigen::Vector3d::Zero();  // m, last odom position
  std::vector<Eigen::Vector3d> ground_pts;                // reused buffers
  std::vector<double> ground_w;

  // 3D edge points of the current frame in the vis frame for the ground-plane estimator.
  void groundPoints(const EdgeMap& edges, const Eigen::Isometry3d& T_vis_cam) {
    ground_pts.clear();
    ground_w.clear();
    for (const EdgePoint& p : edges.points) {
      if (p.filtered || p.centre_line || !(p.inv_depth > 0.f) || !(p.inv_depth_sigma > 0.f) ||
          p.matches < 2)
        continue;
      if (p.inv_depth_sigma > 0.3f * p.inv_depth) continue;
      const Eigen::Vector2d xn = cam.pixelToNormalized(p.pos_undist_px.cast<double>());
      ground_pts.push_back(T_vis_cam * (Eigen::Vector3d(xn.x(), xn.y(), 1.0) / p.inv_depth));
      const double rel = p.inv_depth_sigma / p.inv_depth;
      ground_w.push_back(1.0 / (0.01 + rel * rel));
    }
  }
};

Pipeline::Pipeline(const PipelineParams& params) : impl_(new Impl(params)) {}
Pipeline::~Pipeline() = default;

bool Pipeline::setCamera(const CameraModel& cam, std::string* error) {
  if (!cam.valid()) {
    if (error)
      *error = "invalid camera model (size, focal length or distortion not finite/positive)";
    return false;
  }
  const CameraModel& c = impl_->cam;
  const bool changed = !impl_->have_cam || c.width != cam.width || c.height != cam.height ||
                       c.fx != cam.fx || c.fy != cam.fy || c.cx != cam.cx || c.cy != cam.cy ||
                       c.k1 != cam.k1 || c.k2 != cam.k2 || c.p1 != cam.p1 || c.p2 != cam.p2 ||
                       c.k3 != cam.k3;
  const bool first = !impl_->have_cam;
  impl_->cam = cam;
  impl_->have_cam = true;
  if (changed) {
    impl_->vo.setCamera(cam);
    impl_->wires.reset();
    // The first model is not a change: no reset is reported for it.
    if (!first) impl_->pending_reset = "camera model changed";
  }
  return true;
}

const CameraModel& Pipeline::camera() const { return impl_->cam; }

void Pipeline::addImu(const ImuSample& s) {
  if (impl_->params.general.use_imu) impl_->fusion.addSample(s);
}

void Pipeline::setImuExtrinsic(const Eigen::Isometry3d& T_cam_imu) {
  impl_->fusion.setExtrinsic(T_cam_imu);
}

const Eigen::Isometry3d& Pipeline::imuExtrinsic() const { return impl_->fusion.extrinsic(); }

void Pipeline::setMotionHook(VisualOdometry::MotionHook hook) {
  impl_->vo.setMotionHook(std::move(hook));
}

void Pipeline::rescale(double factor) {
  if (!(factor > 0.0) || !std::isfinite(factor)) return;
  impl_->vo.rescale(factor);
  impl_->p_vis_prev *= factor;
  impl_->p_odom_prev *= factor;  // the whole trajectory, as the VO's
  impl_->fusion.rescaleVisual(factor);
}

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
    if (dt < 0.0) {
      // A replay loop or a clock reset: IMU samples of the old timeline are meaningless now.
      reset("timestamp went backwards");
      m.fusion.reset();
    } else if (dt > m.params.general.max_time_gap_s) {
      reset("timestamp jumped forward");
    }
  }
  m.last_stamp = stamp_s;

  *out = FrameResult();
  out->stamp = stamp_s;
  out->reset_reason = m.pending_reset;
  m.pending_reset.clear();
  Stopwatch total;

  // Gyro rotation from the tracking reference (keyframe) to this image.
  Stopwatch sw;
  const double t_ref = m.vo.trackingReferenceStamp();
  if (m.params.general.use_imu && std::isfinite(t_ref)) {
    Eigen::Matrix3d R_ref_cur;
    if (m.fusion.rotationPrior(t_ref, stamp_s, &R_ref_cur)) {
      // Information of the integrated rotation (1/rad^2): the bias uncertainty grows
      // linearly with the interval, white gyro noise with its square root (~200 Hz
      // samples), plus a floor for camera-IMU sync and extrinsic errors. The visual
      // residuals are normalised by their pixel sigma, so this weighs the gyro against
      // the edges on the same footing: a well-initialised gyro dominates blurry frames.
      // gyro_prior_gain corrects the edges' overcounted (correlated) information: measured
      // on the synthetic suite (seed 1), gains 30-1000 cut the mean Sim(3) ATE from 5.3 %
      // to ~2-4 %; a weak prior lets depth errors bend the rotation (bas-relief drift).
      // The default 10 (session 9, with mapping/scale_consistency) costs some Sim(3) ATE
      // (2.66 -> 2.91 % over seeds 1-10) for a steadier metric scale (see ImuParams).
      // Until the bias is initialised (still period or visual rotations) it is unknown
      // within its prior sigma, the same error in every frame: the prior then gets that
      // sigma and no gain (an overconfident biased gyro bends the pose: a still EuRoC
      // camera drifted 0.15 m in its first 0.85 s, rotation traded for translation).
      const bool bias_known = m.fusion.state().gyro_bias_sigma_radps > 0.0;
      const double dt = std::abs(stamp_s - t_ref);
      const double b = (bias_known ? m.fusion.state().gyro_bias_sigma_radps
                                   : m.params.imu.gyro_bias_sigma_radps) *
                       dt;
      const double n = m.params.imu.gyro_noise_radps;
      const double var = b * b + n * n * dt * 0.005 + 3e-4 * 3e-4;
      const double gain = bias_known ? std::max(0.0, m.params.imu.gyro_prior_gain) : 1.0;
      m.vo.setRotationPrior(R_ref_cur, gain / var);
      out->rotation_prior = true;
    }
  }
  // Ground hint for the VO's depth priors: gravity once known (else the VO assumes a
  // level camera) and the metric scale in use (camera height in visual units).
  {
    const ImuFusionState& fs = m.fusion.state();
    const Eigen::Vector3d down_vis =
        fs.gravity_known ? Eigen::Vector3d(fs.R_odom_vis.transpose() * -Eigen::Vector3d::UnitZ())
                         : Eigen::Vector3d(Eigen::Vector3d::Zero());
    const double scale =
        fs.scale_source != ScaleSource::kNone ? fs.scale : std::numeric_limits<double>::quiet_NaN();
    m.vo.setGroundHint(down_vis, scale);
  }
  // Translation prior from the IMU velocity (imu/velocity_prior), from the last frame.
  if (m.params.general.use_imu) {
    Eigen::Vector3d dc_vis;
    double sigma_vis = 0.0;
    const double t_last = m.fusion.state().t_cam;
    if (m.fusion.motionPrior(t_last, stamp_s, &dc_vis, &sigma_vis))
      m.vo.setTranslationPrior(t_last, dc_vis, sigma_vis);
  }
  double imu_ms = sw.ms();

  m.vo.processFrame(stamp_s, gray, out);
  if (out->visual_displacement_valid)
    m.fusion.setVisualDisplacement(out->visual_from_s, out->visual_displacement_vis);
  const Eigen::Isometry3d T_vis_cam = out->T_odom_cam;
  const Eigen::Vector3d v_vis = out->v_odom_mps;
  const bool tracked = out->state == TrackState::kTracking;

  // IMU fusion: gravity, scale, ground.
  sw.restart();
  m.groundPoints(m.vo.edges(), T_vis_cam);
  const ImuFusionState& st =
      m.fusion.update(stamp_s, T_vis_cam, tracked, &m.ground_pts, &m.ground_w);
  m.fusion.fill(out);
  out->scale_imu =
      st.imu_scale.valid ? st.imu_scale.scale : std::numeric_limits<double>::quiet_NaN();
  out->scale_imu_confidence = st.imu_scale.valid ? st.imu_scale.confidence : 0.0;
  out->scale_height = st.scale_from_height;
  out->scales_consistent = st.scales_consistent;
  out->imu_warning = st.warning;

  // odom = R_odom_vis * scale * vis.
  double s = st.scale > 0.0 && std::isfinite(st.scale) ? st.scale : 1.0;
  if (st.scale_source != ScaleSource::kImu && !m.params.general.camera_height_scale) {
    // Visual units on request (monocular evaluation): no camera-height scale.
    s = 1.0;
    out->scale = 1.0;
    out->scale_source = ScaleSource::kNone;
    out->scale_confidence = 0.0;
  }
  const Eigen::Matrix3d& R_ov = st.R_odom_vis;
  Eigen::Isometry3d T_odom_cam = Eigen::Isometry3d::Identity();
  T_odom_cam.linear() = R_ov * T_vis_cam.linear();
  if (!m.have_odom_prev) {
    m.p_odom_prev = s * (R_ov * T_vis_cam.translation());
    m.have_odom_prev = true;
  } else {
    m.p_odom_prev += s * (R_ov * (T_vis_cam.translation() - m.p_vis_prev));
  }
  m.p_vis_prev = T_vis_cam.translation();
  T_odom_cam.translation() = m.p_odom_prev;
  out->T_odom_cam = T_odom_cam;
  out->v_odom_mps = s * (R_ov * v_vis);
  Matrix6d G = Matrix6d::Zero();  // [t, r] in vis (visual units) -> odom (m)
  G.topLeftCorner<3, 3>() = s * R_ov;
  G.bottomRightCorner<3, 3>() = R_ov;
  out->pose_cov = G * out->pose_cov * G.transpose();
  Matrix6d Gt = Matrix6d::Identity();  // [v, w]: v in odom, w stays in cam
  Gt.topLeftCorner<3, 3>() = s * R_ov;
  out->twist_cov = Gt * out->twist_cov * Gt.transpose();
  imu_ms += sw.ms();
  out->times.imu = imu_ms;

  // Wires.
  WireFrameInput win;
  win.stamp_s = stamp_s;
  win.T_odom_cam = T_odom_cam;
  win.gravity_known = st.gravity_known;
  win.inv_depth_scale = 1.0 / s;
  win.metric_scale = out->scale_source != ScaleSource::kNone;
  win.scale_confidence = st.scale_confidence;
  // Ground under the camera in this odom: the camera height (metric, current scale) below
  // the integrated camera position. The fusion's own ground z lives on its visual-unit
  // trajectory times the current scale, which drifts away from the integrated odom z when
  // the scale moves.
  const double ground_z = std::isfinite(st.camera_height_m)
                              ? T_odom_cam.translation().z() - st.camera_height_m
                              : st.ground_height_m;
  out->ground_height_m = ground_z;
  win.ground_z_m = ground_z;
  win.camera_height_m = m.params.general.camera_height_m;
  win.v_odom_mps = out->v_odom_mps;
  WireFrameOutput wout;
  m.wires.process(win, m.cam, m.vo.mutableEdges(), &wout);
  out->wires = std::move(wout.wires);
  out->alerts = std::move(wout.alerts);
  out->times.wires = wout.stats.ms;
  out->times.total = total.ms();
  return FrameStatus::kProcessed;
}

void Pipeline::reset(const std::string& reason) {
  impl_->pending_reset = reason;
  impl_->last_stamp = std::numeric_limits<double>::quiet_NaN();
  impl_->vo.reset();
  impl_->wires.reset();
}

const EdgeMap& Pipeline::edges() const { return impl_->vo.edges(); }
const PipelineParams& Pipeline::params() const { return impl_->params; }

}  // namespace twv
