// Fuzz target: the command line's values (experiments/cli/parse.h): vectors such as
// "--q0 1,2,3" and "--refine" budgets such as "20it", "5ms", "0.01s". The first byte picks the
// parser; the rest is the option's value. Refusals are InputError; what is accepted must be
// finite (vectors) or a valid oracle budget.
#include <cstdlib>

#include "ecotraj/experiments/cli/parse.h"
#include "ecotraj/learning/planner/refine.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string text = ecotraj::fuzz::Bytes(data + 1, size - 1);
  ecotraj::fuzz::RefusalsAreExpected([&] {
    if (data[0] % 2 == 0) {
      const Eigen::VectorXd x = ecotraj::cli::ParseVector(text, "--q0");
      if (x.size() < 1 || !x.allFinite()) std::abort();
    } else {
      const ecotraj::learning::RefineOptions r = ecotraj::cli::ParseBudget(text, "--refine");
      std::string why;
      if (!r.oracle.IsValid(&why) || r.oracle.max_iterations < 1) std::abort();
    }
  });
  return 0;
}
