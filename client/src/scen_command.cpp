// `rescueplan scen MAP SCEN`: traditional A* on a MovingAI benchmark pair, compared with the
// file's optimal lengths within one unit of their last printed digit (algorithms.md §3). On the
// server the map becomes a one-hypothesis session and each query is a Plan with strategy map:1,
// whose opt_length is that traditional A*; --local runs core AStar directly.
//
// The precision rule, with its Berlin_1_256 reading (that file used sqrt(2) = 1.414213562), is
// core CheckScenLength (movingai.h, docs/decisions.md).
#include <cmath>
#include <iostream>

#include "rescueplan/client/commands.h"
#include "rescueplan/client/common.h"
#include "rescueplan/client/progress.h"
#include "rescueplan/core/astar.h"
#include "rescueplan/core/cell_text.h"
#include "rescueplan/core/movingai.h"
#include "rescueplan/v1/planner.grpc.pb.h"
#include "rescueplan/client/table.h"
#include "rescueplan/client/upload.h"

namespace rescueplan::client {
namespace {

struct ScenOptions {
  std::string map, scen;
  bool local = false;
  std::string address = DefaultAddress();
  double timeout = 60;
  std::size_t limit = 0;
  std::size_t stride = 1;
  bool quiet = false;
};

// The map and the queries to check (every stride-th, at most limit), all inside the map.
struct ScenInput {
  Grid grid;
  std::vector<ScenQuery> queries;
  std::vector<std::size_t> chosen;
};

Failure QueryFailure(const ScenOptions& o, std::size_t i, Failure f) {
  f.message = o.scen + ": query " + std::to_string(i) + ": " + f.message;
  return f;
}

// Phase 1: read the files and choose the queries.
Outcome LoadScen(const ScenOptions& o, ScenInput* in) {
  Result<Grid> grid = ReadMovingAiMap(o.map);
  if (!grid.ok()) return FromStatus(grid.status());
  Result<std::vector<ScenQuery>> queries = ReadMovingAiScen(o.scen);
  if (!queries.ok()) return FromStatus(queries.status());
  in->grid = std::move(grid).value();
  in->queries = std::move(queries).value();
  for (std::size_t i = 0; i < in->queries.size(); i += o.stride) {
    if (o.limit != 0 && in->chosen.size() >= o.limit) break;
    in->chosen.push_back(i);
  }
  for (std::size_t i : in->chosen) {
    const ScenQuery& q = in->queries[i];
    if (!in->grid.Inside(q.start) || !in->grid.Inside(q.goal))
      return Failure{"INVALID_ARGUMENT", o.scen + ": query " + std::to_string(i) +
                                             " has a start or goal outside the " +
                                             std::to_string(in->grid.rows()) + " x " +
                                             std::to_string(in->grid.cols()) + " map"};
  }
  return std::nullopt;
}

// Where the lengths come from: core AStar in-process, or Plan (map:1) on a one-hypothesis
// session of the server, whose opt_length is that traditional A*.
class ScenSolver {
 public:
  explicit ScenSolver(const ScenOptions& o) : o_(o) {}

  // Phase 2 (remote only): upload the map as a session.
  Outcome Connect(const Grid& grid) {
    if (o_.local) return std::nullopt;
    MapSource source;
    source.label = "scen " + o_.map;
    source.input.rows = grid.rows();
    source.input.cols = grid.cols();
    source.input.hypotheses.push_back(Hypothesis{"map", 1.0, grid});
    UploadSettings settings;
    settings.timeout_seconds = o_.timeout;
    UploadResult uploaded;
    auto channel = MakeChannel(o_.address);
    if (Outcome bad = UploadMapSource(channel, source, settings, &uploaded)) return bad;
    session_ = uploaded.session_id;
    stub_ = rescueplan::v1::PlannerService::NewStub(channel);
    return std::nullopt;
  }

  // The optimal length of query i and its path (for the precision rule).
  Outcome Solve(const Grid& grid, std::size_t i, const ScenQuery& q, double* length, Path* path) {
    *length = 0;
    path->clear();
    if (q.start == q.goal)
      return std::nullopt;  // Plan rejects start == goal (algorithms.md §2); 0 by definition.
    return o_.local ? SolveLocal(grid, i, q, length, path) : SolveRemote(grid, i, q, length, path);
  }

  std::string where() const { return o_.local ? "local" : "server session " + session_; }

 private:
  Outcome SolveLocal(const Grid& grid, std::size_t i, const ScenQuery& q, double* length,
                     Path* path) {
    Result<SearchResult> r =
        astar_.Search(grid, grid.Index(q.start), grid.Index(q.goal), SearchOptions());
    if (!r.ok()) return QueryFailure(o_, i, FromStatus(r.status()));
    *length = r->length;
    *path = std::move(r->path);
    return std::nullopt;
  }

