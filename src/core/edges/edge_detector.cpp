// Edge extraction after REBVO (Tarrio & Pedre 2015) and the thesis' linking / filtering
// steps, written from their descriptions.
#include "thin_wire_vo/core/edges/edge_detector.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "thin_wire_vo/core/common/timing.h"

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define TWV_EDGES_MULTIVERSION __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#define TWV_EDGES_AVX2 1
#include <immintrin.h>
#else
#define TWV_EDGES_MULTIVERSION
#endif

namespace twv {
namespace {

constexpr double kRefArea = 752.0 * 480.0;  // px^2, image area target_points refers to
// Controller histogram of candidate gradient norms: bins on log2(|grad|^2) taken from
// the float bit pattern (piecewise-linear log, monotonic), 2^kHistBinsLog2Oct bins per
// octave of |grad|^2, starting at (threshold / kHistSpan)^2. One frame thus sees the exact
// threshold for brightness changes up to a factor kHistSpan down (and any factor up).
constexpr int kHistBinsLog2Oct = 4;
constexpr int kHistShift = 23 - kHistBinsLog2Oct;
constexpr float kHistSpan = 4.f;
constexpr int kHistBins = 64 << kHistBinsLog2Oct;  // 64 octaves of |grad|^2: everything
// Candidates below the threshold only feed the histogram; they are evaluated on every
// kSubRows-th row (weight kSubRows) to save time.
constexpr int kSubRows = 4;
// Gradient unit of the fixed-point images: central difference of g0 = 2 * kBlurScale * grad.
constexpr float kGradUnit = 2.f * edges_internal::kBlurScale;

inline uint32_t floatBits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, sizeof(u));
  return u;
}
inline float bitsFloat(uint32_t u) {
  float f;
  std::memcpy(&f, &u, sizeof(f));
  return f;
}

// Bits set in a 64-bit word (portable: the baseline x86-64 has no popcnt instruction).
inline int popcount64(uint64_t v) {
  v = v - ((v >> 1) & 0x5555555555555555ull);
  v = (v & 0x3333333333333333ull) + ((v >> 2) & 0x3333333333333333ull);
  v = (v + (v >> 4)) & 0x0f0f0f0f0f0f0f0full;
  return static_cast<int>((v * 0x0101010101010101ull) >> 56);
}

inline int roundToInt(float v) { return static_cast<int>(std::floor(v + 0.5f)); }

// Wraps an angle difference to [-pi, pi).
inline float wrapPi(float a) {
  constexpr float kPi = 3.14159265f;
  while (a >= kPi) a -= 2.f * kPi;
  while (a < -kPi) a += 2.f * kPi;
  return a;
}

}  // namespace

EdgeDetector::EdgeDetector(const EdgeParams& params)
    : params_(params), threshold_(params.initial_threshold) {
  if (!(params.sigma1 > params.sigma0))
    throw std::invalid_argument("edges: sigma1 must be larger than sigma0");
  k0_ = edges_internal::makeKernel(params.sigma0);
  k1_ = edges_internal::makeKernel(params.sigma1);
  hist_.assign(kHistBins, 0);
#ifdef TWV_EDGES_AVX2
  // TWV_EDGES_NO_AVX2 (set in the environment) forces the plain zero-crossing test, to
  // check that both give the same points.
  use_avx2_ = __builtin_cpu_supports("avx2") && !std::getenv("TWV_EDGES_NO_AVX2");
  use_avx512_ = use_avx2_ && __builtin_cpu_supports("avx512f") &&
                __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw") &&
                __builtin_cpu_supports("popcnt") && !std::getenv("TWV_EDGES_NO_AVX512");
#endif
}

void EdgeDetector::smooth(const cv::Mat& gray) { blur_.run(gray, k0_, k1_, g0_, dog_); }

