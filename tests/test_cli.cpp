// The `ratbody` command: every subcommand has --help, exit codes tell bad input (2) from failure (1),
// and `ratbody devices` names the chosen device.
#include <gtest/gtest.h>

#include "support/run_cli.hpp"
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>
#include <vector>

namespace {

using Result = ratbody::test::CliResult;
using ratbody::test::run_cli;
Result run(const std::string& args) { return run_cli(args); }

std::vector<std::string> subcommands() {
  // `ratbody --help` lists "  NAME  summary" lines after "commands:".
  Result r = run("--help");
  std::vector<std::string> names;
  size_t at = r.out.find("commands:");
  std::string rest = at == std::string::npos ? "" : r.out.substr(at);
  size_t pos = 0;
  while ((pos = rest.find("\n  ", pos)) != std::string::npos) {
    pos += 3;
    size_t end = rest.find(' ', pos);
    names.push_back(rest.substr(pos, end - pos));
  }
  return names;
}

}  // namespace

TEST(cli, every_subcommand_has_help) {
  auto names = subcommands();
  ASSERT_GE(names.size(), 3u);
  for (const auto& name : names) {
    Result r = run(name + " --help");
    EXPECT_EQ(r.code, 0) << name << ": " << r.out;
    EXPECT_NE(r.out.find("usage: ratbody " + name), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("--help"), std::string::npos) << r.out;
  }
}

TEST(cli, bad_input_exits_with_2) {
  EXPECT_EQ(run("no-such-command").code, 2);
  EXPECT_EQ(run("").code, 2);
  Result r = run("selfcheck --no-such-option");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("unknown option --no-such-option"), std::string::npos) << r.out;
  r = run("selfcheck --seed abc");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("selfcheck: --seed must be an integer in [0, 1099511627776], got 'abc'"), std::string::npos) << r.out;
  // Under the new names and the old ones (kept for a release), the error names the option as written.
  for (const char* option : {"--new-rat-fit-prior", "--new-rat-fit-contour", "--tto-prior", "--tto-contour"})
    for (const char* w : {"-1", "nan"}) {  // checked before any file is read
      r = run(std::string("eval --model m --data d --split s --out out ") + option + " " + w);
      EXPECT_EQ(r.code, 2) << option << " " << w;
      EXPECT_NE(r.out.find(std::string(option) + " must be a number in [0, 1e6), got '" + w + "'"), std::string::npos) << r.out;
    }
  for (const char* command : {"eval --model m --data d --split s --out out", "predict --model m --keypoints k --out o"})
    for (const char* v : {"-1", "nan", "2x", "often", "1e9"}) {  // checked before any file is read
      r = run(std::string(command) + " --smooth-keypoints " + v);
      EXPECT_EQ(r.code, 2) << command << " " << v;
      EXPECT_NE(r.out.find("--smooth-keypoints must be off, auto or a sigma in [0, 1000] frames, got '" + std::string(v) + "'"),
                std::string::npos) << r.out;
    }
  for (const char* v : {"-0.1", "1.5", "nan"}) {  // checked before any file is read
    r = run(std::string("train --data d --split s --out o --new-rat-practice ") + v);
    EXPECT_EQ(r.code, 2) << v;
    EXPECT_NE(r.out.find("--new-rat-practice must be a number in [0, 1], got '" + std::string(v) + "'"), std::string::npos) << r.out;
  }
  for (const char* command : {"eval --model m --data d --split s --report out", "predict --model m --keypoints k --out o"})
    for (const char* v : {"2", "-1"}) {  // checked before any file is read
      r = run(std::string(command) + " --new-rat-guises " + v);
      EXPECT_EQ(r.code, 2) << command << " " << v;
      EXPECT_NE(r.out.find("--new-rat-guises expects yes or no (1 or 0), got '" + std::string(v) + "'"), std::string::npos) << r.out;
    }
  r = run("devices --device no-such-device-xyz");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("no Vulkan device matches"), std::string::npos) << r.out;
}

TEST(cli, selfcheck_passes_under_validation) {
  Result r = run("selfcheck");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find(" 0 failed"), std::string::npos) << r.out;
}

TEST(cli, devices_lists_and_marks_the_chosen_one) {
  Result r = run("devices");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("llvmpipe"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("subgroup size"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("chosen: ["), std::string::npos) << r.out;
}
