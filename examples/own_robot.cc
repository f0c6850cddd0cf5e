// Loads a robot of your own from a URDF and an actuator file (the .actuators.json beside it)
// and evaluates its inverse dynamics, mass matrix and electrical power at one state.
//   own_robot [PATH.urdf]   (default: two_link_arm.urdf beside this file)
#include <cstdio>
#include <exception>
#include <string>

#include "ecotraj/dynamics/data.h"
#include "ecotraj/dynamics/power.h"
#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/robot_loader.h"

int main(int argc, char** argv) {
  try {
    const std::string path = argc > 1 ? argv[1] : EXAMPLE_URDF;
    const ecotraj::dynamics::Robot robot = ecotraj::dynamics::LoadRobot(path);
    const ecotraj::dynamics::Model& model = robot.model;
    const int n = model.nv();
    std::printf("%s: %d joints\n", robot.name.c_str(), n);

    ecotraj::dynamics::Data data(model);  // per-thread workspace; the model stays const
    const Eigen::VectorXd q = Eigen::VectorXd::Constant(n, 0.3);
    const Eigen::VectorXd v = Eigen::VectorXd::Constant(n, 0.5);
    const Eigen::VectorXd a = Eigen::VectorXd::Constant(n, 1.0);
    const Eigen::VectorXd tau = ecotraj::dynamics::Rnea<double>(model, data, q, v, a);
    const Eigen::MatrixXd mass = ecotraj::dynamics::ComputeMassMatrix<double>(model, data, q);
    std::printf("tau =");
    for (int i = 0; i < n; ++i) std::printf(" %.4f", tau(i));
    std::printf(" N m\nM(0,0) = %.4f kg m^2\n", mass(0, 0));
    const ecotraj::dynamics::Power p = ecotraj::dynamics::ElectricalPower<double>(model, v, tau);
    std::printf("electrical power %.4f W (Joule %.4f W, mechanical %.4f W)\n", p.total(), p.joule,
                p.mechanical);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
