// The summaries the reproduction's tables show: mean, linearly interpolated quantile and maximum
// (NaN for no values), the saving against the cubic prior, and wall time.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <vector>

namespace ecotraj::experiments::reproduce {

using Clock = std::chrono::steady_clock;

inline double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

inline double Mean(const std::vector<double>& x) {
  if (x.empty()) return std::nan("");
  double s = 0.0;
  for (double v : x) s += v;
  return s / x.size();
}

/// p in [0, 1]: 0 the minimum, 0.5 the median.
inline double Quantile(std::vector<double> x, double p) {
  if (x.empty()) return std::nan("");
  std::sort(x.begin(), x.end());
  const double pos = p * (x.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - i;
  return i + 1 < x.size() ? x[i] * (1 - f) + x[i + 1] * f : x[i];
}

inline double Max(const std::vector<double>& x) {
  return x.empty() ? std::nan("") : *std::max_element(x.begin(), x.end());
}

/// (E_prior - E) / |E_prior|: the share of the cubic prior's energy saved.
inline double Saving(double prior_energy_j, double energy_j) {
  return (prior_energy_j - energy_j) / std::abs(prior_energy_j);
}

}  // namespace ecotraj::experiments::reproduce
