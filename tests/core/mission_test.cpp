// Tests of the sensor, the mission strategies and SimulateMission (mission.h): hand-built
// sensor and death cases, input errors, optimality where the world holds no surprise, and a
// seeded property test over random scenarios x every strategy x sensor radius 1 and 4 with the
// true map drawn from the hypotheses and freshly from the prior.
#include "rescueplan/core/mission.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/hypotheses.h"
#include "core_builders.h"

namespace rescueplan {
namespace {

using testing::TextGrid;

std::shared_ptr<const MapSet> Maps(const std::vector<Grid>& grids, const std::vector<double>& w) {
  MapSetInput in;
  in.rows = grids[0].rows();
  in.cols = grids[0].cols();
  in.normalise_weights = true;
  for (std::size_t i = 0; i < grids.size(); ++i) in.hypotheses.push_back({"", w[i], grids[i]});
  return std::make_shared<const MapSet>(testing::Valid(MapSet::Create(std::move(in))));
}

std::vector<MissionStrategy> AllStrategies() {
  return {{MissionStrategyKind::kFreeSpace, 1.0},   {MissionStrategyKind::kMostLikely, 1.0},
          {MissionStrategyKind::kPessimistic, 1.0}, {MissionStrategyKind::kFused, 1.0},
          {MissionStrategyKind::kFused, 1.4},       {MissionStrategyKind::kExact, 1.0},
          {MissionStrategyKind::kAuto, 1.0}};
}

std::set<std::pair<int, int>> Seen(const Observation& o) {
  std::set<std::pair<int, int>> s;
  for (Cell c : o.free_cells) s.insert({c.row, c.col});
  for (Cell c : o.blocked_cells) s.insert({c.row, c.col});
  return s;
}

// ------------------------------------------------------------------ sensor

TEST(Sense, RadiusOneSeesTheEightNeighboursAndItself) {
  const Grid truth = TextGrid({"#..", "...", "..#"});
  const Observation o = Sense(truth, {1, 1}, {1});
  EXPECT_EQ(Seen(o).size(), 9u);
  EXPECT_EQ(o.blocked_cells.size(), 2u);
  // At a corner only the inside cells.
  EXPECT_EQ(Seen(Sense(truth, {0, 2}, {1})).size(), 4u);
}

TEST(Sense, LineOfSightStopsBehindObstacles) {
  // Robot at (2,0); a wall cell at (2,2) hides (2,3) and (2,4) on the same row.
  const Grid truth = TextGrid({".....", ".....", "..#..", ".....", "....."});
  const std::set<std::pair<int, int>> s = Seen(Sense(truth, {2, 0}, {4}));
  EXPECT_TRUE(s.count({2, 1}));
  EXPECT_TRUE(s.count({2, 2}));   // the obstacle itself is seen
  EXPECT_FALSE(s.count({2, 3}));  // hidden
  EXPECT_FALSE(s.count({2, 4}));
  EXPECT_TRUE(s.count({0, 4}));  // 4 + 16 = 20 <= 4 * 5, the line passes above the wall
  // The disc of radius 4 from (0,0) on an open grid: (3,3) is 18 <= 20 and (4,2) is 20, seen;
  // (3,4) and (0,5) are 25 > 20, not.
  const Grid open(6, 6);
  const std::set<std::pair<int, int>> d = Seen(Sense(open, {0, 0}, {4}));
  EXPECT_TRUE(d.count({3, 3}));
  EXPECT_TRUE(d.count({4, 2}));
  EXPECT_FALSE(d.count({3, 4}));
  EXPECT_FALSE(d.count({0, 5}));
}

// ------------------------------------------------------------------ input errors

MissionInput SmallInput() {
  MissionInput in;
  const Grid g = TextGrid({".....", ".....", "....."});
  in.maps = Maps({g}, {1.0});
  in.truth = g;
  in.start = {1, 0};
  in.goal = {1, 4};
  return in;
}

TEST(SimulateMission, RejectsBadInput) {
  MissionInput in = SmallInput();
  in.truth = Grid(3, 4);
  EXPECT_EQ(SimulateMission(in).status().code(), StatusCode::kInvalidArgument);
  in = SmallInput();
  in.goal = {3, 0};
  EXPECT_EQ(SimulateMission(in).status().code(), StatusCode::kInvalidArgument);
  in = SmallInput();
  in.goal = in.start;
  EXPECT_EQ(SimulateMission(in).status().code(), StatusCode::kInvalidArgument);
  in = SmallInput();
  in.sensor.radius = 0;
  EXPECT_EQ(SimulateMission(in).status().code(), StatusCode::kInvalidArgument);
  in = SmallInput();
  in.mismatch_factor = 1.0;
  EXPECT_EQ(SimulateMission(in).status().code(), StatusCode::kInvalidArgument);
  in = SmallInput();
  in.step_bound = -1;
  EXPECT_EQ(SimulateMission(in).status().code(), StatusCode::kInvalidArgument);
  in = SmallInput();
  in.options.gamma = 0.5;
  EXPECT_EQ(SimulateMission(in).status().code(), StatusCode::kInvalidArgument);
  in = SmallInput();
  in.truth.SetBlocked(1, 4, true);
  Result<MissionResult> r = SimulateMission(in);
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("goal (row 1, col 4) is blocked in the true map"),
            std::string::npos);
  in = SmallInput();
  for (int row = 0; row < 3; ++row) in.truth.SetBlocked(row, 2, true);
  r = SimulateMission(in);
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("cannot be reached"), std::string::npos);
}

