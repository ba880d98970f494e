// The options schema: every key reads back what was written to it and touches no other key (no
// two keys share a member, no key lost), the configuration round-trips, errors name the key and
// the value, and command-line text becomes the JSON value a configuration would hold.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "spraypath/error.hpp"
#include "spraypath/options_schema.hpp"
#include "spraypath/toolpath_io.hpp"

namespace sp = spraypath;
using nlohmann::json;

namespace {
// A value other than the default for every key, valid for its kind and inside its range.
json another(const std::string& key, const json& d, const sp::OptionRange& range) {
  static const std::map<std::string, json> special = {{"background", "auto"},
                                                      {"part", 2},
                                                      {"pass_direction", 30.0},
                                                      {"path_interval_mm", "auto"},
                                                      {"slice_band", "paper"},
                                                      {"edges", "off"},
                                                      {"edge_offset_mm", 12.5},
                                                      {"spray_model", "double-beta"},
                                                      {"crop", {0, 0, 0, 1, 1, 1}},
                                                      {"spray_axes_mm", {100.0, 80.0}},
                                                      {"min_clearance_mm", 40.0},
                                                      {"optimise", "film"},
                                                      {"regions", "top"},
                                                      {"keep_out", json::parse(R"([{"polygon": [[0, 0], [1, 0], [1, 1], [0, 1]],
                                                          "z_mm": [0, 1], "frame": "base", "obstacle": true}])")},
                                                      {"paint_only", json::parse(R"([{"name": "face", "polygon": [[0, 0],
                                                          [9, 0], [0, 9]], "z_mm": [-1, 1], "frame": "part"}])")},
                                                      {"keep_out_mask", SPRAYPATH_SAMPLES "/door_scan.ply"},
                                                      {"scan_gaps", json::parse("[[120.0, 130.0]]")}};
  if (const auto it = special.find(key); it != special.end()) return it->second;
  if (d.is_boolean()) return !d.get<bool>();
  if (d.is_number_integer()) return d.get<long long>() + (range.contains(d.get<double>() + 1) ? 1 : -1);
  if (d.is_number()) {
    const double x = d.get<double>();
    return range.contains(x + 1.5) ? x + 1.5 : (x + range.max) / 2;
  }
  ADD_FAILURE() << key << ": no other value for " << d.dump();
  return d;
}
}  // namespace

TEST(OptionsSchema, EveryKeyReadsBackAndTouchesNoOther) {
  const sp::PlanOptions defaults;
  const json base = json::parse(sp::planOptionsToJson(defaults));
  std::set<std::string> keys;
  for (const auto& spec : sp::planOptionSpecs()) {
    const std::string key(spec.key);
    EXPECT_TRUE(keys.insert(key).second) << key << " declared twice";
    EXPECT_FALSE(spec.help.empty()) << key;
    ASSERT_TRUE(base.contains(key)) << key;
    sp::PlanOptions o = defaults;
    const json v = another(key, base[key], spec.range);
    ASSERT_NE(v, base[key]) << key;
    sp::setPlanOption(o, key, v.dump(), key);
    const json after = json::parse(sp::planOptionsToJson(o));
    for (const auto& [k, value] : after.items()) {
      if (k == key)
        EXPECT_EQ(json::parse(sp::planOptionValue(o, key)), v) << key;
      else
        EXPECT_EQ(value, base[k]) << "setting " << key << " changed " << k;
    }
  }
  EXPECT_EQ(keys.size(), base.size());  // the configuration holds exactly the schema's keys
  // Switches have flags that can say no; flags are unique.
  std::set<std::string_view> flags;
  for (const auto& spec : sp::planOptionSpecs())
    if (!spec.flag.empty()) {
      EXPECT_TRUE(flags.insert(spec.flag).second) << spec.flag;
    }
}

TEST(OptionsSchema, ErrorsNameTheKeyAndTheValue) {
  sp::PlanOptions o;
  try {
    sp::setPlanOption(o, "standoff_mm", "\"far\"", "--standoff");
    ADD_FAILURE() << "a word was taken for a distance";
  } catch (const sp::Error& e) {
    EXPECT_EQ(e.kind(), sp::ErrorKind::usage);
    EXPECT_STREQ(e.what(), "--standoff must be a number, got \"far\"");
  }
  EXPECT_THROW(sp::setPlanOption(o, "standof_mm", "100", "standof_mm"), sp::Error);
  EXPECT_THROW(sp::setPlanOption(o, "normal_k", "15.5", "normal_k"), sp::Error);
  EXPECT_THROW(sp::setPlanOption(o, "min_segment_points", "1", "min_segment_points"), sp::Error);
  EXPECT_THROW(sp::setPlanOption(o, "sor", "1", "sor"), sp::Error);
  EXPECT_THROW(sp::setPlanOption(o, "part", "0", "part"), sp::Error);
  EXPECT_THROW((void)sp::planOptionValue(o, "nothing"), sp::Error);
}

