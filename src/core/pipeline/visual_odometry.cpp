#include "thin_wire_vo/core/pipeline/visual_odometry.h"

#include <cmath>
#include <utility>

#include "thin_wire_vo/core/common/timing.h"
#include "undistorter.h"

namespace twv {
// Per frame: input hygiene -> edges -> undistorted points + index -> tracking against the
// keyframe -> mapping keyframe -> image -> keyframe decision -> pose bookkeeping.
// IMU fusion and wires are added on top by Pipeline.
struct VisualOdometry::Impl {
  explicit Impl(const PipelineParams& p)
      : params(p),
        detector(params.edges),
        tracker(params.tracking),
        mapper(params.mapping),
        boot(params.bootstrap) {
    carried_inv_depth = params.mapping.init_inv_depth;
    // The first map's units are chosen: general/camera_height_m, so that they start as metres.
    height_units = params.general.camera_height_m;
  }
  PipelineParams params;
  CameraModel cam;
  bool have_cam = false;
  MotionHook motion_hook;
  EdgeDetector detector;
  Tracker tracker;
  DepthMapper mapper;
  Bootstrap boot;
  Eigen::Isometry3d T_odom_boot = Eigen::Isometry3d::Identity();  // bootstrap keyframe pose
  Undistorter undistorter;

  VoFrame ref;            // keyframe: the frame with depth that the next image is tracked against
  VoFrame work;           // the new frame (swapped into ref when it becomes the keyframe)
  VoFrame* last = &work;  // frame of the last processed image (edges())
  bool have_ref = false;
  bool ever_tracked = false;  // since the last reset: kLost vs kInit
  Eigen::Isometry3d T_odom_ref = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_odom_last = Eigen::Isometry3d::Identity();
  double last_out_stamp = std::numeric_limits<double>::quiet_NaN();
  // Constant-velocity model: last frame-to-frame motion T_cur_prev over motion_dt, and the
  // last tracked frame relative to the keyframe (stamp last_tracked_stamp).
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  double motion_dt = 0.0;
  bool have_motion = false;
  Eigen::Isometry3d T_last_kf = Eigen::Isometry3d::Identity();
  double last_tracked_stamp = 0.0;
  Matrix6d pose_cov = Matrix6d::Zero();      // [t, r] in odom, of the last output pose
  Matrix6d pose_cov_ref = Matrix6d::Zero();  // same, of the keyframe
  double carried_inv_depth;                  // median inverse depth carried across re-inits
  RotationPrior prior;
  bool have_prior = false;
  // Translation prior for the next frame: displacement from t_prior_from (VO frame).
  bool have_t_prior = false;
  double t_prior_from = 0.0;
  Eigen::Vector3d t_prior_dc = Eigen::Vector3d::Zero();
  double t_prior_sigma = 0.0;
  // Ground prior: down in the VO frame, camera height in visual units (<= 0 = unknown).
  Eigen::Vector3d down_vis = Eigen::Vector3d::UnitY();
  double height_units;