namespace {

// Vectorised prefilter of one row: gradient L1 norm (an upper bound of the L2 norm) at
// least l1_min, and, along the image axis closest to the gradient, a DoG sign change with
// a neighbour such that the crossing may lie within half a pixel of this one (|DoG| here
// at most 1.23x the neighbour's, a margin over the linear-interpolation half-pixel test
// for the cubic that follows on the few survivors). Branch-free
// 16-bit arithmetic so that it vectorises.
TWV_EDGES_MULTIVERSION
void prefilterRow(const int16_t* __restrict gm, const int16_t* __restrict g,
                  const int16_t* __restrict gp, const int16_t* __restrict dm,
                  const int16_t* __restrict d, const int16_t* __restrict dp, int x0, int x1,
                  uint16_t l1_min, uint8_t* __restrict flags) {
  auto abs16 = [](int16_t v) {
    const int16_t s = static_cast<int16_t>(v >> 15);
    return static_cast<uint16_t>((v ^ s) - s);
  };
  for (int x = x0; x < x1; ++x) {
    const uint16_t ax = abs16(static_cast<int16_t>(g[x + 1] - g[x - 1]));
    const uint16_t ay = abs16(static_cast<int16_t>(gp[x] - gm[x]));
    const uint16_t l1 = static_cast<uint16_t>(ax + ay);
    const int16_t m = static_cast<int16_t>(-static_cast<int16_t>(ax >= ay));  // x axis: all ones
    const int16_t c = d[x];
    const int16_t nm = static_cast<int16_t>((d[x - 1] & m) | (dm[x] & ~m));
    const int16_t np = static_cast<int16_t>((d[x + 1] & m) | (dp[x] & ~m));
    const uint16_t acs = abs16(c);
    const uint16_t ac2 = static_cast<uint16_t>(acs - (acs >> 3) - (acs >> 4));  // 0.81 |c|
    const uint16_t am = abs16(nm), ap = abs16(np);
    const int16_t sm = static_cast<int16_t>((c ^ nm) >> 15);  // all ones on a sign change
    const int16_t sp = static_cast<int16_t>((c ^ np) >> 15);
    const int16_t ok_m = static_cast<int16_t>(sm & -static_cast<int16_t>(ac2 <= am));
    const int16_t ok_p = static_cast<int16_t>(sp & -static_cast<int16_t>(ac2 <= ap));
    flags[x] = static_cast<uint8_t>((ok_m | ok_p) & static_cast<int16_t>(l1 >= l1_min));
  }
}

// Root in [0, 1] of the cubic through (-1, q0), (0, q1), (1, q2), (2, q3), given q1 < 0 < q2.
// The DoG across an edge is odd about its zero crossing but far from linear over +-1 px,
// so a linear (or plane) fit is biased by up to ~0.04-0.08 px; the cubic much less (see
// the subpixel tests). Also returns the slope of the cubic at the root.
inline float cubicRoot(float q0, float q1, float q2, float q3, float* slope) {
  const float c0 = q1;
  const float c1 = -q0 * (1.f / 3.f) - 0.5f * q1 + q2 - q3 * (1.f / 6.f);
  const float c2 = 0.5f * (q0 + q2) - q1;
  const float c3 = (q3 - q0) * (1.f / 6.f) + 0.5f * (q1 - q2);
  // The linear guess is within a few hundredths of a pixel of the root: two Newton steps
  // converge; a step that leaves [0, 1] (a non-monotonic noisy cubic) keeps the guess.
  const float t_lin = q1 / (q1 - q2);
  float t = t_lin;
  for (int it = 0; it < 2; ++it) {
    const float f = c0 + t * (c1 + t * (c2 + t * c3));
    const float d = c1 + t * (2.f * c2 + 3.f * t * c3);
    if (!(d > 0.f)) break;
    t -= f / d;
  }
  if (!(t >= 0.f && t <= 1.f)) t = t_lin;
  *slope = c1 + t * (2.f * c2 + 3.f * t * c3);
  return t;
}

// Exact zero-crossing test of a pixel whose fixed-point gradient (gx, gy), n2 = |grad|^2
// (kGradUnit units) is given. Along the image axis closest to the gradient, the DoG
// (signed so that it rises along the gradient) must change sign next to the pixel; the
// crossing is located with a cubic through the 4 samples around it and must lie within
// half a pixel of the centre (one point per row or column crossed: thinning). The DoG
// slope across the edge at the crossing must be at least dog_slope_ratio * |grad| (a true
// step, not a flat or inverted crossing). Subpixel position = the crossing projected on
// the gradient line through the pixel centre.
//
// The test runs on batches of pixels held as structure of arrays (ZcBatch): the plain
// version below, and an AVX2 version doing the same IEEE operations in the same order
// on 8 pixels at once, branch-free (hence the same results bit for bit).
struct ZcBatch {
  // Inputs per pixel: gradient, |gradient|^2, pixel x (y is the row's), and the DoG at
  // -2..+2 steps along the axis closest to the gradient.
  float *gx, *gy, *n2, *px, *s[5];
  // Outputs: subpixel position, unit gradient, |gradient| (kGradUnit units); ok = 1 bit
  // per pixel (8 per byte).
  float *ox, *oy, *onx, *ony, *onorm;
  uint8_t* ok;
};

// Rows around the batch's row: fine image at y-1, y, y+1, DoG at y (stride in elements).
struct ZcRows {
  const int16_t *gm, *g, *gp, *d;
  int stride;
};

// Fills the batch inputs for the pixels xs[0..n) of the row (plain version; the AVX2
// kernel gathers them itself).
void zcGatherPlain(const ZcRows& r, const int* xs, int n, const ZcBatch& b) {
  for (int i = 0; i < n; ++i) {
    const int x = xs[i];
    const int gxi = r.g[x + 1] - r.g[x - 1], gyi = r.gp[x] - r.gm[x];
    const float gx = static_cast<float>(gxi), gy = static_cast<float>(gyi);
    const int step = std::abs(gxi) >= std::abs(gyi) ? 1 : r.stride;
    const int16_t* c = r.d + x;
    b.gx[i] = gx;
    b.gy[i] = gy;
    b.n2[i] = gx * gx + gy * gy;
    b.px[i] = static_cast<float>(x);
    for (int k = 0; k < 5; ++k) b.s[k][i] = c[(k - 2) * step];
  }
}

inline bool zcLane(const ZcBatch& b, int i, float py, float slope_ratio, float eval_n2) {
  if (!(b.n2[i] >= eval_n2)) return false;
  const float gx = b.gx[i], gy = b.gy[i];
  const bool along_x = std::abs(gx) >= std::abs(gy);
  const float g_axis = along_x ? gx : gy;
  const float sgn = g_axis > 0.f ? 1.f : -1.f;
  const float f0 = sgn * b.s[2][i];
  float t, slope_axis;
  if (f0 < 0.f) {
    const float fp = sgn * b.s[3][i];
    if (fp <= 0.f) return false;
    t = cubicRoot(sgn * b.s[1][i], f0, fp, sgn * b.s[4][i], &slope_axis);
    if (t > 0.5f) return false;
  } else {
    const float fm = sgn * b.s[1][i];
    if (fm >= 0.f) return false;
    t = cubicRoot(sgn * b.s[0][i], fm, f0, sgn * b.s[3][i], &slope_axis) - 1.f;
    if (t <= -0.5f) return false;
  }
  const float norm_s = std::sqrt(b.n2[i]);
  const float inv = 1.f / norm_s;
  const float nx = gx * inv, ny = gy * inv;
  const float cos_axis = std::abs(along_x ? nx : ny);
  // Slope along the axis = slope across the edge * cos(angle to the axis).
  if (slope_axis <= slope_ratio * norm_s * cos_axis) return false;
  // Crossing at distance t along the axis; its distance along the gradient is t * cos.
  const float dist = sgn * t * cos_axis;
  b.ox[i] = b.px[i] + dist * nx;
  b.oy[i] = py + dist * ny;
  b.onx[i] = nx;
  b.ony[i] = ny;
  b.onorm[i] = norm_s;
  return true;
}

void zcBatchPlain(const ZcRows& r, const int* xs, const ZcBatch& b, int n, float py,
                  float slope_ratio, float eval_n2) {
  zcGatherPlain(r, xs, n, b);
  for (int i0 = 0; i0 < n; i0 += 8) {
    uint8_t bits = 0;
    for (int i = i0; i < std::min(n, i0 + 8); ++i)
      bits |= static_cast<uint8_t>(zcLane(b, i, py, slope_ratio, eval_n2) << (i - i0));
    b.ok[i0 >> 3] = bits;
  }
}

#ifdef TWV_EDGES_AVX2
// 16-bit samples through 32-bit gathers at byte offsets (the low half is the sample).
__attribute__((target("avx2"), always_inline)) inline __m256 gather16(const int16_t* base,
                                                                      __m256i byte_off) {
  const __m256i v = _mm256_i32gather_epi32(reinterpret_cast<const int*>(base), byte_off, 1);
  return _mm256_cvtepi32_ps(_mm256_srai_epi32(_mm256_slli_epi32(v, 16), 16));
}

// The AVX2 twin of zcLane (+ cubicRoot): both branches of the polarity test computed and
// blended, the Newton loop's early exit as a lane mask. Inputs padded to a multiple of 8.
__attribute__((target("avx2"))) void zcBatchAvx2(const ZcRows& r, const int* xs, const ZcBatch& b,
                                                 int n, float py, float slope_ratio,
                                                 float eval_n2) {
  const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.f);
  const __m256 mone = _mm256_set1_ps(-1.f), half = _mm256_set1_ps(0.5f);
  const __m256 mhalf = _mm256_set1_ps(-0.5f), two = _mm256_set1_ps(2.f);
  const __m256 three = _mm256_set1_ps(3.f), third = _mm256_set1_ps(1.f / 3.f);
  const __m256 sixth = _mm256_set1_ps(1.f / 6.f), ratio = _mm256_set1_ps(slope_ratio);
  const __m256 vpy = _mm256_set1_ps(py);
  const __m256 absmask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
  const __m256 signmask = _mm256_castsi256_ps(_mm256_set1_epi32(static_cast<int>(0x80000000u)));
  const __m256 veval = _mm256_set1_ps(eval_n2);
  const __m256i vstride = _mm256_set1_epi32(r.stride), vone = _mm256_set1_epi32(1);
  for (int i = 0; i < n; i += 8) {
    const __m256i vx = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(xs + i));
    const __m256i bx = _mm256_add_epi32(vx, vx);  // byte offset of x
    const __m256i two_b = _mm256_set1_epi32(2);
    // Integer gradient (exact in float), as zcGatherPlain.
    const __m256 gx = _mm256_sub_ps(gather16(r.g, _mm256_add_epi32(bx, two_b)),
                                    gather16(r.g, _mm256_sub_epi32(bx, two_b)));
    const __m256 gy = _mm256_sub_ps(gather16(r.gp, bx), gather16(r.gm, bx));
    const __m256 n2 = _mm256_add_ps(_mm256_mul_ps(gx, gx), _mm256_mul_ps(gy, gy));
    const __m256 along =
        _mm256_cmp_ps(_mm256_and_ps(gx, absmask), _mm256_and_ps(gy, absmask), _CMP_GE_OQ);
    const __m256i step = _mm256_castps_si256(
        _mm256_blendv_ps(_mm256_castsi256_ps(vstride), _mm256_castsi256_ps(vone), along));
    const __m256i step_b = _mm256_add_epi32(step, step);  // bytes
    __m256 sv[5];
    sv[2] = gather16(r.d, bx);
    sv[1] = gather16(r.d, _mm256_sub_epi32(bx, step_b));
    sv[3] = gather16(r.d, _mm256_add_epi32(bx, step_b));
    sv[0] = gather16(r.d, _mm256_sub_epi32(bx, _mm256_add_epi32(step_b, step_b)));
    sv[4] = gather16(r.d, _mm256_add_epi32(bx, _mm256_add_epi32(step_b, step_b)));
    _mm256_storeu_ps(b.gx + i, gx);
    _mm256_storeu_ps(b.gy + i, gy);
    _mm256_storeu_ps(b.n2 + i, n2);
    _mm256_storeu_ps(b.s[2] + i, sv[2]);
    const __m256 g_axis = _mm256_blendv_ps(gy, gx, along);
    const __m256 sgn = _mm256_blendv_ps(mone, one, _mm256_cmp_ps(g_axis, zero, _CMP_GT_OQ));
    __m256 m[5];
    for (int k = 0; k < 5; ++k) m[k] = _mm256_mul_ps(sgn, sv[k]);
    // case A: f0 < 0, crossing towards +step; case B: towards -step.
    const __m256 case_a = _mm256_cmp_ps(m[2], zero, _CMP_LT_OQ);
    __m256 valid = _mm256_blendv_ps(_mm256_cmp_ps(m[1], zero, _CMP_LT_OQ),
                                    _mm256_cmp_ps(m[3], zero, _CMP_GT_OQ), case_a);
    valid = _mm256_and_ps(valid, _mm256_cmp_ps(n2, veval, _CMP_GE_OQ));
    const __m256 q0 = _mm256_blendv_ps(m[0], m[1], case_a);
    const __m256 q1 = _mm256_blendv_ps(m[1], m[2], case_a);
    const __m256 q2 = _mm256_blendv_ps(m[2], m[3], case_a);
    const __m256 q3 = _mm256_blendv_ps(m[3], m[4], case_a);
    // cubicRoot
    const __m256 c0 = q1;
    const __m256 c1 =
        _mm256_sub_ps(_mm256_add_ps(_mm256_sub_ps(_mm256_mul_ps(_mm256_xor_ps(q0, signmask), third),
                                                  _mm256_mul_ps(half, q1)),
                                    q2),
                      _mm256_mul_ps(q3, sixth));
    const __m256 c2 = _mm256_sub_ps(_mm256_mul_ps(half, _mm256_add_ps(q0, q2)), q1);
    const __m256 c3 = _mm256_add_ps(_mm256_mul_ps(_mm256_sub_ps(q3, q0), sixth),
                                    _mm256_mul_ps(half, _mm256_sub_ps(q1, q2)));
    const __m256 t_lin = _mm256_div_ps(q1, _mm256_sub_ps(q1, q2));
    const __m256 c2x2 = _mm256_mul_ps(two, c2);
#define TWV_DERIV(t) \
  _mm256_add_ps(c1,  \
                _mm256_mul_ps(t, _mm256_add_ps(c2x2, _mm256_mul_ps(_mm256_mul_ps(three, t), c3))))
    __m256 t = t_lin;
    __m256 active = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
    for (int it = 0; it < 2; ++it) {
      const __m256 f = _mm256_add_ps(
          c0, _mm256_mul_ps(
                  t, _mm256_add_ps(c1, _mm256_mul_ps(t, _mm256_add_ps(c2, _mm256_mul_ps(t, c3))))));
      const __m256 d = TWV_DERIV(t);
      active = _mm256_and_ps(active, _mm256_cmp_ps(d, zero, _CMP_GT_OQ));
      t = _mm256_blendv_ps(t, _mm256_sub_ps(t, _mm256_div_ps(f, d)), active);
    }
    const __m256 in01 =
        _mm256_and_ps(_mm256_cmp_ps(t, zero, _CMP_GE_OQ), _mm256_cmp_ps(t, one, _CMP_LE_OQ));
    t = _mm256_blendv_ps(t_lin, t, in01);
    const __m256 slope = TWV_DERIV(t);
#undef TWV_DERIV
    const __m256 t_b = _mm256_sub_ps(t, one);
    valid = _mm256_and_ps(valid, _mm256_blendv_ps(_mm256_cmp_ps(t_b, mhalf, _CMP_NLE_UQ),
                                                  _mm256_cmp_ps(t, half, _CMP_NGT_UQ), case_a));
    t = _mm256_blendv_ps(t_b, t, case_a);
    // Slope test and position.
    const __m256 norm = _mm256_sqrt_ps(n2);
    const __m256 inv = _mm256_div_ps(one, norm);
    const __m256 nx = _mm256_mul_ps(gx, inv), ny = _mm256_mul_ps(gy, inv);
    const __m256 cos_axis = _mm256_and_ps(_mm256_blendv_ps(ny, nx, along), absmask);
    valid = _mm256_and_ps(
        valid,
        _mm256_cmp_ps(slope, _mm256_mul_ps(_mm256_mul_ps(ratio, norm), cos_axis), _CMP_NLE_UQ));
    const __m256 dist = _mm256_mul_ps(_mm256_mul_ps(sgn, t), cos_axis);
    _mm256_storeu_ps(b.ox + i, _mm256_add_ps(_mm256_cvtepi32_ps(vx), _mm256_mul_ps(dist, nx)));
    _mm256_storeu_ps(b.oy + i, _mm256_add_ps(vpy, _mm256_mul_ps(dist, ny)));
    _mm256_storeu_ps(b.onx + i, nx);
    _mm256_storeu_ps(b.ony + i, ny);
    _mm256_storeu_ps(b.onorm + i, norm);
    b.ok[i >> 3] = static_cast<uint8_t>(_mm256_movemask_ps(valid));
  }
}

