// The strategies report (algorithms.md §6-7). One PlanContext per call holds what every strategy of
// the report shares: opt_path_i, B, the distance fields (computed once, only when the replan repair
// or the exact strategy needs them) and the search workspaces, so N repairs of M strategies
// allocate per-node state once. Strategies are computed at most once per call and reused: auto's
// candidates are the baselines' own results when both are asked for.
#include "rescueplan/core/strategies.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <utility>

#include "rescueplan/core/astar.h"
#include "rescueplan/core/cell_text.h"
#include "rescueplan/core/exact.h"
#include "rescueplan/core/fused_astar.h"
#include "rescueplan/core/repair.h"

namespace rescueplan {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The gammas auto always tries and the baselines always list (algorithms.md §7, paper section 4.3).
constexpr double kStandardGammas[3] = {1.0, 1.2, 1.4};
// Two gammas name the same strategy when they are this close (labels print to 1e-10).
constexpr double kGammaEpsilon = 1e-12;

bool AbortsPlan(const Status& s) {
  return s.code() == StatusCode::kDeadlineExceeded || s.code() == StatusCode::kCancelled;
}

bool SameStrategy(const StrategySpec& a, const StrategySpec& b) {
  if (a.kind != b.kind) return false;
  if (a.kind == StrategyKind::kFused) return std::fabs(a.gamma - b.gamma) <= kGammaEpsilon;
  if (a.kind == StrategyKind::kMapK) return a.map_index == b.map_index;
  return true;
}

StrategySpec Spec(StrategyKind kind, int map_index = 0, double gamma = 1.0) {
  StrategySpec s;
  s.kind = kind;
  s.map_index = map_index;
  s.gamma = gamma;
  return s;
}

// Shared state of one Plan or EvaluatePath call.
class PlanContext {
 public:
  PlanContext(const MapSet& maps, const PlanOptions& options, int start, int goal,
              const StopCheck& stop)
      : maps_(maps), options_(options), start_(start), goal_(goal), stop_(stop) {
    weights_.reserve(maps.size());
    for (int i = 0; i < maps.size(); ++i) weights_.push_back(maps.weight(i));
  }

  const MapSet& maps() const { return maps_; }
  const PlanOptions& options() const { return options_; }
  const StopCheck& stop() const { return stop_; }
  int start() const { return start_; }
  int goal() const { return goal_; }
  double bound() const { return bound_; }
  const std::vector<Path>& opt_paths() const { return opt_paths_; }
  const std::vector<double>& opt_lengths() const { return opt_lengths_; }
  AStar& astar() { return astar_; }
  FusedAStar& fused() { return fused_; }

  // opt_path_i (traditional A* on each hypothesis, found by ValidateRequest's reachability
  // check) and B (algorithms.md §6).
  Status SetOptimal(std::vector<SearchResult> optimal) {
    if (int(optimal.size()) != maps_.size())
      return Status::Internal("ValidateRequest returned " + std::to_string(optimal.size()) +
                              " optimal paths for " + std::to_string(maps_.size()) + " hypotheses");
    const double res = maps_.resolution();
    for (SearchResult& r : optimal) {
      opt_lengths_.push_back(r.length * res);
      opt_paths_.push_back(std::move(r.path));
    }
    bound_ = ClairvoyantBound(weights_, opt_lengths_);
    return Status::Ok();
  }

  // The distance-to-goal field of every hypothesis, computed on first use and shared by the
  // replan repair and the exact strategy.
  Result<const std::vector<std::vector<double>>*> Fields() {
    if (fields_.empty()) {
      std::vector<const Grid*> grids;
      for (int i = 0; i < maps_.size(); ++i) grids.push_back(&maps_.grid(i));
      Result<std::vector<std::vector<double>>> f =
          DistanceFields(grids, goal_, options_.search, stop_);
      if (!f.ok()) return f.status();
      fields_ = std::move(f).value();
    }
    return &fields_;
  }

