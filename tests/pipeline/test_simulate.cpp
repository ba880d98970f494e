// The film a tool path lays on its scan, simulated from the tool-path file alone: the figures
// `plan --simulate` gave for the same scan (the header's promise), the film inversely
// proportional to the gun's speed (thickness = Σ q·Δs / v), and the scan as given where asked.
#include <gtest/gtest.h>

#include "spraypath/simulate.hpp"
#include "spraypath/synth.hpp"
#include "spraypath/toolpath_io.hpp"

namespace sp = spraypath;

namespace {
// The door scanned with noise, realistic outliers and yaw; planned with the film simulated.
struct Planned {
  sp::ReadResult scan;
  sp::PlanResult plan;
  sp::ToolPathDocument doc;
};
Planned planned() {
  sp::ScannerOptions so;
  so.yaw_deg = 20, so.noise_mm = 0.1, so.air_outliers = 0.005, so.x_pitch_mm = so.frame_pitch_mm = 2;
  Planned p;
  p.scan.cloud = sp::synthesize(sp::makePart("door"), so).cloud;
  sp::PlanOptions o;
  o.simulate = true;
  p.plan = sp::plan(p.scan.cloud, o);
  p.doc = sp::parseToolPath(sp::toolPathToJson(p.plan, o, {"door.ply", p.scan.cloud.size(), "mm"}), "door.json");
  return p;
}
}  // namespace

TEST(Simulate, TheToolPathFileAloneGivesThePlansFilm) {
  const Planned p = planned();
  ASSERT_TRUE(p.plan.coating.has_value());
  const sp::SimulatedFilm f = sp::simulateToolPath(p.scan, p.doc, p.doc.options, sp::planCoatingOptions(p.doc.options));
  EXPECT_EQ(f.cloud.size(), p.plan.coating->thickness_um.size());
  EXPECT_EQ(sp::coatingToJson(f.coating, p.doc.options.spray), sp::coatingToJson(*p.plan.coating, p.doc.options.spray));
  EXPECT_LT(f.cloud.size(), p.scan.cloud.size());  // the outliers and isolated points left out, as the plan left them
  ASSERT_FALSE(f.stages.empty());

  // Twice the plan's speed everywhere: half the film at every point.
  sp::SimulateOptions twice;
  twice.gun_speed_mm_s = 2 * p.doc.options.gun_speed_mm_s;
  const sp::SimulatedFilm g = sp::simulateToolPath(p.scan, p.doc, p.doc.options, sp::planCoatingOptions(p.doc.options), twice);
  ASSERT_EQ(g.coating.thickness_um.size(), f.coating.thickness_um.size());
  for (std::size_t i = 0; i < g.coating.thickness_um.size(); i += 97)
    EXPECT_NEAR(g.coating.thickness_um[i], f.coating.thickness_um[i] / 2, 1e-3 + 1e-4 * f.coating.thickness_um[i]) << i;

  sp::SimulateOptions as_given;
  as_given.as_planned = false;
  EXPECT_EQ(sp::simulateToolPath(p.scan, p.doc, p.doc.options, sp::planCoatingOptions(p.doc.options), as_given).cloud.size(),
            p.scan.cloud.size());
  sp::SimulateOptions bad;
  bad.gun_speed_mm_s = 0;
  EXPECT_THROW((void)sp::simulateToolPath(p.scan, p.doc, p.doc.options, sp::planCoatingOptions(p.doc.options), bad), sp::Error);
}
