// The command line as a whole (experiments/cli/cli.h): usage errors name the problem in our words,
// and vector arguments are parsed strictly.
#include "ecotraj/experiments/cli/cli.h"

#include <gtest/gtest.h>

#include "ecotraj/experiments/cli/parse.h"
#include "tests/experiments/cli/run_cli.h"

namespace ecotraj::cli {
namespace {

using testing::Refused;
using testing::RunCli;

TEST(Cli, UsageErrorsNameTheProblem) {
  EXPECT_TRUE(Refused(RunCli({"bogus"}), 2,
                      "unknown command 'bogus'; the commands are dynamics, solve, dataset, train, "
                      "plan, reproduce"));
  EXPECT_TRUE(Refused(RunCli({"solve", "--robot", "pendulum", "--q0=", "--qf", "1", "--tf", "1"}),
                      2, "--q0= has no value after the '='"));
  EXPECT_TRUE(Refused(RunCli({}), 2, "A subcommand is required"));
  const auto version = RunCli({"--version"});
  EXPECT_EQ(version.code, 0);
  EXPECT_NE(version.out.find("ecotraj "), std::string::npos);
}

TEST(ParseVector, NamesTheEntryAndWhatIsWrong) {
  EXPECT_EQ(ParseVector("1, -2.5,3e-3", "--q"), Eigen::Vector3d(1, -2.5, 3e-3));
  auto message = [](const std::string& text) {
    try {
      ParseVector(text, "--q");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message(""), "--q is empty");
  EXPECT_EQ(message("1,,2"), "--q entry 2 ('') is not a number");
  EXPECT_EQ(message("1,x"), "--q entry 2 ('x') is not a number");
  EXPECT_EQ(message("1,2x"), "--q entry 2 ('2x') is not a number");
  EXPECT_EQ(message("nan"), "--q entry 1 ('nan') is not finite");
  EXPECT_EQ(message("1e400"), "--q entry 1 ('1e400') is not finite");
  EXPECT_EQ(message("1e-400"),
            "--q entry 1 ('1e-400') is too small to be represented as a double (underflow)");
}

}  // namespace
}  // namespace ecotraj::cli
