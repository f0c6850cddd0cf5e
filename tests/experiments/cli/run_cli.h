// Runs the `ecotraj` command line in-process and captures its exit status and output; checks
// refusals.
#pragma once

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "ecotraj/experiments/cli/cli.h"

namespace ecotraj::cli::testing {

struct CliResult {
  int code;
  std::string out, err;
};

inline CliResult RunCli(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  const int code = Run(args, out, err);
  return {code, out.str(), err.str()};
}

/// Success when the command was refused: exit status `code`, `message` in what it wrote to
/// stderr, nothing on stdout.
inline ::testing::AssertionResult Refused(const CliResult& r, int code,
                                          const std::string& message) {
  if (r.code != code) {
    return ::testing::AssertionFailure()
           << "exit status " << r.code << ", not " << code << "; stderr: " << r.err;
  }
  if (r.err.find(message) == std::string::npos) {
    return ::testing::AssertionFailure() << "no '" << message << "' in stderr: " << r.err;
  }
  if (!r.out.empty()) return ::testing::AssertionFailure() << "stdout: " << r.out;
  return ::testing::AssertionSuccess();
}

/// Arguments added to a command line, and what its refusal must say on stderr.
struct RefusedCase {
  std::vector<std::string> args;
  std::string message;
};

/// `command` followed by each case's arguments is refused with exit status 1 and its message.
inline void ExpectEachRefused(const std::vector<std::string>& command,
                              const std::vector<RefusedCase>& cases) {
  for (const RefusedCase& c : cases) {
    std::vector<std::string> args = command;
    args.insert(args.end(), c.args.begin(), c.args.end());
    EXPECT_TRUE(Refused(RunCli(args), 1, c.message));
  }
}

}  // namespace ecotraj::cli::testing
