// A short end-to-end `ecotraj reproduce --quick` on a tiny pendulum config, and what it writes:
// every table's CSV has its columns and one row per model and set, the Markdown beside it and
// the printed tables say the same, and the values mean what reproduce.h says they mean — counts
// follow from the config and the dataset files, the residual models' boundary error is at
// machine precision while the naive models' is not, the OCP saves energy on its own tasks,
// means and shares are recomputed from per_task.csv and the dataset's energies, times are
// positive; the PNGs are whole images; a second run reuses the dataset and the models; unknown
// systems are refused.
// (Over 500 lines: one reproduce run is checked table by table.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "ecotraj/experiments/reproduce/progress.h"
#include "ecotraj/ocp/ipopt/ipopt_oracle.h"
#include "tests/common/files.h"
#include "tests/common/gnuplot.h"
#include "tests/common/json.h"
#include "tests/common/png.h"
#include "tests/common/tables.h"
#include "tests/experiments/cli/run_cli.h"

namespace ecotraj::cli {
namespace {

namespace fs = std::filesystem;
using test::TextTable;

// 3 x 3 grid of q0, qf in [-pi/4, pi/4] without q0 = qf (6 pairs), tf 1.0 and 1.5 s, 20 Hz:
// 12 trajectories of 21 and 31 rows; 4 tasks in each evaluation set.
constexpr const char* kConfig = R"({
    "format": "ecotraj-dataset-config", "version": 1, "system": "pendulum", "robot": "pendulum",
    "sample_rate_hz": 20, "tf_s": {"range": [1.0, 1.5], "samples": 2}, "space": "joint",
    "start": [{"range": ["-pi/4", "pi/4"], "samples": 3}],
    "goal": [{"range": ["-pi/4", "pi/4"], "samples": 3}],
    "requirements": [{"type": "not_equal", "index": 0}],
    "evaluation": {"inside": {"count": 4, "seed": 1},
                   "outside": {"count": 4, "seed": 2, "margin": "pi/4", "tf_margin_s": 0.25}}})";
constexpr double kRateHz = 20.0;
constexpr int kGridTrajectories = 12, kGridSamples = 6 * 21 + 6 * 31;
constexpr int kBcTasks = 200, kAlK = 2;
// --quick (reproduce.h): 3 ensemble members, 20 inducing points.
constexpr int kMembers = 3, kInducing = 20;

// The converged tasks of one dataset folder, in the order reproduce reads them (meta.json).
struct TaskSet {
  std::vector<double> tf, ocp_saving;  ///< ocp_saving: 100 (E_prior - E) / |E_prior|
  int trajectories = 0, failed = 0, samples = 0;
};

TaskSet ReadTaskSet(const fs::path& dir) {
  TaskSet set;
  const nlohmann::json meta = test::ParseJson(test::ReadBytes(dir / "meta.json"));
  for (const nlohmann::json& t : meta.at("trajectories")) {
    ++set.trajectories;
    if (t.at("status") != "converged") {
      ++set.failed;
      continue;
    }
    set.tf.push_back(t.at("tf").get<double>());
    const double prior = t.at("prior_energy_j").get<double>(), energy = t.at("energy_j");
    set.ocp_saving.push_back(100 * (prior - energy) / std::abs(prior));
  }
  set.samples = static_cast<int>(test::ReadCsvFile(dir / "samples.csv").num_rows());
  return set;
}

double Mean(const std::vector<double>& x) {
  double s = 0;
  for (double v : x) s += v;
  return s / x.size();
}

// Relative closeness for values recomputed from other files.
void ExpectClose(double actual, double expected, double relative, const std::string& what) {
  EXPECT_NEAR(actual, expected, relative * std::max(1.0, std::abs(expected))) << what;
}

// The results of one `reproduce` run.
class Results {
 public:
  Results(fs::path dir, std::string out) : dir_(std::move(dir)), out_(std::move(out)) {}

  // NAME.csv with exactly `columns`; NAME.md holds the same header, row count and text cells,
  // and is what the run printed.
  TextTable Table(const std::string& name, const std::vector<std::string>& columns) const {
    SCOPED_TRACE(name);
    const TextTable csv = test::ReadCsvFile(dir_ / (name + ".csv"));
    EXPECT_EQ(csv.header, columns);
    const std::string md_text = test::ReadBytes(dir_ / (name + ".md"));
    const TextTable md = test::ParseMarkdownTable(md_text);
    EXPECT_EQ(md.header, csv.header);
    EXPECT_FALSE(md.title.empty());
    EXPECT_EQ(md.num_rows(), csv.num_rows());
    for (std::size_t r = 0; r < std::min(md.num_rows(), csv.num_rows()); ++r) {
      for (std::size_t c = 0; c < std::min(md.header.size(), csv.header.size()); ++c) {
        if (test::IsNumber(csv.rows[r][c])) continue;  // numbers are shown in the column format
        EXPECT_EQ(md.rows[r][c], csv.rows[r][c]) << "row " << r + 1 << " column " << c + 1;
      }
    }
    EXPECT_NE(out_.find(md_text), std::string::npos) << name << ".md was not printed";
    return csv;
  }
  const fs::path& dir() const { return dir_; }

