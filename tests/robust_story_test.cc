// The story in three acts, as GTSAM tells it for GNC: least squares is wrong
// (outliers), a fixed robust loss is wrong (non-convexity: it stays in the
// basin it started in), ASKER is right (the global minimum, found by brute
// force over a grid).
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"
#include "gtest/gtest.h"
#include "tests/line_residual.h"
#include "tests/mean_residual.h"

namespace ceres_asker {
namespace {

constexpr double kTau = 1.0;

ceres::Problem::Options NonOwningLoss() {
  ceres::Problem::Options o;
  o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return o;
}

// ---- Act 1: a 1-D robust mean with a competing outlier cluster -----------

using testing_util::LineResidual;
using testing_util::MeanResidual;

std::vector<double> TwoClusters() {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<double> v;
  for (int i = 0; i < 60; ++i) v.push_back(0.0 + noise(rng));  // inliers
  for (int i = 0; i < 40; ++i) v.push_back(4.0 + noise(rng));  // outliers
  return v;
}

double MeanCost(const std::vector<double>& v, double x) {
  SmoothTruncatedLoss loss(kTau);
  double cost = 0.0;
  for (double vi : v) {
    double rho[3];
    loss.Evaluate((x - vi) * (x - vi), rho);
    cost += 0.5 * rho[0];
  }
  return cost;
}

// Solves the robust mean from x0 with the given method (nullptr loss: LS).
double SolveMean(const std::vector<double>& v, double x0, bool robust,
                 Method method) {
  SmoothTruncatedLoss loss(kTau);
  double x = x0;
  ceres::Problem problem(NonOwningLoss());
  for (double vi : v) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<MeanResidual, 1, 1>(new MeanResidual(vi)),
        robust ? &loss : nullptr, &x);
  }
  Options options;
  options.method = method;
  options.solver_options.linear_solver_type = ceres::DENSE_QR;
  Summary summary;
  Solve(options, &problem, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.message;
  return x;
}

TEST(RobustMean, ThreeActs) {
  const std::vector<double> v = TwoClusters();
  // Brute force: the global minimiser of Ψ on a fine grid.
  double best_x = 0.0, best_cost = std::numeric_limits<double>::infinity();
  for (double x = -3.0; x <= 7.0; x += 1e-4) {
    const double c = MeanCost(v, x);
    if (c < best_cost) {
      best_cost = c;
      best_x = x;
    }
  }
  ASSERT_LT(std::abs(best_x), 0.3);  // the inlier cluster is the global minimum

  const double start = 4.5;  // in the outlier cluster's basin
  // Act 1: least squares lands between the clusters.
  const double ls = SolveMean(v, start, /*robust=*/false, Method::kCeres);
  EXPECT_GT(std::abs(ls - best_x), 1.0);
  // Act 2: the robust loss, solved by Ceres, stays with the outliers.
  const double ceres_x = SolveMean(v, start, /*robust=*/true, Method::kCeres);
  EXPECT_GT(MeanCost(v, ceres_x), best_cost + 1.0);
  EXPECT_NEAR(ceres_x, 4.0, 0.5);
  // Act 3: ASKER finds the global minimum.
  const double asker_x = SolveMean(v, start, /*robust=*/true, Method::kAsker);
  EXPECT_NEAR(asker_x, best_x, 1e-3);
  EXPECT_LE(MeanCost(v, asker_x), best_cost + 1e-6);
}

// ---- Act 2: a line fit with 40 % structured outliers ---------------------

struct LineData {
  std::vector<double> x, y;
  LineData() {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> ux(-5.0, 5.0);
    std::normal_distribution<double> noise(0.0, 0.1);
    for (int i = 0; i < 100; ++i) {
      const double xi = ux(rng);
      const bool outlier = i % 5 < 2;  // 40 %, all on a second line
      x.push_back(xi);
      y.push_back((outlier ? -xi + 4.0 : 2.0 * xi + 1.0) + noise(rng));
    }
  }
  double Cost(double a, double b) const {
    SmoothTruncatedLoss loss(kTau);
    double cost = 0.0;
    for (size_t i = 0; i < x.size(); ++i) {
      const double r = a * x[i] + b - y[i];
      double rho[3];
      loss.Evaluate(r * r, rho);
      cost += 0.5 * rho[0];
    }
    return cost;
  }
};

void SolveLine(const LineData& d, bool robust, Method method, double line[2]) {
  SmoothTruncatedLoss loss(kTau);
  ceres::Problem problem(NonOwningLoss());
  for (size_t i = 0; i < d.x.size(); ++i) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<LineResidual, 1, 2>(
            new LineResidual(d.x[i], d.y[i])),
        robust ? &loss : nullptr, line);
  }
  Options options;
  options.method = method;
  options.solver_options.linear_solver_type = ceres::DENSE_QR;
  Summary summary;
  Solve(options, &problem, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.message;
}

TEST(RobustLineFit, ThreeActsWithFortyPercentStructuredOutliers) {
  const LineData d;
  double best_a = 0, best_b = 0, best_cost = std::numeric_limits<double>::infinity();
  for (double a = -3.0; a <= 3.0; a += 0.01) {
    for (double b = -2.0; b <= 6.0; b += 0.01) {
      const double c = d.Cost(a, b);
      if (c < best_cost) {
        best_cost = c;
        best_a = a;
        best_b = b;
      }
    }
  }
  ASSERT_NEAR(best_a, 2.0, 0.05);  // the inlier line is the global minimum
  ASSERT_NEAR(best_b, 1.0, 0.05);

  const double start[2] = {-0.8, 3.5};  // near the outlier line
  double ls[2] = {start[0], start[1]};
  SolveLine(d, /*robust=*/false, Method::kCeres, ls);
  EXPECT_GT(std::hypot(ls[0] - best_a, ls[1] - best_b), 0.5);

  double ceres_line[2] = {start[0], start[1]};
  SolveLine(d, /*robust=*/true, Method::kCeres, ceres_line);
  EXPECT_GT(d.Cost(ceres_line[0], ceres_line[1]), best_cost + 1.0);

  double asker[2] = {start[0], start[1]};
  SolveLine(d, /*robust=*/true, Method::kAsker, asker);
  EXPECT_NEAR(asker[0], best_a, 0.02);
  EXPECT_NEAR(asker[1], best_b, 0.02);
  // The grid minimum is only within the grid's resolution of the true one.
  EXPECT_LE(d.Cost(asker[0], asker[1]), best_cost + 1e-6);
}

}  // namespace
}  // namespace ceres_asker
