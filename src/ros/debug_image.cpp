#include "thin_wire_vo/ros/debug_image.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

namespace twv {
namespace {

// Hue 0..179 (OpenCV) -> BGR at full saturation and value.
cv::Vec3b hueToBgr(int hue) {
  const cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue % 180, 255, 255));
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return bgr.at<cv::Vec3b>(0, 0);
}

struct Palette {
  cv::Vec3b depth[64];  // near (red) .. far (blue)
  cv::Vec3b chain[37];  // chain colours, hashed by id
  Palette() {
    for (int i = 0; i < 64; ++i) depth[i] = hueToBgr(i * 120 / 63);
    for (int i = 0; i < 37; ++i) chain[i] = hueToBgr((i * 97) % 180);
  }
};

const Palette& palette() {
  static const Palette p;
  return p;
}

cv::Scalar levelColorBgr(uint8_t level) {
  if (level == kLevelHead) return {0, 0, 255};
  if (level == kLevelTorso) return {0, 140, 255};
  return {160, 160, 160};
}

void dot(cv::Mat& img, int x, int y, const cv::Vec3b& c, int r) {
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx) {
      const int u = x + dx, v = y + dy;
      if (u >= 0 && v >= 0 && u < img.cols && v < img.rows) img.at<cv::Vec3b>(v, u) = c;
    }
}

}  // namespace

void drawDebugImage(const cv::Mat& gray, const EdgeMap& edges, const FrameResult& result,
                    const CameraModel& cam, cv::Mat* bgr) {
  cv::cvtColor(gray, *bgr, cv::COLOR_GRAY2BGR);
  cv::Mat& img = *bgr;
  const Palette& pal = palette();
  const cv::Vec3b yellow(0, 255, 255), magenta(255, 0, 255), white(255, 255, 255);
  for (const EdgePoint& p : edges.points) {
    if (p.filtered) continue;
    const int x = static_cast<int>(std::lround(p.pos_px.x()));
    const int y = static_cast<int>(std::lround(p.pos_px.y()));
    if (p.label == kLabelWire) {
      dot(img, x, y, magenta, 1);
    } else if (p.label == kLabelWireCandidate) {
      dot(img, x, y, yellow, 0);
    } else if (std::isfinite(p.inv_depth) && p.inv_depth > 0.f) {
      // log depth 0.5..20 m -> 0..63
      const double t = (std::log(1.0 / p.inv_depth) - std::log(0.5)) / std::log(40.0);
      dot(img, x, y, pal.depth[std::clamp(static_cast<int>(t * 63.0), 0, 63)], 0);
    } else {
      dot(img, x, y, p.chain >= 0 ? pal.chain[p.chain % 37] : white, 0);
    }
  }

  // Confirmed 3D wires, projected through the current pose.
  const Eigen::Isometry3d T_cam_odom = result.T_odom_cam.inverse();
  for (const WireTrack3D& w : result.wires) {
    std::vector<cv::Point> poly;
    for (const Eigen::Vector3d& p : w.points_odom) {
      Eigen::Vector2d px;
      if (cam.projectDistorted(T_cam_odom * p, &px) && std::isfinite(px.x()) &&
          std::isfinite(px.y()) && std::abs(px.x()) < 1e5 && std::abs(px.y()) < 1e5)
        poly.emplace_back(static_cast<int>(std::lround(px.x())),
                          static_cast<int>(std::lround(px.y())));
    }
    if (poly.size() >= 2) cv::polylines(img, poly, false, levelColorBgr(w.level), 2, cv::LINE_AA);
  }

  const double fs = std::max(0.4, img.cols / 1280.0);
  int row = 0;
  char buf[160];
  for (const WireAlertInfo& a : result.alerts) {
    const char* level = a.level == kLevelHead ? "HEAD" : "TORSO";
    if (std::isfinite(a.time_to_contact_s))
      std::snprintf(buf, sizeof(buf), "WIRE %s  %.1f m  %.1f s", level, a.distance_m,
                    a.time_to_contact_s);
    else
      std::snprintf(buf, sizeof(buf), "WIRE %s  %.1f m", level, a.distance_m);
    const int y = static_cast<int>((row + 1) * 30 * fs);
    cv::putText(img, buf, {10, y}, cv::FONT_HERSHEY_SIMPLEX, fs, {0, 0, 0}, 4, cv::LINE_AA);
    cv::putText(img, buf, {10, y}, cv::FONT_HERSHEY_SIMPLEX, fs, levelColorBgr(a.level), 2,
                cv::LINE_AA);
    ++row;
  }
  static const char* kStates[] = {"INIT", "TRACKING", "LOST"};
  std::snprintf(buf, sizeof(buf), "%s  edges %d  matched %d  %.1f ms",
                kStates[std::min<int>(2, static_cast<int>(result.state))], result.edge_points,
                result.matched_points, result.times.total);
  const int y = img.rows - static_cast<int>(10 * fs);
  cv::putText(img, buf, {10, y}, cv::FONT_HERSHEY_SIMPLEX, 0.8 * fs, {0, 0, 0}, 3, cv::LINE_AA);
  cv::putText(img, buf, {10, y}, cv::FONT_HERSHEY_SIMPLEX, 0.8 * fs, {255, 255, 255}, 1,
              cv::LINE_AA);
}

}  // namespace twv
