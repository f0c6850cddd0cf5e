#include "ecotraj/dynamics/base/format.h"

#include <cstdio>

namespace ecotraj {

std::string FormatExact(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

}  // namespace ecotraj
