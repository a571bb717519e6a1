// evaluate: scores a process_dataset output folder against ground truth (trajectory and
// wires). Metric definitions: docs/metrics.md.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "evaluate/loaders.h"
#include "thin_wire_vo/core/eval/evaluation.h"
#include "thin_wire_vo/core/eval/plots.h"

namespace {

const char* kUsage =
    "usage: evaluate --groundtruth DIR|FILE.tum --run OUT [--json FILE] [--plots PNG_DIR]\n"
    "                [--gt-body-to-cam SENSOR_YAML] [--set NAME=VALUE]... [--quiet]\n"
    "  --groundtruth  folder with groundtruth.tum [+ wires.yaml, mav0/cam0/data.csv], or a .tum\n"
    "  --run          folder with trajectory.tum [+ alerts.csv, timing.csv, summary.json]\n"
    "  --json         output JSON (default OUT/eval.json)\n"
    "  --plots        folder for topview.png and alert_timeline.png\n"
    "  --gt-body-to-cam  EuRoC sensor.yaml whose T_BS turns body (IMU) ground truth into\n"
    "                 camera poses (EuRoC groundtruth is of the body; synth_walk's is of the "
    "camera)\n"
    "  --set          override a scoring parameter (see --list-params)\n"
    "  --list-params  print the scoring parameters and their defaults\n"
    "  --quiet        no table on stdout\n"
    "Prints a metric table; exits 0 on success, 2 on bad input.\n";

int die(const std::string& msg) {
  std::cerr << "evaluate: " << msg << "\n";
  return 2;
}

struct SetVisitor {
  std::string name;
  double value = 0;
  bool found = false;
  void operator()(const char* n, double& f, const char*) {
    if (name == n) {
      f = value;
      found = true;
    }
  }
};

struct ListVisitor {
  void operator()(const char* n, double& f, const char* doc) {
    std::printf("  %-30s %10g  %s\n", n, f, doc);
  }
};

}  // namespace

int main(int argc, char** argv) {
  using namespace twv::eval;
  std::string gt_path, run_dir, json_path, plots_dir, tbs_path;
  bool quiet = false;
  EvalParams params;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](std::string* out) {
      if (i + 1 >= argc) return false;
      *out = argv[++i];
      return true;
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return 0;
    } else if (a == "--list-params") {
      ListVisitor v;
      params.visit(v);
      return 0;
    } else if (a == "--groundtruth") {
      if (!value(&gt_path)) return die("--groundtruth needs a value");
    } else if (a == "--run") {
      if (!value(&run_dir)) return die("--run needs a value");
    } else if (a == "--json") {
      if (!value(&json_path)) return die("--json needs a value");
    } else if (a == "--plots") {
      if (!value(&plots_dir)) return die("--plots needs a value");
    } else if (a == "--gt-body-to-cam") {
      if (!value(&tbs_path)) return die("--gt-body-to-cam needs a value");
    } else if (a == "--set") {
      std::string kv;
      if (!value(&kv)) return die("--set needs NAME=VALUE");
      const size_t eq = kv.find('=');
      SetVisitor v;
      v.name = kv.substr(0, eq);
      char* end = nullptr;
      if (eq == std::string::npos) return die("--set needs NAME=VALUE, got '" + kv + "'");
      v.value = std::strtod(kv.c_str() + eq + 1, &end);
      if (!end || *end != '\0' || eq + 1 == kv.size()) return die("--set " + kv + ": not a number");
      params.visit(v);
      if (!v.found) return die("--set: unknown parameter '" + v.name + "' (see --list-params)");
    } else if (a == "--quiet") {
      quiet = true;
    } else {
      return die("unknown argument '" + a + "' (see --help)");
    }
  }
  if (gt_path.empty() || run_dir.empty())
    return die("--groundtruth and --run are required (see --help)");
  if (json_path.empty()) json_path = run_dir + "/eval.json";

  try {
    EvalInput in;
    std::string err;
    std::vector<std::string> load_notes;
    if (!loadGroundTruth(gt_path, &in, &err)) return die(err);
    if (!tbs_path.empty()) {
      Eigen::Isometry3d T_body_cam;
      if (!loadEurocTBS(tbs_path, &T_body_cam, &err)) return die(err);
      applyBodyToCamera(T_body_cam, &in.gt);
      load_notes.push_back("ground truth moved from the body to the camera with T_BS of " +
                           tbs_path);
    }
    if (!loadRun(run_dir, &in, &load_notes, &err)) return die(err);

    EvalReport rep = evaluateRun(in, params);
    rep.notes.insert(rep.notes.begin(), load_notes.begin(), load_notes.end());

    std::ofstream jf(json_path);
    if (!jf) return die("cannot write " + json_path);
    jf << reportToJson(rep);
    jf.close();
    if (!jf) return die("cannot write " + json_path);

    if (!plots_dir.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(plots_dir, ec);
      if (ec) return die("cannot create " + plots_dir + ": " + ec.message());
      const std::string top = plots_dir + "/topview.png", tl = plots_dir + "/alert_timeline.png";
      if (!cv::imwrite(top, plotTopView(in, rep))) return die("cannot write " + top);
      if (!cv::imwrite(tl, plotAlertTimeline(in, rep, params.wire)))
        return die("cannot write " + tl);
    }
    if (!quiet) {
      std::cout << reportToTable(rep);
      std::cout << "wrote " << json_path << (plots_dir.empty() ? "" : ", plots in " + plots_dir)
                << "\n";
    }
  } catch (const std::exception& e) {
    return die(std::string("unexpected error: ") + e.what());
  }
  return 0;
}
