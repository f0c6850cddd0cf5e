// `ecotraj plan --tasks FILE --out-dir D`: plans.jsonl byte-identical for any --threads, each
// line the fields of the single-task `plan --json` (and each trajectory file its --out), invalid
// tasks as lines (exit status 3), bad tasks files refused by FILE:LINE with nothing written, the
// options exclusive with the single task's, and no file replaced that the command did not write.
#include "ecotraj/experiments/cli/plan_batch.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/experiments/cli/parse.h"
#include "ecotraj/experiments/common/task_sampler.h"
#include "tests/common/files.h"
#include "tests/common/json.h"
#include "tests/experiments/cli/plan_models.h"
#include "tests/experiments/cli/run_cli.h"

namespace ecotraj::cli {
namespace {

namespace fs = std::filesystem;
using testing::Refused;
using testing::RunCli;
using Result = testing::CliResult;

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string Format(double x) {
  std::ostringstream os;
  os.precision(17);
  os << x;
  return os.str();
}

class CliPlanBatch : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new test::TempDir("cli_plan_batch");
    dir_ = new fs::path(tmp_->path());
    testing::TrainPendulumPlanModels(*dir_);
    // 24 seeded tasks inside the training ranges, then a fast swing that exceeds the torque
    // limit (plan_command_test) and a goal the long way round.
    const dynamics::Robot robot = dynamics::LoadRobot("pendulum");
    experiments::TaskSampler sampler(robot, 7);
    for (int k = 0; k < 24; ++k) tasks_->push_back(sampler.Next());
    tasks_->push_back(
        {Eigen::VectorXd::Constant(1, -0.5), Eigen::VectorXd::Constant(1, 0.6), 0.22});
    tasks_->push_back({Eigen::VectorXd::Constant(1, -2.0), Eigen::VectorXd::Constant(1, 2.5), 1.2});
    test::WriteBytes(*dir_ / "tasks.csv", TasksCsv(*tasks_));
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete tmp_;
  }
  static std::string Path(const std::string& name) { return (*dir_ / name).string(); }
  // plan --tasks FILE --out-dir DIR with the model and `extra` options.
  static Result Batch(const std::string& model, const std::string& tasks, const std::string& out,
                      std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"plan", "--model",   Path(model), "--tasks",
                                     tasks,  "--out-dir", out};
    args.insert(args.end(), extra.begin(), extra.end());
    return RunCli(args);
  }

  static test::TempDir* tmp_;
  static fs::path* dir_;
  static std::vector<ocp::Task>* tasks_;
};
test::TempDir* CliPlanBatch::tmp_ = nullptr;
fs::path* CliPlanBatch::dir_ = nullptr;
std::vector<ocp::Task>* CliPlanBatch::tasks_ = new std::vector<ocp::Task>;