// The same test on 16 lanes (AVX-512: masks instead of blend vectors; same operations).
// GCC 12's AVX-512 headers start some intrinsics from an "undefined" vector, which
// -Wmaybe-uninitialized reports once inlined: silenced for these two functions.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
__attribute__((target("avx512f,avx512dq"), always_inline)) inline __m512 gather16x16(
    const int16_t* base, __m512i byte_off) {
  const __m512i v = _mm512_i32gather_epi32(byte_off, reinterpret_cast<const int*>(base), 1);
  return _mm512_cvtepi32_ps(_mm512_srai_epi32(_mm512_slli_epi32(v, 16), 16));
}

// No FP contraction: AVX-512 implies FMA in GCC, and a fused multiply-add would round
// differently from the plain and AVX2 versions.
__attribute__((target("avx512f,avx512dq"), optimize("fp-contract=off"))) void zcBatchAvx512(
    const ZcRows& r, const int* xs, const ZcBatch& b, int n, float py, float slope_ratio,
    float eval_n2) {
  const __m512 zero = _mm512_setzero_ps(), one = _mm512_set1_ps(1.f);
  const __m512 mone = _mm512_set1_ps(-1.f), half = _mm512_set1_ps(0.5f);
  const __m512 mhalf = _mm512_set1_ps(-0.5f), two = _mm512_set1_ps(2.f);
  const __m512 three = _mm512_set1_ps(3.f), third = _mm512_set1_ps(1.f / 3.f);
  const __m512 sixth = _mm512_set1_ps(1.f / 6.f), ratio = _mm512_set1_ps(slope_ratio);
  const __m512 vpy = _mm512_set1_ps(py), veval = _mm512_set1_ps(eval_n2);
  const __m512 signmask = _mm512_castsi512_ps(_mm512_set1_epi32(static_cast<int>(0x80000000u)));
  const __m512i vstride = _mm512_set1_epi32(r.stride), vone = _mm512_set1_epi32(1);
  const __m512i two_b = _mm512_set1_epi32(2);
  for (int i = 0; i < n; i += 16) {
    const __m512i vx = _mm512_loadu_si512(xs + i);
    const __m512i bx = _mm512_add_epi32(vx, vx);
    const __m512 gx = _mm512_sub_ps(gather16x16(r.g, _mm512_add_epi32(bx, two_b)),
                                    gather16x16(r.g, _mm512_sub_epi32(bx, two_b)));
    const __m512 gy = _mm512_sub_ps(gather16x16(r.gp, bx), gather16x16(r.gm, bx));
    const __m512 n2 = _mm512_add_ps(_mm512_mul_ps(gx, gx), _mm512_mul_ps(gy, gy));
    const __mmask16 along = _mm512_cmp_ps_mask(_mm512_abs_ps(gx), _mm512_abs_ps(gy), _CMP_GE_OQ);
    const __m512i step = _mm512_mask_blend_epi32(along, vstride, vone);
    const __m512i step_b = _mm512_add_epi32(step, step);
    __m512 sv[5];
    sv[2] = gather16x16(r.d, bx);
    sv[1] = gather16x16(r.d, _mm512_sub_epi32(bx, step_b));
    sv[3] = gather16x16(r.d, _mm512_add_epi32(bx, step_b));
    sv[0] = gather16x16(r.d, _mm512_sub_epi32(bx, _mm512_add_epi32(step_b, step_b)));
    sv[4] = gather16x16(r.d, _mm512_add_epi32(bx, _mm512_add_epi32(step_b, step_b)));
    _mm512_storeu_ps(b.gx + i, gx);
    _mm512_storeu_ps(b.gy + i, gy);
    _mm512_storeu_ps(b.n2 + i, n2);
    _mm512_storeu_ps(b.s[2] + i, sv[2]);
    const __m512 g_axis = _mm512_mask_blend_ps(along, gy, gx);
    const __m512 sgn =
        _mm512_mask_blend_ps(_mm512_cmp_ps_mask(g_axis, zero, _CMP_GT_OQ), mone, one);
    __m512 m[5];
    for (int k = 0; k < 5; ++k) m[k] = _mm512_mul_ps(sgn, sv[k]);
    const __mmask16 case_a = _mm512_cmp_ps_mask(m[2], zero, _CMP_LT_OQ);
    __mmask16 valid = (case_a & _mm512_cmp_ps_mask(m[3], zero, _CMP_GT_OQ)) |
                      (~case_a & _mm512_cmp_ps_mask(m[1], zero, _CMP_LT_OQ));
    valid &= _mm512_cmp_ps_mask(n2, veval, _CMP_GE_OQ);
    const __m512 q0 = _mm512_mask_blend_ps(case_a, m[0], m[1]);
    const __m512 q1 = _mm512_mask_blend_ps(case_a, m[1], m[2]);
    const __m512 q2 = _mm512_mask_blend_ps(case_a, m[2], m[3]);
    const __m512 q3 = _mm512_mask_blend_ps(case_a, m[3], m[4]);
    const __m512 c0 = q1;
    const __m512 c1 =
        _mm512_sub_ps(_mm512_add_ps(_mm512_sub_ps(_mm512_mul_ps(_mm512_xor_ps(q0, signmask), third),
                                                  _mm512_mul_ps(half, q1)),
                                    q2),
                      _mm512_mul_ps(q3, sixth));
    const __m512 c2 = _mm512_sub_ps(_mm512_mul_ps(half, _mm512_add_ps(q0, q2)), q1);
    const __m512 c3 = _mm512_add_ps(_mm512_mul_ps(_mm512_sub_ps(q3, q0), sixth),
                                    _mm512_mul_ps(half, _mm512_sub_ps(q1, q2)));
    const __m512 t_lin = _mm512_div_ps(q1, _mm512_sub_ps(q1, q2));
    const __m512 c2x2 = _mm512_mul_ps(two, c2);
#define TWV_DERIV(t) \
  _mm512_add_ps(c1,  \
                _mm512_mul_ps(t, _mm512_add_ps(c2x2, _mm512_mul_ps(_mm512_mul_ps(three, t), c3))))
    __m512 t = t_lin;
    __mmask16 active = 0xffff;
    for (int it = 0; it < 2; ++it) {
      const __m512 f = _mm512_add_ps(
          c0, _mm512_mul_ps(
                  t, _mm512_add_ps(c1, _mm512_mul_ps(t, _mm512_add_ps(c2, _mm512_mul_ps(t, c3))))));
      const __m512 d = TWV_DERIV(t);
      active &= _mm512_cmp_ps_mask(d, zero, _CMP_GT_OQ);
      t = _mm512_mask_blend_ps(active, t, _mm512_sub_ps(t, _mm512_div_ps(f, d)));
    }
    const __mmask16 in01 =
        _mm512_cmp_ps_mask(t, zero, _CMP_GE_OQ) & _mm512_cmp_ps_mask(t, one, _CMP_LE_OQ);
    t = _mm512_mask_blend_ps(in01, t_lin, t);
    const __m512 slope = TWV_DERIV(t);
#undef TWV_DERIV
    const __m512 t_b = _mm512_sub_ps(t, one);
    valid &= (case_a & _mm512_cmp_ps_mask(t, half, _CMP_NGT_UQ)) |
             (~case_a & _mm512_cmp_ps_mask(t_b, mhalf, _CMP_NLE_UQ));
    t = _mm512_mask_blend_ps(case_a, t_b, t);
    const __m512 norm = _mm512_sqrt_ps(n2);
    const __m512 inv = _mm512_div_ps(one, norm);
    const __m512 nx = _mm512_mul_ps(gx, inv), ny = _mm512_mul_ps(gy, inv);
    const __m512 cos_axis = _mm512_abs_ps(_mm512_mask_blend_ps(along, ny, nx));
    valid &=
        _mm512_cmp_ps_mask(slope, _mm512_mul_ps(_mm512_mul_ps(ratio, norm), cos_axis), _CMP_NLE_UQ);
    const __m512 dist = _mm512_mul_ps(_mm512_mul_ps(sgn, t), cos_axis);
    _mm512_storeu_ps(b.ox + i, _mm512_add_ps(_mm512_cvtepi32_ps(vx), _mm512_mul_ps(dist, nx)));
    _mm512_storeu_ps(b.oy + i, _mm512_add_ps(vpy, _mm512_mul_ps(dist, ny)));
    _mm512_storeu_ps(b.onx + i, nx);
    _mm512_storeu_ps(b.ony + i, ny);
    _mm512_storeu_ps(b.onorm + i, norm);
    const uint16_t bits = static_cast<uint16_t>(valid);
    std::memcpy(b.ok + (i >> 3), &bits, sizeof(bits));
  }
}

