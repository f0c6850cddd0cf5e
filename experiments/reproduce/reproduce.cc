#include "ecotraj/experiments/reproduce/reproduce.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <ostream>
#include <random>
#include <sstream>
#include <stdexcept>

#include "ecotraj/dynamics/base/atomic_file.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/experiments/common/paper_settings.h"
#include "ecotraj/experiments/common/report.h"
#include "ecotraj/learning/active_learning/active_learning.h"
#include "ecotraj/learning/gp_regressor.h"
#include "ecotraj/learning/nn_ensemble.h"
#include "ecotraj/learning/planner/candidate_trajectory.h"
#include "ecotraj/learning/planner/planner.h"
#include "ecotraj/learning/planner/refine.h"
#include "ecotraj/ocp/dataset/config.h"
#include "ecotraj/ocp/dataset/evaluation_set.h"
#include "ecotraj/ocp/dataset/generate.h"
#include "ecotraj/ocp/dataset/grid.h"
#include "ecotraj/ocp/dataset/meta_file.h"
#include "ecotraj/ocp/energy.h"
#include "ecotraj/ocp/min_energy_problem.h"
#include "ecotraj/ocp/residual_spline.h"

namespace ecotraj::experiments {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

double Mean(const std::vector<double>& x) {
  if (x.empty()) return std::nan("");
  double s = 0.0;
  for (double v : x) s += v;
  return s / x.size();
}
double Quantile(std::vector<double> x, double p) {
  if (x.empty()) return std::nan("");
  std::sort(x.begin(), x.end());
  const double pos = p * (x.size() - 1);
  const size_t i = static_cast<size_t>(pos);
  const double f = pos - i;
  return i + 1 < x.size() ? x[i] * (1 - f) + x[i + 1] * f : x[i];
}
double Max(const std::vector<double>& x) {
  return x.empty() ? std::nan("") : *std::max_element(x.begin(), x.end());
}

void Check(const Status& s, std::ostream& log) {
  if (!s) log << "  warning: " << s.message << "\n";
}

// The shared per-system settings (experiments/common/paper_settings.h), or small ones for a
// quick check.
struct Settings : PaperSettings {
  int gp_iterations = 100;
};
Settings SettingsFor(const std::string& system, bool quick) {
  Settings s;
  static_cast<PaperSettings&>(s) = PaperSettingsFor(system);
  if (quick) {
    s.hidden = {8, 8};
    s.members = 3;
    s.gp_samples = 5;
    s.inducing = 20;
    s.max_iterations = 40;
    s.gp_iterations = 10;
  }
  return s;
}

// Paper's numbers (NOTES.md), Table III, pendulum, in %.
struct PaperSavings {
  double ocp, nn, mu_nn, gp, mu_gp;
};
bool PaperTable3(const std::string& system, bool inside, PaperSavings* p) {
  if (system != "pendulum") return false;
  *p = inside ? PaperSavings{28.5, 25.8, 25.2, 21.8, 18.5} : PaperSavings{31.6, 6.8, 5.0, 2.8, 0.4};
  return true;
}

struct EvalTask {
  ocp::Task task;
  double ocp_energy = 0.0, prior_energy = 0.0;
  bool converged = false;
};

std::vector<EvalTask> ReadTasks(const std::string& dir) {
  const char* converged = ocp::ToString(ocp::SolveStatus::kConverged);
  std::vector<EvalTask> tasks;
  for (const ocp::TrajectoryRecord& r : ocp::ReadMetaFile(ocp::MetaFilePath(dir)).records) {
    if (r.status != converged) continue;
    EvalTask e;
    e.task = r.task;
    e.ocp_energy = r.energy_j;
    e.prior_energy = r.prior_energy_j;
    e.converged = true;
    tasks.push_back(e);
  }
  return tasks;
}

double Saving(double prior, double energy) { return (prior - energy) / std::abs(prior); }

// The four models of a system.
struct Models {
  learning::NnEnsemble nn, naive_nn;
  learning::GpRegressor gp, naive_gp;
};

// One plan of one task: the best and mean candidates' energies by the adaptive evaluator.
struct PlanOutcome {
  double best_energy = 0;      ///< the best candidate (the paper's planner)
  double returned_energy = 0;  ///< what the planner returns (polished, PlannerOptions)
  double mean_energy = 0, boundary_error = 0, plan_time_s = 0, uncertainty = 0;
  double score_error = 0;  ///< |score - adaptive energy| / |adaptive energy|, worst of the two
  bool ok = false;
};

PlanOutcome PlanOnce(const learning::Planner& planner, learning::PlannerWorkspace* ws,
                     const ocp::Task& task) {
  PlanOutcome o;
  if (planner.Plan(task, ws) != learning::PlanStatus::kOk) return o;
  const learning::PlanResult& r = ws->result;
  o.ok = true;
  o.plan_time_s = r.plan_time_s;
  o.boundary_error = r.boundary_error;
  o.uncertainty = r.uncertainty;
  o.best_energy =
      ocp::EvaluateEnergy(planner.model(), *learning::CandidateTrajectory(planner, ws, r.best))
          .energy_j;
  o.returned_energy = r.returned == r.best
                          ? o.best_energy
                          : ocp::EvaluateEnergy(planner.model(), *learning::CandidateTrajectory(
                                                                     planner, ws, r.returned))
                                .energy_j;
  o.mean_energy =
      ocp::EvaluateEnergy(planner.model(), *learning::CandidateTrajectory(planner, ws, 0)).energy_j;
  o.score_error = std::max(std::abs(r.candidate_energy_j - o.best_energy) / std::abs(o.best_energy),
                           std::abs(r.energy_j - o.returned_energy) / std::abs(o.returned_energy));
  return o;
}

class Chain {
 public:
  Chain(const std::string& system, const ReproduceOptions& options, std::ostream& out,
        std::ostream& log)
      : system_(system), o_(options), out_(out), log_(log), s_(SettingsFor(system, options.quick)) {
    root_ = fs::path(options.out) / system;
    results_ = (root_ / "results").string();
    fs::create_directories(results_);
    fs::create_directories(root_ / "models");
    config_ = ocp::ReadDatasetConfig((fs::path(options.config_dir) / (system + ".json")).string());
    robot_ = dynamics::LoadRobot(config_.robot);
  }

