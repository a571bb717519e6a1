#include "thin_wire_vo/core/edges/ridge_lines.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace twv {

void RidgeLineDetector::detect(const cv::Mat& g0, float scale, const RidgeParams& P) {
  pts_.clear();
  chain_points_.clear();
  chains_.clear();
  if (g0.empty() || g0.type() != CV_16SC1 || !(scale > 0.f)) return;
  const int w = g0.cols, h = g0.rows;
  const int b = std::max(P.border_px, 1);
  if (w <= 2 * b || h <= 2 * b) return;
  at_.resize(static_cast<size_t>(w) * h);
  std::memset(at_.data(), 0xff, at_.size() * sizeof(int));  // -1
  const float inv = 1.f / scale;
  const float thr = P.min_curvature * scale;
  const float k = std::max(P.min_anisotropy, 1.f);
  // |trace| = |l1 + l2| >= |l1| (1 - 1/k) >= thr (1 - 1/k): an exact prefilter, in int units.
  const int pre = static_cast<int>(std::floor(thr * (1.f - 1.f / k)));
  // Each pixel claims the centres within half a pixel. (Claiming more, 0.6 px, to bridge the
  // noisy pixel borders of a faint line, made step edges give chains: not done.)
  constexpr float kHalf = 0.5f;
  for (int y = b; y < h - b; ++y) {
    const int16_t* gm = g0.ptr<int16_t>(y - 1);
    const int16_t* g = g0.ptr<int16_t>(y);
    const int16_t* gp = g0.ptr<int16_t>(y + 1);
    for (int x = b; x < w - b; ++x) {
      const int c2 = 2 * g[x];
      const int ixx_i = g[x + 1] + g[x - 1] - c2, iyy_i = gp[x] + gm[x] - c2;
      const int tr = ixx_i + iyy_i;
      if (tr < pre && -tr < pre) continue;
      const float ixx = static_cast<float>(ixx_i), iyy = static_cast<float>(iyy_i);
      const float ixy = 0.25f * static_cast<float>(gp[x + 1] - gp[x - 1] - gm[x + 1] + gm[x - 1]);
      const float m = 0.5f * (ixx + iyy), hd = 0.5f * (ixx - iyy);
      const float r = std::sqrt(hd * hd + ixy * ixy);
      const float l1 = m >= 0.f ? m + r : m - r;  // dominant eigenvalue
      const float l2 = m >= 0.f ? m - r : m + r;
      if (std::abs(l1) < thr || std::abs(l1) < k * std::abs(l2)) continue;
      // Eigenvector of l1: the better conditioned of the two forms.
      float nx = ixy, ny = l1 - ixx;
      const float ax = l1 - iyy, ay = ixy;
      if (ax * ax + ay * ay > nx * nx + ny * ny) {
        nx = ax;
        ny = ay;
      }
      const float nn = std::sqrt(nx * nx + ny * ny);
      if (!(nn > 0.f)) continue;
      nx /= nn;
      ny /= nn;
      // Zero of the first derivative along n: inside this pixel, or the centre is elsewhere.
      const float ix = 0.5f * static_cast<float>(g[x + 1] - g[x - 1]);
      const float iy = 0.5f * static_cast<float>(gp[x] - gm[x]);
      const float t = -(ix * nx + iy * ny) / l1;
      const float ox = t * nx, oy = t * ny;
      if (std::abs(ox) > kHalf || std::abs(oy) > kHalf) continue;
      if (ny < 0.f || (ny == 0.f && nx < 0.f)) {
        nx = -nx;
        ny = -ny;
      }
      at_[static_cast<size_t>(y) * w + x] = static_cast<int>(pts_.size());
      pts_.push_back({Eigen::Vector2f(x + ox, y + oy), Eigen::Vector2f(nx, ny), std::abs(l1) * inv,
                      static_cast<int8_t>(l1 > 0.f ? 1 : -1)});
    }
  }

  // Links: the nearest compatible point ahead and behind along the line (8 neighbours, then
  // one pixel of gap), kept where both ends choose each other.
  const int n = static_cast<int>(pts_.size());
  fwd_.assign(n, -1);
  bwd_.assign(n, -1);
  const float cos_max = std::cos(P.link_max_angle_deg * 3.14159265f / 180.f);
  for (int i = 0; i < n; ++i) {
    const RidgePoint& p = pts_[i];
    const float tx = -p.normal.y(), ty = p.normal.x();
    const int px = static_cast<int>(std::lround(p.pos_px.x()));
    const int py = static_cast<int>(std::lround(p.pos_px.y()));
    for (int dir = 0; dir < 2; ++dir) {
      const float s = dir == 0 ? 1.f : -1.f;
      int best = -1;
      float best_d2 = 1e9f;
      auto consider = [&](int qx, int qy) {
        if (qx < 0 || qy < 0 || qx >= w || qy >= h) return;
        const int j = at_[static_cast<size_t>(qy) * w + qx];
        if (j < 0 || j == i) return;
        const RidgePoint& q = pts_[j];
        if (q.polarity != p.polarity || std::abs(q.normal.dot(p.normal)) < cos_max) return;
        const Eigen::Vector2f d = q.pos_px - p.pos_px;
        const float along = s * (d.x() * tx + d.y() * ty);
        const float perp = std::abs(d.dot(p.normal));
        if (along <= 0.f || perp > 1.f) return;
        const float d2 = d.squaredNorm();
        if (d2 < best_d2) {
          best_d2 = d2;
          best = j;
        }
      };
      for (int yy = py - 1; yy <= py + 1; ++yy)
        for (int xx = px - 1; xx <= px + 1; ++xx) consider(xx, yy);
      if (best < 0) {
        for (int off = -1; off <= 1; ++off)
          consider(static_cast<int>(std::lround(p.pos_px.x() + 2.f * s * tx + off * p.normal.x())),
                   static_cast<int>(std::lround(p.pos_px.y() + 2.f * s * ty + off * p.normal.y())));
      }
      (dir == 0 ? fwd_ : bwd_)[i] = best;
    }
  }
  link_a_.assign(n, -1);
  link_b_.assign(n, -1);
  auto add_link = [&](int i, int j) {
    if (link_a_[i] == j || link_b_[i] == j) return;
    if (link_a_[i] < 0)
      link_a_[i] = j;
    else if (link_b_[i] < 0)
      link_b_[i] = j;
  };
  for (int i = 0; i < n; ++i) {
    for (int j : {fwd_[i], bwd_[i]}) {
      if (j < 0 || j < i) continue;  // each pair once, from its lower index
      if (fwd_[j] != i && bwd_[j] != i) continue;
      add_link(i, j);
      add_link(j, i);
    }
  }

  // Chains from their end points (closed loops are not wires); kept if long and straight.
  visited_.assign(n, 0);
  constexpr int kCurvWindow = 4;  // points; turning measured over this span
  for (int s = 0; s < n; ++s) {
    if (visited_[s] || link_a_[s] < 0 || link_b_[s] >= 0) continue;  // ends only
    walk_.clear();
    int prev = -1, cur = s;
    while (cur >= 0 && !visited_[cur]) {
      visited_[cur] = 1;
      walk_.push_back(cur);
      const int nxt = link_a_[cur] != prev ? link_a_[cur] : link_b_[cur];
      prev = cur;
      cur = nxt;
    }
    const int np = static_cast<int>(walk_.size());
    if (np < 3) continue;
    float length = 0.f;
    for (int q = 1; q < np; ++q)
      length += (pts_[walk_[q]].pos_px - pts_[walk_[q - 1]].pos_px).norm();
    if (length < P.min_length_px) continue;
    float turn = 0.f, arc = 0.f;
    for (int q = 0; q + kCurvWindow < np; q += kCurvWindow) {
      const float c = std::abs(pts_[walk_[q]].normal.dot(pts_[walk_[q + kCurvWindow]].normal));
      turn += std::acos(std::min(1.f, c));
      arc += (pts_[walk_[q + kCurvWindow]].pos_px - pts_[walk_[q]].pos_px).norm();
    }
    if (!(arc > 0.f) || turn / arc > P.max_curvature) continue;
    RidgeChain ch;
    ch.first = static_cast<int>(chain_points_.size());
    ch.num_points = np;
    ch.length_px = length;
    for (int q = 0; q < np; ++q) chain_points_.push_back(pts_[walk_[q]]);
    chains_.push_back(ch);
  }
}

}  // namespace twv
