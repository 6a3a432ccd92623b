// `rescueplan reset-belief`: drops the session's belief (ResetBelief), so later plans use the
// prior weights again; optionally sets the session's mismatch factor.
#include <iostream>
#include <memory>

#include "rescueplan/client/commands.h"
#include "rescueplan/client/common.h"
#include "rescueplan/client/report.h"
#include "rescueplan/v1/planner.grpc.pb.h"

namespace rescueplan::client {
namespace {

namespace pb = rescueplan::v1;

struct ResetBeliefOptions {
  std::string address = DefaultAddress();
  std::string session;
  double timeout = 120;
  double eps = 0;
  CLI::Option* eps_option = nullptr;
  bool json = false;
};

std::string FormatResetText(const std::string& session, const pb::BeliefInfo& b) {
  std::string out = "session " + session + ": belief reset, plans use the prior weights (belief " +
                    "generation " + std::to_string(b.generation()) + ", eps " +
                    Fixed(b.mismatch_factor(), 3) + ")\n";
  out += "  index  name  prior\n";
  for (const pb::HypothesisBelief& h : b.hypotheses())
    out += "  " + std::to_string(h.index()) + "  " + h.name() + "  " + Fixed(h.prior_weight(), 4) +
           "\n";
  return out;
}

int RunResetBelief(const ResetBeliefOptions& o) {
  if (o.session.empty()) return ReportFailure("reset-belief", UsageFailure("give --session ID"));
  pb::ResetBeliefRequest request;
  request.set_session_id(o.session);
  if (o.eps_option->count() > 0) request.set_mismatch_factor(o.eps);
  pb::ResetBeliefResponse response;
  auto stub = pb::PlannerService::NewStub(MakeChannel(o.address));
  if (Outcome bad =
          CallRemote(*stub, &pb::PlannerService::Stub::ResetBelief, request, &response, o.timeout))
    return ReportFailure("reset-belief", *bad);
  std::cout << (o.json ? ToJson(response) : FormatResetText(o.session, response.belief()));
  std::cout.flush();
  return kExitOk;
}

}  // namespace

void AddResetBeliefCommand(CLI::App& app, int* exit_code) {
  auto [sub, o] = AddSubcommand(
      app, "reset-belief", RunResetBelief, exit_code,
      "Drop the session's belief (ResetBelief): what Observe learnt is forgotten and plans use "
      "the prior weights again");
  sub->add_option("--session", o->session, "The session id")->required();
  AddAddressOption(sub, &o->address);
  sub->add_option("--timeout", o->timeout, "Deadline of the call, seconds");
  o->eps_option = sub->add_option(
      "--eps", o->eps, "Also set the session's mismatch factor, in [0, 1) (default: unchanged)");
  sub->add_flag("--json", o->json, "Print the ResetBeliefResponse as proto3 JSON");
}

}  // namespace rescueplan::client
