// pdeanim — the command-line tool. One binary, one subcommand per job.
#include <cstdio>
#include <exception>
#include <new>
#include <string>

#include "tools/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"pdeanim: a codec for animated triangle meshes based on the dynamic beam PDE"};
  app.require_subcommand(1);
  int exit_code = 0;
  pdeanim::cli::addEncodeCommand(app, &exit_code);
  pdeanim::cli::addJoinCommand(app, &exit_code);
  pdeanim::cli::addDecodeCommands(app, &exit_code);
  pdeanim::cli::addInfoCommand(app, &exit_code);
  pdeanim::cli::addCompareCommand(app, &exit_code);
  pdeanim::cli::addDiffCommand(app, &exit_code);
  pdeanim::cli::addSimulateCommand(app, &exit_code);
#ifdef PDEANIM_WITH_BENCH
  pdeanim::cli::addBenchCommands(app, &exit_code);
  pdeanim::cli::addDemoCommands(app, &exit_code);
#endif
  // Bad usage is one line (CLI11's default adds "Run with --help for more information.").
  app.failure_message([](const CLI::App*, const CLI::Error& e) { return std::string("pdeanim: ") + e.what() + "\n"; });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help / --version print and exit 0; any other parse error is bad usage: 2.
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const std::bad_alloc&) {
    // The commands report their own failures; this is the net under them: one line,
    // exit 1, never an uncaught exception (exit 134).
    std::fprintf(stderr, "pdeanim: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pdeanim: internal error: %s\n", e.what());
    return 1;
  }
  return exit_code;
}
