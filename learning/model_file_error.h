// The error raised for any unusable model file (truncated, edited, wrong kind or sizes), and the
// sizes a model file may declare.
#pragma once

#include <stdexcept>

#include "ecotraj/dynamics/base/error.h"

namespace ecotraj::learning {

/// Sizes a model file may declare, checked before anything is allocated from them (a file
/// claiming more is refused with a message naming the field and the bound): joints (as
/// dynamics::kMaxMovableJoints), hidden layers and their units, ensemble members and GP inducing
/// points per joint (as `ecotraj train` accepts).
constexpr int kMaxModelJoints = 64;
constexpr int kMaxHiddenLayers = 16;
constexpr int kMaxHiddenUnits = 4096;
constexpr int kMaxMembers = 256;
constexpr int kMaxInducing = 5000;

class ModelFileError : public Error {
 public:
  using Error::Error;
};

}  // namespace ecotraj::learning
