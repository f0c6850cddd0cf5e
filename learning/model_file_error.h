// The error raised for any unusable model file (truncated, edited, wrong kind or sizes).
#pragma once

#include <stdexcept>

namespace ecotraj::learning {

class ModelFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace ecotraj::learning
