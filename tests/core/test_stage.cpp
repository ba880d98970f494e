// The stage log: every stage id has its own name and is found by it; the table's columns fit
// their widest entry; rows run side by side are marked and the total is the wall time given.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <sstream>

#include "spraypath/stage.hpp"

namespace sp = spraypath;

TEST(Stage, EveryIdHasItsOwnNameAndIsFoundByIt) {
  std::set<std::string> names;
  for (int k = 1; k <= static_cast<int>(sp::StageId::report); ++k) {
    const auto id = static_cast<sp::StageId>(k);
    const std::string name(sp::stageName(id));
    EXPECT_FALSE(name.empty());
    EXPECT_TRUE(names.insert(name).second) << name << " names two stages";
    ASSERT_TRUE(sp::parseStageName(name).has_value()) << name;
    EXPECT_EQ(*sp::parseStageName(name), id);
  }
  EXPECT_GT(names.size(), 40u);
  EXPECT_FALSE(sp::parseStageName("no such stage").has_value());
  EXPECT_FALSE(sp::parseStageName(sp::stageName(sp::StageId::other)).has_value()) << "other is no stage of its own";
}

TEST(Stage, TimerAddsItsRowOnceDone) {
  std::vector<sp::StageReport> log;
  {
    sp::StageTimer t(log, sp::StageId::slice);
    EXPECT_TRUE(log.empty()) << "no row before the stage is done";
    const sp::StageReport& row = t.done(10, 3, "note");
    EXPECT_EQ(row.id, sp::StageId::slice);
    EXPECT_GE(row.ms, 0.0);
  }
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0].in, 10u);
  EXPECT_EQ(log[0].out, 3u);
  EXPECT_EQ(log[0].note, "note");
  EXPECT_EQ(sp::findStage(log, sp::StageId::slice), &log[0]);
  EXPECT_EQ(sp::findStage(log, sp::StageId::clearance), nullptr);
}

TEST(Stage, TableColumnsFitTheirWidestEntry) {
  const std::vector<sp::StageReport> log{{sp::StageId::read, 1.5, 100, 100, "door.ply"},
                                         {sp::StageId::planned_index, 12345.25, 7, 123456789, "long name"},
                                         {sp::StageId::slice, 0.25, 3, 2, ""}};
  const std::string t = sp::stageTable(log, 20000);
  // The end of the ms column (right-aligned) is the same on every line, the long name included.
  std::istringstream in(t);
  std::set<std::size_t> ms_ends;
  for (std::string line; std::getline(in, line);) {
    const std::size_t name_end = std::string("k-d index (planned points)").size();
    ASSERT_GE(line.size(), name_end) << line;
    const std::size_t ms_start = line.find_first_not_of(' ', name_end);
    ms_ends.insert(std::min(line.size(), line.find(' ', ms_start)));
  }
  EXPECT_EQ(ms_ends.size(), 1u) << t;
  EXPECT_NE(t.find("total"), std::string::npos);
  EXPECT_NE(t.find("20000.00"), std::string::npos) << "the wall time given is the total";
  EXPECT_NE(t.find("door.ply"), std::string::npos);
}

TEST(Stage, SideBySideRowsAreMarkedAndNotSummed) {
  std::vector<sp::StageReport> log{{sp::StageId::slice, 10, 1, 1, ""}, {sp::StageId::boundary, 8, 1, 1, ""}};
  log[0].beside = log[1].beside = true;
  const std::string with_wall = sp::stageTable(log, 11);
  EXPECT_NE(with_wall.find("||"), std::string::npos) << with_wall;
  EXPECT_NE(with_wall.find("11.00"), std::string::npos) << with_wall;
  const std::string without = sp::stageTable(log);
  EXPECT_NE(without.find("sum"), std::string::npos) << "no wall time: a sum, called so";
  EXPECT_NE(without.find("18.00"), std::string::npos);
  EXPECT_NE(without.find("overlap"), std::string::npos) << without;
}
