// Loading a robot: URDF (kinematics, inertias, limits) + actuator file (motors and friction).
//
// A robot is resolved by name or by path:
//   - a name such as "ur5e" (no '/', no ".urdf") is looked up in the models directory as
//     NAME.urdf + NAME.actuators.json. The directory is $ECOTRAJ_MODELS_DIR if set, else the
//     installed share/ecotraj/models (dynamics/models/ in the source tree; install_paths.h).
//   - a path to a URDF file; the actuator file is the `actuator_path` argument if given, else
//     STEM.actuators.json beside the URDF.
//
// Actuator file (JSON, documented in dynamics/models/README.md):
//   {
//     "format": "ecotraj-actuators", "version": 1,
//     "gravity_m_s2": [0, 0, -9.81],            // optional, root frame
//     "joints": {
//       "<movable joint name>": {
//         "r": 1.0e-3,                           // W/(N m)^2, or the three motor values below
//         "armature_resistance_ohm": 0.3, "torque_constant_nm_per_a": 0.1, "gear_ratio": 100,
//         "viscous_friction_nms": 0.1,           // optional, default 0
//         "coulomb_friction_nm": 0.0,            // optional, default 0
//         "coulomb_smoothing_rad_s": 0.01,       // required when coulomb_friction_nm > 0
//         "rotor_inertia_kgm2": 0.0,             // optional, motor side (reflected by
//                                                //   gear_ratio^2)
//         "effort_limit_nm": 150,                // optional: override the URDF's <limit>
//         "velocity_limit_rad_s": 3.14,          //   (>= 0, 0 = no limit),
//         "position_lower_rad": -6.28,           //   and the position range (finite,
//         "position_upper_rad": 6.28             //   lower <= upper); model.h JointLimits
//       }, ...
//     }
//   }
// Every movable joint must appear exactly once; unknown joints, unknown keys, negative or
// non-finite values are refused. All errors are RobotDescriptionError with a message naming the
// file and the problem.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "ecotraj/dynamics/model.h"
#include "ecotraj/dynamics/urdf_chain.h"

namespace KDL {
class Chain;
}  // namespace KDL

namespace ecotraj::dynamics {

struct Robot {
  std::string name;           ///< the URDF's robot name
  std::string urdf_path;      ///< "" when loaded from strings
  std::string actuator_path;  ///< "" when loaded from strings
  Model model;                ///< fixed joints merged; what our algorithms use
  /// The same URDF as KDL segments (fixed joints kept): the independent reference the tests and
  /// the verifier use. Opaque here so that KDL stays out of the public headers; include
  /// <kdl/chain.hpp> to use it.
  std::shared_ptr<const KDL::Chain> kdl_chain;
};

/// Loads a robot by name or path (see the file comment). Throws RobotDescriptionError.
Robot LoadRobot(const std::string& name_or_path, const std::string& actuator_path = "");

/// Builds a robot from URDF text and actuator JSON text (for tests and embedding).
Robot LoadRobotFromStrings(const std::string& urdf_xml, const std::string& actuator_json);

/// The models directory (see the file comment) and the names of the robots in it.
std::string ModelsDirectory();
std::vector<std::string> ShippedRobotNames();

/// Builds the Model of a parsed chain (merging fixed joints) with default actuators.
Model BuildModel(const UrdfChain& chain);

/// Applies an actuator file's contents to `model`. `source` names it in error messages.
void ApplyActuatorJson(const std::string& json_text, const std::string& source, Model* model);

}  // namespace ecotraj::dynamics
