#include "spraypath/diagnostic.hpp"

#include <algorithm>

namespace spraypath {

const Diagnostic* findDiagnostic(const Diagnostics& list, std::string_view code) {
  const auto it = std::find_if(list.begin(), list.end(), [&](const Diagnostic& d) { return d.code == code; });
  return it == list.end() ? nullptr : &*it;
}

std::size_t countDiagnostics(const Diagnostics& list, std::string_view code) {
  return static_cast<std::size_t>(std::count_if(list.begin(), list.end(), [&](const Diagnostic& d) { return d.code == code; }));
}

}  // namespace spraypath
