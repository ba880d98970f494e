// libFuzzer entry points for the inputs that are not scans (chosen by FUZZ_INPUT_*): the tool-path
// JSON (export and simulate read it), line mode's frame stream (it arrives from the network) and
// its config file. Any input must either be accepted or throw spraypath::Error; crashes, hangs,
// leaks and undefined behaviour are findings.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "spraypath/error.hpp"
#include "spraypath/line.hpp"
#include "spraypath/line_runner.hpp"
#include "spraypath/toolpath_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
#if defined(FUZZ_INPUT_toolpath)
    (void)spraypath::parseToolPath(bytes, "fuzz.json");
#elif defined(FUZZ_INPUT_line_config)
    (void)spraypath::parseLineConfig(bytes);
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
