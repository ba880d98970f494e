// spraypath command-line tool: subcommands info, assemble, synth, preprocess, plan, simulate, export, report, synth-line,
// line, replay, docs (one cmd_*.cpp each).
// Errors become one line on stderr and an exit code: 2 usage, 3 bad input, 4 output failure, 5 unsafe path.
#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>

#include "cli.hpp"

namespace {

// A plan touches tens of MB of fresh arrays, and on a virtual machine each first touch of a 4 KiB
// page is a costly fault (a third of a 300 k-point plan's time, BENCHMARKS.md). glibc backs its
// heap with transparent huge pages when a tunable read at start-up asks it to, so the tool runs
// itself again once with that tunable, unless GLIBC_TUNABLES is set already (set it, even empty,
// to keep glibc's default). Where exec fails the tool carries on as it is.
void preferHugePages(char** argv) {
#ifdef __GLIBC__
  if (std::getenv("GLIBC_TUNABLES")) return;
  if (setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=1", 1) == 0) execv("/proc/self/exe", argv);
#else
  (void)argv;
#endif
}

int run(int argc, char** argv) {
  namespace cli = spraypath::cli;
  preferHugePages(argv);
  CLI::App app{"spraypath: spray-painting robot paths from 3D scans of unknown workpieces"};
  app.require_subcommand(1);
  app.fallthrough();  // --threads and -q may also follow the subcommand
  app.set_version_flag("--version", "spraypath 0.1.0");
  int threads = 0;
  bool quiet = false;
  app.add_option("--threads", threads, "worker threads (default: all cores)")->check(CLI::NonNegativeNumber);
  app.add_flag("-q,--quiet", quiet, "print nothing but warnings and errors (line mode still writes its event log)");
  const std::vector<cli::Command> commands{
      cli::addInfoCommand(app),   cli::addAssembleCommand(app),  cli::addSynthCommand(app),    cli::addPreprocessCommand(app),
      cli::addPlanCommand(app),   cli::addSynthLineCommand(app), cli::addLineCommand(app),     cli::addReplayCommand(app),
      cli::addReportCommand(app), cli::addExportCommand(app),    cli::addSimulateCommand(app), cli::addDocsCommand(app)};
  for (CLI::App* sub : app.get_subcommands({}))
    sub->footer(
        "Global options, before or after the command: --threads N (worker threads), -q/--quiet (only warnings and errors)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string msg = e.what();
    for (char& c : msg)
      if (c == '\n') c = ' ';
    fmt::print(stderr, "spraypath: error: {} (see spraypath --help)\n", msg);
    return 2;
  }
  try {
    if (threads > 0) omp_set_num_threads(threads);
    for (const cli::Command& c : commands)
      if (c.app->parsed()) c.run(quiet);
  } catch (const sp::Error& e) {
    fmt::print(stderr, "spraypath: error: {}\n", e.what());
    return e.exitCode();
  } catch (const std::bad_alloc&) {
    fmt::print(stderr, "spraypath: error: out of memory\n");
    return 3;
  } catch (const std::exception& e) {
    fmt::print(stderr, "spraypath: internal error: {}\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (...) {  // only from setting up the command line, or from printing an error
    std::fputs("spraypath: internal error while starting\n", stderr);
    return 1;
  }
}
