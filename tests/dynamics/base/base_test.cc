// The base library (dynamics/base/): atomic files, content hashes, exact number formatting, the
// parallel loop, the error hierarchy and the data directories.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ecotraj/dynamics/base/atomic_file.h"
#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/base/format.h"
#include "ecotraj/dynamics/base/hash.h"
#include "ecotraj/dynamics/base/install_paths.h"
#include "ecotraj/dynamics/base/json_keys.h"
#include "ecotraj/dynamics/base/parallel_for.h"

namespace ecotraj {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(HashBytes, MatchesTheDocumentedRecurrence) {
  // Values of the recurrence in hash.h computed independently (arbitrary-precision integers).
  EXPECT_EQ(HashBytes(""), "14650fb0739d0383");  // the offset basis itself
  EXPECT_EQ(HashBytes("a"), "44bd8ad473cd9906");
  EXPECT_EQ(HashBytes("foobar"), "88fad7c0a8ff07f2");
  EXPECT_NE(HashBytes("ab"), HashBytes("ba"));
}

TEST(FormatExact, ReadsBackToTheSameDouble) {
  std::mt19937_64 rng(7);  // seed printed on failure below
  std::uniform_int_distribution<uint64_t> bits;
  int checked = 0;
  for (int k = 0; k < 20000; ++k) {
    uint64_t b = bits(rng);
    double x;
    std::memcpy(&x, &b, sizeof x);
    if (!std::isfinite(x)) continue;
    const std::string text = FormatExact(x);
    ASSERT_EQ(std::strtod(text.c_str(), nullptr), x) << "seed 7, draw " << k << ": " << text;
    ++checked;
  }
  EXPECT_GT(checked, 19000);
  EXPECT_EQ(FormatExact(0.1), "0.10000000000000001");
  EXPECT_EQ(FormatExact(-2.0), "-2");
}

TEST(ParallelFor, RunsEveryIndexExactlyOnce) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const int count = std::uniform_int_distribution<int>(0, 300)(rng);
    const int threads = std::uniform_int_distribution<int>(-1, 5)(rng);
    std::vector<std::atomic<int>> hits(count);
    for (auto& h : hits) h = 0;
    ParallelFor(count, threads, [&](int i) { ++hits[i]; });
    for (int i = 0; i < count; ++i) {
      ASSERT_EQ(hits[i].load(), 1) << "seed 11, trial " << trial << ", count " << count
                                   << ", threads " << threads << ", index " << i;
    }
  }
}

TEST(ParallelFor, RethrowsTheFirstErrorAndStartsNoNewIndexAfterIt) {
  for (int threads : {1, 2, 4}) {
    std::atomic<int> ran{0};
    try {
      ParallelFor(1000, threads, [&](int i) {
        ++ran;
        if (i == 3) throw InvalidArgument("job 3 failed");
        // Jobs that take a while, as real ones do: the failure is seen long before they end.
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      });
      FAIL() << "no exception";
    } catch (const InvalidArgument& e) {
      EXPECT_STREQ(e.what(), "job 3 failed");
    }
    // Indices are handed out in order; after the failure at most one more per thread starts.
    EXPECT_LE(ran.load(), 4 + 2 * threads) << threads << " threads";
  }
}

TEST(FindDuplicateJsonKey, NamesTheKeyAndItsObject) {
  EXPECT_EQ(FindDuplicateJsonKey(R"({"a": 1, "b": {"c": 2, "d": [1, {"e": 1}]}})"), "");
  EXPECT_EQ(FindDuplicateJsonKey(R"({"a": 1, "a": 2})"),
            "key 'a' appears twice in the top-level object");
  EXPECT_EQ(FindDuplicateJsonKey(R"({"j": {"x": {"r": 1, "r": 1}}})"),
            "key 'r' appears twice in /j/x");
  EXPECT_EQ(FindDuplicateJsonKey(R"({"l": [{"k": 1}, {"k": 1, "k": 2}]})"),
            "key 'k' appears twice in /l[]");
  // The same key in sibling objects is fine; invalid JSON is left to the parser.
  EXPECT_EQ(FindDuplicateJsonKey(R"({"p": {"k": 1}, "q": {"k": 1}})"), "");
  EXPECT_EQ(FindDuplicateJsonKey("{\"a\": "), "");
}

TEST(Error, OneHierarchy) {
  try {
    throw FileError("cannot write 'x'");
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "cannot write 'x'");
  }
  EXPECT_THROW(throw InvalidArgument("bad"), std::runtime_error);
}

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() /
        ("ecotraj_base_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(AtomicFileTest, WritesCreatesFoldersAndReplacesWholeFiles) {
  const fs::path target = dir_ / "a" / "b" / "file.txt";
  WriteFileAtomically(target.string(), "first");
  EXPECT_EQ(Slurp(target), "first");
  WriteFileAtomically(target.string(), "second, longer");
  EXPECT_EQ(Slurp(target), "second, longer");
  // Nothing but the target is left in the folder (no temporary file).
  int entries = 0;
  for (const auto& e : fs::directory_iterator(target.parent_path())) entries += e.exists();
  EXPECT_EQ(entries, 1);
}

