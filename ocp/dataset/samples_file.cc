#include "ecotraj/ocp/dataset/samples_file.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>

#include "ecotraj/dynamics/base/atomic_file.h"
#include "ecotraj/dynamics/base/format.h"
#include "ecotraj/dynamics/base/hash.h"
#include "ecotraj/ocp/dataset/dataset_error.h"
#include "ecotraj/ocp/dataset/read_text.h"

namespace ecotraj::ocp {
namespace {

void AppendField(double x, std::string* out) {
  *out += ',';
  *out += FormatExact(x);
}

// One line per row: the trajectory id, then the row's entries of `columns` in order (one of a
// vector, n of a matrix), each ending in '\n'.
std::string RowsText(const SampleRows& rows,
                     std::initializer_list<Eigen::Ref<const Eigen::MatrixXd>> columns) {
  std::string text;
  for (int k = 0; k < rows.size(); ++k) {
    text += std::to_string(rows.traj[k]);
    for (const Eigen::Ref<const Eigen::MatrixXd>& c : columns) {
      for (Eigen::Index i = 0; i < c.cols(); ++i) AppendField(c(k, i), &text);
    }
    text += '\n';
  }
  return text;
}

}  // namespace

void SampleRows::Resize(int rows, int n) {
  nv = n;
  traj.resize(rows);
  xi.resize(rows);
  t.resize(rows);
  tf.resize(rows);
  for (Eigen::MatrixXd* m : {&q0, &qf, &q, &prior, &residual}) m->resize(rows, n);
}

std::string SamplesFilePath(const std::string& dir) {
  return (std::filesystem::path(dir) / "samples.csv").string();
}

int SampleColumns(int nv) { return 4 + 5 * nv; }

std::string SampleHeader(int nv) {
  std::string header = "traj,xi,t,tf";
  for (const char* name : {"q0", "qf", "q", "prior", "residual"}) {
    for (int i = 1; i <= nv; ++i) header += std::string(",") + name + "_" + std::to_string(i);
  }
  return header;
}

std::string FormatSampleRows(const SampleRows& rows) {
  return RowsText(rows,
                  {rows.xi, rows.t, rows.tf, rows.q0, rows.qf, rows.q, rows.prior, rows.residual});
}

SampleRows ParseSampleRows(const std::string& text, int nv, const std::string& source,
                           int first_line) {
  const int columns = SampleColumns(nv);
  SampleRows rows;
  // At most one row per line; shrunk to the rows found at the end.
  rows.Resize(static_cast<int>(std::count(text.begin(), text.end(), '\n')) + 1, nv);
  std::vector<double> field(columns);
  int count = 0;
  int line_number = first_line;
  for (size_t begin = 0; begin < text.size(); ++line_number) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(begin, end - begin);
    begin = end + 1;
    if (line.empty()) continue;
    const char* p = line.c_str();
    for (int c = 0; c < columns; ++c) {
      char* stop = nullptr;
      field[c] = std::strtod(p, &stop);
      const bool last = c == columns - 1;
      if (stop == p || !std::isfinite(field[c]) || (last ? *stop != '\0' : *stop != ',')) {
        throw DatasetError("'" + source + "' line " + std::to_string(line_number) + ": column " +
                           std::to_string(c + 1) +
                           " is not a finite number or the row has the wrong length");
      }
      p = stop + (last ? 0 : 1);
    }
    // The trajectory id is an integer an int holds (a larger one would not convert).
    if (field[0] != std::floor(field[0]) || std::abs(field[0]) > std::numeric_limits<int>::max()) {
      throw DatasetError("'" + source + "' line " + std::to_string(line_number) +
                         ": column 1 (traj) is not an integer trajectory id");
    }
    rows.traj[count] = static_cast<int>(field[0]);
    rows.xi(count) = field[1];
    rows.t(count) = field[2];
    rows.tf(count) = field[3];
    int c = 4;
    for (Eigen::MatrixXd* m : {&rows.q0, &rows.qf, &rows.q, &rows.prior, &rows.residual}) {
      for (int i = 0; i < nv; ++i) (*m)(count, i) = field[c++];
    }
    ++count;
  }
  rows.traj.resize(count);
  for (Eigen::VectorXd* v : {&rows.xi, &rows.t, &rows.tf}) v->conservativeResize(count);
  for (Eigen::MatrixXd* m : {&rows.q0, &rows.qf, &rows.q, &rows.prior, &rows.residual}) {
    m->conservativeResize(count, Eigen::NoChange);
  }
  return rows;
}

void WriteSamplesFile(const std::string& path, int nv, const std::string& rows_text) {
  WriteFileAtomically(path, SampleHeader(nv) + "\n" + rows_text);
}

SamplesFile ReadSamplesFile(const std::string& path, int nv) {
  const std::string text = ReadText(path, "samples file");
  const size_t header_end = std::min(text.find('\n'), text.size());
  const std::string expected = SampleHeader(nv);
  if (text.compare(0, header_end, expected) != 0 || header_end != expected.size()) {
    throw DatasetError("'" + path + "' has an unexpected header (expected " + std::to_string(nv) +
                       " joints: " + expected + ")");
  }
  SamplesFile file;
  file.rows =
      ParseSampleRows(header_end < text.size() ? text.substr(header_end + 1) : "", nv, path, 2);
  if (file.rows.size() == 0) throw DatasetError("'" + path + "' has no samples");
  file.hash = HashBytes(text);
  return file;
}

std::string HashText(const SampleRows& rows) {
  return RowsText(rows, {rows.xi, rows.q0, rows.qf, rows.tf, rows.q, rows.residual});
}

}  // namespace ecotraj::ocp
