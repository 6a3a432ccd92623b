// Registration of every subcommand and the one-line parse-error policy (see commands.h).
#include <iostream>

#include "rescueplan/client/commands.h"
#include "rescueplan/client/common.h"

namespace rescueplan::client {

void AddAllCommands(CLI::App& app, int* exit_code) {
  AddUploadCommand(app, exit_code);
  AddPlanCommand(app, exit_code);
  AddEvaluateCommand(app, exit_code);
  AddRenderCommand(app, exit_code);
  AddHealthCommand(app, exit_code);
  AddScenCommand(app, exit_code);
  AddSimulateCommand(app, exit_code);
  AddObserveCommand(app, exit_code);
  AddResetBeliefCommand(app, exit_code);
  // The version comes from project(VERSION) in CMakeLists.txt, as the server's does.
  app.set_version_flag("--version", "rescueplan " RESCUEPLAN_VERSION);
  // Every subcommand that talks to a server also takes the token and TLS options.
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    if (sub->get_option_no_throw("--address") != nullptr) AddConnectionOptions(sub);
}

int RunClient(CLI::App& app, int argc, char** argv, const int* exit_code) {
  app.require_subcommand(1);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return kExitOk;
  } catch (const CLI::CallForVersion& e) {
    std::cout << e.what() << "\n";
    return kExitOk;
  } catch (const CLI::CallForAllHelp&) {
    std::cout << app.help("", CLI::AppFormatMode::All);
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    // --help on a subcommand arrives as CallForHelp too; anything else is a usage error, reported
    // as one line (CLI11 would print two).
    if (e.get_exit_code() == 0) {
      std::cout << app.help();
      return kExitOk;
    }
    std::string what = e.what();
    for (char& c : what)
      if (c == '\n') c = ' ';
    std::cerr << "rescueplan: INVALID_ARGUMENT: " << what << " (run 'rescueplan --help')"
              << std::endl;
    return kExitUsage;
  }
  return *exit_code;
}

}  // namespace rescueplan::client
