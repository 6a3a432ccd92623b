// How the client prints Plan and EvaluatePath responses: aligned tables for people, one flat CSV
// table (a row per strategy and hypothesis) for tools, and protobuf JSON.
//
// Thread-safety: pure functions.
#pragma once

#include <string>

#include <google/protobuf/message.h>

#include "rescueplan/v1/planner.pb.h"

namespace rescueplan::client {

// Header lines, the primary strategy's per-hypothesis table (obs/opt lengths, closeness, turns,
// CEV), a summary table with one row per strategy (L_p, L_w, R, G, closeness mean/std, CEV) and,
// with baselines, each strategy's obs length per hypothesis.
std::string FormatPlanText(const rescueplan::v1::PlanResponse& response);
// Columns: strategy, has_path, planning_length_m, weighted_length_m, redundancy_pct, gap_pct,
// clairvoyant_bound_m, hypothesis, name, weight, obs_length_m, opt_length_m, closeness_m,
// closeness_pct, conflicts, turns, sharp_turns, angle_std_deg, consecutive_turns, cev.
std::string FormatPlanCsv(const rescueplan::v1::PlanResponse& response);

std::string FormatEvaluationText(const rescueplan::v1::EvaluatePathResponse& response);
std::string FormatEvaluationCsv(const rescueplan::v1::EvaluatePathResponse& response);

// Pretty canonical proto3 JSON (lowerCamelCase names, zeros printed: what the HTTP API prints),
// ending in '\n'.
std::string ToJson(const google::protobuf::Message& message);

}  // namespace rescueplan::client
