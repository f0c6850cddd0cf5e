#include "ecotraj/experiments/common/report.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "ecotraj/dynamics/base/error.h"
#include "tests/common/files.h"
#include "tests/common/gnuplot.h"
#include "tests/common/png.h"
#include "tests/common/scoped_env.h"

namespace ecotraj::experiments {
namespace {

namespace fs = std::filesystem;

using test::ReadBytes;

// Files in `dir` whose name marks an unfinished write.
std::vector<std::string> TemporaryFiles(const fs::path& dir) {
  std::vector<std::string> found;
  if (!fs::is_directory(dir)) return found;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.find(".tmp") != std::string::npos) found.push_back(name);
  }
  return found;
}

// A scratch folder per test; $ECOTRAJ_GNUPLOT is restored after each.
class ReportTest : public ::testing::Test {
 protected:
  test::TempDir tmp_{"report_test"};
  const fs::path dir_ = tmp_.path();
  test::ScopedEnv gnuplot_{"ECOTRAJ_GNUPLOT"};
};

// ---- tables ---------------------------------------------------------------------------------

Table ExampleTable() {
  Table t({{"system"}, {"saving (ours) [%]", "%.1f"}, {"paper", "%.1f %%"}, {"samples"}},
          "Savings against the cubic prior");
  t.AddRow({"pendulum", 12.345, 12.0, 1008});
  t.AddRow({"a|b", Cell(), 7.25, Cell()});
  return t;
}

TEST(ReportTableTest, MarkdownKnownAnswer) {
  EXPECT_EQ(ExampleTable().ToMarkdown(),
            "**Savings against the cubic prior**\n"
            "\n"
            "| system   | saving (ours) [%] | paper  | samples |\n"
            "|----------|-------------------|--------|---------|\n"
            "| pendulum | 12.3              | 12.0 % | 1008    |\n"
            "| a\\|b     |                   | 7.2 %  |         |\n");
}

TEST(ReportTableTest, MarkdownWithoutTitlePadsUtf8ByCodePointAndFlattensLineBreaks) {
  Table t({{"t [µs]", "%.2f"}, {"x"}});
  t.AddRow({0.5, "two\nlines"});
  EXPECT_EQ(t.ToMarkdown(),
            "| t [µs] | x         |\n"
            "|--------|-----------|\n"
            "| 0.50   | two lines |\n");
}

TEST(ReportTableTest, CsvQuotesAsRfc4180AndWritesNumbersExactly) {
  Table t({{"name"}, {"value, J", "%.1f"}, {"count"}}, "ignored in CSV");
  t.AddRow({"plain", 0.1, 3});
  t.AddRow({"with,comma", 1e-300, -7});
  t.AddRow({"say \"hi\"", std::numeric_limits<double>::quiet_NaN(), Cell()});
  t.AddRow({"line\nbreak", 12.345678901234567, 43344});
  t.AddRow({Cell(), -0.25, std::string()});
  EXPECT_EQ(t.ToCsv(),
            "name,\"value, J\",count\n"
            "plain,0.1,3\n"
            "\"with,comma\",1e-300,-7\n"
            "\"say \"\"hi\"\"\",nan,\n"
            "\"line\nbreak\",12.345678901234567,43344\n"
            ",-0.25,\n");
}

TEST(ReportTableTest, FormatCellUsesTheColumnFormatForNumbersOnly) {
  Table t({{"a", "%+.2e"}, {"b", "%8.3f"}});
  t.AddRow({1234.5, "text"});
  t.AddRow({12, Cell()});
  EXPECT_EQ(t.FormatCell(0, 0), "+1.23e+03");
  EXPECT_EQ(t.FormatCell(0, 1), "text");
  EXPECT_EQ(t.FormatCell(1, 0), "12");
  EXPECT_EQ(t.FormatCell(1, 1), "");
  EXPECT_TRUE(t.cell(1, 1).empty());
  EXPECT_EQ(t.cell(1, 0).kind(), Cell::Kind::kInteger);
}