  // Fills every figure of `out` from its planning path: repair for every hypothesis, lengths,
  // closeness, turns, L_w, R, G (algorithms.md §5-6). CEV is set later over the report's set.
  Status Score(StrategyResult& out) {
    const double res = maps_.resolution();
    const int cols = maps_.cols();
    const std::vector<std::vector<double>>* fields = nullptr;
    if (options_.repair == RepairRule::kReplan) {
      Result<const std::vector<std::vector<double>>*> f = Fields();
      if (!f.ok()) return f.status();
      fields = f.value();
    }
    out.planning_length = PathLengthCells(out.planning_path, cols) * res;
    out.planning_turns = ComputeTurnStats(out.planning_path, cols);
    out.per_hypothesis.clear();
    // Strategies often agree (map k and pessimistic, fused at 1.2 and 1.4): a planning path
    // repaired before is not repaired again.
    bool reused = false;
    for (const auto& [path, outcomes] : repaired_) {
      if (path == out.planning_path) {
        out.per_hypothesis = outcomes;
        reused = true;
        break;
      }
    }
    if (!reused) {
      out.per_hypothesis.resize(maps_.size());
      for (int i = 0; i < maps_.size(); ++i) {
        Result<RepairResult> r =
            RepairPath(maps_.grid(i), out.planning_path, options_.repair, options_.search, astar_,
                       fields ? &(*fields)[i] : nullptr, stop_);
        if (!r.ok()) {
          if (AbortsPlan(r.status())) return r.status();
          return Status(r.status().code(), out.label + ": repair for hypothesis " +
                                               std::to_string(i) + " '" + maps_.hypothesis(i).name +
                                               "': " + r.status().message());
        }
        HypothesisOutcome& h = out.per_hypothesis[i];
        h.obs_path = std::move(r->obs_path);
        h.obs_length = r->length * res;
        h.conflicts = r->conflicts;
        h.closeness = ComputeCloseness(h.obs_length, opt_lengths_[i]);
        h.turns = ComputeTurnStats(h.obs_path, cols);
        h.cev = 0;
      }
      repaired_.emplace_back(out.planning_path, out.per_hypothesis);
    }
    std::vector<double> obs_lengths(maps_.size());
    std::vector<double> percents(maps_.size());
    for (int i = 0; i < maps_.size(); ++i) {
      obs_lengths[i] = out.per_hypothesis[i].obs_length;
      percents[i] = out.per_hypothesis[i].closeness.percent;
    }
    out.weighted_length = WeightedLength(weights_, obs_lengths);
    out.redundancy = Redundancy(out.weighted_length, out.planning_length);
    out.gap = ExpectedLengthGap(out.weighted_length, bound_);
    MeanStd(percents, &out.closeness_mean, &out.closeness_std);
    return Status::Ok();
  }

  // Plans and scores one non-auto strategy. The returned Result fails only when the whole plan
  // must stop (stop check, internal error); a strategy without a path is an OK Result whose
  // StrategyResult::status says why.
  Result<StrategyResult> Run(const StrategySpec& spec) {
    const Clock::time_point t0 = Clock::now();
    StrategyResult out;
    out.spec = spec;
    out.label = StrategyLabel(spec);
    const SearchOptions& so = options_.search;
    Status no_path;  // Set when the search legitimately found nothing.
    switch (spec.kind) {
      case StrategyKind::kFused: {
        Result<FusedResult> r = fused_.Search(maps_, start_, goal_, so, spec.gamma, stop_);
        if (r.ok()) {
          out.planning_path = std::move(r->planning_path);
          out.expansions = r->expansions;
        } else if (r.status().code() == StatusCode::kNotFound) {
          no_path = Status::NotFound("no " + out.label + " path: " + r.status().message());
        } else {
          return r.status();
        }
        break;
      }
      case StrategyKind::kMapK:
      case StrategyKind::kOptimistic:
      case StrategyKind::kPessimistic: {
        const Grid& grid = spec.kind == StrategyKind::kMapK         ? maps_.grid(spec.map_index)
                           : spec.kind == StrategyKind::kOptimistic ? maps_.fixed()
                                                                    : maps_.any_blocked();
        Result<SearchResult> r = astar_.Search(grid, start_, goal_, so, stop_);
        if (r.ok()) {
          out.planning_path = std::move(r->path);
          out.expansions = r->expansions;
        } else if (r.status().code() == StatusCode::kNotFound &&
                   spec.kind == StrategyKind::kPessimistic) {
          no_path = Status::NotFound(
              "no pessimistic path: with every random obstacle assumed blocked, the goal " +
              FormatCellIndex(goal_, maps_.cols()) + " cannot be reached from the start " +
              FormatCellIndex(start_, maps_.cols()));
        } else {
          if (AbortsPlan(r.status())) return r.status();
          // ValidateRequest proved map k (and so the optimistic world) connected.
          return Status::Internal(out.label + ": " + r.status().ToString());
        }
        break;
      }
      case StrategyKind::kExact: {
        Result<const std::vector<std::vector<double>>*> f = Fields();
        if (!f.ok()) return f.status();
        Result<ExactResult> r =
            ExactPlan(maps_, start_, goal_, so, options_.exact_state_budget, f.value(), stop_);
        if (r.ok()) {
          out.planning_path = std::move(r->planning_path);
          out.expansions = r->expansions;
        } else if (r.status().code() == StatusCode::kResourceExhausted ||
                   r.status().code() == StatusCode::kNotFound) {
          no_path = r.status();
        } else {
          return r.status();
        }
        break;
      }
      case StrategyKind::kAuto:
        return Status::Internal("auto is composed by the report, not run as one search");
    }
    if (!no_path.ok()) {
      out.status = std::move(no_path);
      out.seconds = SecondsSince(t0);
      return out;
    }
    Status s = Score(out);
    if (!s.ok()) return s;
    out.seconds = SecondsSince(t0);
    return out;
  }

