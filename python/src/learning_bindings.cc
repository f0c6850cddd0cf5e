// ecotraj.Dataset (ocp/dataset/), ecotraj.train and ecotraj.Model (learning/): the command
// line's `dataset` and `train` (experiments/cli/{dataset,train}_command.cc), whose option
// handling is repeated here in short.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "ecotraj/experiments/common/paper_settings.h"
#include "ecotraj/learning/gp_regressor.h"
#include "ecotraj/learning/model_file_error.h"
#include "ecotraj/learning/nn_ensemble.h"
#include "ecotraj/learning/planner/model_loading.h"
#include "ecotraj/learning/residual_dataset.h"
#include "ecotraj/ocp/dataset/config.h"
#include "ecotraj/ocp/dataset/evaluation_set.h"
#include "ecotraj/ocp/dataset/generate.h"
#include "ecotraj/ocp/dataset/grid.h"
#include "ecotraj/ocp/dataset/meta_file.h"
#include "ecotraj/ocp/dataset/samples_file.h"
#include "ecotraj/python/src/bindings.h"
#include "ecotraj/python/src/model.h"

namespace ecotraj::python {
namespace {

struct Dataset {
  std::string dir;
  std::shared_ptr<const learning::ResidualDataset> data;
  mutable std::optional<ocp::SampleRows> rows;  // samples.csv's columns, read on first use

