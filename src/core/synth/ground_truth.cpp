#include "thin_wire_vo/core/synth/ground_truth.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace twv::synth {
namespace {

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

std::string stripComment(const std::string& s) {
  const size_t h = s.find('#');
  return h == std::string::npos ? s : s.substr(0, h);
}

bool parseDouble(const std::string& s, double* v) {
  const std::string t = trim(s);
  if (t.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(t.c_str(), &end);
  return end && *end == '\0' && std::isfinite(*v);
}

// Parses "[[x, y, z], [x, y, z], ...]".
bool parsePoints(const std::string& s, std::vector<Eigen::Vector3d>* pts) {
  pts->clear();
  int depth = 0;
  std::string num;
  std::vector<double> cur;
  auto flush = [&]() -> bool {
    const std::string t = trim(num);
    num.clear();
    if (t.empty()) return true;
    double v;
    if (!parseDouble(t, &v)) return false;
    cur.push_back(v);
    return true;
  };
  bool closed = false;
  for (char c : s) {
    if (closed) {
      if (!std::isspace(static_cast<unsigned char>(c))) return false;
      continue;
    }
    if (c == '[') {
      if (++depth > 2) return false;
      cur.clear();
    } else if (c == ']') {
      if (!flush()) return false;
      if (depth == 2) {
        if (cur.size() != 3) return false;
        pts->emplace_back(cur[0], cur[1], cur[2]);
      } else if (depth == 1) {
        closed = true;
      } else {
        return false;
      }
      --depth;
    } else if (c == ',') {
      if (depth == 2 && !flush()) return false;
    } else if (depth == 2) {
      num.push_back(c);
    } else if (!std::isspace(static_cast<unsigned char>(c))) {
      return false;
    }
  }
  return closed;
}

int bracketBalance(const std::string& s) {
  int b = 0;
  for (char c : s) b += (c == '[') - (c == ']');
  return b;
}

}  // namespace

bool writeWiresYaml(const std::string& path, const std::vector<WireGroundTruth>& wires) {
  std::ofstream f(path);
  if (!f) return false;
  if (wires.empty()) {
    f << "wires: []\n";
    return static_cast<bool>(f);
  }
  f << "wires:\n";
  char buf[128];
  for (const WireGroundTruth& w : wires) {
    f << "  - id: " << w.id << "\n";
    std::snprintf(buf, sizeof(buf), "    diameter_m: %.4f\n", w.diameter_m);
    f << buf;
    f << "    hazard: " << (w.hazard ? "true" : "false") << "\n";
    f << "    level: " << w.level << "\n";
    f << "    points: [";
    for (size_t i = 0; i < w.points.size(); ++i) {
      std::snprintf(buf, sizeof(buf), "%s[%.4f, %.4f, %.4f]", i ? ", " : "", w.points[i].x(),
                    w.points[i].y(), w.points[i].z());
      f << buf;
    }
    f << "]\n";
    if (w.contact_time_s) {
      std::snprintf(buf, sizeof(buf), "    contact_time_s: %.4f\n", *w.contact_time_s);
      f << buf;
    } else {
      f << "    contact_time_s: null\n";
    }
  }
  return static_cast<bool>(f);
}

bool readWiresYaml(const std::string& path, std::vector<WireGroundTruth>* wires,
                   std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = path + ": " + why;
    return false;
  };
  std::ifstream f(path);
  if (!f) return fail("cannot open");
  wires->clear();
  std::string line;
  bool seen_root = false;
  int lineno = 0;
  WireGroundTruth* cur = nullptr;
  std::vector<bool> has_points;
  while (std::getline(f, line)) {
    ++lineno;
    std::string t = trim(stripComment(line));
    if (t.empty()) continue;
    if (!seen_root) {
      if (t == "wires: []") return true;
      if (t != "wires:") return fail("expected 'wires:' at line " + std::to_string(lineno));
      seen_root = true;
      continue;
    }
    if (t.rfind("- ", 0) == 0 || t == "-") {
      wires->emplace_back();
      has_points.push_back(false);
      cur = &wires->back();
      t = trim(t.substr(1));
      if (t.empty()) continue;
    }
    if (!cur) return fail("entry outside a list item at line " + std::to_string(lineno));
    const size_t colon = t.find(':');
    if (colon == std::string::npos)
      return fail("expected 'key: value' at line " + std::to_string(lineno));
    const std::string key = trim(t.substr(0, colon));
    std::string value = trim(t.substr(colon + 1));
    const std::string where = " at line " + std::to_string(lineno);
    if (key == "points") {
      // Flow sequences may continue over several lines.
      while (bracketBalance(value) > 0 && std::getline(f, line)) {
        ++lineno;
        value += " " + trim(stripComment(line));
      }
      if (!parsePoints(value, &cur->points)) return fail("malformed points" + where);
      has_points.back() = true;
    } else if (key == "id") {
      double v;
      if (!parseDouble(value, &v) || v != std::floor(v)) return fail("bad id" + where);
      cur->id = static_cast<int>(v);
    } else if (key == "diameter_m") {
      if (!parseDouble(value, &cur->diameter_m) || cur->diameter_m <= 0)
        return fail("bad diameter_m" + where);
    } else if (key == "hazard") {
      if (value == "true")
        cur->hazard = true;
      else if (value == "false")
        cur->hazard = false;
      else
        return fail("bad hazard" + where);
    } else if (key == "level") {
      if (value != "head" && value != "torso" && value != "overhead" && value != "low" &&
          value != "side")
        return fail("bad level '" + value + "'" + where);
      cur->level = value;
    } else if (key == "contact_time_s") {
      if (value == "null" || value == "~" || value.empty()) {
        cur->contact_time_s.reset();
      } else {
        double v;
        if (!parseDouble(value, &v)) return fail("bad contact_time_s" + where);
        cur->contact_time_s = v;
      }
    }  // unknown keys are ignored (forward compatible)
  }
  if (!seen_root) return fail("no 'wires:' key");
  for (size_t i = 0; i < wires->size(); ++i)
    if (!has_points[i] || (*wires)[i].points.size() < 2)
      return fail("wire " + std::to_string(i) + " has fewer than 2 points");
  return true;
}

