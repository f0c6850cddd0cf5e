// Fuzz target: samples.csv (ocp/dataset/samples_file.h). The first byte picks the joint count
// n = 1 + byte % 6; the rest is the file, read with ReadSamplesFile and its rows (after the first
// line) parsed with ParseSampleRows. Refusals are DatasetError; rows read must be finite and of
// n joints.
#include <cstdlib>

#include "ecotraj/ocp/dataset/samples_file.h"
#include "tests/fuzz/fuzz_input.h"

namespace {

void CheckRows(const ecotraj::ocp::SampleRows& rows, int nv) {
  const int r = rows.size();
  bool ok = rows.nv == nv && rows.xi.size() == r && rows.t.size() == r && rows.tf.size() == r &&
            rows.xi.allFinite() && rows.t.allFinite() && rows.tf.allFinite();
  for (const Eigen::MatrixXd* m : {&rows.q0, &rows.qf, &rows.q, &rows.prior, &rows.residual}) {
    ok = ok && m->rows() == r && m->cols() == nv && m->allFinite();
  }
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  static const ecotraj::fuzz::ScratchFile file("samples.csv");
  const int nv = 1 + data[0] % 6;
  const std::string text = ecotraj::fuzz::Bytes(data + 1, size - 1);
  ecotraj::fuzz::RefusalsAreExpected(
      [&] { CheckRows(ecotraj::ocp::ReadSamplesFile(file.Write(text), nv).rows, nv); });
  const size_t newline = text.find('\n');
  if (newline == std::string::npos) return 0;
  ecotraj::fuzz::RefusalsAreExpected([&] {
    CheckRows(ecotraj::ocp::ParseSampleRows(text.substr(newline + 1), nv, "<fuzz>", 2), nv);
  });
  return 0;
}