 private:
  const MapSet& maps_;
  const PlanOptions& options_;
  const int start_, goal_;
  const StopCheck& stop_;
  std::vector<double> weights_;
  std::vector<Path> opt_paths_;
  std::vector<double> opt_lengths_;
  double bound_ = 0;
  std::vector<std::vector<double>> fields_;
  // Planning paths already repaired, with their outcomes (CEV not yet set).
  std::vector<std::pair<Path, std::vector<HypothesisOutcome>>> repaired_;
  AStar astar_;
  FusedAStar fused_;
};

// Every strategy computed in one Plan call, each once.
class StrategyMemo {
 public:
  StrategyMemo(PlanContext& ctx, double requested_gamma)
      : ctx_(ctx), requested_gamma_(requested_gamma) {}

  // The result of `spec`, computed on first use. Fails only when the plan must stop.
  Result<const StrategyResult*> Get(const StrategySpec& spec) {
    for (const auto& r : done_)
      if (SameStrategy(r->spec, spec)) return r.get();
    Result<StrategyResult> r = spec.kind == StrategyKind::kAuto ? RunAuto(spec) : ctx_.Run(spec);
    if (!r.ok()) return r.status();
    done_.push_back(std::make_unique<StrategyResult>(std::move(r.value())));
    return done_.back().get();
  }

 private:
  // algorithms.md §7 auto: least L_w among its candidates. The candidate list is built fused first,
  // by ascending gamma, then map 1..N, optimistic, pessimistic, exact; a later candidate wins only
  // when its L_w is lower by more than 1e-9, so ties go to fused, then to the lower gamma, then
  // to the earlier candidate of that list.
  Result<StrategyResult> RunAuto(const StrategySpec& spec) {
    std::vector<StrategySpec> candidates = AutoCandidates(ctx_.maps().size(), requested_gamma_);
    const StrategyResult* best = nullptr;
    double seconds = 0;
    std::uint64_t expansions = 0;
    for (const StrategySpec& c : candidates) {
      Result<const StrategyResult*> r = Get(c);
      if (!r.ok()) return r.status();
      const StrategyResult* cand = r.value();
      seconds += cand->seconds;
      expansions += cand->expansions;
      if (!cand->status.ok()) continue;
      if (best == nullptr || cand->weighted_length < best->weighted_length - kCostEpsilon)
        best = cand;
    }
    StrategyResult out;
    if (best == nullptr) {
      out.spec = spec;
      out.label = StrategyLabel(spec);
      out.status = Status::NotFound("auto: no candidate strategy found a path");
    } else {
      out = *best;
      out.spec = spec;
      out.label = StrategyLabel(spec);
      out.auto_pick = best->label;
    }
    // What auto costs when run alone: every candidate's search and repair.
    out.seconds = seconds;
    out.expansions = expansions;
    return out;
  }

