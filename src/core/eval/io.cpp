#include "thin_wire_vo/core/eval/io.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace twv {
namespace eval {

namespace {

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  std::stringstream ss(line);
  while (std::getline(ss, cur, ',')) out.push_back(trim(cur));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

// Strict number parse; accepts inf/nan spellings (time_to_contact may be +inf).
bool parseDouble(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end && *end == '\0';
}

bool fail(std::string* error, const std::string& msg) {
  if (error) *error = msg;
  return false;
}

std::string where(const std::string& path, int line) { return path + ":" + std::to_string(line); }

}  // namespace

bool fileExists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

bool dirExists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

bool readTum(const std::string& path, Trajectory* out, std::string* error) {
  std::ifstream f(path);
  if (!f) return fail(error, "cannot open " + path);
  out->clear();
  std::string line;
  int n = 0;
  while (std::getline(f, line)) {
    ++n;
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ss(line);
    double v[8];
    for (double& x : v)
      if (!(ss >> x)) return fail(error, where(path, n) + ": expected 't tx ty tz qx qy qz qw'");
    for (double x : v)
      if (!std::isfinite(x)) return fail(error, where(path, n) + ": non-finite value");
    StampedPose p;
    p.t = v[0];
    p.p = Eigen::Vector3d(v[1], v[2], v[3]);
    p.q = Eigen::Quaterniond(v[7], v[4], v[5], v[6]);
    const double qn = p.q.norm();
    if (std::abs(qn - 1.0) > 0.1) return fail(error, where(path, n) + ": quaternion not unit");
    p.q.normalize();
    out->push_back(p);
  }
  std::stable_sort(out->begin(), out->end(),
                   [](const StampedPose& a, const StampedPose& b) { return a.t < b.t; });
  return true;
}

bool readAlertsCsv(const std::string& path, std::vector<AlertRow>* out, std::string* error) {
  std::ifstream f(path);
  if (!f) return fail(error, "cannot open " + path);
  out->clear();
  std::string line;
  int n = 0;
  std::vector<std::string> header;
  while (std::getline(f, line)) {
    ++n;
    if (trim(line).empty()) continue;
    header = splitCsv(trim(line));
    break;
  }
  if (header.empty()) return fail(error, path + ": empty file (expected a header line)");
  if (!header[0].empty() && header[0][0] == '#') header[0] = trim(header[0].substr(1));
  auto col = [&header](const char* name) {
    auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1 : static_cast<int>(it - header.begin());
  };
  const int ct = col("t"), cid = col("id"), clev = col("level"), cd = col("distance");
  if (ct < 0 || cid < 0 || clev < 0 || cd < 0)
    return fail(error, path + ": header must name t,id,level,distance (got '" + line + "')");
  const int cb = col("bearing"), ch = col("height"), cttc = col("time_to_contact"),
            cc = col("confidence");
  while (std::getline(f, line)) {
    ++n;
    if (trim(line).empty() || trim(line)[0] == '#') continue;
    const auto cells = splitCsv(trim(line));
    if (cells.size() < header.size())
      return fail(error, where(path, n) + ": " + std::to_string(cells.size()) +
                             " columns, header has " + std::to_string(header.size()));
    auto num = [&](int c, double* v) { return c < 0 || parseDouble(cells[c], v); };
    AlertRow a;
    double id = 0, level = 0;
    if (!num(ct, &a.t) || !num(cid, &id) || !num(clev, &level) || !num(cd, &a.distance_m) ||
        !num(cb, &a.bearing_rad) || !num(ch, &a.height_m) || !num(cttc, &a.time_to_contact_s) ||
        !num(cc, &a.confidence))
      return fail(error, where(path, n) + ": not a number");
    if (!std::isfinite(a.t) || id < 0 || id != std::floor(id))
      return fail(error, where(path, n) + ": bad t or id");
    a.id = static_cast<uint32_t>(id);
    a.level = static_cast<int>(level);
    out->push_back(a);
  }
  return true;
}

int TimingTable::column(const std::string& name) const {
  auto it = std::find(columns.begin(), columns.end(), name);
  return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
}

std::vector<double> TimingTable::values(int col) const {
  std::vector<double> v;
  if (col < 0) return v;
  for (const auto& r : rows)
    if (col < static_cast<int>(r.size()) && std::isfinite(r[col])) v.push_back(r[col]);
  return v;
}

bool readTimingCsv(const std::string& path, TimingTable* out, std::string* error) {
  std::ifstream f(path);
  if (!f) return fail(error, "cannot open " + path);
  *out = TimingTable();
  std::string line;
  int n = 0;
  while (std::getline(f, line)) {
    ++n;
    if (trim(line).empty()) continue;
    out->columns = splitCsv(trim(line));
    break;
  }
  if (out->columns.empty()) return fail(error, path + ": empty file (expected a header line)");
  if (!out->columns[0].empty() && out->columns[0][0] == '#')
    out->columns[0] = trim(out->columns[0].substr(1));
  while (std::getline(f, line)) {
    ++n;
    if (trim(line).empty() || trim(line)[0] == '#') continue;
    const auto cells = splitCsv(trim(line));
    if (cells.size() != out->columns.size())
      return fail(error, where(path, n) + ": " + std::to_string(cells.size()) +
                             " columns, header has " + std::to_string(out->columns.size()));
    std::vector<double> row(cells.size(), kNaN);
    for (size_t c = 0; c < cells.size(); ++c)
      if (!cells[c].empty() && !parseDouble(cells[c], &row[c]))
        return fail(error, where(path, n) + ": '" + cells[c] + "' is not a number");
    out->rows.push_back(std::move(row));
  }
  return true;
}

bool readEurocStamps(const std::string& path, std::vector<double>* stamps_s, std::string* error) {
  std::ifstream f(path);
  if (!f) return fail(error, "cannot open " + path);
  stamps_s->clear();
  std::string line;
  int n = 0;
  while (std::getline(f, line)) {
    ++n;
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    const auto cells = splitCsv(line);
    char* end = nullptr;
    const long long ns = std::strtoll(cells[0].c_str(), &end, 10);
    if (cells[0].empty() || !end || *end != '\0')
      return fail(error, where(path, n) + ": expected '<timestamp ns>,...'");
    stamps_s->push_back(ns * 1e-9);
  }
  std::sort(stamps_s->begin(), stamps_s->end());
  return true;
}

}  // namespace eval
}  // namespace twv
