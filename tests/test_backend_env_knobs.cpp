// The vk backend's tuning knobs (docs/kernels.md, "Environment knobs"): a value a knob does not take is an
// InputError naming the variable and the value when the backend is made (RATBODY_ARAP_FB=0 divided by zero once),
// and with values they take the backend is made and computes as without them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "ratbody/backend.hpp"
#include "ratbody/error.hpp"
#include "support/vk_fixture.hpp"

using namespace ratbody;

namespace {

// Sets one variable for the scope of a check.
struct ScopedEnv {
  std::string name;
  ScopedEnv(std::string n, const char* value) : name(std::move(n)) { ::setenv(name.c_str(), value, 1); }
  ~ScopedEnv() { ::unsetenv(name.c_str()); }
};

std::string creation_error() {
  try {
    test::vk_backend();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(BackendEnvKnobs, BadValuesAreInputErrorsNamingTheVariableAndTheValue) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"RATBODY_ARAP_FB", "0"},        {"RATBODY_ARAP_FB", "3"},         {"RATBODY_ARAP_FB", "four"},
      {"RATBODY_ARAP_FB", "-4"},       {"RATBODY_ARAP_SUBST_TC", "0"},   {"RATBODY_ARAP_SUBST_TC", "17"},
      {"RATBODY_GEMM_NO_SHARE", "yes"}, {"RATBODY_GEMM_TILE", "8,0,2"}};
  for (const auto& [name, value] : bad) {
    const ScopedEnv env(name, value.c_str());
    const std::string what = creation_error();
    EXPECT_NE(what.find(name), std::string::npos) << name << "=" << value << ": " << what;
    EXPECT_NE(what.find("'" + value + "'"), std::string::npos) << name << "=" << value << ": " << what;
  }
  EXPECT_EQ(creation_error(), "");  // and unset, the backend is made
}

TEST(BackendEnvKnobs, AcceptedValuesMakeABackendThatComputes) {
  // An elementwise product with every knob at a value it takes, against the same op with none set.
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  std::vector<float> a(1000), b(1000);
  for (auto& x : a) x = u(rng);
  for (auto& x : b) x = u(rng);
  auto run = [&] {
    auto be = test::vk_backend();
    Tensor ta = be->tensor(a), tb = be->tensor(b), ty = be->tensor(std::vector<float>(a.size(), std::nanf("")));
    be->elementwise(EwOp::mul, ta, &tb, ty);
    return be->read(ty);
  };
  const std::vector<float> expected = run();
  const ScopedEnv fb("RATBODY_ARAP_FB", "8"), tc("RATBODY_ARAP_SUBST_TC", "12"), share("RATBODY_GEMM_NO_SHARE", "1");
  EXPECT_EQ(run(), expected);
  for (size_t i = 0; i < a.size(); ++i) ASSERT_EQ(expected[i], a[i] * b[i]) << i;
}
