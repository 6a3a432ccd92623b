// Path metrics (algorithms.md §6, paper Formulas 7-10).
#include "rescueplan/core/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rescueplan {
namespace {

constexpr double kPi = 3.14159265358979323846;
// A vertex is a turn when its angle exceeds this (algorithms.md §6); the same tolerance keeps a
// right angle, whose atan2 value may round a hair above 90, from counting as sharp.
constexpr double kAngleEpsilon = 1e-9;

}  // namespace

TurnStats ComputeTurnStats(const Path& path, int cols) {
  TurnStats stats;
  if (path.size() < 3 || cols <= 0) return stats;
  const std::size_t k = path.size() - 1;
  stats.angles.resize(k - 1);
  std::vector<bool> is_turn(k + 1, false);
  double sum = 0;
  for (std::size_t j = 1; j < k; ++j) {
    const int r0 = path[j - 1] / cols, c0 = path[j - 1] % cols;
    const int r1 = path[j] / cols, c1 = path[j] % cols;
    const int r2 = path[j + 1] / cols, c2 = path[j + 1] % cols;
    const double ar = r1 - r0, ac = c1 - c0, br = r2 - r1, bc = c2 - c1;
    // atan2(|a x b|, a . b) is exact for collinear grid steps (cross product exactly 0), where
    // acos of a normalised dot product is not.
    const double cross = ar * bc - ac * br;
    const double dot = ar * br + ac * bc;
    const double angle = std::atan2(std::fabs(cross), dot) * (180.0 / kPi);
    stats.angles[j - 1] = angle;
    if (angle > kAngleEpsilon) {
      is_turn[j] = true;
      ++stats.turns;
      sum += angle;
      if (angle > 90.0 + kAngleEpsilon) ++stats.sharp_turns;
      if (is_turn[j - 1]) ++stats.consecutive_turns;  // is_turn[0] is false: c_0 is no vertex
    }
  }
  if (stats.turns >= 2) {
    const double mean = sum / stats.turns;
    double ss = 0;
    for (std::size_t j = 1; j < k; ++j)
      if (is_turn[j]) ss += (stats.angles[j - 1] - mean) * (stats.angles[j - 1] - mean);
    stats.angle_std = std::sqrt(ss / stats.turns);
  }
  return stats;
}

std::vector<double> ComputeCev(const std::vector<TurnStats>& set) {
  std::vector<double> cev(set.size(), 0.0);
  if (set.empty()) return cev;
  // One component at a time: X' = (X - min) / (max - min), 0 for all when max == min.
  auto add_component = [&](double weight, auto value_of) {
    double lo = value_of(set[0]), hi = lo;
    for (const TurnStats& t : set) {
      lo = std::min(lo, value_of(t));
      hi = std::max(hi, value_of(t));
    }
    if (!(hi > lo)) return;
    for (std::size_t p = 0; p < set.size(); ++p)
      cev[p] += weight * (value_of(set[p]) - lo) / (hi - lo);
  };
  add_component(0.2, [](const TurnStats& t) { return double(t.turns); });
  add_component(0.3, [](const TurnStats& t) { return double(t.sharp_turns); });
  add_component(0.2, [](const TurnStats& t) { return t.angle_std; });
  add_component(0.3, [](const TurnStats& t) { return double(t.consecutive_turns); });
  return cev;
}

Closeness ComputeCloseness(double obs_length, double opt_length) {
  Closeness c;
  c.c = obs_length - opt_length;
  // opt_length is > 0 for every valid request (start != goal); a zero reference gives 100 % when
  // the observed length matches it and 0 % otherwise rather than a division by zero.
  if (opt_length > 0) {
    c.percent = (1.0 - c.c / opt_length) * 100.0;
  } else {
    c.percent = c.c == 0 ? 100.0 : 0.0;
  }
  return c;
}

void MeanStd(const std::vector<double>& values, double* mean, double* std_dev) {
  double m = 0, s = 0;
  if (!values.empty()) {
    for (double v : values) m += v;
    m /= double(values.size());
    for (double v : values) s += (v - m) * (v - m);
    s = std::sqrt(s / double(values.size()));  // population std (paper Table 4)
  }
  if (mean != nullptr) *mean = m;
  if (std_dev != nullptr) *std_dev = s;
}

namespace {
// sum_i w_i x_i; NaN when the sizes differ, so that a caller's bug cannot pass as a number.
double WeightedSum(const std::vector<double>& weights, const std::vector<double>& values) {
  if (weights.size() != values.size()) return std::numeric_limits<double>::quiet_NaN();
  double sum = 0;
  for (std::size_t i = 0; i < weights.size(); ++i) sum += weights[i] * values[i];
  return sum;
}
}  // namespace

double WeightedLength(const std::vector<double>& weights, const std::vector<double>& obs_lengths) {
  return WeightedSum(weights, obs_lengths);
}

double Redundancy(double weighted_length, double planning_length) {
  if (!(planning_length > 0)) return 0.0;
  return (weighted_length - planning_length) / planning_length * 100.0;
}

double ClairvoyantBound(const std::vector<double>& weights,
                        const std::vector<double>& opt_lengths) {
  return WeightedSum(weights, opt_lengths);
}

double ExpectedLengthGap(double weighted_length, double bound) {
  if (!(bound > 0)) return 0.0;
  return (weighted_length - bound) / bound * 100.0;
}

}  // namespace rescueplan
