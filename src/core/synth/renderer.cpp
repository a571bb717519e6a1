#include "thin_wire_vo/core/synth/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "thin_wire_vo/core/synth/rng.h"

namespace twv::synth {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNear = 0.05f;      // m, near clipping plane
constexpr float kFarGround = 1500;  // m, ground beyond this is sky/haze
constexpr int kSky = -1, kGround = 0;

inline float clamp01(float v) { return v < 0.f ? 0.f : (v > 1.f ? 1.f : v); }
inline float smooth01(float v) {
  v = clamp01(v);
  return v * v * (3.f - 2.f * v);
}

// 1-D box-filter coverage of the interval [lo, hi] over the pixel footprint around `x`.
inline float intervalCoverage(float x, float lo, float hi, float fp) {
  const float a = std::max(x - 0.5f * fp, lo), b = std::min(x + 0.5f * fp, hi);
  return clamp01((b - a) / std::max(fp, 1e-6f));
}

struct Ray {
  float ox, oy, oz, dx, dy, dz;
};

// Ray-primitive intersections in world coordinates; return z-depth t (ray param) or kInf.
inline float hitQuad(const Primitive& p, float cy, float sy, const Ray& r) {
  const float nx = -sy, ny = cy;  // quad normal (local y)
  const float denom = nx * r.dx + ny * r.dy;
  if (std::fabs(denom) < 1e-9f) return kInf;
  const float qx = static_cast<float>(p.center.x()) - r.ox,
              qy = static_cast<float>(p.center.y()) - r.oy;
  const float t = (nx * qx + ny * qy) / denom;
  if (t <= kNear) return kInf;
  const float hx = r.ox + t * r.dx - static_cast<float>(p.center.x());
  const float hy = r.oy + t * r.dy - static_cast<float>(p.center.y());
  const float u = hx * cy + hy * sy;
  if (std::fabs(u) > static_cast<float>(p.half.x())) return kInf;
  const float hz = r.oz + t * r.dz - static_cast<float>(p.center.z());
  if (std::fabs(hz) > static_cast<float>(p.half.z())) return kInf;
  return t;
}

inline float hitCylinder(const Primitive& p, const Ray& r) {
  const float ox = r.ox - static_cast<float>(p.center.x()),
              oy = r.oy - static_cast<float>(p.center.y());
  const float rad = static_cast<float>(p.half.x());
  const float z0 = static_cast<float>(p.center.z() - p.half.z()),
              z1 = static_cast<float>(p.center.z() + p.half.z());
  float best = kInf;
  const float a = r.dx * r.dx + r.dy * r.dy;
  if (a > 1e-12f) {
    const float b = ox * r.dx + oy * r.dy;
    const float c = ox * ox + oy * oy - rad * rad;
    const float disc = b * b - a * c;
    if (disc >= 0.f) {
      const float t = (-b - std::sqrt(disc)) / a;
      if (t > kNear) {
        const float z = r.oz + t * r.dz;
        if (z >= z0 && z <= z1) best = t;
      }
    }
  }
  if (r.oz > z1 && r.dz < 0.f) {  // top cap seen from above
    const float t = (z1 - r.oz) / r.dz;
    const float x = ox + t * r.dx, y = oy + t * r.dy;
    if (t > kNear && t < best && x * x + y * y <= rad * rad) best = t;
  }
  return best;
}

inline float hitBox(const Primitive& p, float cy, float sy, const Ray& r) {
  const float qx = r.ox - static_cast<float>(p.center.x()),
              qy = r.oy - static_cast<float>(p.center.y());
  const float lo[3] = {qx * cy + qy * sy, -qx * sy + qy * cy,
                       r.oz - static_cast<float>(p.center.z())};
  const float ld[3] = {r.dx * cy + r.dy * sy, -r.dx * sy + r.dy * cy, r.dz};
  const float h[3] = {static_cast<float>(p.half.x()), static_cast<float>(p.half.y()),
                      static_cast<float>(p.half.z())};
  float tn = -kInf, tf = kInf;
  for (int k = 0; k < 3; ++k) {
    if (std::fabs(ld[k]) < 1e-12f) {
      if (std::fabs(lo[k]) > h[k]) return kInf;
      continue;
    }
    const float inv = 1.f / ld[k];
    float t0 = (-h[k] - lo[k]) * inv, t1 = (h[k] - lo[k]) * inv;
    if (t0 > t1) std::swap(t0, t1);
    tn = std::max(tn, t0);
    tf = std::min(tf, t1);
    if (tn > tf) return kInf;
  }
  return tn > kNear ? tn : kInf;
}

inline float hitEllipsoid(const Primitive& p, const Ray& r) {
  const float ix = 1.f / static_cast<float>(p.half.x()), iz = 1.f / static_cast<float>(p.half.z());
  const float ox = (r.ox - static_cast<float>(p.center.x())) * ix,
              oy = (r.oy - static_cast<float>(p.center.y())) * ix;
  const float oz = (r.oz - static_cast<float>(p.center.z())) * iz;
  const float dx = r.dx * ix, dy = r.dy * ix, dz = r.dz * iz;
  const float a = dx * dx + dy * dy + dz * dz;
  const float b = ox * dx + oy * dy + oz * dz;
  const float c = ox * ox + oy * oy + oz * oz - 1.f;
  const float disc = b * b - a * c;
  if (disc < 0.f) return kInf;
  const float t = (-b - std::sqrt(disc)) / a;
  return t > kNear ? t : kInf;
}

// Inverse normal CDF by bisection (init only).
double normalQuantile(double p) {
  double lo = -8, hi = 8;
  for (int i = 0; i < 80; ++i) {
    const double m = 0.5 * (lo + hi);
    (0.5 * std::erfc(-m / std::sqrt(2.0)) < p ? lo : hi) = m;
  }
  return 0.5 * (lo + hi);
}

inline uint32_t xorshift32(uint32_t& s) {
  s ^= s << 13;
  s ^= s >> 17;
  s ^= s << 5;
  return s;
}

}  // namespace

