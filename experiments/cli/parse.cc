#include "ecotraj/experiments/cli/parse.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <vector>

#include "ecotraj/dynamics/base/format.h"
#include "ecotraj/learning/planner/refine.h"

namespace ecotraj::cli {

Eigen::VectorXd ParseVector(const std::string& text, const std::string& what) {
  std::vector<double> values;
  size_t start = 0;
  if (text.empty()) throw InputError(what + " is empty");
  while (true) {
    const size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const int index = static_cast<int>(values.size()) + 1;
    const char* begin = item.c_str();
    char* end = nullptr;
    errno = 0;
    const double x = std::strtod(begin, &end);
    while (end && (*end == ' ' || *end == '\t')) ++end;
    if (item.find_first_not_of(" \t") == std::string::npos || end == begin || *end != '\0') {
      throw InputError(what + " entry " + std::to_string(index) + " ('" + item +
                       "') is not a number");
    }
    if (errno == ERANGE && std::isfinite(x)) {
      throw InputError(what + " entry " + std::to_string(index) + " ('" + item +
                       "') is too small to be represented as a double (underflow)");
    }
    if (!std::isfinite(x) || errno == ERANGE) {
      throw InputError(what + " entry " + std::to_string(index) + " ('" + item +
                       "') is not finite");
    }
    values.push_back(x);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

learning::RefineOptions ParseBudget(const std::string& text, const std::string& what) {
  learning::RefineOptions r;
  const auto fail = [&] {
    throw InputError(what + " '" + text + "' is not a budget like 20it, 5ms or 0.01s");
  };
  size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    fail();
  }
  const std::string unit = text.substr(used);
  if (!(value > 0.0) || !std::isfinite(value)) fail();
  if (unit == "it") {
    if (value != std::floor(value)) fail();
    // Checked before the conversion: larger counts would not fit an int.
    if (value > kMaxRefineIterations) {
      throw InputError(what + " '" + text + "': at most " + FormatExact(kMaxRefineIterations) +
                       " iterations (it) are accepted");
    }
    r.oracle.max_iterations = static_cast<int>(value);
  } else if (unit == "ms" || unit == "s") {
    r.oracle.max_iterations = 1000;
    r.oracle.max_solver_time_s = unit == "ms" ? value * 1e-3 : value;
    if (r.oracle.max_solver_time_s > kMaxRefineSeconds) {
      throw InputError(what + " '" + text + "': at most " + FormatExact(kMaxRefineSeconds) +
                       " s of solver time are accepted");
    }
  } else {
    fail();
  }
  return r;
}

void CheckSize(const Eigen::VectorXd& x, int size, const std::string& what,
               const std::string& robot) {
  if (x.size() != size) {
    throw InputError(what + " has " + std::to_string(x.size()) +
                     (x.size() == 1 ? " entry" : " entries") + ", the " + robot + " has " +
                     std::to_string(size) + (size == 1 ? " joint" : " joints"));
  }
}

}  // namespace ecotraj::cli
