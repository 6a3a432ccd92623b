// The `rescueplan` command-line client: upload, plan, evaluate, render, health, scen (and
// experiment when client/experiment provides it). See commands.h and the README's client section.
#include <CLI/CLI.hpp>

#include "commands.h"

#if __has_include("experiment/experiment_command.h")
#include "experiment/experiment_command.h"
#define RESCUEPLAN_HAS_EXPERIMENT 1
#endif

int main(int argc, char** argv) {
  CLI::App app{"rescueplan: multi-map path planning for rescue robots (client of rescueplan-server)"};
  int exit_code = 0;
  rescueplan::client::AddAllCommands(app, &exit_code);
#ifdef RESCUEPLAN_HAS_EXPERIMENT
  rescueplan::client::AddExperimentCommand(app);
#endif
  return rescueplan::client::RunClient(app, argc, argv, &exit_code);
}
