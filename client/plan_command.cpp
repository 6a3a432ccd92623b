// `rescueplan plan`: plan on a session (or --local) and print the report.
#include <iostream>

#include "commands.h"
#include "plan_options.h"
#include "report.h"

namespace rescueplan::client {

void AddPlanCommand(CLI::App& app, int* exit_code) {
  struct Options {
    TargetOptions target;
    PlanCliOptions plan;
    bool json = false;
    bool csv = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "plan",
      "Plan from start to goal on every hypothesis at once and print the paper's figures "
      "(planning path, obs/opt lengths per hypothesis, closeness, L_w, R, B, G, turns, "
      "baselines)");
  AddTargetOptions(sub, &o->target);
  AddPlanOptions(sub, &o->plan, /*with_plan=*/true);
  auto* json = sub->add_flag("--json", o->json, "Print the PlanResponse as protobuf JSON");
  sub->add_flag("--csv", o->csv, "Print one CSV row per strategy and hypothesis")->excludes(json);
  sub->callback([o, exit_code] {
    Target target;
    if (Outcome bad = OpenTarget(o->target, &target)) {
      *exit_code = ReportFailure("plan", *bad);
      return;
    }
    Result<rescueplan::v1::PlanRequest> request = BuildPlanRequest(o->plan, target.queries);
    if (!request.ok()) {
      *exit_code = ReportFailure("plan", FromStatus(request.status()));
      return;
    }
    rescueplan::v1::PlanResponse response;
    if (Outcome bad = target.backend->Plan(*request, &response)) {
      *exit_code = ReportFailure("plan", *bad);
      return;
    }
    if (o->json) std::cout << ToJson(response);
    else if (o->csv) std::cout << FormatPlanCsv(response);
    else std::cout << FormatPlanText(response);
    std::cout.flush();
    *exit_code = kExitOk;
  });
}

}  // namespace rescueplan::client