 private:
  fs::path dir_;
  std::string out_;
};

// ---- the tables --------------------------------------------------------------------------

// `generated`: made in this run (else found finished and reused).
void CheckDatasets(const Results& results, const TaskSet& grid, const TaskSet& inside,
                   const TaskSet& outside, bool generated) {
  SCOPED_TRACE(generated ? "datasets" : "datasets (reused)");
  const TextTable t = results.Table("datasets", {"set", "trajectories", "samples", "failed",
                                                 "time_s", "paper_trajectories", "paper_samples"});
  ASSERT_EQ(t.num_rows(), 3u);
  EXPECT_EQ(grid.trajectories, kGridTrajectories);
  EXPECT_EQ(grid.samples, kGridSamples);
  const TaskSet* sets[3] = {&grid, &inside, &outside};
  const char* names[3] = {"grid", "inside", "outside"};
  for (std::size_t r = 0; r < 3; ++r) {
    EXPECT_EQ(t.Cell(r, "set"), names[r]);
    EXPECT_EQ(t.Number(r, "trajectories"), sets[r]->trajectories) << names[r];
    EXPECT_EQ(t.Number(r, "samples"), sets[r]->samples) << names[r];
    EXPECT_EQ(t.Number(r, "failed"), 0) << names[r];
    EXPECT_EQ(sets[r]->failed, 0) << names[r];
    if (generated) {
      EXPECT_GT(t.Number(r, "time_s"), 0.0) << names[r];
    } else {
      EXPECT_GE(t.Number(r, "time_s"), 0.0) << names[r];
    }
    // One row per sample at the rate from t = 0 to tf inclusive.
    int rows = 0;
    for (double tf : sets[r]->tf) rows += static_cast<int>(std::ceil(tf * kRateHz - 1e-9)) + 1;
    EXPECT_EQ(rows, sets[r]->samples) << names[r];
  }
  EXPECT_EQ(inside.trajectories, 4);
  EXPECT_EQ(outside.trajectories, 4);
  EXPECT_EQ(t.Number(0, "paper_trajectories"), 8);
  EXPECT_EQ(t.Number(0, "paper_samples"), 808);
  for (std::size_t r = 1; r < 3; ++r) {
    EXPECT_EQ(t.Cell(r, "paper_trajectories"), "");
    EXPECT_EQ(t.Cell(r, "paper_samples"), "");
  }
}

// The spread of the regressors' target over the whole dataset: sqrt(sum (x - mean)^2 / size)
// over the columns `prefix`_1.._n of samples.csv.
double Spread(const TextTable& samples, const std::string& prefix) {
  double sum = 0;
  int count = 0;
  for (int j = 1; samples.HasColumn(prefix + "_" + std::to_string(j)); ++j) {
    const std::vector<double> x = samples.Numbers(prefix + "_" + std::to_string(j));
    const double mean = Mean(x);
    for (double v : x) sum += (v - mean) * (v - mean);
    count += static_cast<int>(x.size());
  }
  return std::sqrt(sum / count);
}

void CheckTraining(const Results& results, const fs::path& dataset, bool reused) {
  SCOPED_TRACE(reused ? "training (reused)" : "training");
  const TextTable t =
      results.Table("training", {"model", "members_or_inducing", "train_time_s", "train_rmse_rad",
                                 "test_rmse_rad", "test_rmse_share_%", "reused"});
  ASSERT_EQ(t.num_rows(), 5u);
  const TextTable samples = test::ReadCsvFile(dataset / "samples.csv");
  const char* names[5] = {"nn", "nn-energy", "naive-nn", "gp", "naive-gp"};
  for (std::size_t r = 0; r < 5; ++r) {
    const std::string name = names[r];
    EXPECT_EQ(t.Cell(r, "model"), name);
    EXPECT_EQ(t.Number(r, "members_or_inducing"),
              name.find("nn") != std::string::npos ? kMembers : kInducing);
    EXPECT_EQ(t.Cell(r, "reused"), reused ? "yes" : "no") << name;
    if (reused) {
      for (const char* column :
           {"train_time_s", "train_rmse_rad", "test_rmse_rad", "test_rmse_share_%"}) {
        EXPECT_EQ(t.Cell(r, column), "") << name << " " << column;
      }
      continue;
    }
    EXPECT_GT(t.Number(r, "train_time_s"), 0.0) << name;
    const double train = t.Number(r, "train_rmse_rad"), test = t.Number(r, "test_rmse_rad");
    EXPECT_TRUE(std::isfinite(train) && train > 0) << name;
    EXPECT_TRUE(std::isfinite(test) && test > 0) << name;
    const double spread = Spread(samples, name.rfind("naive", 0) == 0 ? "q" : "residual");
    ExpectClose(t.Number(r, "test_rmse_share_%"), 100 * test / spread, 1e-9,
                name + ": share = test RMSE / spread of the target");
  }
}

