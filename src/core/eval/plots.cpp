#include "thin_wire_vo/core/eval/plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <opencv2/imgproc.hpp>
#include <string>

namespace twv {
namespace eval {

namespace {

const cv::Scalar kBlack(0, 0, 0), kGrid(225, 225, 225), kAxis(90, 90, 90);
const cv::Scalar kGtPath(40, 150, 40), kEstPath(200, 90, 0);
const int kFont = cv::FONT_HERSHEY_SIMPLEX;

cv::Scalar levelColour(WireLevel l) {
  switch (l) {
    case WireLevel::kHead:
      return {40, 40, 220};
    case WireLevel::kTorso:
      return {0, 140, 255};
    case WireLevel::kOverhead:
      return {150, 150, 150};
    case WireLevel::kLow:
      return {40, 90, 140};
    case WireLevel::kSide:
      return {170, 60, 170};
    default:
      return {100, 100, 100};
  }
}

// Distinct colours for hazard wires in the timeline (two wires may share a level).
cv::Scalar wireColour(int k) {
  static const cv::Scalar p[] = {{40, 40, 220}, {0, 140, 255}, {170, 60, 170}, {160, 140, 0},
                                 {40, 150, 40}, {200, 90, 0},  {0, 200, 200},  {120, 60, 20}};
  return p[k % 8];
}

std::string num(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

double niceStep(double range, int target) {
  const double raw = range / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= raw) return m * mag;
  return 10 * mag;
}

struct Axes {
  cv::Rect area;                             // plot area in the image, px
  double x0, x1, y0, y1;                     // data range
  cv::Point map(double x, double y) const {  // data -> pixel relative to area (y up)
    return {static_cast<int>(std::lround((x - x0) / (x1 - x0) * area.width)),
            static_cast<int>(std::lround((y1 - y) / (y1 - y0) * area.height))};
  }
};

void text(cv::Mat& img, const std::string& s, cv::Point p, double scale = 0.45,
          const cv::Scalar& c = kBlack, int thick = 1) {
  cv::putText(img, s, p, kFont, scale, c, thick, cv::LINE_AA);
}

cv::Size textSize(const std::string& s, double scale = 0.45, int thick = 1) {
  int base = 0;
  return cv::getTextSize(s, kFont, scale, thick, &base);
}

void drawAxes(cv::Mat& img, const Axes& ax, const std::string& xlabel, const std::string& ylabel,
              const std::string& title) {
  cv::Mat roi = img(ax.area);
  const int decx = niceStep(ax.x1 - ax.x0, 10) < 1 ? 1 : 0;
  const int decy = niceStep(ax.y1 - ax.y0, 8) < 1 ? 1 : 0;
  const double sx = niceStep(ax.x1 - ax.x0, 10), sy = niceStep(ax.y1 - ax.y0, 8);
  for (double x = std::ceil(ax.x0 / sx) * sx; x <= ax.x1 + 1e-9; x += sx) {
    const int px = ax.map(x, 0).x;
    cv::line(roi, {px, 0}, {px, ax.area.height}, kGrid, 1);
    const std::string s = num(std::abs(x) < 1e-9 ? 0.0 : x, decx);
    const cv::Size ts = textSize(s);
    text(img, s, {ax.area.x + px - ts.width / 2, ax.area.br().y + 18});
    cv::line(img, {ax.area.x + px, ax.area.br().y}, {ax.area.x + px, ax.area.br().y + 5}, kAxis);
  }
  for (double y = std::ceil(ax.y0 / sy) * sy; y <= ax.y1 + 1e-9; y += sy) {
    const int py = ax.map(0, y).y;
    cv::line(roi, {0, py}, {ax.area.width, py}, kGrid, 1);
    const std::string s = num(std::abs(y) < 1e-9 ? 0.0 : y, decy);
    const cv::Size ts = textSize(s);
    text(img, s, {ax.area.x - ts.width - 8, ax.area.y + py + ts.height / 2});
    cv::line(img, {ax.area.x - 5, ax.area.y + py}, {ax.area.x, ax.area.y + py}, kAxis);
  }
  cv::rectangle(img, ax.area, kAxis, 1);
  const cv::Size xs = textSize(xlabel, 0.5);
  text(img, xlabel, {ax.area.x + (ax.area.width - xs.width) / 2, ax.area.br().y + 42}, 0.5);
  // Vertical y label: draw horizontally, rotate.
  const cv::Size ys = textSize(ylabel, 0.5);
  cv::Mat lab(ys.height + 10, ys.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
  text(lab, ylabel, {2, ys.height + 3}, 0.5);
  cv::Mat rot;
  cv::rotate(lab, rot, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int ly = ax.area.y + (ax.area.height - rot.rows) / 2;
  if (ly >= 0 && ly + rot.rows <= img.rows && rot.cols + 4 <= ax.area.x)
    rot.copyTo(img(cv::Rect(4, ly, rot.cols, rot.rows)));
  text(img, title, {ax.area.x, ax.area.y - 14}, 0.55, kBlack, 1);
}

void drawCross(cv::Mat& roi, cv::Point p, int r, const cv::Scalar& c, int thick = 1) {
  cv::line(roi, p + cv::Point(-r, -r), p + cv::Point(r, r), c, thick, cv::LINE_AA);
  cv::line(roi, p + cv::Point(-r, r), p + cv::Point(r, -r), c, thick, cv::LINE_AA);
}

// Legend box of (swatch drawer, label) entries at the top-left corner of the plot area.
struct Legend {
  std::vector<std::pair<std::function<void(cv::Mat&, cv::Point)>, std::string>> items;
  cv::Size size() const {
    int w = 0;
    for (const auto& it : items) w = std::max(w, textSize(it.second).width);
    return {w + 48, 20 * static_cast<int>(items.size()) + 8};
  }
  void draw(cv::Mat& img, cv::Point origin) const {
    cv::Rect box(origin, size());
    box &= cv::Rect(0, 0, img.cols, img.rows);
    cv::Mat sub = img(box);
    cv::Mat white(sub.size(), sub.type(), cv::Scalar(255, 255, 255));
    cv::addWeighted(sub, 0.15, white, 0.85, 0, sub);
    cv::rectangle(img, box, kAxis, 1);
    for (size_t i = 0; i < items.size(); ++i) {
      const cv::Point p(origin.x + 8, origin.y + 16 + 20 * static_cast<int>(i));
      items[i].first(img, p + cv::Point(0, -4));
      text(img, items[i].second, p + cv::Point(34, 0));
    }
  }
};

auto lineSwatch(cv::Scalar c, int thick) {
  return [c, thick](cv::Mat& m, cv::Point p) {
    cv::line(m, p, p + cv::Point(26, 0), c, thick, cv::LINE_AA);
  };
}
auto dotSwatch(cv::Scalar c) {
  return [c](cv::Mat& m, cv::Point p) {
    cv::circle(m, p + cv::Point(13, 0), 4, c, cv::FILLED, cv::LINE_AA);
  };
}
auto crossSwatch(cv::Scalar c) {
  return [c](cv::Mat& m, cv::Point p) { drawCross(m, p + cv::Point(13, 0), 4, c, 2); };
}

std::string wireLabel(const GtWire& w) {
  std::string s = "w" + std::to_string(w.id) + " " + wireLevelName(w.level);
  if (std::isfinite(w.diameter_m)) s += " " + num(1000.0 * w.diameter_m, 1) + "mm";
  return s;
}

}  // namespace

cv::Mat plotTopView(const EvalInput& in, const EvalReport& r) {
  const int W = 1100;
  if (in.gt.empty()) return cv::Mat(400, W, CV_8UC3, cv::Scalar(255, 255, 255));

  // Bounds: the GT path, widened to keep nearby wires and a moderately wrong estimate.
  double xmin = 1e30, xmax = -1e30, ymin = 1e30, ymax = -1e30;
  for (const auto& p : in.gt) {
    if (p.t < r.t_begin - 1 || p.t > r.t_end + 1) continue;
    xmin = std::min(xmin, p.p.x());
    xmax = std::max(xmax, p.p.x());
    ymin = std::min(ymin, p.p.y());
    ymax = std::max(ymax, p.p.y());
  }
  if (xmin > xmax) {
    xmin = xmax = in.gt.front().p.x();
    ymin = ymax = in.gt.front().p.y();
  }
  const double pad = std::max(2.0, 0.15 * std::max(xmax - xmin, ymax - ymin));
  const double lx0 = xmin - pad, lx1 = xmax + pad, ly0 = ymin - pad, ly1 = ymax + pad;
  auto grow = [&](const Eigen::Vector3d& q) {
    if (q.x() < lx0 || q.x() > lx1 || q.y() < ly0 || q.y() > ly1) return;
    xmin = std::min(xmin, q.x());
    xmax = std::max(xmax, q.x());
    ymin = std::min(ymin, q.y());
    ymax = std::max(ymax, q.y());
  };
  for (const auto& w : in.wires)
    for (const auto& q : w.points_world) grow(q);
  for (const auto& q : r.traj.est_aligned) grow(q);
  xmin -= 1;
  xmax += 1;
  ymin -= 1;
  ymax += 1;

  // Image height follows the data's aspect (a long straight walk gives a wide strip), but
  // leaves room for the legend.
  const int plot_w = W - 80 - 30;
  const int plot_h = std::clamp(static_cast<int>(plot_w * (ymax - ymin) / (xmax - xmin)), 320, 850);
  cv::Mat img(plot_h + 50 + 60, W, CV_8UC3, cv::Scalar(255, 255, 255));
  Axes ax;
  ax.area = cv::Rect(80, 50, plot_w, plot_h);
  // Equal aspect: widen the tighter data range.
  const double ppm = std::min(ax.area.width / (xmax - xmin), ax.area.height / (ymax - ymin));
  const double cx = 0.5 * (xmin + xmax), cy = 0.5 * (ymin + ymax);
  ax.x0 = cx - 0.5 * ax.area.width / ppm;
  ax.x1 = cx + 0.5 * ax.area.width / ppm;
  ax.y0 = cy - 0.5 * ax.area.height / ppm;
  ax.y1 = cy + 0.5 * ax.area.height / ppm;

  std::string title = "Top view (world x-y)  GT vs ";
  title += r.traj.sim3_valid ? "Sim3" : "SE3";
  title += "-aligned estimate";
  if (std::isfinite(r.traj.ate_sim3_rmse_m))
    title += ", ATE " + num(r.traj.ate_sim3_rmse_m, 3) + " m";
  else if (std::isfinite(r.traj.ate_se3_rmse_m))
    title += ", ATE(SE3) " + num(r.traj.ate_se3_rmse_m, 3) + " m";
  drawAxes(img, ax, "x [m]", "y [m]", title);
  cv::Mat roi = img(ax.area);

  // Wires: non-hazard thin first, hazard thick on top, labelled at their corridor crossing.
  for (int pass = 0; pass < 2; ++pass)
    for (const auto& w : in.wires) {
      if (w.hazard != (pass == 1)) continue;
      std::vector<cv::Point> pts;
      for (const auto& q : w.points_world) pts.push_back(ax.map(q.x(), q.y()));
      if (pts.size() >= 2)
        cv::polylines(roi, pts, false, levelColour(w.level), w.hazard ? 3 : 1, cv::LINE_AA);
      if (w.hazard && !pts.empty()) {
        const cv::Point p = pts.front();
        text(roi, wireLabel(w), p + cv::Point(6, -6), 0.45, levelColour(w.level));
      }
    }

  auto drawPath = [&](const std::vector<cv::Point>& pts, const cv::Scalar& c, int thick) {
    if (pts.size() >= 2) cv::polylines(roi, pts, false, c, thick, cv::LINE_AA);
  };
  std::vector<cv::Point> gt_px, est_px;
  for (const auto& p : in.gt)
    if (p.t >= r.t_begin - 1e-6 && p.t <= r.t_end + 1e-6) gt_px.push_back(ax.map(p.p.x(), p.p.y()));
  for (const auto& q : r.traj.est_aligned) est_px.push_back(ax.map(q.x(), q.y()));
  drawPath(gt_px, kGtPath, 3);
  drawPath(est_px, kEstPath, 1);
  if (!gt_px.empty()) {
    cv::circle(roi, gt_px.front(), 6, kGtPath, 2, cv::LINE_AA);
    text(roi, "start", gt_px.front() + cv::Point(8, 16), 0.45, kGtPath);
  }

  // Alerts at the GT camera position of their stamp.
  const TrajectoryInterpolator gti(in.gt);
  bool any_false = false, any_true = false;
  for (size_t i = 0; i < in.alerts.size() && i < r.wires.rows.size(); ++i) {
    StampedPose p;
    if (!gti.pose(in.alerts[i].t, &p)) continue;
    const cv::Point px = ax.map(p.p.x(), p.p.y());
    const int k = r.wires.rows[i].wire;
    if (k >= 0) {
      cv::circle(roi, px, 3, levelColour(in.wires[k].level), cv::FILLED, cv::LINE_AA);
      any_true = true;
    } else {
      drawCross(roi, px, 5, kBlack, 2);
      any_false = true;
    }
  }

  Legend lg;
  lg.items.push_back({lineSwatch(kGtPath, 3), "ground truth"});
  lg.items.push_back({lineSwatch(kEstPath, 1), "estimate (aligned)"});
  for (WireLevel l : {WireLevel::kHead, WireLevel::kTorso, WireLevel::kOverhead, WireLevel::kLow,
                      WireLevel::kSide}) {
    bool have = false, hazard = false;
    for (const auto& w : in.wires)
      if (w.level == l) {
        have = true;
        hazard |= w.hazard;
      }
    if (have)
      lg.items.push_back({lineSwatch(levelColour(l), hazard ? 3 : 1),
                          std::string("wire ") + wireLevelName(l) + (hazard ? " (hazard)" : "")});
  }
  if (any_true)
    lg.items.push_back(
        {dotSwatch(levelColour(WireLevel::kHead)), "alert, associated (wire colour)"});
  if (any_false) lg.items.push_back({crossSwatch(kBlack), "false alert"});
  lg.draw(img, ax.area.tl() + cv::Point(10, 10));
  return img;
}

cv::Mat plotAlertTimeline(const EvalInput& in, const EvalReport& r, const WireEvalParams& params) {
  const int W = 1100, H = 600;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  if (in.gt.empty()) return img;
  const double t0 = r.t_begin;
  const double dur = std::max(1.0, r.duration_s);
  const WalkGeometry geo(in.gt, params);

  // GT distance curves of hazard wires, sampled at the GT stamps of the run span.
  std::vector<std::vector<std::pair<double, double>>> curves(in.wires.size());
  double dmax = 5.0;
  for (size_t k = 0; k < in.wires.size(); ++k) {
    if (!in.wires[k].hazard) continue;
    for (const auto& g : in.gt) {
      if (g.t < r.t_begin || g.t > r.t_end) continue;
      curves[k].push_back({g.t - t0, geo.crossingDistanceAt(in.wires[k], g.t)});
    }
  }
  for (const auto& a : in.alerts)
    if (std::isfinite(a.distance_m) && a.distance_m < 40) dmax = std::max(dmax, a.distance_m);
  dmax = std::max(dmax, 12.0);
  dmax = std::ceil(dmax / 2.0) * 2.0;

  Axes ax;
  ax.area = cv::Rect(80, 50, W - 80 - 30, H - 50 - 60);
  ax.x0 = 0;
  ax.x1 = dur;
  ax.y0 = 0;
  ax.y1 = dmax;
  std::string title = "Alert timeline: reported distance vs time";
  if (r.have_wires && std::isfinite(r.wires.wire_recall_2s))
    title += "  (recall_2s " + num(r.wires.wire_recall_2s, 2) + ", false events " +
             std::to_string(r.wires.false_alert_events) + ")";
  else if (r.have_wires)
    title += "  (false events " + std::to_string(r.wires.false_alert_events) + ")";
  drawAxes(img, ax, "time since run start [s]", "distance [m]", title);
  cv::Mat roi = img(ax.area);

  Legend lg;
  for (size_t k = 0; k < in.wires.size(); ++k) {
    const GtWire& w = in.wires[k];
    if (!w.hazard) continue;
    const cv::Scalar c = wireColour(static_cast<int>(k));
    if (std::isfinite(w.contact_time_s)) {
      // Shade the last recall_lead_s before contact: an alert must start left of this band.
      const int xa = ax.map(w.contact_time_s - params.recall_lead_s - t0, 0).x;
      const int xb = ax.map(w.contact_time_s - t0, 0).x;
      cv::Mat band =
          roi(cv::Rect(cv::Point(std::max(0, xa), 0), cv::Point(std::min(roi.cols, xb), roi.rows)) &
              cv::Rect(0, 0, roi.cols, roi.rows));
      if (!band.empty()) {
        cv::Mat tint(band.size(), band.type(), c);
        cv::addWeighted(band, 0.9, tint, 0.1, 0, band);
      }
      for (int y = 0; y < roi.rows; y += 12) cv::line(roi, {xb, y}, {xb, y + 6}, c, 2);
      const std::string lab = "contact w" + std::to_string(w.id);
      const int lw = textSize(lab).width;
      text(roi, lab, {xb + 4 + lw < roi.cols ? xb + 4 : xb - lw - 4, roi.rows - 8}, 0.45, c);
    }
    const auto& cv_pts = curves[k];
    for (size_t i = 1; i < cv_pts.size(); ++i) {
      if (!std::isfinite(cv_pts[i - 1].second) || !std::isfinite(cv_pts[i].second)) continue;
      cv::line(roi, ax.map(cv_pts[i - 1].first, cv_pts[i - 1].second),
               ax.map(cv_pts[i].first, cv_pts[i].second), c, 2, cv::LINE_AA);
    }
    lg.items.push_back({lineSwatch(c, 2), "GT distance " + wireLabel(w)});
  }

  bool any_false = false;
  for (size_t i = 0; i < in.alerts.size() && i < r.wires.rows.size(); ++i) {
    const AlertRow& a = in.alerts[i];
    if (!std::isfinite(a.distance_m)) continue;
    const cv::Point p = ax.map(a.t - t0, std::min(a.distance_m, dmax));
    const int k = r.wires.rows[i].wire;
    if (k >= 0) {
      cv::circle(roi, p, 3, wireColour(k), cv::FILLED, cv::LINE_AA);
      cv::circle(roi, p, 3, kBlack, 1, cv::LINE_AA);
    } else {
      drawCross(roi, p, 4, kBlack, 2);
      any_false = true;
    }
  }
  if (r.wires.associated_rows > 0)
    lg.items.push_back({dotSwatch(wireColour(0)), "alert associated (wire colour)"});
  if (any_false) lg.items.push_back({crossSwatch(kBlack), "false alert"});
  lg.items.push_back({[](cv::Mat& m, cv::Point p) {
                        for (int y = -8; y < 8; y += 6)
                          cv::line(m, p + cv::Point(13, y), p + cv::Point(13, y + 3), kAxis, 2);
                      },
                      "contact; tinted: last " + num(params.recall_lead_s, 1) + " s before it"});
  if (in.alerts.empty()) text(roi, "no alerts in this run", {20, roi.rows - 20}, 0.6, kAxis);
  lg.draw(img, cv::Point(ax.area.br().x - lg.size().width - 10, ax.area.y + 10));
  return img;
}

}  // namespace eval
}  // namespace twv
