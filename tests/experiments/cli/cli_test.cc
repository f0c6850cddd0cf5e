// The command line as a whole (experiments/cli/cli.h): usage errors name the problem in our words,
// and vector arguments and --refine budgets are parsed strictly.
#include "ecotraj/experiments/cli/cli.h"

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "ecotraj/experiments/cli/parse.h"
#include "ecotraj/learning/planner/refine.h"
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

TEST(ParseBudget, IterationsOrSolverTime) {
  EXPECT_EQ(ParseBudget("20it", "--refine").oracle.max_iterations, 20);
  EXPECT_EQ(ParseBudget("100000it", "--refine").oracle.max_iterations, 100000);
  const learning::RefineOptions ms = ParseBudget("5ms", "--refine");
  EXPECT_EQ(ms.oracle.max_solver_time_s, 5e-3);
  EXPECT_EQ(ms.oracle.max_iterations, 1000);
  EXPECT_EQ(ParseBudget("0.01s", "--refine").oracle.max_solver_time_s, 0.01);
  EXPECT_EQ(ParseBudget("3600s", "--refine").oracle.max_solver_time_s, 3600);
  // `text` is refused with the message `expected(text)`.
  const auto refused = [](const std::string& text,
                          const std::function<std::string(const std::string&)>& expected) {
    SCOPED_TRACE(text);
    try {
      ParseBudget(text, "--refine");
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), expected(text));
    }
  };
  // Refused: no unit, another unit, a fraction of an iteration, zero, negative, NaN and
  // overflowing values.
  for (const std::string text :
       {"20", "5min", "2.5it", "0it", "-1ms", "nanms", "1e400s", "", "it"}) {
    refused(text, [](const std::string& t) {
      return "--refine '" + t + "' is not a budget like 20it, 5ms or 0.01s";
    });
  }
  // Beyond the bounds, checked before any conversion (3e9it once converted out of an int's
  // range): the message names the bound.
  for (const std::string text : {"100001it", "2147483648it", "3e9it", "99999999999it"}) {
    refused(text, [](const std::string& t) {
      return "--refine '" + t + "': at most 100000 iterations (it) are accepted";
    });
  }
  for (const std::string text : {"3601s", "3600001ms"}) {
    refused(text, [](const std::string& t) {
      return "--refine '" + t + "': at most 3600 s of solver time are accepted";
    });
  }
}

}  // namespace
}  // namespace ecotraj::cli
