// The posterior of a prior model (prior_model.h) given observed cells, fresh worlds drawn from
// it, and the mixture of the K given hypotheses with those draws (algorithms.md §10.14).
//
// Conditioning. Obstacles are independent a priori. An observed-free cell means no obstacle
// covering it is present; an observed-blocked cell means at least one covering obstacle is
// present, unless the cell is fixed. Free observations force obstacles absent (they factorise);
// each remaining blocked cell is a clause "one of these obstacles is present". Unit clauses force
// their obstacle present. The rest splits into connected components (obstacles linked by sharing
// a clause), independent a posteriori:
// - a component of at most PosteriorOptions::max_exact_obstacles obstacles is enumerated
//   exactly (marginals, evidence, and exact draws);
// - a larger one is sampled: Gibbs for draws and marginals (Rao-Blackwellised), sequential
//   importance sampling for its evidence.
// An observation the model cannot explain (a fixed cell or a cell under a p = 1 obstacle seen
// free; a cell seen blocked that no possible obstacle covers once the free observations are
// applied) is "unexplained": it is dropped from the conditioning, counted, and makes the model's
// likelihood 0 in the mixture. Draws always agree with every observation because the world of a
// draw has the observed cells overlaid (posterior draws agree with every explained one by
// themselves).
//
// Determinism: the posterior depends only on the final overlay (the latest value per cell), not
// on the order of the history; draws depend on it and the seed only (SplitMix64, rng.h; order of
// the draws documented at DrawPresence). The same build gives the same draws; another platform's
// exp/log could differ in a last bit, which only matters at a sampling boundary.
//
// Thread-safety: a Posterior is immutable after Create; its const methods may run concurrently.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/prior_model.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"

namespace rescueplan {

struct CellObservation {
  CellIndex cell = 0;
  bool blocked = false;  // true: seen blocked, false: seen free
};

// Largest component PosteriorOptions::max_exact_obstacles may allow (2^24 states: 2 MB of
// flags, about 0.1 s).
inline constexpr int kMaxExactObstacles = 24;

struct PosteriorOptions {
  // Components of at most this many obstacles are enumerated (2^n states: 2^n bits of flags
  // plus O(2^(n/2)) doubles); 0 .. kMaxExactObstacles. Default 20 (128 KB; see
  // algorithms.md §10.14 for the time).
  int max_exact_obstacles = 20;
  // Gibbs (sampled components): sweeps discarded before the first state is used, >= 0.
  int gibbs_burn_in_sweeps = 200;
  // Gibbs: sweeps between two draws, >= 1.
  int gibbs_thinning_sweeps = 10;
  // Gibbs: sweeps averaged for the marginals Create reports, >= 1. At the default, a chain of
  // 22 coupled obstacles is within 0.02 of its exact marginals (posterior_test).
  int marginal_sweeps = 10000;
  // Sequential importance sampling: particles for a sampled component's evidence, >= 1.
  int evidence_particles = 2000;
  // Work cap per sampled component, in obstacle updates (>= 1): Create runs at most
  // max(1, cap / obstacles) marginal sweeps and as many evidence particles, so a component of
  // 10,000 obstacles gets 2,000 of each at the default (20,000,000, about 0.5 s).
  std::int64_t max_component_updates = 20000000;
  // Seed of the generator used by Create (marginals and evidence of sampled components).
  std::uint64_t seed = 1;
};

class Posterior {
 public:
  // kInvalidArgument: an observed cell outside the model's grid, or an option out of range.
  // The stop check is polled between components.
  static Result<Posterior> Create(std::shared_ptr<const PriorModel> model,
                                  std::span<const CellObservation> history,
                                  const PosteriorOptions& options = {},
                                  const StopCheck& stop = NeverStop());

  const PriorModel& model() const { return *model_; }
  // The overlay: the latest observation of each cell, ascending cell index.
  const std::vector<CellObservation>& observations() const { return observations_; }
  // P(obstacle j present | explained observations), obstacle_count() entries.
  const std::vector<double>& marginals() const { return marginals_; }
  // ln P(explained observations) under the model; exact when evidence_exact().
  double log_evidence() const { return log_evidence_; }
  bool evidence_exact() const { return sampled_components_ == 0; }
  int unexplained() const { return unexplained_; }
  int exact_components() const { return exact_components_; }
  int sampled_components() const { return sampled_components_; }
  int largest_component() const { return largest_component_; }

  // n worlds (presence vectors of obstacle_count() bytes, 1 = present) drawn from the
  // posterior; kInvalidArgument when n < 0. Draw order, from one SplitMix64(seed): components
  // in order of their lowest obstacle, each producing its n states (exact: two uniforms per
  // draw; sampled: a Gibbs chain from all-present, burn-in, then a state every thinning sweeps,
  // one uniform per obstacle per sweep); then, for draw 0 .. n-1, every unconstrained obstacle
  // in ascending order (one uniform, present when u < p). Memory n x obstacle_count() bytes.
  Result<std::vector<std::vector<std::uint8_t>>> DrawPresence(int n, std::uint64_t seed) const;
  // The world of one draw: the model's world (PriorModel::WorldGrid) with every observation
  // overlaid, so it agrees with all of them.
  Grid WorldGrid(std::span<const std::uint8_t> present) const;

  // Bytes held (component tables included).
  std::size_t MemoryBytes() const;

  struct Component;  // defined in posterior.cpp

 private:
  std::shared_ptr<const PriorModel> model_;
  PosteriorOptions options_;
  std::vector<CellObservation> observations_;
  std::vector<double> marginals_;
  // Per obstacle: 0 free (drawn from its prior), 1 forced present, 2 forced absent, 3 in a
  // component.
  std::vector<std::uint8_t> state_;
  std::vector<std::shared_ptr<const Component>> components_;
  double log_evidence_ = 0;
  int unexplained_ = 0;
  int exact_components_ = 0, sampled_components_ = 0, largest_component_ = 0;
};

// The mixture prior pi = a * sum_i w_i delta(H_i) + (1 - a) * model, conditioned on the
// posterior's observations: hypothesis i keeps a * w_i if it agrees with every observation
// (else 0), the model gets (1 - a) * exp(log_evidence) (0 when an observation is unexplained),
// normalised. When every term is 0, the model gets 1 (its draws still agree with everything).
struct MixtureWeights {
  std::vector<double> hypothesis;  // per input hypothesis, 0 when contradicted
  std::vector<bool> consistent;    // agrees with every observation
  double model = 0;                // the model's share, split evenly over its draws
};

// kInvalidArgument: hypotheses_share outside [0, 1] or not finite, map set and model of
// different sizes.
Result<MixtureWeights> ComputeMixtureWeights(const MapSet& maps, const Posterior& posterior,
                                             double hypotheses_share);

struct MixtureOptions {
  double hypotheses_share = 0.5;  // a: prior mass of the K hypotheses, in [0, 1]
  int draws = 8;                  // worlds drawn from the posterior, 0 .. kMaxHypotheses
  std::uint64_t seed = 1;         // seed of the draws
};

// The working set: the consistent hypotheses (their names and mixture weights) followed by the
// draws ("draw1", ...; model weight / draws each), hypotheses with weight 0 left out, draws
// limited to kMaxHypotheses minus the hypotheses kept. MapSet::Create's statuses.
Result<MapSet> BuildMixtureMapSet(const MapSet& maps, const Posterior& posterior,
                                  const MixtureOptions& options);

}  // namespace rescueplan
