#include "loaders.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace twv {
namespace eval {

namespace {

bool fail(std::string* error, const std::string& msg) {
  if (error) *error = msg;
  return false;
}

std::string dirOf(const std::string& path) {
  const size_t s = path.find_last_of('/');
  return s == std::string::npos ? "." : path.substr(0, s);
}

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

bool loadEurocTBS(const std::string& path, Eigen::Isometry3d* T, std::string* error) {
  std::ifstream f(path);
  if (!f) return fail(error, "cannot open " + path);
  std::stringstream text;
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("%YAML", 0) != 0) text << line << "\n";
  try {
    const YAML::Node n = YAML::Load(text.str())["T_BS"]["data"];
    if (!n || !n.IsSequence() || n.size() != 16)
      return fail(error, path + ": T_BS/data must have 16 numbers");
    Eigen::Matrix4d M;
    for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = n[i].as<double>();
    const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
    if (!M.allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-3 ||
        R.determinant() < 0)
      return fail(error, path + ": T_BS is not a rigid transform");
    T->setIdentity();
    T->linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
    T->translation() = M.topRightCorner<3, 1>();
  } catch (const std::exception& e) {
    return fail(error, path + ": unreadable (" + std::string(e.what()) + ")");
  }
  return true;
}

void applyBodyToCamera(const Eigen::Isometry3d& T_body_cam, Trajectory* gt) {
  for (auto& p : *gt) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = p.q.toRotationMatrix();
    T.translation() = p.p;
    const Eigen::Isometry3d T_world_cam = T * T_body_cam;
    p.p = T_world_cam.translation();
    p.q = Eigen::Quaterniond(T_world_cam.linear()).normalized();
  }
}

bool loadWiresYaml(const std::string& path, std::vector<GtWire>* wires, std::string* error) {
  wires->clear();
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const std::exception& e) {
    return fail(error, path + ": unreadable YAML (" + std::string(e.what()) + ")");
  }
  const YAML::Node list = root["wires"];
  if (!list || list.IsNull()) return true;  // a scene without wires
  if (!list.IsSequence()) return fail(error, path + ": 'wires' must be a list");
  int k = 0;
  for (const YAML::Node& n : list) {
    const std::string where = path + ": wire #" + std::to_string(k++);
    try {
      GtWire w;
      w.id = n["id"].as<int>();
      w.diameter_m = n["diameter_m"] ? n["diameter_m"].as<double>() : kNaN;
      w.hazard = n["hazard"].as<bool>();
      const std::string level = n["level"].as<std::string>();
      w.level = parseWireLevel(level);
      if (w.level == WireLevel::kUnknown)
        return fail(error, where + ": unknown level '" + level + "'");
      const YAML::Node ct = n["contact_time_s"];
      w.contact_time_s = (!ct || ct.IsNull()) ? kNaN : ct.as<double>();
      const YAML::Node pts = n["points"];
      if (!pts || !pts.IsSequence())
        return fail(error, where + ": 'points' must be a list of [x, y, z]");
      for (const YAML::Node& p : pts) {
        if (!p.IsSequence() || p.size() != 3)
          return fail(error, where + ": a point is not [x, y, z]");
        const Eigen::Vector3d q(p[0].as<double>(), p[1].as<double>(), p[2].as<double>());
        if (!q.allFinite()) return fail(error, where + ": non-finite point");
        w.points_world.push_back(q);
      }
      if (w.points_world.size() < 2) return fail(error, where + ": fewer than 2 points");
      wires->push_back(std::move(w));
    } catch (const YAML::Exception& e) {
      return fail(error, where + ": missing or malformed field (" + std::string(e.what()) + ")");
    }
  }
  return true;
}

bool loadGroundTruth(const std::string& path, EvalInput* in, std::string* error) {
  std::string dir, tum;
  if (dirExists(path)) {
    dir = path;
    tum = dir + "/groundtruth.tum";
    if (!fileExists(tum)) return fail(error, "no groundtruth.tum in " + dir);
  } else if (fileExists(path) && endsWith(path, ".tum")) {
    tum = path;
    dir = dirOf(path);
  } else {
    return fail(error, "ground truth not found: " + path + " (expected a folder or a .tum file)");
  }
  if (!readTum(tum, &in->gt, error)) return false;
  if (in->gt.empty()) return fail(error, tum + ": no poses");
  const std::string frames = dir + "/mav0/cam0/data.csv";
  if (fileExists(frames) && !readEurocStamps(frames, &in->gt_frame_stamps, error)) return false;
  const std::string wires = dir + "/wires.yaml";
  in->have_wires = fileExists(wires);
  if (in->have_wires && !loadWiresYaml(wires, &in->wires, error)) return false;
  return true;
}

bool loadRun(const std::string& dir, EvalInput* in, std::vector<std::string>* notes,
             std::string* error) {
  if (!dirExists(dir)) return fail(error, "run folder not found: " + dir);
  const std::string traj = dir + "/trajectory.tum";
  if (!fileExists(traj)) return fail(error, "no trajectory.tum in " + dir);
  if (!readTum(traj, &in->est, error)) return false;
  const std::string alerts = dir + "/alerts.csv";
  in->have_alerts = fileExists(alerts);
  if (in->have_alerts) {
    if (!readAlertsCsv(alerts, &in->alerts, error)) return false;
  } else {
    notes->push_back("no alerts.csv in the run: scored as a run without alerts");
  }
  const std::string timing = dir + "/timing.csv";
  in->have_timing = fileExists(timing);
  if (in->have_timing && !readTimingCsv(timing, &in->timing, error)) return false;
  const std::string summary = dir + "/summary.json";
  if (fileExists(summary)) {
    try {
      const YAML::Node s = YAML::LoadFile(summary);  // JSON is read as YAML flow style
      if (s.IsMap()) {
        if (s["frames_total"] && s["frames_total"].IsScalar())
          in->frames_total = s["frames_total"].as<int>();
        if (s["frames_tracked"] && s["frames_tracked"].IsScalar())
          in->frames_tracked = s["frames_tracked"].as<int>();
      }
    } catch (const std::exception& e) {
      return fail(error, summary + ": unreadable (" + std::string(e.what()) + ")");
    }
  }
  return true;
}

}  // namespace eval
}  // namespace twv
