// ecotraj plan: the learned real-time planner for one task, optionally refined by the oracle.
#include <CLI/CLI.hpp>
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>

#include "ecotraj/dynamics/base/atomic_file.h"
#include "ecotraj/dynamics/base/format.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/experiments/cli/commands.h"
#include "ecotraj/experiments/cli/limits_json.h"
#include "ecotraj/experiments/cli/parse.h"
#include "ecotraj/experiments/cli/trajectory_csv.h"
#include "ecotraj/learning/planner/candidate_trajectory.h"
#include "ecotraj/learning/planner/model_loading.h"
#include "ecotraj/learning/planner/plan_limits.h"
#include "ecotraj/learning/planner/refine.h"
#include "ecotraj/ocp/energy.h"
#include "ecotraj/ocp/task.h"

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
    app_->add_option("--limits", limits_,
                     "check the returned trajectory against the robot's torque, velocity and "
                     "position limits, and hold them in --refine (on), or not (off)")
        ->check(CLI::IsMember({"on", "off"}))
        ->capture_default_str();
    app_->add_option("--out", out_csv_, "write the trajectory as CSV (columns of ecotraj solve)");
    app_->add_flag("--json", json_, "print JSON");
  }

  int Run(std::ostream& out, std::ostream& err) const override {
    // The budget is checked before anything is loaded or planned.
    const learning::RefineOptions budget =
        refine_.empty() ? learning::RefineOptions{} : ParseBudget(refine_, "--refine");
    const learning::AnyModel model = learning::LoadAnyModel(model_);
    const dynamics::Robot robot = robot_.Load(model.robot());
    const ocp::Task task = task_.Parse();
    const bool tf_valid = std::isfinite(task.tf) && task.tf > 0.0;
    // The output's samples (tf * rate + 1) are bounded as solve's --out rows, before planning;
    // an invalid tf is the planner's to refuse.
    CsvRows(tf_valid ? task.tf : 0.0, rate_hz_, "--rate");
    learning::PlannerOptions options = options_;
    options.output_rate_hz = rate_hz_;
    options.max_duration_s = tf_valid ? task.tf : 1.0;
    const learning::Planner planner = learning::MakePlanner(robot.model, model, options);
    // A robot of another name or joint count was refused by MakePlanner; one with the same name
    // and joints but other files than the training data's (e.g. other masses) is planned for,
    // with a warning; --json says so.
    std::string differs;
    const std::optional<bool> matches = learning::RobotMatchesModel(model, robot, &differs);
    if (matches == false) {
      err << "warning: the robot " << robot.name
          << " is not the one the model was trained for: " << differs
          << "; the plan may be far from optimal\n";
    }
    learning::PlannerWorkspace ws(planner);
    const learning::PlanStatus status = planner.Plan(task, &ws);
    if (status == learning::PlanStatus::kInvalidTask) {
      throw InputError(planner.DescribeInvalidTask(task));
    }
    if (const std::string w = ocp::ShorterGoalWarning(robot.model, task); !w.empty())
      err << w << "\n";
    if (status != learning::PlanStatus::kOk) {
      err << "error: planning failed: " << learning::ToString(status) << "\n";
      return 3;
    }
    const bool limits = limits_ == "on" && ocp::HasLimits(robot.model);
    if (limits) learning::CheckPlanLimits(planner, &ws);
    const learning::PlanResult& r = ws.result;
    const bool plan_violates = r.status == learning::PlanStatus::kLimitsViolated;
    std::unique_ptr<ocp::Trajectory> best = learning::CandidateTrajectory(planner, &ws, r.returned);

    double energy = r.energy_j, prior = r.prior_energy_j;
    nlohmann::ordered_json refine_json;
    ocp::LimitsReport refine_limits;
    std::shared_ptr<ocp::Trajectory> refined;
    if (!refine_.empty()) {
      learning::RefineOptions ro = budget;
      ro.oracle.verify = false;
      ro.oracle.limits = limits;
      const ocp::OracleSolution s = learning::Refine(robot, planner, &ws, ro);
      // Both on the adaptive evaluator (ocp/energy.h), so they compare exactly. With limits on,
      // the refined trajectory is used only when it holds them, and then always when the plan
      // does not (the repair).
      const double candidate = ocp::EvaluateEnergy(robot.model, *best).energy_j;
      const bool usable =
          s.status != ocp::SolveStatus::kFailed && s.trajectory && (!limits || s.limits.feasible);
      const bool better = usable && (plan_violates || s.energy.energy_j < candidate);
      refine_json = {{"budget", refine_},
                     {"status", ocp::ToString(s.status)},
                     {"iterations", s.iterations},
                     {"solve_time_s", s.solve_time_s},
                     {"candidate_energy_j", candidate},
                     {"refined_energy_j", s.energy.energy_j},
                     {"used", better}};
      if (s.limits.checked) refine_json["limits"] = LimitsJson(s.limits);
      refine_limits = s.limits;
      prior = s.prior_energy.energy_j;
      energy = better ? s.energy.energy_j : candidate;
      if (better) refined = s.trajectory;
    }
    const ocp::Trajectory& returned = refined ? *refined : *best;
    const double saving = (prior - energy) / std::abs(prior);
    // The limits of what is returned: the plan's, or the refined solution's; a plan that
    // exceeds them and is not repaired is status "limits_violated".
    const ocp::LimitsReport& returned_limits = refined ? refine_limits : r.limits;
    const bool violated = limits && !returned_limits.feasible;
    const char* plan_status = violated ? "limits_violated" : "ok";
    if (!out_csv_.empty()) {
      const std::string note =
          violated ? "limits exceeded: " + LimitsLine(returned_limits) : std::string();
      WriteFileAtomically(out_csv_, TrajectoryCsv(robot.model, returned, rate_hz_, note));
    }
    if (json_) {
      nlohmann::ordered_json j;
      j["robot"] = robot.name;
      j["status"] = plan_status;
      j["model"] = model.kind;
      // null when unknown (the model file records no robot files, or a robot without files).
      j["robot_matches_model"] = matches ? nlohmann::ordered_json(*matches) : nullptr;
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
      if (limits) j["limits"] = LimitsJson(returned_limits);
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
      if (limits) out << "  limits: " << LimitsLine(returned_limits) << "\n";
      if (!out_csv_.empty()) out << "  trajectory written to " << out_csv_ << "\n";
    }
    if (violated) {
      err << "error: the plan exceeds the robot's limits (" << plan_status
          << "): " << LimitsLine(returned_limits)
          << (refine_.empty() ? "; --refine may repair it" : "; --refine did not repair it")
          << "\n";
      return 3;
    }
    return 0;
  }

 private:
  RobotOptions robot_;
  TaskOptions task_;
  std::string model_, refine_, out_csv_;
  std::string limits_ = "on";
  double rate_hz_ = 100.0;
  learning::PlannerOptions options_;
  bool json_ = false;
};

}  // namespace

std::unique_ptr<Command> AddPlanCommand(CLI::App& root) {
  return std::make_unique<PlanCommand>(root);
}

}  // namespace ecotraj::cli
