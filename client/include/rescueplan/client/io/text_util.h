// Small text helpers shared by the client's map readers (map_formats.cpp, pgm.cpp,
// ros_yaml.cpp): the "file:line: " error prefix, case-insensitive suffixes, strict numbers.
// Internal to rescueplan_client_io.
//
// Thread-safety: pure functions.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>

namespace rescueplan::client::io_detail {

inline std::string At(const std::string& name, int line) {
  return name + ":" + std::to_string(line) + ": ";
}

// Whether `s` ends with the lower-case `suffix`, ignoring the case of `s`.
inline bool EndsWith(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i) {
    char a = s[s.size() - suffix.size() + i];
    if (a >= 'A' && a <= 'Z') a = char(a - 'A' + 'a');
    if (a != suffix[i]) return false;
  }
  return true;
}

// Strict number parsing: the whole token must be a finite number.
inline bool ParseDouble(const std::string& text, double* out) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

}  // namespace rescueplan::client::io_detail
