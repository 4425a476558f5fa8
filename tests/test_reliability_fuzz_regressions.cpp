// Every input the fuzzers kept (tests/fuzz/corpus/TARGET/) and every one that once crashed a reader
// (tests/fuzz/crashes/TARGET/) goes through that reader again in the normal build: each must be read or refused with
// an InputError (targets.cpp); a crash or any other exception fails the test. A crash `make fuzz` finds is fixed and
// its input committed under crashes/, where this test keeps it fixed (docs/reliability.md, "Fuzzing").
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "fuzz/targets.hpp"
#include "support/files.hpp"

namespace ratbody {
namespace {
namespace fs = std::filesystem;

const fs::path kFuzzDir = fs::path(RATBODY_SOURCE_DIR) / "tests/fuzz";

std::vector<fs::path> inputs(const std::string& kind, const std::string& target) {
  std::vector<fs::path> out;
  const fs::path dir = kFuzzDir / kind / target;
  if (fs::is_directory(dir))
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file() && e.path().filename() != "README.md") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

class FuzzRegressions : public testing::TestWithParam<std::string> {};

TEST_P(FuzzRegressions, kept_inputs_are_read_or_refused_with_an_input_error) {
  const fuzz::Target* t = fuzz::find_target(GetParam());
  ASSERT_NE(t, nullptr);
  const auto corpus = inputs("corpus", GetParam()), crashes = inputs("crashes", GetParam());
  EXPECT_FALSE(corpus.empty()) << "no seeds in tests/fuzz/corpus/" << GetParam();
  for (const auto* set : {&corpus, &crashes})
    for (const auto& p : *set) {
      SCOPED_TRACE(p.string());
      const std::string bytes = test::read_file(p);
      t->run(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
    }
  std::printf("%s: %zu corpus inputs, %zu crash inputs\n", GetParam().c_str(), corpus.size(), crashes.size());
}

std::vector<std::string> names() {
  std::vector<std::string> n;
  for (const auto& t : fuzz::targets()) n.push_back(t.name);
  return n;
}

INSTANTIATE_TEST_SUITE_P(Readers, FuzzRegressions, testing::ValuesIn(names()),
                         [](const testing::TestParamInfo<std::string>& i) { return i.param; });

}  // namespace
}  // namespace ratbody
