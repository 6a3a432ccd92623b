// docs/experiments.md: the paper's tables on the committed scenarios and the seeded suite, with
// the command that made it, the machine and run time, and a section stating plainly, from the
// numbers of this very run, where our results support the paper's claims and where they do not.
//
// Thread-safety: pure functions (RunSuite starts and joins its own threads).
#pragma once

#include <string>

#include "rescueplan/client/experiment/suite.h"
#include "rescueplan/client/experiment/tables.h"

namespace rescueplan::client::experiment {

struct ReportInputs {
  std::string command;  // The command line that made the report (written at the top).
  std::string scenarios_dir;
  SuiteOptions suite;
};

// The whole Markdown document from finished runs.
std::string RenderReport(const ReportInputs& in, const PaperResults& paper,
                         const SuiteResult& suite);

// The "what our results say about the paper's claims" section alone.
std::string RenderClaims(const PaperResults& paper, const SuiteResult& suite);

// "model name" of /proc/cpuinfo and the hardware thread count, or "unknown".
std::string MachineLine();

}  // namespace rescueplan::client::experiment