// The schema's ranges are what the interface checks (naming the key); each options struct's
// validate() checks the same for library callers. At every finite bound the schema refuses the
// value just outside and takes the one at (or, open, just inside) it, and validate() takes it too:
// the schema is never wider than the stages, so no value passes it and fails later.
TEST(OptionsSchema, RangesRefuseOutsideAndAgreeWithValidateAtEveryBound) {
  const sp::PlanOptions defaults;
  const json base = json::parse(sp::planOptionsToJson(defaults));
  std::size_t bounds = 0;
  for (const auto& spec : sp::planOptionSpecs()) {
    const std::string key(spec.key);
    const json& d = base[key];
    if (spec.is_switch || d.is_array() || d.is_string() || d.is_object()) continue;  // no number of its own
    const bool integer = d.is_number_integer();
    const sp::OptionRange& r = spec.range;
    for (const bool low : {true, false}) {
      const double bound = low ? r.min : r.max;
      if (!std::isfinite(bound)) continue;
      ++bounds;
      const bool open = low ? r.min_open : r.max_open;
      const double step = integer ? 1.0 : 1e-6 * std::max(1.0, std::abs(bound)), toward = low ? step : -step;
      const double inside = open ? bound + toward : bound, outside = open ? bound : bound - toward;
      SCOPED_TRACE(key + (low ? " min " : " max ") + std::to_string(bound));
      auto text = [&](double v) { return integer ? json(static_cast<long long>(v)).dump() : json(v).dump(); };
      sp::PlanOptions o = defaults;
      if (key == "max_speed_mm_s") o.speeds.min_speed_mm_s = inside;  // checked together: min <= max
      EXPECT_NO_THROW(sp::setPlanOption(o, key, text(inside), key));
      EXPECT_NO_THROW(o.validate());
      try {
        sp::setPlanOption(o, key, text(outside), key);
        ADD_FAILURE() << "took " << text(outside);
      } catch (const sp::Error& e) {
        EXPECT_EQ(e.kind(), sp::ErrorKind::usage);
        EXPECT_EQ(std::string(e.what()).rfind(key + " must be", 0), 0u) << e.what();
        EXPECT_NE(std::string(e.what()).find(r.text()), std::string::npos) << e.what();
      }
    }
  }
  EXPECT_GT(bounds, 50u);
  sp::PlanOptions o;
  try {
    sp::setPlanOption(o, "voxel_mm", "-1", "--voxel");
    ADD_FAILURE() << "a negative voxel was taken";
  } catch (const sp::Error& e) {
    EXPECT_STREQ(e.what(), "--voxel must be >= 0, got -1");
  }
  EXPECT_EQ(sp::OptionRange{}.text(), "finite");
  EXPECT_FALSE(sp::OptionRange{}.contains(std::numeric_limits<double>::infinity()));
  EXPECT_EQ((sp::OptionRange{0, 1, true, false}).text(), "in (0, 1]");
}

TEST(OptionsSchema, CommandLineTextBecomesTheConfigurationValue) {
  EXPECT_EQ(sp::cliValueToJson("120"), "120");
  EXPECT_EQ(sp::cliValueToJson("+2.5"), "2.5");
  EXPECT_EQ(sp::cliValueToJson("-0.5"), "-0.5");
  EXPECT_EQ(sp::cliValueToJson("auto"), "\"auto\"");
  EXPECT_EQ(sp::cliValueToJson("double-beta"), "\"double-beta\"");
  EXPECT_EQ(sp::cliValueToJson("125,60"), "[125,60]");
  EXPECT_EQ(sp::cliValueToJson("1, 2.5 ,3"), "[1,2.5,3]");
  EXPECT_EQ(sp::cliValueToJson("1,x"), "\"1,x\"");
  EXPECT_EQ(sp::cliValueToJson("true"), "true");
  EXPECT_EQ(sp::cliValueToJson("null"), "null");
  EXPECT_EQ(sp::cliValueToJson("1e999"), "\"1e999\"");  // not a finite number: a word, refused by a number option
}
