// Compiled with the surface module's include path by CTest (layering_upward_include_fails and
// layering_probe_compiles): surface may include core and itself, never coating above it.
#include "spraypath/kdtree.hpp"
#include "spraypath/slicing.hpp"
#ifndef SPRAYPATH_PROBE_DOWNWARD_ONLY
#include "spraypath/spacing.hpp"
#endif

int main() { return 0; }
