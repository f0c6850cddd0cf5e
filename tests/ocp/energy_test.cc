// The energy evaluator's options (ocp/energy.h); its quadrature is checked against closed forms
// in min_energy_problem_test.cc and verifier_test.cc.
#include "ecotraj/ocp/energy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "tests/common/options.h"

namespace ecotraj::ocp {
namespace {

TEST(EnergyOptions, IsValidNamesTheBadField) {
  std::string error;
  EXPECT_TRUE(EnergyOptions{}.IsValid(&error)) << error;
  test::ExpectEachRefused<EnergyOptions>({
      {"initial_intervals", [](EnergyOptions* o) { o->initial_intervals = 0; }},
      {"max_intervals", [](EnergyOptions* o) { o->max_intervals = o->initial_intervals - 1; }},
      {"relative_tolerance", [](EnergyOptions* o) { o->relative_tolerance = 0; }},
      {"relative_tolerance", [](EnergyOptions* o) { o->relative_tolerance = std::nan(""); }},
      {"relative_tolerance", [](EnergyOptions* o) { o->relative_tolerance = HUGE_VAL; }},
  });
}

}  // namespace
}  // namespace ecotraj::ocp
