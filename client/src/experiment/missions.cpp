// The mission experiment (see missions.h). Draw order of scenario i (Rng seeded with
// DeriveSeed(seed, i)), repeated per re-draw: K UniformInt(min_hypotheses, max_hypotheses),
// density level UniformInt(0, 2), the prior (MakeObstaclePrior on side x side, no corridor, no
// keep-free zone, probabilities in [0.1, 0.9]), the generator seed Next(); re-drawn when fewer
// than min_hypotheses remain after merging. Then up to kPairTries start/goal pairs (start row,
// start col, goal row, goal col, each UniformInt over the grid) until one is free in every
// hypothesis, at octile distance >= side / 2, and passes ValidateRequest. Then truth (a): one
// Uniform01 u, the first hypothesis whose running weight sum exceeds u (the last one if rounding
// leaves u above the sum). Then truth (b): up to kFreshTries fresh worlds, each one Uniform01 per
// uncertain obstacle in prior order (present when u < p), until start and goal are free and
// connected in it; re-drawn from the top when none is.
#include "rescueplan/client/experiment/missions.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <thread>

#include "rescueplan/client/experiment/rng.h"
#include "rescueplan/client/experiment/scenarios.h"
#include "rescueplan/core/astar.h"
#include "rescueplan/core/hypotheses.h"