TEST(ReportTableTest, RefusesBadFormatsAndRowSizes) {
  EXPECT_THROW(Table({{"a", "%d"}}), ecotraj::InvalidArgument);
  EXPECT_THROW(Table({{"a", "%s"}}), ecotraj::InvalidArgument);
  EXPECT_THROW(Table({{"a", "%f %f"}}), ecotraj::InvalidArgument);
  EXPECT_THROW(Table({{"a", "no conversion"}}), ecotraj::InvalidArgument);
  EXPECT_THROW(Table({{"a", "%*f"}}), ecotraj::InvalidArgument);
  EXPECT_THROW(Table(std::vector<Column>{}), ecotraj::InvalidArgument);
  EXPECT_NO_THROW(Table({{"a", "%.1f%%"}, {"b", "%-10.4g"}, {"c", "~%lf ms"}}));
  Table t({"a", "b"});
  try {
    t.AddRow({1.0});
    FAIL() << "a short row was accepted";
  } catch (const ecotraj::InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "row 1 has 1 cells, the table has 2 columns");
  }
  EXPECT_EQ(t.num_rows(), 0u);
}

TEST_F(ReportTest, WritesCsvAndMarkdownIntoNewFolders) {
  const Table t = ExampleTable();
  const fs::path out = dir_ / "a" / "b";
  const Status s = t.Write(out.string(), "savings");
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_TRUE(s.message.empty());
  EXPECT_EQ(ReadBytes(out / "savings.csv"), t.ToCsv());
  EXPECT_EQ(ReadBytes(out / "savings.md"), t.ToMarkdown());
  EXPECT_TRUE(TemporaryFiles(out).empty());
}

TEST_F(ReportTest, FailedWriteReportsTheCauseAndLeavesNoFile) {
  const Table t = ExampleTable();
  // A folder that cannot be created: its parent is a regular file (refused even for root).
  std::ofstream(dir_ / "not_a_folder") << "x";
  const fs::path blocked = dir_ / "not_a_folder" / "out";
  Status s = t.Write(blocked.string(), "savings");
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("savings.csv"), std::string::npos) << s.message;
  EXPECT_FALSE(fs::exists(blocked));

  // The target is a folder: the complete temporary file cannot replace it and is removed.
  fs::create_directories(dir_ / "savings.csv" / "inside");
  s = t.WriteCsv((dir_ / "savings.csv").string());
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("savings.csv"), std::string::npos) << s.message;
  EXPECT_TRUE(fs::is_directory(dir_ / "savings.csv"));
  EXPECT_TRUE(TemporaryFiles(dir_).empty());

  // Names with a folder in them are refused.
  EXPECT_FALSE(t.Write(dir_.string(), "sub/savings").ok);
}

TEST_F(ReportTest, UnwritableFolderGivesAnErrorAndNoFile) {
  if (::geteuid() == 0) GTEST_SKIP() << "permissions do not bind root";
  const fs::path ro = dir_ / "read_only";
  fs::create_directories(ro);
  fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
  const Status s = ExampleTable().WriteMarkdown((ro / "t.md").string());
  fs::permissions(ro, fs::perms::owner_all);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("t.md"), std::string::npos) << s.message;
  EXPECT_TRUE(fs::is_empty(ro));
}

// ---- plots ----------------------------------------------------------------------------------

void ExpectPlotFiles(const fs::path& dir, const std::string& name, int width, int height) {
  test::PngInfo png;
  EXPECT_TRUE(test::IsPng(dir / (name + ".png"), &png));
  EXPECT_EQ(png.width, width);
  EXPECT_EQ(png.height, height);
  EXPECT_GT(fs::file_size(dir / (name + ".dat")), 0u);
  EXPECT_GT(fs::file_size(dir / (name + ".gp")), 0u);
  EXPECT_TRUE(TemporaryFiles(dir).empty());
}

