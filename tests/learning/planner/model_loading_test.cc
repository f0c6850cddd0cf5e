// Model files of either kind (learning/planner/model_loading.h): loaded by their kind, planned
// with, and refused with a message naming the file, the kind or the robot.
#include "ecotraj/learning/planner/model_loading.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "ecotraj/dynamics/base/error.h"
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
