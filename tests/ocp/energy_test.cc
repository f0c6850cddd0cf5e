// The energy evaluator's options (ocp/energy.h); its quadrature is checked against closed forms
// in min_energy_problem_test.cc and verifier_test.cc.
#include "ecotraj/ocp/energy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace ecotraj::ocp {
namespace {

TEST(EnergyOptions, IsValidNamesTheBadField) {
  std::string error;
  EXPECT_TRUE(EnergyOptions{}.IsValid(&error)) << error;
  struct Case {
    const char* field;
    void (*spoil)(EnergyOptions*);
  };
  const Case cases[] = {
      {"initial_intervals", [](EnergyOptions* o) { o->initial_intervals = 0; }},
      {"max_intervals", [](EnergyOptions* o) { o->max_intervals = o->initial_intervals - 1; }},
      {"relative_tolerance", [](EnergyOptions* o) { o->relative_tolerance = 0; }},
      {"relative_tolerance", [](EnergyOptions* o) { o->relative_tolerance = std::nan(""); }},
      {"relative_tolerance", [](EnergyOptions* o) { o->relative_tolerance = HUGE_VAL; }},
  };
  for (const Case& c : cases) {
    EnergyOptions o;
    c.spoil(&o);
    error.clear();
    EXPECT_FALSE(o.IsValid(&error)) << c.field;
    EXPECT_NE(error.find(c.field), std::string::npos) << error;
    EXPECT_FALSE(o.IsValid(nullptr));
  }
}

}  // namespace
}  // namespace ecotraj::ocp
