#pragma once
/// \file bytes.hpp
/// Byte-order helpers of the binary formats (the cloud readers and writers, line mode's profile
/// frames): values loaded from and stored to possibly unaligned bytes, swapped when the data's
/// byte order is not the host's.

#include <bit>
#include <cstddef>
#include <cstring>
#include <string>
#include <utility>

namespace spraypath::detail {

constexpr bool kHostLittle = std::endian::native == std::endian::little;

/// Loads a trivially copyable value from possibly unaligned bytes, swapping if `swap`.
template <typename T>
inline T load(const char* p, bool swap) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if (swap) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    std::memcpy(&v, b, sizeof(T));
  }
  return v;
}

/// Appends `v`'s bytes to `out`, swapped if `swap`.
template <typename T>
inline void store(std::string& out, T v, bool swap) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (swap)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  out.append(b, sizeof(T));
}

}  // namespace spraypath::detail
