// The fuzzed readers (docs/reliability.md, "Fuzzing"): one entry per file format a user brings or ratbody reads
// back. Each takes arbitrary bytes, hands them to the reader as the file (or text) it reads, and returns when the
// reader read them or refused them with an InputError. Anything else is a finding: another exception escapes,
// and a crash or a sanitizer report ends the process. The libFuzzer binaries (tests/fuzz/fuzz_main.cpp, `make fuzz`)
// and the regression test (tests/test_reliability_fuzz_regressions.cpp, `make test`) call the same entries.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace ratbody::fuzz {

struct Target {
  const char* name;       // anipose_csv, dlc_csv, ... (the binary is fuzz_NAME, the corpus tests/fuzz/corpus/NAME)
  const char* reads;      // what it feeds, for the docs' table
  void (*run)(const uint8_t* data, size_t size);
};

const std::vector<Target>& targets();
// nullptr when there is no such target.
const Target* find_target(const std::string& name);

// The folder of the inputs' scratch files (made once per process, removed at exit).
const std::string& scratch_dir();

}  // namespace ratbody::fuzz
