// The library's complete example (docs/library.md shows this file): scan a part, or read a scan
// file given as the argument; plan it; deliver the tool path; write the robot program only where
// the verdict lets the path run. The test suite installs the library, builds this against it by
// component and runs it: it must plan the door safely and write a program.
#include <spraypath/delivery.hpp>
#include <spraypath/error.hpp>
#include <spraypath/io.hpp>
#include <spraypath/plan.hpp>
#include <spraypath/synth.hpp>

#include <cstdio>
#include <filesystem>

namespace sp = spraypath;

int main(int argc, char** argv) try {
  // 1. The scan: a file (PLY, PCD, XYZ, STL, OBJ; millimetres), or a simulated door.
  sp::PointCloud cloud;
  if (argc > 1) {
    cloud = sp::readFile(argv[1]).cloud;
  } else {
    sp::ScannerOptions scan;
    scan.x_pitch_mm = scan.frame_pitch_mm = 5.0;
    cloud = sp::synthesize(sp::makePart("door"), scan).cloud;
  }
  // 2. Plan it: options with documented defaults, here a thicker film and the film simulated.
  sp::PlanOptions options;
  options.target_thickness_um = 30;
  options.simulate = true;
  sp::PlanResult plan = sp::plan(cloud, options);
  // 3. Deliver: the tool path document (spraypath.toolpath/1) with its verdict.
  const sp::Delivery out = sp::deliver(plan, options, {.source = {.file = argc > 1 ? argv[1] : "door", .points = cloud.size()}});
  sp::writeFileAtomic("part.toolpath.json", out.toolpath_json);
  // 4. The robot program, only for a plan that may be run (an unsafe one gets none: say why).
  const auto program = sp::deliverProgram(plan, sp::ExportOptions{.format = sp::ProgramFormat::rapid});
  if (!program) {
    std::fprintf(stderr, "no program: %s\n", plan.verdict_message.c_str());
    return 5;
  }
  for (const auto& file : program->files) sp::writeFileAtomic(file.name, file.text);
  std::printf("%zu passes, %zu motions, film mean %.1f µm; wrote part.toolpath.json and %s\n", plan.path.passes.size(),
              program->motions, plan.coating ? plan.coating->surface.mean_um : 0.0, program->files.front().name.c_str());
  return plan.path.passes.size() >= 4 && program->motions > 10 ? 0 : 1;
} catch (const sp::Error& e) {  // the one exception type: its message says what to do
  std::fprintf(stderr, "error: %s\n", e.what());
  return 2;
}