  int Run() {
    const auto start = Clock::now();
    Dataset();
    Train();
    inside_ = ReadTasks((root_ / "dataset" / "inside").string());
    outside_ = ReadTasks((root_ / "dataset" / "outside").string());
    grid_ = ReadTasks((root_ / "dataset").string());
    Savings();
    Ablation();
    Boundary();
    Timing();
    Refine();
    if (o_.al_k > 0) ActiveLearning();
    Examples();
    log_ << system_ << ": done in " << std::fixed << std::setprecision(1) << Seconds(start)
         << " s; results in " << results_ << "\n";
    return failed_ ? 3 : 0;
  }

 private:
  void Print(const Table& t, const std::string& name) {
    Check(t.Write(results_, name), log_);
    out_ << "\n" << t.ToMarkdown() << "\n";
  }

  void Dataset() {
    const auto start = Clock::now();
    ocp::GenerateOptions g;
    g.threads = o_.threads;
    Table table({"set",
                 "trajectories",
                 "samples",
                 "failed",
                 {"time_s", "%.1f"},
                 "paper_trajectories",
                 "paper_samples"},
                system_ + ": datasets (Table I)");
    for (const std::string set : {"grid", "inside", "outside"}) {
      const std::string dir =
          set == "grid" ? (root_ / "dataset").string() : (root_ / "dataset" / set).string();
      const ocp::GridExpansion tasks =
          set == "grid" ? ocp::ExpandGrid(config_, robot_)
                        : ocp::DrawEvaluationSet(
                              config_, robot_, set == "inside" ? config_.inside : config_.outside);
      int last = 0;
      g.progress = [&](int done, int total) {
        if (done == total || done - last >= std::max(1, total / 10)) {
          last = done;
          log_ << "  " << system_ << " dataset " << set << ": " << done << "/" << total << "\n";
        }
      };
      const ocp::DatasetSummary s = ocp::GenerateDataset(config_, robot_, tasks, dir, g);
      if (s.failed > 0) failed_ = true;
      std::map<std::string, std::pair<int, int>> paper = {
          {"pendulum", {8, 808}}, {"scara", {144, 43344}}, {"ur5e", {231, 33658}}};
      const bool has = set == "grid" && paper.count(system_);
      table.AddRow({set, s.trajectories, s.samples, s.failed, s.wall_time_s,
                    has ? Cell(paper[system_].first) : Cell(),
                    has ? Cell(paper[system_].second) : Cell()});
    }
    log_ << system_ << ": datasets ready in " << std::fixed << std::setprecision(1)
         << Seconds(start) << " s\n";
    Print(table, "datasets");
  }

