#include "thin_wire_vo/config/config.h"

#include <yaml-cpp/yaml.h>

#include <map>
#include <sstream>

namespace twv {
namespace {

// Flattens a YAML map into "group/key" -> scalar node.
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
  std::string* error;
  bool ok = true;
  template <class T>
  void operator()(const char* name, T& field, const char*) {
    auto it = values->find(name);
    if (it == values->end()) return;
    try {
      field = it->second.as<T>();
    } catch (const std::exception&) {
      if (ok && error)
        *error = std::string("parameter '") + name + "' has a value of the wrong type";
      ok = false;
    }
    values->erase(it);
  }
};

struct Namer {
  std::vector<std::string>* names;
  template <class T>
  void operator()(const char* name, T&, const char*) {
    names->push_back(name);
  }
};

// A double as YAML 1.1 readers (PyYAML, hence rosparam) take it as a float: they need a
// '.' in the mantissa of the exponent form ("1e-06" would be read as a string).
std::string yamlFloat(double v) {
  std::ostringstream o;
  o << v;
  std::string s = o.str();
  const auto e = s.find_first_of("eE");
  if (e != std::string::npos && s.find('.') == std::string::npos) s.insert(e, ".0");
  return s;
}

struct Dumper {
  std::ostringstream os;
  std::string group;
  template <class T>
  void operator()(const char* name, T& field, const char* doc) {
    std::string full(name);
    const auto slash = full.find('/');
    const std::string g = full.substr(0, slash), key = full.substr(slash + 1);
    if (g != group) {
      os << g << ":\n";
      group = g;
    }
    os << "  " << key << ": ";
    if constexpr (std::is_same_v<T, bool>)
      os << (field ? "true" : "false");
    else if constexpr (std::is_same_v<T, std::string>)
      os << '"' << field << '"';
    else if constexpr (std::is_floating_point_v<T>)
      os << yamlFloat(field);
    else
      os << field;
    os << "  # " << doc << "\n";
  }
};

bool loadNode(const YAML::Node& root, PipelineParams* params, std::string* error) {
  if (!root.IsDefined() || root.IsNull()) return true;  // empty file: all defaults
  if (!root.IsMap()) {
    if (error) *error = "top level is not a map of parameter groups";
    return false;
  }
  std::map<std::string, YAML::Node> values;
  flatten(root, "", &values);
  Loader l{&values, error};
  params->visit(l);
  if (!l.ok) return false;
  if (!values.empty()) {
    if (error) *error = "unknown parameter '" + values.begin()->first + "'";
    return false;
  }
  return true;
}

}  // namespace

bool loadParamsYaml(const std::string& path, PipelineParams* params, std::string* error) {
  try {
    return loadNode(YAML::LoadFile(path), params, error);
  } catch (const std::exception& e) {
    if (error) *error = "cannot read YAML '" + path + "': " + e.what();
    return false;
  }
}

bool loadParamsYamlString(const std::string& yaml, PipelineParams* params, std::string* error) {
  try {
    return loadNode(YAML::Load(yaml), params, error);
  } catch (const std::exception& e) {
    if (error) *error = std::string("cannot parse YAML: ") + e.what();
    return false;
  }
}

std::vector<std::string> paramNames(PipelineParams& params) {
  std::vector<std::string> names;
  Namer n{&names};
  params.visit(n);
  return names;
}

std::string dumpParamsYaml(PipelineParams& params) {
  Dumper d;
  params.visit(d);
  return d.os.str();
}

}  // namespace twv