TEST(SimulateMission, StepBoundIsReported) {
  MissionInput in = SmallInput();
  in.step_bound = 2;
  Result<MissionResult> r = SimulateMission(in);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->step_bound_hit);
  EXPECT_FALSE(r->reached_goal);
  EXPECT_EQ(r->steps, 2);
  EXPECT_EQ(r->driven.size(), 3u);
}

// ------------------------------------------------------------------ hand-built missions

// A corridor world: the wall at column 3 has a gap at row 0 (h0) or row 4 (h1). The truth has
// the gap at row 4. The robot starts at (2,0) and must reach (2,6).
struct Corridor {
  Grid h0 = TextGrid({"...#...", "...#...", "...#...", "...#...", "...#..."});
  Grid h1 = h0, truth = h0;
  Corridor() {
    h0.SetBlocked(0, 3, false);
    h1.SetBlocked(4, 3, false);
    truth.SetBlocked(4, 3, false);
  }
  // The mission (2,0) -> (2,6) in `world`, h0 and h1 weighted w0 and w1, no mismatch (eps 0).
  MissionInput Mission(double w0, double w1, const Grid& world, const MissionStrategy& strategy,
                       int radius) const {
    MissionInput in;
    in.maps = Maps({h0, h1}, {w0, w1});
    in.truth = world;
    in.start = {2, 0};
    in.goal = {2, 6};
    in.strategy = strategy;
    in.sensor.radius = radius;
    in.mismatch_factor = 0.0;
    return in;
  }
};

TEST(SimulateMission, HypothesisDiesWhereTheSensorFirstContradictsIt) {
  Corridor w;
  MissionInput in = w.Mission(0.9, 0.1, w.truth, {MissionStrategyKind::kMostLikely, 1.0}, 1);
  Result<MissionResult> r = SimulateMission(in);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_TRUE(r->reached_goal);
  // h0 (the likely one) sends the robot up to the row-0 gap, which it sees blocked from row 1.
  ASSERT_EQ(r->deaths.size(), 1u);
  EXPECT_EQ(r->deaths[0].hypothesis, 0);
  EXPECT_EQ(r->deaths[0].cell, (Cell{0, 3}));
  EXPECT_LE(std::abs(r->deaths[0].robot.row - 0), 1);  // radius 1: seen from next to it
  EXPECT_LE(std::abs(r->deaths[0].robot.col - 3), 1);
  EXPECT_EQ(r->final_weights, (std::vector<double>{0.0, 1.0}));
  EXPECT_GE(r->replans, 1);
  EXPECT_GT(r->driven_length, r->optimal_length + 1.0);
  // The trace starts with the prior and ends with h0 eliminated.
  ASSERT_GE(r->trace.size(), 2u);
  EXPECT_NEAR(r->trace.front().weights[0], 0.9, 1e-12);
  EXPECT_EQ(r->trace.back().weights[0], 0.0);
  // Knowing the truth among the hypotheses (h1 likely) the robot drives the optimum.
  in.maps = Maps({w.h0, w.h1}, {0.1, 0.9});
  r = SimulateMission(in);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->driven_length, r->optimal_length, 1e-9);
  ASSERT_EQ(r->deaths.size(), 1u);  // h0 still dies, at its free gap (4,3), driven through
  EXPECT_EQ(r->deaths[0].hypothesis, 0);
  EXPECT_EQ(r->deaths[0].cell, (Cell{4, 3}));
}

