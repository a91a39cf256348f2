// pdeanim CLI — each subcommand lives in tools/cmd_<name>.cpp and registers itself here.
// The callback of a subcommand sets *exit_code (0 ok, 1 runtime failure, 2 bad usage).
#pragma once

#include <CLI/CLI.hpp>

namespace pdeanim::cli {

void addCompareCommand(CLI::App& app, int* exit_code);      // tools/cmd_compare.cpp
void addEncodeCommand(CLI::App& app, int* exit_code);       // tools/cmd_encode.cpp: encode, plan
void addJoinCommand(CLI::App& app, int* exit_code);         // tools/cmd_join.cpp
void addDecodeCommands(CLI::App& app, int* exit_code);      // tools/cmd_decode.cpp: decode, eval
void addInfoCommand(CLI::App& app, int* exit_code);         // tools/cmd_info.cpp
void addDiffCommand(CLI::App& app, int* exit_code);         // tools/cmd_diff.cpp
void addSimulateCommand(CLI::App& app, int* exit_code);     // tools/cmd_simulate.cpp
// The benchmark commands (PDEANIM_BUILD_BENCH: they need Draco).
void addBenchCommands(CLI::App& app, int* exit_code);       // tools/cmd_bench.cpp: bench, bench-decode
void addDemoCommands(CLI::App& app, int* exit_code);        // tools/cmd_demo.cpp: demo

}  // namespace pdeanim::cli