LinePlot ExampleLinePlot(int panels) {
  LinePlot plot;
  plot.title = "Example trajectory";
  for (int p = 0; p < panels; ++p) {
    Panel panel;
    panel.title = "joint " + std::to_string(p + 1);
    panel.x_label = "t [s]";
    panel.y_label = "q_" + std::to_string(p + 1) + " [rad]";
    Series optimum{"optimum", {}, {}}, prior{"cubic prior", {}, {}};
    for (int i = 0; i <= 50; ++i) {
      const double t = 0.02 * i;
      optimum.x.push_back(t);
      optimum.y.push_back(std::sin(3 * t + p));
      prior.x.push_back(t);
      prior.y.push_back(i == 25 ? std::nan("") : 3 * t * t - 2 * t * t * t);
    }
    panel.series = {optimum, prior};
    plot.panels.push_back(panel);
  }
  return plot;
}

TEST_F(ReportTest, LinePlotWithLogAxis) {
  ECOTRAJ_REQUIRE_GNUPLOT();
  LinePlot plot;
  Panel panel;
  panel.title = "Training loss";
  panel.x_label = "iteration";
  panel.y_label = "loss";
  panel.log_y = true;
  for (int m = 0; m < 3; ++m) {
    Series s{"member " + std::to_string(m), {}, {}};
    for (int i = 0; i < 100; ++i) {
      s.x.push_back(i);
      s.y.push_back(std::exp(-0.05 * i * (m + 1)) + 1e-3);
    }
    panel.series.push_back(s);
  }
  plot.panels.push_back(panel);
  const Status s = RenderLinePlot(plot, dir_.string(), "loss");
  ASSERT_TRUE(s.ok) << s.message;
  ExpectPlotFiles(dir_, "loss", 900, 600);
}

TEST_F(ReportTest, MultiPanelLinePlot) {
  ECOTRAJ_REQUIRE_GNUPLOT();
  const Status s = RenderLinePlot(ExampleLinePlot(6), (dir_ / "trajectories").string(), "ur5e");
  ASSERT_TRUE(s.ok) << s.message;
  ExpectPlotFiles(dir_ / "trajectories", "ur5e", 900, 750);  // 3 rows of 2 panels.
}

TEST_F(ReportTest, ViolinPlot) {
  ECOTRAJ_REQUIRE_GNUPLOT();
  ViolinPlot plot;
  plot.title = "Energy saving per task";
  plot.y_label = "saving [%]";
  std::vector<double> a, b, c = {5.0};
  for (int i = 0; i < 200; ++i) {
    a.push_back(10 + 3 * std::sin(0.37 * i));
    b.push_back(14 + 5 * std::cos(0.11 * i) * std::sin(0.7 * i));
  }
  plot.samples = {{"NN", a}, {"GP", b}, {"empty", {}}, {"one value", c}};
  const Status s = RenderViolinPlot(plot, dir_.string(), "savings");
  ASSERT_TRUE(s.ok) << s.message;
  ExpectPlotFiles(dir_, "savings", 900, 600);

  plot.log_y = true;
  plot.y_label = "time [s]";
  const Status log_status = RenderViolinPlot(plot, dir_.string(), "times");
  ASSERT_TRUE(log_status.ok) << log_status.message;
  ExpectPlotFiles(dir_, "times", 900, 600);
}

TEST_F(ReportTest, GroupedBarChart) {
  ECOTRAJ_REQUIRE_GNUPLOT();
  BarChart chart;
  chart.title = "Ablation";
  chart.y_label = "saving [%]";
  chart.groups = {"pendulum", "SCARA", "UR5e"};
  chart.series = {{"ours", {12.1, 8.4, -1.5}},
                  {"paper", {12.0, std::nan(""), 6.2}},
                  {"naive", {3.0, 2.0, 1.0}}};
  chart.width_px = 640;
  chart.height_px = 480;
  const Status s = RenderBarChart(chart, dir_.string(), "ablation");
  ASSERT_TRUE(s.ok) << s.message;
  ExpectPlotFiles(dir_, "ablation", 640, 480);

  chart.log_y = true;
  const Status log_status = RenderBarChart(chart, dir_.string(), "ablation_log");
  ASSERT_TRUE(log_status.ok) << log_status.message;
  ExpectPlotFiles(dir_, "ablation_log", 640, 480);
}

