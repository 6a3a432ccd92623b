// The `rescueplan experiment` subcommand (algorithms.md §9): rebuild the paper's experiments from
// the committed scenario files and run the seeded suite, all in-process on core/ (no server
// needed).
//
//   rescueplan experiment make-scenarios --out scenarios
//   rescueplan experiment paper --scenarios scenarios [--repair local|replan|both]
//   rescueplan experiment suite --count 1000 --seed 2025 [--threads 2]
//   rescueplan experiment missions --count 300 --seed 2026 [--figure FILE]
//   rescueplan experiment report --scenarios scenarios --out docs/experiments.md
//       [--mission-count 300 --mission-seed 2026 --figure FILE]
//
// Each prints Markdown (or writes --out) and stores exit code 0 in *exit_code; on failure it
// prints one line to stderr ("rescueplan experiment paper: NOT_FOUND: ...") and stores 1.
// Thread-safety: registration happens once, before parsing.
#pragma once

#include <CLI/CLI.hpp>

namespace rescueplan::client {

void AddExperimentCommand(CLI::App& app, int* exit_code);

}  // namespace rescueplan::client
