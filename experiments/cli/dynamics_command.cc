// ecotraj dynamics: inverse dynamics, mass matrix and electrical power at one state.
#include <CLI/CLI.hpp>
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <ostream>

#include "ecotraj/dynamics/power.h"
#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/experiments/cli/commands.h"
#include "ecotraj/experiments/cli/parse.h"

namespace ecotraj::cli {
namespace {

std::vector<double> ToStd(const Eigen::VectorXd& x) { return {x.data(), x.data() + x.size()}; }

class DynamicsCommand : public Command {
 public:
  explicit DynamicsCommand(CLI::App& root)
      : Command(root, "dynamics",
                "Inverse dynamics, mass matrix and electrical power at one state (radians, "
                "seconds, N m, W)") {
    robot_.Add(app_);
    app_->add_option("--q", q_, "joint positions, comma-separated (rad)")->required();
    app_->add_option("--v", v_, "joint velocities (rad/s), default 0");
    app_->add_option("--a", a_, "joint accelerations (rad/s^2), default 0");
    app_->add_flag("--json", json_, "print JSON");
  }

  int Run(std::ostream& out, std::ostream&) const override {
    using namespace ecotraj::dynamics;
    const Robot robot = robot_.Load();
    const Model& model = robot.model;
    const int n = model.nv();
    const Eigen::VectorXd q = ParseVector(q_, "--q");
    const Eigen::VectorXd v = v_.empty() ? Eigen::VectorXd::Zero(n) : ParseVector(v_, "--v");
    const Eigen::VectorXd a = a_.empty() ? Eigen::VectorXd::Zero(n) : ParseVector(a_, "--a");
    CheckSize(q, n, "--q", robot.name);
    CheckSize(v, n, "--v", robot.name);
    CheckSize(a, n, "--a", robot.name);

    Data data(model);
    Rnea(model, data, q, v, a);
    const Eigen::VectorXd tau = data.tau;
    const Eigen::MatrixXd mass = ComputeMassMatrix(model, data, q);
    const Power power = ElectricalPower<double>(model, v, tau);
    if (!tau.allFinite() || !mass.allFinite() || !std::isfinite(power.total())) {
      throw InputError(
          "the dynamics at this state are not finite (overflow): check the magnitudes of --q, "
          "--v and --a");
    }

    if (json_) {
      nlohmann::ordered_json j;
      j["robot"] = robot.name;
      j["joint_names"] = model.joint_names;
      j["tau_rigid_body"] = ToStd(data.tau_rigid_body);
      j["tau_friction"] = ToStd(data.tau_friction);
      j["tau"] = ToStd(tau);
      nlohmann::ordered_json rows = nlohmann::ordered_json::array();
      for (int r = 0; r < n; ++r) rows.push_back(ToStd(mass.row(r).transpose()));
      j["mass_matrix"] = rows;
      j["power_w"] = power.total();
      j["joule_power_w"] = power.joule;
      j["mechanical_power_w"] = power.mechanical;
      out << j.dump(2) << "\n";
      return 0;
    }
    out << "robot " << robot.name << " (" << n << " joints)\n";
    out << std::left << std::setw(24) << "joint" << std::right << std::setw(16) << "tau_rigid_body"
        << std::setw(16) << "tau_friction" << std::setw(16) << "tau"
        << "   [N m]\n";
    out << std::setprecision(9);
    for (int i = 0; i < n; ++i) {
      out << std::left << std::setw(24) << model.joint_names[i] << std::right << std::setw(16)
          << data.tau_rigid_body(i) << std::setw(16) << data.tau_friction(i) << std::setw(16)
          << tau(i) << "\n";
    }
    out << "mass matrix [kg m^2]:\n" << mass << "\n";
    out << "electrical power for u = tau: " << power.total() << " W (joule " << power.joule
        << " W, mechanical " << power.mechanical << " W)\n";
    return 0;
  }

 private:
  RobotOptions robot_;
  std::string q_, v_, a_;
  bool json_ = false;
};

}  // namespace

std::unique_ptr<Command> AddDynamicsCommand(CLI::App& root) {
  return std::make_unique<DynamicsCommand>(root);
}

}  // namespace ecotraj::cli