float bandCoverage(float dist, float w, float nx, float ny) {
  if (w <= 0.f) return 0.f;
  float a = std::fabs(nx), b = std::fabs(ny);
  if (a < b) std::swap(a, b);
  // CDF of S = a*U1 + b*U2 (U ~ U[-1/2, 1/2]) from 0 to y >= 0.
  auto G = [a, b](float y) -> float {
    const float y1 = 0.5f * (a - b), y2 = 0.5f * (a + b);
    if (y >= y2) return 0.5f;
    if (b < 1e-6f) return std::min(y, 0.5f * a) / a;
    if (y <= y1) return y / a;
    const float base = y1 / a;
    return base + (y2 * (y - y1) - 0.5f * (y * y - y1 * y1)) / (a * b);
  };
  auto F = [&G](float x) { return x >= 0.f ? 0.5f + G(x) : 0.5f - G(-x); };
  return clamp01(F(0.5f * w - dist) - F(-0.5f * w - dist));
}

CameraModel sceneCamera(const SceneConfig& c) {
  CameraModel cam;
  cam.width = c.camera.width;
  cam.height = c.camera.height;
  cam.fx = cam.fy = 0.5 * c.camera.width / std::tan(0.5 * c.camera.hfov_deg * M_PI / 180.0);
  cam.cx = 0.5 * (c.camera.width - 1);
  cam.cy = 0.5 * (c.camera.height - 1);
  return cam;
}

struct Renderer::Impl {
  const World& world;
  RenderOptions opt;
  CameraModel cam;
  int W, H, N;
  // Per-pixel camera rays (z = 1) and per-frame buffers.
  std::vector<float> rcx, rcy;  // normalised image coordinates per column / row
  std::vector<float> dwx, dwy, dwz, depth, radiance, blurred, vig, blur_depth, cov_total, cov_wire;
  std::vector<int> id;
  std::vector<int> touched;
  cv::Mat shadow;  // CV_8U, 255 = ground point in full shadow (sun blocked)
  std::vector<std::vector<Eigen::Vector2d>> shadow_polys;  // world ground polygons (static)
  std::vector<float> prim_cy, prim_sy;
  // Path lookup for ground texture coordinates.
  double tab_x0 = 0, tab_step = 0.05;
  std::vector<float> tab_f, tab_inv, tab_arc;
  float sun_x, sun_y, sun_z;
  std::vector<float> gauss;    // normal quantiles
  std::vector<float> lattice;  // 256 x 256 random lattice values for cheap value noise
  std::vector<float> tone;     // gamma LUT
  std::vector<double> step_t, step_f;
  double drift_phase = 0;
  uint32_t ground_seed = 0, sky_seed = 0;
  float slab = 0.5f, cobble_w = 0.2f, cobble_h = 0.13f;
  int env_kind = 3;  // 0 street, 1 park, 2 alley, 3 open
  float lit_windows = 0.f;
  // Per-frame camera.
  float cx_w, cy_w, cz_w;

