// Model files of either kind (learning/planner/model_loading.h): loaded by their kind, planned
// with, and refused with a message naming the file, the kind or the robot.
#include "ecotraj/learning/planner/model_loading.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/base/format.h"
#include "ecotraj/dynamics/base/hash.h"
#include "ecotraj/learning/model_file.h"
#include "tests/learning/planner/planner_fixture.h"

namespace ecotraj::learning {
namespace {

namespace fs = std::filesystem;
using testing::TestPlanner;

class ModelLoadingTest : public testing::PlannerFixture {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ecotraj_model_loading_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(ModelLoadingTest, EitherKindPlansAsTheRegressorItHolds) {
  const std::string nn_path = (dir_ / "nn.json").string(), gp_path = (dir_ / "gp.json").string();
  SaveEnsemble(*ensemble_, nn_path);
  SaveGp(*gp_, gp_path);
  const AnyModel nn = LoadAnyModel(nn_path), gp = LoadAnyModel(gp_path);
  EXPECT_EQ(nn.kind, "nn-ensemble");
  EXPECT_EQ(gp.kind, "svgp");
  EXPECT_EQ(nn.robot(), "scara");
  EXPECT_EQ(gp.robot(), "scara");
  EXPECT_EQ(nn.target(), TargetKind::kResidual);
  EXPECT_EQ(gp.target(), TargetKind::kResidual);
  const ocp::Task task = Tasks(1, 1.0, 49).front();
  for (auto [loaded, original] : {std::pair{&nn, 0}, std::pair{&gp, 1}}) {
    TestPlanner from_file(MakePlanner(robot_->model, *loaded));
    TestPlanner direct(original == 0 ? Planner(robot_->model, *ensemble_)
                                     : Planner(robot_->model, *gp_));
    ASSERT_EQ(from_file.Plan(task), PlanStatus::kOk);
    ASSERT_EQ(direct.Plan(task), PlanStatus::kOk);
    EXPECT_EQ(from_file.result().energies, direct.result().energies);
  }
}

TEST_F(ModelLoadingTest, RefusesUnknownKindsAndOtherRobots) {
  const std::string path = (dir_ / "nn.json").string();
  SaveEnsemble(*ensemble_, path);
  const dynamics::Robot pendulum = dynamics::LoadRobot("pendulum");
  try {
    MakePlanner(pendulum.model, LoadAnyModel(path));
    ADD_FAILURE() << "a SCARA model was accepted for the pendulum";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("trained for the scara"), std::string::npos) << e.what();
  }
  EXPECT_THROW(MakePlanner(robot_->model, AnyModel{}), InvalidArgument);
  const std::string other = (dir_ / "other.json").string();
  model_file::Write(other, {{"kind", "forest"}}, 2);
  try {
    LoadAnyModel(other);
    ADD_FAILURE() << "a model of an unknown kind was loaded";
  } catch (const ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown kind 'forest'"), std::string::npos) << e.what();
  }
  const std::string missing = (dir_ / "missing.json").string();
  try {
    LoadAnyModel(missing);
    ADD_FAILURE() << "a missing file was loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.json"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ecotraj::learning

namespace ecotraj::learning {
namespace {

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

// The model file at `path` with its payload edited by `edit` (and a valid checksum) is refused
// with a ModelFileError (not std::bad_alloc) mentioning `needle`.
template <typename Edit>
void ExpectEditRefused(const std::string& path, const std::string& edited_path, Edit edit,
                       const std::string& needle) {
  model_file::Json payload = model_file::Read(path, "");
  edit(payload);
  model_file::Write(edited_path, payload, -1);
  try {
    LoadAnyModel(edited_path);
    ADD_FAILURE() << "accepted; expected an error mentioning '" << needle << "'";
  } catch (const ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(edited_path), std::string::npos) << e.what();
  }
}

TEST_F(ModelLoadingTest, SizesBeyondTheBoundsAreRefusedBeforeAnythingIsAllocated) {
  const std::string nn = (dir_ / "nn.json").string(), gp = (dir_ / "gp.json").string();
  const std::string bad = (dir_ / "bad.json").string();
  SaveEnsemble(*ensemble_, nn);
  SaveGp(*gp_, gp);
  using Json = model_file::Json;
  ExpectEditRefused(
      nn, bad, [](Json& m) { m["hidden"] = {1000000000}; },
      "hidden layer size = 1000000000 must be an integer in [1, 4096]");
  ExpectEditRefused(
      nn, bad,
      [](Json& m) {
        m["hidden"] = {8, 1e12};
      },
      "hidden layer size = 1000000000000.0");
  ExpectEditRefused(
      nn, bad, [](Json& m) { m["hidden"] = std::vector<int>(17, 8); }, "at most 16 layer sizes");
  ExpectEditRefused(
      nn, bad, [](Json& m) { m["nv"] = 1000000000; },
      "nv = 1000000000 must be an integer in [1, 64]");
  ExpectEditRefused(
      nn, bad,
      [](Json& m) {
        m["hidden"] = {4096, 4096, 4096};
      },
      "member 0 parameters must have");
  ExpectEditRefused(
      nn, bad, [](Json& m) { m["members"] = Json(std::vector<Json>(257, m["members"][0])); },
      "members has 257 entries, at most 256");
  ExpectEditRefused(
      gp, bad,
      [](Json& m) {
        m["joints"][0]["inducing"] = Json(std::vector<std::vector<double>>(5001, {0.0}));
      },
      "joint 1 has 5001 inducing points, at most 5000");
  ExpectEditRefused(
      gp, bad, [](Json& m) { m["joints"][1]["kmm"][0] = {1.0}; }, "kmm row 0 must have");
}

TEST_F(ModelLoadingTest, DuplicateKeysAreRefusedNamingTheKey) {
  const std::string path = (dir_ / "nn.json").string();
  SaveEnsemble(*ensemble_, path);
  std::string text = Bytes(path);
  const size_t robot = text.find("\"robot\"");
  ASSERT_NE(robot, std::string::npos);
  text.insert(robot, "\"robot\": \"pendulum\", ");
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  try {
    LoadAnyModel(path);
    ADD_FAILURE() << "a file with a duplicate key was loaded";
  } catch (const ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'robot' appears twice in /model"), std::string::npos)
        << e.what();
  }
}

// The robot files recorded with the training data decide whether a robot is the model's: the
// same joints with other masses are not.
TEST_F(ModelLoadingTest, RobotMatchesModelComparesTheRobotFiles) {
  const std::string path = (dir_ / "nn.json").string();
  NnEnsemble e = *ensemble_;
  e.robot_files = {};
  SaveEnsemble(e, path);
  EXPECT_EQ(RobotMatchesModel(LoadAnyModel(path), *robot_), std::nullopt);  // not recorded

  e.robot_files = {HashBytes(Bytes(robot_->urdf_path)), HashBytes(Bytes(robot_->actuator_path))};
  SaveEnsemble(e, path);
  const AnyModel model = LoadAnyModel(path);
  EXPECT_EQ(model.robot_files().urdf_hash, e.robot_files.urdf_hash);
  std::string why = "unchanged";
  EXPECT_EQ(RobotMatchesModel(model, *robot_, &why), true);
  EXPECT_EQ(why, "");

  // The same URDF with every mass 10x, the actuator file beside it unchanged.
  std::string urdf = Bytes(robot_->urdf_path);
  int masses = 0;
  for (size_t at = urdf.find("<mass value=\""); at != std::string::npos;
       at = urdf.find("<mass value=\"", at + 1), ++masses) {
    size_t used = 0;
    const double mass = std::stod(urdf.substr(at + 13), &used);
    urdf.replace(at + 13, used, FormatExact(10 * mass));
  }
  ASSERT_GT(masses, 0);
  const std::string heavy = (dir_ / "scara.urdf").string();
  std::ofstream(heavy, std::ios::binary) << urdf;
  std::ofstream((dir_ / "scara.actuators.json").string(), std::ios::binary)
      << Bytes(robot_->actuator_path);
  const dynamics::Robot other = dynamics::LoadRobot(heavy);
  EXPECT_EQ(RobotMatchesModel(model, other, &why), false);
  EXPECT_NE(why.find("its URDF '" + heavy + "' differs"), std::string::npos) << why;
  EXPECT_EQ(why.find("actuator"), std::string::npos) << why;
}

}  // namespace
}  // namespace ecotraj::learning
