// Generation never removes or overwrites what it cannot show it wrote (generate.h,
// partial_store.h): foreign files in DIR/.partial, a samples.csv with no meta.json, a .partial
// that is not a folder are refused, and cleaning up removes only the store's own files.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/dataset/config.h"
#include "ecotraj/ocp/dataset/dataset_error.h"
#include "ecotraj/ocp/dataset/generate.h"
#include "ecotraj/ocp/dataset/grid.h"
#include "ecotraj/ocp/dataset/partial_store.h"
#include "tests/common/dataset_configs.h"
#include "tests/common/files.h"

namespace ecotraj::ocp {
namespace {

namespace fs = std::filesystem;

class DatasetOwnership : public ::testing::Test {
 protected:
  DatasetOwnership()
      : robot_(dynamics::LoadRobot("pendulum")),
        config_(ParseDatasetConfig(test::PendulumConfigText(), "pendulum-test.json")),
        grid_(ExpandGrid(config_, robot_)) {}

  // Generation into `dir`: "" when it succeeds, else the DatasetError's message.
  std::string Generate(const std::string& dir) const {
    try {
      GenerateDataset(config_, robot_, grid_, dir, GenerateOptions{});
    } catch (const DatasetError& e) {
      return e.what();
    }
    return "";
  }

  const dynamics::Robot robot_;
  const DatasetConfig config_;
  const GridExpansion grid_;
};

TEST_F(DatasetOwnership, ForeignFilesInThePartialStoreAreRefusedAndKept) {
  const test::TempDir dir("ownership");
  fs::create_directories(dir.path() / ".partial" / "notes");
  test::WriteBytes(dir / ".partial/thesis.tex", "a user's file");
  const std::string why = Generate(dir.str());
  EXPECT_NE(why.find("which ecotraj did not write"), std::string::npos) << why;
  EXPECT_EQ(test::ReadBytes(dir / ".partial/thesis.tex"), "a user's file");
  EXPECT_TRUE(fs::is_directory(dir.path() / ".partial" / "notes"));
  EXPECT_FALSE(fs::exists(dir.path() / "samples.csv"));
}

TEST_F(DatasetOwnership, APartialThatIsNotAFolderIsRefused) {
  const test::TempDir dir("ownership");
  test::WriteBytes(dir / ".partial", "not a folder");
  EXPECT_NE(Generate(dir.str()).find("is not a directory"), std::string::npos);
  EXPECT_EQ(test::ReadBytes(dir / ".partial"), "not a folder");
}

TEST_F(DatasetOwnership, ASamplesFileWithoutMetaIsNotOverwritten) {
  const test::TempDir dir("ownership");
  test::WriteBytes(dir / "samples.csv", "my own data\n");
  EXPECT_NE(Generate(dir.str()).find("samples.csv with no meta.json"), std::string::npos);
  EXPECT_EQ(test::ReadBytes(dir / "samples.csv"), "my own data\n");
}

TEST_F(DatasetOwnership, AFinishedRunRemovesOnlyTheStoresFiles) {
  const test::TempDir dir("ownership");
  ASSERT_EQ(Generate(dir.str()), "");
  EXPECT_TRUE(fs::exists(dir.path() / "meta.json"));
  EXPECT_FALSE(fs::exists(dir.path() / ".partial"));
  // A store with a leftover temporary file of an interrupted write is still the store's own.
  const PartialStore store(dir / "again");
  store.Create();
  test::WriteBytes(store.directory() + "/.traj_000003.json.tmp.123.0", "{");
  test::WriteBytes(store.directory() + "/traj_000001.csv", "");
  EXPECT_NO_THROW(store.CheckOwnership());
  store.Remove();
  EXPECT_FALSE(fs::exists(store.directory()));
  // Remove() leaves what is not the store's, and the folder holding it.
  store.Create();
  test::WriteBytes(store.directory() + "/traj_000001.json", "{}");
  test::WriteBytes(store.directory() + "/keep.txt", "mine");
  EXPECT_THROW(store.CheckOwnership(), DatasetError);
  store.Remove();
  EXPECT_EQ(test::ReadBytes(store.directory() + "/keep.txt"), "mine");
  EXPECT_FALSE(fs::exists(store.directory() + "/traj_000001.json"));
}

}  // namespace
}  // namespace ecotraj::ocp
