#include "scene_yaml.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

namespace twv::synth {
namespace {

void flatten(const YAML::Node& n, const std::string& prefix,
             std::map<std::string, YAML::Node>* out) {
  for (const auto& kv : n) {
    const std::string key =
        prefix.empty() ? kv.first.as<std::string>() : prefix + "/" + kv.first.as<std::string>();
    if (kv.second.IsMap())
      flatten(kv.second, key, out);
    else
      (*out)[key] = kv.second;
  }
}

struct Loader {
  std::map<std::string, YAML::Node>* values;
  std::string prefix;
  std::string error;
  template <class T>
  void operator()(const char* name, T& field, const char*) {
    auto it = values->find(name);
    if (it == values->end()) return;
    if (error.empty()) {
      try {
        if constexpr (std::is_same_v<T, int>) {
          const double d = it->second.as<double>();
          if (d != std::floor(d) || std::fabs(d) > 2147483647.0) throw std::runtime_error("");
          field = static_cast<int>(d);
        } else {
          field = it->second.as<T>();
        }
      } catch (const std::exception&) {
        error = "parameter '" + prefix + name + "' has a value of the wrong type";
      }
    }
    values->erase(it);
  }
};

std::string num(double v) {
  char buf[64];
  for (int prec = 6; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof(buf), "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

struct Dumper {
  std::ostringstream& os;
  std::string indent;
  std::string group;
  template <class T>
  void operator()(const char* name, T& field, const char* doc) {
    std::string full(name), key = full;
    const auto slash = full.find('/');
    std::string pad = indent;
    if (slash != std::string::npos) {
      const std::string g = full.substr(0, slash);
      key = full.substr(slash + 1);
      if (g != group) {
        os << indent << g << ":\n";
        group = g;
      }
      pad += "  ";
    }
    os << pad << key << ": ";
    if constexpr (std::is_same_v<T, bool>)
      os << (field ? "true" : "false");
    else if constexpr (std::is_same_v<T, int>)
      os << field;
    else if constexpr (std::is_same_v<T, double>)
      os << num(field);
    else
      os << field;
    os << "  # " << doc << "\n";
  }
};

}  // namespace

bool loadSceneYaml(const std::string& path, long long seed_override, SceneConfig* out, int* frames,
                   std::string* error) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    *error = "cannot read scene file '" + path + "'";
    return false;
  } catch (const std::exception& e) {
    std::string what = e.what();
    for (char& c : what)
      if (c == '\n') c = ' ';
    *error = "cannot parse scene file '" + path + "': " + what;
    return false;
  }
  if (!root.IsMap()) {
    *error = "scene file '" + path + "' is not a YAML map";
    return false;
  }
  try {
    long long seed = 0;
    if (root["seed"]) seed = root["seed"].as<long long>();
    if (seed_override >= 0) seed = seed_override;
    if (seed < 0 || seed > 2147483647LL) {
      *error = "seed " + std::to_string(seed) + " is out of range (0 .. 2147483647)";
      return false;
    }
    SceneConfig c;
    if (root["base"]) {
      const std::string base = root["base"].as<std::string>();
      if (!isBuiltinScene(base)) {
        *error = "unknown base scene '" + base + "'";
        return false;
      }
      c = builtinScene(base, static_cast<int>(seed));
    }
    *frames = root["frames"] ? root["frames"].as<int>() : 0;
    std::map<std::string, YAML::Node> values;
    for (const auto& kv : root) {
      const std::string k = kv.first.as<std::string>();
      if (k == "base" || k == "wires" || k == "frames" || k == "synth_walk") continue;
      if (kv.second.IsMap())
        flatten(kv.second, k, &values);
      else
        values[k] = kv.second;
    }
    values.erase("seed");
    Loader ld{&values, "", ""};
    c.visit(ld);
    if (!ld.error.empty()) {
      *error = ld.error;
      return false;
    }
    if (!values.empty()) {
      *error = "unknown parameter '" + values.begin()->first + "' in '" + path + "'";
      return false;
    }
    c.seed = static_cast<int>(seed);
    if (root["wires"]) {
      const YAML::Node wl = root["wires"];
      if (!wl.IsSequence()) {
        *error = "'wires' must be a list";
        return false;
      }
      c.wires.clear();
      for (size_t i = 0; i < wl.size(); ++i) {
        if (!wl[i].IsMap()) {
          *error = "wires[" + std::to_string(i) + "] must be a map";
          return false;
        }
        std::map<std::string, YAML::Node> wv;
        flatten(wl[i], "", &wv);
        WireSpec s;
        Loader wld{&wv, "wires[" + std::to_string(i) + "]/", ""};
        s.visit(wld);
        if (!wld.error.empty()) {
          *error = wld.error;
          return false;
        }
        if (!wv.empty()) {
          *error = "unknown parameter 'wires[" + std::to_string(i) + "]/" + wv.begin()->first + "'";
          return false;
        }
        c.wires.push_back(s);
      }
    }
    *out = c;
  } catch (const std::exception& e) {
    *error = std::string("bad value in scene file '") + path + "': " + e.what();
    for (char& ch : *error)
      if (ch == '\n') ch = ' ';
    return false;
  }
  return true;
}

std::string sceneToYaml(const SceneConfig& config, int frames) {
  SceneConfig c = config;
  std::ostringstream os;
  os << "# synth_walk scene: every parameter of this walk. Re-render with\n"
     << "#   synth_walk --scene scene.yaml --out DIR\n";
  Dumper d{os, "", ""};
  c.visit(d);
  os << "frames: " << frames << "  # rendered frames\n";
  if (c.wires.empty()) {
    os << "wires: []\n";
  } else {
    os << "wires:\n";
    for (WireSpec& s : c.wires) {
      std::ostringstream ws;
      Dumper wd{ws, "    ", ""};
      s.visit(wd);
      std::string txt = ws.str();
      txt.replace(0, 4, "  - ");
      os << txt;
    }
  }
  return os.str();
}

}  // namespace twv::synth
