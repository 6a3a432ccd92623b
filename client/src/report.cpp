// Plan and evaluation reports as text, CSV and JSON (see report.h).
#include "rescueplan/client/report.h"

#include <google/protobuf/util/json_util.h>

#include "rescueplan/client/common.h"
#include "rescueplan/core/cell_text.h"
#include "rescueplan/client/table.h"

namespace rescueplan::client {
namespace {

namespace pb = rescueplan::v1;

std::string F2(double v) { return Fixed(v, 2); }
std::string F3(double v) { return Fixed(v, 3); }

const char* RepairName(pb::RepairRule r) {
  return r == pb::REPAIR_RULE_REPLAN ? "replan" : "local";
}
const char* ConnectivityText(pb::Connectivity c) {
  return c == pb::CONNECTIVITY_FOUR ? "4-connected" : "8-connected";
}
const char* HeuristicText(pb::Heuristic h, pb::Connectivity c) {
  if (h == pb::HEURISTIC_EUCLIDEAN) return "euclidean";
  return c == pb::CONNECTIVITY_FOUR ? "manhattan" : "octile";
}

std::string TurnsText(const pb::TurnStats& t) {
  return "T " + std::to_string(t.turns()) + ", Z " + std::to_string(t.sharp_turns()) + ", M " +
         F2(t.angle_std_deg()) + " deg, S " + std::to_string(t.consecutive_turns());
}

// Per-hypothesis table of one strategy.
std::string HypothesisTable(const pb::StrategyReport& s) {
  Table t({"hyp", "name", "weight", "obs_m", "opt_m", "C_m", "CP_%", "conflicts", "T", "Z", "M_deg",
           "S", "CEV"});
  for (const pb::HypothesisOutcome& h : s.hypotheses())
    t.AddRow({std::to_string(h.index() + 1), h.name(), F3(h.weight()), F2(h.obs_length()),
              F2(h.opt_length()), F2(h.closeness()), F2(h.closeness_percent()),
              std::to_string(h.conflicts()), std::to_string(h.turns().turns()),
              std::to_string(h.turns().sharp_turns()), F2(h.turns().angle_std_deg()),
              std::to_string(h.turns().consecutive_turns()), F3(h.cev())});
  return t.ToText();
}

void AddSummaryRow(Table* t, const pb::StrategyReport& s) {
  if (!s.has_path()) {
    t->AddRow({s.label(), "-", "-", "-", "-", "-", "-", "-",
               "no path: " + s.status_code() + ": " + s.status_message()});
    return;
  }
  const pb::StrategySummary& m = s.summary();
  std::string note = s.auto_pick().empty() ? "" : "picked " + s.auto_pick();
  t->AddRow({s.label(), F2(m.planning_length()), F2(m.weighted_length()),
             F2(m.redundancy_percent()), F2(m.gap_percent()), F2(m.closeness_mean_percent()),
             F2(m.closeness_std_percent()), F3(m.cev_mean()), note});
}

void AddCsvRows(Table* t, const pb::StrategyReport& s, double bound) {
  const pb::StrategySummary& m = s.summary();
  if (!s.has_path()) {
    t->AddRow({s.label(), "false", "", "", "", "", F3(bound)});
    return;
  }
  for (const pb::HypothesisOutcome& h : s.hypotheses())
    t->AddRow({s.label(),
               "true",
               Fixed(m.planning_length(), 6),
               Fixed(m.weighted_length(), 6),
               Fixed(m.redundancy_percent(), 6),
               Fixed(m.gap_percent(), 6),
               Fixed(bound, 6),
               std::to_string(h.index() + 1),
               h.name(),
               Fixed(h.weight(), 6),
               Fixed(h.obs_length(), 6),
               Fixed(h.opt_length(), 6),
               Fixed(h.closeness(), 6),
               Fixed(h.closeness_percent(), 6),
               std::to_string(h.conflicts()),
               std::to_string(h.turns().turns()),
               std::to_string(h.turns().sharp_turns()),
               Fixed(h.turns().angle_std_deg(), 6),
               std::to_string(h.turns().consecutive_turns()),
               Fixed(h.cev(), 6)});
}

Table CsvTable() {
  return Table({"strategy",       "has_path",      "planning_length_m",   "weighted_length_m",
                "redundancy_pct", "gap_pct",       "clairvoyant_bound_m", "hypothesis",
                "name",           "weight",        "obs_length_m",        "opt_length_m",
                "closeness_m",    "closeness_pct", "conflicts",           "turns",
                "sharp_turns",    "angle_std_deg", "consecutive_turns",   "cev"});
}

std::string PrimaryBlock(const pb::StrategyReport& s) {
  std::string out;
  if (!s.has_path()) {
    out += "strategy " + s.label() + ": no path (" + s.status_code() + ": " + s.status_message() +
           ")\n";
    return out;
  }
  out += "strategy " + s.label() +
         (s.auto_pick().empty() ? "" : " (picked " + s.auto_pick() + ")") + ": planning path L_p " +
         F2(s.summary().planning_length()) + " m, " +
         std::to_string(s.planning_path_size() > 0 ? s.planning_path_size() : 0) + " cells, " +
         TurnsText(s.planning_turns()) + "\n";
  out += "L_w " + F2(s.summary().weighted_length()) + " m   R " +
         F2(s.summary().redundancy_percent()) + " %   G " + F2(s.summary().gap_percent()) +
         " %   CP mean " + F2(s.summary().closeness_mean_percent()) + " % (std " +
         F2(s.summary().closeness_std_percent()) + ")   CEV mean " + F3(s.summary().cev_mean()) +
         "\n\n";
  out += HypothesisTable(s);
  return out;
}

}  // namespace

std::string FormatPlanText(const pb::PlanResponse& r) {
  std::string out;
  out += "session " + r.session_id() + " (generation " + std::to_string(r.session_generation()) +
         ")   start " + FormatCell(r.start().row(), r.start().col()) + "   goal " +
         FormatCell(r.goal().row(), r.goal().col()) + "\n";
  out += std::string("repair ") + RepairName(r.repair()) + "   moves " +
         ConnectivityText(r.connectivity()) + "   heuristic " +
         HeuristicText(r.heuristic(), r.connectivity()) + "   corner cutting " +
         (r.allow_corner_cutting() ? "allowed" : "forbidden") + "\n";
  out += "clairvoyant bound B " + F2(r.clairvoyant_bound()) + " m   opt lengths:";
  for (const pb::HypothesisReference& h : r.hypotheses())
    out += " " + h.name() + " " + F2(h.opt_length());
  out += "\n\n";
  out += PrimaryBlock(r.primary());

  Table summary(
      {"strategy", "L_p_m", "L_w_m", "R_%", "G_%", "CP_mean_%", "CP_std_%", "CEV_mean", "note"});
  AddSummaryRow(&summary, r.primary());
  for (const pb::StrategyReport& b : r.baselines()) AddSummaryRow(&summary, b);
  out += "\n" + summary.ToText();

  if (r.baselines_size() > 0) {
    std::vector<std::string> headers{"strategy"};
    for (const pb::HypothesisReference& h : r.hypotheses()) headers.push_back(h.name() + "_obs_m");
    Table obs(headers);
    std::vector<std::string> opt_row{"opt_path"};
    for (const pb::HypothesisReference& h : r.hypotheses()) opt_row.push_back(F2(h.opt_length()));
    obs.AddRow(opt_row);
    auto add = [&](const pb::StrategyReport& s) {
      std::vector<std::string> row{s.label()};
      for (int i = 0; i < r.hypotheses_size(); ++i)
        row.push_back(s.has_path() && i < s.hypotheses_size() ? F2(s.hypotheses(i).obs_length())
                                                              : "-");
      obs.AddRow(row);
    };
    add(r.primary());
    for (const pb::StrategyReport& b : r.baselines()) add(b);
    out += "\n" + obs.ToText();
  }
  if (!r.cev_set().empty()) out += "\nCEV normalised over: " + r.cev_set() + "\n";
  out += "plan time " + F3(r.seconds()) + " s\n";
  return out;
}

std::string FormatPlanCsv(const pb::PlanResponse& r) {
  Table t = CsvTable();
  AddCsvRows(&t, r.primary(), r.clairvoyant_bound());
  for (const pb::StrategyReport& b : r.baselines()) AddCsvRows(&t, b, r.clairvoyant_bound());
  return t.ToCsv();
}

std::string FormatEvaluationText(const pb::EvaluatePathResponse& r) {
  std::string out = "session " + r.session_id() + " (generation " +
                    std::to_string(r.session_generation()) + ")\n";
  out += "clairvoyant bound B " + F2(r.evaluation().summary().clairvoyant_bound()) + " m\n\n";
  out += PrimaryBlock(r.evaluation());
  out += "evaluation time " + F3(r.seconds()) + " s\n";
  return out;
}

std::string FormatEvaluationCsv(const pb::EvaluatePathResponse& r) {
  Table t = CsvTable();
  AddCsvRows(&t, r.evaluation(), r.evaluation().summary().clairvoyant_bound());
  return t.ToCsv();
}

std::string ToJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  // Canonical proto3 JSON, as the HTTP API prints it: lowerCamelCase names, zeros and empty
  // fields printed (so hypotheses[0].index is 0, not missing). The readers of saved output
  // (--plan-json, --mission-json, evaluate --path) accept both spellings.
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = false;
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  if (out.empty() || out.back() != '\n') out.push_back('\n');
  return out;
}

}  // namespace rescueplan::client