// Columns of the non-zero flag bytes of a row, ascending (the plain loop in
// findZeroCrossings, branch-free): 64-byte masks, compressed 16 lanes at a time. xs needs
// room for 16 entries past the count; fl is readable up to 64 bytes past the width.
__attribute__((target("avx512f,avx512bw,popcnt"))) int listFlagsAvx512(const uint8_t* fl, int width,
                                                                       int* xs) {
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  int n = 0;
  for (int wx = 0; wx < width; wx += 64) {
    const __m512i v = _mm512_loadu_si512(fl + wx);
    uint64_t m = _mm512_test_epi8_mask(v, v);
    if (width - wx < 64) m &= (1ull << (width - wx)) - 1;
    for (int k = 0; k < 4; ++k) {
      const __mmask16 mk = static_cast<__mmask16>(m >> (16 * k));
      const __m512i idx = _mm512_add_epi32(lane, _mm512_set1_epi32(wx + 16 * k));
      _mm512_storeu_si512(xs + n, _mm512_maskz_compress_epi32(mk, idx));
      n += __builtin_popcount(mk);
    }
  }
  return n;
}
#pragma GCC diagnostic pop
#endif

}  // namespace

// Scans the image: a vectorised prefilter per row, then the exact test, batched per row,
// on the flagged pixels whose gradient reaches the weak-point level (or the histogram
// floor on every kSubRows-th row, for the controller). Points above the threshold become
// the strong points (raw ids in raster order, raw_sid_); accepted weak ones wait until linking
// reaches them (rawId). All accepted points, strong and weak, are listed in raster order in scan_
// ("scan ids") and marked in a bit map, one bit per pixel (point_bits_), with per-word prefix
// counts (word_base_): the scan id of a pixel is a rank in the bit map, so the linker needs no
// per-pixel index image (which would not stay in cache).
void EdgeDetector::findZeroCrossings(int width, int height) {
  // scan_ / raw_of_scan_ / raw_sid_ are sized as needed and written by index.
  std::fill(hist_.begin(), hist_.end(), 0u);
  const float th = static_cast<float>(threshold_);
  const float lo =
      std::min(th, std::max(static_cast<float>(params_.min_threshold), th / kHistSpan));
  hist_lo_ = lo;
  const float lo2 = (lo * kGradUnit) * (lo * kGradUnit);
  const float th2 = (th * kGradUnit) * (th * kGradUnit);
  const uint32_t lo2_bits = floatBits(lo2);
  const auto l1_bound = [](float v) {
    return static_cast<uint16_t>(std::min(65535.f, std::floor(v * kGradUnit)));
  };
  const float weak =
      th * static_cast<float>(std::min(std::max(params_.hysteresis_ratio, 0.0), 1.0));
  const float weak2 = (weak * kGradUnit) * (weak * kGradUnit);
  const uint16_t lo_l1 = l1_bound(std::min(lo, weak)), weak_l1 = l1_bound(weak);
  const float slope_ratio =
      static_cast<float>(params_.dog_slope_ratio) * (edges_internal::kBlurScale / kGradUnit);
  const int stride = static_cast<int>(dog_.step1());
  flag_stride_ = (width + 7) / 8 * 8;  // whole 8-byte words per row
  // Two rows of prefilter flags (borders stay 0).
  // (+64 bytes: vector reads past the row end.)
  if (flags_.size() != static_cast<size_t>(2 * flag_stride_ + 64))
    flags_.assign(2 * flag_stride_ + 64, 0);
  // Bit map rows: whole 64-bit words plus one (3-bit windows read two words).
  bit_words_ = (width + 63) / 64 + 1;
  const size_t bit_size = static_cast<size_t>(bit_words_) * height;
  if (point_bits_.size() != bit_size) point_bits_.resize(bit_size);
  if (word_base_.size() != bit_size) word_base_.resize(bit_size);
  std::fill(point_bits_.begin(), point_bits_.end(), 0ull);
  std::fill(word_base_.begin(), word_base_.end(), 0);
  // Batch buffers: up to one row of pixels, padded to whole groups of 8.
  const int cap = flag_stride_ + 32;
  constexpr int kFields = 15;
  if (zc_buf_.size() < static_cast<size_t>(cap) * kFields) zc_buf_.resize(cap * kFields);
  if (zc_ok_.size() < static_cast<size_t>(cap / 8 + 1)) zc_ok_.resize(cap / 8 + 1);
  if (zc_x_.size() < static_cast<size_t>(cap)) zc_x_.resize(cap);
  ZcBatch b;
  float* f = zc_buf_.data();
  float** fields[] = {&b.gx,   &b.gy,   &b.n2, &b.px, &b.s[0], &b.s[1], &b.s[2],
                      &b.s[3], &b.s[4], &b.ox, &b.oy, &b.onx,  &b.ony,  &b.onorm};
  for (float** fp : fields) {
    *fp = f;
    f += cap;
  }
  b.ok = zc_ok_.data();
  int* xs = zc_x_.data();
  constexpr float kInvGrad = 1.f / kGradUnit;
  int candidates = 0, flagged = 0;
  int ns = 0, nr = 0;  // scan ids and raw ids used
  auto prefilter = [&](int yy) {
    prefilterRow(g0_.ptr<int16_t>(yy - 1), g0_.ptr<int16_t>(yy), g0_.ptr<int16_t>(yy + 1),
                 dog_.ptr<int16_t>(yy - 1), dog_.ptr<int16_t>(yy), dog_.ptr<int16_t>(yy + 1), 2,
                 width - 2, (yy % kSubRows) == 0 ? lo_l1 : weak_l1,
                 flags_.data() + (yy & 1) * flag_stride_);
  };
  if (height > 4) prefilter(2);
  for (int y = 2; y + 2 < height; ++y) {
    const bool sampled = (y % kSubRows) == 0;
    const float min_n2 = sampled ? lo2 : th2;       // evaluated for the controller
    const float eval_n2 = std::min(min_n2, weak2);  // evaluated at all
    const int16_t* gm = g0_.ptr<int16_t>(y - 1);
    const int16_t* g = g0_.ptr<int16_t>(y);
    const int16_t* gp = g0_.ptr<int16_t>(y + 1);
    const int16_t* drow = dog_.ptr<int16_t>(y);
    // Flags of this row were computed one row ahead (reading bytes just written by wide
    // vector stores would stall on store forwarding).
    const uint8_t* fl = flags_.data() + (y & 1) * flag_stride_;
    if (y + 3 < height) prefilter(y + 1);
    uint64_t* row_bits = point_bits_.data() + static_cast<size_t>(y) * bit_words_;
    int* row_base = word_base_.data() + static_cast<size_t>(y) * bit_words_;
    const int row_first = ns;
    // Room for every pixel of the row in the point lists (grows only the first times).
    if (scan_.size() < static_cast<size_t>(ns + width)) {
      scan_.resize(std::max(scan_.size() * 2, static_cast<size_t>(ns + width)));
      raw_of_scan_.resize(scan_.size());
    }
    if (raw_sid_.size() < static_cast<size_t>(nr + width))
      raw_sid_.resize(std::max(raw_sid_.size() * 2, static_cast<size_t>(nr + width)));
    Candidate* out_c = scan_.data();
    int* out_raw = raw_of_scan_.data();
    int* out_sid = raw_sid_.data();
    // The flagged pixels' columns (all evaluated; the test rejects those below eval_n2).
    int n = 0;
#ifdef TWV_EDGES_AVX2
    if (use_avx512_) n = listFlagsAvx512(fl, width, xs);
#endif
    for (int wx = 0; wx < width && !use_avx512_; wx += 64) {
      // Flags are 0/1 bytes: one bit per pixel for the next 64 (the multiply gathers the
      // low bits of 8 bytes into the top byte), then a visit of the set bits only.
      uint64_t bits = 0;
      for (int k = 0; k < 8 && wx + 8 * k < width; ++k) {
        uint64_t word;
        std::memcpy(&word, fl + wx + 8 * k, sizeof(word));
        bits |= ((word * 0x0102040810204080ull) >> 56) << (8 * k);
      }
      while (bits != 0) {
        xs[n++] = wx + __builtin_ctzll(bits);
        bits &= bits - 1;
      }
    }
    flagged += n;
    if (n == 0) {
      for (int k = 0; k < bit_words_; ++k) row_base[k] = row_first;
      continue;
    }
    for (int i = n; i < ((n + 15) & ~15); ++i) xs[i] = 2;  // padding lanes: results unused
    const ZcRows rows{gm, g, gp, drow, stride};
#ifdef TWV_EDGES_AVX2
    if (use_avx512_)
      zcBatchAvx512(rows, xs, b, n, static_cast<float>(y), slope_ratio, eval_n2);
    else if (use_avx2_)
      zcBatchAvx2(rows, xs, b, n, static_cast<float>(y), slope_ratio, eval_n2);
    else
#endif
      zcBatchPlain(rows, xs, b, n, static_cast<float>(y), slope_ratio, eval_n2);
    // Results, without branches (pass / fail and strong / weak are hard to predict): every
    // lane is written at the next free slot, which only a kept point then claims.
    for (int i = 0; i < n; ++i) {
      const int x = xs[i];
      const bool ok = (b.ok[i >> 3] >> (i & 7)) & 1;
      const float n2 = b.n2[i];
      const bool above = ok && n2 >= th2;
      // Controller histogram (weight 0 below its floor or for a failed test).
      const bool counted = ok && n2 >= min_n2;
      candidates += counted;
      const int64_t bin = (static_cast<int64_t>(floatBits(n2)) - lo2_bits) >> kHistShift;
      hist_[std::min<int64_t>(std::max<int64_t>(bin, 0), kHistBins - 1)] +=
          counted ? (above ? 1 : kSubRows) : 0;
      const bool keep = above || (ok && n2 >= weak2);
      // Fields written in place (a Candidate built and copied would stall on store
      // forwarding).
      Candidate& c = out_c[ns];
      c.x = b.ox[i];
      c.y = b.oy[i];
      c.nx = b.onx[i];
      c.ny = b.ony[i];
      c.gx = b.gx[i] * kInvGrad;
      c.gy = b.gy[i] * kInvGrad;
      c.norm = b.onorm[i] * kInvGrad;
      c.dog = b.s[2][i] * (1.f / edges_internal::kBlurScale);
      c.pix = y * width + x;
      c.strong = above;
      row_bits[x >> 6] |= static_cast<uint64_t>(keep) << (x & 63);
      out_raw[ns] = above ? nr : -1;
      out_sid[nr] = ns;
      nr += above;
      ns += keep;
    }
    // Prefix counts: scan id of the first point of each word.
    int base = row_first;
    for (int k = 0; k < bit_words_; ++k) {
      row_base[k] = base;
      base += popcount64(row_bits[k]);
    }
  }
  raw_sid_.resize(nr);  // weak points are appended as linking reaches them
  scan_count_ = ns;
  stats_.candidates = candidates;
  stats_.prefiltered = flagged;
  stats_.raw_points = nr;
}