  Outcome SolveRemote(const Grid& grid, std::size_t i, const ScenQuery& q, double* length,
                      Path* path) {
    rescueplan::v1::PlanRequest request;
    request.set_session_id(session_);
    request.mutable_start()->set_row(q.start.row);
    request.mutable_start()->set_col(q.start.col);
    request.mutable_goal()->set_row(q.goal.row);
    request.mutable_goal()->set_col(q.goal.col);
    request.set_strategy(rescueplan::v1::STRATEGY_MAP_K);
    request.set_map_index(0);
    rescueplan::v1::PlanResponse response;
    if (Outcome bad = CallRemote(*stub_, &rescueplan::v1::PlannerService::Stub::Plan, request,
                                 &response, o_.timeout))
      return QueryFailure(o_, i, *bad);
    if (response.hypotheses_size() != 1)
      return Failure{"INTERNAL", "server returned " + std::to_string(response.hypotheses_size()) +
                                     " hypothesis references, expected 1"};
    *length = response.hypotheses(0).opt_length();  // resolution 1: metres == cells.
    for (const auto& cell : response.hypotheses(0).opt_path())
      path->push_back(grid.Index(cell.row(), cell.col()));
    return std::nullopt;
  }

  const ScenOptions& o_;
  AStar astar_;
  std::string session_;
  std::unique_ptr<rescueplan::v1::PlannerService::Stub> stub_;
};

// Phase 3: every chosen query against the file's length; the table and the summary.
int RunScen(const ScenOptions& o) {
  ScenInput in;
  if (Outcome bad = LoadScen(o, &in)) return ReportFailure("scen", *bad);
  ScenSolver solver(o);
  if (Outcome bad = solver.Connect(in.grid)) return ReportFailure("scen", *bad);
  Table table({"query", "bucket", "start", "goal", "file", "ours", "diff", "verdict"});
  std::size_t mismatches = 0;
  double worst = 0;
  ProgressLine progress("scen", "queries");
  long long done = 0;
  for (std::size_t i : in.chosen) {
    progress.Update(done++, static_cast<long long>(in.chosen.size()));
    const ScenQuery& q = in.queries[i];
    double ours = 0;
    Path path;
    if (Outcome bad = solver.Solve(in.grid, i, q, &ours, &path)) return ReportFailure("scen", *bad);
    const ScenCheck check = CheckScenLength(q, path, in.grid.cols());
    const bool exact_ok = check.verdict == ScenVerdict::kMatch;
    const bool rounded_ok = check.verdict == ScenVerdict::kMatchRoundedSqrt2;
    worst = std::max(worst, check.error_units);
    if (!exact_ok && !rounded_ok) ++mismatches;
    if (!o.quiet || !(exact_ok || rounded_ok))
      table.AddRow({std::to_string(i), std::to_string(q.bucket), FormatCell(q.start),
                    FormatCell(q.goal), q.optimal_text, Fixed(ours, 8),
                    Fixed(ours - q.optimal_length, 8),
                    exact_ok ? "ok" : (rounded_ok ? "ok (file's sqrt2 1.414213562)" : "MISMATCH")});
  }
  progress.Update(done, static_cast<long long>(in.chosen.size()));
  progress.Finish();
  if (table.rows() > 0) std::cout << table.ToText();
  std::cout << in.chosen.size() << " queries checked (" << solver.where() << "), " << mismatches
            << " mismatches, largest |diff| " << Fixed(worst, 3)
            << " units of the last printed digit" << std::endl;
  if (mismatches > 0)
    return ReportFailure(
        "scen", Failure{"MISMATCH",
                        std::to_string(mismatches) + " of " + std::to_string(in.chosen.size()) +
                            " queries differ from " + o.scen +
                            " by more than one unit of the last printed digit",
                        kExitMismatch});
  return kExitOk;
}

}  // namespace

void AddScenCommand(CLI::App& app, int* exit_code) {
  auto [sub, o] = AddSubcommand(
      app, "scen", RunScen, exit_code,
      "Run traditional A* on a MovingAI .map + .scen pair; print file length, ours and verdict "
      "per query; exit 3 on any mismatch beyond the printed precision");
  sub->add_option("map", o->map, "MovingAI .map file")->required();
  sub->add_option("scen", o->scen, "MovingAI .scen file")->required();
  sub->add_flag("--local", o->local, "Run in-process on the core library (no server)");
  AddAddressOption(sub, &o->address);
  sub->add_option("--timeout", o->timeout, "Deadline of each server call, seconds");
  sub->add_option("--limit", o->limit, "Check at most this many queries (0: all)");
  sub->add_option("--stride", o->stride, "Check every K-th query only (default 1: all)")
      ->check(CLI::PositiveNumber);
  sub->add_flag("--quiet", o->quiet, "Print only mismatches and the summary");
}

}  // namespace rescueplan::client
