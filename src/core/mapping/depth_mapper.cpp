#include "thin_wire_vo/core/mapping/depth_mapper.h"

#include <algorithm>
#include <cmath>

namespace twv {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A fresh state for point p of a new map: no match yet; filtered points get no depth.
// Returns whether p is kept (to be given a depth).
inline bool resetPoint(EdgePoint& p) {
  p.matches = 0;
  p.match_id = -1;
  if (!p.filtered) return true;
  p.inv_depth = p.inv_depth_sigma = std::numeric_limits<float>::quiet_NaN();
  return false;
}

inline bool validDepth(const EdgePoint& p) {
  return !p.filtered && std::isfinite(p.inv_depth) && std::isfinite(p.inv_depth_sigma) &&
         p.inv_depth_sigma > 0.f;
}

}  // namespace

DepthMapper::DepthMapper(const MappingParams& params) : params_(params) {
  cos_match_ = std::cos(params_.max_grad_angle_deg * kPi / 180.0);
  cos_reg_ = std::cos(params_.reg_max_angle_deg * kPi / 180.0);
}

void DepthMapper::initialize(double inv_depth, VoFrame* f) const {
  const float rho = static_cast<float>(inv_depth);
  const float sigma = static_cast<float>(params_.init_sigma_rel * inv_depth);
  for (EdgePoint& p : f->edges.points) {
    if (!resetPoint(p)) continue;
    p.inv_depth = rho;
    p.inv_depth_sigma = sigma;
  }
  f->has_depth = true;
}

void DepthMapper::setGround(const Eigen::Vector3d& down_cam, double height_units) {
  const double n = down_cam.norm();
  ground_valid_ = params_.ground_prior && n > 0.5 && std::isfinite(n) && height_units > 0.0 &&
                  std::isfinite(height_units);
  if (!ground_valid_) return;
  ground_down_ = down_cam / n;
  ground_height_ = height_units;
}

double DepthMapper::groundInvDepth(const Eigen::Vector3d& ray, const Eigen::Vector3d& down,
                                   double h) const {
  // A point at z-depth Z along ray r is Z (down . r) below the camera: on the ground when
  // that equals h. Anything on the ray below the horizon is at most that far; <= 0 at or
  // above the horizon.
  return down.dot(ray) / h;
}

double DepthMapper::initializeGround(const CameraModel& cam, double median_inv_depth, VoFrame* f) {
  if (!ground_valid_) {
    const double rho = median_inv_depth > 0 ? median_inv_depth : params_.init_inv_depth;
    initialize(rho, f);
    return 0.0;
  }
  // Points that do not meet the ground nearer (walls, objects, the sky) get a typical
  // depth of a few camera heights.
  const double rho_far = 1.0 / (params_.ground_prior_max_depth_heights * ground_height_);
  for (EdgePoint& p : f->edges.points) {
    if (!resetPoint(p)) continue;
    const Eigen::Vector2d xn = cam.pixelToNormalized(p.pos_undist_px.cast<double>());
    p.inv_depth =
        static_cast<float>(std::max(rho_far, groundInvDepth(Eigen::Vector3d(xn.x(), xn.y(), 1.0),
                                                            ground_down_, ground_height_)));
    p.inv_depth_sigma = p.inv_depth;  // valid for the median below; set after scaling
  }
  // Scaled to the requested median (scale kept); sigma relative to the inverse depth,
  // tighter on the ground.
  const double med = medianInvDepth(*f, 0);
  const double k = median_inv_depth > 0 && med > 0 ? median_inv_depth / med : 1.0;
  for (EdgePoint& p : f->edges.points) {
    if (p.filtered) continue;
    p.inv_depth = static_cast<float>(
        std::min(params_.max_inv_depth, std::max(params_.min_inv_depth, k * p.inv_depth)));
    const bool on_ground = p.inv_depth > 1.0001 * k * rho_far;
    p.inv_depth_sigma = static_cast<float>(
        (on_ground ? params_.ground_prior_sigma_rel : params_.init_sigma_rel) * p.inv_depth);
  }
  f->has_depth = true;
  ground_height_ /= k;  // rho x k = the same ground at height h / k
  return ground_height_;
}