// Scan id of the point at a pixel (a rank in the bit map), -1 if none.
inline int EdgeDetector::scanIdAt(int x, int y) const {
  const size_t w = static_cast<size_t>(y) * bit_words_ + (x >> 6);
  const uint64_t word = point_bits_[w];
  const int b = x & 63;
  if (!((word >> b) & 1)) return -1;
  return word_base_[w] + popcount64(word & ((1ull << b) - 1));
}

// Raw id of the point with scan id `sid`; a weak point becomes a raw point now (the
// next raw id), without a branch: the per-raw-point arrays are presized by link().
inline int EdgeDetector::rawId(int sid) {
  const int id = raw_of_scan_[sid];
  const bool fresh = id < 0;
  const int rid = fresh ? raw_n_ : id;
  raw_sid_[raw_n_] = sid;  // claimed only if fresh
  raw_of_scan_[sid] = rid;
  raw_n_ += fresh;
  return rid;
}

// Raw id of the point at a pixel (promoting a weak one), -1 if none.
inline int EdgeDetector::pointAt(int x, int y) {
  const int sid = scanIdAt(x, y);
  return sid < 0 ? -1 : rawId(sid);
}

// Picks the threshold that would have given the target count on this frame (from the
// histogram of candidate gradient norms) and moves the threshold a fraction of the way
// there in log space. If the target lies outside the histogram span, the step is bounded
// by the span, so a big change converges geometrically.
void EdgeDetector::updateController() {
  // The target is the number of kept points (after hysteresis and filtering); the histogram
  // counts strong points, so it is asked for target x (strong / kept) of this frame.
  double ratio = 1.0;
  if (stats_.kept_points > 0 && stats_.raw_points > 0)
    ratio = std::min(10.0, std::max(0.1, double(stats_.raw_points) / stats_.kept_points));
  const int target = static_cast<int>(std::lround(stats_.target_points * ratio));
  const float lo2 = (hist_lo_ * kGradUnit) * (hist_lo_ * kGradUnit);
  double wanted = hist_lo_;
  if (target > 0) {
    uint32_t acc = 0;
    int bin = kHistBins - 1;
    for (; bin >= 0; --bin) {
      acc += hist_[bin];
      if (acc >= static_cast<uint32_t>(target)) break;
    }
    if (bin >= 0) {
      // Interpolate inside the bin for a smooth response.
      const double over = static_cast<double>(acc) - target;
      const double frac = hist_[bin] > 0 ? over / hist_[bin] : 0.0;
      const double bits = floatBits(lo2) + (bin + frac) * (1u << kHistShift);
      wanted = std::sqrt(bitsFloat(static_cast<uint32_t>(std::min(bits, 2.1e9)))) / kGradUnit;
    }
  }
  const double gain = std::min(std::max(params_.controller_gain, 0.0), 1.0);
  double next = std::exp(std::log(threshold_) + gain * (std::log(wanted) - std::log(threshold_)));
  next = std::min(std::max(next, params_.min_threshold), params_.max_threshold);
  if (!std::isfinite(next)) next = params_.initial_threshold;
  threshold_ = next;
  stats_.next_threshold = next;
}