  Impl(const World& w, const RenderOptions& o) : world(w), opt(o) {
    cam = sceneCamera(w.config);
    const std::string& env = w.config.world.environment;
    env_kind = env == "street" ? 0 : env == "park" ? 1 : env == "alley" ? 2 : 3;
    lit_windows = static_cast<float>(w.config.photo.lit_windows);
    W = cam.width;
    H = cam.height;
    N = W * H;
    rcx.resize(W);
    rcy.resize(H);
    for (int u = 0; u < W; ++u) rcx[u] = static_cast<float>((u - cam.cx) / cam.fx);
    for (int v = 0; v < H; ++v) rcy[v] = static_cast<float>((v - cam.cy) / cam.fy);
    for (auto* b :
         {&dwx, &dwy, &dwz, &depth, &radiance, &blurred, &vig, &blur_depth, &cov_total, &cov_wire})
      b->assign(N, 0.f);
    id.assign(N, kSky);
    const double vg = w.config.photo.vignetting;
    const double rr = cam.cx * cam.cx + cam.cy * cam.cy;
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const double r2 = ((u - cam.cx) * (u - cam.cx) + (v - cam.cy) * (v - cam.cy)) / rr;
        vig[v * W + u] = static_cast<float>(1.0 - vg * r2 * (1.0 - 0.3 * r2));
      }
    for (const Primitive& p : w.prims) {
      prim_cy.push_back(static_cast<float>(std::cos(p.yaw)));
      prim_sy.push_back(static_cast<float>(std::sin(p.yaw)));
    }
    // Path table: x -> f(x), 1/sqrt(1+f'^2), arc length.
    tab_x0 = -80;
    const double x1 = w.traj.progressX(w.end_t + 1) + 1700;
    const int n = static_cast<int>((x1 - tab_x0) / tab_step) + 2;
    tab_f.resize(n);
    tab_inv.resize(n);
    tab_arc.resize(n);
    for (int i = 0; i < n; ++i) {
      const double x = tab_x0 + i * tab_step;
      const double fp = w.traj.pathSlope(x);
      tab_f[i] = static_cast<float>(w.traj.pathY(x));
      tab_inv[i] = static_cast<float>(1.0 / std::sqrt(1 + fp * fp));
      tab_arc[i] = static_cast<float>(w.traj.arcLength(x));
    }
    const double el = w.config.photo.sun_elevation_deg * M_PI / 180,
                 az = w.config.photo.sun_azimuth_deg * M_PI / 180;
    sun_x = static_cast<float>(std::cos(el) * std::cos(az));
    sun_y = static_cast<float>(std::cos(el) * std::sin(az));
    sun_z = static_cast<float>(std::sin(el));
    gauss.resize(4096);
    for (int i = 0; i < 4096; ++i) gauss[i] = static_cast<float>(normalQuantile((i + 0.5) / 4096));
    tone.resize(4097);
    for (int i = 0; i <= 4096; ++i)
      tone[i] = static_cast<float>(255.0 * std::pow(i / 4096.0, 1 / 2.2));
    lattice.resize(65536);
    for (int i = 0; i < 65536; ++i)
      lattice[i] = hashUnit(
          hash2(i & 255, i >> 8, static_cast<uint32_t>(w.config.seed) * 2654435761u + 11u));
    buildShadowPolygons();
    shadow.create(H, W, CV_8UC1);
    Rng r(static_cast<uint64_t>(w.config.seed), 303);
    ground_seed = static_cast<uint32_t>(r.next());
    sky_seed = static_cast<uint32_t>(r.next());
    slab = static_cast<float>(r.uniform(0.3, 0.6));
    cobble_w = static_cast<float>(r.uniform(0.16, 0.24));
    cobble_h = static_cast<float>(r.uniform(0.1, 0.15));
    drift_phase = r.uniform(0, 2 * M_PI);
    const double dur = w.config.walk.duration_s;
    for (int k = 0; k < w.config.photo.steps; ++k) {
      step_t.push_back(r.uniform(0.1 * dur, 0.95 * dur));
      step_f.push_back(1.0 + w.config.photo.step_size * r.uniform(-1.0, 1.0));
    }
  }

  // ---------------------------------------------------------------- noise
  // Value noise from a 256 x 256 lattice table (4 loads instead of 4 hashes); the seed picks
  // an offset into the table, octaves use further offsets.
  inline float tnoise(float x, float y, uint32_t seed) const {
    const float fx = std::floor(x), fy = std::floor(y);
    const int ix = static_cast<int>(fx) + static_cast<int>(seed & 255u);
    const int iy = static_cast<int>(fy) + static_cast<int>((seed >> 8) & 255u);
    float tx = x - fx, ty = y - fy;
    tx = tx * tx * (3.f - 2.f * tx);
    ty = ty * ty * (3.f - 2.f * ty);
    const int x0 = ix & 255, x1 = (ix + 1) & 255, y0 = (iy & 255) << 8, y1 = ((iy + 1) & 255) << 8;
    const float a = lattice[y0 | x0], b = lattice[y0 | x1], c = lattice[y1 | x0],
                d = lattice[y1 | x1];
    return a + (b - a) * tx + (c - a) * ty + (a - b - c + d) * tx * ty;
  }
  // Multi-scale value noise, zero mean, roughly in [-0.5, 0.5]. Octaves whose wavelength is
  // shorter than ~2 pixel footprints are faded out (a cheap mip-map: no aliasing shimmer
  // that would create spurious edges far away).
  inline float tfbm(float x, float y, uint32_t seed, float wavelength_m, int octaves,
                    float footprint_m, float persistence = 0.5f) const {
    float sum = 0.f, amp = 0.5f, lambda = wavelength_m;
    for (int o = 0; o < octaves; ++o) {
      const float ratio = lambda / (2.f * footprint_m);
      if (ratio < 1.f) break;
      const float fade = ratio > 2.f ? 1.f : ratio - 1.f;
      const float inv = 1.f / lambda;
      sum +=
          amp * fade * (tnoise(x * inv, y * inv, seed + 0x9e37u * static_cast<uint32_t>(o)) - 0.5f);
      amp *= persistence;
      lambda *= 0.5f;
    }
    return sum;
  }

  // ---------------------------------------------------------------- shadows
  // Sun shadows of every primitive on the ground plane, as world polygons: the convex hull
  // of the primitive's outline points pushed along the sun direction down to z = 0.
  void buildShadowPolygons() {
    shadow_polys.clear();
    if (sun_z < 0.03f || world.config.photo.sun <= 0) return;
    const Eigen::Vector2d off(-sun_x / sun_z, -sun_y / sun_z);  // ground offset per m of height
    for (const Primitive& p : world.prims) {
      std::vector<Eigen::Vector3d> pts;
      const double c = std::cos(p.yaw), sn = std::sin(p.yaw);
      auto local = [&](double lx, double ly, double lz) {
        pts.push_back(p.center + Eigen::Vector3d(c * lx - sn * ly, sn * lx + c * ly, lz));
      };
      if (p.shape == Shape::kQuad || p.shape == Shape::kBox) {
        for (int k = 0; k < 8; ++k)
          local((k & 1 ? 1 : -1) * p.half.x(), (k & 2 ? 1 : -1) * p.half.y(),
                (k & 4 ? 1 : -1) * p.half.z());
      } else {
        const int n = 16;
        for (int k = 0; k < n; ++k) {
          const double a = 2 * M_PI * k / n;
          if (p.shape == Shape::kCylinder) {
            local(p.half.x() * std::cos(a), p.half.x() * std::sin(a), -p.half.z());
            local(p.half.x() * std::cos(a), p.half.x() * std::sin(a), p.half.z());
          } else {
            for (int e = -2; e <= 2; ++e) {
              const double b = e * M_PI / 6;
              local(p.half.x() * std::cos(a) * std::cos(b), p.half.x() * std::sin(a) * std::cos(b),
                    p.half.z() * std::sin(b));
            }
          }
        }
      }
      std::vector<cv::Point2f> g;
      for (const auto& q : pts) {
        const double z = std::max(q.z(), 0.0);
        g.emplace_back(static_cast<float>(q.x() + z * off.x()),
                       static_cast<float>(q.y() + z * off.y()));
      }
      std::vector<cv::Point2f> hull;
      cv::convexHull(g, hull);
      std::vector<Eigen::Vector2d> poly;
      for (const auto& h : hull) poly.emplace_back(h.x, h.y);
      if (poly.size() >= 3) shadow_polys.push_back(std::move(poly));
    }
  }

  // Rasterises the ground shadows for the current camera (anti-aliased, near-plane clipped).
  void drawShadows(const Eigen::Matrix3d& R_cw, const Eigen::Vector3d& t_cw) {
    shadow.setTo(0);
    // Ground closer than 0.3 m in depth is never in view (camera >= 0.3 m high, pitch
    // <= 60 deg); clipping there keeps the projected coordinates small.
    const double zn = 0.3;
    for (const auto& poly : shadow_polys) {
      std::vector<Eigen::Vector3d> cam_pts;
      for (const auto& g : poly)
        cam_pts.push_back(R_cw * Eigen::Vector3d(g.x(), g.y(), 0.0) + t_cw);
      // Clip against z >= zn (Sutherland-Hodgman, one plane).
      std::vector<Eigen::Vector3d> clipped;
      for (size_t k = 0; k < cam_pts.size(); ++k) {
        const Eigen::Vector3d& a = cam_pts[k];
        const Eigen::Vector3d& b = cam_pts[(k + 1) % cam_pts.size()];
        const bool ina = a.z() >= zn, inb = b.z() >= zn;
        if (ina) clipped.push_back(a);
        if (ina != inb) clipped.push_back(a + (zn - a.z()) / (b.z() - a.z()) * (b - a));
      }
      if (clipped.size() < 3) continue;
      std::vector<cv::Point> px;
      bool any_near = false;
      for (const auto& q : clipped) {
        const double u = cam.fx * q.x() / q.z() + cam.cx, v = cam.fy * q.y() / q.z() + cam.cy;
        if (std::fabs(u) < 4 * W + 1e4 && std::fabs(v) < 4 * H + 1e4) any_near = true;
        const double lim = 1e5;
        px.emplace_back(static_cast<int>(std::lround(std::clamp(u, -lim, lim) * 16)),
                        static_cast<int>(std::lround(std::clamp(v, -lim, lim) * 16)));
      }
      if (any_near) cv::fillConvexPoly(shadow, px, cv::Scalar(255), cv::LINE_AA, 4);
    }
  }

  // ---------------------------------------------------------------- shading
  inline void pathLookup(float x, float* f, float* inv, float* arc) const {
    float fi = static_cast<float>((x - tab_x0) / tab_step);
    const int n = static_cast<int>(tab_f.size());
    fi = std::min(std::max(fi, 0.f), static_cast<float>(n - 2));
    const int i = static_cast<int>(fi);
    const float a = fi - i;
    *f = tab_f[i] + a * (tab_f[i + 1] - tab_f[i]);
    *inv = tab_inv[i] + a * (tab_inv[i + 1] - tab_inv[i]);
    *arc = tab_arc[i] + a * (tab_arc[i + 1] - tab_arc[i]);
  }

  float light(float nx, float ny, float nz, float z_above_ground) const {
    const PhotoSpec& p = world.config.photo;
    const float sky_vis = 0.5f + 0.5f * nz;
    const float ao = 0.75f + 0.25f * clamp01(z_above_ground / 1.5f);
    const float lam = std::max(0.f, nx * sun_x + ny * sun_y + nz * sun_z);
    return static_cast<float>(p.ambient) * sky_vis * ao + static_cast<float>(p.sun) * lam;
  }

  float skyRadiance(float dx, float dy, float dz) const {
    const float inv = 1.f / std::sqrt(dx * dx + dy * dy + dz * dz);
    const float x = dx * inv, y = dy * inv, z = dz * inv;
    const float sky = static_cast<float>(world.config.photo.sky);
    // Brighter towards the horizon; large soft clouds (a big low-texture area) whose
    // contrast fades towards the horizon.
    float L = sky * (1.0f - 0.3f * clamp01(z));
    if (z > 0.005f) {
      const float k = 1.f / (z + 0.06f);
      const float cloud = tfbm(x * k * 3.f, y * k * 3.f, sky_seed, 5.f, 4, 0.02f, 0.55f);
      L *= 1.f + 0.55f * (cloud + 0.05f) * clamp01(z * 5.f);
    }
    const float cs = x * sun_x + y * sun_y + z * sun_z;
    if (cs > 0.9f) L += sky * 0.25f * std::pow((cs - 0.9f) * 10.f, 4.f);
    return L;
  }

  float horizonRadiance() const { return static_cast<float>(world.config.photo.sky) * 1.0f; }

  float shadeGround(float X, float Y, float fp, float shadow) const {
    float f, inv, arc;
    pathLookup(X, &f, &inv, &arc);
    const float lat = (Y - f) * inv;
    const float along = arc;
    float alb;
    const uint32_t gs = ground_seed;
    if (env_kind == 0) {
      const float kerb = static_cast<float>(world.kerb_lateral_m);
      if (lat > kerb) {  // paving slabs
        const float sx = std::floor(along / slab), sy = std::floor((lat - kerb) / slab);
        const float var =
            (hashUnit(hash2(static_cast<int>(sx), static_cast<int>(sy), gs)) - 0.5f) * 0.08f;
        alb = 0.34f + var * (1.f - clamp01(fp / slab));
        const float joint = std::max(gridLineCoverage(along, slab, 0.008f, fp),
                                     gridLineCoverage(lat - kerb, slab, 0.008f, fp));
        alb = alb * (1.f - 0.55f * joint);
        alb += 0.05f * tfbm(X, Y, gs + 1, 2.5f, 2, fp) + 0.06f * tfbm(X, Y, gs + 2, 0.08f, 2, fp);
        // Kerb stone strip.
        const float kc = intervalCoverage(lat, kerb, kerb + 0.15f, fp);
        alb = alb * (1 - kc) + kc * (0.45f - 0.25f * gridLineCoverage(along, 1.0f, 0.01f, fp));
      } else {  // asphalt with gutter and lane markings
        alb = 0.13f + 0.05f * tfbm(X, Y, gs + 3, 3.f, 2, fp) +
              0.06f * tfbm(X, Y, gs + 4, 0.05f, 2, fp);
        const float gutter = intervalCoverage(lat, kerb - 0.35f, kerb, fp);
        alb = alb * (1 - gutter) + gutter * 0.2f;
        const float lane = intervalCoverage(lat, kerb - 3.56f, kerb - 3.44f, fp);
        const float dash = intervalCoverage(along - 9.f * std::floor(along / 9.f), 0.f, 3.f, fp);
        alb += lane * dash * 0.5f;
      }
    } else if (env_kind == 1) {
      const float ph = static_cast<float>(world.path_half_width_m);
      const float edge = tfbm(along, 0.f, gs + 5, 1.5f, 2, 0.01f) * 0.3f;
      const float on_path = 1.f - smooth01((std::fabs(lat) - ph - edge + 0.08f) / 0.16f);
      const float gravel = on_path > 0.f ? 0.38f + 0.12f * tfbm(X, Y, gs + 6, 0.06f, 3, fp) +
                                               0.04f * tfbm(X, Y, gs + 7, 2.f, 2, fp)
                                         : 0.f;
      const float grass = on_path < 1.f ? 0.16f + 0.08f * tfbm(X, Y, gs + 8, 0.04f, 3, fp) +
                                              0.06f * tfbm(X, Y, gs + 9, 4.f, 3, fp)
                                        : 0.f;
      alb = on_path * gravel + (1 - on_path) * grass;
    } else if (env_kind == 2) {
      const float row = std::floor(along / cobble_h);
      const float shift = (static_cast<int>(row) & 1) ? 0.5f * cobble_w : 0.f;
      const float col = std::floor((lat + shift) / cobble_w);
      const float var = hashUnit(hash2(static_cast<int>(row), static_cast<int>(col), gs)) - 0.5f;
      alb = 0.28f + 0.14f * var * (1.f - clamp01(fp / cobble_w));
      const float joint = std::max(gridLineCoverage(along, cobble_h, 0.015f, fp),
                                   gridLineCoverage(lat + shift, cobble_w, 0.015f, fp));
      alb = alb * (1.f - 0.6f * joint) + 0.05f * tfbm(X, Y, gs + 10, 2.f, 2, fp);
    } else {  // open: large low-texture concrete
      alb = 0.3f + 0.03f * tfbm(X, Y, gs + 11, 6.f, 2, fp);
    }
    const PhotoSpec& ph = world.config.photo;
    return std::max(alb, 0.02f) * static_cast<float>(ph.ambient + ph.sun * sun_z * (1.f - shadow));
  }

  float shadePrim(int pi, float X, float Y, float Z, float dx, float dy, float fp) const {
    const Primitive& p = world.prims[pi];
    const float cyw = prim_cy[pi], syw = prim_sy[pi];
    const float lx =
        (X - static_cast<float>(p.center.x())) * cyw + (Y - static_cast<float>(p.center.y())) * syw;
    const float ly = -(X - static_cast<float>(p.center.x())) * syw +
                     (Y - static_cast<float>(p.center.y())) * cyw;
    const float lz = Z - static_cast<float>(p.center.z());
    float nx = 0, ny = 0, nz = 0;  // world normal
    float alb = p.albedo;
    float emit = 0.f;  // light emitted (lit windows), not scaled by the illumination
    const uint32_t ts = p.tex_seed;
    switch (p.shape) {
      case Shape::kQuad:
        nx = -syw;
        ny = cyw;
        if (nx * dx + ny * dy > 0) {
          nx = -nx;
          ny = -ny;
        }
        break;
      case Shape::kCylinder: {
        const float rx = X - static_cast<float>(p.center.x()),
                    ry = Y - static_cast<float>(p.center.y());
        if (lz >= static_cast<float>(p.half.z()) - 1e-3f) {
          nz = 1;
        } else {
          const float inv = 1.f / std::max(std::sqrt(rx * rx + ry * ry), 1e-6f);
          nx = rx * inv;
          ny = ry * inv;
        }
        break;
      }
      case Shape::kBox: {
        const float ax = std::fabs(lx) / static_cast<float>(p.half.x());
        const float ay = std::fabs(ly) / static_cast<float>(p.half.y());
        const float az = std::fabs(lz) / static_cast<float>(p.half.z());
        if (ax >= ay && ax >= az) {
          const float s = lx > 0 ? 1.f : -1.f;
          nx = s * cyw;
          ny = s * syw;
        } else if (ay >= az) {
          const float s = ly > 0 ? 1.f : -1.f;
          nx = -s * syw;
          ny = s * cyw;
        } else {
          nz = lz > 0 ? 1.f : -1.f;
        }
        break;
      }
      case Shape::kEllipsoid: {
        const float hx = static_cast<float>(p.half.x()), hz = static_cast<float>(p.half.z());
        const float gx = (X - static_cast<float>(p.center.x())) / (hx * hx);
        const float gy = (Y - static_cast<float>(p.center.y())) / (hx * hx);
        const float gz = lz / (hz * hz);
        const float inv = 1.f / std::sqrt(gx * gx + gy * gy + gz * gz);
        nx = gx * inv;
        ny = gy * inv;
        nz = gz * inv;
        break;
      }
    }
    switch (p.material) {
      case Material::kFacade: {
        const float u = lx + static_cast<float>(p.half.x()) + p.u_offset;
        const float v = Z;
        if (p.brick) {
          const float bh = 0.075f, bw = 0.225f;
          const float row = std::floor(v / bh);
          const float shift = (static_cast<int>(row) & 1) ? 0.5f * bw : 0.f;
          const float col = std::floor((u + shift) / bw);
          const float var =
              hashUnit(hash2(static_cast<int>(col), static_cast<int>(row), ts)) - 0.5f;
          alb = alb * (1.f + 0.35f * var * (1.f - clamp01(fp / bh)));
          const float mortar = std::max(gridLineCoverage(v, bh, 0.01f, fp),
                                        gridLineCoverage(u + shift, bw, 0.01f, fp));
          alb = alb * (1 - mortar) + mortar * 0.5f;
        } else {
          alb = alb * (1.f + 0.25f * tfbm(u, v, ts, 4.f, 3, fp));
        }
        alb = alb * (1.f - 0.35f * intervalCoverage(v, 0.f, 0.45f, fp));  // plinth
        if (p.windows) {  // cornice band at each floor line
          const float vf0 = v - p.floor_h * std::floor(v / p.floor_h + 0.5f);
          const float cor = intervalCoverage(vf0, -0.06f, 0.1f, fp);
          alb = alb * (1 - cor) + cor * std::min(0.75f, alb * 1.6f);
        }
        if (p.windows && v > p.win_sill) {
          const float fl = std::floor(v / p.floor_h);
          const float vf = v - fl * p.floor_h;
          const float uc = u - p.win_pitch * std::floor(u / p.win_pitch) - 0.5f * p.win_pitch;
          const float hw = 0.5f * p.win_w;
          const float outer =
              intervalCoverage(uc, -hw - 0.06f, hw + 0.06f, fp) *
              intervalCoverage(vf, p.win_sill - 0.06f, p.win_sill + p.win_h + 0.06f, fp);
          if (outer > 0.f) {
            const float inner = intervalCoverage(uc, -hw, hw, fp) *
                                intervalCoverage(vf, p.win_sill, p.win_sill + p.win_h, fp);
            const int wi = static_cast<int>(std::floor(u / p.win_pitch));
            const float lit = hashUnit(hash2(wi, static_cast<int>(fl), ts + 17));
            const float glass =
                0.06f + 0.25f * lit * lit + 0.08f * clamp01((vf - p.win_sill) / p.win_h);
            const float frame = 0.55f;
            alb = alb * (1 - outer) + (outer - inner) * frame + inner * glass;
            const float on = hashUnit(hash2(wi, static_cast<int>(fl), ts + 29));
            if (on < lit_windows) emit = inner * (0.8f + 0.6f * lit);
          }
        }
        break;
      }
      case Material::kPole: {
        const float ang = std::atan2(ly, lx) * static_cast<float>(p.half.x());
        alb = alb * (1.f + 0.3f * tfbm(ang * 4.f, Z * 0.5f, ts, 1.f, 2, fp * 2.f));
        break;
      }
      case Material::kTrunk: {
        const float ang = std::atan2(ly, lx) * static_cast<float>(p.half.x());
        alb = alb * (1.f + 0.9f * tfbm(ang * 3.f, Z * 0.6f, ts, 0.3f, 3, fp));
        break;
      }
      case Material::kFoliage: {
        // Leaf clusters with dark gaps between them: tri-planar noise (blended by the normal,
        // so no stripes where a single planar projection would be stretched).
        // Planes with a small weight are skipped (sharpened weights, cheaper).
        const float ax = std::max(std::fabs(nx) - 0.3f, 0.f),
                    ay = std::max(std::fabs(ny) - 0.3f, 0.f);
        const float az = std::max(std::fabs(nz) - 0.3f, 0.f);
        const float wsum = 1.f / (ax + ay + az + 1e-6f);
        float lf = 0.f;
        if (ay > 0.f) lf += ay * tfbm(X, Z, ts, 0.5f, 4, fp, 0.6f);
        if (ax > 0.f) lf += ax * tfbm(Y, Z, ts + 7, 0.5f, 4, fp, 0.6f);
        if (az > 0.f) lf += az * tfbm(X, Y, ts + 13, 0.5f, 4, fp, 0.6f);
        lf *= wsum;
        alb = alb * (0.25f + 1.5f * smooth01(0.5f + 2.2f * lf));
        break;
      }
      case Material::kCarBody:
        alb = alb * (1.f + 0.05f * tfbm(lx, lz, ts, 1.f, 2, fp)) + (nz > 0.5f ? 0.1f : 0.f);
        break;
      case Material::kGlass:
        alb = 0.07f + 0.15f * clamp01(0.5f + 0.5f * nz) + 0.05f * tfbm(lx, lz, ts, 0.7f, 2, fp);
        break;
      case Material::kConcrete:
        alb = alb * (1.f + 0.2f * tfbm(lx + ly, lz, ts, 0.3f, 3, fp));
        break;
    }
    if (p.material == Material::kFoliage) {
      const float self = 0.55f + 0.45f * clamp01(0.5f + 0.5f * nz);
      return std::max(alb, 0.01f) * light(nx, ny, nz, Z) * self;
    }
    return std::max(alb, 0.01f) * light(nx, ny, nz, Z) + emit;
  }

  // ---------------------------------------------------------------- passes
  // Screen bound of an oriented box (clipped at the near plane); false if not in view.
  bool screenBound(const Primitive& p, const Eigen::Matrix3d& R_cw, const Eigen::Vector3d& t_cw,
                   int* u0, int* u1, int* v0, int* v1) const {
    const double c = std::cos(p.yaw), s = std::sin(p.yaw);
    Eigen::Vector3d corners[8];
    for (int k = 0; k < 8; ++k) {
      const double lx = (k & 1 ? 1 : -1) * p.half.x(),
                   ly = (k & 2 ? 1 : -1) * std::max(p.half.y(), 0.0);
      const double lz = (k & 4 ? 1 : -1) * p.half.z();
      const Eigen::Vector3d pw = p.center + Eigen::Vector3d(c * lx - s * ly, s * lx + c * ly, lz);
      corners[k] = R_cw * pw + t_cw;
    }
    double umin = 1e30, umax = -1e30, vmin = 1e30, vmax = -1e30;
    bool any = false;
    auto add = [&](const Eigen::Vector3d& q) {
      const double u = cam.fx * q.x() / q.z() + cam.cx, v = cam.fy * q.y() / q.z() + cam.cy;
      umin = std::min(umin, u);
      umax = std::max(umax, u);
      vmin = std::min(vmin, v);
      vmax = std::max(vmax, v);
      any = true;
    };
    const double zn = kNear;
    for (int k = 0; k < 8; ++k)
      if (corners[k].z() >= zn) add(corners[k]);
    static const int edges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                                     {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
    for (const auto& e : edges) {
      const Eigen::Vector3d& a = corners[e[0]];
      const Eigen::Vector3d& b = corners[e[1]];
      if ((a.z() - zn) * (b.z() - zn) < 0) {
        const double t = (zn - a.z()) / (b.z() - a.z());
        add(a + t * (b - a));
      }
    }
    if (!any) return false;
    *u0 = std::max(0, static_cast<int>(std::floor(umin)) - 1);
    *u1 = std::min(W - 1, static_cast<int>(std::ceil(umax)) + 1);
    *v0 = std::max(0, static_cast<int>(std::floor(vmin)) - 1);
    *v1 = std::min(H - 1, static_cast<int>(std::ceil(vmax)) + 1);
    return *u0 <= *u1 && *v0 <= *v1;
  }

  void castAndShade(const CameraState& st) {
    const Eigen::Matrix3f R = st.R_world_cam.cast<float>();
    cx_w = static_cast<float>(st.p_world_cam.x());
    cy_w = static_cast<float>(st.p_world_cam.y());
    cz_w = static_cast<float>(st.p_world_cam.z());
    const Eigen::Matrix3d R_cw = st.R_world_cam.transpose();
    const Eigen::Vector3d t_cw = -R_cw * st.p_world_cam;
    struct Bound {
      int pi, u0, u1, v0, v1;
    };
    std::vector<Bound> bounds;
    for (int pi = 0; pi < static_cast<int>(world.prims.size()); ++pi) {
      Bound b{pi, 0, 0, 0, 0};
      if (screenBound(world.prims[pi], R_cw, t_cw, &b.u0, &b.u1, &b.v0, &b.v1)) bounds.push_back(b);
    }
    const float fxf = static_cast<float>(cam.fx);
    drawShadows(R_cw, t_cw);
    cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
      for (int v = rows.start; v < rows.end; ++v) {
        const float yc = rcy[v];
        for (int u = 0; u < W; ++u) {
          const int i = v * W + u;
          const float xc = rcx[u];
          const float dx = R(0, 0) * xc + R(0, 1) * yc + R(0, 2);
          const float dy = R(1, 0) * xc + R(1, 1) * yc + R(1, 2);
          const float dz = R(2, 0) * xc + R(2, 1) * yc + R(2, 2);
          dwx[i] = dx;
          dwy[i] = dy;
          dwz[i] = dz;
          float t = kInf;
          int hit = kSky;
          if (dz < -1e-7f) {
            t = -cz_w / dz;
            hit = kGround;
            if (t > kFarGround) {
              t = kInf;
              hit = kSky;
            }
          }
          depth[i] = t;
          id[i] = hit;
        }
        for (const Bound& b : bounds) {
          if (v < b.v0 || v > b.v1) continue;
          const Primitive& p = world.prims[b.pi];
          const float cyw = prim_cy[b.pi], syw = prim_sy[b.pi];
          for (int u = b.u0; u <= b.u1; ++u) {
            const int i = v * W + u;
            const Ray r{cx_w, cy_w, cz_w, dwx[i], dwy[i], dwz[i]};
            float t;
            switch (p.shape) {
              case Shape::kQuad:
                t = hitQuad(p, cyw, syw, r);
                break;
              case Shape::kCylinder:
                t = hitCylinder(p, r);
                break;
              case Shape::kBox:
                t = hitBox(p, cyw, syw, r);
                break;
              default:
                t = hitEllipsoid(p, r);
                break;
            }
            if (t < depth[i]) {
              depth[i] = t;
              id[i] = b.pi + 1;
            }
          }
        }
        // Shade the row.
        for (int u = 0; u < W; ++u) {
          const int i = v * W + u;
          const float dx = dwx[i], dy = dwy[i], dz = dwz[i];
          float L;
          if (id[i] == kSky) {
            L = dz < 0 ? horizonRadiance() : skyRadiance(dx, dy, dz);
          } else {
            const float t = depth[i];
            const float X = cx_w + t * dx, Y = cy_w + t * dy, Z = cz_w + t * dz;
            const float len = std::sqrt(dx * dx + dy * dy + dz * dz);
            const float dist = t * len;
            const float fp0 = dist / fxf;  // m per px, perpendicular to the ray
            if (id[i] == kGround) {
              const float sg = std::max(-dz / len, 0.02f);
              L = shadeGround(X, Y, fp0 / std::sqrt(sg), shadow.at<uint8_t>(v, u) * (1.f / 255.f));
            } else {
              L = shadePrim(id[i] - 1, X, Y, Z, dx, dy, fp0);
            }
            const float haze = std::exp(-dist / 700.f);
            L = L * haze + horizonRadiance() * (1 - haze);
          }
          radiance[i] = L;
          blur_depth[i] = depth[i];
        }
      }
    });
  }

  void drawWires(const CameraState& st, RenderedFrame* out) {
    std::fill(cov_total.begin(), cov_total.end(), 0.f);
    const Eigen::Matrix3d R_cw = st.R_world_cam.transpose();
    const Eigen::Vector3d c = st.p_world_cam;
    const PhotoSpec& ph = world.config.photo;
    out->wires.clear();
    for (const WorldWire& ww : world.wires) {
      WireFrameStats ws;
      ws.id = ww.gt.id;
      ws.min_width_px = std::numeric_limits<float>::infinity();
      touched.clear();
      const float Lw = ww.albedo * static_cast<float>(ph.ambient * 0.8 + ph.sun * 0.45) +
                       (ww.albedo > 0.5f ? 0.08f : 0.f);
      const auto& P = ww.gt.points;
      const double fd = cam.fx * ww.gt.diameter_m;
      for (size_t k = 0; k + 1 < P.size(); ++k) {
        Eigen::Vector3d a = R_cw * (P[k] - c), b = R_cw * (P[k + 1] - c);
        if (a.z() < kNear && b.z() < kNear) continue;
        if (a.z() < kNear) a = a + (kNear - a.z()) / (b.z() - a.z()) * (b - a);
        if (b.z() < kNear) b = b + (kNear - b.z()) / (a.z() - b.z()) * (a - b);
        const double au = cam.fx * a.x() / a.z() + cam.cx, av = cam.fy * a.y() / a.z() + cam.cy;
        const double bu = cam.fx * b.x() / b.z() + cam.cx, bv = cam.fy * b.y() / b.z() + cam.cy;
        const double ia = 1.0 / a.z(), ib = 1.0 / b.z();
        const double wmax = fd * std::max(ia, ib);
        const double margin = 0.5 * wmax + 1.5;
        const int u0 = std::max(0, static_cast<int>(std::floor(std::min(au, bu) - margin)));
        const int u1 = std::min(W - 1, static_cast<int>(std::ceil(std::max(au, bu) + margin)));
        const int v0 = std::max(0, static_cast<int>(std::floor(std::min(av, bv) - margin)));
        const int v1 = std::min(H - 1, static_cast<int>(std::ceil(std::max(av, bv) + margin)));
        if (u0 > u1 || v0 > v1) continue;
        const double ex = bu - au, ey = bv - av;
        const double len2 = ex * ex + ey * ey;
        const double len = std::sqrt(len2);
        if (len < 1e-9) continue;
        const float nx = static_cast<float>(-ey / len), ny = static_cast<float>(ex / len);
        // Half a pixel beyond the segment ends: no gaps on the outside of bends (coverage is
        // max-combined per wire, so overlaps are not counted twice). At the two ends of the
        // wire the band is cut off with a box filter along it instead.
        const double ext = 0.5 / len;
        const bool first = k == 0, last = k + 2 == P.size();
        for (int v = v0; v <= v1; ++v) {
          for (int u = u0; u <= u1; ++u) {
            const double qx = u - au, qy = v - av;
            const double s = (qx * ex + qy * ey) / len2;
            if (s < -ext || s > 1 + ext) continue;
            const double sc = std::min(std::max(s, 0.0), 1.0);
            const double iz = ia + sc * (ib - ia);
            const float w = static_cast<float>(fd * iz);
            const float dist = static_cast<float>(qx * nx + qy * ny);
            if (std::fabs(dist) > 0.5f * w + 1.0f) continue;
            float cov = bandCoverage(dist, w, nx, ny);
            if (first) cov *= clamp01(static_cast<float>(s * len + 0.5));
            if (last) cov *= clamp01(static_cast<float>((1 - s) * len + 0.5));
            if (cov <= 0.f) continue;
            const int i = v * W + u;
            const float z = static_cast<float>(1.0 / iz);
            if (!(z < depth[i])) continue;  // occluded by the scene
            if (cov_wire[i] == 0.f) touched.push_back(i);
            if (cov > cov_wire[i]) {
              cov_wire[i] = cov;
              ws.max_width_px = std::max(ws.max_width_px, w);
              ws.min_width_px = std::min(ws.min_width_px, w);
              if (cov >= 0.3f) blur_depth[i] = z;
            }
          }
        }
      }
      for (int i : touched) {
        const float cv = cov_wire[i];
        const float haze = std::exp(-blur_depth[i] / 700.f);
        const float L = Lw * haze + horizonRadiance() * (1 - haze);
        radiance[i] = radiance[i] * (1 - cv) + L * cv;
        cov_total[i] = 1 - (1 - cov_total[i]) * (1 - cv);
        ++ws.visible_pixels;
        if (cv >= 0.25f) ++ws.mask_pixels;
        cov_wire[i] = 0.f;
      }
      if (ws.visible_pixels == 0) ws.min_width_px = 0;
      out->wires.push_back(ws);
    }
  }

  void motionBlur(const CameraState& st) {
    const double e = world.config.camera.exposure_ms * 1e-3;
    if (!opt.motion_blur || e <= 0) {
      blurred = radiance;
      return;
    }
    const CameraState sa = world.traj.state(st.t - 0.5 * e), sb = world.traj.state(st.t + 0.5 * e);
    const Eigen::Matrix3f Ra = sa.R_world_cam.transpose().cast<float>(),
                          Rb = sb.R_world_cam.transpose().cast<float>();
    const Eigen::Vector3f ca = sa.p_world_cam.cast<float>(), cb = sb.p_world_cam.cast<float>();
    const float fx = static_cast<float>(cam.fx), fy = static_cast<float>(cam.fy);
    const float ccx = static_cast<float>(cam.cx), ccy = static_cast<float>(cam.cy);
    cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
      for (int v = rows.start; v < rows.end; ++v) {
        for (int u = 0; u < W; ++u) {
          const int i = v * W + u;
          const Eigen::Vector3f d(dwx[i], dwy[i], dwz[i]);
          Eigen::Vector3f qa, qb;
          const float z = blur_depth[i];
          if (std::isfinite(z)) {
            const Eigen::Vector3f X(cx_w + z * d.x(), cy_w + z * d.y(), cz_w + z * d.z());
            qa = Ra * (X - ca);
            qb = Rb * (X - cb);
          } else {
            qa = Ra * d;
            qb = Rb * d;
          }
          if (qa.z() < kNear || qb.z() < kNear) {
            blurred[i] = radiance[i];
            continue;
          }
          const float ua = fx * qa.x() / qa.z() + ccx, va = fy * qa.y() / qa.z() + ccy;
          const float ub = fx * qb.x() / qb.z() + ccx, vb = fy * qb.y() / qb.z() + ccy;
          const float mx = ub - ua, my = vb - va;
          const float m = std::sqrt(mx * mx + my * my);
          if (m < 0.25f) {
            blurred[i] = radiance[i];
            continue;
          }
          const int n = std::min(16, static_cast<int>(std::ceil(m)) + 1);  // taps <= 1 px apart
          float acc = 0.f;
          for (int k = 0; k < n; ++k) {
            const float s = (k + 0.5f) / n - 0.5f;
            float x = u + s * mx, y = v + s * my;
            x = std::min(std::max(x, 0.f), static_cast<float>(W - 1));
            y = std::min(std::max(y, 0.f), static_cast<float>(H - 1));
            const int x0 = std::min(static_cast<int>(x), W - 2),
                      y0 = std::min(static_cast<int>(y), H - 2);
            const float ax = x - x0, ay = y - y0;
            const float* r0 = &radiance[y0 * W + x0];
            const float* r1 = r0 + W;
            acc +=
                (r0[0] * (1 - ax) + r0[1] * ax) * (1 - ay) + (r1[0] * (1 - ax) + r1[1] * ax) * ay;
          }
          blurred[i] = acc / n;
        }
      }
    });
  }

  double exposureFactor(double t) const {
    const PhotoSpec& p = world.config.photo;
    double k =
        p.brightness * (1.0 + p.drift * std::sin(2 * M_PI * t / p.drift_period_s + drift_phase));
    for (size_t j = 0; j < step_t.size(); ++j)
      k *= 1.0 + (step_f[j] - 1.0) * smooth01(static_cast<float>((t - step_t[j]) / 0.15));
    return k;
  }

  void develop(const RenderedFrame& f, cv::Mat* img) {
    const PhotoSpec& p = world.config.photo;
    const float k = static_cast<float>(exposureFactor(f.t));
    const float g = static_cast<float>(p.gain);
    const float rn2 = static_cast<float>(p.read_noise * p.read_noise);
    const float sn2 = static_cast<float>(p.shot_noise * p.shot_noise);
    const bool noise = opt.noise;
    const uint32_t seed = static_cast<uint32_t>(world.config.seed);
    img->create(H, W, CV_8UC1);
    float sigma_lut[257];  // noise sigma by grey level (shot + read, times the gain)
    for (int l = 0; l <= 256; ++l) sigma_lut[l] = g * std::sqrt(rn2 + sn2 * l * (1.f / 255.f));
    cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
      for (int v = rows.start; v < rows.end; ++v) {
        uint32_t s = hash2(f.index, v, seed ^ 0x5bd1e995u) | 1u;
        uint8_t* out = img->ptr<uint8_t>(v);
        for (int u = 0; u < W; ++u) {
          const int i = v * W + u;
          float x = k * vig[i] * blurred[i];
          x = clamp01(x) * 4096.f;
          const int xi = std::min(static_cast<int>(x), 4095);
          float y = tone[xi] + (x - xi) * (tone[xi + 1] - tone[xi]);
          if (noise) y += sigma_lut[static_cast<int>(y)] * gauss[xorshift32(s) >> 20];
          const int q = static_cast<int>(std::floor(y + 0.5f));
          out[u] = static_cast<uint8_t>(q < 0 ? 0 : (q > 255 ? 255 : q));
        }
      }
    });
  }
};

