// Scenario making for the experiments (algorithms.md §8-9): an obstacle-level prior generator
// (fixed wall segments and blocks, plus uncertain "rubble" rectangles and "collapsed wall"
// segments, each present with a probability), the paper look-alike map sets built from it with
// fixed seeds and the core hypothesis generator, and the scenario folders (manifest.json + one
// MovingAI .map file per hypothesis) they are committed as, read back with the client's manifest
// loader.
//
// Everything here is deterministic: the same code and seeds give byte-identical files on every
// platform (rng.h says why the standard distributions are not used).
// Thread-safety: pure functions; each call owns its random generator.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rescueplan/client/experiment/rng.h"
#include "rescueplan/core/grid.h"
#include "rescueplan/core/hypotheses.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/status.h"

namespace rescueplan::client::experiment {

// Drawing a random scenario (the suite and the mission experiment): at most kMaxRedraws map sets
// are drawn for one scenario, and at most kPairTries start/goal pairs for one map set.
inline constexpr int kMaxRedraws = 20;
inline constexpr int kPairTries = 200;

// One planning query of a scenario (0-based cells).
struct ScenarioQuery {
  std::string name;
  Cell start;
  Cell goal;
};

// A map set with its queries, as committed under scenarios/<name>/.
struct Scenario {
  std::string name;   // Folder name, e.g. "base".
  std::string label;  // The manifest's label (one line saying what it is).
  MapSet maps;
  std::vector<ScenarioQuery> queries;
};

// Parameters of the obstacle-level prior (algorithms.md §8: obstacles are objects, not lone cells).
struct PriorParams {
  int rows = 50;
  int cols = 50;
  // Share of cells the fixed obstacles should cover (walls first, then small blocks), in [0, 1).
  double fixed_density = 0.12;
  // Share of cells the uncertain obstacles should cover (cells not already fixed), in [0, 1).
  double uncertain_density = 0.08;
  // Share of the fixed cells that go into wall segments; the rest are 1..3 x 1..3 blocks.
  double wall_share = 0.7;
  // Each fixed wall gets, with this chance, an uncertain "collapsed wall" continuing it.
  double collapse_share = 0.5;
  // Probability of presence of each uncertain obstacle: uniform in [p_min, p_max], rounded to
  // a multiple of 0.05.
  double p_min = 0.2;
  double p_max = 0.7;
  // Cells that no obstacle may cover, with every cell within Chebyshev distance keep_free_radius
  // of them (start and goal of the paper's queries).
  std::vector<Cell> keep_free;
  int keep_free_radius = 2;
  // When set, corridor_share of the free-standing uncertain obstacles are centred within
  // corridor_width cells of the segment corridor_from -> corridor_to ("random obstacles between
  // start and goal", as in the paper's figures); the rest anywhere.
  bool has_corridor = false;
  Cell corridor_from, corridor_to;
  int corridor_width = 6;
  double corridor_share = 0.6;
};

// Draws a prior from `rng` (the draw order is documented in scenarios.cpp and
// docs/decisions.md). Never fails: placements that would touch a keep-free zone are re-drawn a
// bounded number of times and then skipped, so a density may fall short on a crowded grid.
HypothesisPrior MakeObstaclePrior(const PriorParams& params, Rng& rng);

// How one paper look-alike map set is made.
struct PaperSetSpec {
  std::string name;              // Folder name.
  std::string label;             // Manifest label.
  PriorParams prior;             // Its prior (corridor and keep-free zones included).
  std::uint64_t prior_seed = 0;  // Seed of the Rng drawing the prior.
  GeneratorOptions generator;    // Samples, clusters (= number of weights) and generator seed.
  std::vector<double> weights;   // The paper's weights, largest first.
  std::vector<ScenarioQuery> queries;
};

// The specs of algorithms.md §9: "base" (base and swapped-ends queries), "large", "six".
std::vector<PaperSetSpec> PaperSetSpecs();

// Builds one map set: prior, GenerateHypotheses, then the paper's weights replace the
// generator's (hypotheses sorted by group size, largest first, stably, so the largest group takes
// the largest weight; named map1..mapN in that order). kFailedPrecondition when the generator
// gives fewer distinct hypotheses than weights, or when a query's start or goal is blocked or
// unreachable in some hypothesis (the message names the query, hypothesis and cell).
Result<Scenario> MakePaperScenario(const PaperSetSpec& spec);

// Every query of `scenario` passes the algorithms.md §2 request checks (ValidateRequest).
Status CheckQueries(const Scenario& scenario);

// Writes `dir`/manifest.json and `dir`/map<k>.map (creating `dir`).
Status WriteScenario(const Scenario& scenario, const std::string& dir);

// Reads `dir`/manifest.json with the client's manifest loader into a Scenario named after the
// folder.
Result<Scenario> LoadScenario(const std::string& dir);

// Makes every paper set into `out_dir`/<name>/; `written` (optional) gets the files written.
Status MakeScenarios(const std::string& out_dir, std::vector<std::string>* written);

}  // namespace rescueplan::client::experiment
