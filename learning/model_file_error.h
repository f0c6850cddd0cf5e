// The error raised for any unusable model file (truncated, edited, wrong kind or sizes).
#pragma once

#include <stdexcept>

#include "ecotraj/dynamics/base/error.h"

namespace ecotraj::learning {

class ModelFileError : public Error {
 public:
  using Error::Error;
};

}  // namespace ecotraj::learning
