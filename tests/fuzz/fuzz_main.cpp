// A libFuzzer binary for one reader: compiled once per target with RATBODY_FUZZ_TARGET naming it (tests/fuzz/CMakeLists.txt).
#include <cstdio>
#include <cstdlib>

#include "fuzz/targets.hpp"

#ifndef RATBODY_FUZZ_TARGET
#error "RATBODY_FUZZ_TARGET must name the target"
#endif

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const ratbody::fuzz::Target* target = [] {
    const auto* t = ratbody::fuzz::find_target(RATBODY_FUZZ_TARGET);
    if (!t) std::fprintf(stderr, "no fuzz target %s\n", RATBODY_FUZZ_TARGET), std::abort();
    return t;
  }();
  target->run(data, size);
  return 0;
}