Renderer::Renderer(const World& world, const RenderOptions& options)
    : impl_(new Impl(world, options)) {
  cam_ = impl_->cam;
}
Renderer::~Renderer() { delete impl_; }

double Renderer::exposureFactor(double t) const { return impl_->exposureFactor(t); }

void Renderer::render(int index, RenderedFrame* out) {
  Impl& m = *impl_;
  out->index = index;
  out->stamp_ns = frameStampNs(m.world.config, index);
  out->t = (out->stamp_ns - frameStampNs(m.world.config, 0)) * 1e-9;
  out->state = m.world.traj.state(out->t);
  m.castAndShade(out->state);
  m.drawWires(out->state, out);
  out->coverage.create(m.H, m.W, CV_32FC1);
  out->mask.create(m.H, m.W, CV_8UC1);
  for (int v = 0; v < m.H; ++v) {
    float* c = out->coverage.ptr<float>(v);
    uint8_t* k = out->mask.ptr<uint8_t>(v);
    for (int u = 0; u < m.W; ++u) {
      c[u] = m.cov_total[v * m.W + u];
      k[u] = c[u] >= 0.25f ? 255 : 0;
    }
  }
  m.motionBlur(out->state);
  m.develop(*out, &out->image);
}

}  // namespace twv::synth
