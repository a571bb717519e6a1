// synth_walk: renders a synthetic pedestrian walk with ground truth (issue 3).
//   synth_walk --scene NAME|FILE.yaml --seed N --out DIR [--frames K] [--width W --height H]
//              [--bag] [--euroc] [--threads T] [--no-sheet] [--quiet]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "synth_walk/outputs.h"
#include "synth_walk/scene_yaml.h"
#include "thin_wire_vo/core/synth/ground_truth.h"
#include "thin_wire_vo/core/synth/imu_sim.h"
#include "thin_wire_vo/core/synth/renderer.h"
#include "thin_wire_vo/core/synth/scene_config.h"
#include "thin_wire_vo/core/synth/world.h"

namespace fs = std::filesystem;
using namespace twv::synth;

namespace {

const char* kUsage =
    "usage: synth_walk --scene NAME|FILE.yaml [--seed N] --out DIR [--frames K]\n"
    "                  [--width W --height H] [--bag] [--euroc] [--threads T] [--no-sheet] "
    "[--quiet]\n"
    "Renders a synthetic walk of a chest-mounted camera + IMU with ground truth:\n"
    "  DIR/walk.bag (--bag), DIR/mav0/... EuRoC folder (--euroc); both if neither is given\n"
    "  DIR/groundtruth.tum, DIR/wires.yaml, DIR/wire_masks/<ns>.png, DIR/scene.yaml,\n"
    "  DIR/contact_sheet.png, and a summary on stderr.\n"
    "Built-in scenes: ";

[[noreturn]] void die(const std::string& msg) {
  std::fprintf(stderr, "synth_walk: error: %s\n", msg.c_str());
  std::exit(2);
}

long long parseInt(const std::string& opt, const std::string& v, long long lo, long long hi) {
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno != 0) die(opt + " expects an integer, got '" + v + "'");
  if (x < lo || x > hi)
    die(opt + " " + v + " is out of range (" + std::to_string(lo) + " .. " + std::to_string(hi) +
        ")");
  return x;
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof(b), f, v);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene, out;
  long long seed = -1, frames_opt = 0, width = 0, height = 0, threads = 1;
  bool want_bag = false, want_euroc = false, sheet = true, quiet = false;
  std::string names;
  for (const auto& n : builtinSceneNames()) names += (names.empty() ? "" : ", ") + n;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) die("option " + a + " needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::printf("%s%s\n", kUsage, names.c_str());
      return 0;
    } else if (a == "--scene") {
      scene = value();
    } else if (a == "--seed") {
      seed = parseInt(a, value(), 0, 2147483647LL);
    } else if (a == "--out") {
      out = value();
    } else if (a == "--frames") {
      frames_opt = parseInt(a, value(), 1, 1000000);
    } else if (a == "--width") {
      width = parseInt(a, value(), 32, 4096);
    } else if (a == "--height") {
      height = parseInt(a, value(), 24, 4096);
    } else if (a == "--threads") {
      threads = parseInt(a, value(), 1, 64);
    } else if (a == "--bag") {
      want_bag = true;
    } else if (a == "--euroc") {
      want_euroc = true;
    } else if (a == "--no-sheet") {
      sheet = false;
    } else if (a == "--quiet") {
      quiet = true;
    } else {
      die("unknown option '" + a + "' (see --help)");
    }
  }
  if (scene.empty()) die("--scene NAME|FILE.yaml is required (built-in: " + names + ")");
  if (out.empty()) die("--out DIR is required");
  if ((width > 0) != (height > 0)) die("--width and --height must be given together");
  if (!want_bag && !want_euroc) want_bag = want_euroc = true;
  cv::setNumThreads(static_cast<int>(threads) > 1 ? static_cast<int>(threads) : 0);

  // ------------------------------------------------------------------ configuration
  SceneConfig cfg;
  int file_frames = 0;
  const bool is_file = scene.size() > 5 && (scene.substr(scene.size() - 5) == ".yaml" ||
                                            scene.substr(scene.size() - 4) == ".yml");
  if (isBuiltinScene(scene)) {
    cfg = builtinScene(scene, static_cast<int>(seed < 0 ? 0 : seed));
  } else if (is_file || fs::exists(scene)) {
    std::string err;
    if (!loadSceneYaml(scene, seed, &cfg, &file_frames, &err)) die(err);
  } else {
    die("unknown scene '" + scene + "' (built-in: " + names + "; or a .yaml file)");
  }
  if (width > 0) {
    cfg.camera.width = static_cast<int>(width);
    cfg.camera.height = static_cast<int>(height);
  }
  const std::string verr = validateConfig(cfg);
  if (!verr.empty()) die(verr);
  std::unique_ptr<World> world;
  try {
    world = std::make_unique<World>(buildWorld(cfg));
  } catch (const std::exception& e) {
    die(std::string("scene cannot be built: ") + e.what());
  }
  int frames = world->frames;
  if (file_frames > 0) frames = std::min(frames, file_frames);
  if (frames_opt > 0) frames = std::min<long long>(frames, frames_opt);
  const double end_t = (frames - 1) / cfg.camera.fps;

  // ------------------------------------------------------------------ outputs
  std::error_code ec;
  fs::create_directories(out + "/wire_masks", ec);
  if (ec) die("cannot create output folder '" + out + "': " + ec.message());
  {
    std::ofstream f(out + "/scene.yaml");
    f << sceneToYaml(cfg, frames);
    if (!f) die("cannot write " + out + "/scene.yaml");
  }
  std::vector<WireGroundTruth> wires_gt;
  for (const WorldWire& w : world->wires) wires_gt.push_back(w.gt);
  if (!writeWiresYaml(out + "/wires.yaml", wires_gt)) die("cannot write " + out + "/wires.yaml");

  Renderer renderer(*world);
  const twv::CameraModel cam = renderer.camera();
  const std::vector<SynthImuSample> imu = simulateImu(cfg, world->traj, end_t);
  std::unique_ptr<BagOutput> bag;
  std::unique_ptr<EurocOutput> euroc;
  try {
    if (want_bag) {
      fs::remove(out + "/walk.bag", ec);
      bag = std::make_unique<BagOutput>(out + "/walk.bag", cam, cfg.imu);
    }
    if (want_euroc) {
      fs::remove_all(out + "/mav0", ec);
      euroc = std::make_unique<EurocOutput>(out, cam, cfg);
    }
  } catch (const std::exception& e) {
    die(e.what());
  }
  for (const auto& p : fs::directory_iterator(out + "/wire_masks")) fs::remove(p.path(), ec);

  std::vector<TumPose> gt;
  std::vector<cv::Mat> thumbs;
  std::vector<std::string> labels;
  const int sheet_n = std::min(12, frames);
  struct WireAgg {
    float wmin = INFINITY, wmax = 0;
    double first_visible_dist = -1;
    int frames_visible = 0;
  };
  std::vector<WireAgg> agg(world->wires.size());
  RenderedFrame f;
  size_t imu_k = 0;
  double render_s = 0, render_cpu_s = 0;
  auto cpuNow = []() {
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
  };
  double path_len = 0, vmax = 0;
  Eigen::Vector3d prev_p = world->traj.state(0).p_world_cam;
  const auto t_all = std::chrono::steady_clock::now();
  for (int i = 0; i < frames; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpuNow();
    renderer.render(i, &f);
    render_cpu_s += cpuNow() - c0;
    render_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    try {
      while (imu_k < imu.size() && imu[imu_k].stamp_ns <= f.stamp_ns) {
        if (bag) bag->writeImu(imu[imu_k]);
        if (euroc) euroc->writeImu(imu[imu_k]);
        ++imu_k;
      }
      if (bag) bag->writeFrame(f.stamp_ns, f.image);
      if (euroc) euroc->writeFrame(f.stamp_ns, f.image);
    } catch (const std::exception& e) {
      die(e.what());
    }
    const std::string mask_path = out + "/wire_masks/" + std::to_string(f.stamp_ns) + ".png";
    if (!cv::imwrite(mask_path, f.mask)) die("cannot write " + mask_path);
    TumPose p;
    p.t = f.stamp_ns * 1e-9;
    p.p = f.state.p_world_cam;
    p.q = Eigen::Quaterniond(f.state.R_world_cam);
    gt.push_back(p);
    path_len += (f.state.p_world_cam - prev_p).norm();
    prev_p = f.state.p_world_cam;
    vmax = std::max(vmax, f.state.v_world.norm());
    for (size_t w = 0; w < f.wires.size(); ++w) {
      const WireFrameStats& s = f.wires[w];
      if (s.visible_pixels == 0) continue;
      WireAgg& a = agg[w];
      a.wmin = std::min(a.wmin, s.min_width_px);
      a.wmax = std::max(a.wmax, s.max_width_px);
      ++a.frames_visible;
      if (a.first_visible_dist < 0) {
        // Horizontal distance from the camera to the nearest point of the wire.
        double d = 1e9;
        for (const auto& q : world->wires[w].gt.points)
          d = std::min(d, (q.head<2>() - f.state.p_world_cam.head<2>()).norm());
        a.first_visible_dist = d;
      }
    }
    if (sheet && sheet_n > 0 &&
        (i * (sheet_n - 1)) / std::max(1, frames - 1) !=
            ((i - 1) * (sheet_n - 1)) / std::max(1, frames - 1)) {
      thumbs.push_back(f.image.clone());
      labels.push_back(fmt("t=%.1fs", f.t) + " #" + std::to_string(i));
    } else if (sheet && i == 0) {
      thumbs.push_back(f.image.clone());
      labels.push_back("t=0.0s #0");
    }
    if (!quiet && (i % 30 == 0 || i == frames - 1))
      std::fprintf(stderr, "\rsynth_walk: frame %d/%d", i + 1, frames);
  }
  if (!quiet) std::fprintf(stderr, "\n");
  try {
    if (bag) bag->close();
    if (euroc) euroc->close();
  } catch (const std::exception& e) {
    die(e.what());
  }
  if (!writeTum(out + "/groundtruth.tum", gt)) die("cannot write " + out + "/groundtruth.tum");
  if (sheet && !thumbs.empty()) {
    const cv::Mat s = contactSheet(thumbs, labels, 4);
    if (!cv::imwrite(out + "/contact_sheet.png", s)) die("cannot write contact sheet");
  }
  const double total_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_all).count();

  // ------------------------------------------------------------------ summary
  std::ostringstream os;
  os << "synth_walk: scene " << cfg.name << " (" << cfg.world.environment << ") seed " << cfg.seed
     << ": " << frames << " frames " << cfg.camera.width << "x" << cfg.camera.height << " @"
     << cfg.camera.fps << " Hz, " << fmt("%.1f", end_t) << " s, path " << fmt("%.1f", path_len)
     << " m (max " << fmt("%.2f", vmax) << " m/s), camera " << fmt("%.2f", cfg.camera.height_m)
     << " m pitch " << fmt("%.1f", cfg.camera.pitch_deg) << " deg, exposure "
     << fmt("%.1f", cfg.camera.exposure_ms) << " ms; render "
     << fmt("%.1f", frames / std::max(render_s, 1e-9)) << " frames/s wall-clock, "
     << fmt("%.1f", frames / std::max(render_cpu_s, 1e-9)) << " frames per CPU-second (" << threads
     << " thread" << (threads > 1 ? "s" : "") << "), total " << fmt("%.1f", total_s)
     << " s incl. output. Wires: " << world->wires.size();
  for (size_t w = 0; w < world->wires.size(); ++w) {
    const WireGroundTruth& g = world->wires[w].gt;
    os << (w == 0 ? ": " : "; ") << "#" << g.id << " " << g.level << (g.hazard ? " HAZARD" : "")
       << " d=" << fmt("%.1f", g.diameter_m * 1000) << " mm "
       << (world->wires[w].albedo > 0.4f ? "light" : "dark") << " contact "
       << (g.contact_time_s ? fmt("%.2f s", *g.contact_time_s) : std::string("none"));
    if (agg[w].frames_visible > 0)
      os << " width " << fmt("%.2f", agg[w].wmin) << "-" << fmt("%.2f", agg[w].wmax)
         << " px, first seen at " << fmt("%.1f", agg[w].first_visible_dist) << " m";
    else
      os << " never visible";
  }
  os << ". Output: " << out;
  std::fprintf(stderr, "%s\n", os.str().c_str());
  return 0;
}
