// spraypath command-line tool: subcommands info, assemble, synth, preprocess, plan, simulate, export, report, synth-line,
// line, replay, docs (one cmd_*.cpp each).
// Errors become one line on stderr and an exit code: 2 usage, 3 bad input, 4 output failure, 5 unsafe path.
#include <fmt/format.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "cli.hpp"
#include "spraypath/threads.hpp"

namespace {

// A plan touches tens of MB of fresh arrays, and on a virtual machine each first touch of a 4 KiB
// page is a costly fault. At start the tool asks for transparent huge pages for its heap, in the
// process, for the main thread's allocations: blocks up to 32 MiB come from the heap rather than
// a mapping each, the heap grows 256 MiB at a time and is never given back, and the first 256 MiB
// are advised for huge pages (the kernel's THP mode "madvise"; "always" needs no advice, "never"
// ignores it). Memory is used only where touched, 2 MiB at a time. Set SPRAYPATH_NO_HUGE_PAGES
// to keep glibc's defaults (docs/cli.md, "Memory").
void preferHugePages() {
#ifdef __GLIBC__
  if (std::getenv("SPRAYPATH_NO_HUGE_PAGES")) return;
  constexpr std::size_t kReserve = std::size_t{256} << 20, kHuge = std::size_t{2} << 20;
  if (mallopt(M_MMAP_THRESHOLD, 32 << 20) != 1 || mallopt(M_TRIM_THRESHOLD, 1 << 30) != 1 ||
      mallopt(M_TOP_PAD, static_cast<int>(kReserve)) != 1)
    return;
  const auto before = reinterpret_cast<std::uintptr_t>(sbrk(0));
  void* volatile probe = std::malloc(kHuge);  // the heap grows by the reserve now (volatile: the call stays)
  std::free(probe);
  const auto after = reinterpret_cast<std::uintptr_t>(sbrk(0));
  const std::uintptr_t start = (before + kHuge - 1) / kHuge * kHuge;
  if (after > start) (void)madvise(reinterpret_cast<void*>(start), after - start, MADV_HUGEPAGE);
#endif
}

int run(int argc, char** argv) {
  namespace cli = spraypath::cli;
  preferHugePages();
  CLI::App app{"spraypath: spray-painting robot paths from 3D scans of unknown workpieces"};
  app.require_subcommand(1);
  app.fallthrough();  // --threads and -q may also follow the subcommand
  app.set_version_flag("--version", "spraypath 0.1.0");
  cli::Globals globals;
  app.add_option("--threads", globals.threads, "worker threads (default: all cores)")->check(CLI::Range(0, 1024));
  app.add_flag("-q,--quiet", globals.quiet, "print nothing but warnings and errors (line mode still writes its event log)");
  const std::vector<cli::Command> commands{
      cli::addInfoCommand(app),   cli::addAssembleCommand(app),  cli::addSynthCommand(app),    cli::addPreprocessCommand(app),
      cli::addPlanCommand(app),   cli::addSynthLineCommand(app), cli::addLineCommand(app),     cli::addReplayCommand(app),
      cli::addReportCommand(app), cli::addExportCommand(app),    cli::addSimulateCommand(app), cli::addDocsCommand(app),
      cli::addRobotCommand(app)};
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
    const spraypath::ScopedThreads threads(globals.threads);  // the commands that do not plan, on this thread
    for (const cli::Command& c : commands)
      if (c.app->parsed()) c.run(globals);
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