  void Train() {
    const learning::ResidualDataset data =
        learning::LoadResidualDataset((root_ / "dataset").string());
    const learning::Split split = learning::SplitBySample(data.size(), 0.2, 1);
    train_ = data.Subset(split.train);
    test_ = data.Subset(split.test);
    Table table({"model",
                 "members_or_inducing",
                 {"train_time_s", "%.1f"},
                 {"train_rmse_rad", "%.3g"},
                 {"test_rmse_rad", "%.3g"},
                 {"test_rmse_share_%", "%.3g"},
                 "reused"},
                system_ + ": regressors (80/20 split by sample)");
    for (const std::string name : {"nn", "naive-nn", "gp", "naive-gp"}) {
      const bool naive = name.rfind("naive", 0) == 0;
      const learning::TargetKind kind =
          naive ? learning::TargetKind::kNaive : learning::TargetKind::kResidual;
      const std::string path = (root_ / "models" / (name + ".json")).string();
      const Eigen::MatrixXd& target = naive ? data.q : data.residual;
      const double spread =
          std::sqrt((target.rowwise() - target.colwise().mean()).squaredNorm() / target.size());
      bool reused = false;
      double time_s = 0, train_rmse = 0, test_rmse = 0;
      const bool is_nn = name.find("nn") != std::string::npos;
      if (fs::exists(path)) {
        try {
          if (is_nn) {
            learning::NnEnsemble e = learning::LoadEnsemble(path);
            reused = e.data_hash == data.hash && static_cast<int>(e.members.size()) == s_.members;
            if (reused) (naive ? models_.naive_nn : models_.nn) = e;
          } else {
            learning::GpRegressor g = learning::LoadGp(path);
            reused = g.data_hash == data.hash;
            if (reused) (naive ? models_.naive_gp : models_.gp) = g;
          }
        } catch (const std::exception& e) {
          log_ << "  " << path << " not reused: " << e.what() << "\n";
        }
      }
      if (!reused) {
        log_ << "  " << system_ << ": training " << name << "...\n" << std::flush;
        if (is_nn) {
          learning::NnTrainOptions t;
          t.weight_decay = s_.weight_decay;
          t.max_iterations = s_.max_iterations;
          t.patience = s_.patience;
          t.max_samples_per_trajectory = s_.samples_per_trajectory;
          t.test_interval = s_.test_interval;
          learning::NnEnsemble& e = naive ? models_.naive_nn : models_.nn;
          const learning::EnsembleTrainReport r = learning::TrainEnsemble(
              &e, kind, s_.hidden, s_.members, train_, test_, t, o_.threads);
          learning::SaveEnsemble(e, path);
          time_s = r.time_s;
          train_rmse = r.train_rmse;
          test_rmse = r.test_rmse;
        } else {
          learning::GpTrainOptions t;
          t.inducing = s_.inducing;
          t.max_iterations = s_.gp_iterations;
          learning::GpRegressor& g = naive ? models_.naive_gp : models_.gp;
          const learning::GpTrainReport r = learning::TrainGp(&g, kind, train_, test_, t);
          learning::SaveGp(g, path);
          time_s = r.time_s;
          train_rmse = r.train_rmse;
          test_rmse = r.test_rmse;
        }
        log_ << "  " << system_ << ": " << name << " trained in " << std::fixed
             << std::setprecision(1) << time_s << " s, test RMSE " << std::setprecision(6)
             << test_rmse << " rad\n";
      }
      table.AddRow({name, is_nn ? s_.members : s_.inducing, reused ? Cell() : Cell(time_s),
                    reused ? Cell() : Cell(train_rmse), reused ? Cell() : Cell(test_rmse),
                    reused ? Cell() : Cell(100.0 * test_rmse / spread), reused ? "yes" : "no"});
    }
    Print(table, "training");
  }

  learning::Planner MakePlanner(bool gp, bool naive, double rate_hz = 0.0,
                                bool exact_output = false, bool polish = true) const {
    learning::PlannerOptions p;
    p.samples = s_.gp_samples;
    p.output_rate_hz = rate_hz;
    p.exact_output = exact_output;
    if (!polish) p.polish_iterations = 0;
    p.max_duration_s = 10.0;
    if (gp) return learning::Planner(robot_.model, naive ? models_.naive_gp : models_.gp, p);
    return learning::Planner(robot_.model, naive ? models_.naive_nn : models_.nn, p);
  }

