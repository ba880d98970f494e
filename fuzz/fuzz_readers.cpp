// One libFuzzer entry point per reader (chosen by FUZZ_READER_*): any input must either parse or
// throw spraypath::Error; crashes, hangs, leaks and undefined behaviour are findings.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "io_internal.hpp"
#include "spraypath/scan.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
#if defined(FUZZ_READER_ply)
    (void)spraypath::detail::readPly(std::string("ply\n").append(bytes), "fuzz");
#elif defined(FUZZ_READER_pcd)
    (void)spraypath::detail::readPcd(bytes, "fuzz");
#elif defined(FUZZ_READER_xyz)
    (void)spraypath::detail::readXyz(bytes, "fuzz");
#elif defined(FUZZ_READER_stl)
    (void)spraypath::detail::readStl(bytes, "fuzz");
#elif defined(FUZZ_READER_obj)
    (void)spraypath::detail::readObj(bytes, "fuzz");
#elif defined(FUZZ_READER_profiles)
    (void)spraypath::parseProfiles(bytes);
#else
    (void)spraypath::readBuffer(bytes, "fuzz.bin");
#endif
  } catch (const spraypath::Error&) {
  }
  return 0;
}
