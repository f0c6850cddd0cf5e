// The shared test helpers read what the programs write: CSV and Markdown tables from
// experiments/common/report.h back cell for cell, PNG files, scratch folders, seeded tasks, and
// the gnuplot rule of the plot tests (fail in CI, skip elsewhere), and the checks of thrown errors
// and of option structs.
#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "ecotraj/experiments/common/report.h"
#include "tests/common/errors.h"
#include "tests/common/files.h"
#include "tests/common/gnuplot.h"
#include "tests/common/json.h"
#include "tests/common/options.h"
#include "tests/common/png.h"
#include "tests/common/scoped_env.h"
#include "tests/common/tables.h"
#include "tests/common/tasks.h"

namespace ecotraj::test {
namespace {

namespace fs = std::filesystem;

experiments::Table ExampleTable() {
  experiments::Table t({{"name"}, {"value, J", "%.2f"}, {"count"}}, "Example | title");
  t.AddRow({"plain", 0.1, 3});
  t.AddRow({"with,comma", 1e-300, -7});
  t.AddRow({"say \"hi\"", std::numeric_limits<double>::quiet_NaN(), experiments::Cell()});
  t.AddRow({"line\nbreak", 12.345678901234567, 43344});
  t.AddRow({"a|b", -0.25, std::string()});
  return t;
}

TEST(TestTables, CsvReadsBackEveryCell) {
  const TextTable t = ParseCsv(ExampleTable().ToCsv());
  EXPECT_EQ(t.header, (std::vector<std::string>{"name", "value, J", "count"}));
  ASSERT_EQ(t.num_rows(), 5u);
  EXPECT_EQ(t.Cell(1, "name"), "with,comma");
  EXPECT_EQ(t.Cell(2, "name"), "say \"hi\"");
  EXPECT_EQ(t.Cell(3, "name"), "line\nbreak");
  EXPECT_EQ(t.Number(0, "value, J"), 0.1);
  EXPECT_EQ(t.Number(1, "value, J"), 1e-300);
  EXPECT_TRUE(std::isnan(t.Number(2, "value, J")));
  EXPECT_EQ(t.Number(3, "value, J"), 12.345678901234567);
  EXPECT_EQ(t.Number(3, "count"), 43344);
  EXPECT_EQ(t.Cell(2, "count"), "");
  EXPECT_EQ(t.Find({{"name", "a|b"}}), 4u);
  EXPECT_THROW(t.Column("missing"), std::out_of_range);
  EXPECT_THROW(t.Find({{"name", "nobody"}}), std::out_of_range);
  EXPECT_EQ(ParseCsv("a,b\r\n1,\r\n").rows, (std::vector<std::vector<std::string>>{{"1", ""}}));
  EXPECT_EQ(ParseCsv("a\n1").rows.size(), 1u);  // no final line break
}

TEST(TestTables, MarkdownReadsBackTitleHeaderAndCells) {
  const experiments::Table example = ExampleTable();
  const TextTable t = ParseMarkdownTable(example.ToMarkdown());
  EXPECT_EQ(t.title, "Example | title");
  EXPECT_EQ(t.header, ParseCsv(example.ToCsv()).header);
  ASSERT_EQ(t.num_rows(), example.num_rows());
  for (std::size_t r = 0; r < example.num_rows(); ++r) {
    for (std::size_t c = 0; c < example.columns().size(); ++c) {
      std::string shown = example.FormatCell(r, c);
      for (char& ch : shown) ch = ch == '\n' ? ' ' : ch;
      EXPECT_EQ(t.rows[r][c], shown) << "row " << r << " column " << c;
    }
  }
  EXPECT_EQ(t.Cell(4, "name"), "a|b");
  const TextTable untitled = ParseMarkdownTable("| x | y |\n|---|---|\n| 1 | 2 |\n");
  EXPECT_EQ(untitled.title, "");
  EXPECT_EQ(untitled.Number(0, "y"), 2.0);
}

TEST(TestTables, MalformedInputIsAFailure) {
  EXPECT_NONFATAL_FAILURE(ParseCsv("a,b\n1\n"), "has 1 fields, the header 2");
  EXPECT_NONFATAL_FAILURE(ParseCsv("a\n\"open\n"), "inside a quoted field");
  EXPECT_NONFATAL_FAILURE(ParseNumber("1.5x", "here"), "'1.5x' is not a number");
  EXPECT_NONFATAL_FAILURE(ParseNumber(""), "is not a number");
  EXPECT_NONFATAL_FAILURE(ParseMarkdownTable("no table\n"), "no Markdown table header");
  EXPECT_NONFATAL_FAILURE(ToNumbers(ParseCsv("a,b\n1,two\n")), "'two' is not a number");
  EXPECT_EQ(ToNumbers(ParseCsv("a,b\n1,2e3\n")).rows,
            (std::vector<std::vector<double>>{{1.0, 2000.0}}));
}

TEST(TestFiles, TempDirIsFreshAndRemovedWithItsContents) {
  fs::path kept;
  {
    const TempDir a("common_test"), b("common_test");
    EXPECT_NE(a.path(), b.path());
    EXPECT_TRUE(fs::is_directory(a.path()));
    EXPECT_TRUE(fs::is_empty(a.path()));
    fs::create_directories(a.path() / "sub");
    WriteBytes(a / "sub/file", std::string("x\0y", 3));
    EXPECT_EQ(ReadBytes(a / "sub/file"), std::string("x\0y", 3));
    fs::permissions(a.path(), fs::perms::owner_read | fs::perms::owner_exec);
    kept = a.path();
  }
  EXPECT_FALSE(fs::exists(kept));
  EXPECT_NONFATAL_FAILURE(ReadBytes(kept / "none"), "cannot open");
}

TEST(TestPng, AcceptsAWholePngAndRefusesOthers) {
  const TempDir dir("common_test");
  // The smallest valid PNG: 1 x 1, grey, one IDAT.
  const std::string png(
      "\x89\x50\x4e\x47\x0d\x0a\x1a\x0a"
      "\x00\x00\x00\x0d\x49\x48\x44\x52\x00\x00\x00\x01\x00\x00\x00\x01\x08\x00\x00\x00"
      "\x00\x3a\x7e\x9b\x55"
      "\x00\x00\x00\x0a\x49\x44\x41\x54\x78\x9c\x63\x60\x00\x00\x00\x02\x00\x01\x48"
      "\xaf\xa4\x71"
      "\x00\x00\x00\x00\x49\x45\x4e\x44\xae\x42\x60\x82",
      67);
  WriteBytes(dir / "ok.png", png);
  PngInfo info;
  EXPECT_TRUE(IsPng(dir / "ok.png", &info));
  EXPECT_EQ(info.width, 1);
  EXPECT_EQ(info.height, 1);
  EXPECT_EQ(info.bytes, png.size());
  WriteBytes(dir / "cut.png", png.substr(0, png.size() - 5));
  EXPECT_FALSE(IsPng(dir / "cut.png"));
  WriteBytes(dir / "text.png", "not a png, just text of some length.........................");
  EXPECT_FALSE(IsPng(dir / "text.png"));
  EXPECT_FALSE(IsPng(dir / "missing.png"));
}

TEST(TestJson, ParsesAndNamesMissingKeys) {
  const nlohmann::json j = ParseJson(R"({"a": [1, 2.5], "b": {"c": true}})");
  EXPECT_TRUE(HasKeys(j, {"a", "b"}));
  const ::testing::AssertionResult missing = HasKeys(j, {"a", "x", "y"});
  EXPECT_FALSE(missing);
  EXPECT_STREQ(missing.message(), "missing keys: x, y");
  EXPECT_EQ(ToVector(j["a"]), Eigen::Vector2d(1.0, 2.5));
  EXPECT_THROW(ToVector(j["b"]), nlohmann::json::exception);
  EXPECT_NONFATAL_FAILURE(ParseJson("{\"a\": "), "not JSON");
}

void ThrowNothing() {
  ExpectErrorMentioning<std::out_of_range>([] {}, {}, "std::out_of_range");
}
void ThrowAnother() {
  ExpectErrorMentioning<std::out_of_range>([] { throw std::runtime_error("x"); }, {},
                                           "std::out_of_range");
}
void ThrowWithoutTheFragment() {
  ExpectErrorMentioning<std::out_of_range>([] { throw std::out_of_range("index 7"); }, {"8"},
                                           "std::out_of_range");
}

TEST(TestErrors, TheTypeAndEveryFragmentAreChecked) {
  ExpectErrorMentioning<std::out_of_range>([] { throw std::out_of_range("index 7 of 3"); },
                                           {"7", "of 3"}, "std::out_of_range");
  EXPECT_NONFATAL_FAILURE(ThrowNothing(), "no std::out_of_range");
  EXPECT_NONFATAL_FAILURE(ThrowAnother(), "not a std::out_of_range: x");
  EXPECT_NONFATAL_FAILURE(ThrowWithoutTheFragment(), "'index 7' does not mention '8'");
}

// Options refusing count < 1 with an error naming the field.
struct CountOptions {
  int count = 1;
  bool IsValid(std::string* error) const {
    if (count >= 1) return true;
    if (error) *error = "count must be >= 1";
    return false;
  }
};

void RefuseNamingAnotherField() {
  ExpectEachRefused<CountOptions>({{"size", [](auto* o) { o->count = 0; }}});
}

TEST(TestOptions, EachSpoiledFieldMustBeRefusedByName) {
  int also = 0;
  ExpectEachRefused<CountOptions>(
      {{"count", [](auto* o) { o->count = 0; }}, {"count", [](auto* o) { o->count = -5; }}},
      [&](const CountOptions& o, const std::string& field) {
        EXPECT_LT(o.count, 1);
        EXPECT_EQ(field, "count");
        ++also;
      });
  EXPECT_EQ(also, 2);
  EXPECT_NONFATAL_FAILURE(RefuseNamingAnotherField(), "count must be >= 1");
}

TEST(TestTasks, SeededTasksAreReproducibleAndInRange) {
  const std::vector<ocp::Task> a = RandomTasks(3, 50, 1.5, 0.5, 2.0, 7),
                               b = RandomTasks(3, 50, 1.5, 0.5, 2.0, 7);
  ASSERT_EQ(a.size(), 50u);
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].q0, b[k].q0);
    EXPECT_EQ(a[k].qf, b[k].qf);
    EXPECT_EQ(a[k].tf, b[k].tf);
    EXPECT_EQ(a[k].q0.size(), 3);
    EXPECT_LE(a[k].q0.cwiseAbs().maxCoeff(), 1.5) << Describe(a[k]);
    EXPECT_LE(a[k].qf.cwiseAbs().maxCoeff(), 1.5) << Describe(a[k]);
    EXPECT_GE(a[k].tf, 0.5);
    EXPECT_LE(a[k].tf, 2.0);
  }
  EXPECT_NE(a[0].q0, RandomTasks(3, 1, 1.5, 0.5, 2.0, 8)[0].q0);
  // The draw order: tf, then q0_i, qf_i joint by joint.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0), t(1.0, 2.0);
  const double tf = t(rng), q01 = u(rng), qf1 = u(rng);
  const ocp::Task first = RandomTasks(1, 1, 1.0, 1.0, 2.0, 3)[0];
  EXPECT_EQ(first.tf, tf);
  EXPECT_EQ(first.q0(0), q01);
  EXPECT_EQ(first.qf(0), qf1);
  EXPECT_EQ(Describe({Eigen::Vector2d(0.5, -1), Eigen::Vector2d(0, 2), 1.25}),
            "q0 = (0.5, -1), qf = (0, 2), tf = 1.25");
}

TEST(TestGnuplot, MissingGnuplotFailsInCiAndSkipsElsewhere) {
  const ScopedEnv gnuplot("ECOTRAJ_GNUPLOT", "/nonexistent/gnuplot");
  std::string message;
  for (const char* ci : {"true", "1", "yes"}) {
    const ScopedEnv env("CI", ci);
    EXPECT_TRUE(InCi()) << ci;
    EXPECT_EQ(CheckGnuplot(&message), Gnuplot::kMissingInCi) << ci;
    EXPECT_NE(message.find("gnuplot is required when CI is set"), std::string::npos) << message;
    EXPECT_NE(message.find("/nonexistent/gnuplot"), std::string::npos) << message;
  }
  for (const char* ci : {static_cast<const char*>(nullptr), "", "0", "false"}) {
    const ScopedEnv env("CI", ci);
    EXPECT_FALSE(InCi()) << (ci ? ci : "(unset)");
    EXPECT_EQ(CheckGnuplot(&message), Gnuplot::kMissing);
    EXPECT_NE(message.find("skipped"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace ecotraj::test
