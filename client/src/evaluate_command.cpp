// `rescueplan evaluate`: score a path from a file with the planner's repair and metrics.
#include <iostream>

#include "rescueplan/client/commands.h"
#include "rescueplan/client/io/path_file.h"
#include "rescueplan/client/plan_options.h"
#include "rescueplan/client/report.h"

namespace rescueplan::client {
namespace {

struct EvaluateCommandOptions {
  TargetOptions target;
  PlanCliOptions plan;
  std::string path_file;
  bool json = false;
  bool csv = false;
};

int RunEvaluate(const EvaluateCommandOptions& o) {
  Result<std::vector<Cell>> cells = ReadPathFile(o.path_file);
  if (!cells.ok()) return ReportFailure("evaluate", FromStatus(cells.status()));
  Target target;
  if (Outcome bad = OpenTarget(o.target, &target)) return ReportFailure("evaluate", *bad);
  rescueplan::v1::EvaluatePathRequest request;
  Result<rescueplan::v1::PlanOptions> options = ToProtoOptions(o.plan);
  if (!options.ok()) return ReportFailure("evaluate", FromStatus(options.status()));
  *request.mutable_options() = *options;
  request.set_time_limit_ms(o.plan.time_limit_ms);
  for (const Cell& c : *cells) {
    auto* p = request.add_path();
    p->set_row(c.row);
    p->set_col(c.col);
  }
  rescueplan::v1::EvaluatePathResponse response;
  if (Outcome bad = target.backend->Evaluate(request, &response)) {
    return ReportFailure("evaluate", *bad);
  }
  if (o.json) std::cout << ToJson(response);
  else if (o.csv) std::cout << FormatEvaluationCsv(response);
  else std::cout << FormatEvaluationText(response);
  std::cout.flush();
  return kExitOk;
}

}  // namespace

void AddEvaluateCommand(CLI::App& app, int* exit_code) {
  auto [sub, o] = AddSubcommand(
      app, "evaluate", RunEvaluate, exit_code,
      "Score a path from a file (text lines 'row col', or JSON [{\"row\":R,\"col\":C},...]) "
      "on every hypothesis: obs paths, closeness, L_w, R, G, turns");
  sub->add_option("--path", o->path_file, "Path file (first cell the start, last the goal)")
      ->required();
  AddTargetOptions(sub, &o->target);
  AddPlanOptions(sub, &o->plan, /*with_plan=*/false);
  auto* json = sub->add_flag("--json", o->json, "Print the EvaluatePathResponse as protobuf JSON");
  sub->add_flag("--csv", o->csv, "Print one CSV row per hypothesis")->excludes(json);
}

}  // namespace rescueplan::client
