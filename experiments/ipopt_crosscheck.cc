// The IPOPT peer (ocp/ipopt/ipopt_oracle.h) against the oracle (ocp/min_energy_problem.h) on the
// benchmark's seeded tasks (experiments/common/task_sampler.h, the paper's training ranges, seed
// 42 as oracle_benchmark): per robot, how far the two verified optima agree in energy, and how
// long each takes.
//
// For every task: the oracle (default options), IPOPT from the cubic prior ("cold") and IPOPT
// warm-started from the oracle's solution ("warm"), all with verification and limits on. The
// agreement |E_ipopt - E_oracle| / |E_oracle| is over the tasks where both cold solves are
// converged (verified); every disagreement above 0.1 % is printed with both energies. Times are
// the wall time of the whole Solve call without the CVODES verification (verification runs
// after the timer, as OracleSolution::solve_time_s counts it) and the thread CPU time of the
// whole call.
//
// --out-dir DIR writes DIR/ROBOT_tasks.csv (every task's energies and times) and, for every
// disagreement above 0.1 %, both trajectories (DIR/ROBOT_task_K_ipopt.csv and _oracle.csv: t, q,
// v, a and the inverse-dynamics torque u at 200 samples).
//
// --models DIR adds the learned planners for a robot that DIR/nn.json (and DIR/gp.json, when
// present) were trained for (learning/planner/model_loading.h; the planner's default options):
// the NN and GP plans, IPOPT warm-started from the NN plan's returned trajectory and the oracle
// warm-started from it (learning::Refine with the oracle's full iteration budget), the warm
// times including the plan; a second table gives every method's median and p95 and the ratios of
// the medians to IPOPT (cold) and to the oracle (cold).
//
// --set active-limits takes instead the UR5e tasks whose unconstrained optimum breaks a limit
// (experiments/common/active_limit_tasks.h, as the oracle benchmark's BM_OracleLimits): both
// solvers then hold the limits actively.
//
//   ./build/experiments/ipopt_crosscheck [--tasks 16] [--intervals 100] [--grading 0.5]
//       [--hessian exact|limited-memory|both] [--robots pendulum,scara,ur5e] [--out-dir DIR]
//       [--models DIR] [--set benchmark|active-limits]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/experiments/common/active_limit_tasks.h"
#include "ecotraj/experiments/common/task_sampler.h"
#include "ecotraj/learning/planner/candidate_trajectory.h"
#include "ecotraj/learning/planner/model_loading.h"
#include "ecotraj/learning/planner/refine.h"
#include "ecotraj/ocp/ipopt/ipopt_oracle.h"
#include "ecotraj/ocp/min_energy_problem.h"

namespace {

double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// The q-quantile (0..1) by the nearest-rank rule; NaN for an empty list.
double Quantile(std::vector<double> x, double q) {
  if (x.empty()) return std::nan("");
  std::sort(x.begin(), x.end());
  const size_t rank = static_cast<size_t>(std::ceil(q * x.size()));
  return x[std::min(x.size() - 1, rank == 0 ? 0 : rank - 1)];
}

struct Times {
  std::vector<double> wall, cpu;
  std::vector<int> iterations;
  int converged = 0;
};

// t, q, v, a and u = ID(q, v, a) at `samples` + 1 points; false when the file cannot be written.
bool WriteTrajectory(const ecotraj::dynamics::Model& model, const ecotraj::ocp::Trajectory& traj,
                     const std::string& path, int samples = 200) {
  std::ofstream out(path);
  const int n = model.nv();
  out << "t";
  for (const char* name : {"q", "v", "a", "u"}) {
    for (int i = 1; i <= n; ++i) out << "," << name << "_" << i;
  }
  out << "\n";
  out.precision(17);
  ecotraj::dynamics::Data data(model);
  Eigen::VectorXd q(n), v(n), a(n);
  for (int k = 0; k <= samples; ++k) {
    const double t = k == samples ? traj.tf() : traj.tf() * k / samples;
    traj.Evaluate(t, q, v, a);
    const Eigen::VectorXd u = ecotraj::dynamics::Rnea(model, data, q, v, a);
    out << t;
    for (const Eigen::VectorXd* x : std::initializer_list<const Eigen::VectorXd*>{&q, &v, &a, &u}) {
      for (int i = 0; i < n; ++i) out << "," << (*x)(i);
    }
    out << "\n";
  }
  return static_cast<bool>(out);
}

// A method of the timing table: wall and CPU times per task.
struct Timed {
  std::string name;
  Times times;
};

}  // namespace