  void Savings() {
    std::ostringstream per_task;
    per_task.precision(10);
    per_task << "set,task,ocp_saving,nn_saving,mu_nn_saving,gp_saving,mu_gp_saving,nn_uncertainty,"
                "gp_uncertainty,nn_score_error,gp_score_error,nn_polished_saving,"
                "gp_polished_saving\n";
    Table table({"set",
                 "tasks",
                 {"OCP_%", "%.2f"},
                 {"NN_%", "%.2f"},
                 {"muNN_%", "%.2f"},
                 {"GP_%", "%.2f"},
                 {"muGP_%", "%.2f"},
                 {"NN_share_%", "%.1f"},
                 {"GP_share_%", "%.1f"},
                 {"NN_polished_share_%", "%.1f"},
                 {"GP_polished_share_%", "%.1f"},
                 {"max_score_error", "%.2g"},
                 {"paper_OCP_%", "%.1f"},
                 {"paper_NN_%", "%.1f"},
                 {"paper_muNN_%", "%.1f"},
                 {"paper_GP_%", "%.1f"},
                 {"paper_muGP_%", "%.1f"}},
                system_ + ": saving vs the cubic prior (Table III for the pendulum)");
    const learning::Planner nn = MakePlanner(false, false), gp = MakePlanner(true, false);
    learning::PlannerWorkspace nn_ws(nn), gp_ws(gp);
    ViolinPlot violin;
    violin.title = system_ + ": saving vs the cubic prior";
    violin.y_label = "saving (%)";
    BarChart bars;
    bars.title = system_ + ": mean saving vs the cubic prior";
    bars.y_label = "saving (%)";
    bars.groups = {"OCP", "NN", "muNN", "GP", "muGP"};
    for (const std::string set : {"inside", "outside"}) {
      const std::vector<EvalTask>& tasks = set == "inside" ? inside_ : outside_;
      std::vector<double> ocp, bn, mn, bg, mg, pn, pg, score_error;
      for (size_t k = 0; k < tasks.size(); ++k) {
        const EvalTask& t = tasks[k];
        const PlanOutcome a = PlanOnce(nn, &nn_ws, t.task), b = PlanOnce(gp, &gp_ws, t.task);
        if (!a.ok || !b.ok) {
          log_ << "  warning: planning failed on " << set << " task " << k << "\n";
          failed_ = true;
          continue;
        }
        ocp.push_back(100 * Saving(t.prior_energy, t.ocp_energy));
        bn.push_back(100 * Saving(t.prior_energy, a.best_energy));
        mn.push_back(100 * Saving(t.prior_energy, a.mean_energy));
        bg.push_back(100 * Saving(t.prior_energy, b.best_energy));
        mg.push_back(100 * Saving(t.prior_energy, b.mean_energy));
        pn.push_back(100 * Saving(t.prior_energy, a.returned_energy));
        pg.push_back(100 * Saving(t.prior_energy, b.returned_energy));
        per_task << set << "," << k << "," << ocp.back() << "," << bn.back() << "," << mn.back()
                 << "," << bg.back() << "," << mg.back() << "," << a.uncertainty << ","
                 << b.uncertainty << "," << a.score_error << "," << b.score_error << ","
                 << pn.back() << "," << pg.back() << "\n";
        score_error.push_back(std::max(a.score_error, b.score_error));
      }
      PaperSavings p;
      const bool has = PaperTable3(system_, set == "inside", &p);
      const auto pc = [&](double v) { return has ? Cell(v) : Cell(); };
      table.AddRow({set, static_cast<int>(ocp.size()), Mean(ocp), Mean(bn), Mean(mn), Mean(bg),
                    Mean(mg), 100 * Mean(bn) / Mean(ocp), 100 * Mean(bg) / Mean(ocp),
                    100 * Mean(pn) / Mean(ocp), 100 * Mean(pg) / Mean(ocp), Max(score_error),
                    pc(p.ocp), pc(p.nn), pc(p.mu_nn), pc(p.gp), pc(p.mu_gp)});
      for (const auto& [name, v] : std::vector<std::pair<std::string, std::vector<double>>>{
               {"OCP", ocp}, {"NN", bn}, {"muNN", mn}, {"GP", bg}, {"muGP", mg}}) {
        violin.samples.push_back({name + " " + set, v});
      }
      bars.series.push_back({set, {Mean(ocp), Mean(bn), Mean(mn), Mean(bg), Mean(mg)}});
    }
    Print(table, "savings");
    try {
      WriteFileAtomically(results_ + "/per_task.csv", per_task.str());
    } catch (const std::exception& e) {
      log_ << "  warning: " << e.what() << "\n";
    }
    Check(RenderViolinPlot(violin, results_, "savings_violin"), log_);
    Check(RenderBarChart(bars, results_, "savings"), log_);
  }

