#pragma once
// Every diagnostic a result holds keeps to its code's entry in the table (diagnostic.hpp): only
// the figures its code names, a message, a part number no larger than the parts planned.
#include <gtest/gtest.h>

#include <algorithm>

#include "spraypath/diagnostic.hpp"

namespace spraypath::test {

inline void expectDocumented(const Diagnostics& list, std::size_t parts = 1000) {
  for (const Diagnostic& d : list) {
    const DiagnosticSpec& spec = diagnosticSpec(d.code);
    SCOPED_TRACE(std::string(spec.name) + ": " + d.message);
    EXPECT_FALSE(d.message.empty());
    EXPECT_LE(d.part, parts);
    for (const auto& [name, value] : d.figures)
      EXPECT_NE(std::find(spec.figures.begin(), spec.figures.end(), name), spec.figures.end())
          << "figure '" << name << "' is not one of its code's (src/core/diagnostic.cpp)";
  }
}

}  // namespace spraypath::test