TEST_F(CliPlanBatch, TheOutputIsTheSameForAnyNumberOfThreads) {
  for (const char* model : {"nn.json", "gp.json"}) {
    SCOPED_TRACE(model);
    const std::string one = Path(std::string("one_") + model),
                      two = Path(std::string("two_") + model),
                      three = Path(std::string("three_") + model);
    const Result r1 = Batch(model, Path("tasks.csv"), one, {"--threads", "1", "--json"});
    const Result r2 = Batch(model, Path("tasks.csv"), two, {"--threads", "2"});
    const Result r3 = Batch(model, Path("tasks.csv"), three, {"--threads", "3", "--trajectories"});
    // The fast swing exceeds the limits: exit status 3, as plan's for one such task.
    for (const Result* r : {&r1, &r2, &r3}) {
      EXPECT_EQ(r->code, 3) << r->err;
      EXPECT_NE(r->err.find("error: 1 of 26 tasks is not ok"), std::string::npos) << r->err;
      EXPECT_NE(r->err.find("warning: 1 task has a goal the long way round, planned as given "
                            "(task 25: joint (qf[0] = 2.5"),
                std::string::npos)
          << r->err;
    }
    const std::string plans = test::ReadBytes(one + "/plans.jsonl");
    EXPECT_EQ(test::ReadBytes(two + "/plans.jsonl"), plans);
    EXPECT_EQ(test::ReadBytes(three + "/plans.jsonl"), plans);
    const std::vector<std::string> lines = Lines(plans);
    ASSERT_EQ(lines.size(), tasks_->size());
    for (size_t i = 0; i < lines.size(); ++i) {
      const nlohmann::json j = test::ParseJson(lines[i]);
      EXPECT_EQ(j["task"], i);
      EXPECT_EQ(j["status"], i == 24 ? "limits_violated" : "ok") << i;
      EXPECT_TRUE(fs::exists(three + "/" + TrajectoryFileName(static_cast<int>(i)))) << i;
    }
    const nlohmann::json summary = test::ParseJson(r1.out);
    EXPECT_EQ(summary["tasks"], 26);
    EXPECT_EQ(summary["status_counts"]["ok"], 25);
    EXPECT_EQ(summary["status_counts"]["limits_violated"], 1);
    EXPECT_EQ(summary["status_counts"]["invalid_task"], 0);
    EXPECT_EQ(summary["threads"], 1);
    EXPECT_GT(summary["plans_per_s"].get<double>(), 0.0);
    EXPECT_GT(summary["plans_per_cpu_s"].get<double>(), 0.0);
    EXPECT_TRUE(test::HasKeys(summary, {"load_time_s", "planning_time_s", "planning_cpu_time_s",
                                        "plans_per_s_per_thread", "plan_us", "limits_us"}));
    EXPECT_EQ(summary["plans"], one + "/plans.jsonl");
    EXPECT_NE(r2.out.find("26 tasks from " + Path("tasks.csv") + " on 2 threads"),
              std::string::npos)
        << r2.out;
    EXPECT_NE(r2.out.find("ok 25, limits_violated 1, invalid_task 0, numerical_failure 0"),
              std::string::npos)
        << r2.out;
  }
}

// Each line is the single-task plan --json without the fields of the run (robot, model,
// robot_matches_model, target) and the plan's time, plus "task"; each trajectory file is
// plan --out's, byte for byte.
TEST_F(CliPlanBatch, EachLineIsTheSingleTaskPlan) {
  for (const char* model : {"nn.json", "gp.json"}) {
    SCOPED_TRACE(model);
    const std::string out = Path(std::string("same_") + model);
    const std::vector<std::string> options = {"--samples", "4", "--rate", "40"};
    std::vector<std::string> extra = options;
    extra.push_back("--trajectories");
    const Result batch = Batch(model, Path("tasks.csv"), out, extra);
    ASSERT_EQ(batch.code, 3) << batch.err;
    const std::vector<std::string> lines = Lines(test::ReadBytes(out + "/plans.jsonl"));
    ASSERT_EQ(lines.size(), tasks_->size());
    for (const int i : {0, 1, 24, 25}) {
      SCOPED_TRACE(i);
      const ocp::Task& t = (*tasks_)[i];
      const std::string csv = Path("single.csv");
      std::vector<std::string> args = {"plan",
                                       "--model",
                                       Path(model),
                                       "--q0=" + Format(t.q0(0)),
                                       "--qf=" + Format(t.qf(0)),
                                       "--tf",
                                       Format(t.tf),
                                       "--json",
                                       "--out",
                                       csv};
      args.insert(args.end(), options.begin(), options.end());
      const Result single = RunCli(args);
      ASSERT_EQ(single.code, i == 24 ? 3 : 0) << single.err;
      nlohmann::ordered_json expected = nlohmann::ordered_json::parse(single.out);
      for (const char* key : {"robot", "model", "robot_matches_model", "target", "plan_time_s"}) {
        ASSERT_TRUE(expected.contains(key)) << key;
        expected.erase(key);
      }
      nlohmann::ordered_json got = nlohmann::ordered_json::parse(lines[i]);
      EXPECT_EQ(got["task"], i);
      got.erase("task");
      EXPECT_EQ(got.dump(), expected.dump());
      EXPECT_EQ(test::ReadBytes(out + "/" + TrajectoryFileName(i)), test::ReadBytes(csv));
    }
  }
}