  void Ablation() {
    Table table({"model",
                 "set",
                 "tasks",
                 {"mean_boundary_error_rad", "%.3g"},
                 {"max_boundary_error_rad", "%.3g"},
                 "paper_mean_rad"},
                system_ +
                    ": ablation, boundary violations (max of |q(0)-q0|, |q(tf)-qf|, "
                    "|v(0)|, |v(tf)|)");
    for (const auto& [name, gp, naive] :
         std::vector<std::tuple<std::string, bool, bool>>{{"NN", false, false},
                                                          {"naive NN", false, true},
                                                          {"GP", true, false},
                                                          {"naive GP", true, true}}) {
      const learning::Planner p = MakePlanner(gp, naive);
      learning::PlannerWorkspace ws(p);
      for (const std::string set : {"training", "inside", "outside"}) {
        const std::vector<EvalTask>& tasks = set == "training" ? grid_
                                             : set == "inside" ? inside_
                                                               : outside_;
        std::vector<double> e;
        for (const EvalTask& t : tasks) {
          if (p.Plan(t.task, &ws) == learning::PlanStatus::kOk)
            e.push_back(ws.result.boundary_error);
        }
        Cell paper;
        if (naive && set == "training") paper = Cell(gp ? 0.3 : 0.2);
        table.AddRow({name, set, static_cast<int>(e.size()), Mean(e), Max(e), paper});
      }
    }
    Print(table, "ablation");
  }

  // Random tasks: inside = the box of the dataset's tasks, outside = the joint limits (capped at
  // +-2 pi) with tf from half the shortest to twice the longest.
  std::vector<ocp::Task> RandomTasks(bool outside, int count, unsigned seed) const {
    const int n = robot_.model.nv();
    Eigen::VectorXd lo = Eigen::VectorXd::Constant(n, 1e9), hi = -lo;
    double tlo = 1e9, thi = 0;
    for (const EvalTask& t : grid_) {
      lo = lo.cwiseMin(t.task.q0).cwiseMin(t.task.qf);
      hi = hi.cwiseMax(t.task.q0).cwiseMax(t.task.qf);
      tlo = std::min(tlo, t.task.tf);
      thi = std::max(thi, t.task.tf);
    }
    if (outside) {
      for (int i = 0; i < n; ++i) {
        lo(i) = std::max(robot_.model.limits[i].lower, -2 * M_PI);
        hi(i) = std::min(robot_.model.limits[i].upper, 2 * M_PI);
      }
      tlo *= 0.5;
      thi *= 2.0;
    }
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<ocp::Task> tasks;
    for (int k = 0; k < count; ++k) {
      ocp::Task t{Eigen::VectorXd(n), Eigen::VectorXd(n), tlo + (thi - tlo) * u(rng)};
      for (int i = 0; i < n; ++i) {
        t.q0(i) = lo(i) + (hi(i) - lo(i)) * u(rng);
        t.qf(i) = lo(i) + (hi(i) - lo(i)) * u(rng);
      }
      tasks.push_back(t);
    }
    return tasks;
  }

  void Boundary() {
    const int count = o_.quick ? std::min(o_.bc_tasks, 500) : o_.bc_tasks;
    Table table({"model",
                 "set",
                 "tasks",
                 "planned",
                 {"max_boundary_error", "%.3g"},
                 {"mean_boundary_error", "%.3g"},
                 "target"},
                system_ + ": boundary error over seeded random tasks");
    for (const auto& [name, gp, naive] :
         std::vector<std::tuple<std::string, bool, bool>>{{"NN", false, false},
                                                          {"GP", true, false},
                                                          {"naive NN", false, true},
                                                          {"naive GP", true, true}}) {
      const learning::Planner p = MakePlanner(gp, naive);
      learning::PlannerWorkspace ws(p);
      for (bool outside : {false, true}) {
        std::vector<double> e;
        for (const ocp::Task& t : RandomTasks(outside, count, outside ? 77 : 76)) {
          if (p.Plan(t, &ws) == learning::PlanStatus::kOk) e.push_back(ws.result.boundary_error);
        }
        const double worst = Max(e);
        if (!naive && !(worst <= 1e-12)) failed_ = true;
        table.AddRow({name, outside ? "far outside" : "inside", count, static_cast<int>(e.size()),
                      worst, Mean(e), naive ? "" : "<= 1e-12"});
      }
    }
    Print(table, "boundary");
  }

