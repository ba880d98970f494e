#include "spraypath/stage.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <utility>

namespace spraypath {

namespace {

// Every stage's name, in StageId order (a test checks that each id has its own name).
constexpr std::array kStageNames{
    "(other)",
    "read",
    "assemble",
    "scan",
    "synth-line",
    "mesh sampling",
    "background",
    "crop",
    "voxel",
    "kdtree",
    "sor",
    "radius",
    "k-d index",
    "sensor agreement",
    "isolated points",
    "parts and debris",
    "k-d index (planned points)",
    "spray parameter optimisation",
    "spray regions",
    "visibility",
    "pose adjustment",
    "point cloud slice",
    "sorting of data",
    "surface curve fitting",
    "slice point normal",
    "spray gun surface path",
    "boundary detection",
    "clustering",
    "edge point sorting",
    "edge curve fitting",
    "edge point normal",
    "spray gun edge path",
    "pass placement",
    "gun speed",
    "keep-out zones",
    "obstacle map",
    "clearance",
    "robot feasibility",
    "cycle time",
    "belt reach",
    "link clearance",
    "cell split",
    "cell zones",
    "coverage",
    "film optimisation",
    "film cloud",
    "coating normals and areas",
    "coating rim",
    "film thickness",
    "coating figures",
    "options used",
    "neighbours (rest)",
    "k-d blocks (rest)",
    "write",
    "write film",
    "robot program",
    "report",
};
static_assert(kStageNames.size() == static_cast<std::size_t>(StageId::report) + 1, "a name for every stage id");

}  // namespace

std::string_view stageName(StageId id) {
  const auto k = static_cast<std::size_t>(id);
  return k < kStageNames.size() ? kStageNames[k] : kStageNames[0];
}

std::optional<StageId> parseStageName(std::string_view name) {
  for (std::size_t k = 1; k < kStageNames.size(); ++k)
    if (name == kStageNames[k]) return static_cast<StageId>(k);
  return std::nullopt;
}

std::vector<const StageReport*> findStages(const std::vector<StageReport>& log, StageId id) {
  std::vector<const StageReport*> out;
  for (const StageReport& s : log)
    if (s.id == id) out.push_back(&s);
  return out;
}

const StageReport* findStage(const std::vector<StageReport>& log, StageId id) {
  const auto it = std::find_if(log.begin(), log.end(), [&](const StageReport& s) { return s.id == id; });
  return it == log.end() ? nullptr : &*it;
}

StageReport& StageTimer::done(std::size_t in, std::size_t out, std::string note) {
  return log_->emplace_back(StageReport{id_, clock_.ms(), in, out, std::move(note), false});
}

std::string stageTable(const std::vector<StageReport>& stages, std::optional<double> wall_ms) {
  struct Cells {
    std::string name, ms, in, out;
  };
  std::vector<Cells> rows{{"stage", "ms", "in", "out"}};
  double sum = 0;
  bool beside = false;
  for (const StageReport& s : stages) {
    rows.push_back({std::string(s.name()), fmt::format("{:.2f}", s.ms), std::to_string(s.in), std::to_string(s.out)});
    sum += s.ms;
    beside = beside || s.beside;
  }
  const char* total_name = wall_ms ? "total" : "sum";
  const std::string total = fmt::format("{:.2f}", wall_ms ? *wall_ms : sum);
  std::size_t w_name = std::string_view(total_name).size(), w_ms = total.size(), w_in = 0, w_out = 0;
  for (const Cells& c : rows) {
    w_name = std::max(w_name, c.name.size()), w_ms = std::max(w_ms, c.ms.size());
    w_in = std::max(w_in, c.in.size()), w_out = std::max(w_out, c.out.size());
  }
  std::string t;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const Cells& c = rows[k];
    const bool mark = k > 0 && stages[k - 1].beside;  // a column of its own only where some row ran beside others
    t += fmt::format("{:<{}}  {:>{}}{}  {:>{}}  {:>{}}", c.name, w_name, c.ms, w_ms, beside ? (mark ? " ||" : "   ") : "", c.in,
                     w_in, c.out, w_out);
    const std::string_view note = k == 0 ? "note" : std::string_view(stages[k - 1].note);
    t += note.empty() ? "\n" : fmt::format("  {}\n", note);
  }
  t += fmt::format("{:<{}}  {:>{}}", total_name, w_name, total, w_ms);
  if (beside)
    t += wall_ms ? "     (|| ran side by side with other rows)" : "     (|| rows ran side by side: their times overlap)";
  return t + "\n";
}

}  // namespace spraypath
