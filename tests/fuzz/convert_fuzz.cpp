// Fuzz target: request conversion, the way the service's handlers run it. The first input byte
// picks the request type, the rest is that message's protobuf encoding:
//   0 CreateSessionRequest      -> ToSessionGeometry
//   1 PlanRequest               -> ToPlanRequest, ToTimeBudget, Plan, FillPlanResponse
//   2 EvaluatePathRequest       -> ToPath, ToPlanOptions, EvaluatePath, FillStrategyReport
//   3 GenerateHypothesesRequest -> ToPrior, ToGeneratorOptions, ToGrid, GenerateHypotheses
// Plans and generations run on a small 12 x 12 map set with a stop check that ends them after a
// fixed amount of work, so a run is bounded and deterministic. Whatever a conversion accepts, the
// core must handle without crashing, and the figures of a returned report must be finite.
#include <cmath>

#include "fuzz_api.h"
#include "rescueplan/core/hypotheses.h"
#include "rescueplan/core/strategies.h"

namespace {

using namespace rescueplan;
namespace pb = ::rescueplan::v1;
namespace api = fuzz::api;

constexpr int kRows = 12, kCols = 12;
constexpr int kStopPolls = 8;  // Searches poll every kStopPollInterval expansions.
// Generation cost grows with samples^2 (clustering); larger requests are the memory budget's
// business, checked by the service tests, not here.
constexpr int kMaxFuzzSamples = 400;

const MapSet& Maps() {
  static const MapSet maps = fuzz::SmallMapSet(kRows, kCols);
  return maps;
}

api::SessionGeometry Geometry() {
  api::SessionGeometry g;
  g.rows = kRows;
  g.cols = kCols;
  g.resolution = Maps().resolution();
  g.origin_x = Maps().origin_x();
  g.origin_y = Maps().origin_y();
  return g;
}

void CheckResult(const StrategyResult& r) {
  if (!r.status.ok()) return;
  FUZZ_CHECK(!r.planning_path.empty());
  FUZZ_CHECK(std::isfinite(r.planning_length) && std::isfinite(r.weighted_length));
  FUZZ_CHECK(int(r.per_hypothesis.size()) == Maps().size());
}

void CreateSession(const std::string& bytes, const api::Limits& limits) {
  pb::CreateSessionRequest request;
  if (!request.ParseFromString(bytes)) return;
  api::SessionGeometry geometry;
  std::int64_t ttl = 0;
  if (!api::ToSessionGeometry(request, limits, &geometry, &ttl).ok()) return;
  FUZZ_CHECK(geometry.rows > 0 && geometry.cols > 0);
  FUZZ_CHECK(std::int64_t(geometry.rows) * geometry.cols <= limits.max_cells);
  FUZZ_CHECK(std::isfinite(geometry.resolution) && geometry.resolution > 0);
  FUZZ_CHECK(ttl > 0 && ttl <= limits.max_ttl_s);
}

void PlanCall(const std::string& bytes, const api::Limits& limits) {
  pb::PlanRequest request;
  if (!request.ParseFromString(bytes)) return;
  Result<PlanRequest> plan = api::ToPlanRequest(request, Maps(), limits);
  if (!plan.ok()) return;
  FUZZ_CHECK(Maps().grid(0).Inside(plan->start) && Maps().grid(0).Inside(plan->goal));
  std::int64_t budget_ms = 0;
  if (!api::ToTimeBudget(request.time_limit_ms(), limits, &budget_ms).ok()) return;
  FUZZ_CHECK(budget_ms > 0 && budget_ms <= limits.max_plan_ms);
  Result<PlanReport> report = Plan(Maps(), *plan, fuzz::StopAfterPolls(kStopPolls));
  if (!report.ok()) return;
  CheckResult(report->primary);
  for (const StrategyResult& b : report->baselines) CheckResult(b);
  pb::PlanResponse response;
  api::FillPlanResponse(*report, Maps(), request.omit_paths(), &response);
}

void EvaluateCall(const std::string& bytes, const api::Limits& limits) {
  pb::EvaluatePathRequest request;
  if (!request.ParseFromString(bytes)) return;
  Result<Path> path = api::ToPath(request.path(), Maps(), "path");
  if (!path.ok()) return;
  for (int cell : *path) FUZZ_CHECK(cell >= 0 && std::size_t(cell) < Maps().cells());
  Result<PlanOptions> options = api::ToPlanOptions(request.options(), limits);
  if (!options.ok()) return;
  Result<StrategyResult> result =
      EvaluatePath(Maps(), *path, *options, fuzz::StopAfterPolls(kStopPolls));
  if (!result.ok()) return;
  CheckResult(*result);
  pb::StrategyReport report;
  api::FillStrategyReport(*result, Maps(), {}, 0.0, request.omit_paths(), &report);
}

void GenerateCall(const std::string& bytes, const api::Limits& limits) {
  pb::GenerateHypothesesRequest request;
  if (!request.ParseFromString(bytes)) return;
  (void)api::ToGrid(request.fixed(), Geometry(), "fixed");
  Result<HypothesisPrior> prior = api::ToPrior(request, Geometry());
  if (!prior.ok()) return;
  Result<GeneratorOptions> options = api::ToGeneratorOptions(request, limits);
  if (!options.ok()) return;
  if (options->samples > kMaxFuzzSamples || options->max_iterations > 100) return;
  Result<MapSet> maps = GenerateHypotheses(*prior, *options, fuzz::StopAfterPolls(kStopPolls));
  if (!maps.ok()) return;
  FUZZ_CHECK(maps->rows() == kRows && maps->cols() == kCols);
  FUZZ_CHECK(maps->size() >= 1 && maps->size() <= options->clusters);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  api::Limits limits;
  limits.max_cells = 1 << 20;
  limits.max_exact_states = 200'000;  // Keeps the exact strategy's workspace small.
  const std::string bytes = fuzz::AsString(data + 1, size - 1);
  switch (data[0] % 4) {
    case 0: CreateSession(bytes, limits); break;
    case 1: PlanCall(bytes, limits); break;
    case 2: EvaluateCall(bytes, limits); break;
    case 3: GenerateCall(bytes, limits); break;
  }
  return 0;
}
