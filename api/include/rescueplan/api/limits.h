// Limits: the one model of what a request may ask for. The defaults below are THE defaults: the
// server's flags start from them (server/config), the conversions enforce them (convert.h,
// handlers.h) and the client's --local runs with them, so a local run accepts and rejects what a
// default server does.
//
// Thread-safety: a plain value.
#pragma once

#include <cstdint>

#include "rescueplan/core/map_set.h"

namespace rescueplan::api {

// Most cells a grid may have: a cell index is a 32-bit int (row * cols + col). The core's one
// definition (grid.h), so the server's --max-cells bound and Grid agree.
using ::rescueplan::kMaxAddressableCells;

// Fixed bounds of request fields (documented in planner.proto; not server flags). They keep every
// figure the planner computes finite: a resolution of 1e308 m made lengths infinite.
inline constexpr double kMinResolution = 1e-6;  // Metres per cell, CreateSession.resolution.
inline constexpr double kMaxResolution = 1e6;
inline constexpr double kMaxAbsOrigin = 1e9;        // |origin_x|, |origin_y|, metres.
inline constexpr double kMaxAbsWorld = 1e12;        // |x|, |y| of a WorldPoint, metres.
inline constexpr double kMaxGamma = 1000;           // PlanOptions.gamma in [1, kMaxGamma].
inline constexpr double kMaxWeight = 1e6;           // HypothesisChunk.weight in (0, kMaxWeight].
inline constexpr std::size_t kMaxLabelBytes = 256;  // CreateSession.label.
inline constexpr std::size_t kMaxNameBytes = 64;    // Hypothesis and obstacle names.
inline constexpr int kMaxGeneratorIterations = 10'000;  // GenerateHypotheses.max_iterations.

struct Limits {
  // Most cells (rows * cols) of one session's grid (2048 x 2048), at most kMaxAddressableCells.
  std::int64_t max_cells = 4'194'304;
  // Most hypotheses per session, 1 .. kMaxHypotheses (the core's limit).
  int max_hypotheses = kMaxHypotheses;
  // Most live sessions.
  int max_sessions = 1000;
  // Most bytes all sessions' map sets may hold together (MapSet::MemoryBytes): 1 GiB.
  std::int64_t max_memory_bytes = std::int64_t(1) << 30;
  // Largest exact_state_budget a request may ask for (states).
  std::uint64_t max_exact_states = 16'000'000;
  // Plan / evaluate / generate time budget when the request gives none, milliseconds.
  std::int64_t default_plan_ms = 30'000;
  // Largest time budget a request may ask for, milliseconds.
  std::int64_t max_plan_ms = 300'000;
  // Idle time-to-live of a session when CreateSession gives none, seconds.
  std::int64_t default_ttl_s = 3600;
  // Largest TTL a session may ask for, seconds (one day).
  std::int64_t max_ttl_s = 86'400;
  // Most cells one session's belief may know (observed free or blocked); an Observe past it fails
  // with kResourceExhausted and changes nothing. The default is max_cells' default: a mission may
  // come to know a whole grid of the largest default size.
  std::int64_t max_observed_cells = 4'194'304;
};

}  // namespace rescueplan::api