  static std::vector<StrategySpec> AutoCandidates(int n, double requested_gamma) {
    std::vector<double> gammas(std::begin(kStandardGammas), std::end(kStandardGammas));
    bool have = false;
    for (double g : gammas) have = have || std::fabs(g - requested_gamma) <= kGammaEpsilon;
    if (!have) {
      gammas.push_back(requested_gamma);
      std::sort(gammas.begin(), gammas.end());
    }
    std::vector<StrategySpec> out;
    for (double g : gammas) out.push_back(Spec(StrategyKind::kFused, 0, g));
    for (int k = 0; k < n; ++k) out.push_back(Spec(StrategyKind::kMapK, k));
    out.push_back(Spec(StrategyKind::kOptimistic));
    out.push_back(Spec(StrategyKind::kPessimistic));
    out.push_back(Spec(StrategyKind::kExact));
    return out;
  }

 private:
  PlanContext& ctx_;
  const double requested_gamma_;
  std::vector<std::unique_ptr<StrategyResult>> done_;
};

// The baselines' order: fused at the requested gamma, then 1.0 / 1.2 / 1.4 (duplicates skipped),
// map 1..N, optimistic, pessimistic, exact, auto.
std::vector<StrategySpec> BaselineOrder(int n, double requested_gamma) {
  std::vector<StrategySpec> out;
  out.push_back(Spec(StrategyKind::kFused, 0, requested_gamma));
  for (double g : kStandardGammas)
    if (std::fabs(g - requested_gamma) > kGammaEpsilon)
      out.push_back(Spec(StrategyKind::kFused, 0, g));
  for (int k = 0; k < n; ++k) out.push_back(Spec(StrategyKind::kMapK, k));
  out.push_back(Spec(StrategyKind::kOptimistic));
  out.push_back(Spec(StrategyKind::kPessimistic));
  out.push_back(Spec(StrategyKind::kExact));
  out.push_back(Spec(StrategyKind::kAuto));
  return out;
}

// CEV over the report's set (algorithms.md §6): every obs_path of every strategy with a path,
// auto's pick counted once (auto copies its pick's values when the pick is in the report).
void AssignCev(PlanReport& report) {
  std::vector<StrategyResult*> all;
  all.push_back(&report.primary);
  for (StrategyResult& b : report.baselines) all.push_back(&b);

  std::vector<TurnStats> set;
  std::vector<StrategyResult*> members;
  StrategyResult* auto_result = nullptr;
  const StrategyResult* auto_pick = nullptr;
  for (StrategyResult* r : all) {
    if (!r->status.ok()) continue;
    if (r->spec.kind == StrategyKind::kAuto) {
      auto_result = r;
      continue;
    }
    members.push_back(r);
  }
  if (auto_result != nullptr) {
    for (StrategyResult* r : members)
      if (r->label == auto_result->auto_pick) auto_pick = r;
    if (auto_pick == nullptr) members.push_back(auto_result);
  }
  std::size_t paths = 0;
  for (StrategyResult* r : members)
    for (const HypothesisOutcome& h : r->per_hypothesis) {
      set.push_back(h.turns);
      ++paths;
    }
  const std::vector<double> cev = ComputeCev(set);
  std::size_t at = 0;
  std::string names;
  for (StrategyResult* r : members) {
    for (HypothesisOutcome& h : r->per_hypothesis) h.cev = cev[at++];
    if (!names.empty()) names += ", ";
    names += r->label;
  }
  report.cev_set = "CEV is min-max normalised over the " + std::to_string(paths) +
                   " obs_paths of the " + std::to_string(members.size()) + " strateg" +
                   (members.size() == 1 ? "y" : "ies") + " with a path in this report (" + names +
                   ")";
  if (auto_pick != nullptr) {
    for (std::size_t i = 0; i < auto_result->per_hypothesis.size(); ++i)
      auto_result->per_hypothesis[i].cev = auto_pick->per_hypothesis[i].cev;
    report.cev_set += "; auto takes the values of its pick " + auto_pick->label +
                      " instead of adding its paths twice";
  }
  report.cev_set += ".";
}

Status ValidateSpec(const MapSet& maps, const StrategySpec& spec) {
  switch (spec.kind) {
    case StrategyKind::kFused:
      if (!std::isfinite(spec.gamma) || spec.gamma < 1.0) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%g", spec.gamma);
        return Status::InvalidArgument(std::string("strategy.gamma must be finite and >= 1, got ") +
                                       buf);
      }
      return Status::Ok();
    case StrategyKind::kMapK:
      if (spec.map_index < 0 || spec.map_index >= maps.size())
        return Status::InvalidArgument(
            "strategy.map_index " + std::to_string(spec.map_index) +
            " is out of range: the map set has " + std::to_string(maps.size()) +
            " hypotheses (0-based index 0 .. " + std::to_string(maps.size() - 1) + ")");
      return Status::Ok();
    case StrategyKind::kOptimistic:
    case StrategyKind::kPessimistic:
    case StrategyKind::kExact:
    case StrategyKind::kAuto: return Status::Ok();
  }
  return Status::InvalidArgument("strategy.kind " + std::to_string(int(spec.kind)) +
                                 " is not a known strategy");
}

}  // namespace

