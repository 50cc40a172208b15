/// @file yaml_util.h
/// @brief Internal helpers for the YAML file forms: load with errors naming the file, read
/// checked fields, emit numbers exactly.
#pragma once

#include "hairgraph/node.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <string>
#include <vector>

namespace hairgraph::detail {

inline YAML::Node loadYaml(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw Error(path + ": cannot open");
  } catch (const YAML::Exception& e) {
    throw Error(path + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) throw Error(path + ": expected a YAML mapping at the top level");
  return root;
}

inline void checkVersion(const YAML::Node& root, const std::string& path) {
  const YAML::Node v = root["version"];
  if (!v) throw Error(path + ": field 'version' is missing");
  int ver = 0;
  try {
    ver = v.as<int>();
  } catch (const YAML::Exception&) {
    throw Error(path + ": field 'version' is not an integer");
  }
  if (ver != 1) throw Error(path + ": version " + std::to_string(ver) + " (expected 1)");
}

inline double getNumber(const YAML::Node& n, const std::string& path, const std::string& field) {
  if (!n || !n.IsScalar()) throw Error(path + ": field '" + field + "' is missing or not a number");
  double x;
  try {
    x = n.as<double>();
  } catch (const YAML::Exception&) {
    throw Error(path + ": field '" + field + "' is not a number");
  }
  if (!std::isfinite(x)) throw Error(path + ": field '" + field + "' is not finite");
  return x;
}

inline double getNumberOr(const YAML::Node& map, const char* key, double dflt,
                          const std::string& path, const std::string& field) {
  const YAML::Node n = map[key];
  if (!n) return dflt;
  return getNumber(n, path, field);
}

inline int getInt(const YAML::Node& n, const std::string& path, const std::string& field) {
  if (!n || !n.IsScalar())
    throw Error(path + ": field '" + field + "' is missing or not an integer");
  try {
    return n.as<int>();
  } catch (const YAML::Exception&) {
    throw Error(path + ": field '" + field + "' is not an integer");
  }
}

inline std::string getString(const YAML::Node& n, const std::string& path,
                             const std::string& field) {
  if (!n || !n.IsScalar()) throw Error(path + ": field '" + field + "' is missing or not a string");
  return n.as<std::string>();
}

inline std::vector<double> getNumbers(const YAML::Node& n, size_t count, const std::string& path,
                                      const std::string& field) {
  if (!n || !n.IsSequence()) throw Error(path + ": field '" + field + "' is missing or not a list");
  if (n.size() != count)
    throw Error(path + ": field '" + field + "' has " + std::to_string(n.size()) +
                " numbers, expected " + std::to_string(count));
  std::vector<double> out;
  for (size_t i = 0; i < n.size(); ++i)
    out.push_back(getNumber(n[i], path, field + "[" + std::to_string(i) + "]"));
  return out;
}

/// An emitter that writes doubles so they read back exactly.
inline void setupEmitter(YAML::Emitter& e) {
  e.SetDoublePrecision(17);
  e.SetFloatPrecision(9);
}

}  // namespace hairgraph::detail
