// The sensor model and the closed-loop SimulateMission (mission.h).
#include "rescueplan/core/mission.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <string>
#include <utility>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/cell_text.h"

namespace rescueplan {

namespace {

using Clock = std::chrono::steady_clock;

// Whether every cell strictly between `a` and `b` on the Bresenham line is free in `truth`.
bool LineOfSight(const Grid& truth, Cell a, Cell b) {
  int r = a.row, c = a.col;
  const int dr = std::abs(b.row - a.row), dc = -std::abs(b.col - a.col);
  const int sr = a.row < b.row ? 1 : -1, sc = a.col < b.col ? 1 : -1;
  int err = dr + dc;
  while (true) {
    const int e2 = 2 * err;
    if (e2 >= dc) {
      err += dc;
      r += sr;
    }
    if (e2 <= dr) {
      err += dr;
      c += sc;
    }
    if (r == b.row && c == b.col) return true;
    if (truth.Blocked(r, c)) return false;
  }
}

Status ValidateMission(const MissionInput& in) {
  if (!in.maps) return Status::InvalidArgument("mission needs a map set");
  const MapSet& m = *in.maps;
  if (in.truth.rows() != m.rows() || in.truth.cols() != m.cols())
    return Status::InvalidArgument("true map is " + std::to_string(in.truth.rows()) + " x " +
                                   std::to_string(in.truth.cols()) + ", the map set " +
                                   std::to_string(m.rows()) + " x " + std::to_string(m.cols()));
  const std::string size = std::to_string(m.rows()) + " x " + std::to_string(m.cols());
  if (!in.truth.Inside(in.start))
    return Status::InvalidArgument("start " + FormatCell(in.start) + " is outside the " + size +
                                   " grid");
  if (!in.truth.Inside(in.goal))
    return Status::InvalidArgument("goal " + FormatCell(in.goal) + " is outside the " + size +
                                   " grid");
  if (in.start == in.goal)
    return Status::InvalidArgument("start equals goal " + FormatCell(in.goal));
  if (in.sensor.radius < 1)
    return Status::InvalidArgument("sensor radius must be >= 1 cell, got " +
                                   std::to_string(in.sensor.radius));
  if (in.step_bound < 0)
    return Status::InvalidArgument("step bound must be >= 0, got " + std::to_string(in.step_bound));
  if (!std::isfinite(in.mismatch_factor) || in.mismatch_factor < 0 || in.mismatch_factor >= 1)
    return Status::InvalidArgument("mismatch factor must be finite and in [0, 1), got " +
                                   std::to_string(in.mismatch_factor));
  if (!std::isfinite(in.strategy.gamma) || in.strategy.gamma < 1)
    return Status::InvalidArgument("strategy.gamma must be finite and >= 1, got " +
                                   std::to_string(in.strategy.gamma));
  if (!(in.commit_margin >= 0 && in.commit_margin < 1))
    return Status::InvalidArgument("commit margin must be in [0, 1), got " +
                                   std::to_string(in.commit_margin));
  if (Status s = ValidateOptions(in.options); !s.ok()) return s;
  if (in.truth.Blocked(in.start.row, in.start.col))
    return Status::FailedPrecondition("start " + FormatCell(in.start) +
                                      " is blocked in the true map");
  if (in.truth.Blocked(in.goal.row, in.goal.col))
    return Status::FailedPrecondition("goal " + FormatCell(in.goal) +
                                      " is blocked in the true map");
  return Status::Ok();
}

// The loop's state: belief, fields, current plan and the outputs.
class Mission {
 public:
  Mission(const MissionInput& in, const StopCheck& stop, Belief belief)
      : in_(in),
        stop_(stop),
        belief_(std::move(belief)),
        cols_(in.maps->cols()),
        plan_stamp_(in.maps->cells(), 0),
        plan_last_(in.maps->cells(), -1) {}

  Status Run(MissionResult* out);

 private:
  const MissionInput& in_;
  const StopCheck& stop_;
  Belief belief_;
  BeliefFields fields_;
  int cols_;
  Cell robot_;
  MissionPlan plan_;
  std::size_t pos_ = 0;  // robot's index in plan_.path
  // Remaining-path lookup: cell -> last index in plan_.path, valid when its stamp is current.
  std::vector<std::uint32_t> plan_stamp_;
  std::vector<int> plan_last_;
  std::uint32_t stamp_ = 0;
  MissionResult* out_ = nullptr;

