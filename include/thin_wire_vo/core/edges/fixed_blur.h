// Fixed-point separable Gaussian blurs used by the edge stage (an implementation detail).
// Two kernels are applied to one 8-bit image in a single sweep, producing the fine image
// and the DoG as int16 at kBlurScale units per grey level. Plain loops written so that
// the compiler vectorises them (16-bit lanes: modular adds, mullo / mulhi), compiled for
// AVX-512 (x86-64-v4), AVX2 and the baseline with runtime dispatch. No allocation once sized.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace twv {
namespace edges_internal {

constexpr int kBlurScale = 128;  // fixed-point units per grey level of g0 and DoG

struct FixedKernel {
  int radius = 0;
  std::vector<uint16_t> h;  // horizontal taps 0..radius, sum over the full kernel = 256
  std::vector<uint16_t> v;  // vertical taps 0..radius, sum = 65536 (applied with mulhi)
};

// Sampled Gaussian, radius ceil(3 sigma). sigma must be >= 0.5 px.
FixedKernel makeKernel(double sigma);

class DualBlur {
 public:
  // g0 = K0 * gray, dog = K0 * gray - K1 * gray; both CV_16SC1 at kBlurScale per grey.
  // Borders replicate.
  void run(const cv::Mat& gray, const FixedKernel& k0, const FixedKernel& k1, cv::Mat& g0,
           cv::Mat& dog);

 private:
  std::vector<uint16_t> pad_;  // padded input row
  std::vector<uint16_t> acc_;  // row scratch (radii without a fused pass)
  cv::Mat h0_, h1_;            // ring buffers of horizontal rows, CV_16UC1, kBlurScale/grey
};

}  // namespace edges_internal
}  // namespace twv
