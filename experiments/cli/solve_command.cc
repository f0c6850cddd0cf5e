// ecotraj solve: the minimum-energy oracle for one task, verified by simulation.
#include <CLI/CLI.hpp>
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

#include "ecotraj/dynamics/base/atomic_file.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/experiments/cli/commands.h"
#include "ecotraj/experiments/cli/limits_json.h"
#include "ecotraj/experiments/cli/parse.h"
#include "ecotraj/experiments/cli/trajectory_csv.h"
#include "ecotraj/ocp/ipopt/ipopt_oracle.h"
#include "ecotraj/ocp/min_energy_problem.h"
#include "ecotraj/ocp/task.h"
#include "ecotraj/ocp/verifier.h"

namespace ecotraj::cli {
namespace {

class SolveCommand : public Command {
 public:
  explicit SolveCommand(CLI::App& root)
      : Command(root, "solve",
                "Minimum-energy trajectory for one task (the oracle), verified by simulation") {
    robot_.Add(app_);
    task_.Add(app_);
    app_->add_option("--solver", solver_,
                     "ceres: the oracle (B-spline least squares); ipopt: its IPOPT peer, a "
                     "direct collocation (ocp/ipopt/ipopt_oracle.h)")
        ->check(CLI::IsMember({"ceres", "ipopt"}))
        ->capture_default_str();
    app_->add_option("--ipopt-intervals", ipopt_.intervals,
                     "--solver ipopt: collocation intervals N")
        ->capture_default_str();
    app_->add_option("--ipopt-hessian", ipopt_hessian_,
                     "--solver ipopt: exact (differenced constraint part) or limited-memory")
        ->check(CLI::IsMember({"exact", "limited-memory"}))
        ->capture_default_str();
    app_->add_option("--segments", options_.segments, "B-spline segments (resolution)")
        ->capture_default_str();
    app_->add_option("--degree", options_.degree, "B-spline degree")->capture_default_str();
    app_->add_option("--knot-grading", options_.knot_grading,
                     "in [0, 1): shrink the end segments by 1 - grading")
        ->capture_default_str();
    app_->add_option("--max-iterations", options_.max_iterations, "solver iteration budget")
        ->capture_default_str();
    app_->add_option("--limits", limits_,
                     "hold the robot's torque, velocity and position limits (on) or ignore "
                     "them (off)")
        ->check(CLI::IsMember({"on", "off"}))
        ->capture_default_str();
    app_->add_option("--rate", rate_hz_, "sample rate of --out (Hz)")->capture_default_str();
    app_->add_option("--out", out_csv_, "write the trajectory as CSV");
    app_->add_flag("--json", json_, "print JSON");
  }