  int Index(Cell c) const { return c.row * cols_ + c.col; }
  Cell CellOf(int i) const { return {i / cols_, i % cols_}; }
  Status ObserveHere(std::vector<CellChange>* changes);
  // Plans again; whether the new plan replaces the current one is the commitment rule's (first
  // plan and forced replans always adopt it).
  Status Replan(bool forced);
  bool NearRemainingPath(const std::vector<CellChange>& changes) const;
  bool NextStepKnownLegal() const;
  bool RemainderContradicted() const;
  template <class Passable>
  bool MoveAllowed(Cell a, Cell b, Passable passable) const;
};

Status Mission::ObserveHere(std::vector<CellChange>* changes) {
  const BeliefSnapshot before = belief_.Snapshot();
  Result<ObserveResult> r = belief_.Observe(Sense(in_.truth, robot_, in_.sensor));
  if (!r.ok()) return Status::Internal("mission observation rejected: " + r.status().message());
  *changes = std::move(r->changes);
  if (changes->empty()) return Status::Ok();
  const MapSet& m = *in_.maps;
  for (int i = 0; i < m.size(); ++i) {
    if (!before.hypotheses[i].consistent || belief_.wrong(i) == 0) continue;
    for (const CellChange& ch : *changes) {
      if (m.grid(i).Blocked(ch.index) != (ch.after == CellKnowledge::kBlocked)) {
        out_->deaths.push_back({i, out_->steps, robot_, CellOf(ch.index)});
        break;
      }
    }
  }
  if (in_.record_trace)
    out_->trace.push_back({out_->steps, belief_.known_cells(), belief_.PosteriorWeights()});
  const Clock::time_point t0 = Clock::now();
  Status s = fields_.Update(belief_, *changes, stop_);
  out_->planning_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  return s;
}

Status Mission::Replan(bool forced) {
  const Clock::time_point t0 = Clock::now();
  Result<MissionPlan> p =
      PlanUnderBelief(belief_, robot_, in_.goal, in_.strategy, in_.options, &fields_, stop_);
  if (!p.ok()) return p.status();
  if (p->belief_fallback) ++out_->belief_fallback_plans;
  if (p->strategy_fallback) ++out_->strategy_fallback_plans;
  const bool first = plan_.path.empty();
  if (!first) {
    // The commitment rule (algorithms.md §10.10).
    forced = forced || RemainderContradicted();
    if (in_.commit && !forced) {
      const Path remainder(plan_.path.begin() + std::ptrdiff_t(pos_), plan_.path.end());
      Result<double> current = ExpectedLengthUnderBelief(belief_, remainder, in_.goal,
                                                         in_.options.search, &fields_, stop_);
      if (!current.ok()) return current.status();
      if (!(p->expected_length < (1 - in_.commit_margin) * *current - kCostEpsilon)) {
        out_->planning_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
        return Status::Ok();  // keep the current plan
      }
    }
    ++out_->plan_switches;
    if (forced) ++out_->forced_switches;
  }
  out_->planning_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  plan_ = std::move(p).value();
  pos_ = 0;
  ++stamp_;
  for (std::size_t j = 0; j < plan_.path.size(); ++j) {
    plan_stamp_[plan_.path[j]] = stamp_;
    plan_last_[plan_.path[j]] = int(j);
  }
  return Status::Ok();
}

// A change on a remaining path cell or one of its 8 neighbours.
bool Mission::NearRemainingPath(const std::vector<CellChange>& changes) const {
  const int rows = in_.maps->rows();
  for (const CellChange& ch : changes) {
    const Cell c = CellOf(ch.index);
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        const int r = c.row + dr, k = c.col + dc;
        if (r < 0 || k < 0 || r >= rows || k >= cols_) continue;
        const int v = r * cols_ + k;
        if (plan_stamp_[v] == stamp_ && plan_last_[v] >= int(pos_)) return true;
      }
  }
  return false;
}

// The move a -> b under the move model and the corner rule (CornerRulePasses), with `passable`
// deciding each cell: known free for a step the robot takes, not known blocked for a plan that
// is still possible. Both side cells of a diagonal are inside: each shares a row or column with
// a or b.
template <class Passable>
bool Mission::MoveAllowed(Cell a, Cell b, Passable passable) const {
  const int dr = b.row - a.row, dc = b.col - a.col;
  if (std::abs(dr) > 1 || std::abs(dc) > 1 || (dr == 0 && dc == 0)) return false;
  if (dr != 0 && dc != 0 && in_.options.search.connectivity == Connectivity::kFour) return false;
  if (!passable(b.row, b.col)) return false;
  if (dr == 0 || dc == 0) return true;
  return CornerRulePasses(true, passable(a.row + dr, a.col), passable(a.row, a.col + dc),
                          in_.options.search.allow_corner_cutting);
}

// The current plan is contradicted: some move of its remainder is known illegal.
bool Mission::RemainderContradicted() const {
  auto not_known_blocked = [&](int r, int c) {
    return belief_.Known(r * cols_ + c) != CellKnowledge::kBlocked;
  };
  for (std::size_t j = pos_; j + 1 < plan_.path.size(); ++j)
    if (!MoveAllowed(CellOf(plan_.path[j]), CellOf(plan_.path[j + 1]), not_known_blocked))
      return true;
  return false;
}

bool Mission::NextStepKnownLegal() const {
  if (pos_ + 1 >= plan_.path.size()) return false;
  auto known_free = [&](int r, int c) {
    return belief_.Known(r * cols_ + c) == CellKnowledge::kFree;
  };
  return MoveAllowed(robot_, CellOf(plan_.path[pos_ + 1]), known_free);
}

Status Mission::Run(MissionResult* out) {
  out_ = out;
  robot_ = in_.start;
  out->driven.push_back(Index(robot_));
  Result<BeliefFields> f = BeliefFields::Create(belief_, in_.goal, in_.options.search, stop_);
  if (!f.ok()) return f.status();
  fields_ = std::move(f).value();
  if (in_.record_trace) out->trace.push_back({0, 0, belief_.PosteriorWeights()});
  std::vector<CellChange> changes;
  if (Status s = ObserveHere(&changes); !s.ok()) return s;
  if (Status s = Replan(true); !s.ok()) return s;
  std::vector<int> visits(in_.maps->cells(), 0);
  visits[std::size_t(Index(robot_))] = 1;
  out->max_cell_visits = 1;
  const int bound = in_.step_bound > 0 ? in_.step_bound : 4 * int(in_.maps->cells());
  while (!(robot_ == in_.goal)) {
    if (out->steps >= bound) {
      out->step_bound_hit = true;
      break;
    }
    if (stop_) {
      if (Status s = stop_(); !s.ok()) return s;
    }
    if (!NextStepKnownLegal()) {
      if (Status s = Replan(true); !s.ok()) return s;
      ++out->replans;
      if (!NextStepKnownLegal())
        return Status::Internal("mission: the new plan's first step from " + FormatCell(robot_) +
                                " is not known to be legal");
    }
    robot_ = CellOf(plan_.path[++pos_]);
    out->driven.push_back(Index(robot_));
    ++out->steps;
    out->max_cell_visits = std::max(out->max_cell_visits, ++visits[std::size_t(Index(robot_))]);
    if (robot_ == in_.goal) break;
    if (Status s = ObserveHere(&changes); !s.ok()) return s;
    if (in_.replan == ReplanRule::kEveryStep || NearRemainingPath(changes) ||
        !NextStepKnownLegal()) {
      if (Status s = Replan(!NextStepKnownLegal()); !s.ok()) return s;
      ++out->replans;
    }
  }
  out->reached_goal = robot_ == in_.goal;
  out->final_weights = belief_.PosteriorWeights();
  return Status::Ok();
}

}  // namespace

