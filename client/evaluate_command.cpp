// `rescueplan evaluate`: score a path from a file with the planner's repair and metrics.
#include <iostream>

#include "commands.h"
#include "io/path_file.h"
#include "plan_options.h"
#include "report.h"

namespace rescueplan::client {

void AddEvaluateCommand(CLI::App& app, int* exit_code) {
  struct Options {
    TargetOptions target;
    PlanCliOptions plan;
    std::string path_file;
    bool json = false;
    bool csv = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "evaluate",
      "Score a path from a file (text lines 'row col', or JSON [{\"row\":R,\"col\":C},...]) "
      "on every hypothesis: obs paths, closeness, L_w, R, G, turns");
  sub->add_option("--path", o->path_file, "Path file (first cell the start, last the goal)")
      ->required();
  AddTargetOptions(sub, &o->target);
  AddPlanOptions(sub, &o->plan, /*with_plan=*/false);
  auto* json = sub->add_flag("--json", o->json, "Print the EvaluatePathResponse as protobuf JSON");
  sub->add_flag("--csv", o->csv, "Print one CSV row per hypothesis")->excludes(json);
  sub->callback([o, exit_code] {
    Result<std::vector<Cell>> cells = ReadPathFile(o->path_file);
    if (!cells.ok()) {
      *exit_code = ReportFailure("evaluate", FromStatus(cells.status()));
      return;
    }
    Target target;
    if (Outcome bad = OpenTarget(o->target, &target)) {
      *exit_code = ReportFailure("evaluate", *bad);
      return;
    }
    rescueplan::v1::EvaluatePathRequest request;
    Result<rescueplan::v1::PlanOptions> options = ToProtoOptions(o->plan);
    if (!options.ok()) {
      *exit_code = ReportFailure("evaluate", FromStatus(options.status()));
      return;
    }
    *request.mutable_options() = *options;
    request.set_time_limit_ms(o->plan.time_limit_ms);
    for (const Cell& c : *cells) {
      auto* p = request.add_path();
      p->set_row(c.row);
      p->set_col(c.col);
    }
    rescueplan::v1::EvaluatePathResponse response;
    if (Outcome bad = target.backend->Evaluate(request, &response)) {
      *exit_code = ReportFailure("evaluate", *bad);
      return;
    }
    if (o->json) std::cout << ToJson(response);
    else if (o->csv) std::cout << FormatEvaluationCsv(response);
    else std::cout << FormatEvaluationText(response);
    std::cout.flush();
    *exit_code = kExitOk;
  });
}

}  // namespace rescueplan::client