TEST_F(AtomicFileTest, AFailedWriteIsAFileErrorNamingThePath) {
  fs::create_directories(dir_);
  const fs::path blocker = dir_ / "not_a_folder";
  WriteFileAtomically(blocker.string(), "x");
  const std::string path = (blocker / "file.txt").string();
  try {
    WriteFileAtomically(path, "y");
    FAIL() << "no exception";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_EQ(Slurp(blocker), "x");
}

TEST_F(AtomicFileTest, NeverReplacesADeviceAndWritesStraightToIt) {
  ASSERT_TRUE(fs::is_character_file("/dev/null"));
  WriteFileAtomically("/dev/null", "discarded");
  EXPECT_TRUE(fs::is_character_file(fs::symlink_status("/dev/null")));
  // /dev/full fails every write: a FileError, and the device is still there.
  if (fs::exists("/dev/full")) {
    EXPECT_THROW(WriteFileAtomically("/dev/full", "x"), FileError);
    EXPECT_TRUE(fs::is_character_file(fs::symlink_status("/dev/full")));
  }
}

TEST_F(AtomicFileTest, WritesThroughAFifoWithoutReplacingIt) {
  fs::create_directories(dir_);
  const fs::path fifo = dir_ / "pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string received;
  std::thread reader([&] { received = Slurp(fifo); });
  WriteFileAtomically(fifo.string(), "through the pipe");
  reader.join();
  EXPECT_EQ(received, "through the pipe");
  EXPECT_TRUE(fs::is_fifo(fs::symlink_status(fifo)));
}

TEST_F(AtomicFileTest, FollowsSymbolicLinksAndKeepsThem) {
  fs::create_directories(dir_ / "real");
  const fs::path target = dir_ / "real" / "data.csv";
  WriteFileAtomically(target.string(), "old");
  fs::create_symlink("real/data.csv", dir_ / "link.csv");     // relative
  fs::create_symlink(dir_ / "link.csv", dir_ / "link2.csv");  // absolute, to a link
  WriteFileAtomically((dir_ / "link2.csv").string(), "new");
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir_ / "link.csv")));
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir_ / "link2.csv")));
  EXPECT_EQ(Slurp(target), "new");
  // A dangling link creates its target.
  fs::create_symlink("real/later.csv", dir_ / "dangling.csv");
  WriteFileAtomically((dir_ / "dangling.csv").string(), "made");
  EXPECT_EQ(Slurp(dir_ / "real" / "later.csv"), "made");
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir_ / "dangling.csv")));
  // A loop is refused.
  fs::create_symlink("loop_b", dir_ / "loop_a");
  fs::create_symlink("loop_a", dir_ / "loop_b");
  EXPECT_THROW(WriteFileAtomically((dir_ / "loop_a").string(), "x"), FileError);
}

TEST_F(AtomicFileTest, KeepsPermissionsAndRefusesDirectories) {
  fs::create_directories(dir_);
  const fs::path file = dir_ / "script.sh";
  WriteFileAtomically(file.string(), "a");
  fs::permissions(file, fs::perms::owner_all | fs::perms::group_read);
  WriteFileAtomically(file.string(), "b");
  EXPECT_EQ(fs::status(file).permissions() & fs::perms::all,
            fs::perms::owner_all | fs::perms::group_read);
  EXPECT_EQ(Slurp(file), "b");
  EXPECT_THROW(WriteFileAtomically(dir_.string(), "x"), FileError);
  EXPECT_TRUE(fs::is_directory(dir_));
  EXPECT_THROW(WriteFileAtomically("", "x"), FileError);
}

TEST(InstallPaths, TheShareDirectoryHoldsTheModelsAndTheEnvironmentWins) {
  const fs::path share = ShareDirectory();
  EXPECT_TRUE(fs::exists(share / "models" / "ur5e.urdf")) << share;
  EXPECT_TRUE(fs::exists(share / "datasets" / "pendulum.json")) << share;
  ::setenv("ECOTRAJ_BASE_TEST_DIR", "/some/where", 1);
  EXPECT_EQ(DataDirectory("ECOTRAJ_BASE_TEST_DIR", "models"), "/some/where");
  ::setenv("ECOTRAJ_BASE_TEST_DIR", "", 1);
  EXPECT_EQ(DataDirectory("ECOTRAJ_BASE_TEST_DIR", "models"), (share / "models").string());
  ::unsetenv("ECOTRAJ_BASE_TEST_DIR");
}

}  // namespace
}  // namespace ecotraj
