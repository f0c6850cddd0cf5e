// The one exception hierarchy of ecotraj. Every exception the library throws on purpose is an
// ecotraj::Error whose message names the problem ("q0 has 5 entries, the ur5e has 6 joints").
//
//   Error                    anything refused: catch this to handle every ecotraj failure
//   ├── InvalidArgument      a bad argument or option to a public function (sizes, NaN, ranges)
//   ├── FileError            a file that cannot be read or written (I/O, permissions)
//   └── module errors        a malformed input of one kind, e.g. RobotDescriptionError (URDF,
//                            actuator file), DatasetError, ModelFileError, LearningDataError
//
// Expected numerical outcomes (a solve that did not converge, a plan that breaks a limit) are
// never exceptions but statuses, all of one shape: an `enum class <Thing>Status` at namespace
// scope whose first value is the success (kOk / kConverged), a `const char* ToString(status)`
// giving the stable snake_case name that JSON and files carry, and a result struct holding
// `status` with a `message` saying why. The statuses: ocp::SolveStatus (the oracle),
// learning::PlanStatus (the planner), dynamics::UrIkStatus (inverse kinematics).
// Internal invariants are asserts.
#pragma once

#include <stdexcept>
#include <string>

namespace ecotraj {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A bad argument or option to a public function.
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

/// A file or directory that cannot be read or written.
class FileError : public Error {
 public:
  using Error::Error;
};

}  // namespace ecotraj
