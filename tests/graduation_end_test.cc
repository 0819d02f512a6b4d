// When the graduation hands over to the final iterations at s = 0
// (Options::final_irls_iterations): only when iterations are left to
// graduate. A run of exactly final_irls_iterations iterations used to end
// the graduation before its first step, i.e. it was IRLS, not ASKER.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"
#include "gtest/gtest.h"
#include "tests/mean_residual.h"

namespace ceres_asker {
namespace {

using testing_util::MeanResidual;

// A robust 1-D mean with 40 % outliers, run for max_iterations with
// final_irls_iterations = 4 (and by default no final_scale_halvings) and
// every iteration kept in the summary.
Summary RunMean(int max_iterations, int final_scale_halvings = 0,
                void (*tweak)(Options*) = nullptr, double start = 3.0,
                double* result = nullptr) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.3);
  SmoothTruncatedLoss loss(1.0);
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  double x = start;
  for (int i = 0; i < 50; ++i) {
    const double v = (i % 5 < 3 ? 0.0 : 4.0) + noise(rng);
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<MeanResidual, 1, 1>(new MeanResidual(v)),
        &loss, &x);
  }
  Options options;
  options.max_num_iterations = max_iterations;
  options.final_irls_iterations = 4;
  options.final_scale_halvings = final_scale_halvings;
  // The fixed end only: the stationary end would come first here.
  options.graduation_stationary_tolerance = 0.0;
  options.function_tolerance = 0.0;
  options.solver_options.linear_solver_type = ceres::DENSE_QR;
  if (tweak != nullptr) tweak(&options);
  Summary summary;
  Solve(options, &problem, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.message;
  if (result != nullptr) *result = x;
  return summary;
}

TEST(GraduationEnd, RunAsLongAsTheFinalIterationsStillGraduates) {
  for (int max_iterations : {3, 4}) {
    SCOPED_TRACE(max_iterations);
    const Summary summary = RunMean(max_iterations);
    ASSERT_EQ(summary.iterations.size(), static_cast<size_t>(max_iterations) + 1);
    EXPECT_EQ(summary.graduation_end_iteration, -1);
    // Every iterate keeps some scale above 0: h > 0 throughout.
    for (const IterationRecord& it : summary.iterations) EXPECT_GT(it.h, 0.0);
  }
}

TEST(GraduationEnd, LongerRunsEndTheGraduationBeforeTheFinalIterations) {
  const Summary summary = RunMean(6);
  ASSERT_EQ(summary.iterations.size(), 7u);
  EXPECT_EQ(summary.graduation_end_iteration, 2);
  EXPECT_GT(summary.iterations[2].h, 0.0);
  for (size_t t = 3; t < summary.iterations.size(); ++t) {
    EXPECT_EQ(summary.iterations[t].h, 0.0) << "iteration " << t;
  }
}

// The gradual end (Options::final_scale_halvings = 3): iterations 24–26 of
// 30 each try one θ step at halved scales held fixed; every halving divides
// h by exactly 4 (a power of two scales every s_i² exactly), the steps
// leave h alone, and s is 0 from iteration 27 on, as without halvings.
TEST(GraduationEnd, FinalScaleHalvingsQuarterHBeforeTheFinalIterations) {
  const Summary summary = RunMean(30, 3);
  ASSERT_EQ(summary.iterations.size(), 31u);
  EXPECT_EQ(summary.graduation_end_iteration, 26);
  const std::vector<IterationRecord>& it = summary.iterations;
  // One θ step per level, kept or refused (never a restoration).
  for (int t = 24; t <= 26; ++t) {
    SCOPED_TRACE(t);
    EXPECT_TRUE(it[t].step_kind == StepKind::kCooperative ||
                it[t].step_kind == StepKind::kRejected);
  }
  ASSERT_GT(it[23].h, 0.0);
  // After iteration 24: halved for its step and again for iteration 25's.
  EXPECT_EQ(it[24].h, it[23].h / 16.0);
  EXPECT_EQ(it[25].h, it[24].h / 4.0);
  EXPECT_EQ(it[26].h, it[25].h);  // the last step: no halving after it
  for (size_t t = 27; t < it.size(); ++t) EXPECT_EQ(it[t].h, 0.0) << "iteration " << t;
  // Without halvings the same iterations graduate freely.
  const Summary plain = RunMean(30, 0);
  EXPECT_EQ(plain.graduation_end_iteration, 26);
  EXPECT_NE(plain.iterations[24].h, plain.iterations[23].h / 16.0);
}

