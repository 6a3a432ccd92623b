// `rescueplan plan`: plan on a session (or --local) and print the report.
#include <iostream>

#include "rescueplan/client/commands.h"
#include "rescueplan/client/plan_options.h"
#include "rescueplan/client/report.h"

namespace rescueplan::client {
namespace {

struct PlanCommandOptions {
  TargetOptions target;
  PlanCliOptions plan;
  bool json = false;
  bool csv = false;
};

int RunPlan(const PlanCommandOptions& o) {
  Target target;
  if (Outcome bad = OpenTarget(o.target, &target)) return ReportFailure("plan", *bad);
  Result<rescueplan::v1::PlanRequest> request = BuildPlanRequest(o.plan, target.queries);
  if (!request.ok()) return ReportFailure("plan", FromStatus(request.status()));
  rescueplan::v1::PlanResponse response;
  if (Outcome bad = target.backend->Plan(*request, &response)) return ReportFailure("plan", *bad);
  if (o.json) std::cout << ToJson(response);
  else if (o.csv) std::cout << FormatPlanCsv(response);
  else std::cout << FormatPlanText(response);
  std::cout.flush();
  return kExitOk;
}

}  // namespace

void AddPlanCommand(CLI::App& app, int* exit_code) {
  auto [sub, o] = AddSubcommand(
      app, "plan", RunPlan, exit_code,
      "Plan from start to goal on every hypothesis at once and print the paper's figures "
      "(planning path, obs/opt lengths per hypothesis, closeness, L_w, R, B, G, turns, "
      "baselines)");
  AddTargetOptions(sub, &o->target);
  AddPlanOptions(sub, &o->plan, /*with_plan=*/true);
  auto* json = sub->add_flag("--json", o->json, "Print the PlanResponse as protobuf JSON");
  sub->add_flag("--csv", o->csv, "Print one CSV row per strategy and hypothesis")->excludes(json);
}

}  // namespace rescueplan::client
