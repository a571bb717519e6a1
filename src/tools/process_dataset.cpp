// Runs the core pipeline offline on a rosbag, an EuRoC/ASL folder or a phone recording,
// single-threaded and as fast as possible, without a ROS master. Writes trajectory.tum,
// alerts.csv, timing.csv and summary.json into --out. See --help.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include "thin_wire_vo/config/config.h"
#include "thin_wire_vo/core/common/timing.h"
#include "thin_wire_vo/core/eval/io.h"
#include "thin_wire_vo/core/pipeline/pipeline.h"
#include "thin_wire_vo/dataset/dataset.h"

namespace fs = std::filesystem;
using namespace twv;

namespace {

const char* kUsage =
    "usage: process_dataset --input PATH --out DIR [--config YAML] [--no-imu]\n"
    "                       [--image-topic T] [--camera-info-topic T] [--imu-topic T]\n"
    "                       [--max-frames N] [--quiet]\n"
    "                       [--oracle-motion GT.tum [--oracle-after S] [--oracle-part P]]\n"
    "Runs the thin_wire_vo pipeline offline (no ROS master), as fast as possible.\n"
    "  --input PATH   rosbag (*.bag), EuRoC/ASL folder (mav0/cam0 + imu0), or a phone\n"
    "                 recording (frames named by timestamp + IMU CSV + camera YAML)\n"
    "  --out DIR      output folder (created): trajectory.tum, alerts.csv, timing.csv,\n"
    "                 summary.json\n"
    "  --config YAML  pipeline parameters (layout of config/default.yaml)\n"
    "  --no-imu       ignore the IMU (visual-only)\n"
    "  --image-topic, --camera-info-topic, --imu-topic   rosbag topics (default: found by\n"
    "                 message type when the bag has exactly one of each)\n"
    "  --max-frames N stop after N frames given to the pipeline\n"
    "  --quiet        no progress bar\n"
    "  --oracle-motion GT.tum  diagnostics: from --oracle-after S (default 5) seconds after the\n"
    "                 first frame, the tracked motion is replaced by the ground-truth camera\n"
    "                 motion (TUM poses of the camera optical frame, matched by stamp within\n"
    "                 1 ms) in the map's units (fixed at the first use), so that mapping sees\n"
    "                 exact motion; OUT/oracle.csv gets, per frame, the tracked motion's error\n"
    "                 (log |t| ratio, translation direction and rotation, deg) and a summary\n"
    "                 goes to stderr. Separates tracking errors from mapping errors.\n"
    "  --oracle-part P  what of the tracked motion the ground truth replaces: all (default),\n"
    "                 length (|t| only), direction (of t only), rotation (only), none (the\n"
    "                 errors are logged, nothing is replaced)\n"
    "Progress (frames, fps, ETA) goes to stderr. Exit status: 0 ok, 1 failure, 2 bad usage.\n";

struct Args {
  std::string input, out, config, image_topic, info_topic, imu_topic;
  bool no_imu = false, quiet = false;
  long max_frames = -1;
  std::string oracle;  // ground-truth camera poses (TUM) for the motion hook
  double oracle_after_s = 5.0;
  std::string oracle_part = "all";  // all | length | direction | rotation | none
};

[[noreturn]] void die(int code, const std::string& msg) {
  std::cerr << "process_dataset: " << msg << "\n";
  std::exit(code);
}

Args parseArgs(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc || std::strncmp(argv[i + 1], "--", 2) == 0)
        die(2, "option " + s + " needs a value (see --help)");
      return argv[++i];
    };
    if (s == "--help" || s == "-h") {
      std::cout << kUsage;
      std::exit(0);
    } else if (s == "--input") {
      a.input = value();
    } else if (s == "--out") {
      a.out = value();
    } else if (s == "--config") {
      a.config = value();
    } else if (s == "--image-topic") {
      a.image_topic = value();
    } else if (s == "--camera-info-topic") {
      a.info_topic = value();
    } else if (s == "--imu-topic") {
      a.imu_topic = value();
    } else if (s == "--no-imu") {
      a.no_imu = true;
    } else if (s == "--quiet") {
      a.quiet = true;
    } else if (s == "--oracle-motion") {
      a.oracle = value();
    } else if (s == "--oracle-after") {
      const std::string v = value();
      char* end = nullptr;
      a.oracle_after_s = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !std::isfinite(a.oracle_after_s) || a.oracle_after_s < 0)
        die(2, "--oracle-after needs seconds >= 0, got '" + v + "'");
    } else if (s == "--oracle-part") {
      a.oracle_part = value();
      if (a.oracle_part != "all" && a.oracle_part != "length" && a.oracle_part != "direction" &&
          a.oracle_part != "rotation" && a.oracle_part != "none")
        die(2, "--oracle-part needs all, length, direction, rotation or none, got '" +
                   a.oracle_part + "'");
    } else if (s == "--max-frames") {
      const std::string v = value();
      char* end = nullptr;
      a.max_frames = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0' || a.max_frames < 1)
        die(2, "--max-frames needs a positive integer, got '" + v + "'");
    } else {
      die(2, "unknown argument '" + s + "' (see --help)");
    }
  }
  if (a.input.empty()) die(2, "--input PATH is required (see --help)");
  if (a.out.empty()) die(2, "--out DIR is required (see --help)");
  return a;
}