  int Run(std::ostream& out, std::ostream& err) const override {
    const dynamics::Robot robot = robot_.Load();
    const ocp::Task task = task_.Parse();
    std::string why;
    if (!ocp::CheckTask(robot.model, task, &why)) throw InputError(why);
    ocp::OracleOptions options = options_;
    options.limits = limits_ == "on";
    if (!options.IsValid(&why)) throw InputError(why);
    const bool ipopt = solver_ == "ipopt";
    ocp::IpoptOptions ipopt_options = ipopt_;
    ipopt_options.limits = options.limits;
    ipopt_options.max_iterations = options.max_iterations;
    ipopt_options.hessian = ipopt_hessian_ == "exact" ? ocp::IpoptOptions::Hessian::kExact
                                                      : ocp::IpoptOptions::Hessian::kLimitedMemory;
    if (ipopt) {
      if (!ocp::IpoptAvailable()) {
        throw InputError(
            "--solver ipopt: this ecotraj was built without IPOPT (configure with "
            "coinor-libipopt-dev installed and -DECOTRAJ_IPOPT=ON)");
      }
      if (!ipopt_options.IsValid(&why)) throw InputError(why);
    }
    if (!out_csv_.empty()) CsvRows(task.tf, rate_hz_, "--rate");  // before solving
    if (const std::string w = ocp::ShorterGoalWarning(robot.model, task); !w.empty())
      err << w << "\n";

    const ocp::OracleSolution s = ipopt ? ocp::IpoptOracle(robot, ipopt_options).Solve(task)
                                        : ocp::MinEnergyOracle(robot, options).Solve(task);
    const ocp::Verification& ver = s.verification;
    if (!out_csv_.empty()) {
      const std::string note = !s.converged() ? std::string("not an optimum: ") +
                                                    ocp::ToString(s.status) + ": " + s.message
                               : !ver.passed ? "verification failed: " + ver.failure
                                             : "";
      WriteFileAtomically(out_csv_, TrajectoryCsv(robot.model, *s.trajectory, rate_hz_, note));
    }
    if (json_) {
      nlohmann::ordered_json j;
      j["robot"] = robot.name;
      j["solver"] = solver_;
      j["energy_j"] = s.energy.energy_j;
      j["prior_energy_j"] = s.prior_energy.energy_j;
      j["saving"] = s.saving();
      j["converged"] = s.converged();
      j["status"] = ocp::ToString(s.status);
      j["message"] = s.message;
      j["iterations"] = s.iterations;
      j["solve_time_s"] = s.solve_time_s;
      j["energy_parts_j"] = {{"joule", s.energy.joule_j},
                             {"mechanical", s.energy.mechanical_j},
                             {"friction", s.energy.friction_j}};
      if (ipopt) {
        j["resolution"] = {{"intervals", ipopt_options.intervals},
                           {"grading", ipopt_options.grading},
                           {"hessian", ocp::ToString(ipopt_options.hessian)},
                           {"ipopt", ocp::IpoptVersion()}};
      } else {
        j["resolution"] = {{"degree", options_.degree},
                           {"segments", options_.segments},
                           {"knot_grading", options_.knot_grading}};
      }
      j["verification"] = {{"passed", ver.passed},
                           {"windows", ver.windows},
                           {"window_position_error", ver.window_position_error},
                           {"window_velocity_error", ver.window_velocity_error},
                           {"windowed_energy_j", ver.windowed_energy_j},
                           {"integrated", ver.integrated},
                           {"terminal_position_error", ver.terminal_position_error},
                           {"terminal_velocity_error", ver.terminal_velocity_error},
                           {"max_deviation", ver.max_deviation},
                           {"energy_j", ver.energy_j}};
      if (!ver.passed) j["verification"]["failure"] = ver.failure;
      if (!ver.integrated) j["verification"]["message"] = ver.message;
      if (s.limits.checked) j["limits"] = LimitsJson(s.limits);
      out << j.dump(2) << "\n";
    } else {
      out << std::setprecision(6);
      out << robot.name << (ipopt ? " (IPOPT)" : "") << ": " << ocp::ToString(s.status) << " after "
          << s.iterations << " iterations in " << s.solve_time_s * 1e3 << " ms\n"
          << "  energy " << s.energy.energy_j << " J, cubic prior " << s.prior_energy.energy_j
          << " J, saving " << 100.0 * s.saving() << " %\n"
          << "  verification " << (ver.passed ? "passed" : "FAILED") << " (" << ver.windows
          << (ver.windows == 1 ? " window" : " windows") << "): end error "
          << ver.window_position_error << " rad, " << ver.window_velocity_error
          << " rad/s, simulated energy " << ver.windowed_energy_j << " J\n"
          << "  open-loop replay: terminal position error " << ver.terminal_position_error
          << " rad, velocity error " << ver.terminal_velocity_error << " rad/s, max deviation "
          << ver.max_deviation << " rad, simulated energy " << ver.energy_j << " J\n";
      if (s.limits.checked) out << "  limits: " << LimitsLine(s.limits) << "\n";
      if (!s.converged()) out << "  NOT an optimum: " << s.message << "\n";
      if (!out_csv_.empty()) out << "  trajectory written to " << out_csv_ << "\n";
    }
    if (!s.converged()) {
      err << "error: not an optimum (" << ocp::ToString(s.status) << "): " << s.message << "\n";
      return 3;
    }
    if (!ver.passed) {
      err << "error: verification failed: " << ver.failure << "\n";
      return 3;
    }
    return 0;
  }

 private:
  RobotOptions robot_;
  TaskOptions task_;
  std::string out_csv_;
  double rate_hz_ = 100.0;
  ocp::OracleOptions options_;
  std::string solver_ = "ceres";
  ocp::IpoptOptions ipopt_;
  std::string ipopt_hessian_ = "exact";
  std::string limits_ = "on";
  bool json_ = false;
};

}  // namespace

std::unique_ptr<Command> AddSolveCommand(CLI::App& root) {
  return std::make_unique<SolveCommand>(root);
}

}  // namespace ecotraj::cli
