#pragma once
// The command-line tool's shared pieces (cli.cpp) and its commands: one cmd_*.cpp per command,
// each registering its flags on the app and returning what to run when it was the one given.
#include <CLI/CLI.hpp>

#include <deque>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "spraypath/coating.hpp"
#include "spraypath/error.hpp"
#include "spraypath/export.hpp"
#include "spraypath/io.hpp"
#include "spraypath/line.hpp"
#include "spraypath/mesh_sampling.hpp"
#include "spraypath/options_schema.hpp"
#include "spraypath/preprocess.hpp"
#include "spraypath/spray_model.hpp"
#include "spraypath/stage.hpp"

namespace sp = spraypath;

namespace spraypath::cli {

namespace fs = std::filesystem;

/// The options every command takes, before or after its name.
struct Globals {
  bool quiet = false;  ///< -q: nothing but warnings and errors
  int threads = 0;     ///< --threads: worker threads (0: all cores); plans take it as PlanOptions::threads
};

/// One command: its CLI11 subcommand, and what runs when it was parsed.
struct Command {
  CLI::App* app = nullptr;
  std::function<void(const Globals&)> run;
};

Command addInfoCommand(CLI::App& app);
Command addAssembleCommand(CLI::App& app);
Command addSynthCommand(CLI::App& app);
Command addPreprocessCommand(CLI::App& app);
Command addPlanCommand(CLI::App& app);
Command addSimulateCommand(CLI::App& app);
Command addExportCommand(CLI::App& app);
Command addReportCommand(CLI::App& app);
Command addSynthLineCommand(CLI::App& app);
Command addLineCommand(CLI::App& app);
Command addReplayCommand(CLI::App& app);
Command addDocsCommand(CLI::App& app);
Command addRobotCommand(CLI::App& app);

/// Throws Error(usage) with `m`.
[[noreturn]] void usageError(const std::string& m);
/// `expected` comma-separated numbers; a usage error naming `what` otherwise.
std::vector<double> parseList(const std::string& text, std::size_t expected, const char* what);
/// Prints the stage table (stageTable()) to stdout.
void printStages(const std::vector<sp::StageReport>& stages);
/// Write options from --encoding and --output-units.
sp::WriteOptions outputOptions(const std::string& encoding, const std::string& units);
/// --encoding and --output-units on a command that writes a cloud.
void addCloudOutputOptions(CLI::App* c, std::string& encoding, std::string& units);
/// "auto", "none" or a plane height in mm, as --background takes it.
void parseBackground(const std::string& text, sp::BackgroundOptions& bg);

/// A flag of the plan options schema (options_schema.hpp) and where CLI11 puts its value.
struct SchemaFlag {
  const sp::PlanOptionSpec* spec = nullptr;
  CLI::Option* option = nullptr;
  std::string text;  // an option's value
  bool on = false;   // a switch's (--x, --no-x)
};
/// Adds the flags of the schema entries that have one and that `wanted` accepts, with their help,
/// config key and default; `flags` must keep its elements in place (CLI11 writes into them).
void addSchemaFlags(CLI::App* c, std::deque<SchemaFlag>& flags, bool (*wanted)(const sp::PlanOptionSpec&));
/// Sets the options whose flags were given, each through the same schema entry as its config key.
void applySchemaFlags(const std::deque<SchemaFlag>& flags, sp::PlanOptions& o);
void printCoating(const sp::CoatingResult& c, const sp::SprayModel& m);
/// Each warning on stderr as "spraypath: warning: ...".
void printDiagnostics(const sp::Diagnostics& diagnostics);
/// The cloud with its `thickness` property and, when asked, the PNG map.
void writeCoatingOutputs(const sp::PointCloud& cloud, const sp::CoatingResult& c, const sp::ToolPath& path,
                         const std::string& ply, const std::string& png, std::vector<sp::StageReport>& stages);
/// csv or binary: as given, else from the extension (.spf or .bin: binary).
sp::FrameDecoder::Format streamFormat(const std::string& given, const std::string& file);

/// The robot-program flags (export, and plan's --format/--program).
struct ExportArgs {
  std::string format, work_frame, tool_frame, home, gun, name;
  std::string tracking = "static", conveyor;  // --tracking, --conveyor FILE
  std::string brushes, brush_out;             // --brushes FILE, --brush-out
  double encoder_mm = 0;                      // --encoder-at-first-frame
  double speed = 0, travel = 0, zone = 0, clearance = 0;
  std::size_t max_targets = 0;
  CLI::App* cmd = nullptr;
};
void addExportOptions(CLI::App* c, ExportArgs& e, const char* format_flag);
sp::Frame6 parseFrame(const std::string& text, const char* flag);
/// The export options the flags give; with `robot` the program carries its configurations and
/// its base and tool are the frames (--work-frame or --tool-frame as well: a usage error).
/// With --tracking conveyor the program follows the part from its trigger: --encoder-at-first-frame,
/// else `trigger` (a tool path's own), else a usage error.
sp::ExportOptions exportOptions(const ExportArgs& e, const std::string& output,
                                const std::optional<sp::RobotModel>& robot = std::nullopt,
                                const std::optional<sp::PartTrigger>& trigger = std::nullopt);
/// The conveyor of --conveyor FILE (unset without it; its belt speed must be given there).
std::optional<sp::ConveyorOptions> conveyorOf(const ExportArgs& e);
/// The brush table of --brushes FILE (unset without it).
std::optional<sp::BrushTable> brushesOf(const ExportArgs& e);
/// The part's trigger: --encoder-at-first-frame, else `fallback`.
std::optional<sp::PartTrigger> triggerOf(const ExportArgs& e, const std::optional<sp::PartTrigger>& fallback = std::nullopt);
/// The program's main file at `output`, the others (KRL .dat, split modules) beside it; its stage
/// row times it from `since` (its export) to written.
void writeProgram(const sp::ExportResult& program, const sp::ExportOptions& o, const std::string& output, std::size_t waypoints,
                  const sp::Stopwatch& since, std::vector<sp::StageReport>& stages, bool quiet);
/// Throws Error(usage) saying how to get the HTML report when this build has none
/// (SPRAYPATH_BUILD_REPORT=OFF); called before anything is written.
void requireReport();
/// Writes the HTML report of `path` on `cloud`; its parameters, film figures and diagnostics come
/// from the tool path's JSON text `toolpath_json`.
void writeReport(const sp::PointCloud& cloud, const std::vector<float>& thickness, const sp::ToolPath& path,
                 const std::string& toolpath_json, const std::string& source, std::size_t max_points, const std::string& output,
                 std::vector<sp::StageReport>& stages);

}  // namespace spraypath::cli