std::string jsonEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof(b), "\\u%04x", c);
      o += b;
    } else {
      o += c;
    }
  }
  return "\"" + o + "\"";
}

std::string jnum(double v) {
  if (!std::isfinite(v)) return "null";
  char b[64];
  std::snprintf(b, sizeof(b), "%.9g", v);
  return b;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  const size_t k =
      std::min(v.size() - 1, static_cast<size_t>(std::floor(p * (v.size() - 1) + 0.5)));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

const char* scaleSourceName(ScaleSource s) {
  switch (s) {
    case ScaleSource::kCameraHeight:
      return "camera_height";
    case ScaleSource::kImu:
      return "imu";
    default:
      return "none";
  }
}

std::string fmtTime(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  const long t = static_cast<long>(s + 0.5);
  char b[32];
  if (t >= 3600)
    std::snprintf(b, sizeof(b), "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(b, sizeof(b), "%ld:%02ld", t / 60, t % 60);
  return b;
}

class Progress {
 public:
  Progress(bool enabled, int expected) : enabled_(enabled), expected_(expected), tty_(isatty(2)) {}
  void update(int frames, bool force = false) {
    if (!enabled_) return;
    const double now = clock_.ms() * 1e-3;
    if (!force && now - last_ < (tty_ ? 0.1 : 5.0)) return;
    last_ = now;
    const double fps = now > 0 ? frames / now : 0.0;
    const double eta = (fps > 0 && expected_ > 0) ? std::max(0, expected_ - frames) / fps : NAN;
    char line[256];
    const int width = 30;
    const int filled = expected_ > 0 ? std::min(width, width * frames / expected_) : 0;
    std::string bar(filled, '#');
    bar += std::string(width - filled, '-');
    std::snprintf(line, sizeof(line), "[%s] %d/%d frames  %.1f fps  ETA %s  elapsed %s",
                  bar.c_str(), frames, expected_, fps, fmtTime(eta).c_str(), fmtTime(now).c_str());
    if (tty_)
      std::fprintf(stderr, "\r%s\033[K", line);
    else
      std::fprintf(stderr, "%s\n", line);
    std::fflush(stderr);
  }
  void finish(int frames) {
    if (!enabled_) return;
    update(frames, true);
    if (tty_) std::fprintf(stderr, "\n");
  }
  double seconds() const { return clock_.ms() * 1e-3; }

 private:
  bool enabled_;
  int expected_;
  bool tty_;
  Stopwatch clock_;
  double last_ = -1e9;
};

bool sameCamera(const CameraModel& a, const CameraModel& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy &&
         a.cx == b.cx && a.cy == b.cy && a.k1 == b.k1 && a.k2 == b.k2 && a.p1 == b.p1 &&
         a.p2 == b.p2 && a.k3 == b.k3;
}

FILE* openOut(const fs::path& p) {
  FILE* f = std::fopen(p.c_str(), "w");
  if (!f) die(1, "cannot write " + p.string());
  return f;
}

}  // namespace

// --oracle-motion: ground-truth camera motion for the VO's motion hook, and the error of the
// tracked motion against it.
struct MotionOracle {
  eval::Trajectory gt;  // T_world_cam, sorted by t
  double after_s = 5.0;
  std::string part = "all";
  double first_t = std::numeric_limits<double>::quiet_NaN();
  double s0 = -1.0;  // m per visual unit, fixed at the first use
  FILE* csv = nullptr;
  // Sums over the frames compared: count, log |t| ratio and its square, direction and
  // rotation errors (deg).
  size_t n = 0;
  double sum_lr = 0.0, sum_lr2 = 0.0, sum_dir = 0.0, sum_rot = 0.0;

  // Ground-truth pose within 1 ms of t, or nullptr.
  const eval::StampedPose* at(double t) const {
    auto it = std::lower_bound(gt.begin(), gt.end(), t - 1e-3,
                               [](const eval::StampedPose& p, double v) { return p.t < v; });
    return it != gt.end() && it->t <= t + 1e-3 ? &*it : nullptr;
  }
  static Eigen::Isometry3d pose(const eval::StampedPose& p) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = p.q.toRotationMatrix();
    T.translation() = p.p;
    return T;
  }
  bool hook(double t_ref, double t_cur, const Eigen::Isometry3d& T_tracked,
            Eigen::Isometry3d* T_use) {
    if (std::isnan(first_t)) first_t = t_ref;
    if (t_cur < first_t + after_s) return false;
    const eval::StampedPose *a = at(t_cur), *b = at(t_ref);
    if (!a || !b) return false;
    const Eigen::Isometry3d T_gt = pose(*a).inverse() * pose(*b);  // T_cur_ref, metres
    const double n_gt = T_gt.translation().norm(), n_tr = T_tracked.translation().norm();
    if (s0 < 0.0) {
      if (n_gt < 1e-3 || n_tr < 1e-9) return false;  // no motion to fix the units by
      s0 = n_gt / n_tr;
    }
    if (n_gt > 1e-3 && n_tr > 1e-9) {
      const double lr = std::log(n_tr * s0 / n_gt);
      const double dir =
          std::acos(std::min(
              1.0, T_tracked.translation().normalized().dot(T_gt.translation().normalized()))) *
          180.0 / M_PI;
      const double rot =
          Eigen::AngleAxisd(T_gt.linear().transpose() * T_tracked.linear()).angle() * 180.0 / M_PI;
      ++n;
      sum_lr += lr;
      sum_lr2 += lr * lr;
      sum_dir += dir;
      sum_rot += rot;
      if (csv) std::fprintf(csv, "%.9f,%.6f,%.4f,%.5f\n", t_cur, lr, dir, rot);
    }
    const Eigen::Vector3d t_gt = T_gt.translation() / s0;  // map units
    *T_use = T_tracked;
    if (part == "all") {
      T_use->linear() = T_gt.linear();
      T_use->translation() = t_gt;
    } else if (part == "length") {
      if (n_tr > 1e-9) T_use->translation() *= t_gt.norm() / n_tr;
    } else if (part == "direction") {
      if (t_gt.norm() > 1e-12) T_use->translation() = t_gt.normalized() * n_tr;
    } else if (part == "rotation") {
      T_use->linear() = T_gt.linear();
    } else {
      return false;  // none: logged only
    }
    return true;
  }
  void summary() const {
    if (n == 0) {
      std::fprintf(stderr, "process_dataset: oracle motion never used (no matching GT stamps?)\n");
      return;
    }
    const double m = sum_lr / n;
    std::fprintf(stderr,
                 "process_dataset: oracle motion on %zu frames; tracked vs ground truth per "
                 "frame: log |t| ratio mean %+.4f sd %.4f, direction %.2f deg, rotation %.3f deg "
                 "(means)\n",
                 n, m, std::sqrt(std::max(0.0, sum_lr2 / n - m * m)), sum_dir / n, sum_rot / n);
  }
};

