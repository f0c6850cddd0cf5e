#include "learning/matmul.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <random>

namespace ecotraj::learning {
namespace {

// Against Eigen's product at seeded random sizes covering every remainder of the 8 x 4 blocks,
// on sub-blocks of larger matrices (leading dimensions larger than the row counts).
TEST(MatMul, MatchesEigenOnRandomSizesAndStrides) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> size(1, 37);
  for (int trial = 0; trial < 300; ++trial) {
    const int m = size(rng), k = size(rng), n = size(rng);
    const Eigen::MatrixXd a = Eigen::MatrixXd::Random(m + 3, k);
    const Eigen::MatrixXd b = Eigen::MatrixXd::Random(k + 2, n);
    Eigen::MatrixXd c = Eigen::MatrixXd::Constant(m + 5, n, 7.0);
    MatMul(a.data(), m + 3, b.data(), k + 2, c.data(), m + 5, m, k, n);
    const Eigen::MatrixXd want = a.topRows(m) * b.topRows(k);
    EXPECT_LE((c.topRows(m) - want).cwiseAbs().maxCoeff(), 1e-13 * k) << m << " " << k << " " << n;
    EXPECT_TRUE((c.bottomRows(5).array() == 7.0).all()) << "wrote outside C";
  }
}

}  // namespace
}  // namespace ecotraj::learning