// Searches along the edge tangent (+t forward, -t backward, t = gradient rotated by +90
// deg) for the nearest point whose gradient direction agrees with this one's: first the 8
// neighbouring pixels (the usual case, robust to where the subpixel positions sit), then,
// across gaps, steps k = 2..max_link_distance along the tangent, examining the pixel on
// the tangent and its two neighbours across the edge. A candidate must lie ahead (or
// behind) and within 1 px of the tangent line. Work list: all strong points, plus each
// weak point once it has been chosen as a link target (hysteresis grows chains into
// weaker parts without evaluating weak texture elsewhere).
void EdgeDetector::link(int width) {
  const int n_strong = static_cast<int>(raw_sid_.size());
  // Every accepted point may become a raw point: per-raw-point arrays sized for all.
  const int cap = std::max(scan_count_, n_strong) + 1;
  raw_sid_.resize(cap);
  raw_n_ = n_strong;
  fwd_.assign(cap, -1);
  bwd_.assign(cap, -1);
  queued_.assign(cap, 0);
  std::fill(queued_.begin(), queued_.begin() + n_strong, 1);
  if (work_.size() < static_cast<size_t>(cap)) work_.resize(cap);
  for (int i = 0; i < n_strong; ++i) work_[i] = i;
  int n_work = n_strong;
  const int height = raw_height_;
  const float cos_max = static_cast<float>(std::cos(params_.link_max_angle_deg * M_PI / 180.0));
  const int max_k = std::max(1, static_cast<int>(std::floor(params_.max_link_distance + 1e-6)));
  constexpr float kMaxPerp = 1.0f;  // px, distance of a link target from the tangent line
  const double inv_width = 1.0 / width;
  for (int w = 0; w < n_work; ++w) {
    const int i = work_[w];
    const Candidate& p = scan_[raw_sid_[i]];
    const float nx = p.nx, ny = p.ny;
    const float tx = -ny, ty = nx;
    // Pixel of the point: the quotient from a double product, corrected (no division).
    int py = static_cast<int>(p.pix * inv_width), px = p.pix - py * width;
    if (px < 0) {
      --py;
      px += width;
    } else if (px >= width) {
      ++py;
      px -= width;
    }
    // Returns along-tangent distance if j is an acceptable link target, else 0.
    auto accept = [&](int j, float* perp_out) -> float {
      const Candidate& q = scan_[raw_sid_[j]];
      if (nx * q.nx + ny * q.ny < cos_max) return 0.f;
      const float dx = q.x - p.x, dy = q.y - p.y;
      const float perp = std::abs(dx * nx + dy * ny);
      if (perp > kMaxPerp) return 0.f;
      *perp_out = perp;
      return dx * tx + dy * ty;
    };
    int best_fi = -1, best_bi = -1;
    float best_f = 1e9f, best_b = 1e9f;
    // The 8 neighbours holding a point, as a 9-bit mask in raster order (points lie at
    // least 2 px inside the image, so the 3x3 block is always inside).
    uint32_t around = 0;
    const int lo = (px - 1) >> 6, sh = (px - 1) & 63;
    for (int r = 0; r < 3; ++r) {
      const uint64_t* row = point_bits_.data() + static_cast<size_t>(py - 1 + r) * bit_words_;
      // Bits px-1..px+1, possibly across two words ((w << 1) << (63 - sh) = w << (64 - sh),
      // 0 for sh = 0).
      const uint64_t v = (row[lo] >> sh) | ((row[lo + 1] << 1) << (63 - sh));
      around |= static_cast<uint32_t>(v & 7u) << (3 * r);
    }
    around &= ~(1u << 4);
    // Branch-light: a rejected neighbour gets along = perp = 0 and so is never best.
    while (around != 0) {
      const int bit = __builtin_ctz(around);
      around &= around - 1;
      const int qy = py + bit / 3 - 1, qx = px + bit % 3 - 1;
      const int sid = scanIdAt(qx, qy);
      const int j = rawId(sid);
      const Candidate& q = scan_[sid];
      const float dot = nx * q.nx + ny * q.ny;
      const float ddx = q.x - p.x, ddy = q.y - p.y;
      const float perp_q = std::abs(ddx * nx + ddy * ny);
      const bool ok = !(dot < cos_max) && !(perp_q > kMaxPerp);
      const float along = ok ? ddx * tx + ddy * ty : 0.f;
      const float perp = ok ? perp_q : 0.f;
      const float score = along * along + perp * perp;
      const bool f = along > 0.f && score < best_f;
      const bool bk = along < 0.f && score < best_b;
      best_f = f ? score : best_f;
      best_fi = f ? j : best_fi;
      best_b = bk ? score : best_b;
      best_bi = bk ? j : best_bi;
    }
    for (int dir = 0; dir < 2; ++dir) {
      int& best = dir == 0 ? best_fi : best_bi;
      if (best >= 0) continue;
      const float s = dir == 0 ? 1.f : -1.f;
      for (int k = 2; k <= max_k && best < 0; ++k) {
        float best_score = 1e9f;
        for (int off = -1; off <= 1; ++off) {
          const int qx = roundToInt(p.x + s * k * tx + off * nx);
          const int qy = roundToInt(p.y + s * k * ty + off * ny);
          if (qx < 0 || qy < 0 || qx >= width || qy >= height) continue;
          const int j = pointAt(qx, qy);
          if (j < 0 || j == i) continue;
          float perp = 0.f;
          const float along = s * accept(j, &perp);
          if (along <= 0.f) continue;
          const float score = along * along + perp * perp;
          if (score < best_score) {
            best_score = score;
            best = j;
          }
        }
      }
    }
    fwd_[i] = best_fi;
    bwd_[i] = best_bi;
    for (int j : {best_fi, best_bi}) {      // queue new link targets, without a branch
      const int js = j >= 0 ? j : cap - 1;  // the spare last slot absorbs "none"
      const bool add = j >= 0 && !queued_[js];
      work_[n_work] = js;
      n_work += add;
      queued_[js] = queued_[js] | add;
    }
  }
  raw_sid_.resize(raw_n_);
  const int n = raw_n_;
  next_.assign(n, -1);
  prev_.assign(n, -1);
  // Mutual links first, then one-sided ones where both ends are still free, so that
  // a.next == b always implies b.prev == a.
  for (int i = 0; i < n; ++i) {
    const int j = fwd_[i];
    if (j >= 0 && bwd_[j] == i) {
      next_[i] = j;
      prev_[j] = i;
    }
  }
  for (int i = 0; i < n; ++i) {
    const int j = fwd_[i];
    if (j >= 0 && next_[i] < 0 && prev_[j] < 0) {
      next_[i] = j;
      prev_[j] = i;
    }
    const int k = bwd_[i];
    if (k >= 0 && prev_[i] < 0 && next_[k] < 0) {
      prev_[i] = k;
      next_[k] = i;
    }
  }
}

// Walks the links into chains, drops chains shorter than min_chain_length and writes the
// output map: kept points grouped by chain in link order, filtered points after them.
void EdgeDetector::buildChainsAndFilter(EdgeMap& out) {
  const int n = static_cast<int>(raw_sid_.size());
  const int n_strong = stats_.raw_points;
  chain_of_.assign(n, -1);
  new_id_.assign(n, -1);
  out.points.clear();
  out.chains.clear();
  const int min_len = std::max(params_.min_chain_length, 1);

  auto emit_chain = [&](int start, bool closed) {
    // Count first (cheap), then either keep or mark as filtered.
    int count = 0;
    bool has_strong = false;
    int cur = start;
    do {
      chain_of_[cur] = 1;
      ++count;
      has_strong |= cur < n_strong;  // raw ids: the strong points come first
      cur = next_[cur];
    } while (cur >= 0 && cur != start);
    if (count < min_len || !has_strong) return;
    EdgeChain ch;
    ch.id = static_cast<int>(out.chains.size());
    ch.first = static_cast<int>(out.points.size());
    ch.num_points = count;
    ch.closed = closed;
    float len = 0.f;
    // All points of the chain at once, written in place (default-initialised first, as a
    // fresh EdgePoint).
    out.points.resize(ch.first + count);
    EdgePoint* dst = out.points.data() + ch.first;
    cur = start;
    for (int k = 0; k < count; ++k) {
      const Candidate& c = scan_[raw_sid_[cur]];
      new_id_[cur] = ch.first + k;
      EdgePoint& p = dst[k];
      p.pos_px = Eigen::Vector2f(c.x, c.y);
      p.pos_undist_px = p.pos_px;
      p.grad = Eigen::Vector2f(c.gx, c.gy);
      p.grad_norm = c.norm;
      p.dog = c.dog;
      p.prev = k > 0 ? ch.first + k - 1 : -1;
      p.next = k + 1 < count ? ch.first + k + 1 : -1;
      p.chain = ch.id;
      if (k > 0) len += (p.pos_px - dst[k - 1].pos_px).norm();
      cur = next_[cur];
    }
    const int prev_out = ch.first + count - 1;
    if (closed && count > 1) {
      out.points[prev_out].next = ch.first;
      out.points[ch.first].prev = prev_out;
      len += (out.points[prev_out].pos_px - out.points[ch.first].pos_px).norm();
    }
    ch.length_px = len;
    out.chains.push_back(ch);
  };

  for (int i = 0; i < n; ++i)
    if (prev_[i] < 0) emit_chain(i, false);
  for (int i = 0; i < n; ++i)  // what is left are pure loops
    if (chain_of_[i] < 0) emit_chain(i, true);

  const int kept = static_cast<int>(out.points.size());
  for (int i = 0; i < n; ++i) {
    // Filtered points for debugging: strong ones only (weak ones were never edges).
    if (new_id_[i] >= 0 || i >= n_strong) continue;
    const Candidate& c = scan_[raw_sid_[i]];
    EdgePoint p;
    p.pos_px = Eigen::Vector2f(c.x, c.y);
    p.pos_undist_px = p.pos_px;
    p.grad = Eigen::Vector2f(c.gx, c.gy);
    p.grad_norm = c.norm;
    p.dog = c.dog;
    p.filtered = true;
    out.points.push_back(p);
  }
  // From here on, point_bits_ marks the kept points only (for the wire label).
  std::fill(point_bits_.begin(), point_bits_.end(), 0ull);
  const int width = out.width;
  for (int i = 0; i < n; ++i) {  // -1 unless kept
    const int pix = scan_[raw_sid_[i]].pix;
    out.index[pix] = new_id_[i];
    if (new_id_[i] >= 0) {
      const int y = pix / width, x = pix - y * width;
      point_bits_[static_cast<size_t>(y) * bit_words_ + (x >> 6)] |= 1ull << (x & 63);
    }
  }
  stats_.kept_points = kept;
  stats_.chains = static_cast<int>(out.chains.size());
}

