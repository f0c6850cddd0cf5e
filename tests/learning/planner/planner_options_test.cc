// The planner's options (learning/planner/planner_options.h): defaults valid, every field checked
// against its documented bounds, the message naming the field.
#include "ecotraj/learning/planner/planner_options.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace ecotraj::learning {
namespace {

TEST(PlannerOptions, IsValidNamesTheBadField) {
  std::string error;
  EXPECT_TRUE(PlannerOptions{}.IsValid(&error)) << error;
  using O = PlannerOptions;
  struct Case {
    const char* field;
    void (*spoil)(O*);
  };
  const Case cases[] = {
      {"samples", [](O* o) { o->samples = -1; }},
      {"samples", [](O* o) { o->samples = O::kMaxSamples + 1; }},
      {"prior_features", [](O* o) { o->prior_features = -1; }},
      {"prior_features", [](O* o) { o->prior_features = O::kMaxPriorFeatures + 1; }},
      {"score_intervals", [](O* o) { o->score_intervals = 0; }},
      {"score_intervals", [](O* o) { o->score_intervals = O::kMaxScoreIntervals + 1; }},
      {"polish_iterations", [](O* o) { o->polish_iterations = -1; }},
      {"polish_iterations", [](O* o) { o->polish_iterations = O::kMaxPolishIterations + 1; }},
      {"polish_intervals", [](O* o) { o->polish_intervals = -1; }},
      {"polish_intervals", [](O* o) { o->polish_intervals = O::kMaxScoreIntervals + 1; }},
      {"polish_basis", [](O* o) { o->polish_basis = -1; }},
      {"output rate", [](O* o) { o->output_rate_hz = std::nan(""); }},
      {"max_duration_s", [](O* o) { o->max_duration_s = 0; }},
      {"too large", [](O* o) { o->output_rate_hz = 1e9; }},
  };
  for (const Case& c : cases) {
    O o;
    c.spoil(&o);
    error.clear();
    EXPECT_FALSE(o.IsValid(&error)) << c.field;
    EXPECT_NE(error.find(c.field), std::string::npos) << error;
    EXPECT_FALSE(o.IsValid(nullptr));
  }
  O largest;
  largest.samples = O::kMaxSamples;
  largest.prior_features = O::kMaxPriorFeatures;
  largest.score_intervals = O::kMaxScoreIntervals;
  largest.polish_intervals = O::kMaxScoreIntervals;
  largest.polish_iterations = O::kMaxPolishIterations;
  EXPECT_TRUE(largest.IsValid(&error)) << error;
}

}  // namespace
}  // namespace ecotraj::learning
