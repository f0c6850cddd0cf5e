// samples.csv (ocp/dataset/samples_file.h): the header, rows written with %.17g and read back to
// the same bits, malformed rows refused with the file and line, whole files with their data hash,
// and the text a data hash of rows in memory covers.
#include "ecotraj/ocp/dataset/samples_file.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "ecotraj/dynamics/base/hash.h"
#include "tests/common/sanitizers.h"
#include "tests/ocp/dataset/dataset_test_util.h"

namespace ecotraj::ocp {
namespace {

using namespace dataset_test;

uint64_t Bits(double x) {
  uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// Two rows of a 2-joint robot with values that %.6g would not reproduce.
SampleRows Awkward() {
  SampleRows rows;
  rows.Resize(2, 2);
  rows.traj = {3, 11};
  rows.xi << 0.0, 1.0 / 3.0;
  rows.t << 0.0, 0.1 + 0.2;
  rows.tf << 0.9, 0.9;
  rows.q0 << -kPi / 4, 1e-300, -kPi / 4, 1e-300;
  rows.qf << 5e-324, -0.0, 5e-324, -0.0;
  rows.q << 1.0 / 7.0, 2.5, -1e17, 123456789.123456789;
  rows.prior << std::nextafter(1.0, 2.0), -3.0, 0.0, 1e-5;
  rows.residual << 0.0, 0.0, -2.2250738585072014e-308, 7.0 / 3.0;
  return rows;
}

void ExpectSameBits(const SampleRows& a, const SampleRows& b) {
  ASSERT_EQ(a.nv, b.nv);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.traj, b.traj);
  for (int k = 0; k < a.size(); ++k) {
    EXPECT_EQ(Bits(a.xi(k)), Bits(b.xi(k))) << "row " << k;
    EXPECT_EQ(Bits(a.t(k)), Bits(b.t(k))) << "row " << k;
    EXPECT_EQ(Bits(a.tf(k)), Bits(b.tf(k))) << "row " << k;
    for (auto [x, y] : {std::pair{&a.q0, &b.q0}, std::pair{&a.qf, &b.qf}, std::pair{&a.q, &b.q},
                        std::pair{&a.prior, &b.prior}, std::pair{&a.residual, &b.residual}}) {
      for (int i = 0; i < a.nv; ++i) EXPECT_EQ(Bits((*x)(k, i)), Bits((*y)(k, i))) << "row " << k;
    }
  }
}

TEST(SamplesFile, Header) {
  EXPECT_EQ(SampleHeader(1), "traj,xi,t,tf,q0_1,qf_1,q_1,prior_1,residual_1");
  EXPECT_EQ(SampleHeader(2),
            "traj,xi,t,tf,q0_1,q0_2,qf_1,qf_2,q_1,q_2,prior_1,prior_2,residual_1,residual_2");
  EXPECT_EQ(SampleColumns(1), 9);
  EXPECT_EQ(SampleColumns(6), 34);
  EXPECT_EQ(SamplesFilePath("/data/set"), "/data/set/samples.csv");
}

TEST(SamplesFile, RowsReadBackToTheSameBits) {
  const SampleRows rows = Awkward();
  const std::string text = FormatSampleRows(rows);
  // One line per row, %.17g fields.
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "3,0,0,0.90000000000000002,-0.78539816339744828,1e-300,"
            "4.9406564584124654e-324,-0,0.14285714285714285,2.5,1.0000000000000002,-3,0,0");
  ExpectSameBits(ParseSampleRows(text, 2, "rows"), rows);
  // Empty lines are skipped.
  const size_t first = text.find('\n') + 1;
  ExpectSameBits(
      ParseSampleRows("\n" + text.substr(0, first) + "\n" + text.substr(first), 2, "rows"), rows);
  EXPECT_EQ(ParseSampleRows("", 2, "rows").size(), 0);
  EXPECT_EQ(FormatSampleRows(SampleRows{}), "");
}

TEST(SamplesFile, MalformedRowsNameTheSourceAndLine) {
  const std::string text = FormatSampleRows(Awkward());
  const std::string second = text.substr(text.find('\n') + 1);
  for (const auto& [bad_text, bad_line] :
       {std::pair{text + "1,2,3\n", 3},
        std::pair{second + second.substr(0, second.rfind(',')) + "\n", 2}, std::pair{"x" + text, 1},
        std::pair{text + "nan" + second, 3},
        std::pair{text.substr(0, text.size() - 1) + ",1\n", 2}}) {
    // Copies: clang 14 does not capture structured bindings in lambdas.
    const std::string bad = bad_text;
    const int line = bad_line;
    SCOPED_TRACE(bad);
    ExpectDatasetError([&] { ParseSampleRows(bad, 2, "some.csv"); },
                       {"'some.csv' line " + std::to_string(line), "not a finite number"});
    ExpectDatasetError([&] { ParseSampleRows(bad, 2, "some.csv", 10); },
                       {"'some.csv' line " + std::to_string(line + 9)});
  }
  // The trajectory id is a task index, an integer in [0, INT_MAX]: 1e300 once converted out of
  // range.
  for (const std::string id : {"1e300", "2147483648", "2.5", "-1e10", "-7"}) {
    ExpectDatasetError([&] { ParseSampleRows(id + second.substr(second.find(',')), 2, "id.csv"); },
                       {"'id.csv' line 1", "column 1 (traj) is not an integer in [0, 2147483647]"});
  }
  EXPECT_EQ(ParseSampleRows("2147483647" + second.substr(second.find(',')), 2, "id.csv").traj[0],
            2147483647);
  // Rows of 2 joints are not rows of 1 or 3.
  ExpectDatasetError([&] { ParseSampleRows(text, 1, "some.csv"); }, {"line 1"});
  ExpectDatasetError([&] { ParseSampleRows(text, 3, "some.csv"); }, {"line 1"});
}

TEST(SamplesFile, WrittenAndReadWithItsHash) {
  TempDir dir("samples");
  const std::string path = SamplesFilePath(dir.str());
  const SampleRows rows = Awkward();
  WriteSamplesFile(path, 2, FormatSampleRows(rows));
  const std::string bytes = ReadBytes(path);
  EXPECT_EQ(bytes, SampleHeader(2) + "\n" + FormatSampleRows(rows));
  const SamplesFile file = ReadSamplesFile(path, 2);
  ExpectSameBits(file.rows, rows);
  EXPECT_EQ(file.hash, HashBytes(bytes));

  ExpectDatasetError([&] { ReadSamplesFile(path, 1); },
                     {path, "unexpected header", SampleHeader(1)});
  WriteBytes(path, SampleHeader(2) + "\n");
  ExpectDatasetError([&] { ReadSamplesFile(path, 2); }, {path, "no samples"});
  WriteBytes(path, SampleHeader(2));
  ExpectDatasetError([&] { ReadSamplesFile(path, 2); }, {path, "no samples"});
  WriteBytes(path, "");
  ExpectDatasetError([&] { ReadSamplesFile(path, 2); }, {path, "unexpected header"});
  WriteBytes(path, SampleHeader(2) + ",extra\n" + FormatSampleRows(rows));
  ExpectDatasetError([&] { ReadSamplesFile(path, 2); }, {path, "unexpected header"});
  WriteBytes(path, SampleHeader(2) + "\n" + FormatSampleRows(rows) + "1,2\n");
  ExpectDatasetError([&] { ReadSamplesFile(path, 2); }, {path, "line 4"});
  ExpectDatasetError([&] { ReadSamplesFile(dir / "none.csv", 2); },
                     {"cannot open", dir / "none.csv"});
}

// A samples.csv with CRLF line endings (a Windows checkout) is the same data, with the same
// hash; what is written stays LF, and a '\r' elsewhere is a malformed row.
TEST(SamplesFile, CrlfLineEndingsReadAsLf) {
  TempDir dir("samples_crlf");
  const std::string path = SamplesFilePath(dir.str());
  const SampleRows rows = Awkward();
  const std::string lf = SampleHeader(2) + "\n" + FormatSampleRows(rows);
  std::string crlf;
  for (char c : lf) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  WriteBytes(path, crlf);
  const SamplesFile file = ReadSamplesFile(path, 2);
  ExpectSameBits(file.rows, rows);
  EXPECT_EQ(file.hash, HashBytes(lf));
  ExpectSameBits(ParseSampleRows(crlf.substr(crlf.find('\n') + 1), 2, "crlf.csv"), rows);

  WriteSamplesFile(path, 2, FormatSampleRows(file.rows));
  EXPECT_EQ(ReadBytes(path).find('\r'), std::string::npos);
  EXPECT_EQ(ReadBytes(path), lf);

  std::string stray = lf;
  stray.insert(stray.find(',', stray.find('\n')), "\r");
  WriteBytes(path, stray);
  ExpectDatasetError([&] { ReadSamplesFile(path, 2); }, {path, "line 2"});
}

// The trajectory id is an integer in [0, INT_MAX], checked before it is converted.
TEST(SamplesFile, TrajectoryIdsOutOfRangeAreRefused) {
  const std::string tail = ",0,0,1,0.1,0.2,0.3,0.3,0";  // xi, t, tf, q0, qf, q, prior, residual
  EXPECT_EQ(ParseSampleRows("7" + tail + "\n", 1, "ok.csv").traj, std::vector<int>{7});
  for (const std::string traj : {"-1", "1.5", "1e300", "3000000000"}) {
    SCOPED_TRACE(traj);
    ExpectDatasetError([&] { ParseSampleRows("0" + tail + "\n" + traj + tail + "\n", 1, "t.csv"); },
                       {"'t.csv' line 2: column 1 (traj) is not an integer in [0, 2147483647]"});
  }
}

// The rows' capacity is bounded by the text, not by its line count: a header of 64 joints over
// a million empty lines reads as no rows without allocating a million rows of 64 joints (2.5 GB;
// the child process reading it has 1 GB of address space).
TEST(SamplesFile, CapacityIsBoundedByTheText) {
#if ECOTRAJ_TEST_UNDER_ASAN
  GTEST_SKIP() << "AddressSanitizer reserves more address space than the limit";
#else
  TempDir dir("samples_lines");
  const std::string path = SamplesFilePath(dir.str());
  WriteBytes(path, SampleHeader(64) + "\n" + std::string(1000000, '\n'));
  // Exits 0 when reading gives the DatasetError "no samples" within the limit.
  const auto read_with_1_gib = [&path] {
    const rlimit limit{rlim_t{1} << 30, rlim_t{1} << 30};
    setrlimit(RLIMIT_AS, &limit);
    try {
      ReadSamplesFile(path, 64);
    } catch (const DatasetError& e) {
      std::_Exit(std::string(e.what()).find("no samples") != std::string::npos ? 0 : 2);
    } catch (...) {
      std::_Exit(3);
    }
    std::_Exit(4);
  };
  EXPECT_EXIT(read_with_1_gib(), ::testing::ExitedWithCode(0), "");
#endif
}

TEST(SamplesFile, HashTextLayout) {
  SampleRows rows;
  rows.Resize(1, 2);
  rows.traj = {4};
  rows.xi << 0.5;
  rows.t << 99.0;  // not part of it
  rows.tf << 2.0;
  rows.q0 << 1, 2;
  rows.qf << 3, 4;
  rows.q << 5, 6;
  rows.prior << 99, 99;  // not part of it
  rows.residual << 0.1, 0;
  EXPECT_EQ(HashText(rows), "4,0.5,1,2,3,4,2,5,6,0.10000000000000001,0\n");
  EXPECT_EQ(HashText(SampleRows{}), "");
}

}  // namespace
}  // namespace ecotraj::ocp
