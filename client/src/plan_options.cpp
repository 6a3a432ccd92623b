// Shared plan / target options (see plan_options.h).
#include "rescueplan/client/plan_options.h"

#include <unistd.h>

#include <cmath>

#include "rescueplan/client/upload.h"

namespace rescueplan::client {

namespace pb = rescueplan::v1;

void AddTargetOptions(CLI::App* sub, TargetOptions* o) {
  sub->add_flag("--local", o->local,
                "Run in-process on the core library (no server); needs --manifest or --map");
  AddAddressOption(sub, &o->address);
  sub->add_option("--session", o->session, "Server session holding the hypotheses");
  sub->add_option("--timeout", o->timeout, "Deadline of each server call, seconds");
  AddMapSourceOptions(sub, &o->source);
}

Outcome OpenTarget(const TargetOptions& o, Target* target) {
  const bool has_source = HasMapSource(o.source);
  if (o.local) {
    if (!o.session.empty()) return UsageFailure("--local plans in-process; do not give --session");
    if (!has_source)
      return UsageFailure("--local needs the maps: give --manifest FILE or --map FILE --weight W");
    Result<MapSource> source = LoadMapSource(o.source);
    if (!source.ok()) return FromStatus(source.status());
    std::shared_ptr<const MapSet> maps;
    if (Outcome bad = BuildMapSet(source->input, &maps)) return bad;
    target->backend = MakeLocalBackend(std::move(maps));
    target->queries = std::move(source->queries);
    return std::nullopt;
  }
  auto channel = MakeChannel(o.address);
  std::string session = o.session;
  if (has_source) {
    Result<MapSource> source = LoadMapSource(o.source);
    if (!source.ok()) return FromStatus(source.status());
    UploadSettings settings;
    settings.session_id = o.session;
    settings.timeout_seconds = o.timeout;
    settings.progress = isatty(STDERR_FILENO) != 0;
    UploadResult result;
    if (Outcome bad = UploadMapSource(channel, *source, settings, &result)) return bad;
    session = result.session_id;
    target->queries = std::move(source->queries);
  }
  if (session.empty())
    return UsageFailure(
        "no maps to plan on: give --session ID, or --manifest/--map to upload them first, or "
        "--local with --manifest/--map");
  target->backend = MakeRemoteBackend(channel, session, o.timeout);
  return std::nullopt;
}

void AddPlanOptions(CLI::App* sub, PlanCliOptions* o, bool with_plan) {
  if (with_plan) {
    sub->add_option("--start", o->start, "Start cell ROW,COL (0-based; X,Y metres with --world)");
    sub->add_option("--goal", o->goal, "Goal cell ROW,COL (0-based; X,Y metres with --world)");
    sub->add_flag("--world", o->world, "Read --start and --goal as world points X,Y in metres");
    sub->add_option("--query", o->query,
                    "Use this query of the manifest (default: its first) for start, goal, gamma");
    sub->add_option("--gamma", o->gamma, "Penalty factor of the fused search, >= 1 (default 1.0)");
    sub->add_option("--strategy", o->strategy,
                    "fused, auto, map:K (K 1-based), optimistic, pessimistic or exact");
    sub->add_flag("--baselines", o->baselines,
                  "Also report every other strategy (algorithms.md §7)");
    sub->add_option("--exact-budget", o->exact_budget,
                    "Most states of the exact strategy (0: default 4,000,000)");
  }
  sub->add_option("--connectivity", o->connectivity, "Move model: 8 (default) or 4")
      ->check(CLI::IsMember({8, 4}));
  sub->add_flag("--corner-cutting", o->corner_cutting,
                "Allow diagonal moves past a blocked side cell (default: forbidden)");
  sub->add_option("--heuristic", o->heuristic,
                  "octile (the move model's distance; Manhattan when 4-connected) or euclidean")
      ->check(CLI::IsMember({"octile", "manhattan", "move_model", "euclidean"}));
  sub->add_option("--repair", o->repair, "Repair rule: local (the paper's, default) or replan")
      ->check(CLI::IsMember({"local", "replan"}));
  sub->add_option("--time-limit-ms", o->time_limit_ms, "Time budget in ms (0: server default)");
}

Result<pb::PlanOptions> ToProtoOptions(const PlanCliOptions& o) {
  pb::PlanOptions out;
  if (o.gamma != 0) out.set_gamma(o.gamma);
  out.set_connectivity(o.connectivity == 4 ? pb::CONNECTIVITY_FOUR : pb::CONNECTIVITY_EIGHT);
  out.set_allow_corner_cutting(o.corner_cutting);
  out.set_heuristic(o.heuristic == "euclidean" ? pb::HEURISTIC_EUCLIDEAN
                                               : pb::HEURISTIC_MOVE_MODEL);
  out.set_repair(o.repair == "replan" ? pb::REPAIR_RULE_REPLAN : pb::REPAIR_RULE_LOCAL);
  out.set_exact_state_budget(o.exact_budget);
  return out;
}

namespace {

Status SetStrategy(const std::string& text, pb::PlanRequest* r) {
  if (text == "fused") r->set_strategy(pb::STRATEGY_FUSED);
  else if (text == "auto") r->set_strategy(pb::STRATEGY_AUTO);
  else if (text == "optimistic") r->set_strategy(pb::STRATEGY_OPTIMISTIC);
  else if (text == "pessimistic") r->set_strategy(pb::STRATEGY_PESSIMISTIC);
  else if (text == "exact") r->set_strategy(pb::STRATEGY_EXACT);
  else if (text.rfind("map:", 0) == 0 || (text.rfind("map", 0) == 0 && text.size() > 3)) {
    const std::string k = text.substr(text[3] == ':' ? 4 : 3);
    char* end = nullptr;
    const long v = std::strtol(k.c_str(), &end, 10);
    if (k.empty() || end != k.c_str() + k.size() || v < 1 || v > 64)
      return Status::InvalidArgument("--strategy map:K needs K in 1..64 (1-based, as map1), got '" +
                                     text + "'");
    r->set_strategy(pb::STRATEGY_MAP_K);
    r->set_map_index(int(v - 1));
  } else {
    return Status::InvalidArgument(
        "--strategy must be fused, auto, map:K, optimistic, pessimistic or exact, got '" + text +
        "'");
  }
  return Status::Ok();
}

}  // namespace

Result<pb::PlanRequest> BuildPlanRequest(const PlanCliOptions& o,
                                         const std::vector<ManifestQueryInput>& queries) {
  pb::PlanRequest r;
  Result<pb::PlanOptions> options = ToProtoOptions(o);
  if (!options.ok()) return options.status();
  *r.mutable_options() = *options;
  if (Status s = SetStrategy(o.strategy, &r); !s.ok()) return s;
  r.set_include_baselines(o.baselines);
  r.set_time_limit_ms(o.time_limit_ms);

  if (!o.start.empty() || !o.goal.empty()) {
    if (o.start.empty() || o.goal.empty())
      return Status::InvalidArgument("give both --start and --goal");
    if (!o.query.empty())
      return Status::InvalidArgument("give --query or --start/--goal, not both");
    if (o.world) {
      Result<std::pair<double, double>> s = ParsePointArg(o.start, "--start");
      if (!s.ok()) return s.status();
      Result<std::pair<double, double>> g = ParsePointArg(o.goal, "--goal");
      if (!g.ok()) return g.status();
      r.mutable_start_world()->set_x(s->first);
      r.mutable_start_world()->set_y(s->second);
      r.mutable_goal_world()->set_x(g->first);
      r.mutable_goal_world()->set_y(g->second);
    } else {
      Result<Cell> s = ParseCellArg(o.start, "--start");
      if (!s.ok()) return s.status();
      Result<Cell> g = ParseCellArg(o.goal, "--goal");
      if (!g.ok()) return g.status();
      r.mutable_start()->set_row(s->row);
      r.mutable_start()->set_col(s->col);
      r.mutable_goal()->set_row(g->row);
      r.mutable_goal()->set_col(g->col);
    }
    return r;
  }
  if (queries.empty())
    return Status::InvalidArgument(
        "no start and goal: give --start ROW,COL --goal ROW,COL (or a manifest with queries)");
  const ManifestQueryInput* q = &queries[0];
  if (!o.query.empty()) {
    q = nullptr;
    std::string names;
    for (const ManifestQueryInput& candidate : queries) {
      if (candidate.name == o.query) q = &candidate;
      names += (names.empty() ? "" : ", ") + candidate.name;
    }
    if (q == nullptr)
      return Status::InvalidArgument("--query '" + o.query +
                                     "' is not in the manifest (it has: " + names + ")");
  }
  r.mutable_start()->set_row(q->start.row);
  r.mutable_start()->set_col(q->start.col);
  r.mutable_goal()->set_row(q->goal.row);
  r.mutable_goal()->set_col(q->goal.col);
  if (o.gamma == 0 && q->gamma) r.mutable_options()->set_gamma(*q->gamma);
  return r;
}

}  // namespace rescueplan::client
