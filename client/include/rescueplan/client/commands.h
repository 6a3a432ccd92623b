// The subcommands of the `rescueplan` client. Each Add* function registers one CLI11 subcommand
// whose callback runs it and stores its exit code in *exit_code (0 success, 1 the request failed,
// 2 bad command line, 3 scen mismatch); failures print one line to stderr:
// "rescueplan <command>: <STATUS_CODE>: <message>".
//
// Thread-safety: single-threaded use from main.
#pragma once

#include <CLI/CLI.hpp>

namespace rescueplan::client {

void AddUploadCommand(CLI::App& app, int* exit_code);       // upload_command.cpp
void AddPlanCommand(CLI::App& app, int* exit_code);         // plan_command.cpp
void AddEvaluateCommand(CLI::App& app, int* exit_code);     // evaluate_command.cpp
void AddRenderCommand(CLI::App& app, int* exit_code);       // render_command.cpp
void AddHealthCommand(CLI::App& app, int* exit_code);       // health_command.cpp
void AddScenCommand(CLI::App& app, int* exit_code);         // scen_command.cpp
void AddSimulateCommand(CLI::App& app, int* exit_code);     // mission_commands.cpp
void AddObserveCommand(CLI::App& app, int* exit_code);      // mission_commands.cpp
void AddResetBeliefCommand(CLI::App& app, int* exit_code);  // reset_belief_command.cpp

// Registers every subcommand above (main.cpp adds `experiment` separately).
void AddAllCommands(CLI::App& app, int* exit_code);

// Runs the client on argv: parses, runs the chosen subcommand, returns the exit code. CLI11 parse
// errors become one line on stderr and kExitUsage; --help prints to stdout and returns 0.
int RunClient(CLI::App& app, int argc, char** argv, const int* exit_code);

}  // namespace rescueplan::client
