// Path metrics (algorithms.md §6, paper Formulas 7-10): lengths, turning statistics, CEV,
// closeness, weighted length L_w, redundancy R, and beyond the paper the clairvoyant bound B and
// the expected-length gap G. Lengths here are in metres (cell units times resolution) unless a name
// says cells.
//
// Thread-safety: pure functions.
#pragma once

#include <vector>

#include "rescueplan/core/grid.h"

namespace rescueplan {

// Turning statistics of one path (algorithms.md §6). Angles in degrees in [0, 180], computed as
// atan2(|a x b|, a . b); a vertex with angle > 1e-9 is a turn, and a sharp turn when the angle
// exceeds 90 by more than 1e-9 (so a right angle is never sharp through rounding).
struct TurnStats {
  int turns = 0;               // T: number of turning vertices.
  int sharp_turns = 0;         // Z: turns with angle > 90 degrees.
  double angle_std = 0;        // M: population std of the turn angles over turning vertices
                               //    (0 when T < 2), degrees.
  int consecutive_turns = 0;   // S: turning vertices j whose vertex j-1 is a turn too.
  std::vector<double> angles;  // Angle at every interior vertex j = 1 .. k-1 (0 for straight).
};
TurnStats ComputeTurnStats(const Path& path, int cols);

// CEV = 0.2 T' + 0.3 Z' + 0.2 M' + 0.3 S' with X' min-max normalised over `set` (algorithms.md §6);
// 0 for a component where max == min. Returns one CEV per entry of `set`, in order.
std::vector<double> ComputeCev(const std::vector<TurnStats>& set);

// Closeness (Formula 7): C = L_obs - L_opt (metres) and CP = (1 - C / L_opt) * 100 (percent).
// L_opt = 0 (no valid request has it) gives CP 100 when C == 0, else 0, never a division by 0.
struct Closeness {
  double c = 0;
  double percent = 0;
};
Closeness ComputeCloseness(double obs_length, double opt_length);

// Population mean and std of values (0, 0 for an empty list).
void MeanStd(const std::vector<double>& values, double* mean, double* std_dev);

// L_w (Formula 9) = sum_i w_i * L(obs_path_i). NaN when the two lists differ in size.
double WeightedLength(const std::vector<double>& weights, const std::vector<double>& obs_lengths);
// R (Formula 10) = (L_w - L) / L * 100; can be negative. 0 when L <= 0.
double Redundancy(double weighted_length, double planning_length);
// B = sum_i w_i * L(opt_path_i). NaN when the two lists differ in size.
double ClairvoyantBound(const std::vector<double>& weights, const std::vector<double>& opt_lengths);
// G = (L_w - B) / B * 100. 0 when B <= 0.
double ExpectedLengthGap(double weighted_length, double bound);

}  // namespace rescueplan
