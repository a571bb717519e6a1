// Analytic synthetic images for the edge tests: edges are Gaussian-blurred steps
// (anti-aliased, blur sigma kAaSigma px), so their true position is known to any precision.
#pragma once

#include <cmath>
#include <opencv2/core.hpp>

namespace twv {
namespace synth_test {

constexpr double kAaSigma = 0.5;  // px, anti-aliasing blur of the analytic edges

inline double phi(double u) { return 0.5 * std::erfc(-u / std::sqrt(2.0)); }

// Signed distance of pixel centre (x, y) to the line {p : n.p = d}, n = (cos a, sin a).
inline double lineDistance(double x, double y, double angle_rad, double d) {
  return std::cos(angle_rad) * x + std::sin(angle_rad) * y - d;
}

// Step edge: `lo` on the negative side, `hi` on the positive side of the line.
inline cv::Mat stepEdge(int w, int h, double angle_rad, double d, double lo, double hi) {
  cv::Mat img(h, w, CV_64F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img.at<double>(y, x) = lo + (hi - lo) * phi(lineDistance(x, y, angle_rad, d) / kAaSigma);
  return img;
}

// Line of width `width` px centred on the line {n.p = d}: value `line` on it, `bg` around.
inline cv::Mat thinLine(int w, int h, double angle_rad, double d, double width, double bg,
                        double line) {
  cv::Mat img(h, w, CV_64F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double u = lineDistance(x, y, angle_rad, d);
      const double cover = phi((u + 0.5 * width) / kAaSigma) - phi((u - 0.5 * width) / kAaSigma);
      img.at<double>(y, x) = bg + (line - bg) * cover;
    }
  return img;
}

// Disc of radius r centred at (cx, cy).
inline cv::Mat disc(int w, int h, double cx, double cy, double r, double bg, double fg) {
  cv::Mat img(h, w, CV_64F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double u = std::hypot(x - cx, y - cy) - r;
      img.at<double>(y, x) = fg + (bg - fg) * phi(u / kAaSigma);
    }
  return img;
}

// Adds Gaussian noise (sigma grey levels, fixed seed) and quantises to 8 bits.
inline cv::Mat toGray8(const cv::Mat& img64, double noise_sigma, uint64_t seed = 1) {
  cv::Mat noise(img64.size(), CV_64F);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, noise_sigma);
  cv::Mat out;
  cv::Mat(img64 + noise).convertTo(out, CV_8U);  // rounds and saturates
  return out;
}

// Smooth random texture (sum of blobs and bars) with values in [lo, hi].
inline cv::Mat texture(int w, int h, double lo, double hi, uint64_t seed = 7) {
  cv::RNG rng(seed);
  cv::Mat img(h, w, CV_64F, cv::Scalar(0.5 * (lo + hi)));
  const int n = w * h / 400 + 4;
  for (int i = 0; i < n; ++i) {
    const double cx = rng.uniform(0.0, double(w)), cy = rng.uniform(0.0, double(h));
    const double r = rng.uniform(3.0, 25.0);
    const double v = rng.uniform(lo, hi);
    const int x0 = std::max(0, int(cx - r - 2)), x1 = std::min(w - 1, int(cx + r + 2));
    const int y0 = std::max(0, int(cy - r - 2)), y1 = std::min(h - 1, int(cy + r + 2));
    const bool square = rng.uniform(0, 2) == 0;
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double u = square ? std::max(std::abs(x - cx), std::abs(y - cy)) - r
                                : std::hypot(x - cx, y - cy) - r;
        const double a = phi(-u / kAaSigma);
        double& p = img.at<double>(y, x);
        p = (1 - a) * p + a * v;
      }
  }
  return img;
}

}  // namespace synth_test
}  // namespace twv
