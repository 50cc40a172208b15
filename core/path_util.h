/// @file path_util.h
/// @brief File-name helpers shared by core's readers and writers (private to core).
#pragma once

#include <cctype>
#include <string>

namespace hairgraph::detail {

/// The extension of the last path component, lower-cased and without the dot ("" if none):
/// readers pick their format by it, so "A.PLY" and "a.ply" read the same way.
inline std::string lowerExt(const std::string& path) {
  const size_t dot = path.find_last_of('.');
  const size_t slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string e = path.substr(dot + 1);
  for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

}  // namespace hairgraph::detail