std::string StrategyLabel(const StrategySpec& spec) {
  switch (spec.kind) {
    case StrategyKind::kFused: {
      char buf[48];
      // One decimal when that is exact ("fused(1.0)", "fused(1.2)"), else enough digits to tell
      // two gammas apart.
      const double tenths = std::round(spec.gamma * 10.0) / 10.0;
      if (std::isfinite(spec.gamma) && std::fabs(tenths - spec.gamma) <= 1e-9)
        std::snprintf(buf, sizeof buf, "fused(%.1f)", spec.gamma);
      else std::snprintf(buf, sizeof buf, "fused(%.10g)", spec.gamma);
      return buf;
    }
    case StrategyKind::kMapK: return "map" + std::to_string(spec.map_index + 1);
    case StrategyKind::kOptimistic: return "optimistic";
    case StrategyKind::kPessimistic: return "pessimistic";
    case StrategyKind::kExact: return "exact";
    case StrategyKind::kAuto: return "auto";
  }
  return "unknown(" + std::to_string(int(spec.kind)) + ")";
}

double RequestedGamma(const PlanRequest& request) {
  return request.strategy.kind == StrategyKind::kFused ? request.strategy.gamma
                                                       : request.options.gamma;
}

Result<PlanReport> Plan(const MapSet& maps, const PlanRequest& request, const StopCheck& stop) {
  const Clock::time_point t0 = Clock::now();
  const StopCheck& check = OrNeverStop(stop);
  if (Status s = ValidateOptions(request.options); !s.ok()) return s;
  if (Status s = ValidateSpec(maps, request.strategy); !s.ok()) return s;
  std::vector<SearchResult> optimal;
  if (Status s = ValidateRequest(maps, request.start, request.goal, request.options.search, check,
                                 &optimal);
      !s.ok())
    return s;

  const int start = maps.fixed().Index(request.start);
  const int goal = maps.fixed().Index(request.goal);
  PlanContext ctx(maps, request.options, start, goal, check);
  if (Status s = ctx.SetOptimal(std::move(optimal)); !s.ok()) return s;

  PlanReport report;
  report.repair = request.options.repair;
  report.search = request.options.search;
  report.opt_paths = ctx.opt_paths();
  report.opt_lengths = ctx.opt_lengths();
  report.clairvoyant_bound = ctx.bound();

  const double gamma = RequestedGamma(request);
  StrategyMemo memo(ctx, gamma);

  StrategySpec primary_spec = request.strategy;
  if (primary_spec.kind == StrategyKind::kFused) primary_spec.gamma = gamma;
  Result<const StrategyResult*> primary = memo.Get(primary_spec);
  if (!primary.ok()) return primary.status();
  if (!primary.value()->status.ok()) return primary.value()->status;
  report.primary = *primary.value();
  report.primary.spec = request.strategy;

  if (request.include_baselines) {
    for (const StrategySpec& spec : BaselineOrder(maps.size(), gamma)) {
      if (SameStrategy(spec, primary_spec)) continue;
      Result<const StrategyResult*> r = memo.Get(spec);
      if (!r.ok()) return r.status();
      report.baselines.push_back(*r.value());
    }
  }
  AssignCev(report);
  report.seconds = SecondsSince(t0);
  return report;
}

