#include "experiment/experiment_command.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>

#include "experiment/markdown.h"
#include "experiment/missions.h"
#include "experiment/report.h"
#include "experiment/scenarios.h"
#include "experiment/suite.h"
#include "experiment/tables.h"
#include "map_formats.h"

namespace rescueplan::client {
namespace {

using namespace rescueplan::client::experiment;

// One line on stderr, then exit 1. Not an exception: the client's RunClient reports every
// CLI::ParseError (RuntimeError included) as a usage error with a second line, and a failed
// experiment is not a usage error.
[[noreturn]] void Fail(const std::string& what, const Status& s) {
  std::cout.flush();
  std::cerr << "rescueplan experiment " << what << ": " << s.ToString() << std::endl;
  std::exit(1);
}

void Output(const std::string& text, const std::string& out, const std::string& what) {
  if (out.empty() || out == "-") {
    std::cout << text;
    return;
  }
  Status s = WriteWholeFile(out, text);
  if (!s.ok()) Fail(what, s);
  std::cerr << "wrote " << out << "\n";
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
  MissionSuiteOptions missions;
  std::string figure;  // Mission figure SVG ("" = next to --out as experiments_mission.svg).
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

void AddMissionFlags(CLI::App* c, Options* o, const std::string& prefix) {
  c->add_option(prefix + "count", o->missions.count, "Mission scenarios (>= 1)")
      ->capture_default_str();
  c->add_option(prefix + "seed", o->missions.seed, "Mission suite seed")->capture_default_str();
  c->add_option("--figure", o->figure,
                "Mission figure SVG (default: experiments_mission.svg next to --out; '-' for none)");
}

std::string MissionCommandFlags(const MissionSuiteOptions& m, const std::string& prefix) {
  return " " + prefix + "count " + std::to_string(m.count) + " " + prefix + "seed " +
         std::to_string(m.seed);
}

// Runs the mission suite, writes its figure and returns its Markdown section.
std::string MissionSection(const Options& o, const std::string& what) {
  MissionSuiteOptions mo = o.missions;
  mo.threads = o.suite.threads;
  if (isatty(STDERR_FILENO))
    mo.progress = [](int done, int count) {
      if (done % 10 == 0 || done == count)
        std::fprintf(stderr, "\rmissions: %d/%d scenarios%s", done, count, done == count ? "\n" : "");
    };
  Result<MissionSuiteResult> r = RunMissionSuite(mo);
  if (!r.ok()) Fail(what, r.status());
  std::string figure = o.figure, link;
  if (figure.empty() && !o.out.empty() && o.out != "-") {
    const auto slash = o.out.rfind('/');
    figure = (slash == std::string::npos ? "" : o.out.substr(0, slash + 1)) + "experiments_mission.svg";
  }
  if (!figure.empty() && figure != "-") {
    int sc = 0, radius = 0, variant = 0;
    PickFigureMission(*r, &sc, &radius, &variant);
    Result<std::string> svg = RenderFigureMission(mo, sc, radius, variant);
    if (!svg.ok()) Fail(what, svg.status());
    Status s = WriteWholeFile(figure, *svg);
    if (!s.ok()) Fail(what, s);
    std::cerr << "wrote " << figure << "\n";
    const auto slash = figure.rfind('/');
    link = slash == std::string::npos ? figure : figure.substr(slash + 1);
  }
  return RenderMissionSection(*r, link);
}

}  // namespace

void AddExperimentCommand(CLI::App& app) {
  auto opts = std::make_shared<Options>();
  CLI::App* exp = app.add_subcommand(
      "experiment", "Rebuild the paper's experiments (SPEC 9) in-process: scenarios, tables, suite");
  exp->require_subcommand(1);

  CLI::App* make = exp->add_subcommand(
      "make-scenarios", "Regenerate the paper look-alike map sets (manifest.json + .map files)");
  make->add_option("--out", opts->out_dir, "Folder to write <name>/ into")->capture_default_str();
  make->callback([opts]() {
    std::vector<std::string> written;
    Status s = MakeScenarios(opts->out_dir, &written);
    if (!s.ok()) Fail("make-scenarios", s);
    for (const std::string& f : written) std::cout << "wrote " << f << "\n";
  });

  CLI::App* paper = exp->add_subcommand(
      "paper", "Print the paper's Tables 2-12 on the committed scenarios, with our extra columns");
  paper->add_option("--scenarios", opts->scenarios, "Folder holding base/, large/, six/")
      ->capture_default_str();
  paper->add_option("--repair", opts->repair, "local, replan or both")
      ->check(CLI::IsMember({"local", "replan", "both"}))
      ->capture_default_str();
  paper->add_option("--out", opts->out, "Write the Markdown here instead of stdout");
  paper->callback([opts]() {
    Result<PaperResults> r = RunPaperExperiments(opts->scenarios, ParseRules(opts->repair));
    if (!r.ok()) Fail("paper", r.status());
    Output(RenderPaperTables(*r), opts->out, "paper");
  });

  CLI::App* suite = exp->add_subcommand(
      "suite", "Run the seeded multi-map suite and print its summary (both repair rules)");
  AddSuiteFlags(suite, opts.get());
  suite->add_option("--out", opts->out, "Write the Markdown here instead of stdout");
  suite->callback([opts]() {
    SuiteOptions so = opts->suite;
    so.progress = Progress();
    Result<SuiteResult> r = RunSuite(so);
    if (!r.ok()) Fail("suite", r.status());
    Output(RenderSuite(*r) + "Suite time: " + Fixed(r->seconds, 1) + " s with " +
               std::to_string(so.threads) + " threads.\n",
           opts->out, "suite");
  });

  CLI::App* missions = exp->add_subcommand(
      "missions", "Run the closed-loop mission experiment (issue 11) and print its section");
  missions->add_option("--count", opts->missions.count, "Mission scenarios (>= 1)")
      ->capture_default_str();
  missions->add_option("--seed", opts->missions.seed, "Mission suite seed")->capture_default_str();
  missions->add_option("--threads", opts->suite.threads, "Worker threads (results do not depend on it)")
      ->capture_default_str();
  missions->add_option("--figure", opts->figure, "Also write the mission figure to this SVG file");
  missions->add_option("--out", opts->out, "Write the Markdown here instead of stdout");
  missions->callback([opts]() {
    Options o = *opts;
    if (o.figure.empty()) o.figure = "-";
    Output(MissionSection(o, "missions"), opts->out, "missions");
  });

  CLI::App* report = exp->add_subcommand(
      "report", "Write docs/experiments.md: the paper's tables, the suite and what they say");
  report->add_option("--scenarios", opts->scenarios, "Folder holding base/, large/, six/")
      ->capture_default_str();
  report->add_option("--out", opts->out, "Report file (stdout when omitted)");
  AddSuiteFlags(report, opts.get());
  AddMissionFlags(report, opts.get(), "--mission-");
  report->callback([opts]() {
    Result<PaperResults> paper =
        RunPaperExperiments(opts->scenarios, {RepairRule::kLocal, RepairRule::kReplan});
    if (!paper.ok()) Fail("report", paper.status());
    SuiteOptions so = opts->suite;
    so.progress = Progress();
    Result<SuiteResult> s = RunSuite(so);
    if (!s.ok()) Fail("report", s.status());
    ReportInputs in;
    in.scenarios_dir = opts->scenarios;
    in.suite = so;
    in.command = "rescueplan experiment report --scenarios " + opts->scenarios + " --out " +
                 (opts->out.empty() ? "-" : opts->out) + " --count " + std::to_string(so.count) +
                 " --seed " + std::to_string(so.seed) + " --threads " + std::to_string(so.threads);
    if (so.min_side != 50 || so.max_side != 200)
      in.command += " --min-side " + std::to_string(so.min_side) + " --max-side " +
                    std::to_string(so.max_side);
    if (so.samples != 100) in.command += " --samples " + std::to_string(so.samples);
    in.command += MissionCommandFlags(opts->missions, "--mission-");
    if (!opts->figure.empty()) in.command += " --figure " + opts->figure;
    const std::string missions = MissionSection(*opts, "report");
    Output(RenderReport(in, *paper, *s) + missions, opts->out, "report");
  });
}

}  // namespace rescueplan::client