  void Timing() {
    // Oracle on (up to) 10 tasks of each set, timed whole (no verification).
    ocp::OracleOptions oo = config_.oracle;
    oo.verify = false;
    const ocp::MinEnergyOracle oracle(robot_, oo);
    std::vector<double> oracle_t, limit;
    std::vector<ocp::Task> tasks;
    for (const auto* set : {&inside_, &outside_}) {
      for (size_t k = 0; k < set->size(); ++k) {
        tasks.push_back((*set)[k].task);
        limit.push_back((*set)[k].task.tf / 10.0);
        if (k < 10) {
          const auto start = Clock::now();
          oracle.Solve((*set)[k].task);
          oracle_t.push_back(Seconds(start));
        }
      }
    }
    const double oracle_median = Quantile(oracle_t, 0.5);
    Table table({"method",
                 "tasks",
                 {"median_ms", "%.4g"},
                 {"p95_ms", "%.4g"},
                 {"max_ms", "%.4g"},
                 {"speed_up_vs_oracle", "%.3g"},
                 {"limit_tf/10_ms", "%.4g"},
                 {"output_err_q_rad", "%.2g"},
                 {"output_err_v_rad/s", "%.2g"},
                 {"output_err_a_rad/s2", "%.2g"}},
                system_ + ": plan time at " +
                    std::to_string(static_cast<int>(config_.sample_rate_hz)) +
                    " Hz output (median over tasks); output error: largest difference of the "
                    "interpolated output from the regressor evaluated at every output point");
    table.AddRow({"oracle (Ceres)", static_cast<int>(oracle_t.size()), 1e3 * oracle_median,
                  1e3 * Quantile(oracle_t, 0.95), 1e3 * Max(oracle_t), 1.0,
                  1e3 * Quantile(limit, 0.0), "", "", ""});
    BarChart chart;
    chart.title = system_ + ": median plan time";
    chart.y_label = "time (ms)";
    chart.log_y = true;
    chart.groups = {"oracle", "NN ensemble", "GP (" + std::to_string(s_.gp_samples) + " samples)",
                    "limit tf/10"};
    std::vector<double> medians = {1e3 * oracle_median};
    for (bool gp : {false, true}) {
      // 0: the planner as shipped; 1: exact output; 2: without the polish (the paper's planner).
      for (int variant : {0, 1, 2}) {
        const bool exact = variant == 1;
        const learning::Planner p =
            MakePlanner(gp, false, config_.sample_rate_hz, exact, /*polish=*/variant != 2);
        learning::PlannerWorkspace ws(p);
        std::vector<double> t;
        for (int rep = 0; rep < 3; ++rep) {
          for (const ocp::Task& task : tasks) {
            if (p.Plan(task, &ws) == learning::PlanStatus::kOk) t.push_back(ws.result.plan_time_s);
          }
        }
        // The interpolated output against the regressor at every output point (untimed).
        double err[3] = {0, 0, 0};
        for (const ocp::Task& task : variant != 0 ? std::vector<ocp::Task>{} : tasks) {
          if (p.Plan(task, &ws) != learning::PlanStatus::kOk) continue;
          const learning::PlanResult& r = ws.result;
          Eigen::MatrixXd q(r.q.rows(), r.points), v = q, a = q;
          learning::EvaluateCandidate(p, &ws, r.returned, r.t.data(), r.points, q, v, a);
          err[0] = std::max(err[0], (r.q.leftCols(r.points) - q).cwiseAbs().maxCoeff());
          err[1] = std::max(err[1], (r.v.leftCols(r.points) - v).cwiseAbs().maxCoeff());
          err[2] = std::max(err[2], (r.a.leftCols(r.points) - a).cwiseAbs().maxCoeff());
        }
        const double med = Quantile(t, 0.5);
        if (variant == 0) medians.push_back(1e3 * med);
        const std::string name = gp ? "GP, " + std::to_string(s_.gp_samples) + " samples"
                                    : "NN ensemble, " + std::to_string(s_.members) + " members";
        const char* suffix[3] = {"", ", exact output", ", no polish (paper)"};
        table.AddRow({name + suffix[variant], static_cast<int>(t.size()), 1e3 * med,
                      1e3 * Quantile(t, 0.95), 1e3 * Max(t), oracle_median / med,
                      1e3 * Quantile(limit, 0.0), variant != 0 ? Cell("") : Cell(err[0]),
                      variant != 0 ? Cell("") : Cell(err[1]),
                      variant != 0 ? Cell("") : Cell(err[2])});
      }
    }
    medians.push_back(1e3 * Quantile(limit, 0.0));
    chart.series.push_back({"median", medians});
    Print(table, "timing");
    Check(RenderBarChart(chart, results_, "timing"), log_);
  }

