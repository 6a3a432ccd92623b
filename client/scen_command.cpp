// `rescueplan scen MAP SCEN`: traditional A* on a MovingAI benchmark pair, compared with the
// file's optimal lengths within one unit of their last printed digit (SPEC 3). On the server the
// map becomes a one-hypothesis session and each query is a Plan with strategy map:1, whose
// opt_length is that traditional A*; --local runs core AStar directly.
//
// The precision rule, with its Berlin_1_256 reading (that file used sqrt(2) = 1.414213562), is
// core CheckScenLength (movingai.h, docs/decisions.md).
#include <cmath>
#include <iostream>

#include "commands.h"
#include "common.h"
#include "rescueplan/core/astar.h"
#include "rescueplan/core/movingai.h"
#include "rescueplan/v1/planner.grpc.pb.h"
#include "table.h"
#include "upload.h"

namespace rescueplan::client {

void AddScenCommand(CLI::App& app, int* exit_code) {
  struct Options {
    std::string map, scen;
    bool local = false;
    std::string address = DefaultAddress();
    double timeout = 60;
    std::size_t limit = 0;
    std::size_t stride = 1;
    bool quiet = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "scen",
      "Run traditional A* on a MovingAI .map + .scen pair; print file length, ours and verdict "
      "per query; exit 3 on any mismatch beyond the printed precision");
  sub->add_option("map", o->map, "MovingAI .map file")->required();
  sub->add_option("scen", o->scen, "MovingAI .scen file")->required();
  sub->add_flag("--local", o->local, "Run in-process on the core library (no server)");
  sub->add_option("--address", o->address,
                  "Server address host:port (default $RESCUEPLAN_ADDRESS or 127.0.0.1:50051)");
  sub->add_option("--timeout", o->timeout, "Deadline of each server call, seconds");
  sub->add_option("--limit", o->limit, "Check at most this many queries (0: all)");
  sub->add_option("--stride", o->stride, "Check every K-th query only (default 1: all)")
      ->check(CLI::PositiveNumber);
  sub->add_flag("--quiet", o->quiet, "Print only mismatches and the summary");
  sub->callback([o, exit_code] {
    Result<Grid> grid = ReadMovingAiMap(o->map);
    if (!grid.ok()) {
      *exit_code = ReportFailure("scen", FromStatus(grid.status()));
      return;
    }
    Result<std::vector<ScenQuery>> queries = ReadMovingAiScen(o->scen);
    if (!queries.ok()) {
      *exit_code = ReportFailure("scen", FromStatus(queries.status()));
      return;
    }
    std::vector<std::size_t> chosen;
    for (std::size_t i = 0; i < queries->size(); i += o->stride) {
      if (o->limit != 0 && chosen.size() >= o->limit) break;
      chosen.push_back(i);
    }
    for (std::size_t i : chosen) {
      const ScenQuery& q = (*queries)[i];
      if (!grid->Inside(q.start) || !grid->Inside(q.goal)) {
        *exit_code = ReportFailure(
            "scen", Failure{"INVALID_ARGUMENT", o->scen + ": query " + std::to_string(i) +
                                                    " has a start or goal outside the " +
                                                    std::to_string(grid->rows()) + " x " +
                                                    std::to_string(grid->cols()) + " map"});
        return;
      }
    }

    std::unique_ptr<rescueplan::v1::PlannerService::Stub> stub;
    std::string session;
    if (!o->local) {
      MapSource source;
      source.label = "scen " + o->map;
      source.input.rows = grid->rows();
      source.input.cols = grid->cols();
      source.input.hypotheses.push_back(Hypothesis{"map", 1.0, *grid});
      UploadSettings settings;
      settings.timeout_seconds = o->timeout;
      UploadResult uploaded;
      auto channel = MakeChannel(o->address);
      if (Outcome bad = UploadMapSource(channel, source, settings, &uploaded)) {
        *exit_code = ReportFailure("scen", *bad);
        return;
      }
      session = uploaded.session_id;
      stub = rescueplan::v1::PlannerService::NewStub(channel);
    }

    AStar astar;
    Table table({"query", "bucket", "start", "goal", "file", "ours", "diff", "verdict"});
    std::size_t mismatches = 0;
    double worst = 0;
    for (std::size_t i : chosen) {
      const ScenQuery& q = (*queries)[i];
      double ours = 0;
      Path path;  // ours, for the precision rule (core CheckScenLength)
      if (q.start == q.goal) {
        ours = 0;  // Plan rejects start == goal (SPEC 2); the length is 0 by definition.
      } else if (o->local) {
        Result<SearchResult> r = astar.Search(*grid, grid->Index(q.start), grid->Index(q.goal),
                                              SearchOptions());
        if (!r.ok()) {
          *exit_code = ReportFailure("scen", FromStatus(Status(
              r.status().code(), o->scen + ": query " + std::to_string(i) + ": " +
                                     r.status().message())));
          return;
        }
        ours = r->length;
        path = std::move(r->path);
      } else {
        rescueplan::v1::PlanRequest request;
        request.set_session_id(session);
        request.mutable_start()->set_row(q.start.row);
        request.mutable_start()->set_col(q.start.col);
        request.mutable_goal()->set_row(q.goal.row);
        request.mutable_goal()->set_col(q.goal.col);
        request.set_strategy(rescueplan::v1::STRATEGY_MAP_K);
        request.set_map_index(0);
        rescueplan::v1::PlanResponse response;
        grpc::ClientContext context;
        SetTimeout(&context, o->timeout);
        const grpc::Status s = stub->Plan(&context, request, &response);
        if (!s.ok()) {
          Failure f = FromGrpc(s);
          f.message = o->scen + ": query " + std::to_string(i) + ": " + f.message;
          *exit_code = ReportFailure("scen", f);
          return;
        }
        if (response.hypotheses_size() != 1) {
          *exit_code = ReportFailure("scen", Failure{"INTERNAL", "server returned " +
                                                                     std::to_string(response.hypotheses_size()) +
                                                                     " hypothesis references, expected 1"});
          return;
        }
        ours = response.hypotheses(0).opt_length();  // resolution 1: metres == cells.
        for (const auto& cell : response.hypotheses(0).opt_path())
          path.push_back(grid->Index(cell.row(), cell.col()));
      }
      const double diff = ours - q.optimal_length;
      const ScenCheck check = CheckScenLength(q, path, grid->cols());
      const bool exact_ok = check.verdict == ScenVerdict::kMatch;
      const bool rounded_ok = check.verdict == ScenVerdict::kMatchRoundedSqrt2;
      const bool ok = exact_ok || rounded_ok;
      worst = std::max(worst, check.error_units);
      if (!ok) ++mismatches;
      if (!o->quiet || !ok)
        table.AddRow({std::to_string(i), std::to_string(q.bucket),
                      "(" + std::to_string(q.start.row) + ", " + std::to_string(q.start.col) + ")",
                      "(" + std::to_string(q.goal.row) + ", " + std::to_string(q.goal.col) + ")",
                      q.optimal_text, Fixed(ours, 8), Fixed(diff, 8),
                      exact_ok ? "ok" : (rounded_ok ? "ok (file's sqrt2 1.414213562)" : "MISMATCH")});
    }
    if (table.rows() > 0) std::cout << table.ToText();
    std::cout << chosen.size() << " queries checked (" << (o->local ? "local" : "server session " + session)
              << "), " << mismatches << " mismatches, largest |diff| " << Fixed(worst, 3)
              << " units of the last printed digit" << std::endl;
    if (mismatches > 0) {
      *exit_code = ReportFailure("scen", Failure{"MISMATCH",
                                                 std::to_string(mismatches) + " of " +
                                                     std::to_string(chosen.size()) +
                                                     " queries differ from " + o->scen +
                                                     " by more than one unit of the last printed digit",
                                                 kExitMismatch});
      return;
    }
    *exit_code = kExitOk;
  });
}

}  // namespace rescueplan::client