int main(int argc, char** argv) {
  const Args args = parseArgs(argc, argv);

  PipelineParams params;
  std::string err;
  if (!args.config.empty() && !loadParamsYaml(args.config, &params, &err))
    die(2, args.config + ": " + err);
  if (args.no_imu) params.general.use_imu = false;

  DatasetOptions dopts;
  dopts.image_topic = args.image_topic;
  dopts.camera_info_topic = args.info_topic;
  dopts.imu_topic = args.imu_topic;
  dopts.read_imu = params.general.use_imu;
  std::unique_ptr<DatasetReader> reader = openDataset(args.input, dopts, &err);
  if (!reader) die(1, err);

  std::error_code ec;
  fs::create_directories(args.out, ec);
  if (ec || !fs::is_directory(args.out)) die(1, "cannot create output folder " + args.out);

  Pipeline pipeline(params);
  // Camera-IMU extrinsic: the dataset's (EuRoC T_BS, phone YAML, bag /tf_static) wins over
  // the imu/T_cam_imu parameter, which stays the fallback (issue order: dataset, tf, parameter).
  std::string extrinsic_source = "parameter or identity";
  if (reader->hasTCamImu()) {
    pipeline.setImuExtrinsic(reader->T_cam_imu());
    extrinsic_source = "dataset";
  }
  const fs::path out(args.out);
  std::shared_ptr<MotionOracle> oracle;
  if (!args.oracle.empty()) {
    oracle = std::make_shared<MotionOracle>();
    oracle->after_s = args.oracle_after_s;
    oracle->part = args.oracle_part;
    if (!eval::readTum(args.oracle, &oracle->gt, &err)) die(1, err);
    if (oracle->gt.empty()) die(1, "no TUM pose in " + args.oracle);
    oracle->csv = openOut(out / "oracle.csv");
    std::fprintf(oracle->csv, "t,log_t_ratio,direction_deg,rotation_deg\n");
    pipeline.setMotionHook(
        [oracle](double t_ref, double t_cur, const Eigen::Isometry3d& T, Eigen::Isometry3d* T_use) {
          return oracle->hook(t_ref, t_cur, T, T_use);
        });
  }
  FILE* traj = openOut(out / "trajectory.tum");
  FILE* alerts = openOut(out / "alerts.csv");
  FILE* timing = openOut(out / "timing.csv");
  std::fprintf(alerts, "t,id,level,distance,bearing,height,time_to_contact,confidence\n");
  // Numeric columns only (state: 0 init, 1 tracking, 2 lost; scale_source: 0 none,
  // 1 camera height, 2 IMU) so that generic CSV readers take every cell as a number.
  std::fprintf(timing,
               "stamp,edges_ms,tracking_ms,mapping_ms,imu_ms,wires_ms,total_ms,read_ms,edge_points,"
               "chains,wire_candidate_points,tracked_points,matched_points,edge_threshold,"
               "tracking_quality,state,scale,scale_source,scale_confidence,gravity_known,"
               "imu_active,camera_height_m,alerts,rotation_prior,keyframe,scale_imu,scale_height,"
               "ground_height_m,wires,motion_prior\n");

  Progress progress(!args.quiet, args.max_frames > 0
                                     ? std::min<int>(reader->framesExpected(), args.max_frames)
                                     : reader->framesExpected());
  std::map<std::string, int> skipped{{"duplicate_stamp", 0}, {"bad_image", 0}, {"no_camera", 0}};
  std::vector<std::pair<double, std::string>> resets;
  std::vector<double> st_edges, st_tracking, st_mapping, st_imu, st_wires, st_total, st_read;
  int frames_seen = 0, frames_processed = 0, frames_tracked = 0, imu_fed = 0, alert_rows = 0;
  bool have_camera = false, stopped_early = false;
  CameraModel current;
  FrameResult res, last;
  bool have_last = false;
  double first_t = NAN, last_t = NAN;
  Stopwatch read_clock;
  DatasetEvent ev;
  while (true) {
    read_clock.restart();
    if (!reader->next(&ev)) break;
    if (ev.type == EventType::kImu) {
      pipeline.addImu(ev.imu);
      ++imu_fed;
      continue;
    }
    if (ev.type == EventType::kCameraInfo) continue;  // frames carry their camera model
    const double read_ms = read_clock.ms();
    if (args.max_frames > 0 && frames_seen >= args.max_frames) {
      stopped_early = true;
      break;
    }
    ++frames_seen;
    if (ev.has_camera && (!have_camera || !sameCamera(current, ev.camera))) {
      if (pipeline.setCamera(ev.camera, &err)) {
        current = ev.camera;
        have_camera = true;
      } else {
        std::cerr << "\nprocess_dataset: warning: camera model rejected: " << err << "\n";
      }
    }
    const FrameStatus status = pipeline.processFrame(ev.t, ev.gray, &res);
    switch (status) {
      case FrameStatus::kSkippedDuplicate:
        ++skipped["duplicate_stamp"];
        break;
      case FrameStatus::kSkippedBadImage:
        ++skipped["bad_image"];
        break;
      case FrameStatus::kSkippedNoCamera:
        ++skipped["no_camera"];
        break;
      case FrameStatus::kProcessed:
        break;
    }
    progress.update(frames_seen);
    if (status != FrameStatus::kProcessed) continue;
    ++frames_processed;
    if (std::isnan(first_t)) first_t = res.stamp;
    last_t = res.stamp;
    if (!res.reset_reason.empty()) resets.emplace_back(res.stamp, res.reset_reason);
    if (res.state == TrackState::kTracking) {
      ++frames_tracked;
      const Eigen::Vector3d t = res.T_odom_cam.translation();
      const Eigen::Quaterniond q(res.T_odom_cam.linear());
      std::fprintf(traj, "%.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", res.stamp, t.x(), t.y(),
                   t.z(), q.x(), q.y(), q.z(), q.w());
    }
    for (const WireAlertInfo& a : res.alerts) {
      std::fprintf(alerts, "%.9f,%u,%u,%.4f,%.5f,%.4f,%s,%.4f\n", res.stamp, a.id,
                   static_cast<unsigned>(a.level), a.distance_m, a.bearing_rad, a.height_m,
                   std::isfinite(a.time_to_contact_s) ? jnum(a.time_to_contact_s).c_str() : "inf",
                   a.confidence);
      ++alert_rows;
    }
    const StageTimes& T = res.times;
    std::fprintf(
        timing,
        "%.9f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%d,%d,%d,%d,%.4f,%.4f,%d,%.9g,%d,%.4f,%d,"
        "%d,%s,%zu,%d,%d,%s,%s,%s,%zu,%d\n",
        res.stamp, T.edges, T.tracking, T.mapping, T.imu, T.wires, T.total, read_ms,
        res.edge_points, res.chains, res.wire_candidate_points, res.tracked_points,
        res.matched_points, res.edge_threshold, res.tracking_quality, static_cast<int>(res.state),
        res.scale, static_cast<int>(res.scale_source), res.scale_confidence,
        res.gravity_known ? 1 : 0, res.imu_active ? 1 : 0,
        std::isfinite(res.camera_height_m) ? jnum(res.camera_height_m).c_str() : "",
        res.alerts.size(), res.rotation_prior ? 1 : 0, res.keyframe ? 1 : 0,
        std::isfinite(res.scale_imu) ? jnum(res.scale_imu).c_str() : "",
        std::isfinite(res.scale_height) ? jnum(res.scale_height).c_str() : "",
        std::isfinite(res.ground_height_m) ? jnum(res.ground_height_m).c_str() : "",
        res.wires.size(), res.motion_prior ? 1 : 0);
    st_edges.push_back(T.edges);
    st_tracking.push_back(T.tracking);
    st_mapping.push_back(T.mapping);
    st_imu.push_back(T.imu);
    st_wires.push_back(T.wires);
    st_total.push_back(T.total);
    st_read.push_back(read_ms);
    last = res;
    have_last = true;
  }
  progress.finish(frames_seen);
  const double wall_s = progress.seconds();
  std::fclose(traj);
  std::fclose(alerts);
  std::fclose(timing);

  const DatasetStats& ds = reader->stats();
  skipped["missing_file"] = ds.frames_missing;
  skipped["corrupt_image"] = ds.frames_corrupt;
  skipped["bad_encoding"] = ds.frames_bad_encoding;
  int skipped_total = 0;
  for (const auto& kv : skipped) skipped_total += kv.second;

  FILE* js = openOut(out / "summary.json");
  auto stage = [&](const char* name, const std::vector<double>& v, bool comma) {
    std::fprintf(
        js, "    %s: {\"median_ms\": %s, \"p95_ms\": %s, \"mean_ms\": %s}%s\n",
        jsonEscape(name).c_str(), jnum(percentile(v, 0.5)).c_str(),
        jnum(percentile(v, 0.95)).c_str(),
        jnum(v.empty() ? NAN : std::accumulate(v.begin(), v.end(), 0.0) / v.size()).c_str(),
        comma ? "," : "");
  };
  std::fprintf(js, "{\n");
  std::fprintf(js, "  \"input\": %s,\n", jsonEscape(args.input).c_str());
  std::fprintf(js, "  \"input_kind\": %s,\n", jsonEscape(inputKindName(reader->kind())).c_str());
  std::fprintf(js, "  \"input_description\": %s,\n", jsonEscape(reader->description()).c_str());
  std::fprintf(
      js, "  \"params_file\": %s,\n",
      args.config.empty() ? "null" : jsonEscape(fs::absolute(args.config).string()).c_str());
  std::fprintf(js, "  \"use_imu\": %s,\n", params.general.use_imu ? "true" : "false");
  std::fprintf(js, "  \"frames_total\": %d,\n", ds.frames_listed);
  std::fprintf(js, "  \"frames_given\": %d,\n", frames_seen);
  std::fprintf(js, "  \"frames_processed\": %d,\n", frames_processed);
  std::fprintf(js, "  \"frames_tracked\": %d,\n", frames_tracked);
  std::fprintf(js, "  \"stopped_at_max_frames\": %s,\n", stopped_early ? "true" : "false");
  std::fprintf(js, "  \"frames_skipped\": {");
  bool first = true;
  for (const auto& kv : skipped) {
    std::fprintf(js, "%s%s: %d", first ? "" : ", ", jsonEscape(kv.first).c_str(), kv.second);
    first = false;
  }
  std::fprintf(js, ", \"total\": %d},\n", skipped_total);
  std::fprintf(js, "  \"resets\": {\"count\": %zu, \"events\": [", resets.size());
  for (size_t i = 0; i < resets.size(); ++i)
    std::fprintf(js, "%s{\"t\": %.9f, \"reason\": %s}", i ? ", " : "", resets[i].first,
                 jsonEscape(resets[i].second).c_str());
  std::fprintf(js, "]},\n");
  std::fprintf(js,
               "  \"imu\": {\"samples_given\": %d, \"rows_bad\": %d, \"non_monotonic\": %d, "
               "\"duplicates\": %d, \"samples_dropped_by_pipeline\": %d, \"extrinsic_source\": %s",
               imu_fed, ds.imu_rows_bad, ds.imu_non_monotonic, ds.imu_duplicates,
               have_last ? last.imu_samples_dropped : 0, jsonEscape(extrinsic_source).c_str());
  if (reader->hasTCamImu()) {
    const Eigen::Isometry3d& T = reader->T_cam_imu();
    const Eigen::Quaterniond q(T.linear());
    std::fprintf(js, ", \"T_cam_imu\": {\"t\": [%s, %s, %s], \"q_xyzw\": [%s, %s, %s, %s]}",
                 jnum(T.translation().x()).c_str(), jnum(T.translation().y()).c_str(),
                 jnum(T.translation().z()).c_str(), jnum(q.x()).c_str(), jnum(q.y()).c_str(),
                 jnum(q.z()).c_str(), jnum(q.w()).c_str());
  }
  std::fprintf(js, "},\n");
  std::fprintf(js, "  \"image_size\": [%d, %d],\n", current.width, current.height);
  std::fprintf(js,
               "  \"camera\": {\"fx\": %s, \"fy\": %s, \"cx\": %s, \"cy\": %s, "
               "\"radtan\": [%s, %s, %s, %s, %s]},\n",
               jnum(current.fx).c_str(), jnum(current.fy).c_str(), jnum(current.cx).c_str(),
               jnum(current.cy).c_str(), jnum(current.k1).c_str(), jnum(current.k2).c_str(),
               jnum(current.p1).c_str(), jnum(current.p2).c_str(), jnum(current.k3).c_str());
  std::fprintf(js, "  \"wall_time_s\": %s,\n", jnum(wall_s).c_str());
  std::fprintf(js, "  \"fps\": %s,\n", jnum(wall_s > 0 ? frames_processed / wall_s : NAN).c_str());
  std::fprintf(js, "  \"data_duration_s\": %s,\n", jnum(last_t - first_t).c_str());
  std::fprintf(js, "  \"stages\": {\n");
  stage("read", st_read, true);
  stage("edges", st_edges, true);
  stage("tracking", st_tracking, true);
  stage("mapping", st_mapping, true);
  stage("imu", st_imu, true);
  stage("wires", st_wires, true);
  stage("total", st_total, false);
  std::fprintf(js, "  },\n");
  std::fprintf(js, "  \"alert_rows\": %d,\n", alert_rows);
  std::fprintf(
      js,
      "  \"final\": {\"state\": %d, \"scale_source\": %s, \"scale\": %s, "
      "\"scale_confidence\": %s, \"gravity_known\": %s, \"camera_height_m\": %s},\n",
      have_last ? static_cast<int>(last.state) : -1,
      jsonEscape(scaleSourceName(have_last ? last.scale_source : ScaleSource::kNone)).c_str(),
      jnum(have_last ? last.scale : NAN).c_str(),
      jnum(have_last ? last.scale_confidence : NAN).c_str(),
      have_last && last.gravity_known ? "true" : "false",
      jnum(have_last ? last.camera_height_m : NAN).c_str());
  std::fprintf(js, "  \"read_error\": %s\n",
               reader->error().empty() ? "null" : jsonEscape(reader->error()).c_str());
  std::fprintf(js, "}\n");
  std::fclose(js);

  if (oracle) {
    std::fclose(oracle->csv);
    oracle->csv = nullptr;
    oracle->summary();
  }
  if (!reader->error().empty()) die(1, reader->error() + " (outputs written up to it)");
  if (frames_processed == 0)
    die(1, "no frame could be processed (see " + (out / "summary.json").string() + ")");
  if (!args.quiet)
    std::fprintf(stderr, "process_dataset: %d/%d frames processed, %d tracked, %.1f fps -> %s\n",
                 frames_processed, ds.frames_listed, frames_tracked,
                 wall_s > 0 ? frames_processed / wall_s : 0.0, args.out.c_str());
  return 0;
}
