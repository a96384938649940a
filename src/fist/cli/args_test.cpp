#include "fist/cli/args.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "fist/common/test_support.h"

namespace fist::cli {
namespace {

// A command with one of each kind of flag, as the CLI commands declare them.
Args example() {
  Args args("fist example DATA --out DIR [options]", "An example command.");
  args.positional("DATA", "the input dataset")
      .required("out", "output directory")
      .option("steps", "100", "optimiser steps")
      .option("lr", "0.001", "learning rate")
      .option("goal", "1,2", "goal position X,Y")
      .option("name", "", "a free-form name")
      .flag("verbose", "print more");
  return args;
}

// `example()` parsed from the required arguments followed by `extra`.
Args parsed(const std::vector<std::string>& extra) {
  Args args = example();
  std::vector<std::string> argv = {"data.h5", "--out", "runs/a"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  EXPECT_TRUE(args.parse(argv));
  return args;
}

TEST(Args, DefaultsApplyWhenAFlagIsNotGiven) {
  const Args args = parsed({});
  EXPECT_EQ(args.integer("steps"), 100);
  EXPECT_DOUBLE_EQ(args.number("lr"), 0.001);
  EXPECT_EQ(args.point("goal"), (std::array<double, 2>{1, 2}));
  EXPECT_EQ(args.str("name"), "");
  EXPECT_FALSE(args.is_set("verbose"));
}

TEST(Args, ValueFollowsTheFlag) {
  const Args args = parsed({"--steps", "5", "--name", "run one"});
  EXPECT_EQ(args.integer("steps"), 5);
  EXPECT_EQ(args.str("name"), "run one");
}

TEST(Args, ValueAfterAnEqualsSign) {
  const Args args = parsed({"--steps=7", "--name=a=b", "--lr="});
  EXPECT_EQ(args.integer("steps"), 7);
  EXPECT_EQ(args.str("name"), "a=b");  // only the first '=' separates
  EXPECT_EQ(args.str("lr"), "");
}

TEST(Args, LastValueWins) {
  EXPECT_EQ(parsed({"--steps", "1", "--steps=2"}).integer("steps"), 2);
}

TEST(Args, PositionalAndRequiredValuesAreRead) {
  const Args args = parsed({});
  EXPECT_EQ(args.str("DATA"), "data.h5");
  EXPECT_EQ(args.str("out"), "runs/a");
}

TEST(Args, BooleanFlagIsSetOnlyWhenGiven) {
  EXPECT_FALSE(parsed({}).is_set("verbose"));
  EXPECT_TRUE(parsed({"--verbose"}).is_set("verbose"));
}

TEST(Args, BooleanFlagTakesNoValue) {
  expect_error([] { example().parse({"data.h5", "--out", "o", "--verbose=1"}); }, {"'--verbose'", "takes no value"});
}

TEST(Args, GivenTellsAnExplicitValueFromTheDefault) {
  const Args args = parsed({"--steps", "100", "--verbose"});
  EXPECT_TRUE(args.given("steps"));  // even when it equals the default
  EXPECT_TRUE(args.given("verbose"));
  EXPECT_TRUE(args.given("out"));
  EXPECT_TRUE(args.given("DATA"));
  EXPECT_FALSE(args.given("lr"));
  EXPECT_FALSE(args.given("name"));
}

TEST(Args, MissingRequiredFlagIsNamed) {
  expect_error([] { example().parse({"data.h5", "--steps", "3"}); }, {"missing required option '--out'"});
}

TEST(Args, MissingPositionalIsNamed) {
  expect_error([] { example().parse({"--out", "o"}); }, {"missing argument DATA"});
}

TEST(Args, ExtraPositionalIsNamed) {
  expect_error([] { example().parse({"data.h5", "more.h5", "--out", "o"}); }, {"unexpected argument 'more.h5'"});
}

TEST(Args, UnknownFlagIsNamed) {
  expect_error([] { example().parse({"data.h5", "--out", "o", "--stepz", "3"}); },
               {"unknown option '--stepz'", "--help"});
  expect_error([] { example().parse({"data.h5", "--out", "o", "--stepz=3"}); }, {"unknown option '--stepz'"});
}

TEST(Args, FlagWithoutItsValueIsNamed) {
  expect_error([] { example().parse({"data.h5", "--out", "o", "--steps"}); }, {"'--steps'", "needs a value"});
}

TEST(Args, AForgottenValueDoesNotSwallowTheNextFlag) {
  expect_error([] { example().parse({"data.h5", "--out", "o", "--name", "--steps", "3"}); },
               {"'--name' needs a value", "got the option '--steps'"});
  EXPECT_EQ(parsed({"--name=--steps"}).str("name"), "--steps");  // an '=' passes such a value on purpose
}

TEST(Args, SeedMustNotBeNegative) {
  Args args("fist example [options]", "An example command.");
  args.option("seed", "0", "random seed");
  ASSERT_TRUE(args.parse({"--seed", "-1"}));
  expect_error([&] { args.seed("seed"); }, {"'--seed'", "non-negative", "'-1'"});
  ASSERT_TRUE(args.parse({"--seed", "12"}));
  EXPECT_EQ(args.seed("seed"), 12u);
}

TEST(Args, MalformedIntegerNamesTheFlagAndTheValue) {
  for (const std::string bad : {"ten", "5x", "1.5", "", "99999999999999999999"})
    expect_error([&] { parsed({"--steps", bad}).integer("steps"); }, {"'--steps'", "an integer", "'" + bad + "'"});
  EXPECT_EQ(parsed({"--steps", "-3"}).integer("steps"), -3);
}

TEST(Args, MalformedNumberNamesTheFlagAndTheValue) {
  for (const std::string bad : {"fast", "1e-3x", ""})
    expect_error([&] { parsed({"--lr", bad}).number("lr"); }, {"'--lr'", "a number", "'" + bad + "'"});
  EXPECT_DOUBLE_EQ(parsed({"--lr", "1e-3"}).number("lr"), 1e-3);
}

TEST(Args, PointIsTwoNumbersSeparatedByAComma) {
  EXPECT_EQ(parsed({"--goal", "1.5,-2"}).point("goal"), (std::array<double, 2>{1.5, -2}));
}

TEST(Args, MalformedPointNamesTheFlagAndTheValue) {
  for (const std::string bad : {"1.5", "1.5,", ",2", "1,2,3", "a,b", "1;2", ""})
    expect_error([&] { parsed({"--goal", bad}).point("goal"); }, {"'--goal'", "X,Y", "'" + bad + "'"});
}

TEST(Args, UndeclaredNameIsAnInternalError) {
  expect_error([] { parsed({}).str("nope"); }, {"undeclared option 'nope'"});
}

TEST(Args, HelpReturnsFalseEvenWithoutTheRequiredFlags) {
  for (const char* help : {"--help", "-h"}) {
    Args args = example();
    testing::internal::CaptureStdout();
    EXPECT_FALSE(args.parse({"--steps", "3", help}));
    const std::string printed = testing::internal::GetCapturedStdout();
    EXPECT_EQ(printed, args.help()) << help;
  }
}

TEST(Args, HelpListsUsageFlagsDefaultsAndRequired) {
  const std::string help = example().help();
  for (const char* part : {"usage: fist example DATA --out DIR [options]", "An example command.", "DATA",
                           "--out DIR  (required)", "--steps N  (default: 100)",
                           "--lr X  (default: 0.001)", "--goal X,Y  (default: 1,2)", "--verbose\n", "--help"})
    EXPECT_NE(help.find(part), std::string::npos) << "lacks " << part << " in:\n" << help;
  EXPECT_EQ(help.find("--name VALUE  (default"), std::string::npos);  // an empty default is not shown
}

}  // namespace
}  // namespace fist::cli
