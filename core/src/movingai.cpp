#include "rescueplan/core/movingai.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "rescueplan/core/cell_text.h"
#include "rescueplan/core/map_set.h"

namespace rescueplan {

namespace {

// Splits text into lines without their '\n' or a trailing '\r' (CRLF files are common).
std::vector<std::string_view> Lines(const std::string& text) {
  std::vector<std::string_view> lines;
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + begin, end - begin);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    begin = end + 1;
  }
  return lines;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> SplitWhitespace(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

bool IsBlank(std::string_view s) { return Trim(s).empty(); }

bool ParseInt(std::string_view s, int* out) {
  s = Trim(s);
  if (s.empty()) return false;
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, *out);
  return ec == std::errc() && ptr == end;
}

bool ParseDouble(std::string_view s, double* out) {
  s = Trim(s);
  if (s.empty()) return false;
  const std::string copy(s);  // strtod needs a terminated string
  char* end = nullptr;
  *out = std::strtod(copy.c_str(), &end);
  return end == copy.c_str() + copy.size() && std::isfinite(*out);
}

std::string Line(std::size_t index) { return "line " + std::to_string(index + 1) + ": "; }

std::string Quote(std::string_view s) {
  constexpr std::size_t kMax = 40;  // keep messages short for long garbage lines
  std::string q(s.substr(0, kMax));
  if (s.size() > kMax) q += "...";
  return "'" + q + "'";
}

Result<std::string> ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::InvalidArgument(path + ": cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Status::InvalidArgument(path + ": read error");
  return ss.str();
}

Status Prefixed(const std::string& path, const Status& s) {
  return Status(s.code(), path + ": " + s.message());
}

}  // namespace

Result<Grid> ParseMovingAiMap(const std::string& text) {
  const std::vector<std::string_view> lines = Lines(text);
  if (lines.empty()) return Status::InvalidArgument("line 1: empty file, expected 'type octile'");
  {
    const auto t = SplitWhitespace(lines[0]);
    if (t.size() != 2 || t[0] != "type" || t[1] != "octile")
      return Status::InvalidArgument("line 1: expected 'type octile', got " + Quote(lines[0]));
  }
  int height = -1, width = -1;
  std::size_t i = 1;
  for (;; ++i) {
    if (i >= lines.size())
      return Status::InvalidArgument(Line(i) + "file ends before the 'map' line");
    const auto t = SplitWhitespace(lines[i]);
    if (t.size() == 1 && t[0] == "map") break;
    if (t.size() == 2 && (t[0] == "height" || t[0] == "width")) {
      int* field = t[0] == "height" ? &height : &width;
      if (*field != -1)
        return Status::InvalidArgument(Line(i) + "'" + std::string(t[0]) + "' given twice");
      int v = 0;
      if (!ParseInt(t[1], &v) || v < 1)
        return Status::InvalidArgument(Line(i) + std::string(t[0]) +
                                       " must be a positive integer, got " + Quote(t[1]));
      *field = v;
      continue;
    }
    return Status::InvalidArgument(Line(i) + "expected 'height H', 'width W' or 'map', got " +
                                   Quote(lines[i]));
  }
  if (height == -1) return Status::InvalidArgument(Line(i) + "'map' before 'height'");
  if (width == -1) return Status::InvalidArgument(Line(i) + "'map' before 'width'");
  if (std::size_t(height) > kMaxGridCells / std::size_t(width))
    return Status::InvalidArgument(Line(i) + "map of " + std::to_string(height) + " x " +
                                   std::to_string(width) + " cells is larger than the limit of " +
                                   std::to_string(kMaxGridCells) + " cells");
  const std::size_t first_row = i + 1;
  Grid grid(height, width);
  std::uint8_t* data = grid.data().data();
  for (int r = 0; r < height; ++r) {
    const std::size_t li = first_row + r;
    if (li >= lines.size() || (li + 1 == lines.size() && lines[li].empty()))
      return Status::InvalidArgument(Line(li) + "file ends after " + std::to_string(r) + " of " +
                                     std::to_string(height) + " map rows");
    const std::string_view row = lines[li];
    if (row.size() != std::size_t(width))
      return Status::InvalidArgument(Line(li) + "map row " + std::to_string(r) + " has " +
                                     std::to_string(row.size()) + " characters, expected " +
                                     std::to_string(width));
    for (int c = 0; c < width; ++c) {
      const int v = CellCharValue(row[c], CellChars::kMovingAi);
      if (v < 0)
        return Status::InvalidArgument(Line(li) + "unknown map character " +
                                       Quote(row.substr(c, 1)) + " at column " +
                                       std::to_string(c + 1) + " (a MovingAI map accepts " +
                                       AcceptedCellChars(CellChars::kMovingAi) + ")");
      data[std::size_t(r) * width + c] = std::uint8_t(v);
    }
  }
  for (std::size_t li = first_row + height; li < lines.size(); ++li) {
    if (!IsBlank(lines[li]))
      return Status::InvalidArgument(Line(li) + "more than " + std::to_string(height) +
                                     " map rows (height " + std::to_string(height) + ")");
  }
  return grid;
}

Result<Grid> ReadMovingAiMap(const std::string& path) {
  Result<std::string> text = ReadFile(path);
  if (!text.ok()) return text.status();
  Result<Grid> grid = ParseMovingAiMap(*text);
  if (!grid.ok()) return Prefixed(path, grid.status());
  return grid;
}