  void Refine() {
    Table table({"budget_iterations",
                 "tasks",
                 {"NN_share_%", "%.2f"},
                 {"median_time_ms", "%.3g"},
                 {"within_tf/10_%", "%.0f"}},
                system_ +
                    ": refine (oracle warm-started from the NN planner's trajectory), inside "
                    "tasks; share of the OCP's saving");
    const learning::Planner nn = MakePlanner(false, false);
    learning::PlannerWorkspace ws(nn);
    LinePlot plot;
    plot.title = system_ + ": refine";
    Panel panel{"", "iteration budget", "share of the OCP saving (%)", false, {}};
    Series series{"NN + refine", {}, {}};
    const size_t count = std::min<size_t>(inside_.size(), o_.quick ? 3 : 20);
    for (int budget : {0, 1, 2, 3, 5, 10, 20}) {
      std::vector<double> model_saving, ocp_saving, times;
      int within = 0;
      for (size_t k = 0; k < count; ++k) {
        const EvalTask& t = inside_[k];
        if (nn.Plan(t.task, &ws) != learning::PlanStatus::kOk) continue;
        double energy = ocp::EvaluateEnergy(robot_.model, *learning::CandidateTrajectory(
                                                              nn, &ws, ws.result.returned))
                            .energy_j;
        double time = ws.result.plan_time_s;
        if (budget > 0) {
          learning::RefineOptions ro;
          ro.oracle = config_.oracle;
          ro.oracle.max_iterations = budget;
          ro.oracle.verify = false;
          const auto start = Clock::now();
          const ocp::OracleSolution s = learning::Refine(robot_, nn, &ws, ro);
          time += Seconds(start);
          if (s.trajectory && s.status != ocp::SolveStatus::kFailed)
            energy = std::min(energy, s.energy.energy_j);
        }
        model_saving.push_back(Saving(t.prior_energy, energy));
        ocp_saving.push_back(Saving(t.prior_energy, t.ocp_energy));
        times.push_back(time);
        if (time <= t.task.tf / 10.0) ++within;
      }
      const double share = 100 * Mean(model_saving) / Mean(ocp_saving);
      table.AddRow({budget, static_cast<int>(times.size()), share, 1e3 * Quantile(times, 0.5),
                    100.0 * within / std::max<size_t>(1, times.size())});
      series.x.push_back(budget);
      series.y.push_back(share);
    }
    panel.series.push_back(series);
    plot.panels.push_back(panel);
    Print(table, "refine");
    Check(RenderLinePlot(plot, results_, "refine"), log_);
  }

  void ActiveLearning() {
    if (outside_.size() < static_cast<size_t>(o_.al_k)) return;
    std::vector<ocp::Task> pool;
    for (const EvalTask& t : outside_) pool.push_back(t.task);
    Table table({"model",
                 "task",
                 {"uncertainty_before", "%.3g"},
                 {"uncertainty_after", "%.3g"},
                 {"saving_before_%", "%.2f"},
                 {"saving_after_%", "%.2f"},
                 {"OCP_%", "%.2f"},
                 {"paper_before_%", "%.2f"},
                 {"paper_after_%", "%.2f"},
                 {"paper_OCP_%", "%.2f"}},
                system_ + ": active learning, the " + std::to_string(o_.al_k) +
                    " most uncertain outside tasks added (Table IV)");
    for (bool gp : {true, false}) {
      learning::ActiveLearningOptions al;
      al.k = o_.al_k;
      al.sample_rate_hz = config_.sample_rate_hz;
      al.planner.samples = s_.gp_samples;
      al.oracle = config_.oracle;
      al.oracle.verify = false;
      al.threads = o_.threads;
      al.fine_tune.weight_decay = s_.weight_decay;
      al.fine_tune.max_samples_per_trajectory = s_.samples_per_trajectory;
      al.fine_tune.test_interval = s_.test_interval;
      al.refit.inducing = s_.inducing;
      al.refit.max_iterations = s_.gp_iterations;
      // Add and refit: from the current hyperparameters, with inducing points at the new rows
      // the current ones explain worst (without them far tasks would reduce no variance).
      al.refit.warm_start = true;
      al.refit.added_inducing = 5 * o_.al_k;
      learning::ResidualDataset train = train_, test = test_;
      learning::NnEnsemble nn = models_.nn;
      learning::GpRegressor g = models_.gp;
      // Savings on the pool before.
      const learning::Planner before = gp ? learning::Planner(robot_.model, g, al.planner)
                                          : learning::Planner(robot_.model, nn, al.planner);
      learning::PlannerWorkspace before_ws(before);
      std::vector<double> pre(pool.size());
      for (size_t k = 0; k < pool.size(); ++k) {
        const PlanOutcome r = PlanOnce(before, &before_ws, pool[k]);
        pre[k] = 100 * Saving(outside_[k].prior_energy, r.best_energy);
      }
      const learning::ActiveLearningReport rep =
          gp ? learning::ActiveLearn(robot_, pool, al, &g, &train, &test)
             : learning::ActiveLearn(robot_, pool, al, &nn, &train, &test);
      const learning::Planner after = gp ? learning::Planner(robot_.model, g, al.planner)
                                         : learning::Planner(robot_.model, nn, al.planner);
      learning::PlannerWorkspace after_ws(after);
      for (int k : rep.picked) {
        const PlanOutcome r = PlanOnce(after, &after_ws, pool[k]);
        const bool paper = system_ == "pendulum";
        table.AddRow(
            {gp ? "GP" : "NN (fine-tuned)", k, rep.uncertainty_before[k], rep.uncertainty_after[k],
             pre[k], 100 * Saving(outside_[k].prior_energy, r.best_energy),
             100 * Saving(outside_[k].prior_energy, outside_[k].ocp_energy),
             paper ? Cell(gp ? 2.98 : 17.63) : Cell(), paper ? Cell(gp ? 50.93 : 49.65) : Cell(),
             paper ? Cell(gp ? 53.84 : 55.46) : Cell()});
      }
    }
    Print(table, "active_learning");
  }

