// Fuzz target: a robot from a URDF and an actuator file (dynamics/robot_loader.h). The input is
// the URDF text, a NUL byte, then the actuator JSON text (all of it URDF when there is no NUL).
// Refusals are RobotDescriptionError; a loaded robot must be valid.
#include <cassert>
#include <cstdlib>

#include "ecotraj/dynamics/robot_loader.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes = ecotraj::fuzz::Bytes(data, size);
  const size_t nul = bytes.find('\0');
  const std::string urdf = bytes.substr(0, nul);
  const std::string actuators = nul == std::string::npos ? "" : bytes.substr(nul + 1);
  ecotraj::fuzz::RefusalsAreExpected([&] {
    const ecotraj::dynamics::Robot robot = ecotraj::dynamics::LoadRobotFromStrings(urdf, actuators);
    std::string why;
    if (!robot.model.IsValid(&why) || !robot.kdl_chain) std::abort();
  });
  return 0;
}
