// ecotraj plan: the learned real-time planner for one task, optionally refined by the oracle, or
// for a file of tasks on several threads (--tasks, plan_batch.h).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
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
#include "ecotraj/experiments/cli/plan_batch.h"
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
      : Command(root, "plan",
                "Near-minimum-energy trajectory from a learned model, for one task or a file "
                "of them (--tasks)") {
    app_->add_option("--model", model_, "model file (ecotraj train)")->required();
    robot_.AddOptional(app_, "robot name or URDF (default: the model's robot)");
    task_.Add(app_);
    // Either one task (--q0, --qf, --tf) or a file of them (--tasks): checked in Run.
    for (const char* name : {"--q0", "--qf", "--tf"}) app_->get_option(name)->required(false);
    app_->add_option("--rate", rate_hz_, "output sample rate (Hz)")->capture_default_str();
    app_->add_option("--samples", options_.samples, "GP posterior samples")->capture_default_str();
    app_->add_option("--seed", options_.seed, "seed of the GP samples")->capture_default_str();
    app_->add_option("--score-intervals", options_.score_intervals,
                     "Gauss intervals (8 nodes each) of the energy score")
        ->capture_default_str();
    app_->add_option("--polish-iterations", options_.polish_iterations,
                     "Gauss-Newton steps of the polish on the energy score (0: the best "
                     "candidate, as the paper)")
        ->capture_default_str();
    app_->add_option("--polish-intervals", options_.polish_intervals,
                     "Gauss intervals of the rule the polish works on (0: the score's)")
        ->capture_default_str();
    app_->add_option("--polish-basis", options_.polish_basis,
                     "extra polish directions per joint, s(xi) P_k(2 xi - 1), k < N")
        ->capture_default_str();
    app_->add_option("--polish-relinearize", options_.polish_relinearize,
                     "form the polish's Gauss-Newton model anew at every step (true), or only "
                     "at the first, the later steps chord steps (false)")
        ->capture_default_str();
    app_->add_option("--polish-candidates", options_.polish_candidates,
                     "use the other candidates as polish directions (true/false)")
        ->capture_default_str();
    app_->add_flag("--float32,!--float64", options_.float32,
                   "NN ensembles: the network layers in single precision (the default; the "
                   "score, the polish and the boundary conditions stay double), or in double");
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
    app_->add_option("--tasks", tasks_,
                     "plan every task of this CSV file instead of --q0/--qf/--tf: a header "
                     "q0_1,...,q0_n,qf_1,...,qf_n,tf (n joints; rad, s), then one task per line; "
                     "writes one JSON line per task to --out-dir/plans.jsonl");
    app_->add_option("--out-dir", out_dir_, "with --tasks: the output folder");
    app_->add_option("--threads", threads_,
                     "with --tasks: planning threads, one workspace each (the output does not "
                     "depend on it)")
        ->capture_default_str();
    app_->add_flag("--trajectories", trajectories_,
                   "with --tasks: also write each task's trajectory to --out-dir/traj_NNNNNN.csv "
                   "(the CSV of --out)");
  }

  int Run(std::ostream& out, std::ostream& err) const override {
    if (!tasks_.empty()) return RunBatch(out, err);
    for (const char* name : {"--out-dir", "--threads", "--trajectories"}) {
      if (app_->count(name) > 0) {
        err << "error: " << name << " is an option of --tasks (a file of tasks)\n";
        return 2;
      }
    }
    for (const char* name : {"--q0", "--qf", "--tf"}) {
      if (app_->count(name) == 0) {
        err << "error: " << name << " is required (or --tasks, a file of tasks)\n";
        return 2;
      }
    }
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
      j["model"] = model.kind;
      // null when unknown (the model file records no robot files, or a robot without files).
      j["robot_matches_model"] = matches ? nlohmann::ordered_json(*matches) : nullptr;
      j["target"] = learning::TargetKindName(model.target());
      j.update(PlanJson(planner, r,
                        {plan_status, energy, prior, limits ? &returned_limits : nullptr}, true));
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

  // ecotraj plan --tasks FILE --out-dir D (plan_batch.h).
  int RunBatch(std::ostream& out, std::ostream& err) const {
    for (const char* name : {"--q0", "--qf", "--tf", "--out"}) {
      if (app_->count(name) > 0) {
        err << "error: --tasks plans the tasks of a file; it does not take " << name
            << " (give either --tasks or --q0, --qf, --tf)\n";
        return 2;
      }
    }
    if (out_dir_.empty()) {
      err << "error: --tasks needs --out-dir (the folder of plans.jsonl)\n";
      return 2;
    }
    if (!refine_.empty()) {
      throw InputError(
          "--refine is not available with --tasks (a solver-time budget would make the output "
          "depend on the machine); refine a task of interest with plan --q0 --qf --tf --refine");
    }
    // Each thread has a workspace, whose output buffers hold the longest task's samples.
    if (threads_ < 1 || threads_ > kMaxThreads) {
      throw InputError("--threads must be in [1, " + std::to_string(kMaxThreads) + "]");
    }
    CsvRows(0.0, rate_hz_, "--rate");  // a finite rate > 0
    const auto start = std::chrono::steady_clock::now();
    const learning::AnyModel model = learning::LoadAnyModel(model_);
    const dynamics::Robot robot = robot_.Load(model.robot());
    learning::PlannerOptions options = options_;
    options.output_rate_hz = rate_hz_;
    options.max_duration_s = 1.0;
    // A robot the model is not for, or bad planner options, are refused before the tasks file
    // is read (its header is the robot's).
    learning::MakePlanner(robot.model, model, options);
    const std::vector<ocp::Task> tasks = ReadTasksFile(tasks_, robot.model.nv());
    // The output capacity: the longest valid task, as far as the output's samples are bounded
    // (solve's --out rows); a longer task is the planner's to refuse (invalid_task).
    double longest = 0.0;
    for (const ocp::Task& t : tasks) {
      if (std::isfinite(t.tf) && t.tf > 0.0) longest = std::max(longest, t.tf);
    }
    options.max_duration_s = longest > 0.0 ? std::min(longest, (kMaxCsvRows - 2) / rate_hz_) : 1.0;
    const learning::Planner planner = learning::MakePlanner(robot.model, model, options);
    std::string differs;
    const std::optional<bool> matches = learning::RobotMatchesModel(model, robot, &differs);
    if (matches == false) {
      err << "warning: the robot " << robot.name
          << " is not the one the model was trained for: " << differs
          << "; the plans may be far from optimal\n";
    }
    CheckBatchOutput(out_dir_, static_cast<int>(tasks.size()), trajectories_);
    const std::string plans_path = out_dir_ + "/plans.jsonl";
    CheckWritable(plans_path);
    const double load_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    BatchOptions batch;
    batch.threads = threads_;
    batch.limits = limits_ == "on";
    batch.rate_hz = rate_hz_;
    if (trajectories_) batch.trajectory_dir = out_dir_;
    BatchResult r = PlanTasks(planner, robot, tasks, batch);
    const auto write_start = std::chrono::steady_clock::now();
    size_t bytes = 0;
    for (const std::string& line : r.lines) bytes += line.size() + 1;
    std::string content;
    content.reserve(bytes);
    for (std::string& line : r.lines) {
      content += line;
      content += '\n';
      std::string().swap(line);
    }
    WriteFileAtomically(plans_path, content);
    const double write_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - write_start).count();

    const long n = static_cast<long>(tasks.size());
    const int threads = std::max(1, std::min<int>(threads_, static_cast<int>(n)));
    const double rate = n / r.wall_time_s;
    const long not_ok = n - r.counts[0];
    if (r.long_way_round > 0) {
      err << "warning: " << r.long_way_round
          << (r.long_way_round == 1 ? " task has" : " tasks have")
          << " a goal the long way round, planned as given (" << r.first_long_way_round << ")\n";
    }
    const int planned = static_cast<int>(r.counts[0] + r.counts[1]);
    const auto per_plan_us = [&](double s) { return planned > 0 ? 1e6 * s / planned : 0.0; };
    if (json_) {
      nlohmann::ordered_json j;
      j["robot"] = robot.name;
      j["model"] = model.kind;
      j["robot_matches_model"] = matches ? nlohmann::ordered_json(*matches) : nullptr;
      j["target"] = learning::TargetKindName(model.target());
      j["tasks"] = n;
      nlohmann::ordered_json counts;
      for (size_t s = 0; s < kBatchStatuses.size(); ++s) counts[kBatchStatuses[s]] = r.counts[s];
      j["status_counts"] = counts;
      j["threads"] = threads;
      j["load_time_s"] = load_s;
      j["planning_time_s"] = r.wall_time_s;
      j["plans_per_s"] = rate;
      j["plans_per_s_per_thread"] = rate / threads;
      j["planning_cpu_time_s"] = r.cpu_time_s;
      j["plans_per_cpu_s"] = n / r.cpu_time_s;
      j["plan_us"] = per_plan_us(r.plan_time_s);
      j["limits_us"] = per_plan_us(r.limits_time_s);
      j["trajectory_us"] = per_plan_us(r.trajectory_time_s);
      j["write_time_s"] = write_s;
      j["plans"] = plans_path;
      out << j.dump(2) << "\n";
    } else {
      out << std::setprecision(4);
      out << robot.name << " (" << model.kind << ", " << learning::TargetKindName(model.target())
          << "): " << n << " tasks from " << tasks_ << " on " << threads
          << (threads == 1 ? " thread" : " threads") << "\n  ";
      for (size_t s = 0; s < kBatchStatuses.size(); ++s) {
        out << (s ? ", " : "") << kBatchStatuses[s] << " " << r.counts[s];
      }
      out << "\n  loading (model, robot, tasks, output check) " << load_s << " s\n"
          << "  planning " << r.wall_time_s << " s: " << rate << " plans/s, " << rate / threads
          << " plans/s per thread" << (trajectories_ ? " (with the trajectory files)" : "")
          << "\n  planning CPU time " << r.cpu_time_s << " s (all threads): " << n / r.cpu_time_s
          << " plans per CPU second"
          << "\n  per planned task (wall time in its thread): plan " << per_plan_us(r.plan_time_s)
          << " us, limit check " << per_plan_us(r.limits_time_s) << " us";
      if (trajectories_) out << ", trajectory file " << per_plan_us(r.trajectory_time_s) << " us";
      out << "\n  written to " << plans_path << " in " << write_s << " s"
          << (trajectories_ ? " (and a traj_NNNNNN.csv per planned task)" : "") << "\n";
    }
    if (not_ok > 0) {
      err << "error: " << not_ok << " of " << n << (n == 1 ? " task" : " tasks")
          << (not_ok == 1 ? " is" : " are") << " not ok (their status in " << plans_path << ")\n";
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
  std::string tasks_, out_dir_;
  static constexpr int kMaxThreads = 256;
  int threads_ = 1;
  bool trajectories_ = false;
};

}  // namespace

std::unique_ptr<Command> AddPlanCommand(CLI::App& root) {
  return std::make_unique<PlanCommand>(root);
}

}  // namespace ecotraj::cli