TEST(SimulateMission, EveryHypothesisEliminatedFallsBackAndStillArrives) {
  Corridor w;
  // The truth's gap is at row 2, which neither hypothesis has; both die within the first steps.
  Grid truth = TextGrid({"...#...", "...#...", ".......", "...#...", "...#..."});
  for (MissionStrategy s : AllStrategies()) {
    const MissionInput in = w.Mission(0.5, 0.5, truth, s, 4);
    Result<MissionResult> r = SimulateMission(in);
    ASSERT_TRUE(r.ok()) << MissionStrategyLabel(s) << ": " << r.status().ToString();
    EXPECT_TRUE(r->reached_goal) << MissionStrategyLabel(s);
    EXPECT_EQ(r->deaths.size(), 2u) << MissionStrategyLabel(s);
    EXPECT_GE(r->belief_fallback_plans, 1) << MissionStrategyLabel(s);
    EXPECT_NEAR(r->driven_length, r->optimal_length, 1e-9) << MissionStrategyLabel(s);
  }
}

// ------------------------------------------------------------------ random scenarios

struct MissionScenario {
  HypothesisPrior prior;
  std::shared_ptr<const MapSet> maps;
  Cell start, goal;
};

// A prior of fixed cells and uncertain rectangles kept off start and goal, clustered into 2-4
// hypotheses by the project's generator.
bool MakeMissionScenario(std::mt19937_64& rng, int rows, int cols, MissionScenario* out) {
  auto below = [&rng](int n) { return int(rng() % std::uint64_t(n)); };
  MissionScenario s;
  s.prior.rows = rows;
  s.prior.cols = cols;
  s.start = {rows - 1 - below(3), below(3)};
  s.goal = {below(3), cols - 1 - below(3)};
  const int start = s.start.row * cols + s.start.col, goal = s.goal.row * cols + s.goal.col;
  s.prior.fixed = Grid(rows, cols);
  for (int c = 0; c < rows * cols; ++c)
    if (c != start && c != goal) s.prior.fixed.SetBlocked(c, below(100) < 10);
  const int obstacles = rows * cols / 40;
  for (int j = 0; j < obstacles; ++j) {
    UncertainObstacle o;
    std::vector<int> cells =
        RectangleCells(rows, cols, below(rows), below(cols), 1 + below(4), 1 + below(4));
    for (int c : cells)
      if (c != start && c != goal) o.cells.push_back(c);
    if (o.cells.empty()) continue;
    o.probability = 0.2 + 0.1 * below(6);
    s.prior.obstacles.push_back(std::move(o));
  }
  GeneratorOptions g;
  g.samples = 60;
  g.clusters = 2 + below(3);
  g.seed = rng();
  Result<MapSet> m = GenerateHypotheses(s.prior, g);
  if (!m.ok()) return false;
  s.maps = std::make_shared<const MapSet>(std::move(m).value());
  *out = std::move(s);
  return true;
}

// The true world: a hypothesis drawn by weight, or a fresh draw of every uncertain obstacle.
// False when the start cannot reach the goal in it.
bool DrawTruth(std::mt19937_64& rng, const MissionScenario& s, bool from_hypotheses, Grid* truth) {
  if (from_hypotheses) {
    double u = double(rng() >> 11) * 0x1.0p-53, acc = 0;
    int pick = s.maps->size() - 1;
    for (int i = 0; i < s.maps->size(); ++i)
      if ((acc += s.maps->weight(i)) > u) {
        pick = i;
        break;
      }
    *truth = s.maps->grid(pick);
  } else {
    *truth = s.prior.fixed;
    for (const UncertainObstacle& o : s.prior.obstacles)
      if (double(rng() >> 11) * 0x1.0p-53 < o.probability)
        for (int c : o.cells) truth->SetBlocked(c, true);
  }
  AStar a;
  const int cols = truth->cols();
  return a
      .Search(*truth, s.start.row * cols + s.start.col, s.goal.row * cols + s.goal.col,
              SearchOptions())
      .ok();
}

