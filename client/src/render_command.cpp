// `rescueplan render`: plan (or read a saved plan) and draw it to SVG, or PNG via rsvg-convert.
#include <google/protobuf/util/json_util.h>

#include <cstdio>
#include <iostream>

#include "rescueplan/client/commands.h"
#include "rescueplan/client/io/map_formats.h"
#include "rescueplan/client/mission_cli.h"
#include "rescueplan/client/plan_options.h"
#include "rescueplan/client/render_svg.h"

namespace rescueplan::client {
namespace {

bool EndsWithPng(const std::string& path) {
  return path.size() >= 4 && (path.compare(path.size() - 4, 4, ".png") == 0 ||
                              path.compare(path.size() - 4, 4, ".PNG") == 0);
}

struct RenderCliOptions {
  TargetOptions target;
  PlanCliOptions plan;
  std::string output;
  std::string plan_json;
  std::string mission_json;
  std::string truth;
  bool maps_only = false;
  std::string title;
  double panel_pixels = 480;
  int columns = 3;
};

// The plan to draw: a saved `plan --json` response, a fresh plan, or none (--maps-only).
Outcome GetPlan(const RenderCliOptions& o, Target& target, rescueplan::v1::PlanResponse* response,
                bool* have_plan) {
  *have_plan = false;
  if (!o.plan_json.empty()) {
    Result<std::string> json = ReadWholeFile(o.plan_json);
    if (!json.ok()) return FromStatus(json.status());
    const auto s = google::protobuf::util::JsonStringToMessage(*json, response);
    if (!s.ok())
      return Failure{"INVALID_ARGUMENT",
                     o.plan_json + ": not a plan response: " + std::string(s.message())};
    *have_plan = true;
  } else if (!o.maps_only) {
    Result<rescueplan::v1::PlanRequest> request = BuildPlanRequest(o.plan, target.queries);
    if (!request.ok()) return FromStatus(request.status());
    if (Outcome bad = target.backend->Plan(*request, response)) return bad;
    *have_plan = true;
  }
  return std::nullopt;
}

// A saved plan must fit the maps it is drawn on.
Outcome CheckPlanFits(const MapSet& maps, const rescueplan::v1::PlanResponse& response) {
  for (const auto* cell : {&response.start(), &response.goal()})
    if (!maps.fixed().Inside(cell->row(), cell->col()))
      return Failure{"INVALID_ARGUMENT",
                     "the plan's start/goal is outside the " + std::to_string(maps.rows()) + " x " +
                         std::to_string(maps.cols()) + " maps (plan made on other maps?)"};
  return std::nullopt;
}

// The heading: --title, else a one-line summary of the plan.
std::string Title(const RenderCliOptions& o, const rescueplan::v1::PlanResponse* plan) {
  if (!o.title.empty() || plan == nullptr) return o.title;
  const auto& p = plan->primary();
  return p.label() + ": L_p " + Fixed(p.summary().planning_length(), 2) + " m, L_w " +
         Fixed(p.summary().weighted_length(), 2) + " m, B " + Fixed(plan->clairvoyant_bound(), 2) +
         " m, G " + Fixed(p.summary().gap_percent(), 2) + " %";
}

// The weights to draw when the session has a belief: the plan's (a plan under a belief says
// which weight each hypothesis had), else the session's current posterior; empty on the prior.
Outcome PosteriorWeights(PlannerBackend& backend, const rescueplan::v1::PlanResponse* plan, int n,
                         std::vector<double>* out) {
  out->clear();
  if (plan != nullptr && plan->has_belief()) {
    out->assign(std::size_t(n), 0.0);
    for (const auto& h : plan->belief().hypotheses())
      if (h.index() >= 0 && h.index() < n) (*out)[std::size_t(h.index())] = h.weight();
    return std::nullopt;
  }
  rescueplan::v1::BeliefInfo belief;
  if (Outcome bad = backend.Belief(&belief)) return bad;
  if (!belief.active()) return std::nullopt;
  out->assign(std::size_t(n), 0.0);
  for (const auto& h : belief.hypotheses())
    if (h.index() >= 0 && h.index() < n) (*out)[std::size_t(h.index())] = h.weight();
  return std::nullopt;
}

// SVG as it is, or PNG through a temporary SVG and rsvg-convert.
Status WriteImage(const std::string& svg, const std::string& output) {
  if (!EndsWithPng(output)) return WriteWholeFile(output, svg);
  const std::string tmp = output + ".tmp.svg";
  if (Status s = WriteWholeFile(tmp, svg); !s.ok()) return s;
  const Status s = ConvertSvgToPng(tmp, output);
  std::remove(tmp.c_str());
  return s;
}

int RunRender(const RenderCliOptions& o) {
  if (!o.mission_json.empty())
    return RenderMissionJson(o.target, o.mission_json, o.truth, o.output, o.title);
  Target target;
  if (Outcome bad = OpenTarget(o.target, &target)) return ReportFailure("render", *bad);
  std::shared_ptr<const MapSet> maps;
  if (Outcome bad = target.backend->Maps(&maps)) return ReportFailure("render", *bad);
  rescueplan::v1::PlanResponse response;
  bool have_plan = false;
  if (Outcome bad = GetPlan(o, target, &response, &have_plan)) return ReportFailure("render", *bad);
  if (have_plan)
    if (Outcome bad = CheckPlanFits(*maps, response)) return ReportFailure("render", *bad);
  const rescueplan::v1::PlanResponse* plan = have_plan ? &response : nullptr;
  RenderOptions options;
  options.panel_pixels = o.panel_pixels;
  options.columns = o.columns;
  options.title = Title(o, plan);
  if (Outcome bad = PosteriorWeights(*target.backend, plan, maps->size(), &options.posterior))
    return ReportFailure("render", *bad);
  if (Status s = WriteImage(RenderSvg(*maps, plan, options), o.output); !s.ok())
    return ReportFailure("render", FromStatus(s));
  std::cout << "wrote " << o.output << " (" << maps->size() << " panels)" << std::endl;
  return kExitOk;
}

}  // namespace

void AddRenderCommand(CLI::App& app, int* exit_code) {
  auto [sub, o] = AddSubcommand(
      app, "render", RunRender, exit_code,
      "Draw the hypotheses and a plan as the paper's figures: one panel per hypothesis with its "
      "weight, obstacles, start, goal, planning path, obs and opt paths, legend (SVG or PNG)");
  sub->add_option("-o,--output", o->output, "Output file: .svg, or .png (needs rsvg-convert)")
      ->required();
  sub->add_option("--plan-json", o->plan_json,
                  "Draw this saved `plan --json` response instead of planning again");
  sub->add_option("--mission-json", o->mission_json,
                  "Draw this saved `simulate --json` mission instead (needs --truth; the "
                  "hypotheses are drawn faintly when --manifest/--map/--session is given)");
  sub->add_option("--truth", o->truth, "With --mission-json: the true map the mission ran in");
  sub->add_flag("--maps-only", o->maps_only, "Draw only the hypotheses, no plan");
  sub->add_option("--title", o->title, "Heading above the panels (default: a plan summary)");
  sub->add_option("--panel-pixels", o->panel_pixels, "Longest side of one panel, pixels")
      ->check(CLI::Range(50.0, 4000.0));
  sub->add_option("--columns", o->columns, "Panels per row")->check(CLI::Range(1, 16));
  AddTargetOptions(sub, &o->target);
  AddPlanOptions(sub, &o->plan, /*with_plan=*/true);
}

}  // namespace rescueplan::client