void CheckSavings(const Results& results, const TaskSet& inside, const TaskSet& outside) {
  SCOPED_TRACE("savings");
  const TextTable t = results.Table(
      "savings", {"set", "tasks", "OCP_%", "NN_%", "muNN_%", "GP_%", "muGP_%", "NN_share_%",
                  "GP_share_%", "NN_polished_share_%", "GP_polished_share_%", "NNe_share_%",
                  "NNe_polished_share_%", "max_score_error", "paper_OCP_%", "paper_NN_%",
                  "paper_muNN_%", "paper_GP_%", "paper_muGP_%"});
  const TextTable per_task = test::ReadCsvFile(results.dir() / "per_task.csv");
  EXPECT_EQ(per_task.header,
            (std::vector<std::string>{"set", "task", "ocp_saving", "nn_saving", "mu_nn_saving",
                                      "gp_saving", "mu_gp_saving", "nn_uncertainty",
                                      "gp_uncertainty", "nn_score_error", "gp_score_error",
                                      "nn_polished_saving", "gp_polished_saving", "nne_saving",
                                      "nne_polished_saving", "nne_score_error"}));
  ASSERT_EQ(t.num_rows(), 2u);
  ASSERT_EQ(per_task.num_rows(), inside.tf.size() + outside.tf.size());
  const double paper[2][5] = {{28.5, 25.8, 25.2, 21.8, 18.5}, {31.6, 6.8, 5.0, 2.8, 0.4}};
  std::size_t row = 0;  // of per_task.csv
  for (std::size_t r = 0; r < 2; ++r) {
    const std::string set = r == 0 ? "inside" : "outside";
    SCOPED_TRACE(set);
    const TaskSet& tasks = r == 0 ? inside : outside;
    EXPECT_EQ(t.Cell(r, "set"), set);
    EXPECT_EQ(t.Number(r, "tasks"), tasks.tf.size());
    // ocp, nn, mu_nn, gp, mu_gp, nn_polished, gp_polished, nne, nne_polished
    std::vector<double> column[9];
    double max_score_error = 0;
    for (std::size_t k = 0; k < tasks.tf.size(); ++k, ++row) {
      const std::string where = set + " task " + std::to_string(k);
      EXPECT_EQ(per_task.Cell(row, "set"), set);
      EXPECT_EQ(per_task.Cell(row, "task"), std::to_string(k));
      // per_task.csv has 10 significant digits.
      const double ocp = per_task.Number(row, "ocp_saving");
      ExpectClose(ocp, tasks.ocp_saving[k], 1e-8, where + ": OCP saving from meta.json");
      EXPECT_GE(ocp, 0.0) << where << ": the OCP's optimum above the cubic prior";
      column[0].push_back(ocp);
      int c = 1;
      for (const char* name :
           {"nn_saving", "mu_nn_saving", "gp_saving", "mu_gp_saving", "nn_polished_saving",
            "gp_polished_saving", "nne_saving", "nne_polished_saving"}) {
        column[c].push_back(per_task.Number(row, name));
        EXPECT_TRUE(std::isfinite(column[c].back())) << where << " " << name;
        ++c;
      }
      for (const std::string model : {"nn", "gp"}) {
        const double best = per_task.Number(row, model + "_saving"),
                     mean = per_task.Number(row, "mu_" + model + "_saving"),
                     polished = per_task.Number(row, model + "_polished_saving"),
                     score_error = per_task.Number(row, model + "_score_error"),
                     uncertainty = per_task.Number(row, model + "_uncertainty");
        EXPECT_TRUE(score_error >= 0 && score_error < 1) << where << " " << model;
        EXPECT_TRUE(uncertainty >= 0 && std::isfinite(uncertainty)) << where << " " << model;
        max_score_error = std::max(max_score_error, score_error);
        // The polished plan never scores above the best candidate, and scores are within
        // score_error of the energies: E_polished <= E_best (1 + e) / (1 - e).
        const double slack = 100 * (1 - best / 100) * 2 * score_error / (1 - score_error);
        EXPECT_GE(polished, best - slack - 1e-7) << where << " " << model;
        // The best candidate scores no higher than the mean (one of the candidates); the mean's
        // own score error is not reported, allow 1e-3 of its energy.
        EXPECT_GE(best, mean - 100 * (1 - mean / 100) * 1e-3 - 1e-7) << where << " " << model;
      }
      {  // the energy-trained ensemble: the same bound on its polished plan
        const double best = per_task.Number(row, "nne_saving"),
                     polished = per_task.Number(row, "nne_polished_saving"),
                     score_error = per_task.Number(row, "nne_score_error");
        EXPECT_TRUE(score_error >= 0 && score_error < 1) << where << " nne";
        max_score_error = std::max(max_score_error, score_error);
        const double slack = 100 * (1 - best / 100) * 2 * score_error / (1 - score_error);
        EXPECT_GE(polished, best - slack - 1e-7) << where << " nne";
      }
    }
    const double ocp_mean = t.Number(r, "OCP_%");
    ExpectClose(ocp_mean, Mean(column[0]), 1e-8, "OCP_% = mean of per_task");
    ExpectClose(ocp_mean, Mean(tasks.ocp_saving), 1e-12, "OCP_% = mean over meta.json");
    const char* means[4] = {"NN_%", "muNN_%", "GP_%", "muGP_%"};
    for (int c = 0; c < 4; ++c) {
      ExpectClose(t.Number(r, means[c]), Mean(column[c + 1]), 1e-8, means[c]);
    }
    // share = mean saving of the model / mean saving of the OCP.
    ExpectClose(t.Number(r, "NN_share_%"), 100 * t.Number(r, "NN_%") / ocp_mean, 1e-12,
                "NN_share_%");
    ExpectClose(t.Number(r, "GP_share_%"), 100 * t.Number(r, "GP_%") / ocp_mean, 1e-12,
                "GP_share_%");
    ExpectClose(t.Number(r, "NN_polished_share_%"), 100 * Mean(column[5]) / ocp_mean, 1e-8,
                "NN_polished_share_%");
    ExpectClose(t.Number(r, "GP_polished_share_%"), 100 * Mean(column[6]) / ocp_mean, 1e-8,
                "GP_polished_share_%");
    ExpectClose(t.Number(r, "NNe_share_%"), 100 * Mean(column[7]) / ocp_mean, 1e-8, "NNe_share_%");
    ExpectClose(t.Number(r, "NNe_polished_share_%"), 100 * Mean(column[8]) / ocp_mean, 1e-8,
                "NNe_polished_share_%");
    EXPECT_NEAR(t.Number(r, "max_score_error"), max_score_error, 1e-9 * max_score_error + 1e-300);
    const char* papers[5] = {"paper_OCP_%", "paper_NN_%", "paper_muNN_%", "paper_GP_%",
                             "paper_muGP_%"};
    for (int c = 0; c < 5; ++c) EXPECT_EQ(t.Number(r, papers[c]), paper[r][c]) << papers[c];
  }
}

