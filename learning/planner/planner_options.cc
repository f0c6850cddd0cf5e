#include "ecotraj/learning/planner/planner_options.h"

#include <cmath>
#include <sstream>

#include "ecotraj/learning/planner/polish.h"

namespace ecotraj::learning {

bool PlannerOptions::IsValid(std::string* error) const {
  std::ostringstream os;
  if (samples < 0 || samples > kMaxSamples)
    os << "samples = " << samples << " must be in [0, " << kMaxSamples << "]";
  else if (prior_features < 0 || prior_features > kMaxPriorFeatures)
    os << "prior_features = " << prior_features << " must be in [0, " << kMaxPriorFeatures << "]";
  else if (score_intervals < 1 || score_intervals > kMaxScoreIntervals)
    os << "score_intervals = " << score_intervals << " must be in [1, " << kMaxScoreIntervals
       << "]";
  else if (polish_iterations < 0 || polish_iterations > kMaxPolishIterations)
    os << "polish_iterations = " << polish_iterations << " must be in [0, " << kMaxPolishIterations
       << "]";
  else if (polish_intervals < 0 || polish_intervals > kMaxScoreIntervals)
    os << "polish_intervals = " << polish_intervals << " must be in [0, " << kMaxScoreIntervals
       << "]";
  else if (polish_basis < 0 || polish_basis > kMaxPolishBasis)
    os << "polish_basis = " << polish_basis << " must be in [0, " << kMaxPolishBasis << "]";
  else if (!(output_rate_hz >= 0.0) || !std::isfinite(output_rate_hz))
    os << "output rate " << output_rate_hz << " Hz must be finite and >= 0";
  else if (!(max_duration_s > 0.0) || !std::isfinite(max_duration_s))
    os << "max_duration_s = " << max_duration_s << " must be finite and > 0";
  else if (output_rate_hz * max_duration_s > 1e6)
    os << "output of " << output_rate_hz * max_duration_s << " points is too large (> 1e6)";
  else
    return true;
  if (error) *error = os.str();
  return false;
}

}  // namespace ecotraj::learning
