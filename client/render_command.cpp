// `rescueplan render`: plan (or read a saved plan) and draw it to SVG, or PNG via rsvg-convert.
#include <google/protobuf/util/json_util.h>

#include <cstdio>
#include <iostream>

#include "commands.h"
#include "map_formats.h"
#include "mission_cli.h"
#include "plan_options.h"
#include "render_svg.h"

namespace rescueplan::client {
namespace {

bool EndsWithPng(const std::string& path) {
  return path.size() >= 4 && (path.compare(path.size() - 4, 4, ".png") == 0 ||
                              path.compare(path.size() - 4, 4, ".PNG") == 0);
}

}  // namespace

void AddRenderCommand(CLI::App& app, int* exit_code) {
  struct Options {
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
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "render",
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
  sub->callback([o, exit_code] {
    if (!o->mission_json.empty()) {
      *exit_code = RenderMissionJson(o->target, o->mission_json, o->truth, o->output, o->title);
      return;
    }
    Target target;
    if (Outcome bad = OpenTarget(o->target, &target)) {
      *exit_code = ReportFailure("render", *bad);
      return;
    }
    std::shared_ptr<const MapSet> maps;
    if (Outcome bad = target.backend->Maps(&maps)) {
      *exit_code = ReportFailure("render", *bad);
      return;
    }
    rescueplan::v1::PlanResponse response;
    bool have_plan = false;
    if (!o->plan_json.empty()) {
      Result<std::string> json = ReadWholeFile(o->plan_json);
      if (!json.ok()) {
        *exit_code = ReportFailure("render", FromStatus(json.status()));
        return;
      }
      const auto s = google::protobuf::util::JsonStringToMessage(*json, &response);
      if (!s.ok()) {
        *exit_code = ReportFailure(
            "render", Failure{"INVALID_ARGUMENT", o->plan_json + ": not a plan response: " +
                                                      std::string(s.message())});
        return;
      }
      have_plan = true;
    } else if (!o->maps_only) {
      Result<rescueplan::v1::PlanRequest> request = BuildPlanRequest(o->plan, target.queries);
      if (!request.ok()) {
        *exit_code = ReportFailure("render", FromStatus(request.status()));
        return;
      }
      if (Outcome bad = target.backend->Plan(*request, &response)) {
        *exit_code = ReportFailure("render", *bad);
        return;
      }
      have_plan = true;
    }
    if (have_plan) {
      for (const auto* cell : {&response.start(), &response.goal()})
        if (!maps->fixed().Inside(cell->row(), cell->col())) {
          *exit_code = ReportFailure(
              "render", Failure{"INVALID_ARGUMENT",
                                "the plan's start/goal is outside the " + std::to_string(maps->rows()) +
                                    " x " + std::to_string(maps->cols()) +
                                    " maps (plan made on other maps?)"});
          return;
        }
    }
    RenderOptions options;
    options.panel_pixels = o->panel_pixels;
    options.columns = o->columns;
    options.title = o->title;
    if (options.title.empty() && have_plan) {
      const auto& p = response.primary();
      options.title = p.label() + ": L_p " + Fixed(p.summary().planning_length(), 2) + " m, L_w " +
                      Fixed(p.summary().weighted_length(), 2) + " m, B " +
                      Fixed(response.clairvoyant_bound(), 2) + " m, G " +
                      Fixed(p.summary().gap_percent(), 2) + " %";
    }
    const std::string svg = RenderSvg(*maps, have_plan ? &response : nullptr, options);
    if (EndsWithPng(o->output)) {
      const std::string tmp = o->output + ".tmp.svg";
      if (Status s = WriteWholeFile(tmp, svg); !s.ok()) {
        *exit_code = ReportFailure("render", FromStatus(s));
        return;
      }
      const Status s = ConvertSvgToPng(tmp, o->output);
      std::remove(tmp.c_str());
      if (!s.ok()) {
        *exit_code = ReportFailure("render", FromStatus(s));
        return;
      }
    } else if (Status s = WriteWholeFile(o->output, svg); !s.ok()) {
      *exit_code = ReportFailure("render", FromStatus(s));
      return;
    }
    std::cout << "wrote " << o->output << " (" << maps->size() << " panels)" << std::endl;
    *exit_code = kExitOk;
  });
}

}  // namespace rescueplan::client