Result<std::vector<ScenQuery>> ParseMovingAiScen(const std::string& text) {
  const std::vector<std::string_view> lines = Lines(text);
  if (lines.empty()) return Status::InvalidArgument("line 1: empty file, expected 'version 1'");
  {
    const auto t = SplitWhitespace(lines[0]);
    if (t.size() != 2 || t[0] != "version" || (t[1] != "1" && t[1] != "1.0"))
      return Status::InvalidArgument("line 1: expected 'version 1', got " + Quote(lines[0]));
  }
  std::vector<ScenQuery> queries;
  queries.reserve(lines.size());
  for (std::size_t li = 1; li < lines.size(); ++li) {
    const std::string_view line = lines[li];
    if (IsBlank(line)) continue;
    std::vector<std::string_view> f;
    for (std::size_t b = 0;;) {
      const std::size_t e = line.find('\t', b);
      f.push_back(line.substr(b, e == std::string_view::npos ? line.npos : e - b));
      if (e == std::string_view::npos) break;
      b = e + 1;
    }
    // Some copies of the files are space-separated; map paths in them have no spaces.
    if (f.size() == 1) f = SplitWhitespace(line);
    if (f.size() != 9)
      return Status::InvalidArgument(Line(li) +
                                     "expected 9 tab-separated columns (bucket, map, "
                                     "width, height, start x, start y, goal x, goal y, length), "
                                     "got " +
                                     std::to_string(f.size()));
    ScenQuery q;
    static constexpr const char* kNames[] = {"bucket",  "map",     "map width", "map height",
                                             "start x", "start y", "goal x",    "goal y"};
    int ints[8] = {0};
    for (int k = 0; k < 8; ++k) {
      if (k == 1) continue;
      if (!ParseInt(f[k], &ints[k]) || ints[k] < 0 || ((k == 2 || k == 3) && ints[k] < 1))
        return Status::InvalidArgument(
            Line(li) + kNames[k] + " (column " + std::to_string(k + 1) + ") must be a " +
            ((k == 2 || k == 3) ? "positive" : "non-negative") + " integer, got " + Quote(f[k]));
    }
    q.bucket = ints[0];
    q.map = std::string(Trim(f[1]));
    q.map_width = ints[2];
    q.map_height = ints[3];
    for (int k = 4; k < 8; ++k) {
      const int limit = (k % 2 == 0) ? q.map_width : q.map_height;
      if (ints[k] >= limit)
        return Status::InvalidArgument(
            Line(li) + kNames[k] + " " + std::to_string(ints[k]) + " is outside the map " +
            ((k % 2 == 0) ? "width " : "height ") + std::to_string(limit));
    }
    q.start = {ints[5], ints[4]};  // x is the column, y the row
    q.goal = {ints[7], ints[6]};
    if (!ParseDouble(f[8], &q.optimal_length) || q.optimal_length < 0)
      return Status::InvalidArgument(Line(li) +
                                     "optimal length (column 9) must be a finite number >= 0, "
                                     "got " +
                                     Quote(f[8]));
    q.optimal_text = std::string(Trim(f[8]));
    queries.push_back(std::move(q));
  }
  return queries;
}

Result<std::vector<ScenQuery>> ReadMovingAiScen(const std::string& path) {
  Result<std::string> text = ReadFile(path);
  if (!text.ok()) return text.status();
  Result<std::vector<ScenQuery>> q = ParseMovingAiScen(*text);
  if (!q.ok()) return Prefixed(path, q.status());
  return q;
}

double LastDigitUnit(const std::string& printed) {
  // Digits after the decimal point set the unit; an exponent shifts it ("1.5e2" -> 10).
  const std::size_t e = printed.find_first_of("eE");
  const std::string mantissa = printed.substr(0, e);
  int exponent = 0;
  if (e != std::string::npos) exponent = std::atoi(printed.c_str() + e + 1);
  const std::size_t dot = mantissa.find('.');
  int decimals = 0;
  if (dot != std::string::npos) {
    for (std::size_t k = dot + 1; k < mantissa.size() && mantissa[k] >= '0' && mantissa[k] <= '9';
         ++k)
      ++decimals;
  }
  return std::pow(10.0, double(exponent - decimals));
}

ScenCheck CheckScenLength(const ScenQuery& query, const Path& path, int cols) {
  ScenCheck check;
  for (std::size_t k = 1; k < path.size(); ++k) {
    const bool diagonal =
        path[k - 1] / cols != path[k] / cols && path[k - 1] % cols != path[k] % cols;
    (diagonal ? check.diagonal : check.straight) += 1;
  }
  const double unit = LastDigitUnit(query.optimal_text);
  check.length = double(check.straight) + double(check.diagonal) * kSqrt2;
  const double rounded = double(check.straight) + double(check.diagonal) * 1.414213562;
  const double exact_err = std::fabs(check.length - query.optimal_length) / unit;
  const double rounded_err = std::fabs(rounded - query.optimal_length) / unit;
  if (exact_err <= 1.0) {
    check.verdict = ScenVerdict::kMatch;
    check.error_units = exact_err;
  } else if (rounded_err <= 1.0) {
    check.verdict = ScenVerdict::kMatchRoundedSqrt2;
    check.error_units = rounded_err;
  } else {
    check.verdict = ScenVerdict::kMismatch;
    check.error_units = exact_err;
  }
  return check;
}

}  // namespace rescueplan