  const ocp::SampleRows& Rows() const {
    if (!rows) {
      const std::string path = ocp::SamplesFilePath(dir);
      RethrowMissing(path, [&] { rows = ocp::ReadSamplesFile(path, data->nv).rows; });
    }
    return *rows;
  }
};

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MissingFile("cannot read '" + path + "'");
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

int DefaultThreads() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

py::dict SummaryDict(const ocp::DatasetSummary& s, const ocp::GridExpansion& tasks,
                     const std::string& dir) {
  py::dict d;
  d["dir"] = dir;
  d["trajectories"] = s.trajectories;
  d["samples"] = s.samples;
  d["failed"] = s.failed;
  d["skipped_poses"] = tasks.skipped.size();
  d["computed"] = s.computed;
  d["complete"] = s.complete;
  d["wall_time_s"] = s.wall_time_s;
  return d;
}

template <typename T>
T Given(const py::object& o, T fallback) {
  return o.is_none() ? fallback : o.cast<T>();
}

}  // namespace

void RegisterLearning(py::module_& m) {
  using D = Dataset;
  const auto ref = py::return_value_policy::reference_internal;
  py::class_<D, std::shared_ptr<D>>(
      m, "Dataset",
      "A residual dataset (samples.csv + meta.json, made by Dataset.generate or `ecotraj "
      "dataset`): the columns of samples.csv as arrays (read on first access), meta.json as a "
      "dict.")
      .def_static(
          "load",
          [](const std::string& dir) {
            auto d = std::make_shared<D>();
            d->dir = dir;
            RethrowMissing(dir, [&] {
              d->data =
                  std::make_shared<learning::ResidualDataset>(learning::LoadResidualDataset(dir));
            });
            return d;
          },
          py::arg("dir"),
          "Loads the dataset in folder `dir`, validated as for training. Raises ecotraj.Error "
          "(a ValueError) for a malformed file, FileNotFoundError for a folder that does not "
          "exist, each with the library's message.")
      .def_static(
          "generate",
          [](const std::string& config, const std::string& out, const py::object& robot_arg,
             const std::string& actuators, const py::object& threads_arg,
             const std::vector<std::string>& sets, const py::object& shard) {
            // As `ecotraj dataset`: a config path, or a shipped system's name.
            const bool path =
                config.find('/') != std::string::npos || config.find(".json") != std::string::npos;
            const std::string config_path =
                path ? config : ocp::DatasetConfigDirectory() + "/" + config + ".json";
            ocp::DatasetConfig c;
            RethrowMissing(config_path, [&] { c = ocp::ReadDatasetConfig(config_path); });
            std::shared_ptr<const dynamics::Robot> robot;
            if (robot_arg.is_none()) {
              robot = std::make_shared<dynamics::Robot>(dynamics::LoadRobot(c.robot, actuators));
            } else if (py::isinstance<py::str>(robot_arg)) {
              robot = std::make_shared<dynamics::Robot>(
                  dynamics::LoadRobot(robot_arg.cast<std::string>(), actuators));
            } else {
              robot = robot_arg.cast<std::shared_ptr<dynamics::Robot>>();
            }
            ocp::GenerateOptions options;
            options.threads = Given<int>(threads_arg, DefaultThreads());
            if (options.threads < 1) throw py::value_error("threads must be >= 1");
            if (!shard.is_none()) {
              const auto s = shard.cast<std::pair<int, int>>();
              options.shard_index = s.first;
              options.shard_count = s.second;
              std::string why;
              if (!options.IsValid(&why)) throw py::value_error(why);
            }
            if (sets.empty()) throw py::value_error("sets is empty (grid, inside, outside)");
            for (const std::string& s : sets) {
              if (s != "grid" && s != "inside" && s != "outside") {
                throw py::value_error("sets: unknown set '" + s + "' (grid, inside, outside)");
              }
            }
            py::dict summaries;
            for (const std::string& set : sets) {
              const std::string dir =
                  set == "grid" ? out : (std::filesystem::path(out) / set).string();
              ocp::GridExpansion tasks;
              ocp::DatasetSummary s;
              {
                py::gil_scoped_release release;
                if (set == "grid") {
                  tasks = ocp::ExpandGrid(c, *robot);
                } else {
                  const ocp::EvaluationSetConfig& e = set == "inside" ? c.inside : c.outside;
                  if (e.count == 0) continue;
                  tasks = ocp::DrawEvaluationSet(c, *robot, e);
                }
                s = ocp::GenerateDataset(c, *robot, tasks, dir, options);
              }
              summaries[py::str(set)] = SummaryDict(s, tasks, dir);
            }
            return summaries;
          },
          py::arg("config"), py::arg("out"), py::kw_only(), py::arg("robot") = py::none(),
          py::arg("actuators") = "", py::arg("threads") = py::none(),
          py::arg("sets") = std::vector<std::string>{"grid", "inside", "outside"},
          py::arg("shard") = py::none(),
          "Generates the residual dataset of a grid config (a path, or a shipped system's name "
          "such as \"pendulum\") into folder `out` and its evaluation sets into out/inside and "
          "out/outside, as `ecotraj dataset`: every task solved by the oracle and verified. "
          "robot: a Robot, a name or URDF path (default: the config's robot); threads: worker "
          "threads (default: all cores); sets: any of \"grid\", \"inside\", \"outside\"; "
          "shard=(i, N) computes only slice i of N. A finished dataset is reused. Returns a "
          "dict per set of dir, trajectories, samples, failed, skipped_poses, computed, "
          "complete, wall_time_s; load the result with Dataset.load(out). Releases the GIL.")
      .def_property_readonly(
          "dir", [](const D& d) { return d.dir; }, "The dataset's folder.")
      .def_property_readonly(
          "system", [](const D& d) { return d.data->system; }, "The system's name (meta.json).")
      .def_property_readonly(
          "robot", [](const D& d) { return d.data->robot; }, "The robot's name (meta.json).")
      .def_property_readonly(
          "n", [](const D& d) { return d.data->nv; }, "Number of joints.")
      .def_property_readonly(
          "hash", [](const D& d) { return d.data->hash; }, "Data hash of samples.csv.")
      .def("__len__", [](const D& d) { return d.data->size(); })
      .def_property_readonly(
          "meta",
          [](const D& d) {
            const std::string text = ReadText(ocp::MetaFilePath(d.dir));
            return py::module_::import("json").attr("loads")(text);
          },
          "meta.json as a dict (robot, identity, config, solver, counts, trajectories, ...).")
      .def_property_readonly(
          "inputs", [](const D& d) -> const Eigen::MatrixXd& { return d.data->inputs; }, ref,
          "The regressors' inputs (rows, 2n + 2): xi, q0, qf, tf.")
      .def_property_readonly(
          "traj",
          [](const D& d) {
            const std::vector<int>& t = d.Rows().traj;
            return py::array_t<int>(static_cast<py::ssize_t>(t.size()), t.data());
          },
          "Column traj (rows,): the trajectory id of each sample.")
      .def_property_readonly(
          "xi", [](const D& d) -> const Eigen::VectorXd& { return d.Rows().xi; }, ref,
          "Column xi = t / tf (rows,).")
      .def_property_readonly(
          "t", [](const D& d) -> const Eigen::VectorXd& { return d.Rows().t; }, ref,
          "Column t (rows,), s.")
      .def_property_readonly(
          "tf", [](const D& d) -> const Eigen::VectorXd& { return d.Rows().tf; }, ref,
          "Column tf (rows,), s.")
      .def_property_readonly(
          "q0", [](const D& d) -> const Eigen::MatrixXd& { return d.Rows().q0; }, ref,
          "Columns q0_1..q0_n (rows, n), rad.")
      .def_property_readonly(
          "qf", [](const D& d) -> const Eigen::MatrixXd& { return d.Rows().qf; }, ref,
          "Columns qf_1..qf_n (rows, n), rad.")
      .def_property_readonly(
          "q", [](const D& d) -> const Eigen::MatrixXd& { return d.Rows().q; }, ref,
          "Columns q_1..q_n (rows, n): the optimum, rad.")
      .def_property_readonly(
          "prior", [](const D& d) -> const Eigen::MatrixXd& { return d.Rows().prior; }, ref,
          "Columns prior_1..prior_n (rows, n): the cubic prior, rad.")
      .def_property_readonly(
          "residual", [](const D& d) -> const Eigen::MatrixXd& { return d.Rows().residual; }, ref,
          "Columns residual_1..residual_n (rows, n) = q - prior, rad.")
      .def("__repr__", [](const D& d) {
        return "<ecotraj.Dataset '" + d.data->system + "' (" + d.data->robot + "), " +
               std::to_string(d.data->size()) + " samples>";
      });

  py::class_<Model, std::shared_ptr<Model>>(
      m, "Model",
      "A trained regressor (ecotraj.train): an NN ensemble or one sparse GP per joint. "
      "Model.save writes the model file that Planner.load and `ecotraj plan` read.")
      .def_static(
          "load",
          [](const std::string& path) {
            auto out = std::make_shared<Model>();
            RethrowMissing(path, [&] { out->any = learning::LoadAnyModel(path); });
            return out;
          },
          py::arg("path"),
          "Reads a model file. Raises ecotraj.Error for a malformed, edited or truncated file "
          "and FileNotFoundError for a missing one, with the library's message.")
      .def_property_readonly(
          "kind", [](const Model& x) { return x.any.kind; }, "\"nn-ensemble\" or \"svgp\".")
      .def_property_readonly(
          "target",
          [](const Model& x) { return std::string(learning::TargetKindName(x.any.target())); },
          "\"residual\" (keeps the boundary conditions) or \"naive\".")
      .def_property_readonly(
          "robot", [](const Model& x) { return x.any.robot(); },
          "The name of the robot it was trained for.")
      .def_property_readonly(
          "report",
          [](const Model& x) -> py::object {
            if (x.report.is_none()) return py::none();
            return x.report;
          },
          "The training report as a dict (train_rmse, test_rmse in rad, time_s, rows and "
          "per-member or per-joint details), None for a loaded model.")
      .def(
          "save",
          [](const Model& x, const std::string& path) {
            if (x.any.ensemble) {
              learning::SaveEnsemble(*x.any.ensemble, path);
            } else {
              learning::SaveGp(*x.any.gp, path);
            }
          },
          py::arg("path"), "Writes the model file at `path` (atomically).")
      .def("__repr__", [](const Model& x) {
        return "<ecotraj.Model " + x.any.kind + " (" + learning::TargetKindName(x.any.target()) +
               ") for the " + x.any.robot() + ">";
      });

  m.def(
      "train",
      [](const py::object& data_arg, const std::string& kind, const py::object& members_arg,
         const py::object& hidden_arg, const py::object& weight_decay_arg,
         const py::object& max_iterations_arg, const py::object& patience_arg,
         const py::object& samples_arg, const py::object& test_interval_arg,
         const std::string& split_kind, unsigned seed, const py::object& threads_arg, int inducing,
         int gp_rows) {
        std::shared_ptr<const Dataset> ds;
        if (py::isinstance<py::str>(data_arg) || py::hasattr(data_arg, "__fspath__")) {
          auto d = std::make_shared<Dataset>();
          d->dir = py::module_::import("os").attr("fspath")(data_arg).cast<std::string>();
          RethrowMissing(d->dir, [&] {
            d->data =
                std::make_shared<learning::ResidualDataset>(learning::LoadResidualDataset(d->dir));
          });
          ds = d;
        } else {
          ds = data_arg.cast<std::shared_ptr<Dataset>>();
        }
        // The checks and defaults of `ecotraj train`.
        if (kind != "nn" && kind != "naive-nn" && kind != "gp" && kind != "naive-gp") {
          throw py::value_error("kind '" + kind + "' is not one of nn, naive-nn, gp, naive-gp");
        }
        const bool gp = kind == "gp" || kind == "naive-gp";
        const learning::TargetKind target = (kind == "nn" || kind == "gp")
                                                ? learning::TargetKind::kResidual
                                                : learning::TargetKind::kNaive;
        experiments::PaperSettings d = experiments::PaperSettingsFor(ds->data->system);
        if (!members_arg.is_none()) {
          d.members = members_arg.cast<int>();
          if (d.members < 1 || d.members > learning::kMaxMembers) {
            throw py::value_error("members = " + std::to_string(d.members) + " must be in [1, " +
                                  std::to_string(learning::kMaxMembers) + "]");
          }
        }
        if (!hidden_arg.is_none()) {
          d.hidden = hidden_arg.cast<std::vector<int>>();
          if (d.hidden.empty()) throw py::value_error("hidden is empty");
          if (static_cast<int>(d.hidden.size()) > learning::kMaxHiddenLayers) {
            throw py::value_error("hidden has " + std::to_string(d.hidden.size()) +
                                  " layers, at most " + std::to_string(learning::kMaxHiddenLayers) +
                                  " are accepted");
          }
          for (int h : d.hidden) {
            if (h < 1 || h > learning::kMaxHiddenUnits) {
              throw py::value_error("hidden sizes must be integers in [1, " +
                                    std::to_string(learning::kMaxHiddenUnits) + "]");
            }
          }
        }
        d.weight_decay = Given<double>(weight_decay_arg, d.weight_decay);
        if (!(std::isfinite(d.weight_decay) && d.weight_decay >= 0.0)) {
          throw py::value_error("weight_decay must be finite and >= 0");
        }
        const bool iterations_given = !max_iterations_arg.is_none();
        d.max_iterations = Given<int>(max_iterations_arg, d.max_iterations);
        if (d.max_iterations < 1) throw py::value_error("max_iterations must be >= 1");
        d.patience = Given<int>(patience_arg, d.patience);
        if (d.patience < 0) throw py::value_error("patience must be >= 0");
        d.samples_per_trajectory = Given<int>(samples_arg, d.samples_per_trajectory);
        if (d.samples_per_trajectory < 0) {
          throw py::value_error("max_samples_per_trajectory must be >= 0");
        }
        d.test_interval = Given<int>(test_interval_arg, d.test_interval);
        if (d.test_interval < 1) throw py::value_error("test_interval must be >= 1");
        const int threads = Given<int>(threads_arg, DefaultThreads());
        if (threads < 1) throw py::value_error("threads must be >= 1");
        if (gp_rows < 0) throw py::value_error("gp_rows must be >= 0");
        if (inducing < 1 || inducing > learning::kMaxInducing) {
          throw py::value_error("inducing must be in [1, " +
                                std::to_string(learning::kMaxInducing) + "]");
        }
        if (split_kind != "sample" && split_kind != "trajectory") {
          throw py::value_error("split '" + split_kind + "' is not sample or trajectory");
        }
        learning::NnTrainOptions options;
        options.seed = seed;
        options.weight_decay = d.weight_decay;
        options.max_iterations = d.max_iterations;
        options.patience = d.patience;
        options.max_samples_per_trajectory = d.samples_per_trajectory;
        options.test_interval = d.test_interval;

        auto out = std::make_shared<Model>();
        learning::EnsembleTrainReport nn_report;
        learning::GpTrainReport gp_report;
        int train_rows = 0, test_rows = 0;
        {
          py::gil_scoped_release release;
          const learning::ResidualDataset& data = *ds->data;
          const learning::Split split =
              split_kind == "sample"
                  ? learning::SplitBySample(data.size(), 0.2, options.seed)
                  : learning::SplitByTrajectory(data.trajectory, 0.2, options.seed);
          const learning::ResidualDataset train = data.Subset(split.train),
                                          test = data.Subset(split.test);
          train_rows = train.size();
          test_rows = test.size();
          if (gp) {
            auto regressor = std::make_shared<learning::GpRegressor>();
            learning::GpTrainOptions gp_options;
            gp_options.inducing = inducing;
            gp_options.hyperparameter_rows = gp_rows;
            gp_options.seed = options.seed;
            gp_options.max_iterations = std::min(iterations_given ? d.max_iterations : 2000, 1000);
            gp_report = learning::TrainGp(regressor.get(), target, train, test, gp_options);
            out->any.kind = "svgp";
            out->any.gp = regressor;
          } else {
            auto ensemble = std::make_shared<learning::NnEnsemble>();
            nn_report = learning::TrainEnsemble(ensemble.get(), target, d.hidden, d.members, train,
                                                test, options, threads);
            out->any.kind = "nn-ensemble";
            out->any.ensemble = ensemble;
          }
        }
        const double train_rmse = gp ? gp_report.train_rmse : nn_report.train_rmse;
        const double test_rmse = gp ? gp_report.test_rmse : nn_report.test_rmse;
        if (!std::isfinite(train_rmse) || !std::isfinite(test_rmse)) {
          throw py::value_error(
              "training gave a non-finite fit: the data may hold huge or non-finite values");
        }
        py::dict report;
        report["kind"] = kind;
        report["train_rmse"] = train_rmse;
        report["test_rmse"] = test_rmse;
        report["time_s"] = gp ? gp_report.time_s : nn_report.time_s;
        report["train_rows"] = train_rows;
        report["test_rows"] = test_rows;
        if (gp) {
          py::list joints;
          for (const learning::GpFitReport& j : gp_report.joints) {
            py::dict jd;
            jd["iterations"] = j.iterations;
            jd["fit_rows"] = j.fit_rows;
            jd["initial_bound"] = j.initial_bound;
            jd["final_bound"] = j.final_bound;
            jd["time_s"] = j.time_s;
            jd["message"] = j.message;
            joints.append(jd);
          }
          report["joints"] = joints;
        } else {
          report["hidden"] = d.hidden;
          report["weight_decay"] = d.weight_decay;
          py::list members;
          for (const learning::NnTrainReport& r : nn_report.members) {
            py::dict md;
            md["iterations"] = r.iterations;
            md["best_iteration"] = r.best_iteration;
            md["train_samples"] = r.train_samples;
            md["train_rmse"] = r.train_rmse;
            md["test_rmse"] = r.test_rmse;
            md["train_loss"] = r.train_loss;
            md["test_loss"] = r.test_loss;
            members.append(md);
          }
          report["members"] = members;
        }
        out->report = report;
        return out;
      },
      py::arg("data"), py::arg("kind") = "nn", py::kw_only(), py::arg("members") = py::none(),
      py::arg("hidden") = py::none(), py::arg("weight_decay") = py::none(),
      py::arg("max_iterations") = py::none(), py::arg("patience") = py::none(),
      py::arg("max_samples_per_trajectory") = py::none(), py::arg("test_interval") = py::none(),
      py::arg("split") = "sample", py::arg("seed") = 1, py::arg("threads") = py::none(),
      py::arg("inducing") = 100, py::arg("gp_rows") = 5000,
      "Trains a regressor on a Dataset (or a dataset folder), as `ecotraj train`: kind \"nn\" "
      "(residual NN ensemble), \"naive-nn\", \"gp\" (residual sparse GPs) or \"naive-gp\"; the "
      "options of the command line (None: the per-system defaults of the paper's Table II); "
      "split \"sample\" (the paper's seeded 80/20) or \"trajectory\". Returns a Model (save it "
      "with Model.save). Raises ValueError with the message for bad options. Releases the "
      "GIL while training.");
}

}  // namespace ecotraj::python
