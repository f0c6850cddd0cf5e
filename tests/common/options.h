// Option structs with `bool IsValid(std::string* error) const` (ceres' convention), checked
// field by field: each invalid value is refused, with an error that names the field.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

namespace ecotraj::test {

/// One invalid setting of Options: `spoil` makes the default options invalid in `field`.
template <typename Options>
struct Spoiled {
  std::string field;  ///< what the error must name
  std::function<void(Options*)> spoil;
};

/// For every case, default Options spoiled by it are refused by IsValid with a non-empty error
/// that names the case's field, and refused without an error string too; `also(options, field)`
/// then runs the caller's further checks on them (e.g. a constructor that must refuse them).
template <typename Options>
void ExpectEachRefused(
    const std::vector<Spoiled<Options>>& cases,
    const std::function<void(const Options&, const std::string&)>& also = nullptr) {
  for (const Spoiled<Options>& c : cases) {
    SCOPED_TRACE(c.field);
    Options options;
    c.spoil(&options);
    std::string error;
    EXPECT_FALSE(options.IsValid(&error));
    EXPECT_FALSE(error.empty());
    EXPECT_NE(error.find(c.field), std::string::npos) << error;
    EXPECT_FALSE(options.IsValid(nullptr));
    if (also) also(options, c.field);
  }
}

}  // namespace ecotraj::test