// Walks from point i across the edge, both ways along its gradient line, through every
// pixel the line touches (grid traversal) up to max_width px. The first edge point of
// another chain met on a side decides: a partner if its gradient is anti-parallel within
// the link angle (the other side of a ridge), else that side fails.
bool EdgeDetector::hasRidgePartner(const EdgeMap& m, int i, float cos_max, float max_width) const {
  const EdgePoint& p = m.points[i];
  const float nx = p.grad.x() / p.grad_norm, ny = p.grad.y() / p.grad_norm;
  const float x0 = p.pos_px.x() + 0.5f, y0 = p.pos_px.y() + 0.5f;  // pixel-corner coordinates
  for (int side = -1; side <= 1; side += 2) {
    const float dx = side * nx, dy = side * ny;
    int cx = static_cast<int>(std::floor(x0)), cy = static_cast<int>(std::floor(y0));
    const int sx = dx > 0.f ? 1 : -1, sy = dy > 0.f ? 1 : -1;
    const float inv_dx = std::abs(dx) > 1e-6f ? 1.f / std::abs(dx) : 1e9f;
    const float inv_dy = std::abs(dy) > 1e-6f ? 1.f / std::abs(dy) : 1e9f;
    // Distance along the ray to the next vertical / horizontal pixel border.
    float tx = (dx > 0.f ? (cx + 1 - x0) : (x0 - cx)) * inv_dx;
    float ty = (dy > 0.f ? (cy + 1 - y0) : (y0 - cy)) * inv_dy;
    while (true) {
      float t;
      if (tx < ty) {
        t = tx;
        tx += inv_dx;
        cx += sx;
      } else {
        t = ty;
        ty += inv_dy;
        cy += sy;
      }
      if (t > max_width || cx < 0 || cy < 0 || cx >= m.width || cy >= m.height) break;
      // The kept-point bit map (cache-resident) before the index image.
      if (!((point_bits_[static_cast<size_t>(cy) * bit_words_ + (cx >> 6)] >> (cx & 63)) & 1))
        continue;
      const int j = m.index[static_cast<size_t>(cy) * m.width + cx];
      if (j < 0 || m.points[j].chain == p.chain) continue;
      const EdgePoint& q = m.points[j];
      if (q.grad.dot(p.grad) <= -cos_max * p.grad_norm * q.grad_norm &&
          std::abs((q.pos_px - p.pos_px).dot(Eigen::Vector2f(nx, ny))) <= max_width)
        return true;
      break;
    }
  }
  return false;
}

// Joins of wire-candidate chains: a thin wire's edge breaks where background edges cross
// it or its contrast fades, leaving collinear pieces too short for the label. Two chain
// ends join when each is the other's best (nearest) compatible end: within the gap ahead
// of the end along its outward direction, at most the offset off that line, the other
// chain continuing in the same direction with the same gradient polarity. Fills join_root_
// (union-find over chains).
void EdgeDetector::joinWireChains(const EdgeMap& out) {
  const int nc = static_cast<int>(out.chains.size());
  join_root_.resize(nc);
  for (int c = 0; c < nc; ++c) join_root_[c] = c;
  const float gap = static_cast<float>(params_.wire_join_gap_px);
  if (!(gap > 0.f) || nc < 2) return;
  const float cos_turn =
      static_cast<float>(std::cos(params_.wire_join_max_angle_deg * M_PI / 180.0));
  constexpr float kAcross = 0.5f;  // |gradient . line normal| / |gradient| (within 60 deg)
  const float max_off = static_cast<float>(params_.wire_join_max_offset_px);
  // An end's direction: over kDirSpan points, skipping the kEndSkip outermost (where a
  // fading edge may curl).
  constexpr int kDirSpan = 8, kEndSkip = 2;
  ends_.clear();
  for (int c = 0; c < nc; ++c) {
    const EdgeChain& ch = out.chains[c];
    if (ch.closed || ch.num_points < 3 || ch.first < 0) continue;
    const int skip = std::min(kEndSkip, (ch.num_points - 1) / 2);
    const int span = std::min(kDirSpan, ch.num_points - 1 - skip);
    for (int side = 0; side < 2; ++side) {
      const int e = side == 0 ? ch.first : ch.first + ch.num_points - 1;
      const int o = side == 0 ? e + skip : e - skip;
      const int in = side == 0 ? o + span : o - span;
      const Eigen::Vector2f d = out.points[o].pos_px - out.points[in].pos_px;
      const float dn = d.norm();
      if (!(dn > 0.f)) continue;
      ends_.push_back({out.points[e].pos_px, d / dn, out.points[o].grad, c});
    }
  }
  // Grid of ends (cells of the gap size): candidates of an end lie in its 3x3 cells.
  const int cw = std::max(1, static_cast<int>(std::ceil(out.width / gap))) + 1;
  const int chh = std::max(1, static_cast<int>(std::ceil(out.height / gap))) + 1;
  auto cell_x = [&](float x) { return std::min(cw - 1, std::max(0, static_cast<int>(x / gap))); };
  auto cell_y = [&](float y) { return std::min(chh - 1, std::max(0, static_cast<int>(y / gap))); };
  auto cell = [&](const Eigen::Vector2f& q) { return cell_y(q.y()) * cw + cell_x(q.x()); };
  const int ne = static_cast<int>(ends_.size());
  std::vector<int>& cell_start = join_cells_;
  std::vector<int>& order = join_order_;
  std::vector<int>& fill = join_fill_;
  cell_start.assign(static_cast<size_t>(cw) * chh + 1, 0);
  order.resize(ne);
  for (const ChainEnd& e : ends_) ++cell_start[cell(e.pos) + 1];
  for (size_t k = 1; k < cell_start.size(); ++k) cell_start[k] += cell_start[k - 1];
  fill.assign(cell_start.begin(), cell_start.end() - 1);
  for (int i = 0; i < ne; ++i) order[fill[cell(ends_[i].pos)]++] = i;
  end_best_.assign(ne, -1);
  for (int i = 0; i < ne; ++i) {
    const ChainEnd& a = ends_[i];
    const int cx = cell_x(a.pos.x()), cy = cell_y(a.pos.y());
    float best = gap;
    for (int y = std::max(0, cy - 1); y <= std::min(chh - 1, cy + 1); ++y) {
      for (int x = std::max(0, cx - 1); x <= std::min(cw - 1, cx + 1); ++x) {
        const int c = y * cw + x;
        for (int k = cell_start[c]; k < cell_start[c + 1]; ++k) {
          const int j = order[k];
          const ChainEnd& b = ends_[j];
          if (b.chain == a.chain) continue;
          const Eigen::Vector2f v = b.pos - a.pos;
          const float dist = v.norm();
          if (dist > best) continue;
          const float along = v.dot(a.out_dir);
          const float off = std::abs(v.x() * a.out_dir.y() - v.y() * a.out_dir.x());
          // b continues a: it lies ahead, near a's line, and runs on the same way (its
          // outward direction points back at a); one side of the same ridge (polarity).
          if (along <= 0.f || off > max_off || -b.out_dir.dot(a.out_dir) < cos_turn) continue;
          if (dist > 1.f && along < cos_turn * dist) continue;
          // Polarity: both gradients across the line, on the same side.
          const Eigen::Vector2f nrm(-a.out_dir.y(), a.out_dir.x());
          const float ga = a.grad.dot(nrm), gb = b.grad.dot(nrm);
          if (ga * gb <= 0.f || std::abs(ga) < kAcross * a.grad.norm() ||
              std::abs(gb) < kAcross * b.grad.norm())
            continue;
          best = dist;
          end_best_[i] = j;
        }
      }
    }
  }
  auto root = [&](int c) {
    while (join_root_[c] != c) c = join_root_[c] = join_root_[join_root_[c]];
    return c;
  };
  for (int i = 0; i < ne; ++i) {
    const int j = end_best_[i];
    if (j < 0 || end_best_[j] != i || j < i) continue;  // mutual best, once per pair
    const int ra = root(ends_[i].chain), rb = root(ends_[j].chain);
    if (ra != rb) join_root_[std::max(ra, rb)] = std::min(ra, rb);
  }
  for (int c = 0; c < nc; ++c) join_root_[c] = root(c);
}

