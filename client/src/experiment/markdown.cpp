#include "rescueplan/client/experiment/markdown.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace rescueplan::client::experiment {
namespace {

// Display width: code points, not bytes (the tables hold a few UTF-8 marks such as the dagger).
std::size_t Width(const std::string& s) {
  std::size_t n = 0;
  for (unsigned char ch : s) n += (ch & 0xC0) != 0x80;
  return n;
}

}  // namespace

std::string Fixed(double value, int digits) {
  if (std::isnan(value)) return "-";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  // snprintf with "%.*f" does not use the locale's decimal separator only under the "C" locale,
  // which a C++ program runs in unless it calls setlocale; the client never does.
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, value);
  std::string s = buf;
  if (s.find_first_not_of("-0.") == std::string::npos && s[0] == '-') s.erase(0, 1);  // "-0.00"
  return s;
}

std::string CountShare(long a, long n) {
  if (n <= 0) return std::to_string(a) + "/0 (-)";
  return std::to_string(a) + "/" + std::to_string(n) + " (" + Fixed(100.0 * a / n, 1) + " %)";
}

std::string MarkdownTable::Render() const {
  std::vector<std::size_t> width(header_.size(), 3);
  for (std::size_t c = 0; c < header_.size(); ++c) width[c] = std::max(width[c], Width(header_[c]));
  for (const auto& row : rows_)
    for (std::size_t c = 0; c < row.size() && c < width.size(); ++c)
      width[c] = std::max(width[c], Width(row[c]));
  auto line = [&](const std::vector<std::string>& cells) {
    std::string out = "|";
    for (std::size_t c = 0; c < width.size(); ++c) {
      const std::string v = c < cells.size() ? cells[c] : "";
      const std::string pad(width[c] - Width(v), ' ');
      // Appended piece by piece: GCC 12 warns (-Wrestrict, a false positive) on " " + string.
      out += ' ';
      out += c == 0 ? v : pad;
      out += c == 0 ? pad : v;
      out += " |";
    }
    return out + "\n";
  };
  std::string out = line(header_);
  out += "|";
  for (std::size_t c = 0; c < width.size(); ++c)
    out += (c == 0 ? " :" + std::string(width[c] - 1, '-')
                   : " " + std::string(width[c] - 1, '-') + ":") +
           " |";
  out += "\n";
  for (const auto& row : rows_) out += line(row);
  return out;
}

}  // namespace rescueplan::client::experiment
