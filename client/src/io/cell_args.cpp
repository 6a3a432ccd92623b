// Parsers of cells and points given as text (see cell_args.h).
#include "rescueplan/client/io/cell_args.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace rescueplan::client {

namespace {

// Splits "a,b" or "a b" into two tokens.
bool SplitPair(const std::string& text, std::string* a, std::string* b) {
  std::string t = text;
  for (char& c : t)
    if (c == ',' || c == '\t') c = ' ';
  std::istringstream in(t);
  std::string x, y, extra;
  if (!(in >> x >> y) || (in >> extra)) return false;
  *a = x;
  *b = y;
  return true;
}

bool StrictInt(const std::string& s, int* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (end != s.c_str() + s.size() || errno == ERANGE || v < -2147483647L || v > 2147483647L)
    return false;
  *out = int(v);
  return true;
}

bool StrictDouble(const std::string& s, double* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

}  // namespace

Result<Cell> ParseCellArg(const std::string& text, const std::string& what) {
  std::string a, b;
  Cell c;
  if (!SplitPair(text, &a, &b) || !StrictInt(a, &c.row) || !StrictInt(b, &c.col))
    return Status::InvalidArgument(what + " must be ROW,COL (0-based integers), got '" + text +
                                   "'");
  return c;
}

Result<std::pair<double, double>> ParsePointArg(const std::string& text, const std::string& what) {
  std::string a, b;
  double x = 0, y = 0;
  if (!SplitPair(text, &a, &b) || !StrictDouble(a, &x) || !StrictDouble(b, &y))
    return Status::InvalidArgument(what + " must be X,Y in metres, got '" + text + "'");
  return std::pair{x, y};
}

}  // namespace rescueplan::client