// The mission from s's start to its goal in `truth`, on s's hypotheses, with `strategy` and the
// sensor of radius `radius`.
MissionInput ScenarioMission(const MissionScenario& s, const Grid& truth,
                             const MissionStrategy& strategy, int radius) {
  MissionInput in;
  in.maps = s.maps;
  in.truth = truth;
  in.start = s.start;
  in.goal = s.goal;
  in.strategy = strategy;
  in.sensor.radius = radius;
  return in;
}

// Replays the mission with the test's own bookkeeping: before every step the target (and, for a
// diagonal without corner cutting, both side cells) must have been seen free.
void ExpectStepsWereKnownFree(const MissionInput& in, const MissionResult& r) {
  const int cols = in.truth.cols();
  std::vector<int> known(in.truth.size(), -1);
  auto see = [&](int cell) {
    for (Cell c : Sense(in.truth, {cell / cols, cell % cols}, in.sensor).free_cells)
      known[c.row * cols + c.col] = 0;
    for (Cell c : Sense(in.truth, {cell / cols, cell % cols}, in.sensor).blocked_cells)
      known[c.row * cols + c.col] = 1;
  };
  see(r.driven[0]);
  for (std::size_t j = 1; j < r.driven.size(); ++j) {
    const int a = r.driven[j - 1], b = r.driven[j];
    ASSERT_EQ(known[b], 0) << "step " << j << " into a cell not known free";
    const int dr = b / cols - a / cols, dc = b % cols - a % cols;
    if (dr != 0 && dc != 0 && !in.options.search.allow_corner_cutting) {
      ASSERT_EQ(known[a + dr * cols], 0) << "step " << j;
      ASSERT_EQ(known[a + dc], 0) << "step " << j;
    }
    see(b);
  }
}

void CheckMission(const MissionInput& in, const MissionResult& r, const std::string& what) {
  SCOPED_TRACE(what);
  const int cols = in.truth.cols();
  ASSERT_NE(r.reached_goal, r.step_bound_hit);
  ASSERT_FALSE(r.driven.empty());
  EXPECT_EQ(r.driven.front(), in.start.row * cols + in.start.col);
  EXPECT_EQ(int(r.driven.size()), r.steps + 1);
  if (r.reached_goal) {
    EXPECT_EQ(r.driven.back(), in.goal.row * cols + in.goal.col);
  }
  EXPECT_TRUE(PathLegal(in.truth, r.driven, in.options.search));
  ExpectStepsWereKnownFree(in, r);
  const double res = in.maps->resolution();
  EXPECT_NEAR(r.driven_length, PathLengthCells(r.driven, cols) * res, 1e-9);
  if (r.reached_goal) {
    EXPECT_GE(r.driven_length, r.optimal_length - 1e-9);
    EXPECT_NEAR(r.ratio, r.driven_length / r.optimal_length, 1e-12);
  }
  for (const HypothesisDeath& d : r.deaths)
    EXPECT_NE(in.maps->grid(d.hypothesis).Blocked(d.cell.row, d.cell.col),
              in.truth.Blocked(d.cell.row, d.cell.col));
  for (int i = 0; i < in.maps->size(); ++i)
    if (in.maps->grid(i).data() == in.truth.data()) {
      for (const HypothesisDeath& d : r.deaths) EXPECT_NE(d.hypothesis, i);
    }
  for (const BeliefTraceEntry& t : r.trace) {
    double sum = 0;
    for (double w : t.weights) sum += w;
    EXPECT_TRUE(std::fabs(sum - 1) < 1e-9 || sum == 0) << sum;
  }
}