void CheckAblation(const Results& results, const TaskSet& grid, const TaskSet& inside,
                   const TaskSet& outside) {
  SCOPED_TRACE("ablation");
  const TextTable t = results.Table("ablation", {"model", "set", "tasks", "mean_boundary_error_rad",
                                                 "max_boundary_error_rad", "paper_mean_rad"});
  ASSERT_EQ(t.num_rows(), 12u);
  std::size_t r = 0;
  for (const std::string model : {"NN", "naive NN", "GP", "naive GP"}) {
    const bool naive = model.rfind("naive", 0) == 0;
    for (const std::string set : {"training", "inside", "outside"}) {
      const std::string where = model + " " + set;
      EXPECT_EQ(t.Cell(r, "model"), model);
      EXPECT_EQ(t.Cell(r, "set"), set);
      const TaskSet& tasks = set == "training" ? grid : set == "inside" ? inside : outside;
      EXPECT_EQ(t.Number(r, "tasks"), tasks.tf.size()) << where;
      const double mean = t.Number(r, "mean_boundary_error_rad"),
                   max = t.Number(r, "max_boundary_error_rad");
      EXPECT_TRUE(mean >= 0 && mean <= max) << where;
      if (naive) {
        // Larger than the residual model's worst on the same tasks (the row 3 above).
        EXPECT_GT(mean, t.Number(r - 3, "max_boundary_error_rad")) << where;
        EXPECT_GT(mean, 1e-6) << where;
      } else {
        EXPECT_LE(max, 1e-9) << where;
      }
      if (naive && set == "training") {
        EXPECT_EQ(t.Number(r, "paper_mean_rad"), model == "naive NN" ? 0.2 : 0.3);
      } else {
        EXPECT_EQ(t.Cell(r, "paper_mean_rad"), "") << where;
      }
      ++r;
    }
  }
}