// Options::final_lambda_decrease: after a kept step λ falls by
// lambda_decrease while graduating and by final_lambda_decrease once s = 0
// (here 2 and 3, with a floor low enough that neither phase reaches it).
// The record's λ is the one its step was computed with, so a kept step at t
// predicts t + 1's λ exactly.
TEST(GraduationEnd, FinalLambdaDecreaseActsOnlyAfterTheGraduation) {
  const Summary summary = RunMean(30, 0, [](Options* o) {
    o->lambda_decrease = 2.0;
    o->final_lambda_decrease = 3.0;
    o->min_lambda = 1e-14;
  });
  const std::vector<IterationRecord>& it = summary.iterations;
  ASSERT_EQ(summary.graduation_end_iteration, 26);
  int checked_graduating = 0, checked_final = 0;
  for (size_t t = 1; t + 1 < it.size(); ++t) {
    if (it[t].step_kind != StepKind::kCooperative || !it[t].step_is_accepted) continue;
    // Iterations after graduation_end_iteration are taken at s = 0.
    const bool final_phase = static_cast<int>(t) > summary.graduation_end_iteration;
    SCOPED_TRACE(t);
    EXPECT_DOUBLE_EQ(it[t + 1].lambda, it[t].lambda / (final_phase ? 3.0 : 2.0));
    ++(final_phase ? checked_final : checked_graduating);
  }
  EXPECT_GE(checked_graduating, 20);
  EXPECT_GE(checked_final, 3);
}

// Options::final_phase_from_best_iterate. Started at the inliers' mean
// (0), the widened kernels first pull x towards the least-squares mean of
// all 50 values (1.6), raising Ψ; a graduation ended after iteration 2 (6
// iterations, 4 of them final) leaves x near it, where every residual lies
// beyond the kernel's threshold and s = 0 has no gradient left (Ψ = 12.5,
// all 50 truncated). From the last iterate the final phase stays in that
// flat region; from the best iterate (the start) it ends at the inliers'
// mean.
TEST(GraduationEnd, FinalPhaseFromBestIterateStartsAtTheLowestPsi) {
  double x_last = 0.0, x_best = 0.0;
  const Summary last = RunMean(
      6, 0, [](Options* o) { o->final_phase_from_best_iterate = false; }, 0.0, &x_last);
  const Summary best = RunMean(
      6, 0, [](Options* o) { o->final_phase_from_best_iterate = true; }, 0.0, &x_best);
  ASSERT_EQ(last.graduation_end_iteration, 2);
  ASSERT_EQ(best.graduation_end_iteration, 2);
  // The premise: the graduation ends above the start's Ψ.
  const std::vector<IterationRecord>& a = last.iterations;
  const std::vector<IterationRecord>& b = best.iterations;
  ASSERT_GT(a[2].cost, a[0].cost);
  ASSERT_LE(a[0].cost, a[1].cost);
  EXPECT_EQ(last.final_phase_start_iteration, 2);
  EXPECT_EQ(best.final_phase_start_iteration, 0);
  // The same graduation, then different final phases.
  for (int t = 0; t <= 2; ++t) EXPECT_EQ(b[t].cost, a[t].cost) << "iteration " << t;
  for (size_t t = 3; t < b.size(); ++t) {
    EXPECT_LE(b[t].cost, a[0].cost) << "iteration " << t;  // LM from the start
  }
  // From the last iterate the final phase stays above the start's Ψ, and
  // the run returns the start (its best iterate) unimproved.
  for (size_t t = 3; t < a.size(); ++t) EXPECT_GT(a[t].cost, a[0].cost) << "iteration " << t;
  EXPECT_EQ(last.final_cost, a[0].cost);
  EXPECT_EQ(x_last, 0.0);
  // From the best iterate it improves on the start (the inliers' mean is
  // not exactly 0).
  EXPECT_LT(best.final_cost, a[0].cost);
  EXPECT_NE(x_best, 0.0);
  EXPECT_LT(std::abs(x_best), 0.3);
  // The report says where the s = 0 phase started when that is not the end.
  EXPECT_NE(best.FullReport().find("s = 0 phase started from"), std::string::npos);
  EXPECT_EQ(last.FullReport().find("s = 0 phase started from"), std::string::npos);
}

}  // namespace
}  // namespace ceres_asker
