// Independent helpers for the experiment tests: a tiny BFS reachability check, step lengths and
// turn angles written out again here, so the tests do not check the code with itself.
#pragma once

#include <cmath>
#include <cstdlib>
#include <deque>
#include <string>
#include <vector>

#include "rescueplan/core/grid.h"

namespace exptest {

inline std::string SourceDir() { return RESCUEPLAN_SOURCE_DIR; }

inline bool Sanitized() {
  const char* s = std::getenv("RESCUEPLAN_SANITIZED");
  return s && std::string(s) == "1";
}

// A legal 8-connected move without corner cutting (algorithms.md §2), written independently of the
// core.
inline bool Legal(const rescueplan::Grid& g, int r, int c, int dr, int dc) {
  const int nr = r + dr, nc = c + dc;
  if (nr < 0 || nc < 0 || nr >= g.rows() || nc >= g.cols()) return false;
  if (g.data()[nr * g.cols() + nc]) return false;
  if (dr != 0 && dc != 0)
    return !g.data()[(r + dr) * g.cols() + c] && !g.data()[r * g.cols() + c + dc];
  return true;
}

inline bool Reachable(const rescueplan::Grid& g, rescueplan::Cell s, rescueplan::Cell t) {
  std::vector<char> seen(g.size(), 0);
  std::deque<int> q{s.row * g.cols() + s.col};
  seen[q.front()] = 1;
  while (!q.empty()) {
    const int v = q.front();
    q.pop_front();
    const int r = v / g.cols(), c = v % g.cols();
    if (r == t.row && c == t.col) return true;
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        if ((dr || dc) && Legal(g, r, c, dr, dc)) {
          const int n = (r + dr) * g.cols() + c + dc;
          if (!seen[n]) {
            seen[n] = 1;
            q.push_back(n);
          }
        }
      }
  }
  return false;
}

// Path length in cells: straight 1, diagonal sqrt(2).
inline double Length(const std::vector<int>& p, int cols) {
  double len = 0;
  for (std::size_t j = 1; j < p.size(); ++j) {
    const int dr = std::abs(p[j] / cols - p[j - 1] / cols);
    const int dc = std::abs(p[j] % cols - p[j - 1] % cols);
    len += (dr && dc) ? std::sqrt(2.0) : 1.0;
  }
  return len;
}

inline bool PathLegalIn(const rescueplan::Grid& g, const std::vector<int>& p) {
  if (p.empty() || g.data()[p[0]]) return false;
  for (std::size_t j = 1; j < p.size(); ++j) {
    const int r = p[j - 1] / g.cols(), c = p[j - 1] % g.cols();
    const int dr = p[j] / g.cols() - r, dc = p[j] % g.cols() - c;
    if (std::abs(dr) > 1 || std::abs(dc) > 1 || (dr == 0 && dc == 0)) return false;
    if (!Legal(g, r, c, dr, dc)) return false;
  }
  return true;
}

struct Turns {
  double t = 0, z = 0, m = 0, s = 0;
};
// T, Z, M, S of algorithms.md §6 from the turn angles in degrees (angle via the dot product and
// std::acos on integer vectors, rounded so collinear steps give exactly 0).
inline Turns TurnFigures(const std::vector<int>& p, int cols) {
  Turns out;
  std::vector<double> turn_angles;
  bool prev_turn = false;
  for (std::size_t j = 1; j + 1 < p.size(); ++j) {
    const int ar = p[j] / cols - p[j - 1] / cols, ac = p[j] % cols - p[j - 1] % cols;
    const int br = p[j + 1] / cols - p[j] / cols, bc = p[j + 1] % cols - p[j] % cols;
    const int cross = ar * bc - ac * br, dot = ar * br + ac * bc;
    bool turn = cross != 0 || dot < 0;
    double angle = 0;
    if (turn) {
      const double cosv = dot / std::sqrt(double(ar * ar + ac * ac) * double(br * br + bc * bc));
      angle = std::acos(std::max(-1.0, std::min(1.0, cosv))) * 180.0 / M_PI;
      turn_angles.push_back(angle);
      out.t += 1;
      if (angle > 90 + 1e-6) out.z += 1;
      if (prev_turn) out.s += 1;
    }
    prev_turn = turn;
  }
  if (turn_angles.size() >= 2) {
    double mean = 0;
    for (double a : turn_angles) mean += a;
    mean /= turn_angles.size();
    double var = 0;
    for (double a : turn_angles) var += (a - mean) * (a - mean);
    out.m = std::sqrt(var / turn_angles.size());
  }
  return out;
}

}  // namespace exptest