void CheckBoundary(const Results& results, int bc_tasks) {
  SCOPED_TRACE("boundary");
  const TextTable t = results.Table(
      "boundary",
      {"model", "set", "tasks", "planned", "max_boundary_error", "mean_boundary_error", "target"});
  ASSERT_EQ(t.num_rows(), 8u);
  std::size_t r = 0;
  for (const std::string model : {"NN", "GP", "naive NN", "naive GP"}) {
    const bool naive = model.rfind("naive", 0) == 0;
    for (const std::string set : {"inside", "far outside"}) {
      const std::string where = model + " " + set;
      EXPECT_EQ(t.Cell(r, "model"), model);
      EXPECT_EQ(t.Cell(r, "set"), set);
      EXPECT_EQ(t.Number(r, "tasks"), bc_tasks) << where;
      // Every random task is valid (within the limits, tf below the planner's maximum).
      EXPECT_EQ(t.Number(r, "planned"), bc_tasks) << where;
      const double worst = t.Number(r, "max_boundary_error"),
                   mean = t.Number(r, "mean_boundary_error");
      EXPECT_TRUE(mean >= 0 && mean <= worst) << where;
      if (naive) {
        EXPECT_GT(worst, 1e-6) << where;
        // The residual model of the same kind on the same tasks is 4 rows above.
        EXPECT_GT(mean, t.Number(r - 4, "max_boundary_error")) << where;
        EXPECT_EQ(t.Cell(r, "target"), "") << where;
      } else {
        EXPECT_LE(worst, 1e-12) << where;
        EXPECT_EQ(t.Cell(r, "target"), "<= 1e-12") << where;
      }
      ++r;
    }
  }
}

void CheckTiming(const Results& results, const TaskSet& inside, const TaskSet& outside) {
  SCOPED_TRACE("timing");
  const TextTable t =
      results.Table("timing", {"method", "tasks", "median_ms", "p95_ms", "max_ms",
                               "speed_up_vs_oracle", "limit_tf/10_ms", "output_err_q_rad",
                               "output_err_v_rad/s", "output_err_a_rad/s2"});
  ASSERT_EQ(t.num_rows(), 7u);
  const std::string nn = "NN ensemble, " + std::to_string(kMembers) + " members",
                    gp = "GP, 5 samples";
  const std::vector<std::string> methods = {"oracle (Ceres)",           nn, nn + ", exact output",
                                            nn + ", no polish (paper)", gp, gp + ", exact output",
                                            gp + ", no polish (paper)"};
  const std::size_t tasks = inside.tf.size() + outside.tf.size();
  std::vector<double> tf = inside.tf;
  tf.insert(tf.end(), outside.tf.begin(), outside.tf.end());
  const double limit_ms = 1e3 * *std::min_element(tf.begin(), tf.end()) / 10;
  const double oracle_ms = t.Number(0, "median_ms");
  for (std::size_t r = 0; r < t.num_rows(); ++r) {
    const std::string& method = methods[r];
    EXPECT_EQ(t.Cell(r, "method"), method);
    // The oracle on up to 10 tasks of each set; each planner 3 times over all of them.
    EXPECT_EQ(t.Number(r, "tasks"), r == 0 ? std::min<std::size_t>(inside.tf.size(), 10) +
                                                 std::min<std::size_t>(outside.tf.size(), 10)
                                           : 3 * tasks)
        << method;
    const double median = t.Number(r, "median_ms"), p95 = t.Number(r, "p95_ms"),
                 max = t.Number(r, "max_ms");
    EXPECT_GT(median, 0.0) << method;
    EXPECT_LE(median, p95) << method;
    EXPECT_LE(p95, max) << method;
    ExpectClose(t.Number(r, "speed_up_vs_oracle"), oracle_ms / median, 1e-12, method);
    ExpectClose(t.Number(r, "limit_tf/10_ms"), limit_ms, 1e-12, method + ": shortest tf / 10");
    // Output errors of the interpolated output: for the planners as shipped only.
    const bool shipped = r == 1 || r == 4;
    for (const char* column : {"output_err_q_rad", "output_err_v_rad/s", "output_err_a_rad/s2"}) {
      if (shipped) {
        const double e = t.Number(r, column);
        EXPECT_TRUE(e >= 0 && std::isfinite(e)) << method << " " << column;
      } else {
        EXPECT_EQ(t.Cell(r, column), "") << method << " " << column;
      }
    }
  }
  EXPECT_NE(test::ParseMarkdownTable(test::ReadBytes(results.dir() / "timing.md"))
                .title.find(std::to_string(static_cast<int>(kRateHz)) + " Hz output"),
            std::string::npos);
}

