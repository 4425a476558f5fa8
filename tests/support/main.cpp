// The test main: after every test, any Vulkan validation message recorded during it fails the test.
#include <gtest/gtest.h>

#include "support/vk_fixture.hpp"

namespace {
class ValidationListener : public testing::EmptyTestEventListener {
  void OnTestStart(const testing::TestInfo&) override {
    if (ratbody::test::context_created()) ratbody::test::context()->clear_validation_messages();
  }
  void OnTestEnd(const testing::TestInfo& info) override {
    if (!ratbody::test::context_created()) return;
    auto messages = ratbody::test::context()->validation_messages();
    for (const auto& m : messages) ADD_FAILURE() << info.name() << ": Vulkan validation " << m;
  }
};
}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  testing::UnitTest::GetInstance()->listeners().Append(new ValidationListener);
  return RUN_ALL_TESTS();
}
