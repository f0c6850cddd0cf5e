// Plot tests need gnuplot. Without it they fail in CI, where plots are part of what is checked,
// and skip elsewhere, saying why.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <string>

#include "ecotraj/experiments/common/report.h"

namespace ecotraj::test {

/// True when the environment variable CI is set to anything but "", "0" or "false" (CI
/// services set CI=true).
inline bool InCi() {
  const char* ci = std::getenv("CI");
  return ci && *ci && std::strcmp(ci, "0") != 0 && std::strcmp(ci, "false") != 0;
}

enum class Gnuplot { kFound, kMissing, kMissingInCi };

/// Whether experiments::FindGnuplot finds gnuplot; when it does not, `message` says why and
/// what follows (the test fails in CI, skips elsewhere).
inline Gnuplot CheckGnuplot(std::string* message) {
  std::string why;
  if (!experiments::FindGnuplot(&why).empty()) return Gnuplot::kFound;
  if (InCi()) {
    *message = "gnuplot is required when CI is set: " + why;
    return Gnuplot::kMissingInCi;
  }
  *message = "no gnuplot, plot checks skipped (they fail when CI is set): " + why;
  return Gnuplot::kMissing;
}

}  // namespace ecotraj::test

/// At the top of a plot test: fails the test in CI and skips it elsewhere when gnuplot is missing.
#define ECOTRAJ_REQUIRE_GNUPLOT()                                      \
  do {                                                                 \
    std::string ecotraj_gnuplot_message;                               \
    switch (::ecotraj::test::CheckGnuplot(&ecotraj_gnuplot_message)) { \
      case ::ecotraj::test::Gnuplot::kFound:                           \
        break;                                                         \
      case ::ecotraj::test::Gnuplot::kMissing:                         \
        GTEST_SKIP() << ecotraj_gnuplot_message;                       \
      case ::ecotraj::test::Gnuplot::kMissingInCi:                     \
        FAIL() << ecotraj_gnuplot_message;                             \
    }                                                                  \
  } while (false)
