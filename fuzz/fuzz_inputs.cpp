// libFuzzer entry points for the inputs that are not scans (chosen by FUZZ_INPUT_*): the tool-path
// JSON (export and simulate read it), line mode's frame stream (it arrives from the network) and
// its config file, the robot model, conveyor, brush table, scan rig and keep-out zone files, and
// the plan configuration (--config). Any input must either be accepted or throw spraypath::Error; crashes, hangs,
// leaks and undefined behaviour are findings.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "spraypath/error.hpp"
#include "spraypath/line.hpp"
#include "spraypath/line_config.hpp"
#include "spraypath/line_runner.hpp"
#include "spraypath/robot_model.hpp"
#include "spraypath/scan.hpp"
#include "spraypath/toolpath_io.hpp"
#include "spraypath/zones.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
#if defined(FUZZ_INPUT_toolpath)
    (void)spraypath::parseToolPath(bytes, "fuzz.json");
#elif defined(FUZZ_INPUT_line_config)
    (void)spraypath::parseLineConfig(bytes);
#elif defined(FUZZ_INPUT_robot)
    spraypath::RobotModel robot = spraypath::parseRobotModel(bytes, "fuzz.json");
    (void)spraypath::robotFingerprint(robot);
    (void)robot.tcpAt({0.1, 0.2, 0.3, 0.4, 0.5, 0.6});
#elif defined(FUZZ_INPUT_conveyor)
    spraypath::conveyorOptionsFromJson(bytes).validate();
#elif defined(FUZZ_INPUT_brushes)
    (void)spraypath::brushTableFromJson(bytes);
#elif defined(FUZZ_INPUT_rig)
    (void)spraypath::scanRigFromJson(bytes);
#elif defined(FUZZ_INPUT_zones)
    (void)spraypath::zonesFromJson(bytes, spraypath::Zone::Kind::keep_out, "fuzz");
#elif defined(FUZZ_INPUT_plan_config)
    spraypath::planOptionsFromJson(bytes).validate();
#else
    // The first byte picks the format and the chunk size, so that frames split anywhere.
    if (size == 0) return 0;
    spraypath::FrameDecoder decoder(data[0] & 1 ? spraypath::FrameDecoder::Format::binary : spraypath::FrameDecoder::Format::csv);
    const std::size_t chunk = 1 + (data[0] >> 1);
    for (std::size_t at = 1; at < size; at += chunk) (void)decoder.feed(bytes.substr(at, std::min(chunk, size - at)));
    (void)decoder.finish();
#endif
  } catch (const spraypath::Error&) {
  }
  return 0;
}
