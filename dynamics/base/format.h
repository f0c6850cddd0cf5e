// Number formatting shared by every file ecotraj writes.
#pragma once

#include <string>

namespace ecotraj {

/// `x` with 17 significant digits ("%.17g"): reads back to the same double.
std::string FormatExact(double x);

}  // namespace ecotraj