TEST(MissionProperty, EveryStrategyArrivesLegallyOnRandomScenarios) {
  std::mt19937_64 rng(2025);
  int missions = 0, scenarios = 0;
  const double eps_cycle[3] = {0.1, 0.0, 0.3};
  for (int attempt = 0; attempt < 120 && scenarios < 60; ++attempt) {
    MissionScenario s;
    if (!MakeMissionScenario(rng, 12 + int(rng() % 9), 12 + int(rng() % 9), &s)) continue;
    const bool from_hypotheses = scenarios % 2 == 0;
    Grid truth;
    if (!DrawTruth(rng, s, from_hypotheses, &truth)) continue;
    ++scenarios;
    for (int radius : {1, 4}) {
      for (const MissionStrategy& strategy : AllStrategies()) {
        MissionInput in = ScenarioMission(s, truth, strategy, radius);
        in.mismatch_factor = eps_cycle[scenarios % 3];
        in.options.search.allow_corner_cutting = scenarios % 5 == 4;
        if (scenarios % 7 == 6) in.options.search.connectivity = Connectivity::kFour;
        Result<MissionResult> r = SimulateMission(in);
        const std::string what = "scenario " + std::to_string(scenarios) + " radius " +
                                 std::to_string(radius) + " " + MissionStrategyLabel(strategy) +
                                 (from_hypotheses ? " truth=hypothesis" : " truth=fresh");
        ASSERT_TRUE(r.ok()) << what << ": " << r.status().ToString();
        CheckMission(in, *r, what);
        EXPECT_TRUE(r->reached_goal) << what;  // the default bound is never needed here
        ++missions;
      }
    }
  }
  EXPECT_EQ(scenarios, 60);
  EXPECT_EQ(missions, 60 * 2 * int(AllStrategies().size()));
}

TEST(MissionProperty, FreeSpaceIsOptimalWhenTheTruthHoldsNoSurprise) {
  // The truth is the prior's fixed obstacles alone: exactly FREESPACE's known world, so every
  // plan stays optimal and the robot drives the optimum.
  std::mt19937_64 rng(7);
  int checked = 0;
  for (int attempt = 0; attempt < 40 && checked < 15; ++attempt) {
    MissionScenario s;
    if (!MakeMissionScenario(rng, 15 + int(rng() % 10), 15 + int(rng() % 10), &s)) continue;
    Grid truth = s.maps->fixed();
    AStar a;
    const int cols = truth.cols();
    if (!a.Search(truth, s.start.row * cols + s.start.col, s.goal.row * cols + s.goal.col,
                  SearchOptions())
             .ok())
      continue;
    for (int radius : {1, 4}) {
      const MissionInput in =
          ScenarioMission(s, truth, {MissionStrategyKind::kFreeSpace, 1.0}, radius);
      Result<MissionResult> r = SimulateMission(in);
      ASSERT_TRUE(r.ok()) << r.status().ToString();
      EXPECT_TRUE(r->reached_goal);
      EXPECT_NEAR(r->driven_length, r->optimal_length, 1e-9) << "attempt " << attempt;
    }
    ++checked;
  }
  EXPECT_EQ(checked, 15);
}

TEST(MissionProperty, EveryStrategyIsOptimalWhenTheOnlyHypothesisIsTheTruth) {
  std::mt19937_64 rng(8);
  int checked = 0;
  for (int attempt = 0; attempt < 40 && checked < 10; ++attempt) {
    MissionScenario s;
    if (!MakeMissionScenario(rng, 15, 18, &s)) continue;
    Grid truth;
    if (!DrawTruth(rng, s, true, &truth)) continue;
    auto single = Maps({truth}, {1.0});
    for (const MissionStrategy& strategy : AllStrategies()) {
      if (strategy.kind == MissionStrategyKind::kFreeSpace) continue;  // ignores hypotheses
      MissionInput in = ScenarioMission(s, truth, strategy, SensorModel().radius);
      in.maps = single;
      Result<MissionResult> r = SimulateMission(in);
      ASSERT_TRUE(r.ok()) << r.status().ToString();
      EXPECT_NEAR(r->driven_length, r->optimal_length, 1e-9) << MissionStrategyLabel(strategy);
    }
    ++checked;
  }
  EXPECT_EQ(checked, 10);
}

