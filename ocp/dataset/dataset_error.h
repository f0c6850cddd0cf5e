// The error of the dataset module (target ecotraj::dataset): an unusable dataset config, grid,
// output directory, partial store or dataset file. The message names the file (or the config)
// and the problem.
#pragma once

#include "ecotraj/dynamics/base/error.h"

namespace ecotraj::ocp {

/// Any unusable dataset config, grid, directory, partial file or dataset file.
class DatasetError : public Error {
 public:
  using Error::Error;
};

}  // namespace ecotraj::ocp
