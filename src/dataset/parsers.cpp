#include "thin_wire_vo/dataset/parsers.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numeric>
#include <sstream>

namespace twv {
namespace {

constexpr double kStandardGravity = 9.80665;  // m/s^2, for accelerometers logging in g
constexpr size_t kMaxYamlBytes = 1 << 20;     // calibration files are a few kB

std::string trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Splits text into lines (\n, \r\n or \r), keeping empty ones so line numbers stay right.
std::vector<std::string> splitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::string cur;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n' || c == '\r') {
      lines.push_back(cur);
      cur.clear();
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
    } else {
      cur.push_back(c);
    }
  }
  if (!cur.empty()) lines.push_back(cur);
  return lines;
}

// Splits a row; sep ' ' means runs of blanks/tabs.
std::vector<std::string> splitFields(const std::string& line, char sep) {
  std::vector<std::string> f;
  if (sep == ' ') {
    std::istringstream is(line);
    std::string tok;
    while (is >> tok) f.push_back(tok);
    return f;
  }
  std::string cur;
  for (char c : line) {
    if (c == sep) {
      f.push_back(trim(cur));
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  f.push_back(trim(cur));
  return f;
}

bool isBlankOrComment(const std::string& line) {
  const std::string t = trim(line);
  return t.empty() || t[0] == '#';
}

// yaml-cpp rejects OpenCV's `%YAML:1.0` directive: drop directive lines. Also bounds the
// input and the flow-collection nesting, which yaml-cpp parses recursively.
bool prepareYaml(const std::string& text, YAML::Node* root, std::string* error) {
  if (text.size() > kMaxYamlBytes) {
    *error = "YAML file larger than 1 MiB";
    return false;
  }
  std::string cleaned;
  cleaned.reserve(text.size());
  for (const std::string& line : splitLines(text)) {
    if (!line.empty() && line[0] == '%') continue;
    cleaned += line;
    cleaned += '\n';
  }
  int depth = 0, max_depth = 0;
  for (char c : cleaned) {
    if (c == '[' || c == '{') max_depth = std::max(max_depth, ++depth);
    if (c == ']' || c == '}') --depth;
  }
  if (max_depth > 32) {
    *error = "YAML nested too deeply";
    return false;
  }
  try {
    *root = YAML::Load(cleaned);
  } catch (const std::exception& e) {
    *error = std::string("YAML syntax error: ") + e.what();
    for (char& c : *error)
      if (c == '\n' || c == '\r') c = ' ';
    return false;
  }
  return true;
}

YAML::Node child(const YAML::Node& n, const char* key);

bool scalarToDouble(const YAML::Node& n, double* v) {
  if (!n.IsScalar()) return false;
  long double x;
  bool frac;
  if (!parseNumber(n.Scalar(), &x, &frac)) return false;
  *v = static_cast<double>(x);
  return std::isfinite(*v);
}

// Numbers from a list, a list of lists (one level), or a map with `data:` (OpenCV/ROS).
bool readNumbers(const YAML::Node& n, std::vector<double>* out) {
  out->clear();
  if (!n.IsDefined() || n.IsNull()) return false;
  // (No Node assignment: in yaml-cpp it would overwrite the referenced node's content.)
  const YAML::Node seq = n.IsMap() ? child(n, "data") : n;
  if (!seq.IsDefined() || !seq.IsSequence()) return false;
  for (const YAML::Node& e : seq) {
    if (e.IsSequence()) {
      for (const YAML::Node& e2 : e) {
        double v;
        if (!scalarToDouble(e2, &v)) return false;
        out->push_back(v);
      }
    } else {
      double v;
      if (!scalarToDouble(e, &v)) return false;
      out->push_back(v);
    }
  }
  return true;
}

bool readInt(const YAML::Node& n, int* v) {
  double d;
  if (!scalarToDouble(n, &d) || d != std::floor(d) || d < 0 || d > 1e6) return false;
  *v = static_cast<int>(d);
  return true;
}

std::string readString(const YAML::Node& n) {
  if (n.IsDefined() && n.IsScalar()) return n.Scalar();
  return "";
}

// A missing key gives an Undefined node (yaml-cpp's own result for a missing key is an
// invalid node whose accessors throw). operator[] on a const node never inserts.
YAML::Node child(const YAML::Node& n, const char* key) {
  if (!n.IsDefined() || !n.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  const YAML::Node c = n[key];
  if (!c.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
  return c;
}

// Tokens of a column name: split at non-alphanumerics and lower->upper case changes.
std::vector<std::string> tokenize(const std::string& s) {
  std::vector<std::string> t;
  std::string cur;
  for (size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (!std::isalnum(c)) {
      if (!cur.empty()) t.push_back(lower(cur));
      cur.clear();
      continue;
    }
    if (!cur.empty() && std::isupper(c) && std::islower(static_cast<unsigned char>(cur.back()))) {
      t.push_back(lower(cur));
      cur.clear();
    }
    cur.push_back(static_cast<char>(c));
  }
  if (!cur.empty()) t.push_back(lower(cur));
  return t;
}

bool has(const std::vector<std::string>& toks, const std::string& t) {
  return std::find(toks.begin(), toks.end(), t) != toks.end();
}
bool anyContains(const std::vector<std::string>& toks, const std::string& sub) {
  for (const auto& t : toks)
    if (t.find(sub) != std::string::npos) return true;
  return false;
}

TimeUnit unitFromTokens(const std::vector<std::string>& toks) {
  for (const auto& t : toks) {
    if (t == "ns" || t == "nsec" || t == "nanoseconds" || t == "nanosec") return TimeUnit::kNs;
    if (t == "us" || t == "usec" || t == "microseconds") return TimeUnit::kUs;
    if (t == "ms" || t == "msec" || t == "milliseconds") return TimeUnit::kMs;
    if (t == "s" || t == "sec" || t == "secs" || t == "seconds") return TimeUnit::kS;
  }
  return TimeUnit::kAuto;
}

}  // namespace

void ParseReport::add(const std::string& where, int line, const std::string& msg) {
  if (issues.size() < kMaxIssues) issues.push_back(where + ":" + std::to_string(line) + ": " + msg);
}

long double rawToSeconds(long double raw, TimeUnit u) {
  switch (u) {
    case TimeUnit::kNs:
      return raw / 1e9L;
    case TimeUnit::kUs:
      return raw / 1e6L;
    case TimeUnit::kMs:
      return raw / 1e3L;
    default:
      return raw;
  }
}

double timeUnitToSeconds(TimeUnit u) {
  switch (u) {
    case TimeUnit::kNs:
      return 1e-9;
    case TimeUnit::kUs:
      return 1e-6;
    case TimeUnit::kMs:
      return 1e-3;
    default:
      return 1.0;
  }
}

const char* timeUnitName(TimeUnit u) {
  switch (u) {
    case TimeUnit::kNs:
      return "ns";
    case TimeUnit::kUs:
      return "us";
    case TimeUnit::kMs:
      return "ms";
    case TimeUnit::kS:
      return "s";
    default:
      return "auto";
  }
}

bool parseNumber(const std::string& text, long double* value, bool* had_fraction) {
  const std::string t = trim(text);
  if (t.empty() || t.size() > 64) return false;
  bool digit = false, frac = false;
  for (char c : t) {
    if (std::isdigit(static_cast<unsigned char>(c))) {
      digit = true;
    } else if (c == '.' || c == 'e' || c == 'E') {
      frac = true;
    } else if (c != '+' && c != '-') {
      return false;  // also rejects hex, inf, nan
    }
  }
  if (!digit) return false;
  char* end = nullptr;
  errno = 0;
  const long double v = std::strtold(t.c_str(), &end);
  if (end != t.c_str() + t.size() || errno == ERANGE || !std::isfinite(v)) return false;
  *value = v;
  if (had_fraction) *had_fraction = frac;
  return true;
}

TimeUnit resolveTimeUnit(const std::vector<long double>& raw, bool any_fraction, double min_dt_s,
                         double max_dt_s) {
  if (any_fraction) return TimeUnit::kS;
  std::vector<long double> dt;
  for (size_t i = 1; i < raw.size(); ++i)
    if (raw[i] > raw[i - 1]) dt.push_back(raw[i] - raw[i - 1]);
  const TimeUnit units[] = {TimeUnit::kNs, TimeUnit::kUs, TimeUnit::kMs, TimeUnit::kS};
  if (!dt.empty()) {
    std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
    const long double med = dt[dt.size() / 2];
    // Among the units with a plausible spacing prefer one that also puts the stamps in
    // 2001..2096 (epoch clocks); else the finest (clocks since boot).
    TimeUnit first = TimeUnit::kAuto;
    for (TimeUnit u : units) {
      const double s = static_cast<double>(rawToSeconds(med, u));
      if (s < min_dt_s || s > max_dt_s) continue;
      const double t = static_cast<double>(rawToSeconds(raw.front(), u));
      if (t >= 1e9 && t <= 4e9) return u;
      if (first == TimeUnit::kAuto) first = u;
    }
    if (first != TimeUnit::kAuto) return first;
  }
  // One sample or implausible spacing: judge by magnitude as if epoch-based (2001+).
  const long double v = raw.empty() ? 0 : std::fabs(raw.front());
  if (v > 1e17L) return TimeUnit::kNs;
  if (v > 1e14L) return TimeUnit::kUs;
  if (v > 1e11L) return TimeUnit::kMs;
  return TimeUnit::kS;
}

// ---------------------------------------------------------------------------------------
bool parseEurocImageCsv(const std::string& text, const std::string& where,
                        std::vector<EurocImageRow>* rows, ParseReport* report, std::string* error) {
  rows->clear();
  const std::vector<std::string> lines = splitLines(text);
  int64_t prev = std::numeric_limits<int64_t>::min();
  std::vector<EurocImageRow> all;
  for (size_t i = 0; i < lines.size(); ++i) {
    const int ln = static_cast<int>(i + 1);
    if (isBlankOrComment(lines[i])) continue;
    const std::vector<std::string> f = splitFields(lines[i], ',');
    long double ns;
    bool frac;
    if (f.size() < 2 || !parseNumber(f[0], &ns, &frac) || frac || ns < 0 || ns > 9.2e18L ||
        f[1].empty()) {
      ++report->bad_rows;
      report->add(where, ln, "unreadable row (expected `timestamp_ns,filename`)");
      continue;
    }
    EurocImageRow r;
    r.stamp_ns = static_cast<int64_t>(ns);
    r.filename = f[1];
    r.line = ln;
    if (r.stamp_ns < prev) {
      ++report->non_monotonic;
      report->add(where, ln, "timestamp earlier than the previous row");
    } else if (r.stamp_ns == prev) {
      ++report->duplicates;
      report->add(where, ln, "duplicated timestamp (row dropped)");
      continue;
    }
    prev = std::max(prev, r.stamp_ns);
    all.push_back(r);
  }
  std::stable_sort(all.begin(), all.end(), [](const EurocImageRow& a, const EurocImageRow& b) {
    return a.stamp_ns < b.stamp_ns;
  });
  for (const auto& r : all)
    if (rows->empty() || rows->back().stamp_ns != r.stamp_ns) rows->push_back(r);
  if (rows->empty()) {
    *error = where + ": no readable image rows";
    return false;
  }
  return true;
}

bool isometryFromRowMajor(const std::vector<double>& m, Eigen::Isometry3d* T, std::string* error) {
  if (m.size() != 16) {
    *error = "transform needs 16 numbers, got " + std::to_string(m.size());
    return false;
  }
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = m[4 * r + c];
  if (!M.allFinite() || std::fabs(M(3, 0)) > 1e-6 || std::fabs(M(3, 1)) > 1e-6 ||
      std::fabs(M(3, 2)) > 1e-6 || std::fabs(M(3, 3) - 1.0) > 1e-6) {
    *error = "transform bottom row is not [0 0 0 1]";
    return false;
  }
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 ||
      R.determinant() <= 0) {
    *error = "transform rotation is not a rotation matrix";
    return false;
  }
  T->setIdentity();
  T->linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  T->translation() = M.topRightCorner<3, 1>();
  return true;
}

bool parseEurocSensorYaml(const std::string& text, EurocSensor* s, std::string* error) {
  *s = EurocSensor();
  YAML::Node root;
  if (!prepareYaml(text, &root, error)) return false;
  if (!root.IsMap()) {
    *error = "sensor.yaml is not a YAML map";
    return false;
  }
  s->sensor_type = readString(child(root, "sensor_type"));
  std::vector<double> v;
  const YAML::Node tbs = child(root, "T_BS");
  if (tbs.IsDefined()) {
    if (!readNumbers(tbs, &v)) {
      *error = "T_BS: expected `data:` with 16 numbers";
      return false;
    }
    std::string e;
    if (!isometryFromRowMajor(v, &s->T_BS, &e)) {
      *error = "T_BS: " + e;
      return false;
    }
    s->has_T_BS = true;
  }
  double rate;
  if (scalarToDouble(child(root, "rate_hz"), &rate)) s->rate_hz = rate;

  const YAML::Node intr = child(root, "intrinsics");
  if (intr.IsDefined()) {
    const std::string model = readString(child(root, "camera_model"));
    if (!model.empty() && model != "pinhole") {
      *error = "camera_model '" + model + "' not supported (pinhole only)";
      return false;
    }
    if (!readNumbers(intr, &v) || v.size() != 4) {
      *error = "intrinsics: expected [fu, fv, cu, cv]";
      return false;
    }
    CameraModel& c = s->camera;
    c.fx = v[0];
    c.fy = v[1];
    c.cx = v[2];
    c.cy = v[3];
    if (!readNumbers(child(root, "resolution"), &v) || v.size() != 2 || v[0] < 1 || v[1] < 1 ||
        v[0] > 1e5 || v[1] > 1e5) {
      *error = "resolution: expected [width, height]";
      return false;
    }
    c.width = static_cast<int>(v[0]);
    c.height = static_cast<int>(v[1]);
    std::string model_d = readString(child(root, "distortion_model"));
    if (model_d.empty()) model_d = "radial-tangential";
    const YAML::Node dn = child(root, "distortion_coefficients");
    v.clear();
    if (dn.IsDefined() && !readNumbers(dn, &v)) {
      *error = "distortion_coefficients: expected a list of numbers";
      return false;
    }
    std::string e;
    if (!setDistortion(model_d, v, &c, &e)) {
      *error = e;
      return false;
    }
    if (!c.valid()) {
      *error = "camera intrinsics are not valid (focal lengths must be positive)";
      return false;
    }
    s->has_camera = true;
  }
  return true;
}

bool setDistortion(const std::string& model_in, const std::vector<double>& d, CameraModel* c,
                   std::string* error) {
  const std::string model = lower(trim(model_in));
  c->k1 = c->k2 = c->p1 = c->p2 = c->k3 = 0;
  const bool all_zero = std::all_of(d.begin(), d.end(), [](double x) { return x == 0.0; });
  if (model.empty() || model == "none") {
    if (!all_zero) {
      *error = "distortion coefficients given without a distortion model";
      return false;
    }
    return true;
  }
  if (model == "plumb_bob" || model == "radtan" || model == "radial-tangential" ||
      model == "radial_tangential" || model == "rational_polynomial") {
    if (d.empty()) return true;
    if (model == "rational_polynomial") {
      if (d.size() != 8 && d.size() != 14) {
        *error = "rational_polynomial needs 8 coefficients";
        return false;
      }
      for (size_t i = 5; i < d.size(); ++i)
        if (d[i] != 0.0) {
          *error = "rational_polynomial with non-zero k4..k6 is not supported (radtan only)";
          return false;
        }
    } else if (d.size() != 4 && d.size() != 5) {
      *error = "radtan distortion needs 4 or 5 coefficients, got " + std::to_string(d.size());
      return false;
    }
    c->k1 = d[0];
    c->k2 = d[1];
    c->p1 = d[2];
    c->p2 = d[3];
    if (d.size() >= 5) c->k3 = d[4];
    return true;
  }
  *error = "distortion model '" + model_in + "' not supported (radtan / plumb_bob only)";
  return false;
}

// ---------------------------------------------------------------------------------------
bool detectImuCsvLayout(const std::string& header_in, ImuCsvLayout* L, std::string* error) {
  *L = ImuCsvLayout();
  std::string header = trim(header_in);
  while (!header.empty() && header[0] == '#') header = trim(header.substr(1));
  const size_t n_comma = std::count(header.begin(), header.end(), ',');
  const size_t n_semi = std::count(header.begin(), header.end(), ';');
  const size_t n_tab = std::count(header.begin(), header.end(), '\t');
  if (n_comma >= n_semi && n_comma >= n_tab && n_comma > 0)
    L->separator = ',';
  else if (n_semi >= n_tab && n_semi > 0)
    L->separator = ';';
  else if (n_tab > 0)
    L->separator = '\t';
  else
    L->separator = ' ';
  const std::vector<std::string> cols = splitFields(header, L->separator);
  L->num_columns = cols.size();
  bool numeric_header = true;
  for (size_t i = 0; i < cols.size(); ++i) {
    std::string name = cols[i], unit;
    long double dummy;
    if (!parseNumber(name, &dummy, nullptr)) numeric_header = false;
    // Units in brackets: "w_RS_S_x [rad s^-1]", "acc_x(g)".
    const size_t b = name.find_first_of("[(");
    if (b != std::string::npos) {
      unit = name.substr(b);
      name = name.substr(0, b);
    }
    const std::vector<std::string> nt = tokenize(name);
    const std::vector<std::string> ut = tokenize(unit);
    std::vector<std::string> all = nt;
    all.insert(all.end(), ut.begin(), ut.end());
    if (nt.empty()) continue;

    const bool is_time = anyContains(nt, "time") || anyContains(nt, "stamp") ||
                         (nt.size() <= 2 && (nt[0] == "t" || nt[0] == "ts"));
    if (is_time) {
      if (L->time_col < 0) {
        L->time_col = static_cast<int>(i);
        L->time_unit = unitFromTokens(all);
        // "timestampns" / "times" style glued suffixes.
        if (L->time_unit == TimeUnit::kAuto && nt.size() == 1) {
          const std::string& t = nt[0];
          auto ends = [&](const char* suf) {
            const std::string s(suf);
            return t.size() > s.size() && t.compare(t.size() - s.size(), s.size(), s) == 0;
          };
          if (ends("ns"))
            L->time_unit = TimeUnit::kNs;
          else if (ends("us"))
            L->time_unit = TimeUnit::kUs;
          else if (ends("ms"))
            L->time_unit = TimeUnit::kMs;
        }
      }
      continue;
    }
    int axis = -1;
    int kind = 0;  // 1 gyro, 2 accel
    for (const auto& t : nt) {
      if (t == "x" || t == "y" || t == "z") axis = t[0] - 'x';
    }
    const std::string& first = nt[0];
    if (axis < 0 && nt.size() >= 1) {
      // Glued forms: wx, ax, gx, gyrox, accx, accelx.
      const std::string& t = nt.back();
      const char last = t.back();
      if ((last == 'x' || last == 'y' || last == 'z') && t.size() >= 2) {
        const std::string stem = t.substr(0, t.size() - 1);
        if (stem == "w" || stem == "g" || stem == "gyro" || stem == "gyr" || stem == "omega") {
          axis = last - 'x';
          kind = 1;
        } else if (stem == "a" || stem == "acc" || stem == "accel" || stem == "acceleration") {
          axis = last - 'x';
          kind = 2;
        }
      }
    }
    if (axis < 0) continue;
    if (kind == 0) {
      if (anyContains(nt, "gyr") || anyContains(nt, "angular") || anyContains(nt, "omega") ||
          first == "w" || first == "g")
        kind = 1;
      else if (anyContains(nt, "acc") || first == "a")
        kind = 2;
    }
    if (kind == 1 && L->gyro_col[axis] < 0) {
      L->gyro_col[axis] = static_cast<int>(i);
      if (anyContains(all, "deg") || has(all, "dps")) L->gyro_to_radps = M_PI / 180.0;
    } else if (kind == 2 && L->accel_col[axis] < 0) {
      L->accel_col[axis] = static_cast<int>(i);
      if (has(ut, "g") || (nt.size() > 1 && nt.back() == "g")) L->accel_to_mps2 = kStandardGravity;
    }
  }
  if (numeric_header) {
    *error = "IMU CSV has no header line naming its columns";
    return false;
  }
  std::string missing;
  if (L->time_col < 0) missing += " timestamp";
  const char* ax = "xyz";
  for (int a = 0; a < 3; ++a)
    if (L->gyro_col[a] < 0) missing += std::string(" gyro_") + ax[a];
  for (int a = 0; a < 3; ++a)
    if (L->accel_col[a] < 0) missing += std::string(" accel_") + ax[a];
  if (!missing.empty()) {
    *error = "IMU CSV header lacks columns:" + missing + " (header: '" +
             trim(header_in).substr(0, 120) + "')";
    return false;
  }
  return true;
}

bool parseImuCsv(const std::string& text, const std::string& where, std::vector<ImuSample>* out,
                 ParseReport* report, ImuCsvLayout* layout_out, std::string* error) {
  out->clear();
  const std::vector<std::string> lines = splitLines(text);
  size_t i = 0;
  while (i < lines.size() && trim(lines[i]).empty()) ++i;
  if (i == lines.size()) {
    *error = where + ": empty IMU CSV";
    return false;
  }
  ImuCsvLayout L;
  std::string e;
  if (!detectImuCsvLayout(lines[i], &L, &e)) {
    *error = where + ": " + e;
    return false;
  }
  if (layout_out) *layout_out = L;
  int max_col = L.time_col;
  for (int a = 0; a < 3; ++a) max_col = std::max({max_col, L.gyro_col[a], L.accel_col[a]});

  struct Raw {
    long double t;
    double v[6];
    int line;
  };
  std::vector<Raw> raws;
  bool any_fraction = false;
  for (++i; i < lines.size(); ++i) {
    const int ln = static_cast<int>(i + 1);
    if (isBlankOrComment(lines[i])) continue;
    const std::vector<std::string> f = splitFields(lines[i], L.separator);
    if (static_cast<int>(f.size()) <= max_col) {
      ++report->bad_rows;
      report->add(where, ln, "too few fields (" + std::to_string(f.size()) + ")");
      continue;
    }
    Raw r;
    r.line = ln;
    bool frac = false, ok = parseNumber(f[L.time_col], &r.t, &frac);
    const int cols[6] = {L.gyro_col[0],  L.gyro_col[1],  L.gyro_col[2],
                         L.accel_col[0], L.accel_col[1], L.accel_col[2]};
    for (int k = 0; k < 6 && ok; ++k) {
      long double x;
      ok = parseNumber(f[cols[k]], &x, nullptr);
      r.v[k] = static_cast<double>(x);
      ok = ok && std::isfinite(r.v[k]);
    }
    if (!ok) {
      ++report->bad_rows;
      report->add(where, ln, "unreadable number");
      continue;
    }
    any_fraction = any_fraction || frac;
    raws.push_back(r);
  }
  if (raws.empty()) {
    *error = where + ": no readable IMU rows";
    return false;
  }
  TimeUnit unit = L.time_unit;
  if (unit == TimeUnit::kAuto) {
    std::vector<long double> ts;
    ts.reserve(raws.size());
    for (const Raw& r : raws) ts.push_back(r.t);
    unit = resolveTimeUnit(ts, any_fraction, 1e-4, 0.5);
  }
  if (layout_out) layout_out->time_unit = unit;
  std::vector<std::pair<ImuSample, int>> samples;
  samples.reserve(raws.size());
  long double prev = -std::numeric_limits<long double>::infinity();
  for (const Raw& r : raws) {
    if (r.t < prev) {
      ++report->non_monotonic;
      report->add(where, r.line, "timestamp earlier than the previous row");
    }
    prev = std::max(prev, r.t);
    ImuSample s;
    s.t = static_cast<double>(rawToSeconds(r.t, unit));
    s.gyro = Eigen::Vector3d(r.v[0], r.v[1], r.v[2]) * L.gyro_to_radps;
    s.accel = Eigen::Vector3d(r.v[3], r.v[4], r.v[5]) * L.accel_to_mps2;
    samples.emplace_back(s, r.line);
  }
  std::stable_sort(samples.begin(), samples.end(),
                   [](const auto& a, const auto& b) { return a.first.t < b.first.t; });
  for (const auto& s : samples) {
    if (!out->empty() && out->back().t == s.first.t) {
      ++report->duplicates;
      report->add(where, s.second, "duplicated timestamp (row dropped)");
      continue;
    }
    out->push_back(s.first);
  }
  return true;
}

// ---------------------------------------------------------------------------------------
bool parseCameraCalibrationYaml(const std::string& text, CameraYaml* out, std::string* error) {
  *out = CameraYaml();
  YAML::Node root;
  if (!prepareYaml(text, &root, error)) return false;
  if (!root.IsMap()) {
    *error = "camera YAML is not a map";
    return false;
  }
  CameraModel& c = out->camera;
  std::vector<double> v;
  YAML::Node tci;
  const YAML::Node kalibr = child(root, "cam0");
  if (kalibr.IsMap()) {
    // Kalibr camchain: cam0: {intrinsics, distortion_coeffs, resolution, T_cam_imu}.
    if (!readNumbers(child(kalibr, "intrinsics"), &v) || v.size() != 4) {
      *error = "cam0.intrinsics: expected [fu, fv, cu, cv]";
      return false;
    }
    c.fx = v[0], c.fy = v[1], c.cx = v[2], c.cy = v[3];
    if (!readNumbers(child(kalibr, "resolution"), &v) || v.size() != 2 || v[0] < 1 || v[1] < 1 ||
        v[0] > 1e5 || v[1] > 1e5) {
      *error = "cam0.resolution: expected [width, height]";
      return false;
    }
    c.width = static_cast<int>(v[0]);
    c.height = static_cast<int>(v[1]);
    std::string model = readString(child(kalibr, "distortion_model"));
    if (model.empty()) model = "radtan";
    v.clear();
    const YAML::Node dn = child(kalibr, "distortion_coeffs");
    if (dn.IsDefined() && !readNumbers(dn, &v)) {
      *error = "cam0.distortion_coeffs: expected a list of numbers";
      return false;
    }
    if (!setDistortion(model, v, &c, error)) return false;
    tci = child(kalibr, "T_cam_imu");
  } else {
    out->camera_name = readString(child(root, "camera_name"));
    if (!readInt(child(root, "image_width"), &c.width) ||
        !readInt(child(root, "image_height"), &c.height) || c.width < 1 || c.height < 1) {
      *error = "image_width / image_height missing or not positive integers";
      return false;
    }
    if (!readNumbers(child(root, "camera_matrix"), &v) || v.size() != 9) {
      *error = "camera_matrix: expected `data:` with 9 numbers";
      return false;
    }
    c.fx = v[0], c.cx = v[2], c.fy = v[4], c.cy = v[5];
    if (std::fabs(v[1]) > 1e-6 * std::fabs(v[0]) || v[3] != 0 || v[6] != 0 || v[7] != 0 ||
        v[8] != 1) {
      *error = "camera_matrix must be [fx 0 cx; 0 fy cy; 0 0 1] (no skew)";
      return false;
    }
    const std::string model = readString(child(root, "distortion_model"));
    v.clear();
    const YAML::Node dn = child(root, "distortion_coefficients");
    if (dn.IsDefined() && !dn.IsNull() && !readNumbers(dn, &v)) {
      *error = "distortion_coefficients: expected `data:` with numbers";
      return false;
    }
    if (!setDistortion(model.empty() && !v.empty() ? "plumb_bob" : model, v, &c, error))
      return false;
    tci = child(root, "T_cam_imu");
  }
  if (!c.valid()) {
    *error = "camera intrinsics are not valid (focal lengths must be positive)";
    return false;
  }
  if (tci.IsDefined() && !tci.IsNull()) {
    std::string e;
    if (!readNumbers(tci, &v) || !isometryFromRowMajor(v, &out->T_cam_imu, &e)) {
      *error = "T_cam_imu: " + (e.empty() ? std::string("expected 16 numbers") : e);
      return false;
    }
    out->has_T_cam_imu = true;
  }
  return true;
}

bool parseStampFromStem(const std::string& stem, long double* raw, bool* had_fraction) {
  if (stem.empty() || stem.size() > 40) return false;
  for (char c : stem)
    if (!std::isdigit(static_cast<unsigned char>(c)) && c != '.') return false;
  if (std::count(stem.begin(), stem.end(), '.') > 1) return false;
  return parseNumber(stem, raw, had_fraction) && *raw >= 0;
}

}  // namespace twv