  void Examples() {
    ocp::OracleOptions oo = config_.oracle;
    oo.verify = false;
    const ocp::MinEnergyOracle oracle(robot_, oo);
    const learning::Planner nn = MakePlanner(false, false), gp = MakePlanner(true, false);
    learning::PlannerWorkspace nn_ws(nn), gp_ws(gp);
    const int n = robot_.model.nv();
    for (const std::string set : {"inside", "outside"}) {
      const std::vector<EvalTask>& tasks = set == "inside" ? inside_ : outside_;
      if (tasks.empty()) continue;
      const ocp::Task& task = tasks.front().task;
      const ocp::OracleSolution s = oracle.Solve(task);
      if (nn.Plan(task, &nn_ws) != learning::PlanStatus::kOk ||
          gp.Plan(task, &gp_ws) != learning::PlanStatus::kOk)
        continue;
      const auto traj_nn = learning::CandidateTrajectory(nn, &nn_ws, nn_ws.result.returned);
      const auto traj_gp = learning::CandidateTrajectory(gp, &gp_ws, gp_ws.result.returned);
      const ocp::ResidualSplineTrajectory prior(task, 5, 1);
      LinePlot plot;
      plot.title = system_ + ": example " + set + " task";
      plot.columns = n > 3 ? 3 : n;
      for (int j = 0; j < n; ++j) {
        Panel panel{"joint " + std::to_string(j + 1), "t (s)", "q (rad)", false, {}};
        const std::vector<std::pair<std::string, const ocp::Trajectory*>> lines = {
            {"cubic prior", &prior},
            {"OCP", s.trajectory.get()},
            {"NN", traj_nn.get()},
            {"GP", traj_gp.get()}};
        for (const auto& [name, traj] : lines) {
          Series series{name, {}, {}};
          Eigen::VectorXd q(n), v(n), a(n);
          for (int k = 0; k <= 100; ++k) {
            const double t = task.tf * k / 100.0;
            traj->Evaluate(t, q, v, a);
            series.x.push_back(t);
            series.y.push_back(q(j));
          }
          panel.series.push_back(series);
        }
        plot.panels.push_back(panel);
      }
      Check(RenderLinePlot(plot, results_, "example_" + set), log_);
    }
  }

  std::string system_;
  ReproduceOptions o_;
  std::ostream& out_;
  std::ostream& log_;
  Settings s_;
  fs::path root_;
  std::string results_;
  ocp::DatasetConfig config_;
  dynamics::Robot robot_;
  learning::ResidualDataset train_, test_;
  Models models_;
  std::vector<EvalTask> inside_, outside_, grid_;
  bool failed_ = false;
};

}  // namespace

int Reproduce(const std::string& system, const ReproduceOptions& options, std::ostream& out,
              std::ostream& log) {
  Chain chain(system, options, out, log);
  return chain.Run();
}

}  // namespace ecotraj::experiments