bool writeTum(const std::string& path, const std::vector<TumPose>& poses) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return false;
  std::fprintf(f, "# timestamp tx ty tz qx qy qz qw\n");
  for (const TumPose& p : poses) {
    Eigen::Quaterniond q = p.q.normalized();
    if (q.w() < 0) q.coeffs() *= -1;
    std::fprintf(f, "%.9f %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n", p.t, p.p.x(), p.p.y(), p.p.z(),
                 q.x(), q.y(), q.z(), q.w());
  }
  return std::fclose(f) == 0;
}

bool readTum(const std::string& path, std::vector<TumPose>* poses, std::string* error) {
  std::ifstream f(path);
  if (!f) {
    if (error) *error = path + ": cannot open";
    return false;
  }
  poses->clear();
  std::string line;
  int lineno = 0;
  while (std::getline(f, line)) {
    ++lineno;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    std::istringstream is(t);
    double v[8];
    for (double& x : v)
      if (!(is >> x) || !std::isfinite(x)) {
        if (error) *error = path + ": malformed line " + std::to_string(lineno);
        return false;
      }
    TumPose p;
    p.t = v[0];
    p.p = {v[1], v[2], v[3]};
    p.q = Eigen::Quaterniond(v[7], v[4], v[5], v[6]);
    if (p.q.norm() < 1e-6) {
      if (error) *error = path + ": zero quaternion at line " + std::to_string(lineno);
      return false;
    }
    p.q.normalize();
    poses->push_back(p);
  }
  if (poses->empty()) {
    if (error) *error = path + ": no poses";
    return false;
  }
  return true;
}

bool interpolatePose(const std::vector<TumPose>& poses, double t, TumPose* out, double tol) {
  if (poses.empty() || t < poses.front().t - tol || t > poses.back().t + tol) return false;
  auto it = std::lower_bound(poses.begin(), poses.end(), t,
                             [](const TumPose& p, double v) { return p.t < v; });
  if (it == poses.begin()) {
    *out = poses.front();
    return true;
  }
  if (it == poses.end()) {
    *out = poses.back();
    return true;
  }
  const TumPose& b = *it;
  const TumPose& a = *(it - 1);
  const double u = b.t > a.t ? (t - a.t) / (b.t - a.t) : 0.0;
  out->t = t;
  out->p = (1 - u) * a.p + u * b.p;
  out->q = a.q.slerp(u, b.q);
  return true;
}

}  // namespace twv::synth