double DepthMapper::medianInvDepth(const VoFrame& f, int min_matches) {
  std::vector<float> v;
  v.reserve(f.edges.points.size());
  for (const EdgePoint& p : f.edges.points)
    if (validDepth(p) && p.matches >= min_matches) v.push_back(p.inv_depth);
  if (v.size() < 20) {
    v.clear();
    for (const EdgePoint& p : f.edges.points)
      if (validDepth(p)) v.push_back(p.inv_depth);
  }
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

void DepthMapper::update(const VoFrame& prev, const Eigen::Isometry3d& T_cur_prev,
                         const CameraModel& cam, VoFrame* cur, MappingStats* stats,
                         bool correct_scale) {
  // scale_consistency: the observations are deferred until their vote on the |t| error.
  const bool vote = params_.scale_consistency && correct_scale;
  MappingStats st;
  const Eigen::Matrix3d R = T_cur_prev.linear();
  const Eigen::Vector3d t = T_cur_prev.translation();
  const Eigen::Matrix3d Rt = R.transpose();
  const Eigen::Vector3d B = -(Rt * t);  // prev-frame ray offset per unit rho (see below)
  const double fx = cam.fx, fy = cam.fy, cx = cam.cx, cy = cam.cy;
  const int W = cur->edges.width, H = cur->edges.height;
  const std::vector<EdgePoint>& old_pts = prev.edges.points;
  std::vector<EdgePoint>& pts = cur->edges.points;
  const float ratio = static_cast<float>(params_.max_grad_ratio);
  const float cmatch = static_cast<float>(cos_match_);
  // A thin line's centre point (edges/ridge_lines.h) matches only its kind: its "gradient" is
  // the line normal, not comparable with a DoG edge's.
  auto compatible = [&](const Eigen::Vector2f& n_new, float g_new, bool centre, int j) {
    if (old_pts[j].centre_line != centre || prev.normal[j].dot(n_new) < cmatch) return false;
    const float g = old_pts[j].grad_norm;
    return !(g > ratio * g_new || g_new > ratio * g);
  };

  // 1. Propagate the old map through the motion and splat it on the new image: the
  //    forward-warped depth is the prior that bounds each new point's epipolar search.
  if (W != grid_w_ || H != grid_h_) {
    grid_w_ = W;
    grid_h_ = H;
    warp_grid_.assign(static_cast<size_t>(W) * H, -1);
    warp_touched_.clear();
  }
  for (int c : warp_touched_) warp_grid_[c] = -1;
  warp_touched_.clear();
  prop_rho_.assign(old_pts.size(), std::numeric_limits<float>::quiet_NaN());
  prop_sigma_.assign(old_pts.size(), std::numeric_limits<float>::quiet_NaN());
  const double pn = params_.process_noise_rel;
  // Old point j through the motion (R, tt): its inverse depth and sigma in the new frame
  // (prop_rho_, prop_sigma_); q = rho_old x the point in the new frame. false: behind.
  auto propagate = [&](size_t j, const Eigen::Vector3d& tt, Eigen::Vector3d* q) {
    const EdgePoint& p = old_pts[j];
    const Eigen::Vector3d ray((p.pos_undist_px.x() - cx) / fx, (p.pos_undist_px.y() - cy) / fy,
                              1.0);
    const Eigen::Vector3d Rr = R * ray;
    *q = Rr + tt * p.inv_depth;
    if (q->z() < 1e-6) return false;
    const double rho_c = p.inv_depth / q->z();
    const double d = Rr.z() / (q->z() * q->z());  // d rho_cur / d rho_old
    const double s = d * p.inv_depth_sigma;
    prop_rho_[j] = static_cast<float>(rho_c);
    prop_sigma_[j] = static_cast<float>(std::sqrt(s * s + pn * pn * rho_c * rho_c) + 1e-6);
    return true;
  };
  for (size_t j = 0; j < old_pts.size(); ++j) {
    if (!validDepth(old_pts[j])) continue;
    Eigen::Vector3d q;
    if (!propagate(j, t, &q)) continue;
    // + 0.5: pixel centres are at integer coordinates, a point goes to the nearest pixel
    // (as in EdgeIndex), so that the points of a thinned edge fill distinct cells.
    const double ux = fx * q.x() / q.z() + cx + 0.5, uy = fy * q.y() / q.z() + cy + 0.5;
    if (!(ux >= 0 && uy >= 0 && ux < W && uy < H)) continue;
    const int c = static_cast<int>(uy) * W + static_cast<int>(ux);
    int& slot = warp_grid_[c];
    if (slot < 0) {
      slot = static_cast<int>(j);
      warp_touched_.push_back(c);
    } else if (prop_sigma_[slot] > prop_sigma_[j]) {
      slot = static_cast<int>(j);
    }
  }
  const double median_prev = medianInvDepth(prev, 2);
  const double median = median_prev > 0 ? median_prev : params_.init_inv_depth;
  const double wide_sigma = params_.new_point_sigma_rel * median;
  const double rho_min = params_.min_inv_depth, rho_max = params_.max_inv_depth;
  const int wr = static_cast<int>(std::ceil(params_.warp_prior_radius_px));
  const double sl = params_.localization_sigma_px;
  const double step = std::max(0.2, params_.search_step_px);
  // Ground in the new frame: down rotates with the camera; the height changes by the
  // camera's downward displacement (camera centre in prev: -R^T t).
  const bool ground = ground_valid_;
  const Eigen::Vector3d down_cur = R * ground_down_;
  const double h_cur = std::max(0.1 * ground_height_, ground_height_ + ground_down_.dot(Rt * t));
  const double rho_typ = ground ? 1.0 / (params_.ground_prior_max_depth_heights * h_cur) : 0.0;
  const double half_len = 0.5 * params_.max_search_px;
  obs_.clear();
  votes_.clear();
  // A point's depth from its match's propagated prior alone (matches: its match count).
  auto setPrior = [&](EdgePoint& p, double rho, double sig, int matches) {
    p.inv_depth = static_cast<float>(std::min(rho_max, std::max(rho_min, rho)));
    p.inv_depth_sigma = static_cast<float>(sig);
    p.matches = matches;
  };
  // An unmatched point's depth from the forward-warped old point jw (wider: not its own).
  auto setWarpPrior = [&](EdgePoint& p, int jw) {
    p.inv_depth = prop_rho_[jw];
    p.inv_depth_sigma = 1.5f * prop_sigma_[jw];
  };
  // Kalman update of a point with one observation (or the gate's rejection).
  auto fuse = [&](EdgePoint& p, double rho_pr, double sig_pr, double rho_obs, double sig_obs,
                  int matches) {
    double rho = rho_pr, sig = sig_pr;
    const double v = rho_obs - rho_pr;
    const double S = sig_pr * sig_pr + sig_obs * sig_obs;
    if (v * v <= params_.gate_sigmas * params_.gate_sigmas * S) {
      const double K = sig_pr * sig_pr / S;
      rho = rho_pr + K * v;
      sig = std::sqrt(sig_pr * sig_pr * sig_obs * sig_obs / S);
      ++st.updated;
    } else {
      // A strong prior contradicted: probably a wrong match; keep the prior with
      // a larger sigma and restart the match count.
      ++st.inconsistent;
      sig = 2.0 * sig_pr;
      matches = 0;
    }
    setPrior(p, rho, sig, matches);
  };

  // Ideal pixel of prev for inverse depth rho of a new point with ray r: the prev-frame
  // point is R^T (r / rho - t) ~ A + rho B with A = R^T r, B = -R^T t.
  auto proj = [&](const Eigen::Vector3d& A, double rho) {
    const Eigen::Vector3d X = A + rho * B;
    return Eigen::Vector2d(fx * X.x() / X.z() + cx, fy * X.y() / X.z() + cy);
  };

  for (size_t i = 0; i < pts.size(); ++i) {
    EdgePoint& p = pts[i];
    if (!resetPoint(p)) continue;
    ++st.points;
    const Eigen::Vector2f& n = cur->normal[i];
    const float gn = p.grad_norm;
    // Forward-warped prior: nearest compatible warped old point along the gradient.
    int jw = -1;
    for (int a = 0; a <= wr && jw < 0; ++a) {
      for (int sgn = (a == 0 ? 1 : -1); sgn <= 1; sgn += 2) {
        const float x = p.pos_undist_px.x() + sgn * a * n.x() + 0.5f;
        const float y = p.pos_undist_px.y() + sgn * a * n.y() + 0.5f;
        if (!(x >= 0.f && y >= 0.f && x < W && y < H)) continue;
        const int j = warp_grid_[static_cast<int>(y) * W + static_cast<int>(x)];
        if (j >= 0 && compatible(n, gn, p.centre_line, j)) {
          jw = j;
          break;
        }
      }
    }
    double rho_p = jw >= 0 ? prop_rho_[jw] : median;
    double sig_p = jw >= 0 ? prop_sigma_[jw] : wide_sigma;

    // Epipolar segment in prev for rho in [lo, hi].
    const Eigen::Vector3d ray((p.pos_undist_px.x() - cx) / fx, (p.pos_undist_px.y() - cy) / fy,
                              1.0);
    const Eigen::Vector3d A = Rt * ray;
    double lo = std::max(rho_min, rho_p - params_.search_sigmas * sig_p);
    double hi = std::min(rho_max, rho_p + params_.search_sigmas * sig_p);
    if (B.z() < 0) hi = std::min(hi, 0.9 * A.z() / -B.z());  // stay in front of prev camera
    if (A.z() <= 1e-6 || hi <= lo) {
      lo = rho_min;
      hi = std::max(lo, hi);
    }
    const double rc = std::min(std::max(rho_p, lo), hi);
    const Eigen::Vector2d c = proj(A, rc);
    const Eigen::Vector2d pl = proj(A, lo), ph = proj(A, hi);
    Eigen::Vector2d e = ph - pl;
    const double seg = e.norm();
    double s_lo, s_hi;
    if (seg > 1e-3) {
      e /= seg;
      s_lo = std::max(-half_len, (pl - c).dot(e));
      s_hi = std::min(half_len, (ph - c).dot(e));
    } else {  // no parallax: search a small neighbourhood along the gradient
      e = n.cast<double>();
      s_lo = s_hi = 0.0;
    }
    s_lo -= params_.search_margin_px;
    s_hi += params_.search_margin_px;
    int j = -1, last = -2;
    for (int k = 0;; ++k) {
      const double sp = k * step, sn = -k * step;
      const bool in_p = sp <= s_hi, in_n = k > 0 && sn >= s_lo;
      if (!in_p && !in_n) break;
      for (int side = 0; side < 2 && j < 0; ++side) {
        if ((side == 0 && !in_p) || (side == 1 && !in_n)) continue;
        const Eigen::Vector2d q = c + (side == 0 ? sp : sn) * e;
        const int id = prev.index.at(0, static_cast<float>(q.x()), static_cast<float>(q.y()));
        if (id < 0 || id == last) continue;
        last = id;
        if (std::isfinite(prop_rho_[id]) && compatible(n, gn, p.centre_line, id)) j = id;
      }
      if (j >= 0) break;
    }

    if (j < 0) {
      if (jw >= 0) {
        ++st.warp_prior;
        setWarpPrior(p, jw);
        if (vote) obs_.push_back({static_cast<int>(i), Obs::kWarp, jw, 0.0, 0.0, 0});
      } else {
        ++st.fresh;
        // Nothing known: the map's median, but never beyond the ground (new points at
        // the bottom of the image are near ground points when walking forward).
        // (Also not beyond the fresh-map typical depth: measured better on the suite than
        // the median alone for rays above the horizon.)
        const double rho0 =
            ground ? std::max({median, rho_typ, groundInvDepth(ray, down_cur, h_cur)}) : median;
        p.inv_depth = static_cast<float>(rho0);
        p.inv_depth_sigma =
            static_cast<float>(ground ? params_.new_point_sigma_rel * rho0 : wide_sigma);
      }
      continue;
    }
    ++st.matched;
    p.match_id = j;
    const double rho_pr = prop_rho_[j];
    const double sig_pr = prop_sigma_[j];
    double rho = rho_pr, sig = sig_pr;
    int matches = old_pts[j].matches + 1;
    // Depth observation: intersect the epipolar line with the old edge's tangent line.
    const Eigen::Vector2d nj = prev.normal[j].cast<double>();
    const double cosa = e.dot(nj);
    if (seg > 1e-3 && std::abs(cosa) >= params_.min_epipolar_cos) {
      const Eigen::Vector2d m = old_pts[j].pos_undist_px.cast<double>();
      const Eigen::Vector2d x = c + ((m - c).dot(nj) / cosa) * e;
      const double ox = (x.x() - cx) / fx, oy = (x.y() - cy) / fy;
      const double ax = fx * (A.x() - ox * A.z()), bx = fx * (B.x() - ox * B.z());
      const double ay = fy * (A.y() - oy * A.z()), by = fy * (B.y() - oy * B.z());
      const double bb = bx * bx + by * by;
      if (bb > 1e-12) {
        const double rho_obs = -(ax * bx + ay * by) / bb;
        const double den = A.z() + rho_obs * B.z();
        if (den > 1e-6) {
          const double jx = fx * (B.x() * A.z() - A.x() * B.z()) / (den * den);
          const double jy = fy * (B.y() * A.z() - A.y() * B.z()) / (den * den);
          const double jn = std::sqrt(jx * jx + jy * jy);  // px per unit rho
          if (jn > 1e-9) {
            const double sig_obs = sl / std::abs(cosa) / jn;
            if (vote) {
              obs_.push_back({static_cast<int>(i), Obs::kObserved, j, rho_obs, sig_obs, matches});
              if (rho_obs > 0.0 && rho_pr > 0.0 && !p.centre_line &&
                  sig_pr < params_.scale_consistency_max_rel_sigma * rho_pr) {
                const double rel2 = (sig_pr * sig_pr + sig_obs * sig_obs) / (rho_pr * rho_pr);
                votes_.emplace_back(std::log(rho_obs / rho_pr), 1.0 / rel2);
              }
              continue;
            }
            fuse(p, rho_pr, sig_pr, rho_obs, sig_obs, matches);
            continue;
          }
        }
      }
    }
    setPrior(p, rho, sig, matches);
    if (vote) obs_.push_back({static_cast<int>(i), Obs::kMatched, j, 0.0, 0.0, matches});
  }
  if (vote) {
    double k = 0.0;  // log of the factor |t| was short by
    // Weighted median of the log ratios: robust to wrong matches and to the points whose
    // depth really changed (moving objects, occlusions).
    if (static_cast<int>(votes_.size()) >= params_.scale_consistency_min_points) {
      std::sort(votes_.begin(), votes_.end());
      double total = 0.0, acc = 0.0;
      for (const auto& v : votes_) total += v.second;
      for (const auto& v : votes_) {
        acc += v.second;
        if (acc >= 0.5 * total) {
          k = v.first;
          break;
        }
      }
      if (std::abs(k) > params_.scale_consistency_max_log) k = 0.0;
      st.scale_voters = static_cast<int>(votes_.size());
    }
    st.obs_scale = std::exp(k);
    // The observations say |t| is off by e^k against the converged map: propagate the old
    // map again with the corrected translation (scaling t moves no epipolar line, so the
    // matches stand and each observation simply scales by e^-k), then fuse.
    const double c = std::exp(-k);
    if (k != 0.0) {
      const Eigen::Vector3d tk = t * st.obs_scale;
      Eigen::Vector3d q;
      for (size_t j = 0; j < old_pts.size(); ++j)
        if (std::isfinite(prop_rho_[j]) && !propagate(j, tk, &q))
          prop_rho_[j] = prop_sigma_[j] = std::numeric_limits<float>::quiet_NaN();
    }
    for (const Obs& o : obs_) {
      EdgePoint& p = pts[o.i];
      const double rho_pr = prop_rho_[o.j], sig_pr = prop_sigma_[o.j];
      if (!std::isfinite(rho_pr)) continue;  // behind the camera after the correction
      if (o.kind == Obs::kObserved) {
        fuse(p, rho_pr, sig_pr, o.rho_obs * c, o.sig_obs * c, o.matches);
      } else if (k != 0.0 && o.kind == Obs::kWarp) {
        setWarpPrior(p, o.j);
      } else if (k != 0.0) {
        setPrior(p, rho_pr, sig_pr, o.matches);
      }
    }
  }
  cur->has_depth = true;
  if (params_.regularize) st.regularized = regularize(cur);
  st.median_inv_depth = medianInvDepth(*cur, 2);
  if (stats) *stats = st;
}

int DepthMapper::regularize(VoFrame* f) {
  std::vector<EdgePoint>& pts = f->edges.points;
  const int n = static_cast<int>(pts.size());
  reg_rho_.resize(n);
  const double g2 = params_.reg_gate_sigmas * params_.reg_gate_sigmas;
  const float creg = static_cast<float>(cos_reg_);
  int count = 0;
  for (int i = 0; i < n; ++i) {
    const EdgePoint& p = pts[i];
    reg_rho_[i] = p.inv_depth;
    if (!validDepth(p)) continue;
    const double si2 = double(p.inv_depth_sigma) * p.inv_depth_sigma;
    double sw = 1.0 / si2, sr = p.inv_depth / si2;
    bool any = false;
    for (int nb : {p.prev, p.next}) {
      if (nb < 0 || nb >= n || nb == i) continue;
      const EdgePoint& q = pts[nb];
      if (!validDepth(q)) continue;
      if (f->normal[i].dot(f->normal[nb]) < creg) continue;  // different edge
      const double sj2 = double(q.inv_depth_sigma) * q.inv_depth_sigma;
      const double d = p.inv_depth - q.inv_depth;
      if (d * d > g2 * (si2 + sj2)) continue;  // depth discontinuity
      sw += 1.0 / sj2;
      sr += q.inv_depth / sj2;
      any = true;
    }
    if (any) {
      reg_rho_[i] = static_cast<float>(sr / sw);
      ++count;
    }
  }
  // Jacobi-style: all points read the unsmoothed values, so the result is order-free.
  for (int i = 0; i < n; ++i)
    if (validDepth(pts[i])) pts[i].inv_depth = reg_rho_[i];
  return count;
}

}  // namespace twv
