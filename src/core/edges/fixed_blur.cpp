#include "thin_wire_vo/core/edges/fixed_blur.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

// Runtime dispatch between an AVX2 build of the hot loops and the baseline (GCC ifunc).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define TWV_MULTIVERSION __attribute__((target_clones("avx2", "default")))
#else
#define TWV_MULTIVERSION
#endif

namespace twv {
namespace edges_internal {
namespace {

// Building blocks of the passes, each one vectorisable loop over a row (separate
// functions so that the restrict qualifiers hold and each gets its AVX2 clone).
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

// Horizontal pass of one row: out = (sum_k taps[k] * (c[x-k] + c[x+k])) >> 1, i.e. the
// 8-bit input (sum of taps = 256) at kBlurScale = 128 units. 16-bit modular arithmetic is
// exact because the final sum is < 2^16. `tmp` is a row of scratch.
void horizontalRow(const uint16_t* c, int w, const uint16_t* taps, int radius, uint16_t* tmp,
                   uint16_t* out) {
  mulRow(c, w, taps[0], tmp);
  for (int k = 1; k <= radius; ++k) macPairRow(c - k, c + k, w, taps[k], tmp);
  halveRow(tmp, w, out);
}

// Vertical pass of one row: out = sum_k mulhi(rows[R-k] + rows[R+k], taps[k]) (taps sum to
// 2^16, inputs <= 32640 so pair sums fit in 16 bits). Keeps kBlurScale units.
void verticalRow(const uint16_t* const* rows, int w, const uint16_t* taps, int radius,
                 uint16_t* out) {
  mulhiRow(rows[radius], w, taps[0], out);
  for (int k = 1; k <= radius; ++k)
    machiPairRow(rows[radius - k], rows[radius + k], w, taps[k], out);
}

TWV_MULTIVERSION
void widenRow(const uint8_t* __restrict in, int w, uint16_t* __restrict out) {
  for (int x = 0; x < w; ++x) out[x] = in[x];
}

TWV_MULTIVERSION
void storeG0(const uint16_t* __restrict in, int w, int16_t* __restrict out) {
  for (int x = 0; x < w; ++x) out[x] = static_cast<int16_t>(in[x]);
}

TWV_MULTIVERSION
void storeDog(const int16_t* __restrict g0, const uint16_t* __restrict g1, int w,
              int16_t* __restrict out) {
  for (int x = 0; x < w; ++x) out[x] = static_cast<int16_t>(g0[x] - static_cast<int16_t>(g1[x]));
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
  acc_.resize(static_cast<size_t>(w) * 3);
  h0_.create(ring, w, CV_16UC1);
  h1_.create(ring, w, CV_16UC1);
  g0.create(h, w, CV_16SC1);
  dog.create(h, w, CV_16SC1);
  uint16_t* c = pad_.data() + r;
  uint16_t* tmp = acc_.data() + 2 * w;
  int computed = 0;  // horizontal rows done so far
  auto horizontal = [&](int row) {
    const uint8_t* in = gray.ptr<uint8_t>(row);
    widenRow(in, w, c);
    for (int x = 1; x <= r; ++x) {
      c[-x] = in[0];
      c[w - 1 + x] = in[w - 1];
    }
    horizontalRow(c, w, k0.h.data(), k0.radius, tmp, h0_.ptr<uint16_t>(row % ring));
    horizontalRow(c, w, k1.h.data(), k1.radius, tmp, h1_.ptr<uint16_t>(row % ring));
  };
  const uint16_t* rows[2 * 64 + 1];
  uint16_t* a0 = acc_.data();
  uint16_t* a1 = acc_.data() + w;
  for (int y = 0; y < h; ++y) {
    // Rows y-r .. y+r (clamped) are needed; row y-r-1 is no longer, so its slot is free.
    for (const int last = std::min(y + r, h - 1); computed <= last; ++computed)
      horizontal(computed);
    for (int k = -k0.radius; k <= k0.radius; ++k)
      rows[k0.radius + k] = h0_.ptr<uint16_t>(std::min(std::max(y + k, 0), h - 1) % ring);
    verticalRow(rows, w, k0.v.data(), k0.radius, a0);
    for (int k = -k1.radius; k <= k1.radius; ++k)
      rows[k1.radius + k] = h1_.ptr<uint16_t>(std::min(std::max(y + k, 0), h - 1) % ring);
    verticalRow(rows, w, k1.v.data(), k1.radius, a1);
    int16_t* g0row = g0.ptr<int16_t>(y);
    storeG0(a0, w, g0row);
    storeDog(g0row, a1, w, dog.ptr<int16_t>(y));
  }
}

}  // namespace edges_internal
}  // namespace twv
