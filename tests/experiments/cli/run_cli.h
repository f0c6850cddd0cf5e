// Runs the `ecotraj` command line in-process and captures its exit status and output.
#pragma once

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

}  // namespace ecotraj::cli::testing
