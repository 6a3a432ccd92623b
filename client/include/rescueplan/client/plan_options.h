// Command-line options shared by plan, evaluate and render: where to plan (server session,
// upload-then-plan, or --local), and the Plan options (start, goal, gamma, moves, heuristic,
// repair, strategy, baselines) turned into a rescueplan.v1.PlanRequest.
//
// Thread-safety: single-threaded use.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "rescueplan/client/backend.h"
#include "rescueplan/client/common.h"
#include "rescueplan/v1/planner.pb.h"

namespace rescueplan::client {

// Where the plans run.
struct TargetOptions {
  bool local = false;                      // --local: in-process on the core.
  std::string address = DefaultAddress();  // --address.
  std::string session;                     // --session ID.
  double timeout = 120;                    // --timeout seconds per call.
  MapSourceOptions source;                 // --manifest / --map ... (upload first, or --local).
};
void AddTargetOptions(CLI::App* sub, TargetOptions* options);

// An opened target: the backend and the manifest's queries (when a manifest was read).
struct Target {
  std::unique_ptr<PlannerBackend> backend;
  std::vector<ManifestQueryInput> queries;
};
// --local: reads the maps and plans in-process. Otherwise uses --session, uploading the map
// source into it (or into a new session) first when one is given.
Outcome OpenTarget(const TargetOptions& options, Target* target);

// Plan options as typed on the command line.
struct PlanCliOptions {
  std::string start, goal;  // "row,col", or "x,y" metres with --world.
  bool world = false;       // --world: start and goal are world points.
  std::string query;        // --query NAME from the manifest.
  double gamma = 0;         // 0: the query's gamma or the default 1.0.
  int connectivity = 8;     // 8 or 4.
  bool corner_cutting = false;
  std::string heuristic = "octile";  // octile (the move model's) or euclidean.
  std::string repair = "local";      // local or replan.
  std::string strategy = "fused";  // fused, auto, map:K (1-based), optimistic, pessimistic, exact.
  bool baselines = false;
  std::uint64_t exact_budget = 0;   // 0: default.
  std::uint32_t time_limit_ms = 0;  // 0: server default.
};
// `with_plan` adds start/goal/strategy/baselines; evaluate only takes the search/repair options.
void AddPlanOptions(CLI::App* sub, PlanCliOptions* options, bool with_plan);

Result<rescueplan::v1::PlanOptions> ToProtoOptions(const PlanCliOptions& options);
// Start/goal come from --start/--goal, else from --query (or the manifest's first query).
Result<rescueplan::v1::PlanRequest> BuildPlanRequest(
    const PlanCliOptions& options, const std::vector<ManifestQueryInput>& queries);

}  // namespace rescueplan::client