// 2D wire-candidate label: a chain (or a group of joined chains, joinWireChains) that is
// long, smooth and thin. Thin = most of its points have an opposite-polarity partner
// (gradient within link_max_angle_deg of anti-parallel) within wire_max_ridge_width_px
// along the gradient line — the other side of a dark-on-light or light-on-dark ridge.
void EdgeDetector::labelWires(EdgeMap& out) {
  stats_.wire_candidate_chains = 0;
  stats_.wire_candidate_points = 0;
  const float cos_max = static_cast<float>(std::cos(params_.link_max_angle_deg * M_PI / 180.0));
  const float max_width = static_cast<float>(params_.wire_max_ridge_width_px);
  constexpr int kCurvWindow = 4;  // points; curvature from normal turning over this span
  const int nc = static_cast<int>(out.chains.size());
  joinWireChains(out);
  // Members of each group, root first (chains in id order).
  std::vector<int>& next = group_next_;
  std::vector<int>& last = group_last_;
  next.assign(nc, -1);
  last.assign(nc, -1);
  for (int c = 0; c < nc; ++c) {
    const int r = join_root_[c];
    out.chains[c].wire_group = -1;
    if (r == c) {
      last[c] = c;
    } else {
      next[last[r]] = c;
      last[r] = c;
    }
  }
  for (int r = 0; r < nc; ++r) {
    if (join_root_[r] != r) continue;
    const bool joined = next[r] >= 0;
    float length = 0.f, turn = 0.f, arc = 0.f;
    int np_total = 0;
    bool two_points = false;
    for (int c = r; c >= 0; c = next[c]) {
      EdgeChain& ch = out.chains[c];
      if (joined) ch.wire_group = r;
      length += ch.length_px;
      np_total += ch.num_points;
      two_points |= ch.num_points >= 2;
      // Mean absolute curvature: turning of the normal over short windows / arc length.
      const int first = ch.first, np = ch.num_points;
      float ta = 0.f;  // direction at the window start (the previous window's end)
      if (kCurvWindow < np) ta = std::atan2(out.points[first].grad.y(), out.points[first].grad.x());
      for (int k = 0; k + kCurvWindow < np; k += kCurvWindow) {
        const EdgePoint& b = out.points[first + k + kCurvWindow];
        const float tb = std::atan2(b.grad.y(), b.grad.x());
        turn += std::abs(wrapPi(tb - ta));
        ta = tb;
        float seg = 0.f;
        for (int m = k; m < k + kCurvWindow; ++m)
          seg += (out.points[first + m + 1].pos_px - out.points[first + m].pos_px).norm();
        arc += seg;
      }
    }
    uint8_t reject = 0;
    if (length < params_.wire_min_length_px || !two_points) {
      reject = 1;
    } else if (arc <= 0.f || turn / arc > params_.wire_max_curvature) {
      reject = 2;
    } else {
      // Early exits: stop once the fraction is reached or can no longer be.
      const int needed = static_cast<int>(std::ceil(params_.wire_min_pair_fraction * np_total));
      int paired = 0, left = np_total;
      for (int c = r; c >= 0 && paired < needed && paired + left >= needed; c = next[c]) {
        const EdgeChain& ch = out.chains[c];
        for (int k = 0; k < ch.num_points && paired < needed && paired + left >= needed; ++k) {
          paired += hasRidgePartner(out, ch.first + k, cos_max, max_width);
          --left;
        }
      }
      if (paired < needed) reject = 3;
    }
    for (int c = r; c >= 0; c = next[c]) {
      EdgeChain& ch = out.chains[c];
      ch.wire_reject = reject;
      if (reject) continue;
      ch.wire_candidate = true;
      ++stats_.wire_candidate_chains;
      stats_.wire_candidate_points += ch.num_points;
      for (int k = 0; k < ch.num_points; ++k) out.points[ch.first + k].label = kLabelWireCandidate;
    }
  }
}

// Thin-line centre chains (ridge_lines.h) as wire candidates, inserted after the kept
// chains (the filtered points move behind them). A chain mostly lying on candidate edges
// (within 2 px across the line: the edges of a wire strong enough for the threshold) is
// already represented and skipped; a centre point on a pixel that holds an edge point is
// left out (the index holds one point per pixel). The threshold controller does not see
// these points: the edge map for tracking keeps its density.
void EdgeDetector::addRidgeChains(EdgeMap& out) {
  RidgeParams rp;
  rp.min_curvature = static_cast<float>(params_.wire_ridge_min_curvature);
  rp.min_anisotropy = static_cast<float>(params_.wire_ridge_min_anisotropy);
  rp.link_max_angle_deg = static_cast<float>(params_.link_max_angle_deg);
  rp.min_length_px = static_cast<float>(params_.wire_ridge_min_length_px);
  rp.max_curvature = static_cast<float>(params_.wire_max_curvature);
  ridge_.detect(g0_, static_cast<float>(edges_internal::kBlurScale), rp);
  if (ridge_.chains().empty()) return;
  const int kept = stats_.kept_points;
  tail_.assign(out.points.begin() + kept, out.points.end());
  out.points.resize(kept);
  const int w = out.width, h = out.height;
  // Nominal edge gradient of a 1-px line per unit of its second derivative (sigma0 = 1 px, no
  // other blur: the DoG zero crossings' gradient 0.23 c over the centre curvature 0.40 c).
  // Centre points are matched only with centre points, so only its consistency matters.
  constexpr float kGradPerCurv = 0.58f;
  const std::vector<RidgePoint>& rpts = ridge_.points();
  for (const RidgeChain& rc : ridge_.chains()) {
    int covered = 0;
    for (int k = 0; k < rc.num_points; ++k) {
      const RidgePoint& q = rpts[rc.first + k];
      for (int o = -2; o <= 2; ++o) {
        const int id = out.at(static_cast<int>(std::lround(q.pos_px.x() + o * q.normal.x())),
                              static_cast<int>(std::lround(q.pos_px.y() + o * q.normal.y())));
        if (id >= 0 && id < kept && out.points[id].label == kLabelWireCandidate) {
          ++covered;
          break;
        }
      }
    }
    if (2 * covered >= rc.num_points) continue;
    EdgeChain ch;
    ch.id = static_cast<int>(out.chains.size());
    ch.first = static_cast<int>(out.points.size());
    float len = 0.f;
    for (int k = 0; k < rc.num_points; ++k) {
      const RidgePoint& q = rpts[rc.first + k];
      const int x = static_cast<int>(std::lround(q.pos_px.x()));
      const int y = static_cast<int>(std::lround(q.pos_px.y()));
      if (x < 0 || y < 0 || x >= w || y >= h) continue;
      int& slot = out.index[static_cast<size_t>(y) * w + x];
      if (slot >= 0) continue;
      const int id = static_cast<int>(out.points.size());
      slot = id;
      EdgePoint p;
      p.pos_px = q.pos_px;
      p.pos_undist_px = q.pos_px;
      p.grad_norm = kGradPerCurv * q.strength;
      p.grad = q.normal * p.grad_norm;
      p.chain = ch.id;
      p.label = kLabelWireCandidate;
      p.centre_line = true;
      if (id > ch.first) {
        p.prev = id - 1;
        out.points[id - 1].next = id;
        len += (p.pos_px - out.points[id - 1].pos_px).norm();
      }
      out.points.push_back(p);
    }
    ch.num_points = static_cast<int>(out.points.size()) - ch.first;
    if (ch.num_points < 3 || len < 0.5f * rc.length_px) {  // mostly on edge pixels: drop
      for (int id = ch.first; id < static_cast<int>(out.points.size()); ++id) {
        const EdgePoint& p = out.points[id];
        out.index[static_cast<size_t>(std::lround(p.pos_px.y())) * w + std::lround(p.pos_px.x())] =
            -1;
      }
      out.points.resize(ch.first);
      continue;
    }
    ch.length_px = len;
    ch.wire_candidate = true;
    out.chains.push_back(ch);
    ++stats_.ridge_chains;
    stats_.ridge_points += ch.num_points;
    ++stats_.wire_candidate_chains;
    stats_.wire_candidate_points += ch.num_points;
  }
  out.points.insert(out.points.end(), tail_.begin(), tail_.end());
}

void EdgeDetector::detect(const cv::Mat& gray, EdgeMap& out) {
  Stopwatch total;
  if (!gray.empty() && gray.type() != CV_8UC1)
    throw std::invalid_argument("EdgeDetector::detect: expected a CV_8UC1 image");
  const int w = gray.cols, h = gray.rows;
  out.width = w;
  out.height = h;
  out.points.clear();
  out.chains.clear();
  // -1 everywhere: all bytes 0xff (memset is much faster than a fill loop).
  out.index.resize(static_cast<size_t>(w) * h);
  if (!out.index.empty()) std::memset(out.index.data(), 0xff, out.index.size() * sizeof(int));
  stats_ = EdgeStats();
  stats_.threshold = threshold_;
  stats_.target_points =
      static_cast<int>(std::lround(params_.target_points * (double(w) * h) / kRefArea));
  if (w < 3 || h < 3) {
    stats_.next_threshold = threshold_;
    stats_.total_ms = total.ms();
    return;
  }
  Stopwatch sw;
  smooth(gray);
  stats_.dog_ms = sw.ms();

  sw.restart();
  raw_height_ = h;
  findZeroCrossings(w, h);
  stats_.detect_ms = sw.ms();

  sw.restart();
  link(w);
  buildChainsAndFilter(out);
  stats_.weak_points = static_cast<int>(raw_sid_.size()) - stats_.raw_points;
  updateController();
  stats_.link_ms = sw.ms();

  sw.restart();
  labelWires(out);
  stats_.label_ms = sw.ms();

  if (params_.wire_ridge_min_curvature > 0.0) {
    sw.restart();
    addRidgeChains(out);
    stats_.ridge_ms = sw.ms();
  }
  stats_.total_ms = total.ms();
}

}  // namespace twv
