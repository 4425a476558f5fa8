// Test support: run the built `ratbody` tool (RATBODY_CLI_PATH, set by the test's CMake) with the validation
// layer on, capturing stdout and stderr; any validation message fails the calling test.
#pragma once
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace ratbody::test {

struct CliResult {
  int code;
  std::string out;  // stdout and stderr
};

inline CliResult run_cli(const std::string& args) {
  const std::string cmd = "RATBODY_VALIDATION=1 " + std::string(RATBODY_CLI_PATH) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  CliResult r{-1, ""};
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  EXPECT_EQ(r.out.find("Vulkan validation"), std::string::npos) << args << ": " << r.out;
  return r;
}

}  // namespace ratbody::test
