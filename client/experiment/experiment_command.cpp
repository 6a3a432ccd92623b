#include "experiment/experiment_command.h"

#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "experiment/markdown.h"
#include "experiment/report.h"
#include "experiment/scenarios.h"
#include "experiment/suite.h"
#include "experiment/tables.h"
#include "io/map_formats.h"

namespace rescueplan::client {
namespace {

using namespace rescueplan::client::experiment;

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;

// One line on stderr; the exit code for main. Not an exception: the client's RunClient reports
// every CLI::ParseError (RuntimeError included) as a usage error with a second line, and a failed
// experiment is not a usage error.
int Fail(const std::string& what, const Status& s) {
  std::cout.flush();
  std::cerr << "rescueplan experiment " << what << ": " << s.ToString() << std::endl;
  return kExitFailure;
}

int Output(const std::string& text, const std::string& out, const std::string& what) {
  if (out.empty() || out == "-") {
    std::cout << text;
    return kExitOk;
  }
  Status s = WriteWholeFile(out, text);
  if (!s.ok()) return Fail(what, s);
  std::cerr << "wrote " << out << "\n";
  return kExitOk;
}

std::vector<RepairRule> ParseRules(const std::string& text) {
  if (text == "local") return {RepairRule::kLocal};
  if (text == "replan") return {RepairRule::kReplan};
  return {RepairRule::kLocal, RepairRule::kReplan};
}

// A one-line progress counter on a terminal only (stderr), so piped output stays clean.
std::function<void(int, int)> Progress() {
  if (!isatty(STDERR_FILENO)) return {};
  return [](int done, int count) {
    if (done % 10 == 0 || done == count)
      std::fprintf(stderr, "\rsuite: %d/%d scenarios%s", done, count, done == count ? "\n" : "");
  };
}

struct Options {
  std::string out_dir = "scenarios";
  std::string scenarios = "scenarios";
  std::string repair = "both";
  std::string out;
  SuiteOptions suite;
};

void AddSuiteFlags(CLI::App* c, Options* o) {
  c->add_option("--count", o->suite.count, "Scenarios in the suite (>= 1)")->capture_default_str();
  c->add_option("--seed", o->suite.seed, "Suite seed")->capture_default_str();
  c->add_option("--threads", o->suite.threads, "Worker threads (results do not depend on it)")
      ->capture_default_str();
  c->add_option("--min-side", o->suite.min_side, "Smallest grid side")->capture_default_str();
  c->add_option("--max-side", o->suite.max_side, "Largest grid side")->capture_default_str();
  c->add_option("--samples", o->suite.samples, "Generator samples M per scenario")
      ->capture_default_str();
}

int RunMakeScenarios(const Options& o) {
  std::vector<std::string> written;
  Status s = MakeScenarios(o.out_dir, &written);
  if (!s.ok()) return Fail("make-scenarios", s);
  for (const std::string& f : written) std::cout << "wrote " << f << "\n";
  return kExitOk;
}

int RunPaper(const Options& o) {
  Result<PaperResults> r = RunPaperExperiments(o.scenarios, ParseRules(o.repair));
  if (!r.ok()) return Fail("paper", r.status());
  return Output(RenderPaperTables(*r), o.out, "paper");
}

int RunSuiteCommand(const Options& o) {
  SuiteOptions so = o.suite;
  so.progress = Progress();
  Result<SuiteResult> r = RunSuite(so);
  if (!r.ok()) return Fail("suite", r.status());
  return Output(RenderSuite(*r) + "Suite time: " + Fixed(r->seconds, 1) + " s with " +
                    std::to_string(so.threads) + " threads.\n",
                o.out, "suite");
}

// The command line that regenerates the report, written into it.
std::string ReportCommandLine(const Options& o, const SuiteOptions& so) {
  std::string command = "rescueplan experiment report --scenarios " + o.scenarios + " --out " +
                        (o.out.empty() ? "-" : o.out) + " --count " + std::to_string(so.count) +
                        " --seed " + std::to_string(so.seed) + " --threads " +
                        std::to_string(so.threads);
  if (so.min_side != 50 || so.max_side != 200)
    command += " --min-side " + std::to_string(so.min_side) + " --max-side " +
               std::to_string(so.max_side);
  if (so.samples != 100) command += " --samples " + std::to_string(so.samples);
  return command;
}

int RunReport(const Options& o) {
  Result<PaperResults> paper =
      RunPaperExperiments(o.scenarios, {RepairRule::kLocal, RepairRule::kReplan});
  if (!paper.ok()) return Fail("report", paper.status());
  SuiteOptions so = o.suite;
  so.progress = Progress();
  Result<SuiteResult> s = RunSuite(so);
  if (!s.ok()) return Fail("report", s.status());
  ReportInputs in;
  in.scenarios_dir = o.scenarios;
  in.suite = so;
  in.command = ReportCommandLine(o, so);
  return Output(RenderReport(in, *paper, *s), o.out, "report");
}

}  // namespace

void AddExperimentCommand(CLI::App& app, int* exit_code) {
  auto opts = std::make_shared<Options>();
  CLI::App* exp = app.add_subcommand(
      "experiment", "Rebuild the paper's experiments (SPEC 9) in-process: scenarios, tables, suite");
  exp->require_subcommand(1);

  CLI::App* make = exp->add_subcommand(
      "make-scenarios", "Regenerate the paper look-alike map sets (manifest.json + .map files)");
  make->add_option("--out", opts->out_dir, "Folder to write <name>/ into")->capture_default_str();
  make->callback([opts, exit_code]() { *exit_code = RunMakeScenarios(*opts); });

  CLI::App* paper = exp->add_subcommand(
      "paper", "Print the paper's Tables 2-12 on the committed scenarios, with our extra columns");
  paper->add_option("--scenarios", opts->scenarios, "Folder holding base/, large/, six/")
      ->capture_default_str();
  paper->add_option("--repair", opts->repair, "local, replan or both")
      ->check(CLI::IsMember({"local", "replan", "both"}))
      ->capture_default_str();
  paper->add_option("--out", opts->out, "Write the Markdown here instead of stdout");
  paper->callback([opts, exit_code]() { *exit_code = RunPaper(*opts); });

  CLI::App* suite = exp->add_subcommand(
      "suite", "Run the seeded multi-map suite and print its summary (both repair rules)");
  AddSuiteFlags(suite, opts.get());
  suite->add_option("--out", opts->out, "Write the Markdown here instead of stdout");
  suite->callback([opts, exit_code]() { *exit_code = RunSuiteCommand(*opts); });

  CLI::App* report = exp->add_subcommand(
      "report", "Write docs/experiments.md: the paper's tables, the suite and what they say");
  report->add_option("--scenarios", opts->scenarios, "Folder holding base/, large/, six/")
      ->capture_default_str();
  report->add_option("--out", opts->out, "Report file (stdout when omitted)");
  AddSuiteFlags(report, opts.get());
  report->callback([opts, exit_code]() { *exit_code = RunReport(*opts); });
}

}  // namespace rescueplan::client
