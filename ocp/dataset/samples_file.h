// samples.csv, the rows of a dataset: plain CSV, readable as is by numpy or pandas. This file
// is the one writer and the one reader of the format.
//
//   header  traj,xi,t,tf,q0_1..q0_n,qf_1..qf_n,q_1..q_n,prior_1..prior_n,residual_1..residual_n
//   rows    one per sample: the trajectory id (an integer), xi = t / tf, t (s), tf (s), the
//           task's q0 and qf, the optimum q, the cubic prior and residual = q - prior (rad);
//           every real field as %.17g (it reads back to the same double); each row ends in '\n'.
// Reading also accepts CRLF line endings ("\r\n", e.g. after a Windows checkout) as if they were
// '\n'; the writer always writes '\n'.
// A trajectory's rows are consecutive, in increasing t (sampling.h). The writer stores
// q = prior + residual as computed in double, so the identity holds exactly in the file.
//
// Data hashes: a file's data is identified by HashBytes (dynamics/base/hash.h) of its bytes;
// rows that exist only in memory (added by active learning) by HashBytes of HashText(rows).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace ecotraj::ocp {

/// Rows of samples.csv, column by column: R rows of a robot with n joints.
struct SampleRows {
  int nv = 0;                                  ///< n
  std::vector<int> traj;                       ///< R trajectory ids
  Eigen::VectorXd xi, t, tf;                   ///< R
  Eigen::MatrixXd q0, qf, q, prior, residual;  ///< R x n

  int size() const { return static_cast<int>(traj.size()); }
  /// Sizes every column for `rows` rows of `nv` joints (contents unspecified).
  void Resize(int rows, int nv);
};

/// DIR/samples.csv.
std::string SamplesFilePath(const std::string& dir);

/// 4 + 5 n: the number of fields of a row.
int SampleColumns(int nv);

/// The header line for n joints (without the newline).
std::string SampleHeader(int nv);

/// The rows as CSV text (no header), each ending in '\n'.
std::string FormatSampleRows(const SampleRows& rows);

/// Parses CSV rows without a header (empty lines are skipped, a '\r' before a '\n' is ignored)
/// for n joints. Throws DatasetError
/// "'<source>' line L: column C is not a finite number or the row has the wrong length", where
/// the first line of `text` is line `first_line`.
SampleRows ParseSampleRows(const std::string& text, int nv, const std::string& source,
                           int first_line = 1);

/// Writes samples.csv at `path` atomically: the header for n joints, then `rows_text`
/// (FormatSampleRows output, possibly of several trajectories concatenated).
void WriteSamplesFile(const std::string& path, int nv, const std::string& rows_text);

/// A samples.csv read back, with its data hash (HashBytes of the file's bytes, CRLF line endings
/// read as LF).
struct SamplesFile {
  SampleRows rows;
  std::string hash;
};

/// Reads samples.csv of a robot with n joints. Throws DatasetError naming the file: it cannot be
/// read, its header is not that of n joints, a row is malformed (with the line), or it has no
/// rows.
SamplesFile ReadSamplesFile(const std::string& path, int nv);

/// The text a data hash of rows held in memory covers: per row traj, xi, q0_1..q0_n,
/// qf_1..qf_n, tf, q_1..q_n, residual_1..residual_n, comma-separated, %.17g, each row ending in
/// '\n' (t and prior are not part of it and may be left empty).
std::string HashText(const SampleRows& rows);

}  // namespace ecotraj::ocp
