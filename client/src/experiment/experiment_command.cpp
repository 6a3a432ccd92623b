#include "rescueplan/client/experiment/experiment_command.h"

#include <unistd.h>

#include <cstdio>
#include <functional>
#include <iostream>
#include <memory>
#include <string>

#include "rescueplan/client/experiment/markdown.h"
#include "rescueplan/client/experiment/missions.h"
#include "rescueplan/client/experiment/report.h"
#include "rescueplan/client/experiment/scenarios.h"
#include "rescueplan/client/experiment/suite.h"
#include "rescueplan/client/experiment/tables.h"
#include "rescueplan/client/io/map_formats.h"
#include "rescueplan/client/progress.h"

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

// A one-line progress counter on a terminal only (stderr), so piped output stays clean. The line
// lives as long as the returned function (shared by its copies).
std::function<void(int, int)> Progress(const std::string& label) {
  if (!StderrIsTerminal()) return {};
  auto line = std::make_shared<ProgressLine>(label, "scenarios");
  return [line](int done, int count) {
    line->Update(done, count);
    if (done == count) line->Finish();
  };
}

// The paper's tables: a ticker of the elapsed time on a terminal.
Result<PaperResults> PaperWithProgress(const std::string& scenarios,
                                       const std::vector<RepairRule>& rules) {
  ElapsedTicker ticker("paper tables");
  return RunPaperExperiments(scenarios, rules);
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
  c->add_option(
      "--figure", o->figure,
      "Mission figure SVG (default: experiments_mission.svg next to --out; '-' for none)");
}

std::string MissionCommandFlags(const MissionSuiteOptions& m, const std::string& prefix) {
  return " " + prefix + "count " + std::to_string(m.count) + " " + prefix + "seed " +
         std::to_string(m.seed);
}

// Where the mission figure goes: --figure, else experiments_mission.svg next to --out ("" or
// "-": none).
std::string FigurePath(const Options& o) {
  if (!o.figure.empty() || o.out.empty() || o.out == "-") return o.figure;
  const auto slash = o.out.rfind('/');
  return (slash == std::string::npos ? "" : o.out.substr(0, slash + 1)) + "experiments_mission.svg";
}

// Runs the mission suite, writes its figure and returns its Markdown section.
Result<std::string> MissionSection(const Options& o) {
  MissionSuiteOptions mo = o.missions;
  mo.threads = o.suite.threads;
  mo.progress = Progress("missions");
  Result<MissionSuiteResult> r = RunMissionSuite(mo);
  if (!r.ok()) return r.status();
  const std::string figure = FigurePath(o);
  std::string link;
  if (!figure.empty() && figure != "-") {
    int sc = 0, radius = 0, variant = 0;
    PickFigureMission(*r, &sc, &radius, &variant);
    Result<std::string> svg = RenderFigureMission(mo, sc, radius, variant);
    if (!svg.ok()) return svg.status();
    if (Status s = WriteWholeFile(figure, *svg); !s.ok()) return s;
    std::cerr << "wrote " << figure << "\n";
    const auto slash = figure.rfind('/');
    link = slash == std::string::npos ? figure : figure.substr(slash + 1);
  }
  return RenderMissionSection(*r, link);
}

int RunMissions(Options o) {
  if (o.figure.empty()) o.figure = "-";
  Result<std::string> section = MissionSection(o);
  if (!section.ok()) return Fail("missions", section.status());
  return Output(*section, o.out, "missions");
}

int RunMakeScenarios(const Options& o) {
  std::vector<std::string> written;
  Status s = MakeScenarios(o.out_dir, &written);
  if (!s.ok()) return Fail("make-scenarios", s);
  for (const std::string& f : written) std::cout << "wrote " << f << "\n";
  return kExitOk;
}

int RunPaper(const Options& o) {
  Result<PaperResults> r = PaperWithProgress(o.scenarios, ParseRules(o.repair));
  if (!r.ok()) return Fail("paper", r.status());
  return Output(RenderPaperTables(*r), o.out, "paper");
}

int RunSuiteCommand(const Options& o) {
  SuiteOptions so = o.suite;
  so.progress = Progress("suite");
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
    command +=
        " --min-side " + std::to_string(so.min_side) + " --max-side " + std::to_string(so.max_side);
  if (so.samples != 100) command += " --samples " + std::to_string(so.samples);
  command += MissionCommandFlags(o.missions, "--mission-");
  if (!o.figure.empty()) command += " --figure " + o.figure;
  return command;
}

int RunReport(const Options& o) {
  Result<PaperResults> paper =
      PaperWithProgress(o.scenarios, {RepairRule::kLocal, RepairRule::kReplan});
  if (!paper.ok()) return Fail("report", paper.status());
  SuiteOptions so = o.suite;
  so.progress = Progress("suite");
  Result<SuiteResult> s = RunSuite(so);
  if (!s.ok()) return Fail("report", s.status());
  ReportInputs in;
  in.scenarios_dir = o.scenarios;
  in.suite = so;
  in.command = ReportCommandLine(o, so);
  Result<std::string> missions = MissionSection(o);
  if (!missions.ok()) return Fail("report", missions.status());
  return Output(RenderReport(in, *paper, *s) + *missions, o.out, "report");
}

}  // namespace

void AddExperimentCommand(CLI::App& app, int* exit_code) {
  auto opts = std::make_shared<Options>();
  CLI::App* exp = app.add_subcommand(
      "experiment",
      "Rebuild the paper's experiments (algorithms.md §9) in-process: scenarios, tables, suite");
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

  CLI::App* missions = exp->add_subcommand(
      "missions", "Run the closed-loop mission experiment and print its section");
  missions->add_option("--count", opts->missions.count, "Mission scenarios (>= 1)")
      ->capture_default_str();
  missions->add_option("--seed", opts->missions.seed, "Mission suite seed")->capture_default_str();
  missions
      ->add_option("--threads", opts->suite.threads, "Worker threads (results do not depend on it)")
      ->capture_default_str();
  missions->add_option("--figure", opts->figure, "Also write the mission figure to this SVG file");
  missions->add_option("--out", opts->out, "Write the Markdown here instead of stdout");
  missions->callback([opts, exit_code]() { *exit_code = RunMissions(*opts); });

  CLI::App* report = exp->add_subcommand(
      "report", "Write docs/experiments.md: the paper's tables, the suite and what they say");
  report->add_option("--scenarios", opts->scenarios, "Folder holding base/, large/, six/")
      ->capture_default_str();
  report->add_option("--out", opts->out, "Report file (stdout when omitted)");
  AddSuiteFlags(report, opts.get());
  AddMissionFlags(report, opts.get(), "--mission-");
  report->callback([opts, exit_code]() { *exit_code = RunReport(*opts); });
}

}  // namespace rescueplan::client
