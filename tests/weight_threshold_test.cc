// LargestArgumentWithWeight against the kernels' closed forms.
#include "ceres_asker/internal/weight_threshold.h"

#include <cmath>

#include "ceres/loss_function.h"
#include "ceres_asker/smooth_truncated_loss.h"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace internal {
namespace {

// The result has at least the target weight, and a little further out the
// weight is below it: the largest such argument, to ~1e-15.
void ExpectTight(const ceres::LossFunction& loss, double target, double expected) {
  const double z = LargestArgumentWithWeight(loss, target);
  EXPECT_GE(KernelWeight(loss, z), target);
  EXPECT_LT(KernelWeight(loss, z * (1.0 + 1e-13)), target);
  EXPECT_NEAR(z, expected, 1e-12 * expected);
}

TEST(LargestArgumentWithWeight, CauchyHuberAndTheSmoothTruncatedKernel) {
  for (double a : {1e-4, 0.25, 1.0, 30.0}) {
    SCOPED_TRACE(a);
    // Cauchy: ρ'(z) = 1 / (1 + z/a²) = w at z = a² (1/w − 1).
    for (double w : {0.5, 0.25, 0.9}) {
      ExpectTight(ceres::CauchyLoss(a), w, a * a * (1.0 / w - 1.0));
    }
    // Huber: ρ'(z) = a / √z beyond a², = w at z = a²/w².
    ExpectTight(ceres::HuberLoss(a), 0.5, 4.0 * a * a);
    // The smooth truncated kernel (τ = a): ρ'(z) = 1 − z/τ² below τ², = w
    // at z = τ² (1 − w).
    for (double w : {0.5, 0.01}) ExpectTight(SmoothTruncatedLoss(a), w, a * a * (1.0 - w));
  }
}

TEST(LargestArgumentWithWeight, KernelsThatNeverFallOrAreAlwaysBelow) {
  // The plain square: weight 1 everywhere.
  ceres::TrivialLoss trivial;
  EXPECT_EQ(LargestArgumentWithWeight(trivial, 0.5), 1e300);
  // Huber with a = 1e-200: below ½ from z = 4e-400 on, i.e. everywhere
  // representable above 1e-300.
  EXPECT_EQ(LargestArgumentWithWeight(ceres::HuberLoss(1e-200), 0.5), 1e-300);
}

}  // namespace
}  // namespace internal
}  // namespace ceres_asker