int main(int argc, char** argv) {
  using namespace ecotraj;
  namespace fs = std::filesystem;
  int tasks = 16;
  int intervals = 100;
  double grading = ocp::IpoptOptions{}.grading;
  std::string hessians = "both";
  std::string robots = "pendulum,scara,ur5e";
  std::string out_dir, models_dir;
  double warm_mu = ocp::IpoptOptions{}.warm_start_mu_init;
  std::string task_set = "benchmark";
  for (int a = 1; a < argc; ++a) {
    const bool has_value = a + 1 < argc;
    if (std::strcmp(argv[a], "--tasks") == 0 && has_value) {
      tasks = std::atoi(argv[++a]);
    } else if (std::strcmp(argv[a], "--intervals") == 0 && has_value) {
      intervals = std::atoi(argv[++a]);
    } else if (std::strcmp(argv[a], "--grading") == 0 && has_value) {
      grading = std::atof(argv[++a]);
    } else if (std::strcmp(argv[a], "--hessian") == 0 && has_value) {
      hessians = argv[++a];
    } else if (std::strcmp(argv[a], "--robots") == 0 && has_value) {
      robots = argv[++a];
    } else if (std::strcmp(argv[a], "--out-dir") == 0 && has_value) {
      out_dir = argv[++a];
    } else if (std::strcmp(argv[a], "--warm-mu") == 0 && has_value) {
      warm_mu = std::atof(argv[++a]);
    } else if (std::strcmp(argv[a], "--models") == 0 && has_value) {
      models_dir = argv[++a];
    } else if (std::strcmp(argv[a], "--set") == 0 && has_value) {
      task_set = argv[++a];
    } else {
      std::fprintf(stderr,
                   "usage: ipopt_crosscheck [--tasks N] [--intervals N] [--grading A] "
                   "[--hessian exact|limited-memory|both] [--robots a,b] [--out-dir DIR] "
                   "[--models DIR] [--set benchmark|active-limits]\n");
      return 2;
    }
  }
  if (task_set == "active-limits" && robots == "pendulum,scara,ur5e") robots = "ur5e";
  if (tasks < 1 || intervals < 2 || !(grading >= 0.0 && grading < 1.0) ||
      (hessians != "exact" && hessians != "limited-memory" && hessians != "both") ||
      (task_set != "benchmark" && task_set != "active-limits") ||
      (task_set == "active-limits" && robots != "ur5e")) {
    std::fprintf(stderr,
                 "error: --tasks >= 1, --intervals >= 2, --grading in [0, 1), --hessian exact|"
                 "limited-memory|both, --set benchmark|active-limits (the latter: UR5e only)\n");
    return 2;
  }
  if (!ocp::IpoptAvailable()) {
    std::fprintf(stderr, "error: this ecotraj was built without IPOPT\n");
    return 1;
  }
  std::optional<learning::AnyModel> nn_model, gp_model;
  try {
    if (!models_dir.empty()) {
      nn_model = learning::LoadAnyModel(models_dir + "/nn.json");
      if (fs::exists(models_dir + "/gp.json")) {
        gp_model = learning::LoadAnyModel(models_dir + "/gp.json");
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: --models: %s\n", e.what());
    return 1;
  }
  if (!out_dir.empty()) {
    std::error_code ec;
    fs::create_directories(out_dir, ec);
    if (ec) {
      std::fprintf(stderr, "error: --out-dir %s: %s\n", out_dir.c_str(), ec.message().c_str());
      return 1;
    }
  }
  std::vector<ocp::IpoptOptions::Hessian> modes;
  if (hessians != "limited-memory") modes.push_back(ocp::IpoptOptions::Hessian::kExact);
  if (hessians != "exact") modes.push_back(ocp::IpoptOptions::Hessian::kLimitedMemory);

  std::printf("IPOPT %s (MUMPS), N = %d intervals, grading %.2f, %d seeded tasks per robot (%s)\n",
              ocp::IpoptVersion().c_str(), intervals, grading, tasks,
              task_set == "active-limits" ? "UR5e tasks with active limits, seed 7" : "seed 42");
  int written = 0;
  std::stringstream names(robots);
  for (std::string name; std::getline(names, name, ',');) {
    const dynamics::Robot robot = dynamics::LoadRobot(name);
    std::vector<ocp::Task> set;
    if (task_set == "active-limits") {
      set = experiments::DrawActiveLimitTasks(robot, tasks);
    } else {
      experiments::TaskSampler sampler(robot, 42);
      for (int k = 0; k < tasks; ++k) set.push_back(sampler.Next());
    }

    const ocp::MinEnergyOracle oracle(robot);
    Times oracle_times;
    std::vector<ocp::OracleSolution> oracle_solutions;
    for (const ocp::Task& task : set) {
      const double c0 = ThreadCpuSeconds();
      ocp::OracleSolution s = oracle.Solve(task);
      oracle_times.cpu.push_back(ThreadCpuSeconds() - c0);
      oracle_times.wall.push_back(s.solve_time_s);
      oracle_times.iterations.push_back(s.iterations);
      oracle_times.converged += s.converged();
      oracle_solutions.push_back(std::move(s));
    }
    std::printf("\n%s: oracle converged %d/%d, median %.2f ms wall (p95 %.2f), %.2f ms CPU\n",
                name.c_str(), oracle_times.converged, tasks, 1e3 * Quantile(oracle_times.wall, 0.5),
                1e3 * Quantile(oracle_times.wall, 0.95), 1e3 * Quantile(oracle_times.cpu, 0.5));
    std::printf("  %-15s %-5s %9s %11s %11s %9s %9s %9s %7s %9s %9s\n", "hessian", "start",
                "converged", "max|dE|/E", "med|dE|/E", "med ms", "p95 ms", "CPU ms", "iters",
                "x oracle", "x CPU");
    std::ofstream tasks_csv;
    if (!out_dir.empty()) {
      tasks_csv.open(out_dir + "/" + name + "_tasks.csv");
      tasks_csv << "task,tf,hessian,start,oracle_status,oracle_energy_j,oracle_ms,ipopt_status,"
                   "ipopt_energy_j,ipopt_ms,ipopt_iterations,rel_diff\n";
      tasks_csv.precision(12);
    }
    Times ipopt_cold;  // the first mode's cold solves, for the timing table
    for (const ocp::IpoptOptions::Hessian mode : modes) {
      ocp::IpoptOptions options;
      options.intervals = intervals;
      options.grading = grading;
      options.hessian = mode;
      options.warm_start_mu_init = warm_mu;
      const ocp::IpoptOracle peer(robot, options);
      for (const bool warm : {false, true}) {
        Times t;
        std::vector<double> agreement;
        std::vector<std::string> disagreements;
        for (size_t k = 0; k < set.size(); ++k) {
          const ocp::OracleSolution& o = oracle_solutions[k];
          if (warm && !o.trajectory) continue;
          const double c0 = ThreadCpuSeconds();
          const ocp::OracleSolution s =
              warm ? peer.Solve(set[k], *o.trajectory) : peer.Solve(set[k]);
          t.cpu.push_back(ThreadCpuSeconds() - c0);
          t.wall.push_back(s.solve_time_s);
          t.iterations.push_back(s.iterations);
          t.converged += s.converged();
          const bool both = s.converged() && o.converged();
          const double d =
              both ? std::abs(s.energy.energy_j - o.energy.energy_j) / std::abs(o.energy.energy_j)
                   : std::nan("");
          if (tasks_csv.is_open()) {
            tasks_csv << k << "," << set[k].tf << "," << ocp::ToString(mode) << ","
                      << (warm ? "warm" : "cold") << "," << ocp::ToString(o.status) << ","
                      << o.energy.energy_j << "," << 1e3 * o.solve_time_s << ","
                      << ocp::ToString(s.status) << "," << s.energy.energy_j << ","
                      << 1e3 * s.solve_time_s << "," << s.iterations << "," << d << "\n";
          }
          if (!both) {
            if (!s.converged()) {
              char line[512];
              std::snprintf(line, sizeof line, "    task %zu: IPOPT %s (%s)", k,
                            ocp::ToString(s.status), s.message.c_str());
              disagreements.push_back(line);
            }
            continue;
          }
          agreement.push_back(d);
          if (d > 1e-3) {
            char line[768];
            int used = std::snprintf(line, sizeof line,
                                     "    task %zu: IPOPT %.9g J, oracle %.9g J (|dE|/E = %.2e)", k,
                                     s.energy.energy_j, o.energy.energy_j, d);
            if (!out_dir.empty() && s.trajectory && o.trajectory) {
              const std::string stem = out_dir + "/" + name + "_task_" + std::to_string(k) + "_" +
                                       ocp::ToString(mode) + (warm ? "_warm" : "_cold");
              const bool ok = WriteTrajectory(robot.model, *s.trajectory, stem + "_ipopt.csv") &&
                              WriteTrajectory(robot.model, *o.trajectory, stem + "_oracle.csv");
              written += ok ? 2 : 0;
              std::snprintf(line + used, sizeof line - used, "; %s %s_{ipopt,oracle}.csv",
                            ok ? "trajectories in" : "could not write", stem.c_str());
            }
            disagreements.push_back(line);
          }
        }
        if (!warm && mode == modes.front()) ipopt_cold = t;
        std::vector<double> iters(t.iterations.begin(), t.iterations.end());
        const double med = Quantile(t.wall, 0.5), cpu = Quantile(t.cpu, 0.5);
        std::printf("  %-15s %-5s %5d/%-3zu %11.2e %11.2e %9.1f %9.1f %9.1f %7.0f %9.0f %9.0f\n",
                    ocp::ToString(mode), warm ? "warm" : "cold", t.converged, t.wall.size(),
                    agreement.empty() ? std::nan("")
                                      : *std::max_element(agreement.begin(), agreement.end()),
                    Quantile(agreement, 0.5), 1e3 * med, 1e3 * Quantile(t.wall, 0.95), 1e3 * cpu,
                    Quantile(iters, 0.5), med / Quantile(oracle_times.wall, 0.5),
                    cpu / Quantile(oracle_times.cpu, 0.5));
        for (const std::string& line : disagreements) std::printf("%s\n", line.c_str());
      }
    }
    if (!nn_model || nn_model->robot() != name) continue;

    // The learned planners beside the two solvers (cold), and both solvers warm-started from the
    // NN plan's returned trajectory (plan time included).
    std::string why;
    if (learning::RobotMatchesModel(*nn_model, robot, &why) == false) {
      std::fprintf(stderr, "error: --models: nn.json was trained for another %s: %s\n",
                   name.c_str(), why.c_str());
      return 1;
    }
    const learning::Planner nn = learning::MakePlanner(robot.model, *nn_model);
    learning::PlannerWorkspace nn_ws(nn);
    std::unique_ptr<learning::Planner> gp;
    std::unique_ptr<learning::PlannerWorkspace> gp_ws;
    if (gp_model && gp_model->robot() == name) {
      gp = std::make_unique<learning::Planner>(learning::MakePlanner(robot.model, *gp_model));
      gp_ws = std::make_unique<learning::PlannerWorkspace>(*gp);
    }
    ocp::IpoptOptions options;
    options.intervals = intervals;
    options.grading = grading;
    options.hessian = modes.front();
    options.warm_start_mu_init = warm_mu;
    const ocp::IpoptOracle peer(robot, options);
    learning::RefineOptions refine;  // the oracle's options, full iteration budget
    refine.oracle = ocp::OracleOptions{};
    Timed nn_t{"NN planner (" + nn_model->kind + ")", {}}, gp_t{"GP planner", {}},
        ipopt_warm{"IPOPT, warm from the NN plan", {}},
        oracle_warm{"oracle, warm from the NN plan (refine)", {}};
    std::vector<double> warm_agreement, refine_agreement;
    for (size_t k = 0; k < set.size(); ++k) {
      if (gp) {
        const double c0 = ThreadCpuSeconds();
        if (gp->Plan(set[k], gp_ws.get()) == learning::PlanStatus::kOk) {
          gp_t.times.cpu.push_back(ThreadCpuSeconds() - c0);
          gp_t.times.wall.push_back(gp_ws->result.plan_time_s);
        }
      }
      double c0 = ThreadCpuSeconds();
      if (nn.Plan(set[k], &nn_ws) != learning::PlanStatus::kOk) continue;
      const double plan_cpu = ThreadCpuSeconds() - c0, plan_wall = nn_ws.result.plan_time_s;
      nn_t.times.cpu.push_back(plan_cpu);
      nn_t.times.wall.push_back(plan_wall);
      const std::unique_ptr<ocp::Trajectory> plan =
          learning::CandidateTrajectory(nn, &nn_ws, nn_ws.result.returned);
      const ocp::OracleSolution& o = oracle_solutions[k];
      auto record = [&](Timed* m, const ocp::OracleSolution& s, double cpu,
                        std::vector<double>* agreement) {
        m->times.cpu.push_back(plan_cpu + cpu);
        m->times.wall.push_back(plan_wall + s.solve_time_s);
        m->times.iterations.push_back(s.iterations);
        m->times.converged += s.converged();
        if (s.converged() && o.converged()) {
          agreement->push_back(std::abs(s.energy.energy_j - o.energy.energy_j) /
                               std::abs(o.energy.energy_j));
        }
      };
      c0 = ThreadCpuSeconds();
      const ocp::OracleSolution warm = peer.Solve(set[k], *plan);
      record(&ipopt_warm, warm, ThreadCpuSeconds() - c0, &warm_agreement);
      c0 = ThreadCpuSeconds();
      const ocp::OracleSolution refined = learning::Refine(robot, nn, &nn_ws, refine);
      record(&oracle_warm, refined, ThreadCpuSeconds() - c0, &refine_agreement);
    }
    auto max_of = [](const std::vector<double>& x) {
      return x.empty() ? std::nan("") : *std::max_element(x.begin(), x.end());
    };
    std::printf(
        "\n%s timing (models from %s; warm solves: max|dE|/E vs the cold oracle %.2e for "
        "IPOPT, %.2e for the refine; converged %d, %d of %zu)\n",
        name.c_str(), models_dir.c_str(), max_of(warm_agreement), max_of(refine_agreement),
        ipopt_warm.times.converged, oracle_warm.times.converged, ipopt_warm.times.wall.size());
    std::printf("  %-40s %5s %9s %9s %9s %9s %10s %10s %10s\n", "method", "runs", "med ms",
                "p95 ms", "CPU ms", "CPU p95", "x IPOPT", "x oracle", "x IPOPT CPU");
    const double ipopt_med = Quantile(ipopt_cold.wall, 0.5),
                 oracle_med = Quantile(oracle_times.wall, 0.5),
                 ipopt_cpu = Quantile(ipopt_cold.cpu, 0.5);
    std::vector<Timed> rows = {
        {"IPOPT, cold (" + std::string(ocp::ToString(modes.front())) + ")", ipopt_cold},
        ipopt_warm,
        {"oracle (Ceres), cold", oracle_times},
        oracle_warm,
        nn_t};
    if (gp) rows.push_back(gp_t);
    for (const Timed& m : rows) {
      const double med = Quantile(m.times.wall, 0.5), cpu = Quantile(m.times.cpu, 0.5);
      std::printf("  %-40s %5zu %9.3g %9.3g %9.3g %9.3g %10.3g %10.3g %10.3g\n", m.name.c_str(),
                  m.times.wall.size(), 1e3 * med, 1e3 * Quantile(m.times.wall, 0.95), 1e3 * cpu,
                  1e3 * Quantile(m.times.cpu, 0.95), ipopt_med / med, oracle_med / med,
                  ipopt_cpu / cpu);
    }
  }
  if (!out_dir.empty()) {
    std::printf("\nper-task CSV and %d trajectory files in %s\n", written, out_dir.c_str());
  }
  return 0;
}
