// The commands' option parser (src/cli/args.hpp): typed readers whose errors name the option, the value and the
// range; yes/no options with their old 0/1 spelling; renamed options read under their old names; the required
// marker in --help.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cli/args.hpp"

namespace {
using ratbody::cli::Args;
using ratbody::cli::BadInput;
using ratbody::cli::Ends;

// The message of the BadInput that `f` throws ("" when it throws none).
template <class F>
std::string bad_input(F&& f) {
  try {
    f();
  } catch (const BadInput& e) {
    return e.what();
  }
  return "";
}

Args parsed(const std::vector<std::string>& argv) {
  Args a("demo-command", "A command for the test.");
  a.option("steps", "10", "steps")
      .option("weight", "0.5", "a weight")
      .required_option("out", "output folder")
      .boolean("fit", true, "fit it")
      .option("new-width", "64", "width")
      .alias("d", "new-width")
      .boolean("per-point", true, "per point")
      .alias("guises", "per-point");
  a.parse(argv);
  return a;
}

}  // namespace

TEST(cli_args, integer_in_names_the_option_the_value_and_the_range) {
  EXPECT_EQ(parsed({"--out", "o", "--steps", "7"}).integer_in("steps", 0, 100), 7);
  for (const char* v : {"-1", "101", "7.5", "x", ""}) {
    const Args a = parsed({"--out", "o", "--steps", v});
    EXPECT_EQ(bad_input([&] { a.integer_in("steps", 0, 100); }),
              std::string("demo-command: --steps must be an integer in [0, 100], got '") + v + "'");
  }
}

TEST(cli_args, number_in_takes_only_finite_numbers_in_the_range) {
  EXPECT_DOUBLE_EQ(parsed({"--out", "o", "--weight", "0.25"}).number_in("weight", 0, 1), 0.25);
  for (const char* v : {"nan", "inf", "-0.1", "1.5", "0.3x"}) {
    const Args a = parsed({"--out", "o", "--weight", v});
    EXPECT_EQ(bad_input([&] { a.number_in("weight", 0, 1); }),
              std::string("demo-command: --weight must be a number in [0, 1], got '") + v + "'");
  }
  const Args a = parsed({"--out", "o", "--weight", "1e6"});
  EXPECT_EQ(bad_input([&] { a.number_in("weight", 0, 1e6, Ends::open_high); }),
            "demo-command: --weight must be a number in [0, 1e6), got '1e6'");
  const Args z = parsed({"--out", "o", "--weight", "0"});
  EXPECT_EQ(bad_input([&] { z.number_in("weight", 0, std::numeric_limits<double>::infinity(), Ends::open_low); }),
            "demo-command: --weight must be a number > 0, got '0'");
  EXPECT_DOUBLE_EQ(z.number_in("weight", 0), 0.0);
}

TEST(cli_args, booleans_read_the_flag_the_no_form_and_the_old_zero_one_spelling) {
  EXPECT_TRUE(parsed({"--out", "o"}).on("fit"));  // the default
  EXPECT_TRUE(parsed({"--out", "o", "--fit"}).on("fit"));
  EXPECT_FALSE(parsed({"--out", "o", "--no-fit"}).on("fit"));
  EXPECT_FALSE(parsed({"--fit", "0", "--out", "o"}).on("fit"));
  EXPECT_TRUE(parsed({"--fit", "1", "--out", "o"}).on("fit"));
  EXPECT_FALSE(parsed({"--fit=no", "--out", "o"}).on("fit"));
  EXPECT_TRUE(parsed({"--fit", "--out", "o"}).on("fit"));  // the next option is not taken as its value
  EXPECT_EQ(bad_input([] { parsed({"--out", "o", "--fit=2"}); }), "demo-command: --fit expects yes or no (1 or 0), got '2'");
  EXPECT_EQ(bad_input([] { parsed({"--out", "o", "--no-fit=1"}); }), "demo-command: --no-fit takes no value");
}

TEST(cli_args, an_old_name_gives_what_the_new_name_gives_and_messages_use_the_name_written) {
  EXPECT_EQ(parsed({"--out", "o", "--d", "128"}).integer("new-width"), 128);
  EXPECT_EQ(parsed({"--out", "o", "--new-width", "128"}).integer("new-width"), 128);
  EXPECT_TRUE(parsed({"--out", "o", "--d", "128"}).given("new-width"));
  EXPECT_EQ(bad_input([] { parsed({"--out", "o", "--d", "big"}).integer_in("new-width", 1, 4096); }),
            "demo-command: --d must be an integer in [1, 4096], got 'big'");
  // A 0/1 option renamed to a yes/no one: its old name still takes the value it always took.
  EXPECT_FALSE(parsed({"--out", "o", "--guises", "0"}).on("per-point"));
  EXPECT_TRUE(parsed({"--out", "o", "--guises", "1"}).on("per-point"));
  EXPECT_FALSE(parsed({"--out", "o", "--no-guises"}).on("per-point"));
  EXPECT_EQ(bad_input([] { parsed({"--out", "o", "--guises", "2"}); }), "demo-command: --guises expects yes or no (1 or 0), got '2'");
  EXPECT_EQ(bad_input([] { parsed({"--out", "o", "--guises"}); }), "demo-command: --guises needs a value");
}

TEST(cli_args, required_options_are_marked_in_help_and_checked_by_parse) {
  EXPECT_EQ(bad_input([] { parsed({"--steps", "3"}); }), "demo-command: --out is required (see --help)");
  Args a("demo-command", "A command for the test.");
  a.required_option("out", "output folder").option("new-width", "64", "width").alias("d", "new-width").boolean("fit", false, "fit it");
  const std::string h = a.help();
  EXPECT_NE(h.find("--out VALUE               (required) output folder\n"), std::string::npos) << h;
  EXPECT_NE(h.find("width (default: 64) (old name: --d, kept until the next release)"), std::string::npos) << h;
  EXPECT_NE(h.find("--fit, --no-fit           fit it (default: off)"), std::string::npos) << h;
  EXPECT_EQ(bad_input([] {
              Args b("demo-command", "");
              b.option("x", "", "").parse({"--y", "1"});
            }),
            "demo-command: unknown option --y (see --help)");
}