TEST(MissionProperty, PlansWithBeliefFieldsEqualPlansWithout) {
  // What a server cache relies on: incrementally kept fields give the very same plans.
  std::mt19937_64 rng(10);
  int compared = 0;
  for (int attempt = 0; attempt < 30 && compared < 12; ++attempt) {
    MissionScenario s;
    if (!MakeMissionScenario(rng, 14 + int(rng() % 10), 14 + int(rng() % 10), &s)) continue;
    Grid truth;
    if (!DrawTruth(rng, s, attempt % 2 == 0, &truth)) continue;
    Result<Belief> b = Belief::Create(s.maps, 0.1);
    ASSERT_TRUE(b.ok());
    Result<BeliefFields> f = BeliefFields::Create(*b, s.goal, SearchOptions());
    ASSERT_TRUE(f.ok());
    const int cols = truth.cols();
    for (int round = 0; round < 4; ++round) {
      // Observe around a random free cell of the truth and plan from there.
      int cell = int(rng() % truth.size());
      for (int k = 0; k < 50 && truth.Blocked(cell); ++k) cell = int(rng() % truth.size());
      if (truth.Blocked(cell)) continue;
      const Cell robot{cell / cols, cell % cols};
      Result<ObserveResult> r = b->Observe(Sense(truth, robot, {3}));
      ASSERT_TRUE(r.ok());
      ASSERT_TRUE(f->Update(*b, r->changes).ok());
      if (robot == s.goal) continue;
      for (const MissionStrategy& strategy : AllStrategies()) {
        Result<MissionPlan> with = PlanUnderBelief(*b, robot, s.goal, strategy, PlanOptions(), &*f);
        Result<MissionPlan> without = PlanUnderBelief(*b, robot, s.goal, strategy, PlanOptions());
        ASSERT_EQ(with.ok(), without.ok()) << with.status().ToString();
        if (!with.ok()) {
          EXPECT_EQ(with.status().code(), without.status().code());
          continue;
        }
        EXPECT_EQ(with->path, without->path) << MissionStrategyLabel(strategy);
        EXPECT_EQ(with->expected_length, without->expected_length);
        EXPECT_EQ(with->planner, without->planner);
      }
    }
    ++compared;
  }
  EXPECT_EQ(compared, 12);
  // Fields for another goal are refused.
  MissionScenario s;
  ASSERT_TRUE(MakeMissionScenario(rng, 10, 10, &s));
  Result<Belief> b = Belief::Create(s.maps, 0.1);
  Result<BeliefFields> f = BeliefFields::Create(*b, {0, 0}, SearchOptions());
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(PlanUnderBelief(*b, s.start, s.goal, {}, PlanOptions(), &*f).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(MissionProperty, SameInputSameMission) {
  std::mt19937_64 rng(9);
  MissionScenario s;
  ASSERT_TRUE(MakeMissionScenario(rng, 20, 20, &s));
  Grid truth;
  for (int k = 0; k < 20 && !DrawTruth(rng, s, false, &truth); ++k) {
  }
  for (const MissionStrategy& strategy : AllStrategies()) {
    const MissionInput in = ScenarioMission(s, truth, strategy, 3);
    Result<MissionResult> a = SimulateMission(in), b = SimulateMission(in);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a->driven, b->driven);
    EXPECT_EQ(a->replans, b->replans);
    EXPECT_EQ(a->final_weights, b->final_weights);
  }
}

// ------------------------------------------------------------------ near-dead hypotheses

// h0 is open; h1 has a random wall three cells thick (columns 10-12, rows 1..19) across the
// straight route, which the fused replacement rule (algorithms.md §4.3) cannot cross: inside it
// every move has cand_1 = +inf. h1 also blocks row 20, columns 0..9, which the robot then sees
// free: 10 wrong cells at eps 0.1 leave h1 a relative posterior of (0.1 / 0.9)^10 = 2.9e-10,
// above the 1e-12 negligible cut, so it is still used. Without the fused cut this near-dead
// hypothesis vetoes every way through the wall and fused detours round its end (29.5 instead
// of 22).
TEST(MissionPlanFused, ANearDeadHypothesisNeverMakesFusedDetour) {
  std::vector<std::string> open(21, std::string(23, '.'));
  std::vector<std::string> walled = open;
  for (int r = 1; r <= 19; ++r) walled[r][10] = walled[r][11] = walled[r][12] = '#';
  for (int c = 0; c <= 9; ++c) walled[20][c] = '#';
  auto maps = Maps({TextGrid(open), TextGrid(walled)}, {0.5, 0.5});
  Result<Belief> b = Belief::Create(maps, 0.1);
  ASSERT_TRUE(b.ok());
  Observation seen;
  for (int c = 0; c <= 9; ++c) seen.free_cells.push_back({20, c});
  ASSERT_TRUE(b->Observe(seen).ok());
  const BeliefSnapshot snap = b->Snapshot();
  ASSERT_FALSE(snap.hypotheses[1].negligible);
  ASSERT_LT(snap.hypotheses[1].weight, 1e-9);
  for (const MissionStrategy& s : {MissionStrategy{MissionStrategyKind::kFused, 1.0},
                                   MissionStrategy{MissionStrategyKind::kFused, 1.4}}) {
    Result<MissionPlan> p = PlanUnderBelief(*b, {10, 0}, {10, 22}, s, PlanOptions());
    ASSERT_TRUE(p.ok()) << p.status().ToString();
    EXPECT_EQ(p->use[1], HypothesisUse::kUsed);
    EXPECT_FALSE(p->strategy_fallback) << p->planner;
    EXPECT_NEAR(p->length, 22.0, 1e-9) << MissionStrategyLabel(s) << ": " << p->planner;
  }
}

// ------------------------------------------------------------------ commitment

// The commitment rule's guarantee (algorithms.md §10.10) on random fresh-truth scenarios: every
// mission ends at the goal within the step bound it never needs; every adopted replan follows an
// observation, so plan_switches <= replans; and no cell is stood on more than 1 + plan_switches
// times (the bound for plans whose paths are simple; it holds here for every strategy). Against the
// loop without the rule (commit = false, every replan adopted; what the loop did before it): over
// these missions the rule revisits no more in total, and fewer in some (where the old loop switched
// between plans of equal expected length). It is not better mission by mission: a kept plan can
// lead to a revisit the switch would have avoided.
TEST(MissionCommitment, RevisitsStayWithinTheBoundAndBelowTheLoopWithoutIt) {
  std::mt19937_64 rng(2026);
  int scenarios = 0, fewer = 0, total_with = 0, total_without = 0;
  for (int attempt = 0; attempt < 200 && scenarios < 14; ++attempt) {
    MissionScenario s;
    if (!MakeMissionScenario(rng, 60, 60, &s)) continue;
    Grid truth;
    if (!DrawTruth(rng, s, false, &truth)) continue;
    ++scenarios;
    for (const MissionStrategy& strategy : AllStrategies()) {
      MissionInput in = ScenarioMission(s, truth, strategy, 1);
      Result<MissionResult> with = SimulateMission(in);
      in.commit = false;
      Result<MissionResult> without = SimulateMission(in);
      ASSERT_TRUE(with.ok() && without.ok()) << with.status().ToString();
      SCOPED_TRACE(MissionStrategyLabel(strategy) + " scenario " + std::to_string(scenarios));
      EXPECT_TRUE(with->reached_goal);
      EXPECT_FALSE(with->step_bound_hit);
      EXPECT_LE(with->plan_switches, with->replans);
      EXPECT_LE(with->forced_switches, with->plan_switches);
      EXPECT_GE(with->max_cell_visits, 1);
      EXPECT_LE(with->max_cell_visits, 1 + with->plan_switches);
      std::map<int, int> visits;
      for (int c : with->driven) ++visits[c];
      int most = 0;
      for (const auto& [cell, n] : visits) most = std::max(most, n);
      EXPECT_EQ(with->max_cell_visits, most);
      total_with += with->max_cell_visits;
      total_without += without->max_cell_visits;
      if (with->max_cell_visits < without->max_cell_visits) ++fewer;
    }
  }
  EXPECT_EQ(scenarios, 14);
  EXPECT_GE(fewer, 1);
  EXPECT_LE(total_with, total_without);
}

TEST(MissionCommitment, RejectsABadMargin) {
  MissionInput in = SmallInput();
  in.commit_margin = 1.0;
  EXPECT_EQ(SimulateMission(in).status().code(), StatusCode::kInvalidArgument);
  in.commit_margin = -0.1;
  EXPECT_EQ(SimulateMission(in).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace rescueplan
