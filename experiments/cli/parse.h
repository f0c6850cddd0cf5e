// Parsing and checking of command-line values; errors are InputError with an exact message.
#pragma once

#include <Eigen/Core>
#include <stdexcept>
#include <string>

#include "ecotraj/dynamics/base/error.h"

namespace ecotraj::learning {
struct RefineOptions;  // learning/planner/refine.h
}  // namespace ecotraj::learning

namespace ecotraj::cli {

class InputError : public Error {
 public:
  using Error::Error;
};

/// Parses "a,b,c" into finite doubles. `what` names the option in messages ("--q").
Eigen::VectorXd ParseVector(const std::string& text, const std::string& what);

/// Largest "--refine" budgets: iterations (the oracle's default budget is 500) and solver time.
constexpr double kMaxRefineIterations = 100000;
constexpr double kMaxRefineSeconds = 3600;

/// Parses a "--refine" budget: "20it" (oracle iterations), "5ms" or "0.01s" (solver time, with
/// up to 1000 iterations), refusing budgets beyond the bounds above. `what` names the option in
/// messages.
learning::RefineOptions ParseBudget(const std::string& text, const std::string& what);

/// Checks that `x` has `size` entries: "--q has 5 entries, the ur5e has 6 joints".
void CheckSize(const Eigen::VectorXd& x, int size, const std::string& what,
               const std::string& robot);

}  // namespace ecotraj::cli