// Tasks the planner refuses are lines with the planner's status and message, not errors of the
// file: the others are planned, the exit status is 3.
TEST_F(CliPlanBatch, InvalidTasksAreLinesWithTheirReason) {
  const std::string tasks = Path("invalid.csv");
  test::WriteBytes(tasks,
                   "q0_1,qf_1,tf\n-0.5,0.6,1.2\n0.1,0.2,0\n0.1 , 0.2 , -1\r\n0.3,-0.4,1e5\n");
  const std::string out = Path("invalid_out");
  const Result r = Batch("nn.json", tasks, out, {"--trajectories"});
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find("error: 3 of 4 tasks are not ok (their status in " + out + "/plans.jsonl)"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.out.find("ok 1, limits_violated 0, invalid_task 3"), std::string::npos) << r.out;
  const std::vector<std::string> lines = Lines(test::ReadBytes(out + "/plans.jsonl"));
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(test::ParseJson(lines[0])["status"], "ok");
  EXPECT_EQ(
      lines[1],
      R"({"task":1,"status":"invalid_task","message":"tf = 0 must be a finite duration > 0 s"})");
  EXPECT_EQ(
      lines[2],
      R"({"task":2,"status":"invalid_task","message":"tf = -1 must be a finite duration > 0 s"})");
  // Longer than the output's bound of 10^6 samples at the rate (100 Hz).
  const nlohmann::json j = test::ParseJson(lines[3]);
  EXPECT_EQ(j["status"], "invalid_task");
  EXPECT_NE(j["message"].get<std::string>().find("tf = 100000 s is longer than the planner's "
                                                 "output capacity"),
            std::string::npos)
      << j["message"];
  EXPECT_TRUE(fs::exists(out + "/traj_000000.csv"));
  EXPECT_FALSE(fs::exists(out + "/traj_000001.csv"));

  // A rerun where task 0 is invalid removes the trajectory file the first run wrote for it.
  test::WriteBytes(tasks, "q0_1,qf_1,tf\n-0.5,0.6,-2\n");
  EXPECT_EQ(Batch("nn.json", tasks, out, {"--trajectories"}).code, 3);
  EXPECT_FALSE(fs::exists(out + "/traj_000000.csv"));
  EXPECT_EQ(Lines(test::ReadBytes(out + "/plans.jsonl")).size(), 1u);
}

TEST_F(CliPlanBatch, BadTasksFilesAreRefusedByLineAndNothingIsWritten) {
  const std::string file = Path("bad.csv");
  const auto refused = [&](const std::string& text, const std::string& message) {
    SCOPED_TRACE(text);
    test::WriteBytes(file, text);
    const std::string out = Path("bad_out");
    EXPECT_TRUE(Refused(Batch("nn.json", file, out), 1, message));
    EXPECT_FALSE(fs::exists(out));
  };
  refused("", file + " is empty: a header line q0_1,qf_1,tf is expected");
  refused("q0_1,qf_1,tf\n", file + " has no tasks, only the header");
  refused("q0,qf,tf\n0,1,1\n",
          file +
              ":1: the header is 'q0,qf,tf'; a task of a robot of 1 joint has the header "
              "q0_1,qf_1,tf");
  refused("q0_1,q0_2,qf_1,qf_2,tf\n0,0,1,1,1\n", file + ":1: the header is 'q0_1,q0_2");
  refused("q0_1,qf_1,tf\n0,1,1\n0,1\n", file + ":3 has 2 values, the header 3 columns");
  refused("q0_1,qf_1,tf\n0,1,1,2\n", file + ":2 has 4 values, the header 3 columns");
  refused("q0_1,qf_1,tf\n0,abc,1\n", file + ":2: qf_1 = 'abc' is not a number");
  refused("q0_1,qf_1,tf\n0,1,\n", file + ":2: tf = '' is not a number");
  refused("q0_1,qf_1,tf\n0,1,1s\n", file + ":2: tf = '1s' is not a number");
  refused("q0_1,qf_1,tf\nnan,1,1\n", file + ":2: q0_1 = 'nan' is not finite");
  refused("q0_1,qf_1,tf\n0,1,inf\n", file + ":2: tf = 'inf' is not finite");
  refused("q0_1,qf_1,tf\n0,1,1e999\n", file + ":2: tf = '1e999' is not finite");
  refused("q0_1,qf_1,tf\n0,1,1\n\n0,1,1\n", file + ":3 is empty");
  EXPECT_TRUE(Refused(Batch("nn.json", Path("none.csv"), Path("bad_out")), 1,
                      "tasks file '" + Path("none.csv") + "' does not exist"));
  EXPECT_TRUE(Refused(Batch("nn.json", dir_->string(), Path("bad_out")), 1, "is not a file"));
  EXPECT_FALSE(fs::exists(Path("bad_out")));
}