// The planners beside IPOPT and the oracle (built with IPOPT only): on the first 2 tasks of each
// set (--quick), the cold solves converge and agree with the oracle, the warm ones too, and the
// ratios are those of the medians.
void CheckTimingVsIpopt(const Results& results, const TaskSet& inside, const TaskSet& outside) {
  SCOPED_TRACE("timing_vs_ipopt");
  if (!ecotraj::ocp::IpoptAvailable()) {
    EXPECT_FALSE(fs::exists(results.dir() / "timing_vs_ipopt.csv"));
    return;
  }
  const TextTable t = results.Table(
      "timing_vs_ipopt", {"method", "tasks", "converged", "median_ms", "p95_ms",
                          "speed_up_vs_ipopt", "speed_up_vs_oracle", "max_dE/E_vs_oracle"});
  ASSERT_EQ(t.num_rows(), 6u);
  const std::vector<std::string> methods = {"IPOPT, cold",
                                            "IPOPT, warm from the NN plan",
                                            "oracle (Ceres), cold",
                                            "oracle, warm from the NN plan (refine)",
                                            "NN ensemble, " + std::to_string(kMembers) + " members",
                                            "GP, 5 samples"};
  const double tasks =
      std::min<std::size_t>(inside.tf.size(), 2) + std::min<std::size_t>(outside.tf.size(), 2);
  const double ipopt_ms = t.Number(0, "median_ms"), oracle_ms = t.Number(2, "median_ms");
  for (std::size_t r = 0; r < t.num_rows(); ++r) {
    const std::string& method = methods[r];
    EXPECT_EQ(t.Cell(r, "method"), method);
    EXPECT_EQ(t.Number(r, "tasks"), tasks) << method;  // every tiny task plans
    const double median = t.Number(r, "median_ms"), p95 = t.Number(r, "p95_ms");
    EXPECT_GT(median, 0.0) << method;
    EXPECT_LE(median, p95) << method;
    ExpectClose(t.Number(r, "speed_up_vs_ipopt"), ipopt_ms / median, 1e-12, method);
    ExpectClose(t.Number(r, "speed_up_vs_oracle"), oracle_ms / median, 1e-12, method);
    const bool solver = r < 4;
    if (solver) {
      EXPECT_EQ(t.Number(r, "converged"), tasks) << method;
    } else {
      EXPECT_EQ(t.Cell(r, "converged"), "") << method;
    }
    if (solver && r != 2) {  // the pendulum's optima agree to about 1e-5
      const double e = t.Number(r, "max_dE/E_vs_oracle");
      EXPECT_TRUE(e >= 0 && e < 1e-3) << method << ": " << e;
    } else {
      EXPECT_EQ(t.Cell(r, "max_dE/E_vs_oracle"), "") << method;
    }
  }
  EXPECT_NE(test::ParseMarkdownTable(test::ReadBytes(results.dir() / "timing_vs_ipopt.md"))
                .title.find("2-3 orders of magnitude"),
            std::string::npos);
}

