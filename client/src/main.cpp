// The `rescueplan` command-line client: upload, plan, evaluate, render, health, scen and
// experiment. See commands.h, experiment/experiment_command.h and docs/client.md.
#include <CLI/CLI.hpp>

#include "rescueplan/client/commands.h"
#include "rescueplan/client/experiment/experiment_command.h"
#include "rescueplan/core/allocator.h"

int main(int argc, char** argv) {
  CLI::App app{
      "rescueplan: multi-map path planning for rescue robots (client of rescueplan-server)"};
  // Plans and experiments free large blocks again and again; keep up to 1 GiB per arena for
  // reuse (the CLI has no memory budget; docs/decisions.md, "Freed memory and the memory
  // budget").
  rescueplan::KeepFreedMemory(std::int64_t(1) << 30);
  int exit_code = 0;
  rescueplan::client::AddAllCommands(app, &exit_code);
  rescueplan::client::AddExperimentCommand(app, &exit_code);
  return rescueplan::client::RunClient(app, argc, argv, &exit_code);
}