Observation Sense(const Grid& truth, Cell robot, const SensorModel& sensor) {
  Observation obs;
  const int r = sensor.radius;
  const long long limit = (long long)r * (r + 1);
  for (int dr = -r; dr <= r; ++dr) {
    for (int dc = -r; dc <= r; ++dc) {
      if ((long long)dr * dr + (long long)dc * dc > limit) continue;
      const Cell c{robot.row + dr, robot.col + dc};
      if (!truth.Inside(c)) continue;
      if (!(dr == 0 && dc == 0) && !LineOfSight(truth, robot, c)) continue;
      (truth.Blocked(c.row, c.col) ? obs.blocked_cells : obs.free_cells).push_back(c);
    }
  }
  return obs;
}

Result<MissionResult> SimulateMission(const MissionInput& input, const StopCheck& stop) {
  if (Status s = ValidateMission(input); !s.ok()) return s;
  const int cols = input.maps->cols();
  const int start = input.start.row * cols + input.start.col;
  const int goal = input.goal.row * cols + input.goal.col;
  AStar astar;
  Result<SearchResult> opt = astar.Search(input.truth, start, goal, input.options.search, stop);
  if (!opt.ok()) {
    if (opt.status().code() != StatusCode::kNotFound) return opt.status();
    return Status::FailedPrecondition("goal " + FormatCell(input.goal) +
                                      " cannot be reached from the start " +
                                      FormatCell(input.start) + " in the true map");
  }
  Result<Belief> belief = Belief::Create(input.maps, input.mismatch_factor);
  if (!belief.ok()) return belief.status();
  MissionResult result;
  Mission mission(input, stop, std::move(belief).value());
  if (Status s = mission.Run(&result); !s.ok()) return s;
  const double res = input.maps->resolution();
  result.driven_length = PathLengthCells(result.driven, cols) * res;
  result.optimal_length = opt->length * res;
  result.ratio = result.optimal_length > 0 ? result.driven_length / result.optimal_length : 0;
  return result;
}

}  // namespace rescueplan