  void forgetVo() {
    have_ref = false;
    ever_tracked = false;
    have_motion = false;
    have_prior = false;
    have_t_prior = false;
    ref.has_depth = false;
    boot.stop();
  }
  void prepare(VoFrame* f) {
    undistorter.apply(&f->edges, &f->normal);
    f->buildIndex(params.tracking.pyramid_levels);
    f->has_depth = false;
  }
  // Ground prior of the mapping from a map whose camera pose is T_vis_map.
  void setGround(const Eigen::Isometry3d& T_vis_map) {
    if (params.mapping.ground_prior && height_units > 0)
      mapper.setGround(T_vis_map.linear().transpose() * down_vis, height_units);
    else
      mapper.clearGround();
  }
  int keptPoints(const VoFrame& f) const {
    int n = 0;
    for (const EdgePoint& p : f.edges.points) n += !p.filtered;
    return n;
  }
  // Makes `work` the new reference with a fresh wide-prior map at the carried scale.
  bool reinitialise() {
    if (keptPoints(work) < params.vo.min_init_points) {
      have_ref = false;
      return false;
    }
    if (params.mapping.ground_prior) {
      // Depth prior from the ground plane. With a known camera height in visual units the
      // prior carries the scale itself (the first map: general/camera_height_m, so visual
      // units start as metres); otherwise only its shape is used and the median inverse
      // depth of the last map is kept (no scale jump).
      const Eigen::Vector3d down_cam = T_odom_last.linear().transpose() * down_vis;
      mapper.setGround(down_cam, height_units > 0 ? height_units : 1.0);
      height_units =
          mapper.initializeGround(cam, height_units > 0 ? 0.0 : carried_inv_depth, &work);
      carried_inv_depth = DepthMapper::medianInvDepth(work, 0);
    } else {
      mapper.initialize(carried_inv_depth, &work);
    }
    std::swap(ref, work);
    last = &ref;
    have_ref = true;
    T_odom_ref = T_odom_last;
    T_last_kf = Eigen::Isometry3d::Identity();
    last_tracked_stamp = ref.stamp;
    boot.start(ref, carried_inv_depth);
    T_odom_boot = T_odom_ref;
    return true;
  }
};

VisualOdometry::VisualOdometry(const PipelineParams& params) : impl_(new Impl(params)) {}
VisualOdometry::~VisualOdometry() = default;

void VisualOdometry::setCamera(const CameraModel& cam) {
  impl_->cam = cam;
  impl_->have_cam = true;
  impl_->undistorter.setCamera(cam);
  reset();
}

void VisualOdometry::setRotationPrior(const Eigen::Matrix3d& R_prev_cur, double weight) {
  impl_->prior.R_prev_cur = R_prev_cur;
  impl_->prior.weight = std::max(0.0, weight);
  impl_->have_prior = R_prev_cur.allFinite() && std::isfinite(weight);
}

void VisualOdometry::setTranslationPrior(double t_from_s, const Eigen::Vector3d& dc_vis,
                                         double sigma_vis) {
  Impl& m = *impl_;
  m.have_t_prior =
      std::isfinite(t_from_s) && dc_vis.allFinite() && std::isfinite(sigma_vis) && sigma_vis > 0.0;
  m.t_prior_from = t_from_s;
  m.t_prior_dc = dc_vis;
  m.t_prior_sigma = sigma_vis;
}

double VisualOdometry::trackingReferenceStamp() const {
  return impl_->have_ref ? impl_->ref.stamp : std::numeric_limits<double>::quiet_NaN();
}

void VisualOdometry::setGroundHint(const Eigen::Vector3d& down_vis, double scale_m_per_unit) {
  Impl& m = *impl_;
  if (down_vis.allFinite() && down_vis.norm() > 0.5) m.down_vis = down_vis.normalized();
  if (scale_m_per_unit > 0 && std::isfinite(scale_m_per_unit))
    m.height_units = m.params.general.camera_height_m / scale_m_per_unit;
}

void VisualOdometry::setMotionHook(MotionHook hook) { impl_->motion_hook = std::move(hook); }

void VisualOdometry::rescale(double factor) {
  if (!(factor > 0.0) || !std::isfinite(factor)) return;
  Impl& m = *impl_;
  m.T_odom_ref.translation() *= factor;
  m.T_last_kf.translation() *= factor;
  m.T_odom_last.translation() *= factor;
  m.motion.translation() *= factor;
  m.pose_cov.topRows<3>() *= factor;
  m.pose_cov.leftCols<3>() *= factor;
  m.pose_cov_ref.topRows<3>() *= factor;
  m.pose_cov_ref.leftCols<3>() *= factor;
  m.carried_inv_depth /= factor;
  m.height_units *= factor;
  for (VoFrame* f : {&m.ref, &m.work})
    for (EdgePoint& p : f->edges.points) {
      p.inv_depth /= static_cast<float>(factor);
      p.inv_depth_sigma /= static_cast<float>(factor);
    }
}

void VisualOdometry::processFrame(double stamp_s, const cv::Mat& gray, FrameResult* out) {
  Impl& m = *impl_;
  out->stamp = stamp_s;
  Stopwatch total;
  Stopwatch sw;
  m.detector.detect(gray, m.work.edges);
  m.work.edges.stamp = stamp_s;
  m.work.stamp = stamp_s;
  m.prepare(&m.work);
  m.last = &m.work;
  out->times.edges = sw.ms();
  const EdgeStats& st = m.detector.stats();
  out->edge_points = st.kept_points;
  out->chains = st.chains;
  out->wire_candidate_points = st.wire_candidate_points;
  out->edge_threshold = st.threshold;

  const Eigen::Isometry3d T_odom_prev_out = m.T_odom_last;
  const Eigen::Isometry3d T_odom_ref_before = m.T_odom_ref;
  const double prev_out_stamp = m.last_out_stamp;
  bool tracked = false;
  Matrix6d rel_cov = Matrix6d::Zero();
  if (!m.have_ref) {
    // (Re)initialisation: this frame becomes the reference with a wide-prior map.
    sw.restart();
    out->keyframe = m.reinitialise();
    out->times.mapping = sw.ms();
    out->state = m.ever_tracked ? TrackState::kLost : TrackState::kInit;
  } else {
    sw.restart();
    const double dt = stamp_s - m.ref.stamp;                // since the keyframe
    const double dt_last = stamp_s - m.last_tracked_stamp;  // since the last tracked frame
    // Constant velocity from the last tracked frame, composed with its pose in the keyframe.
    Eigen::Isometry3d guess = m.T_last_kf;
    if (m.have_motion) guess = scaleMotion(m.motion, m.motion_dt, dt_last) * m.T_last_kf;
    const RotationPrior* prior = nullptr;
    if (m.have_prior) {
      guess.linear() = m.prior.R_prev_cur.transpose();
      prior = &m.prior;
    }
    const double tp_scale =
        m.have_motion && m.motion_dt > 0 ? std::max(1.0, dt_last / m.motion_dt) : 1.0;
    // Translation prior (IMU velocity): this camera's centre in the keyframe is the last
    // tracked one's plus the predicted displacement; the guess takes it too.
    TranslationPrior tprior;
    const bool use_t_prior =
        m.have_t_prior && std::abs(m.t_prior_from - m.last_tracked_stamp) < 1e-9 && dt_last > 0;
    // Centre of the last tracked camera in the keyframe and R_kf_vis, for the displacements.
    const Eigen::Vector3d c_last_kf = m.T_last_kf.inverse().translation();
    const Eigen::Matrix3d R_kf_vis = m.T_odom_ref.linear().transpose();
    if (use_t_prior) {
      const Eigen::Vector3d c_cur_kf = c_last_kf + R_kf_vis * m.t_prior_dc;
      guess.translation() = -(guess.linear() * c_cur_kf);
      tprior.t_cur_prev = guess.translation();
      tprior.weight = 1.0 / (m.t_prior_sigma * m.t_prior_sigma);
    }
    TrackingResult tr;
    bool ok = m.tracker.track(m.ref, m.work, m.cam, guess, prior, &tr, tp_scale,
                              use_t_prior ? &tprior : nullptr);
    out->motion_prior = use_t_prior;
    if (!ok && m.params.vo.retry_without_prior && (m.have_motion || prior)) {
      // The motion model may be what failed (sudden stop, turn): retry from the last
      // tracked pose without velocity, then from the keyframe itself.
      TrackingResult tr2;
      if (m.tracker.track(m.ref, m.work, m.cam, m.T_last_kf, nullptr, &tr2, tp_scale * 4) ||
          (!m.T_last_kf.isApprox(Eigen::Isometry3d::Identity()) &&
           m.tracker.track(m.ref, m.work, m.cam, Eigen::Isometry3d::Identity(), nullptr, &tr2,
                           tp_scale * 4))) {
        tr = tr2;
        ok = true;
        out->motion_prior = false;
      }
    }
    out->times.tracking = sw.ms();
    out->tracked_points = tr.used_points;
    out->matched_points = tr.inliers;
    out->tracking_quality = tr.quality;
    out->tracking_rms_px = tr.rms_px;
    sw.restart();
    if (ok) {
      Eigen::Isometry3d T_cur_kf = tr.T_cur_prev;
      bool hooked = false;  // the motion hook gave the motion: mapping takes it as exact
      if (m.motion_hook) {
        Eigen::Isometry3d T_use = T_cur_kf;
        if (m.motion_hook(m.ref.stamp, stamp_s, tr.T_cur_prev, &T_use) &&
            T_use.matrix().allFinite()) {
          T_cur_kf = T_use;
          hooked = true;
        }
      }
      MappingStats ms;
      m.setGround(m.T_odom_ref);
      m.mapper.update(m.ref, T_cur_kf, m.cam, &m.work, &ms, !hooked);
      out->map_matched_points = ms.matched;
      out->depth_updates = ms.updated;
      // The map's estimate of the tracked |t| error (mapping/scale_consistency_pose; the
      // factor is 1 unless the scale consistency ran and corrected this frame).
      if (m.params.mapping.scale_consistency_pose && ms.obs_scale != 1.0)
        T_cur_kf.translation() *= ms.obs_scale;
      Eigen::Isometry3d T_odom_cur = m.T_odom_ref * T_cur_kf.inverse();
      if (dt_last > 0) {
        m.motion = T_cur_kf * m.T_last_kf.inverse();
        m.motion_dt = dt_last;
        m.have_motion = true;
      }
      bool bootstrapped = false;
      if (m.boot.active() && m.boot.offer(m.work, T_odom_cur.inverse() * m.T_odom_boot)) {
        // Young map with enough baseline: re-solve its depths and the recent poses jointly,
        // then map this frame from the refined keyframe.
        BootstrapResult br;
        if (m.boot.solve(m.cam, &br)) {
          const Eigen::Isometry3d T_cur_boot = br.T_frame_kf.back();
          m.setGround(m.T_odom_boot);
          m.mapper.update(m.boot.keyframe(), T_cur_boot, m.cam, &m.work, &ms);
          out->map_matched_points = ms.matched;
          out->depth_updates = ms.updated;
          T_odom_cur = m.T_odom_boot * T_cur_boot.inverse();
          const size_t nb = br.T_frame_kf.size();
          if (nb >= 2 && br.stamps[nb - 1] > br.stamps[nb - 2]) {
            m.motion = T_cur_boot * br.T_frame_kf[nb - 2].inverse();
            m.motion_dt = br.stamps[nb - 1] - br.stamps[nb - 2];
            m.have_motion = true;
          }
          bootstrapped = true;
        }
        out->bootstrapped = bootstrapped;
      }
      rel_cov = tr.cov;
      if (!bootstrapped && dt_last > 0 && T_cur_kf.isApprox(tr.T_cur_prev)) {
        // What the edges alone say about the displacement (the prior removed), in the VO frame.
        const Eigen::Vector3d c_cur_kf = tr.T_cur_prev_visual.inverse().translation();
        out->visual_displacement_vis = R_kf_vis.transpose() * (c_cur_kf - c_last_kf);
        out->visual_from_s = m.last_tracked_stamp;
        out->visual_displacement_valid = out->visual_displacement_vis.allFinite();
      }
      m.T_odom_last = T_odom_cur;
      m.last_tracked_stamp = stamp_s;
      m.ever_tracked = true;
      out->state = TrackState::kTracking;
      tracked = true;
      // Keyframe decision.
      const double rho_kf =
          m.carried_inv_depth > 0 ? m.carried_inv_depth : m.params.mapping.init_inv_depth;
      const VoParams& vp = m.params.vo;
      const double t_rel = T_cur_kf.translation().norm() * rho_kf;
      const double rot = rotationAngle(T_cur_kf.linear());
      // A camera that has not moved since the keyframe keeps it (no frame-to-frame drift
      // while standing), whatever kf_max_translation_rel says.
      const bool still =
          t_rel < vp.kf_still_translation_rel && rot < vp.kf_still_rotation_deg * M_PI / 180.0;
      const bool new_kf = (!still && (t_rel > vp.kf_max_translation_rel ||
                                      rot > vp.kf_max_rotation_deg * M_PI / 180.0)) ||
                          tr.quality < vp.kf_min_quality || dt > vp.kf_max_age_s || bootstrapped;
      if (new_kf) {
        if (ms.median_inv_depth > 0) m.carried_inv_depth = ms.median_inv_depth;
        std::swap(m.ref, m.work);
        m.last = &m.ref;
        m.T_odom_ref = T_odom_cur;
        m.T_last_kf = Eigen::Isometry3d::Identity();
      } else {
        m.last = &m.work;
        m.T_last_kf = T_cur_kf;
      }
      out->keyframe = new_kf;
    } else {
      out->state = m.ever_tracked ? TrackState::kLost : TrackState::kInit;
      // Pose while lost: the motion model for a short while, then hold.
      if (m.have_motion && dt_last <= m.params.vo.extrapolate_window_s)
        m.T_odom_last = m.T_odom_ref * guess.inverse();
      if (dt_last > m.params.vo.recover_window_s) {
        // The last good map is too old: start over from this frame at the carried scale.
        m.have_motion = false;
        m.reinitialise();
      }
    }
    out->times.mapping = sw.ms();
  }
  m.have_prior = false;  // a prior is valid for one frame only
  m.have_t_prior = false;

  // Pose, velocity and covariance outputs.
  out->T_odom_cam = m.T_odom_last;
  const double dt_out = std::isnan(prev_out_stamp) ? 0.0 : stamp_s - prev_out_stamp;
  if (dt_out > 0.0) {
    const Eigen::Isometry3d T_prev_cur = T_odom_prev_out.inverse() * m.T_odom_last;
    out->v_odom_mps = (m.T_odom_last.translation() - T_odom_prev_out.translation()) / dt_out;
    out->w_cam_radps = logSO3(T_prev_cur.linear()) / dt_out;
  }
  const Eigen::Matrix3d R = m.T_odom_last.linear();
  if (tracked) {
    // Relative twist (left perturbation of T_cur_kf) -> right perturbation of T_odom_cur
    // in cam -> [t, r] in odom, on top of the keyframe's covariance (the position error
    // also grows with the keyframe's rotation error times the lever arm).
    Matrix6d F = Matrix6d::Identity();
    F.block<3, 3>(0, 3) = -skew(m.T_odom_last.translation() - T_odom_ref_before.translation());
    Matrix6d G = Matrix6d::Zero();
    G.block<3, 3>(0, 0) = R;
    G.block<3, 3>(3, 3) = R;
    m.pose_cov = F * m.pose_cov_ref * F.transpose() + G * rel_cov * G.transpose();
    if (dt_out > 0.0) {
      Matrix6d Gt = Matrix6d::Zero();
      Gt.block<3, 3>(0, 0) = R;
      Gt.block<3, 3>(3, 3) = Eigen::Matrix3d::Identity();
      // Both this and the previous pose are relative to the keyframe: ~2x the relative cov.
      out->twist_cov = Gt * (2.0 * rel_cov) * Gt.transpose() / (dt_out * dt_out);
    }
  } else {
    // Not tracked: the pose is a guess; grow its uncertainty (1 unit^2/s, 0.1 rad^2/s).
    const double g = std::max(dt_out, 1e-3);
    m.pose_cov.topLeftCorner<3, 3>() += Eigen::Matrix3d::Identity() * g;
    m.pose_cov.bottomRightCorner<3, 3>() += Eigen::Matrix3d::Identity() * 0.1 * g;
    out->twist_cov = Matrix6d::Identity() * 1e3;
  }
  if (out->keyframe) m.pose_cov_ref = m.pose_cov;
  out->pose_cov = m.pose_cov;
  m.last_out_stamp = stamp_s;
  out->median_inv_depth =
      m.have_ref ? m.carried_inv_depth : std::numeric_limits<double>::quiet_NaN();
  out->times.total = total.ms();
}

void VisualOdometry::reset() {
  impl_->last_out_stamp = std::numeric_limits<double>::quiet_NaN();
  impl_->forgetVo();
}

const EdgeMap& VisualOdometry::edges() const { return impl_->last->edges; }
EdgeMap& VisualOdometry::mutableEdges() { return impl_->last->edges; }

}  // namespace twv