void CheckRefine(const Results& results, const TaskSet& inside) {
  SCOPED_TRACE("refine");
  const TextTable t = results.Table(
      "refine", {"budget_iterations", "tasks", "NNe_share_%", "median_time_ms", "within_tf/10_%"});
  const std::vector<int> budgets = {0, 1, 2, 3, 5, 10, 20};
  ASSERT_EQ(t.num_rows(), budgets.size());
  // --quick: the first 3 inside tasks. Budget 0 is the energy-trained NN planner as shipped: its
  // share is its polished share over those tasks, recomputed from per_task.csv.
  const std::size_t count = std::min<std::size_t>(inside.tf.size(), 3);
  const TextTable per_task = test::ReadCsvFile(results.dir() / "per_task.csv");
  std::vector<double> polished, ocp;
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t row = per_task.Find({{"set", "inside"}, {"task", std::to_string(k)}});
    polished.push_back(per_task.Number(row, "nne_polished_saving"));
    ocp.push_back(per_task.Number(row, "ocp_saving"));
  }
  const double share0 = t.Number(0, "NNe_share_%");
  ExpectClose(share0, 100 * Mean(polished) / Mean(ocp), 1e-8, "share at budget 0");
  for (std::size_t r = 0; r < t.num_rows(); ++r) {
    const std::string where = "budget " + std::to_string(budgets[r]);
    EXPECT_EQ(t.Number(r, "budget_iterations"), budgets[r]);
    EXPECT_EQ(t.Number(r, "tasks"), count) << where;
    // A refined trajectory is used only when it is better.
    EXPECT_GE(t.Number(r, "NNe_share_%"), share0 * (1 - 1e-12)) << where;
    EXPECT_TRUE(std::isfinite(t.Number(r, "NNe_share_%"))) << where;
    EXPECT_GT(t.Number(r, "median_time_ms"), 0.0) << where;
    const double within = t.Number(r, "within_tf/10_%");
    EXPECT_TRUE(within >= 0 && within <= 100) << where;
  }
}

void CheckActiveLearning(const Results& results, const TaskSet& outside) {
  SCOPED_TRACE("active_learning");
  const TextTable t =
      results.Table("active_learning",
                    {"model", "task", "uncertainty_before", "uncertainty_after", "saving_before_%",
                     "saving_after_%", "OCP_%", "paper_before_%", "paper_after_%", "paper_OCP_%"});
  ASSERT_EQ(t.num_rows(), 2u * kAlK);
  for (int m = 0; m < 2; ++m) {
    const bool gp = m == 0;
    std::set<int> picked;
    for (int i = 0; i < kAlK; ++i) {
      const std::size_t r = m * kAlK + i;
      const std::string where = "row " + std::to_string(r + 1);
      EXPECT_EQ(t.Cell(r, "model"), gp ? "GP" : "NN (fine-tuned)");
      const double task = t.Number(r, "task");
      ASSERT_TRUE(task >= 0 && task < outside.tf.size()) << where;
      picked.insert(static_cast<int>(task));
      const double before = t.Number(r, "uncertainty_before");
      EXPECT_TRUE(before > 0 && std::isfinite(before)) << where;
      const double after = t.Number(r, "uncertainty_after");
      EXPECT_TRUE(after >= 0 && std::isfinite(after)) << where;
      // Most uncertain first.
      if (i > 0) {
        EXPECT_LE(before, t.Number(r - 1, "uncertainty_before")) << where;
      }
      EXPECT_TRUE(std::isfinite(t.Number(r, "saving_before_%"))) << where;
      EXPECT_TRUE(std::isfinite(t.Number(r, "saving_after_%"))) << where;
      ExpectClose(t.Number(r, "OCP_%"), outside.ocp_saving[static_cast<std::size_t>(task)], 1e-12,
                  where + ": OCP saving from meta.json");
      EXPECT_EQ(t.Number(r, "paper_before_%"), gp ? 2.98 : 17.63);
      EXPECT_EQ(t.Number(r, "paper_after_%"), gp ? 50.93 : 49.65);
      EXPECT_EQ(t.Number(r, "paper_OCP_%"), gp ? 53.84 : 55.46);
    }
    EXPECT_EQ(picked.size(), static_cast<std::size_t>(kAlK)) << "a task picked twice";
  }
}

void CheckPlots(const Results& results, const std::string& log) {
  std::string message;
  switch (test::CheckGnuplot(&message)) {
    case test::Gnuplot::kMissingInCi:
      ADD_FAILURE() << message;
      return;
    case test::Gnuplot::kMissing:
      std::cout << "[  NOTE    ] " << message << "\n";
      return;
    case test::Gnuplot::kFound:
      break;
  }
  EXPECT_EQ(log.find("warning"), std::string::npos) << log;
  for (const std::string name :
       {"savings_violin", "savings", "timing", "refine", "example_inside", "example_outside"}) {
    test::PngInfo png;
    EXPECT_TRUE(test::IsPng(results.dir() / (name + ".png"), &png));
    EXPECT_GE(png.width, 300) << name;
    EXPECT_GE(png.height, 200) << name;
    EXPECT_GT(png.bytes, 4096u) << name << ".png is too small to hold a plot";
    EXPECT_FALSE(test::ReadBytes(results.dir() / (name + ".dat")).empty()) << name;
    EXPECT_NE(test::ReadBytes(results.dir() / (name + ".gp")).find(name + ".png"),
              std::string::npos)
        << name;
  }
}

