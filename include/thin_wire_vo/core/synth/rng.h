// Deterministic random numbers for the synthetic walks. std:: distributions are not
// specified bit-exactly across standard libraries, so everything here is hand-written:
// xoshiro256** seeded with splitmix64, Box-Muller normals, integer hashes for textures,
// and the anti-aliased line coverage used by the procedural textures.
#pragma once

#include <cmath>
#include <cstdint>

namespace twv::synth {

inline uint64_t splitmix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Independent stream `stream` of the generator for `seed`.
class Rng {
 public:
  explicit Rng(uint64_t seed, uint64_t stream = 0) {
    uint64_t s = seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull * (stream + 1);
    for (auto& w : s_) w = splitmix64(s);
  }
  uint64_t next() {
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int uniformInt(int lo, int hi) {  // inclusive
    return lo + static_cast<int>(uniform() * (hi - lo + 1));
  }
  bool chance(double p) { return uniform() < p; }
  double sign() { return chance(0.5) ? 1.0 : -1.0; }
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

// Integer lattice hash for procedural textures (well mixed, cheap).
inline uint32_t hash2(int32_t x, int32_t y, uint32_t seed) {
  uint32_t h = static_cast<uint32_t>(x) * 0x8da6b343u + static_cast<uint32_t>(y) * 0xd8163841u +
               seed * 0xcb1ab31fu;
  h ^= h >> 16;
  h *= 0x7feb352du;
  h ^= h >> 15;
  h *= 0x846ca68bu;
  h ^= h >> 16;
  return h;
}
inline float hashUnit(uint32_t h) { return static_cast<float>(h >> 8) * (1.0f / 16777216.0f); }

// Fraction of a footprint-wide box filter centred at `d` (distance to a line, m) that
// falls inside a line of width `w` (m): anti-aliased joints, mortar, frames.
inline float lineCoverage(float d, float w, float footprint_m) {
  const float lo = std::max(d - 0.5f * footprint_m, -0.5f * w);
  const float hi = std::min(d + 0.5f * footprint_m, 0.5f * w);
  const float c = (hi - lo) / std::max(footprint_m, 1e-6f);
  return c < 0.f ? 0.f : (c > 1.f ? 1.f : c);
}

// Coverage of periodic lines (period p, width w) at coordinate a, filtered by footprint.
inline float gridLineCoverage(float a, float period, float w, float footprint_m) {
  if (footprint_m > 0.5f * period) return w / period;          // fully minified: mean value
  const float f = a / period - std::floor(a / period + 0.5f);  // [-0.5, 0.5)
  return lineCoverage(std::fabs(f) * period, w, footprint_m);
}

}  // namespace twv::synth
