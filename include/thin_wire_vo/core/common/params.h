// Parameter reflection: every parameter struct exposes
//   template <class V> void visit(V& v) { v("name", field, "doc (unit)"); ... }
// so that one list of fields serves the YAML loader, the ROS parameter loader, the
// documentation check of config/default.yaml and dumps. Supported field types:
// bool, int, double, std::string.
#pragma once

#include <string>

namespace twv {

// Forwards each field of a nested struct as "prefix/name".
template <class V>
struct PrefixedVisitor {
  V& inner;
  std::string prefix;
  template <class T>
  void operator()(const char* name, T& field, const char* doc) {
    inner((prefix + "/" + name).c_str(), field, doc);
  }
};

template <class V, class S>
void visitGroup(V& v, const std::string& prefix, S& s) {
  PrefixedVisitor<V> p{v, prefix};
  s.visit(p);
}

}  // namespace twv
