// LargestArgumentWithWeight against the kernels' closed forms.
#include "ceres_asker/internal/weight_threshold.h"

#include <cmath>
#include <memory>
#include <vector>

#include "ceres/loss_function.h"
#include "ceres_asker/smooth_truncated_loss.h"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace internal {
namespace {

// One kernel, one weight level and the argument its closed form gives.
struct Case {
  std::shared_ptr<const ceres::LossFunction> loss;
  double target;
  double expected;
};

std::vector<Case> ClosedFormCases() {
  std::vector<Case> cases;
  for (double a : {1e-4, 0.25, 1.0, 30.0}) {
    // Cauchy: ρ'(z) = 1 / (1 + z/a²) = w at z = a² (1/w − 1).
    for (double w : {0.5, 0.25, 0.9}) {
      cases.push_back({std::make_shared<ceres::CauchyLoss>(a), w, a * a * (1.0 / w - 1.0)});
    }
    // Huber: ρ'(z) = a / √z beyond a², = w at z = a²/w².
    cases.push_back({std::make_shared<ceres::HuberLoss>(a), 0.5, 4.0 * a * a});
    // The smooth truncated kernel (τ = a): ρ'(z) = 1 − z/τ² below τ², = w
    // at z = τ² (1 − w).
    for (double w : {0.5, 0.01}) {
      cases.push_back({std::make_shared<SmoothTruncatedLoss>(a), w, a * a * (1.0 - w)});
    }
  }
  return cases;
}

// The result has at least the target weight, a little further out the
// weight is below it (the largest such argument, to ~1e-13), and it is the
// closed form's.
TEST(LargestArgumentWithWeight, CauchyHuberAndTheSmoothTruncatedKernel) {
  const std::vector<Case> cases = ClosedFormCases();
  ASSERT_EQ(cases.size(), 24u);
  for (size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    SCOPED_TRACE(k);
    const double z = LargestArgumentWithWeight(*c.loss, c.target);
    EXPECT_GE(KernelWeight(*c.loss, z), c.target);
    EXPECT_LT(KernelWeight(*c.loss, z * (1.0 + 1e-13)), c.target);
    EXPECT_NEAR(z, c.expected, 1e-12 * c.expected);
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