// The bounds on a tasks file (here small ones; the command's are kMaxTasks and
// kMaxTasksFileBytes), checked before the tasks are allocated.
TEST_F(CliPlanBatch, TasksFilesAreBounded) {
  const std::string file = Path("bounded.csv");
  test::WriteBytes(file, "q0_1,qf_1,tf\n0,1,1\n0,1,2\n0,1,3\n");
  EXPECT_EQ(ReadTasksFile(file, 1, 3).size(), 3u);
  try {
    ReadTasksFile(file, 1, 2);
    ADD_FAILURE() << "3 tasks accepted with a bound of 2";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              file + ":4: more than 2 tasks (the most a tasks file may have)");
  }
  try {
    ReadTasksFile(file, 1, 10, 20);
    ADD_FAILURE() << "a file of 31 bytes accepted with a bound of 20";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "tasks file '" + file + "' has 31 bytes, more than the 20 accepted");
  }
  const std::vector<ocp::Task> tasks = ReadTasksFile(file, 1);
  EXPECT_EQ(tasks[2].tf, 3.0);
  EXPECT_EQ(tasks[1].qf(0), 1.0);
  EXPECT_EQ(TasksHeader(2), "q0_1,q0_2,qf_1,qf_2,tf");
  EXPECT_EQ(TrajectoryFileName(12), "traj_000012.csv");
  EXPECT_EQ(TrajectoryFileName(1234567), "traj_1234567.csv");
}

TEST_F(CliPlanBatch, TasksExcludeTheSingleTasksOptions) {
  const std::string nn = Path("nn.json"), tasks = Path("tasks.csv"), out = Path("excl_out");
  const std::vector<std::string> batch = {"plan", "--model",   nn, "--tasks",
                                          tasks,  "--out-dir", out};
  const auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = batch;
    args.insert(args.end(), extra.begin(), extra.end());
    return RunCli(args);
  };
  for (const std::vector<std::string>& extra :
       std::vector<std::vector<std::string>>{{"--q0", "0"}, {"--qf", "0"}, {"--tf", "1"}}) {
    EXPECT_TRUE(Refused(with(extra), 2,
                        "error: --tasks plans the tasks of a file; it does not take " + extra[0] +
                            " (give either --tasks or --q0, --qf, --tf)"));
  }
  EXPECT_TRUE(Refused(with({"--out", Path("x.csv")}), 2, "it does not take --out"));
  EXPECT_TRUE(Refused(with({"--refine", "20it"}), 1, "--refine is not available with --tasks"));
  EXPECT_TRUE(Refused(with({"--threads", "0"}), 1, "--threads must be in [1, 256]"));
  EXPECT_TRUE(Refused(with({"--threads", "257"}), 1, "--threads must be in [1, 256]"));
  EXPECT_TRUE(Refused(with({"--robot", "scara"}), 1, "trained for the pendulum"));
  EXPECT_TRUE(Refused(with({"--samples=-1"}), 1, "samples = -1 must be in [0, 10000]"));
  EXPECT_TRUE(Refused(with({"--rate", "0"}), 1, "--rate must be a finite rate > 0"));
  EXPECT_TRUE(Refused(RunCli({"plan", "--model", nn, "--tasks", tasks}), 2,
                      "error: --tasks needs --out-dir"));
  for (const char* option : {"--out-dir", "--threads"}) {
    EXPECT_TRUE(
        Refused(RunCli({"plan", "--model", nn, "--q0", "0", "--qf", "1", "--tf", "1", option, "2"}),
                2, std::string("error: ") + option + " is an option of --tasks"));
  }
  EXPECT_TRUE(Refused(
      RunCli({"plan", "--model", nn, "--q0", "0", "--qf", "1", "--tf", "1", "--trajectories"}), 2,
      "error: --trajectories is an option of --tasks"));
  EXPECT_TRUE(Refused(RunCli({"plan", "--model", nn, "--qf", "1", "--tf", "1"}), 2,
                      "error: --q0 is required (or --tasks, a file of tasks)"));
  EXPECT_TRUE(Refused(RunCli({"plan", "--model", nn, "--q0", "1", "--qf", "1"}), 2,
                      "error: --tf is required"));
  EXPECT_FALSE(fs::exists(out));
}