TEST(Reproduce, TinyPendulumChainWritesTablesThatMeanWhatTheySay) {
  const test::TempDir dir("reproduce_test");
  fs::create_directories(dir.path() / "configs");
  test::WriteBytes(dir.path() / "configs" / "pendulum.json", kConfig);
  const testing::CliResult r = testing::RunCli(
      {"reproduce", "pendulum", "--out", dir / "out", "--configs", dir / "configs", "--quick",
       "--bc-tasks", std::to_string(kBcTasks), "--al-k", std::to_string(kAlK), "--threads", "2"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("Table III"), std::string::npos);
  const fs::path root = dir.path() / "out" / "pendulum";
  const Results results(root / "results", r.out);
  const TaskSet grid = ReadTaskSet(root / "dataset"), inside = ReadTaskSet(root / "dataset/inside"),
                outside = ReadTaskSet(root / "dataset/outside");
  CheckDatasets(results, grid, inside, outside, /*generated=*/true);
  CheckTraining(results, root / "dataset", /*reused=*/false);
  CheckSavings(results, inside, outside);
  CheckAblation(results, grid, inside, outside);
  CheckBoundary(results, kBcTasks);
  CheckTiming(results, inside, outside);
  CheckTimingVsIpopt(results, inside, outside);
  CheckRefine(results, inside);
  CheckActiveLearning(results, outside);
  CheckPlots(results, r.err);
  // Every phase that can take long reports its progress, ending at its total.
  std::vector<std::string> phases = {"pendulum dataset grid",
                                     "pendulum training nn",
                                     "pendulum training gp",
                                     "pendulum savings",
                                     "pendulum ablation",
                                     "pendulum boundary check",
                                     "pendulum timing",
                                     "pendulum refine",
                                     "pendulum active learning GP: pool",
                                     "pendulum active learning NN: pool"};
  if (ecotraj::ocp::IpoptAvailable()) phases.push_back("pendulum IPOPT comparison");
  for (const std::string& phase : phases) {
    const size_t last = r.err.rfind(phase);
    ASSERT_NE(last, std::string::npos) << phase << " in\n" << r.err;
    std::smatch count;
    const std::string rest = r.err.substr(last + phase.size());
    ASSERT_TRUE(std::regex_search(rest, count, std::regex("(\\d+)/(\\d+)"))) << phase;
    EXPECT_EQ(count[1], count[2]) << phase << ": the last report is not the end";
  }

  // A second run reuses the dataset and the models.
  const testing::CliResult again =
      testing::RunCli({"reproduce", "pendulum", "--out", dir / "out", "--configs", dir / "configs",
                       "--quick", "--bc-tasks", "50", "--al-k", "0"});
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(again.err.find("training nn"), std::string::npos) << again.err;
  const Results reused(root / "results", again.out);
  CheckDatasets(reused, grid, inside, outside, /*generated=*/false);
  CheckTraining(reused, root / "dataset", /*reused=*/true);
  CheckBoundary(reused, 50);
}

// Plain lines at every tenth of the work and at the end; on a terminal, one bar redrawn in place.
TEST(Progress, PlainLinesAtEveryTenthOrABar) {
  std::ostringstream plain;
  experiments::Progress lines(plain, "x grid", "tasks", /*tty=*/false);
  for (int done = 1; done <= 25; ++done) lines(done, 25);
  const std::string text = plain.str();
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 10) << text;
  for (int done : {3, 5, 8, 10, 13, 15, 18, 20, 23, 25}) {
    EXPECT_NE(text.find("x grid: " + std::to_string(done) + "/25 tasks, "), std::string::npos)
        << done << " in\n"
        << text;
  }
  EXPECT_EQ(text.find('\r'), std::string::npos);

  std::ostringstream terminal;
  experiments::Progress bar(terminal, "x grid", "tasks", /*tty=*/true);
  bar(1, 2);
  bar(2, 2);
  const std::string drawn = terminal.str();
  EXPECT_NE(drawn.find("\rx grid [###############...............] 1/2"), std::string::npos)
      << drawn;
  EXPECT_NE(drawn.find("\rx grid [##############################] 2/2"), std::string::npos)
      << drawn;
  EXPECT_EQ(drawn.back(), '\n');
  EXPECT_EQ(std::count(drawn.begin(), drawn.end(), '\n'), 1);
}

TEST(Reproduce, RefusesAnUnknownSystem) {
  const testing::CliResult r = testing::RunCli({"reproduce", "robot9", "--out", "/tmp/x"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown system 'robot9'"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace ecotraj::cli