TEST_F(ReportTest, ScriptRerendersInItsFolder) {
  ECOTRAJ_REQUIRE_GNUPLOT();
  ASSERT_TRUE(RenderLinePlot(ExampleLinePlot(2), dir_.string(), "two").ok);
  fs::remove(dir_ / "two.png");
  const std::string command =
      "cd '" + dir_.string() + "' && '" + FindGnuplot() + "' two.gp >/dev/null 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0);
  ExpectPlotFiles(dir_, "two", 900, 600);
}

TEST_F(ReportTest, MissingGnuplotIsAnErrorAndKeepsThePreviousPng) {
  const fs::path png = dir_ / "plot.png";
  std::ofstream(png) << "previous";
  ::setenv("ECOTRAJ_GNUPLOT", "/nonexistent/gnuplot", 1);
  EXPECT_TRUE(FindGnuplot().empty());
  const Status s = RenderLinePlot(ExampleLinePlot(1), dir_.string(), "plot");
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("ECOTRAJ_GNUPLOT"), std::string::npos) << s.message;
  EXPECT_EQ(ReadBytes(png), "previous");
  EXPECT_TRUE(fs::exists(dir_ / "plot.gp"));  // Data and script are kept for a later render.
  EXPECT_TRUE(fs::exists(dir_ / "plot.dat"));

  ::setenv("ECOTRAJ_GNUPLOT", "no-such-gnuplot-program", 1);
  const Status not_on_path =
      RenderBarChart({"", "", false, {"g"}, {{"s", {1.0}}}, 900, 600}, dir_.string(), "plot");
  EXPECT_FALSE(not_on_path.ok);
  EXPECT_NE(not_on_path.message.find("not found on PATH"), std::string::npos)
      << not_on_path.message;
  EXPECT_EQ(ReadBytes(png), "previous");
}

TEST_F(ReportTest, FailingGnuplotIsAnErrorAndLeavesNoPng) {
  ::setenv("ECOTRAJ_GNUPLOT", "false", 1);  // Found on PATH, exits with status 1.
  ASSERT_FALSE(FindGnuplot().empty());
  const Status s = RenderLinePlot(ExampleLinePlot(1), dir_.string(), "plot");
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("exited with status 1"), std::string::npos) << s.message;
  EXPECT_FALSE(fs::exists(dir_ / "plot.png"));
  EXPECT_TRUE(TemporaryFiles(dir_).empty());
}

TEST_F(ReportTest, InvalidPlotInputIsAnError) {
  LinePlot plot = ExampleLinePlot(1);
  plot.panels[0].series[0].y.pop_back();
  Status s = RenderLinePlot(plot, dir_.string(), "bad");
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("x has 51 values, y has 50"), std::string::npos) << s.message;
  EXPECT_FALSE(RenderLinePlot(LinePlot{}, dir_.string(), "empty").ok);
  EXPECT_FALSE(RenderViolinPlot(ViolinPlot{}, dir_.string(), "empty").ok);
  BarChart chart{"", "", false, {"a", "b"}, {{"s", {1.0}}}, 900, 600};
  EXPECT_FALSE(RenderBarChart(chart, dir_.string(), "bad").ok);
  EXPECT_FALSE(RenderLinePlot(ExampleLinePlot(1), dir_.string(), "a/b").ok);
  EXPECT_FALSE(fs::exists(dir_ / "bad.png"));
}

}  // namespace
}  // namespace ecotraj::experiments
