// GoogleTest wrapper of ratbody/check.hpp: a case on vk must match ref within its tolerance and write
// every output (the output is NaN-poisoned first).
#pragma once
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "ratbody/check.hpp"
#include "support/vk_fixture.hpp"

namespace ratbody::test {

inline std::vector<float> expect_matches_reference(const KernelCase& kc, double tolerance, const std::string& label) {
  auto vk = vk_backend();
  auto ref = ref_backend();
  std::vector<float> want = run_case(*ref, kc);
  std::vector<float> got = run_case(*vk, kc);
  size_t nan = 0;
  for (float v : got) nan += std::isnan(v);
  EXPECT_EQ(nan, 0u) << label << ": " << nan << " outputs left unwritten (NaN)";
  double err = normalised_error(got, want);
  EXPECT_LE(err, tolerance) << label << ": normalised error " << err;
  double norm = 0;
  for (float v : want) norm += double(v) * v;
  EXPECT_GT(norm, 0.0) << label << ": the reference output is all zeros: the case tests nothing";
  return got;
}

// The case run `runs` times on fresh vk backends gives the same bytes every time.
inline void expect_bitwise_reproducible(const KernelCase& kc, const std::string& label, int runs = 3) {
  std::vector<float> first;
  for (int run = 0; run < runs; ++run) {
    auto vk = vk_backend();
    auto out = run_case(*vk, kc);
    if (run == 0)
      first = out;
    else
      ASSERT_EQ(0, std::memcmp(first.data(), out.data(), out.size() * sizeof(float))) << label << ", run " << run;
  }
}

}  // namespace ratbody::test