// Only what the command wrote is replaced: a rerun over its own output succeeds; a plans.jsonl
// or trajectory file of other content, a link, a folder in their place, or an --out-dir that is
// a file is refused before planning and left as it was.
TEST_F(CliPlanBatch, NothingIsReplacedThatTheCommandDidNotWrite) {
  const std::string tasks = Path("tasks.csv");
  const std::string out = Path("own");
  ASSERT_EQ(Batch("nn.json", tasks, out, {"--trajectories"}).code, 3);
  const std::string plans = test::ReadBytes(out + "/plans.jsonl");
  ASSERT_EQ(Batch("nn.json", tasks, out, {"--trajectories", "--threads", "2"}).code, 3);
  EXPECT_EQ(test::ReadBytes(out + "/plans.jsonl"), plans);

  const auto refused = [&](const std::string& dir, const std::vector<std::string>& extra,
                           const std::string& message) {
    const Result r = Batch("nn.json", tasks, dir, extra);
    EXPECT_TRUE(Refused(r, 1, message));
  };
  const std::string foreign = Path("foreign");
  fs::create_directories(foreign);
  test::WriteBytes(foreign + "/plans.jsonl", "{\"my\": \"notes\"}\n");
  refused(foreign, {},
          "'" + foreign +
              "/plans.jsonl' is not a plans.jsonl of ecotraj plan --tasks, so it is not replaced");
  EXPECT_EQ(test::ReadBytes(foreign + "/plans.jsonl"), "{\"my\": \"notes\"}\n");
  test::WriteBytes(foreign + "/plans.jsonl", "");
  refused(foreign, {}, "is not a plans.jsonl of ecotraj plan --tasks");

  const std::string linked = Path("linked");
  fs::create_directories(linked);
  fs::create_symlink(out + "/plans.jsonl", linked + "/plans.jsonl");
  refused(linked, {}, "'" + linked + "/plans.jsonl' is a symbolic link");
  EXPECT_EQ(test::ReadBytes(out + "/plans.jsonl"), plans);

  const std::string folder = Path("folder");
  fs::create_directories(folder + "/plans.jsonl");
  refused(folder, {}, "'" + folder + "/plans.jsonl' is not a regular file");

  const std::string traj = Path("traj");
  fs::create_directories(traj);
  test::WriteBytes(traj + "/traj_000003.csv", "x,y\n1,2\n");
  // Without --trajectories the file is not the command's to replace, and stays.
  EXPECT_EQ(Batch("nn.json", tasks, traj).code, 3);
  refused(traj, {"--trajectories"},
          "'" + traj + "/traj_000003.csv' is not a trajectory file of ecotraj plan --tasks");
  EXPECT_EQ(test::ReadBytes(traj + "/traj_000003.csv"), "x,y\n1,2\n");
  EXPECT_FALSE(fs::exists(traj + "/traj_000000.csv"));

  test::WriteBytes(Path("a_file"), "text");
  refused(Path("a_file"), {}, "--out-dir '" + Path("a_file") + "' is not a directory");
  EXPECT_EQ(test::ReadBytes(Path("a_file")), "text");
}

}  // namespace
}  // namespace ecotraj::cli
