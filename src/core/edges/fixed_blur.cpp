#include "thin_wire_vo/core/edges/fixed_blur.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

// Runtime dispatch between AVX-512 (x86-64-v4), AVX2 and baseline builds of the hot loops
// (GCC ifunc).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define TWV_MULTIVERSION __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#else
#define TWV_MULTIVERSION
#endif
#if defined(__GNUC__) && !defined(__clang__)
#define TWV_IVDEP _Pragma("GCC ivdep")  // row pointers never alias the output row
#else
#define TWV_IVDEP
#endif

namespace twv {
namespace edges_internal {
namespace {

// Building blocks of the passes, each one vectorisable loop over a row (separate
// functions so that the restrict qualifiers hold and each gets its vector clones).
TWV_MULTIVERSION __attribute__((noinline)) void mulRow(const uint16_t* __restrict c, int w,
                                                       uint16_t t, uint16_t* __restrict out) {
  for (int x = 0; x < w; ++x) out[x] = static_cast<uint16_t>(t * c[x]);
}

TWV_MULTIVERSION __attribute__((noinline)) void macPairRow(const uint16_t* __restrict a,
                                                           const uint16_t* __restrict b, int w,
                                                           uint16_t t, uint16_t* __restrict out) {
  for (int x = 0; x < w; ++x)
    out[x] = static_cast<uint16_t>(out[x] +
                                   static_cast<uint16_t>(t * static_cast<uint16_t>(a[x] + b[x])));
}

TWV_MULTIVERSION __attribute__((noinline)) void halveRow(const uint16_t* __restrict in, int w,
                                                         uint16_t* __restrict out) {
  for (int x = 0; x < w; ++x) out[x] = static_cast<uint16_t>(in[x] >> 1);
}

inline uint16_t mulhi(uint16_t a, uint16_t b) {
  return static_cast<uint16_t>((static_cast<uint32_t>(a) * b) >> 16);
}

TWV_MULTIVERSION __attribute__((noinline)) void mulhiRow(const uint16_t* __restrict c, int w,
                                                         uint16_t t, uint16_t* __restrict out) {
  for (int x = 0; x < w; ++x) out[x] = mulhi(c[x], t);
}

TWV_MULTIVERSION __attribute__((noinline)) void machiPairRow(const uint16_t* __restrict a,
                                                             const uint16_t* __restrict b, int w,
                                                             uint16_t t, uint16_t* __restrict out) {
  for (int x = 0; x < w; ++x)
    out[x] = static_cast<uint16_t>(out[x] + mulhi(static_cast<uint16_t>(a[x] + b[x]), t));
}

TWV_MULTIVERSION __attribute__((noinline)) void subFromRow(const uint16_t* __restrict sub, int w,
                                                           uint16_t* __restrict out) {
  for (int x = 0; x < w; ++x) out[x] = static_cast<uint16_t>(sub[x] - out[x]);
}

// Fused passes for a compile-time radius: all taps are summed in registers, one loop per
// row (the tap-by-tap loops below serve the radii without an instance). Same arithmetic,
// so the same results bit for bit.
constexpr int kMaxFusedRadius = 10;

// out = (sum_k taps[k] * (c[x-k] + c[x+k])) >> 1, 16-bit modular (exact: the sum < 2^16).
template <int R>
__attribute__((always_inline)) inline void horizontalFused(const uint16_t* __restrict c, int w,
                                                           const uint16_t* taps,
                                                           uint16_t* __restrict out) {
  uint16_t t[R + 1];
  for (int k = 0; k <= R; ++k) t[k] = taps[k];
  for (int x = 0; x < w; ++x) {
    uint16_t s = static_cast<uint16_t>(t[0] * c[x]);
    for (int k = 1; k <= R; ++k)
      s = static_cast<uint16_t>(
          s + static_cast<uint16_t>(t[k] * static_cast<uint16_t>(c[x - k] + c[x + k])));
    out[x] = static_cast<uint16_t>(s >> 1);
  }
}

// s = sum_k mulhi(rows[R-k] + rows[R+k], taps[k]); out = s, or sub - s when kSub.
template <int R, bool kSub>
__attribute__((always_inline)) inline void verticalFused(const uint16_t* const* rows, int w,
                                                         const uint16_t* taps, const uint16_t* sub,
                                                         uint16_t* out) {
  uint16_t t[R + 1];
  const uint16_t* r[2 * R + 1];
  for (int k = 0; k <= R; ++k) t[k] = taps[k];
  for (int k = 0; k <= 2 * R; ++k) r[k] = rows[k];
  TWV_IVDEP
  for (int x = 0; x < w; ++x) {
    uint16_t s = mulhi(r[R][x], t[0]);
    for (int k = 1; k <= R; ++k)
      s = static_cast<uint16_t>(s + mulhi(static_cast<uint16_t>(r[R - k][x] + r[R + k][x]), t[k]));
    out[x] = kSub ? static_cast<uint16_t>(sub[x] - s) : s;
  }
}

#define TWV_RADIUS_CASES(F) F(1) F(2) F(3) F(4) F(5) F(6) F(7) F(8) F(9) F(10)

// Returns false if the radius has no fused instance.
TWV_MULTIVERSION bool horizontalDispatch(const uint16_t* c, int w, const uint16_t* taps, int radius,
                                         uint16_t* out) {
  switch (radius) {
#define TWV_CASE(R)                      \
  case R:                                \
    horizontalFused<R>(c, w, taps, out); \
    return true;
    TWV_RADIUS_CASES(TWV_CASE)
#undef TWV_CASE
    default:
      return false;
  }
}

TWV_MULTIVERSION bool verticalDispatch(const uint16_t* const* rows, int w, const uint16_t* taps,
                                       int radius, const uint16_t* sub, uint16_t* out) {
  switch (radius) {
#define TWV_CASE(R)                                         \
  case R:                                                   \
    if (sub)                                                \
      verticalFused<R, true>(rows, w, taps, sub, out);      \
    else                                                    \
      verticalFused<R, false>(rows, w, taps, nullptr, out); \
    return true;
    TWV_RADIUS_CASES(TWV_CASE)
#undef TWV_CASE
    default:
      return false;
  }
}
#undef TWV_RADIUS_CASES

// Both kernels in one loop for the default radii (sigma 1.0 and 1.6): the input row is
// read once, and the vertical pass writes g0 and the DoG together. Same arithmetic.
constexpr int kDualR0 = 3, kDualR1 = 5;

TWV_MULTIVERSION void horizontalDual(const uint16_t* __restrict c, int w, const uint16_t* taps0,
                                     const uint16_t* taps1, uint16_t* __restrict out0,
                                     uint16_t* __restrict out1) {
  uint16_t t0[kDualR0 + 1], t1[kDualR1 + 1];
  for (int k = 0; k <= kDualR0; ++k) t0[k] = taps0[k];
  for (int k = 0; k <= kDualR1; ++k) t1[k] = taps1[k];
  for (int x = 0; x < w; ++x) {
    uint16_t pair[kDualR1 + 1];
    pair[0] = c[x];
    for (int k = 1; k <= kDualR1; ++k) pair[k] = static_cast<uint16_t>(c[x - k] + c[x + k]);
    uint16_t s0 = static_cast<uint16_t>(t0[0] * pair[0]);
    for (int k = 1; k <= kDualR0; ++k) s0 = static_cast<uint16_t>(s0 + t0[k] * pair[k]);
    uint16_t s1 = static_cast<uint16_t>(t1[0] * pair[0]);
    for (int k = 1; k <= kDualR1; ++k) s1 = static_cast<uint16_t>(s1 + t1[k] * pair[k]);
    out0[x] = static_cast<uint16_t>(s0 >> 1);
    out1[x] = static_cast<uint16_t>(s1 >> 1);
  }
}

TWV_MULTIVERSION void verticalDual(const uint16_t* const* rows0, const uint16_t* const* rows1,
                                   int w, const uint16_t* taps0, const uint16_t* taps1,
                                   uint16_t* g0, uint16_t* dog) {
  uint16_t t0[kDualR0 + 1], t1[kDualR1 + 1];
  const uint16_t* a[2 * kDualR0 + 1];
  const uint16_t* b[2 * kDualR1 + 1];
  for (int k = 0; k <= kDualR0; ++k) t0[k] = taps0[k];
  for (int k = 0; k <= kDualR1; ++k) t1[k] = taps1[k];
  for (int k = 0; k <= 2 * kDualR0; ++k) a[k] = rows0[k];
  for (int k = 0; k <= 2 * kDualR1; ++k) b[k] = rows1[k];
  TWV_IVDEP
  for (int x = 0; x < w; ++x) {
    uint16_t s0 = mulhi(a[kDualR0][x], t0[0]);
    for (int k = 1; k <= kDualR0; ++k)
      s0 = static_cast<uint16_t>(
          s0 + mulhi(static_cast<uint16_t>(a[kDualR0 - k][x] + a[kDualR0 + k][x]), t0[k]));
    uint16_t s1 = mulhi(b[kDualR1][x], t1[0]);
    for (int k = 1; k <= kDualR1; ++k)
      s1 = static_cast<uint16_t>(
          s1 + mulhi(static_cast<uint16_t>(b[kDualR1 - k][x] + b[kDualR1 + k][x]), t1[k]));
    g0[x] = s0;
    dog[x] = static_cast<uint16_t>(s0 - s1);
  }
}

// Horizontal pass of one row: out = (sum_k taps[k] * (c[x-k] + c[x+k])) >> 1, i.e. the
// 8-bit input (sum of taps = 256) at kBlurScale = 128 units. 16-bit modular arithmetic is
// exact because the final sum is < 2^16. `tmp` is a row of scratch.
void horizontalRow(const uint16_t* c, int w, const uint16_t* taps, int radius, uint16_t* tmp,
                   uint16_t* out) {
  if (horizontalDispatch(c, w, taps, radius, out)) return;
  mulRow(c, w, taps[0], tmp);
  for (int k = 1; k <= radius; ++k) macPairRow(c - k, c + k, w, taps[k], tmp);
  halveRow(tmp, w, out);
}

// Vertical pass of one row: out = sum_k mulhi(rows[R-k] + rows[R+k], taps[k]) (taps sum to
// 2^16, inputs <= 32640 so pair sums fit in 16 bits). Keeps kBlurScale units. With `sub`,
// out = sub - that sum (the DoG).
void verticalRow(const uint16_t* const* rows, int w, const uint16_t* taps, int radius,
                 const uint16_t* sub, uint16_t* out) {
  if (verticalDispatch(rows, w, taps, radius, sub, out)) return;
  mulhiRow(rows[radius], w, taps[0], out);
  for (int k = 1; k <= radius; ++k)
    machiPairRow(rows[radius - k], rows[radius + k], w, taps[k], out);
  if (sub) subFromRow(sub, w, out);
}

TWV_MULTIVERSION
void widenRow(const uint8_t* __restrict in, int w, uint16_t* __restrict out) {
  for (int x = 0; x < w; ++x) out[x] = in[x];
}

}  // namespace

FixedKernel makeKernel(double sigma) {
  if (!(sigma >= 0.5) || !(sigma <= 20.0))
    throw std::invalid_argument("edge blur sigma must be within [0.5, 20] px");
  FixedKernel k;
  k.radius = std::max(1, static_cast<int>(std::ceil(3.0 * sigma)));
  std::vector<double> g(k.radius + 1);
  double sum = 0.0;
  for (int i = 0; i <= k.radius; ++i) {
    g[i] = std::exp(-0.5 * i * i / (sigma * sigma));
    sum += (i == 0 ? 1.0 : 2.0) * g[i];
  }
  auto quantise = [&](double total, std::vector<uint16_t>& taps) {
    taps.assign(k.radius + 1, 0);
    double side = 0.0;
    for (int i = 1; i <= k.radius; ++i) {
      taps[i] = static_cast<uint16_t>(std::lround(total * g[i] / sum));
      side += 2.0 * taps[i];
    }
    taps[0] = static_cast<uint16_t>(total - side);  // exact total, symmetric kernel
  };
  quantise(256.0, k.h);
  quantise(65536.0, k.v);
  return k;
}

// Horizontal results live in ring buffers of 2R+1 rows (R = the larger radius), so the
// whole sweep touches the input, g0 and dog images once and a few tens of KB besides.
void DualBlur::run(const cv::Mat& gray, const FixedKernel& k0, const FixedKernel& k1, cv::Mat& g0,
                   cv::Mat& dog) {
  const int w = gray.cols, h = gray.rows;
  const int r = std::max(k0.radius, k1.radius);
  const int ring = 2 * r + 1;
  pad_.resize(static_cast<size_t>(w) + 2 * r);
  acc_.resize(static_cast<size_t>(w));
  h0_.create(ring, w, CV_16UC1);
  h1_.create(ring, w, CV_16UC1);
  g0.create(h, w, CV_16SC1);
  dog.create(h, w, CV_16SC1);
  uint16_t* c = pad_.data() + r;
  uint16_t* tmp = acc_.data();  // scratch of the tap-by-tap fallback
  int computed = 0;             // horizontal rows done so far
  const bool dual = k0.radius == kDualR0 && k1.radius == kDualR1;
  auto horizontal = [&](int row) {
    const uint8_t* in = gray.ptr<uint8_t>(row);
    widenRow(in, w, c);
    for (int x = 1; x <= r; ++x) {
      c[-x] = in[0];
      c[w - 1 + x] = in[w - 1];
    }
    if (dual) {
      horizontalDual(c, w, k0.h.data(), k1.h.data(), h0_.ptr<uint16_t>(row % ring),
                     h1_.ptr<uint16_t>(row % ring));
      return;
    }
    horizontalRow(c, w, k0.h.data(), k0.radius, tmp, h0_.ptr<uint16_t>(row % ring));
    horizontalRow(c, w, k1.h.data(), k1.radius, tmp, h1_.ptr<uint16_t>(row % ring));
  };
  const uint16_t* rows[2 * 64 + 1];
  for (int y = 0; y < h; ++y) {
    // Rows y-r .. y+r (clamped) are needed; row y-r-1 is no longer, so its slot is free.
    for (const int last = std::min(y + r, h - 1); computed <= last; ++computed)
      horizontal(computed);
    for (int k = -k0.radius; k <= k0.radius; ++k)
      rows[k0.radius + k] = h0_.ptr<uint16_t>(std::min(std::max(y + k, 0), h - 1) % ring);
    // g0 and dog are int16 images holding values < 2^15: stored through uint16 pointers.
    uint16_t* g0row = reinterpret_cast<uint16_t*>(g0.ptr<int16_t>(y));
    if (dual) {
      const uint16_t* rows1[2 * kDualR1 + 1];
      for (int k = -k1.radius; k <= k1.radius; ++k)
        rows1[k1.radius + k] = h1_.ptr<uint16_t>(std::min(std::max(y + k, 0), h - 1) % ring);
      verticalDual(rows, rows1, w, k0.v.data(), k1.v.data(), g0row,
                   reinterpret_cast<uint16_t*>(dog.ptr<int16_t>(y)));
      continue;
    }
    verticalRow(rows, w, k0.v.data(), k0.radius, nullptr, g0row);
    for (int k = -k1.radius; k <= k1.radius; ++k)
      rows[k1.radius + k] = h1_.ptr<uint16_t>(std::min(std::max(y + k, 0), h - 1) % ring);
    verticalRow(rows, w, k1.v.data(), k1.radius, g0row,
                reinterpret_cast<uint16_t*>(dog.ptr<int16_t>(y)));
  }
}

}  // namespace edges_internal
}  // namespace twv
