// The commands' option parser (src/cli/args.hpp): typed readers whose errors name the option, the value and the
// range; yes/no options with their old 0/1 spelling; renamed options read under their old names; the required
// marker in --help.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli/args.hpp"
#include "support/files.hpp"
#include "support/run_cli.hpp"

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
  EXPECT_NE(h.find("--fit                     fit it (default: off)\n"), std::string::npos) << h;
  Args b("demo-command", "");
  b.boolean("fit", true, "fit it");
  EXPECT_NE(b.help().find("--fit                     fit it (default: on; off with --no-fit)\n"), std::string::npos) << b.help();
  EXPECT_EQ(bad_input([] {
              Args b("demo-command", "");
              b.option("x", "", "").parse({"--y", "1"});
            }),
            "demo-command: unknown option --y (see --help)");
}

// Through the built tool: the commands' renamed options, the required marker and a bad backend name.
namespace {
std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST(cli_args, an_old_option_name_predicts_what_the_new_name_predicts) {
  // The DANNCE fixture's rat is new to the shipped model: predicting its points per bead or with the mean differs.
  const std::string base = "predict --keypoints " + std::string(RATBODY_SHARED_DIR) + "/fixtures/dannce/save_data_AVG.mat --map " +
                           std::string(RATBODY_SOURCE_DIR) + "/assets/maps/dannce_mouse22.json --frames 0:20 --backend ref --out ";
  auto surface = [&](const std::string& name, const std::string& options) {
    const std::string out = ratbody::test::temp_path("args_alias_" + name);
    std::filesystem::remove_all(out);
    const auto r = ratbody::test::run_cli(base + out + " " + options);
    EXPECT_EQ(r.code, 0) << r.out;
    return file_text(out + "/surface.csv");
  };
  const std::string old_off = surface("old_off", "--new-rat-guises 0"), new_off = surface("new_off", "--no-new-rat-per-point");
  const std::string old_on = surface("old_on", "--new-rat-guises 1"), by_default = surface("default", "");
  ASSERT_FALSE(new_off.empty());
  EXPECT_EQ(old_off, new_off);
  EXPECT_EQ(old_on, by_default);
  EXPECT_NE(new_off, by_default);  // the option does something, so the equalities above say something
}

TEST(cli_args, help_marks_required_options_and_names_old_spellings) {
  const auto r = ratbody::test::run_cli("train --help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("  --data VALUE              (required) dataset directory"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(old name: --ct-every, kept until the next release)"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("  --ct-every"), std::string::npos) << r.out;  // not listed as an option of its own
  const auto e = ratbody::test::run_cli("eval --data d --split s --out o");
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.out.find("eval: --model is required (see --help)"), std::string::npos) << e.out;
}

TEST(cli_args, a_bad_backend_name_is_named_before_any_work) {
  for (const std::string command : {"predict --keypoints k --out o", "train --data d --split s --out o",
                                    "eval --model m --data d --split s --out o", "experiment --out o"}) {
    const auto r = ratbody::test::run_cli(command + " --backend cuda");
    EXPECT_EQ(r.code, 2) << command << ": " << r.out;
    EXPECT_NE(r.out.find(": --backend must be vk or ref, got 'cuda'"), std::string::npos) << command << ": " << r.out;
  }
}

// predict's keypoint-reading and prediction options are declared once (cli/predict_options.hpp): overlay, which
// predicts first from a keypoint file, lists each with predict's exact line, so the two cannot drift apart.
TEST(cli_args, overlay_has_predicts_keypoint_options_word_for_word) {
  const std::string predict = ratbody::test::run_cli("predict --help").out, overlay = ratbody::test::run_cli("overlay --help").out;
  auto line = [](const std::string& help, const std::string& option) {
    const auto at = help.find("\n  --" + option + " ");
    return at == std::string::npos ? std::string() : help.substr(at, help.find('\n', at + 1) - at);
  };
  for (const char* option : {"format", "map", "units", "up", "frames", "min-score", "track", "session", "individual", "floor",
                             "new-rat-per-point", "smooth-keypoints", "model", "backend", "device"}) {
    ASSERT_FALSE(line(predict, option).empty()) << option << " not in predict --help";
    EXPECT_EQ(line(overlay, option), line(predict, option)) << option;
  }
}
