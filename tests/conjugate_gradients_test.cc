// ConjugateGradients against a dense solve, and its termination rules: the
// quadratic-model rule (Ceres' eta), the iteration caps, b = 0, and the
// breakdown on a matrix that is not positive definite.
#include "ceres_asker/internal/conjugate_gradients.h"

#include <cmath>
#include <random>

#include "Eigen/Dense"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace internal {
namespace {

// A random SPD matrix with eigenvalues spread over [1, condition].
Eigen::MatrixXd RandomSpd(int n, double condition, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd g(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) g(i, j) = normal(rng);
  }
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(g);
  const Eigen::MatrixXd q = qr.householderQ();
  Eigen::VectorXd eig(n);
  for (int i = 0; i < n; ++i) eig[i] = std::pow(condition, i / (n - 1.0));
  return q * eig.asDiagonal() * q.transpose();
}

Eigen::VectorXd RandomVector(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = normal(rng);
  return v;
}

ConjugateGradients::Product Times(const Eigen::MatrixXd& a) {
  return [&a](const double* x, double* y) {
    Eigen::Map<Eigen::VectorXd>(y, a.rows()) =
        a * Eigen::Map<const Eigen::VectorXd>(x, a.cols());
  };
}

TEST(ConjugateGradients, SolvesToRoundOffWithTheResidualRule) {
  const int n = 40;
  const Eigen::MatrixXd a = RandomSpd(n, 1e3, 1);
  const Eigen::VectorXd b = RandomVector(n, 2);
  const Eigen::VectorXd expected = a.ldlt().solve(b);
  ConjugateGradients cg(n);
  ConjugateGradientsOptions o;
  o.q_tolerance = 0.0;
  o.r_tolerance = 1e-12;
  o.max_num_iterations = 10 * n;
  Eigen::VectorXd x(n);
  EXPECT_EQ(cg.Solve(o, Times(a), nullptr, b.data(), x.data()),
            ConjugateGradientsTermination::kConverged);
  EXPECT_LT((x - expected).norm(), 1e-8 * expected.norm());
  EXPECT_GT(cg.num_iterations(), 1);
  EXPECT_LE(cg.num_iterations(), 10 * n);
}

TEST(ConjugateGradients, AJacobiPreconditionerHelpsABadlyScaledMatrix) {
  const int n = 60;
  // D A D with a wildly varying D: Jacobi undoes the scaling.
  Eigen::MatrixXd a = RandomSpd(n, 10.0, 3);
  Eigen::VectorXd d(n);
  for (int i = 0; i < n; ++i) d[i] = std::pow(10.0, (i % 7) - 3.0);
  a = d.asDiagonal() * a * d.asDiagonal();
  const Eigen::VectorXd b = RandomVector(n, 4);
  const Eigen::VectorXd inverse_diagonal = a.diagonal().cwiseInverse();
  ConjugateGradientsOptions o;
  o.q_tolerance = 0.0;
  o.r_tolerance = 1e-10;
  o.max_num_iterations = 100 * n;
  ConjugateGradients plain(n), jacobi(n);
  Eigen::VectorXd x(n), y(n);
  plain.Solve(o, Times(a), nullptr, b.data(), x.data());
  EXPECT_EQ(jacobi.Solve(o, Times(a),
                         [&](const double* in, double* out) {
                           for (int i = 0; i < n; ++i) out[i] = inverse_diagonal[i] * in[i];
                         },
                         b.data(), y.data()),
            ConjugateGradientsTermination::kConverged);
  const Eigen::VectorXd expected = a.ldlt().solve(b);
  EXPECT_LT((y - expected).norm(), 1e-6 * expected.norm());
  EXPECT_LT(jacobi.num_iterations(), plain.num_iterations());
}

// The quadratic-model rule stops early with a loose eta (Ceres' default
// 0.1), later with a tight one, and the early step already decreases the
// quadratic model.
TEST(ConjugateGradients, TheQuadraticModelRuleStopsEarlierForLargerEta) {
  const int n = 80;
  const Eigen::MatrixXd a = RandomSpd(n, 1e4, 5);
  const Eigen::VectorXd b = RandomVector(n, 6);
  int iterations[2];
  for (int k = 0; k < 2; ++k) {
    ConjugateGradientsOptions o;
    o.q_tolerance = k == 0 ? 0.1 : 1e-6;
    ConjugateGradients cg(n);
    Eigen::VectorXd x(n);
    EXPECT_EQ(cg.Solve(o, Times(a), nullptr, b.data(), x.data()),
              ConjugateGradientsTermination::kConverged);
    EXPECT_LT(x.dot(a * x) - 2.0 * b.dot(x), 0.0);
    iterations[k] = cg.num_iterations();
  }
  EXPECT_LT(iterations[0], iterations[1]);
}

TEST(ConjugateGradients, HonoursMinAndMaxIterations) {
  const int n = 50;
  const Eigen::MatrixXd a = RandomSpd(n, 1e4, 7);
  const Eigen::VectorXd b = RandomVector(n, 8);
  ConjugateGradients cg(n);
  Eigen::VectorXd x(n);
  ConjugateGradientsOptions o;
  o.q_tolerance = 0.0;
  o.max_num_iterations = 3;
  EXPECT_EQ(cg.Solve(o, Times(a), nullptr, b.data(), x.data()),
            ConjugateGradientsTermination::kMaxIterations);
  EXPECT_EQ(cg.num_iterations(), 3);
  EXPECT_TRUE(x.allFinite());
  o.q_tolerance = 1e10;  // would stop at once
  o.min_num_iterations = 7;
  o.max_num_iterations = 20;
  cg.Solve(o, Times(a), nullptr, b.data(), x.data());
  EXPECT_EQ(cg.num_iterations(), 7);
}

TEST(ConjugateGradients, AZeroRightHandSideGivesZero) {
  const int n = 5;
  const Eigen::MatrixXd a = RandomSpd(n, 10.0, 9);
  ConjugateGradients cg(n);
  const Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd x = Eigen::VectorXd::Constant(n, 7.0);
  EXPECT_EQ(cg.Solve(ConjugateGradientsOptions(), Times(a), nullptr, b.data(), x.data()),
            ConjugateGradientsTermination::kConverged);
  EXPECT_EQ(cg.num_iterations(), 0);
  EXPECT_EQ(x.norm(), 0.0);
}

TEST(ConjugateGradients, ReportsABreakdownOnAnIndefiniteMatrix) {
  const int n = 4;
  Eigen::MatrixXd a = Eigen::MatrixXd::Identity(n, n);
  a(0, 0) = -1.0;
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  b[0] = 1.0;
  ConjugateGradients cg(n);
  Eigen::VectorXd x(n);
  EXPECT_EQ(cg.Solve(ConjugateGradientsOptions(), Times(a), nullptr, b.data(), x.data()),
            ConjugateGradientsTermination::kFailure);
  EXPECT_NE(cg.message().find("p'Ap"), std::string::npos) << cg.message();
}

}  // namespace
}  // namespace internal
}  // namespace ceres_asker
