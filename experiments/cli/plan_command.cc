// ecotraj plan: the learned real-time planner for one task, optionally refined by the oracle.
#include <CLI/CLI.hpp>
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <ostream>

#include "ecotraj/dynamics/base/atomic_file.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/experiments/cli/commands.h"
#include "ecotraj/experiments/cli/parse.h"
#include "ecotraj/experiments/cli/trajectory_csv.h"
#include "ecotraj/learning/planner/candidate_trajectory.h"
#include "ecotraj/learning/planner/model_loading.h"
#include "ecotraj/learning/planner/refine.h"
#include "ecotraj/ocp/energy.h"

namespace ecotraj::cli {
namespace {

class PlanCommand : public Command {
 public:
  explicit PlanCommand(CLI::App& root)
      : Command(root, "plan", "Near-minimum-energy trajectory from a learned model") {
    app_->add_option("--model", model_, "model file (ecotraj train)")->required();
    robot_.AddOptional(app_, "robot name or URDF (default: the model's robot)");
    task_.Add(app_);
    app_->add_option("--rate", rate_hz_, "output sample rate (Hz)")->capture_default_str();
    app_->add_option("--samples", options_.samples, "GP posterior samples")->capture_default_str();
    app_->add_option("--seed", options_.seed, "seed of the GP samples")->capture_default_str();
    app_->add_option("--score-intervals", options_.score_intervals,
                     "Gauss intervals (8 nodes each) of the energy score")
        ->capture_default_str();
    app_->add_option("--polish-iterations", options_.polish_iterations,
                     "Gauss-Newton steps over the candidates' span (0: the best candidate, as "
                     "the paper)")
        ->capture_default_str();
    app_->add_option("--polish-basis", options_.polish_basis,
                     "extra polish directions per joint, s(xi) P_k(2 xi - 1), k < N")
        ->capture_default_str();
    app_->add_option("--polish-candidates", options_.polish_candidates,
                     "use the other candidates as polish directions (true/false)")
        ->capture_default_str();
    app_->add_option("--refine", refine_,
                     "warm-start the oracle from the best candidate with this budget: "
                     "20it, 5ms or 0.01s");
    app_->add_option("--out", out_csv_, "write the trajectory as CSV (columns of ecotraj solve)");
    app_->add_flag("--json", json_, "print JSON");
  }

  int Run(std::ostream& out, std::ostream& err) const override {
    const learning::AnyModel model = learning::LoadAnyModel(model_);
    const dynamics::Robot robot = robot_.Load(model.robot());
    if (!(rate_hz_ > 0.0) || !std::isfinite(rate_hz_)) throw InputError("--rate must be > 0");
    const ocp::Task task = task_.Parse();
    learning::PlannerOptions options = options_;
    options.output_rate_hz = rate_hz_;
    options.max_duration_s = std::isfinite(task.tf) && task.tf > 0.0 ? std::max(task.tf, 1.0) : 1.0;
    const learning::Planner planner = learning::MakePlanner(robot.model, model, options);
    learning::PlannerWorkspace ws(planner);
    const learning::PlanStatus status = planner.Plan(task, &ws);
    if (status == learning::PlanStatus::kInvalidTask) {
      throw InputError(planner.DescribeInvalidTask(task));
    }
    if (status != learning::PlanStatus::kOk) {
      err << "error: planning failed: " << learning::ToString(status) << "\n";
      return 3;
    }
    const learning::PlanResult& r = ws.result;
    std::unique_ptr<ocp::Trajectory> best = learning::CandidateTrajectory(planner, &ws, r.returned);

    double energy = r.energy_j, prior = r.prior_energy_j;
    nlohmann::ordered_json refine_json;
    std::shared_ptr<ocp::Trajectory> refined;
    if (!refine_.empty()) {
      learning::RefineOptions ro = ParseBudget(refine_, "--refine");
      ro.oracle.verify = false;
      const ocp::OracleSolution s = learning::Refine(robot, planner, &ws, ro);
      // Both on the adaptive evaluator (ocp/energy.h), so they compare exactly.
      const double candidate = ocp::EvaluateEnergy(robot.model, *best).energy_j;
      const bool better =
          s.status != ocp::SolveStatus::kFailed && s.trajectory && s.energy.energy_j < candidate;
      refine_json = {{"budget", refine_},
                     {"status", ocp::ToString(s.status)},
                     {"iterations", s.iterations},
                     {"solve_time_s", s.solve_time_s},
                     {"candidate_energy_j", candidate},
                     {"refined_energy_j", s.energy.energy_j},
                     {"used", better}};
      prior = s.prior_energy.energy_j;
      energy = better ? s.energy.energy_j : candidate;
      if (better) refined = s.trajectory;
    }
    const ocp::Trajectory& returned = refined ? *refined : *best;
    const double saving = (prior - energy) / std::abs(prior);
    if (!out_csv_.empty()) {
      WriteFileAtomically(out_csv_, TrajectoryCsv(robot.model, returned, rate_hz_));
    }
    if (json_) {
      nlohmann::ordered_json j;
      j["robot"] = robot.name;
      j["model"] = model.kind;
      j["target"] = learning::TargetKindName(model.target());
      j["energy_j"] = energy;
      j["prior_energy_j"] = prior;
      j["saving"] = saving;
      j["uncertainty"] = r.uncertainty;
      j["plan_time_s"] = r.plan_time_s;
      j["best"] = planner.ReturnedName(r);
      j["candidate_energy_j"] = r.candidate_energy_j;
      nlohmann::ordered_json candidates = nlohmann::ordered_json::array();
      for (int c = 0; c < planner.num_candidates(); ++c) {
        candidates.push_back({{"name", planner.CandidateName(c)}, {"energy_j", r.energies(c)}});
      }
      j["candidates"] = candidates;
      j["boundary_error"] = r.boundary_error;
      if (!refine_.empty()) j["refine"] = refine_json;
      out << j.dump(2) << "\n";
    } else {
      out << std::setprecision(6);
      out << robot.name << " (" << model.kind << ", " << learning::TargetKindName(model.target())
          << "): planned in " << r.plan_time_s * 1e3 << " ms, best of " << planner.num_candidates()
          << " candidates: " << planner.ReturnedName(r) << "\n"
          << "  energy " << energy << " J, cubic prior " << prior << " J, saving " << 100.0 * saving
          << " %\n"
          << "  uncertainty " << r.uncertainty << " rad (RMS std), boundary error "
          << r.boundary_error << "\n";
      if (!refine_.empty()) {
        out << "  refine (" << refine_ << "): " << refine_json["status"].get<std::string>()
            << " after " << refine_json["iterations"].get<int>() << " iterations, "
            << (refined ? "used" : "not better than the candidate") << "\n";
      }
      if (!out_csv_.empty()) out << "  trajectory written to " << out_csv_ << "\n";
    }
    return 0;
  }

 private:
  RobotOptions robot_;
  TaskOptions task_;
  std::string model_, refine_, out_csv_;
  double rate_hz_ = 100.0;
  learning::PlannerOptions options_;
  bool json_ = false;
};

}  // namespace

std::unique_ptr<Command> AddPlanCommand(CLI::App& root) {
  return std::make_unique<PlanCommand>(root);
}

}  // namespace ecotraj::cli