Result<StrategyResult> EvaluatePath(const MapSet& maps, const Path& path,
                                    const PlanOptions& options, const StopCheck& stop) {
  const StopCheck& check = OrNeverStop(stop);
  if (Status s = ValidateOptions(options); !s.ok()) return s;
  if (path.empty()) return Status::InvalidArgument("path is empty: it needs at least 2 cells");
  const Grid& fixed = maps.fixed();
  const int cells = int(maps.cells());
  for (std::size_t j = 0; j < path.size(); ++j)
    if (path[j] < 0 || path[j] >= cells)
      return Status::InvalidArgument("path cell " + std::to_string(j) + " (index " +
                                     std::to_string(path[j]) + ") is outside the " +
                                     std::to_string(maps.rows()) + " x " +
                                     std::to_string(maps.cols()) + " grid");
  if (path.size() < 2)
    return Status::InvalidArgument("path has 1 cell " + FormatCellIndex(path[0], maps.cols()) +
                                   ": it needs at least 2 (start and goal)");
  const bool four = options.search.connectivity == Connectivity::kFour;
  for (std::size_t j = 1; j < path.size(); ++j) {
    const Cell a = fixed.CellOf(path[j - 1]);
    const Cell b = fixed.CellOf(path[j]);
    const int dr = b.row - a.row, dc = b.col - a.col;
    const std::string step = "path step " + std::to_string(j) + " " +
                             FormatCellIndex(path[j - 1], maps.cols()) + " -> " +
                             FormatCellIndex(path[j], maps.cols());
    if ((dr == 0 && dc == 0) || dr < -1 || dr > 1 || dc < -1 || dc > 1 ||
        (four && dr != 0 && dc != 0))
      return Status::InvalidArgument(step + " is not a move of the " +
                                     ConnectivityName(options.search.connectivity) +
                                     "-connected model (cells must be neighbours)");
    if (fixed.Blocked(path[j])) return Status::InvalidArgument(step + " enters a fixed obstacle");
    // A diagonal squeezed between fixed obstacles is illegal in every hypothesis.
    if (!fixed.MoveLegal(a.row, a.col, dr, dc, options.search.allow_corner_cutting))
      return Status::InvalidArgument(step + " cuts a corner of a fixed obstacle");
  }
  std::vector<SearchResult> optimal;
  if (Status s = ValidateRequest(maps, fixed.CellOf(path.front()), fixed.CellOf(path.back()),
                                 options.search, check, &optimal);
      !s.ok())
    return s;

  const Clock::time_point t0 = Clock::now();
  PlanContext ctx(maps, options, path.front(), path.back(), check);
  if (Status s = ctx.SetOptimal(std::move(optimal)); !s.ok()) return s;
  StrategyResult out;
  out.label = "evaluated";
  out.planning_path = path;
  if (Status s = ctx.Score(out); !s.ok()) return s;
  std::vector<TurnStats> set;
  for (const HypothesisOutcome& h : out.per_hypothesis) set.push_back(h.turns);
  const std::vector<double> cev = ComputeCev(set);
  for (std::size_t i = 0; i < cev.size(); ++i) out.per_hypothesis[i].cev = cev[i];
  out.seconds = SecondsSince(t0);
  return out;
}

double ClairvoyantBound(const MapSet& maps, const StrategyResult& result) {
  if (result.per_hypothesis.empty()) return 0.0;
  std::vector<double> weights, opt_lengths;
  for (std::size_t i = 0; i < result.per_hypothesis.size() && int(i) < maps.size(); ++i) {
    const HypothesisOutcome& o = result.per_hypothesis[i];
    weights.push_back(maps.weight(int(i)));
    opt_lengths.push_back(o.obs_length - o.closeness.c);
  }
  return ClairvoyantBound(weights, opt_lengths);
}

}  // namespace rescueplan
