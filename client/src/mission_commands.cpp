// `rescueplan simulate` (a closed-loop mission on the server's SimulateMission RPC, or --local)
// and `rescueplan observe` (one Observe call: observed cells at the robot's position, the new
// belief and optionally the plan from there), plus `render --mission-json`'s drawing.
#include <google/protobuf/util/json_util.h>

#include <iostream>

#include "rescueplan/client/commands.h"
#include "rescueplan/client/io/map_formats.h"
#include "rescueplan/client/mission_backend.h"
#include "rescueplan/client/mission_cli.h"
#include "rescueplan/client/plan_options.h"
#include "rescueplan/client/progress.h"
#include "rescueplan/client/report.h"

namespace rescueplan::client {
namespace {

namespace pb = rescueplan::v1;

// A backend for the mission RPCs on the same target OpenTarget opened (its session or maps).
Outcome OpenMissionBackend(const TargetOptions& o, Target* target,
                           std::unique_ptr<MissionBackend>* out) {
  if (Outcome bad = OpenTarget(o, target)) return bad;
  if (o.local) {
    std::shared_ptr<const MapSet> maps;
    if (Outcome bad = target->backend->Maps(&maps)) return bad;
    *out = MakeLocalMissionBackend(std::move(maps));
  } else {
    *out =
        MakeRemoteMissionBackend(MakeChannel(o.address), target->backend->session_id(), o.timeout);
  }
  return std::nullopt;
}

// Start and goal (cells or world points, or a manifest query) read as `plan` reads them.
Status SetEnds(const PlanCliOptions& ends, const std::vector<ManifestQueryInput>& queries,
               pb::SimulateMissionRequest* r) {
  Result<pb::PlanRequest> p = BuildPlanRequest(ends, queries);
  if (!p.ok()) return p.status();
  if (p->has_start()) *r->mutable_start() = p->start();
  if (p->has_start_world()) *r->mutable_start_world() = p->start_world();
  if (p->has_goal()) *r->mutable_goal() = p->goal();
  if (p->has_goal_world()) *r->mutable_goal_world() = p->goal_world();
  if (p->options().gamma() != 0) r->mutable_options()->set_gamma(p->options().gamma());
  return Status::Ok();
}

struct MoveOptions {
  int connectivity = 8;
  bool corner_cutting = false;
  double gamma = 0;
  std::uint64_t exact_budget = 0;
};

void AddMoveOptions(CLI::App* sub, MoveOptions* o) {
  sub->add_option("--connectivity", o->connectivity, "Move model: 8 (default) or 4")
      ->check(CLI::IsMember({8, 4}));
  sub->add_flag("--corner-cutting", o->corner_cutting,
                "Allow diagonal moves past a blocked side cell (default: forbidden)");
  sub->add_option("--gamma", o->gamma, "Penalty factor of the fused strategy, >= 1 (default 1.0)");
  sub->add_option("--exact-budget", o->exact_budget,
                  "Most states of the exact strategy (0: default 4,000,000)");
}

void SetMoveOptions(const MoveOptions& o, pb::PlanOptions* out) {
  out->set_connectivity(o.connectivity == 4 ? pb::CONNECTIVITY_FOUR : pb::CONNECTIVITY_EIGHT);
  out->set_allow_corner_cutting(o.corner_cutting);
  if (o.gamma != 0) out->set_gamma(o.gamma);
  out->set_exact_state_budget(o.exact_budget);
}

struct SimulateOptions {
  TargetOptions target;
  PlanCliOptions ends;  // start, goal, world, query.
  MoveOptions moves;
  std::string truth;
  int sensor_radius = 1;
  std::string strategy = "auto";
  double eps = 0;
  CLI::Option* eps_option = nullptr;  // eps was given when its count() > 0.
  int max_steps = 0;
  std::string replan = "on-change";
  std::uint32_t time_limit_ms = 0;
  bool json = false;
  bool trace = false;
  std::string svg;
};

Result<pb::SimulateMissionRequest> BuildSimulateRequest(const SimulateOptions& o, const Grid& truth,
                                                        const std::vector<ManifestQueryInput>& q) {
  pb::SimulateMissionRequest r;
  *r.mutable_truth() = ToCellLayer(truth);
  SetMoveOptions(o.moves, r.mutable_options());
  if (Status s = SetEnds(o.ends, q, &r); !s.ok()) return s;
  Result<pb::Strategy> strategy = ParseMissionStrategy(o.strategy);
  if (!strategy.ok()) return strategy.status();
  r.set_strategy(*strategy);
  Result<pb::ReplanRule> replan = ParseReplanRule(o.replan);
  if (!replan.ok()) return replan.status();
  r.set_replan(*replan);
  r.set_sensor_radius(o.sensor_radius);
  if (o.eps_option->count() > 0) r.set_mismatch_factor(o.eps);
  r.set_step_bound(o.max_steps);
  r.set_time_limit_ms(o.time_limit_ms);
  r.set_omit_trace(!o.json && !o.trace);
  return r;
}

int RunSimulate(const SimulateOptions& o) {
  Result<Grid> truth = ReadGridFile(o.truth);
  if (!truth.ok()) return ReportFailure("simulate", FromStatus(truth.status()));
  Target target;
  std::unique_ptr<MissionBackend> backend;
  if (Outcome bad = OpenMissionBackend(o.target, &target, &backend))
    return ReportFailure("simulate", *bad);
  Result<pb::SimulateMissionRequest> request = BuildSimulateRequest(o, *truth, target.queries);
  if (!request.ok()) return ReportFailure("simulate", FromStatus(request.status()));
  pb::SimulateMissionResponse response;
  // A long mission (a large map, exact) shows its elapsed time on a terminal.
  ElapsedTicker ticker("simulate");
  Outcome simulated = backend->Simulate(*request, &response);
  ticker.Stop();
  if (simulated) return ReportFailure("simulate", *simulated);
  std::shared_ptr<const MapSet> maps;
  if (!o.svg.empty() || !o.json) {
    if (Outcome bad = target.backend->Maps(&maps)) return ReportFailure("simulate", *bad);
  }
  if (!o.svg.empty()) {
    Result<MissionDrawing> d = DrawingOfResponse(response, *truth, maps.get());
    if (!d.ok()) return ReportFailure("simulate", FromStatus(d.status()));
    if (Status s = WriteMissionFigure(*d, o.svg); !s.ok())
      return ReportFailure("simulate", FromStatus(s));
    std::cerr << "wrote " << o.svg << "\n";
  }
  if (o.json) std::cout << ToJson(response);
  else
    std::cout << FormatSimulateText(response, maps.get(), o.sensor_radius ? o.sensor_radius : 1,
                                    o.trace);
  std::cout.flush();
  return kExitOk;
}

struct ObserveOptions {
  TargetOptions target;
  MoveOptions moves;
  std::string robot;
  bool world = false;
  std::vector<std::string> free_cells, blocked_cells, patch_rows;
  std::string patch_at, patch_file;
  double eps = 0;
  CLI::Option* eps_option = nullptr;
  std::string goal;
  std::string strategy = "auto";
  std::uint32_t time_limit_ms = 0;
  bool json = false;
};

Result<pb::ObserveRequest> BuildObserveRequest(const ObserveOptions& o) {
  pb::ObserveRequest r;
  if (o.robot.empty()) return Status::InvalidArgument("give --robot ROW,COL (or X,Y with --world)");
  if (o.world) {
    Result<std::pair<double, double>> p = ParsePointArg(o.robot, "--robot");
    if (!p.ok()) return p.status();
    r.mutable_robot_world()->set_x(p->first);
    r.mutable_robot_world()->set_y(p->second);
  } else {
    Result<Cell> c = ParseCellArg(o.robot, "--robot");
    if (!c.ok()) return c.status();
    r.mutable_robot()->set_row(c->row);
    r.mutable_robot()->set_col(c->col);
  }
  std::vector<std::string> rows = o.patch_rows;
  if (!o.patch_file.empty()) {
    Result<std::string> text = ReadWholeFile(o.patch_file);
    if (!text.ok()) return text.status();
    std::string line;
    for (char c : *text + "\n") {
      if (c == '\n') {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (!line.empty()) rows.push_back(line);
        line.clear();
      } else {
        line += c;
      }
    }
  }
  if (Status s = AddObservedCells(o.free_cells, o.blocked_cells, o.patch_at, rows, &r); !s.ok())
    return s;
  if (o.eps_option->count() > 0) r.set_mismatch_factor(o.eps);
  if (!o.goal.empty()) {
    pb::ObservePlanRequest* plan = r.mutable_plan();
    Result<Cell> g = ParseCellArg(o.goal, "--goal");
    if (!g.ok()) return g.status();
    plan->mutable_goal()->set_row(g->row);
    plan->mutable_goal()->set_col(g->col);
    Result<pb::Strategy> strategy = ParseMissionStrategy(o.strategy);
    if (!strategy.ok()) return strategy.status();
    plan->set_strategy(*strategy);
    SetMoveOptions(o.moves, plan->mutable_options());
    plan->set_time_limit_ms(o.time_limit_ms);
  }
  return r;
}

int RunObserve(const ObserveOptions& o) {
  Result<pb::ObserveRequest> request = BuildObserveRequest(o);
  if (!request.ok()) return ReportFailure("observe", FromStatus(request.status()));
  Target target;
  std::unique_ptr<MissionBackend> backend;
  if (Outcome bad = OpenMissionBackend(o.target, &target, &backend))
    return ReportFailure("observe", *bad);
  pb::ObserveResponse response;
  if (Outcome bad = backend->Observe(*request, &response)) return ReportFailure("observe", *bad);
  std::cout << (o.json ? ToJson(response) : FormatObserveText(response));
  std::cout.flush();
  return kExitOk;
}

}  // namespace

void AddSimulateCommand(CLI::App& app, int* exit_code) {
  auto [sub, o] = AddSubcommand(
      app, "simulate", RunSimulate, exit_code,
      "Run a closed-loop mission: the robot drives one cell at a time in a TRUE map, senses, "
      "updates its belief over the hypotheses and replans, until the goal (SimulateMission)");
  AddTargetOptions(sub, &o->target);
  sub->add_option("--truth", o->truth, "The true map (.map MovingAI, .yaml ROS, .txt text rows)")
      ->required();
  sub->add_option("--start", o->ends.start,
                  "Start cell ROW,COL (0-based; X,Y metres with --world)");
  sub->add_option("--goal", o->ends.goal, "Goal cell ROW,COL (0-based; X,Y metres with --world)");
  sub->add_flag("--world", o->ends.world, "Read --start and --goal as world points X,Y in metres");
  sub->add_option("--query", o->ends.query, "Use this query of the manifest for start and goal");
  sub->add_option("--sensor-radius", o->sensor_radius,
                  "Sensor radius in cells with line of sight (1 = the 8 neighbours)")
      ->check(CLI::Range(1, 64));
  sub->add_option("--strategy", o->strategy,
                  "freespace, most-likely, pessimistic, fused, exact or auto (default auto)");
  o->eps_option = sub->add_option(
      "--eps", o->eps,
      "Mismatch factor in [0, 1): 0 is hard elimination (default: the session's, 0.1)");
  sub->add_option("--max-steps", o->max_steps, "Step bound (0: 4 x rows x cols)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--replan", o->replan, "on-change (default) or every-step");
  sub->add_option("--time-limit-ms", o->time_limit_ms, "Time budget in ms (0: server default)");
  AddMoveOptions(sub, &o->moves);
  auto* json =
      sub->add_flag("--json", o->json, "Print the SimulateMissionResponse as protobuf JSON");
  sub->add_flag("--trace", o->trace, "Also print the belief trace")->excludes(json);
  sub->add_option("--svg", o->svg,
                  "Draw the mission to this file (.svg, or .png via rsvg-convert)");
}

void AddObserveCommand(CLI::App& app, int* exit_code) {
  auto [sub, o] = AddSubcommand(
      app, "observe", RunObserve, exit_code,
      "Send what the robot observed from its cell (free / blocked cells, a patch of rows) and "
      "print the session's new belief, and with --goal the plan from the robot's cell");
  AddTargetOptions(sub, &o->target);
  sub->add_option("--robot", o->robot, "The robot's cell ROW,COL (X,Y metres with --world)")
      ->required();
  sub->add_flag("--world", o->world, "Read --robot as a world point X,Y in metres");
  sub->add_option("--free", o->free_cells, "A cell observed free, ROW,COL (repeat)");
  sub->add_option("--blocked", o->blocked_cells, "A cell observed blocked, ROW,COL (repeat)");
  sub->add_option("--patch-at", o->patch_at, "Top-left cell ROW,COL of the observed patch");
  sub->add_option(
      "--patch-row", o->patch_rows,
      "One row of the patch: '.' free, '#' blocked, '?' not observed (repeat, top first)");
  sub->add_option("--patch-file", o->patch_file, "The patch's rows from a text file");
  o->eps_option = sub->add_option("--eps", o->eps, "Set the session's mismatch factor, in [0, 1)");
  sub->add_option("--goal", o->goal, "Also plan from the robot's cell to this cell ROW,COL");
  sub->add_option("--strategy", o->strategy,
                  "With --goal: freespace, most-likely, pessimistic, fused, exact or auto");
  sub->add_option("--time-limit-ms", o->time_limit_ms, "Time budget in ms (0: server default)");
  AddMoveOptions(sub, &o->moves);
  sub->add_flag("--json", o->json, "Print the ObserveResponse as protobuf JSON");
}

int RenderMissionJson(const TargetOptions& target_options, const std::string& json_path,
                      const std::string& truth_path, const std::string& output,
                      const std::string& title) {
  if (truth_path.empty())
    return ReportFailure("render",
                         UsageFailure("--mission-json needs --truth FILE (the true map)"));
  Result<std::string> json = ReadWholeFile(json_path);
  if (!json.ok()) return ReportFailure("render", FromStatus(json.status()));
  pb::SimulateMissionResponse response;
  const auto parsed = google::protobuf::util::JsonStringToMessage(*json, &response);
  if (!parsed.ok())
    return ReportFailure("render",
                         Failure{"INVALID_ARGUMENT", json_path + ": not a simulate response: " +
                                                         std::string(parsed.message())});
  Result<Grid> truth = ReadGridFile(truth_path);
  if (!truth.ok()) return ReportFailure("render", FromStatus(truth.status()));
  std::shared_ptr<const MapSet> maps;
  if (HasMapSource(target_options.source) || !target_options.session.empty()) {
    Target target;
    if (Outcome bad = OpenTarget(target_options, &target)) return ReportFailure("render", *bad);
    if (Outcome bad = target.backend->Maps(&maps)) return ReportFailure("render", *bad);
  }
  Result<MissionDrawing> d = DrawingOfResponse(response, *truth, maps.get());
  if (!d.ok()) return ReportFailure("render", FromStatus(d.status()));
  if (!title.empty()) d->title = title;
  if (Status s = WriteMissionFigure(*d, output); !s.ok())
    return ReportFailure("render", FromStatus(s));
  std::cout << "wrote " << output << " (mission, " << response.driven_path_size()
            << " cells driven)" << std::endl;
  return kExitOk;
}

}  // namespace rescueplan::client