namespace rescueplan::client::experiment {
namespace {

constexpr int kFreshTries = 50;

bool DrawPair(const MapSet& maps, int side, Rng& rng, Cell* start, Cell* goal) {
  const Grid& any = maps.any_blocked();
  for (int t = 0; t < kPairTries; ++t) {
    Cell s{rng.UniformInt(0, side - 1), rng.UniformInt(0, side - 1)};
    Cell e{rng.UniformInt(0, side - 1), rng.UniformInt(0, side - 1)};
    if (any.Blocked(s.row, s.col) || any.Blocked(e.row, e.col)) continue;
    if (MoveDistance(e.row - s.row, e.col - s.col, Connectivity::kEight) < side / 2.0) continue;
    if (!ValidateRequest(maps, s, e, SearchOptions()).ok()) continue;
    *start = s;
    *goal = e;
    return true;
  }
  return false;
}

int DrawByWeight(const MapSet& maps, Rng& rng) {
  const double u = rng.Uniform01();
  double sum = 0;
  for (int i = 0; i < maps.size(); ++i) {
    sum += maps.weight(i);
    if (u < sum) return i;
  }
  return maps.size() - 1;
}

bool Connected(const Grid& g, Cell s, Cell e) {
  if (g.Blocked(s.row, s.col) || g.Blocked(e.row, e.col)) return false;
  AStar astar;
  return astar.Search(g, g.Index(s), g.Index(e), SearchOptions()).ok();
}

bool DrawFreshTruth(const HypothesisPrior& prior, Cell s, Cell e, Rng& rng, Grid* truth) {
  for (int t = 0; t < kFreshTries; ++t) {
    Grid g = prior.fixed;
    for (const UncertainObstacle& o : prior.obstacles)
      if (rng.Uniform01() < o.probability)
        for (int c : o.cells) g.SetBlocked(c, true);
    if (Connected(g, s, e)) {
      *truth = std::move(g);
      return true;
    }
  }
  return false;
}

int EqualHypothesis(const MapSet& maps, const Grid& g) {
  for (int i = 0; i < maps.size(); ++i)
    if (maps.grid(i).data() == g.data()) return i;
  return -1;
}

MissionStrategy Strategy(MissionStrategyKind k) {
  MissionStrategy s;
  s.kind = k;
  s.gamma = 1.0;
  return s;
}

Status CheckOptions(const MissionSuiteOptions& o) {
  if (o.count < 1) return Status::InvalidArgument("mission count must be >= 1");
  if (o.threads < 1) return Status::InvalidArgument("mission threads must be >= 1");
  if (o.side < 8) return Status::InvalidArgument("mission side must be >= 8");
  if (o.min_hypotheses < 2 || o.max_hypotheses < o.min_hypotheses ||
      o.max_hypotheses > kMaxHypotheses)
    return Status::InvalidArgument("mission hypotheses must satisfy 2 <= min <= max <= 64");
  if (o.radii.empty()) return Status::InvalidArgument("mission suite needs at least one radius");
  for (int r : o.radii)
    if (r < 1)
      return Status::InvalidArgument("sensor radius must be >= 1, got " + std::to_string(r));
  return Status::Ok();
}

// Every mission of one scenario, in slot order.
Result<MissionScenarioOutcome> RunScenario(const MissionSuiteOptions& o, int index) {
  Result<MissionCase> c = MakeMissionCase(o, index);
  if (!c.ok()) return c.status();
  MissionScenarioOutcome out;
  out.index = index;
  out.hypotheses = c->maps->size();
  out.density = c->density;
  out.redraws = c->redraws;
  out.fresh_equals = c->fresh_equals;
  const auto& variants = MissionVariants();
  out.missions.resize(std::size_t(kTruthSourceCount) * o.radii.size() * variants.size());
  for (int t = 0; t < kTruthSourceCount; ++t)
    for (std::size_t r = 0; r < o.radii.size(); ++r)
      for (std::size_t v = 0; v < variants.size(); ++v) {
        Result<MissionResult> m = SimulateMission(MissionInputFor(*c, t, o.radii[r], variants[v]));
        if (!m.ok())
          return Status(m.status().code(), "mission scenario " + std::to_string(index) + ", " +
                                               TruthSourceName(t) + ", radius " +
                                               std::to_string(o.radii[r]) + ", " +
                                               variants[v].label + ": " + m.status().message());
        out.missions[MissionSlot(o, t, int(r), int(v))] = Summarise(*m);
      }
  return out;
}

}  // namespace

const char* TruthSourceName(int t) {
  return t == kTruthFromHypotheses ? "drawn from the hypotheses" : "fresh from the prior";
}

const std::vector<MissionVariant>& MissionVariants() {
  static const std::vector<MissionVariant> kVariants = {
      {"freespace", Strategy(MissionStrategyKind::kFreeSpace), kDefaultMismatchFactor},
      {"most likely", Strategy(MissionStrategyKind::kMostLikely), kDefaultMismatchFactor},
      {"pessimistic", Strategy(MissionStrategyKind::kPessimistic), kDefaultMismatchFactor},
      {"fused(1.0)", Strategy(MissionStrategyKind::kFused), kDefaultMismatchFactor},
      {"exact", Strategy(MissionStrategyKind::kExact), kDefaultMismatchFactor},
      {"auto", Strategy(MissionStrategyKind::kAuto), kDefaultMismatchFactor},
      {"most likely (eps 0)", Strategy(MissionStrategyKind::kMostLikely), 0.0},
      {"pessimistic (eps 0)", Strategy(MissionStrategyKind::kPessimistic), 0.0},
      {"fused(1.0) (eps 0)", Strategy(MissionStrategyKind::kFused), 0.0},
      {"exact (eps 0)", Strategy(MissionStrategyKind::kExact), 0.0},
  };
  return kVariants;
}

Result<MissionCase> MakeMissionCase(const MissionSuiteOptions& o, int index) {
  Rng rng(DeriveSeed(o.seed, std::uint64_t(index)));
  for (int redraw = 0; redraw < kMaxRedraws; ++redraw) {
    MissionCase c;
    c.index = index;
    c.redraws = redraw;
    c.requested_hypotheses = rng.UniformInt(o.min_hypotheses, o.max_hypotheses);
    c.density = rng.UniformInt(0, 2);
    Result<MapSet> maps =
        DrawScenarioMaps(o.side, c.density, c.requested_hypotheses, o.samples, rng, &c.prior);
    if (!maps.ok())
      return Status(maps.status().code(),
                    "mission scenario " + std::to_string(index) + ": " + maps.status().message());
    if (maps->size() < o.min_hypotheses) continue;
    if (!DrawPair(*maps, o.side, rng, &c.start, &c.goal)) continue;
    c.truth_hypothesis = DrawByWeight(*maps, rng);
    c.truth[kTruthFromHypotheses] = maps->grid(c.truth_hypothesis);
    if (!DrawFreshTruth(c.prior, c.start, c.goal, rng, &c.truth[kTruthFresh])) continue;
    c.fresh_equals = EqualHypothesis(*maps, c.truth[kTruthFresh]);
    c.maps = std::make_shared<const MapSet>(std::move(*maps));
    return c;
  }
  return Status::FailedPrecondition("mission scenario " + std::to_string(index) +
                                    ": no usable scenario after " + std::to_string(kMaxRedraws) +
                                    " re-draws");
}

MissionInput MissionInputFor(const MissionCase& c, int truth, int radius,
                             const MissionVariant& variant, bool record_trace) {
  MissionInput in;
  in.maps = c.maps;
  in.truth = c.truth[truth];
  in.start = c.start;
  in.goal = c.goal;
  in.sensor.radius = radius;
  in.strategy = variant.strategy;
  in.mismatch_factor = variant.eps;
  in.record_trace = record_trace;
  return in;
}

MissionOutcome Summarise(const MissionResult& r) {
  MissionOutcome o;
  o.reached_goal = r.reached_goal;
  o.step_bound_hit = r.step_bound_hit;
  o.excess = r.reached_goal && r.optimal_length > 0 ? r.driven_length / r.optimal_length - 1 : 0;
  o.steps = r.steps;
  o.replans = r.replans;
  o.deaths = int(r.deaths.size());
  o.belief_fallback_plans = r.belief_fallback_plans;
  return o;
}

int MissionSlot(const MissionSuiteOptions& o, int truth, int radius_index, int variant) {
  return (truth * int(o.radii.size()) + radius_index) * int(MissionVariants().size()) + variant;
}

MissionRow SummariseRow(const MissionSuiteResult& res, int truth, int radius_index, int variant) {
  MissionRow row;
  const int slot = MissionSlot(res.options, truth, radius_index, variant);
  const int ref = MissionSlot(res.options, truth, radius_index, 0);
  std::vector<double> excess;
  for (const MissionScenarioOutcome& s : res.scenarios) {
    const MissionOutcome& m = s.missions[slot];
    const MissionOutcome& f = s.missions[ref];
    ++row.missions;
    row.bound_hits += m.step_bound_hit;
    row.with_belief_fallback += m.belief_fallback_plans > 0;
    if (m.reached_goal) {
      ++row.reached;
      excess.push_back(100 * m.excess);
    }
    if (m.reached_goal && f.reached_goal) {
      row.wins += m.excess < f.excess - kCostEpsilon;
      row.losses += m.excess > f.excess + kCostEpsilon;
    } else if (m.reached_goal != f.reached_goal) {
      row.wins += m.reached_goal;
      row.losses += f.reached_goal;
    }
  }
  row.excess = ComputeGapStats(std::move(excess));
  return row;
}

Result<MissionSuiteResult> RunMissionSuite(const MissionSuiteOptions& options) {
  if (Status s = CheckOptions(options); !s.ok()) return s;
  MissionSuiteResult res;
  res.options = options;
  res.options.progress = nullptr;
  res.scenarios.resize(options.count);
  std::vector<Status> errors(options.count, Status::Ok());
  std::atomic<int> next{0}, done{0};
  std::mutex progress_mutex;
  auto worker = [&]() {
    for (;;) {
      const int i = next.fetch_add(1);
      if (i >= options.count) return;
      Result<MissionScenarioOutcome> r = RunScenario(options, i);
      if (r.ok()) res.scenarios[i] = std::move(*r);
      else errors[i] = r.status();
      const int d = done.fetch_add(1) + 1;
      if (options.progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        options.progress(d, options.count);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::min(options.threads, options.count); ++t) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  for (const Status& s : errors)
    if (!s.ok()) return s;
  const int nv = int(MissionVariants().size());
  for (int t = 0; t < kTruthSourceCount; ++t)
    for (int r = 0; r < int(options.radii.size()); ++r)
      for (int v = 0; v < nv; ++v) res.rows.push_back(SummariseRow(res, t, r, v));
  return res;
}

void PickFigureMission(const MissionSuiteResult& res, int* scenario, int* radius, int* variant) {
  const int ri = int(res.options.radii.size()) / 2;
  *radius = res.options.radii[ri];
  *variant = 4;  // exact, soft
  *scenario = 0;
  const int slot = MissionSlot(res.options, kTruthFresh, ri, *variant);
  const int ref = MissionSlot(res.options, kTruthFresh, ri, 0);
  for (const MissionScenarioOutcome& s : res.scenarios)
    if (s.missions[slot].deaths >= 2 &&
        std::fabs(s.missions[slot].excess - s.missions[ref].excess) > kCostEpsilon) {
      *scenario = s.index;
      return;
    }
}

}  // namespace rescueplan::client::experiment
