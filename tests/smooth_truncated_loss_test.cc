#include "ceres_asker/smooth_truncated_loss.h"

#include <cmath>

#include "gtest/gtest.h"

namespace ceres_asker {
namespace {

// ρ′ and ρ″ against central differences of ρ and ρ′, on both sides of τ².
TEST(SmoothTruncatedLoss, DerivativesMatchFiniteDifferences) {
  for (double tau : {0.5, 1.0, 3.0}) {
    SmoothTruncatedLoss loss(tau);
    for (double frac : {0.01, 0.3, 0.7, 0.99, 1.01, 2.0, 10.0}) {
      const double s = frac * tau * tau;
      const double h = 1e-6 * tau * tau;
      double rho[3], plus[3], minus[3];
      loss.Evaluate(s, rho);
      loss.Evaluate(s + h, plus);
      loss.Evaluate(s - h, minus);
      EXPECT_NEAR(rho[1], (plus[0] - minus[0]) / (2 * h), 1e-6)
          << "tau " << tau << " s " << s;
      EXPECT_NEAR(rho[2], (plus[1] - minus[1]) / (2 * h), 1e-5 / (tau * tau))
          << "tau " << tau << " s " << s;
    }
  }
}

TEST(SmoothTruncatedLoss, MatchesThePaperKernel) {
  // ψ(t) = ½ρ(t²) = ½t²(1 − t²/(2τ²)) for t ≤ τ, τ²/4 beyond (eq. 3).
  const double tau = 2.0;
  SmoothTruncatedLoss loss(tau);
  for (double t : {0.0, 0.5, 1.0, 1.9, 2.5, 100.0}) {
    double rho[3];
    loss.Evaluate(t * t, rho);
    const double psi =
        t <= tau ? 0.5 * t * t * (1 - t * t / (2 * tau * tau)) : tau * tau / 4;
    EXPECT_NEAR(0.5 * rho[0], psi, 1e-14) << t;
  }
}

TEST(SmoothTruncatedLoss, IsContinuousAtTheThresholdWithZeroSlopeBeyond) {
  const double tau = 1.5;
  SmoothTruncatedLoss loss(tau);
  double below[3], above[3];
  loss.Evaluate(tau * tau * (1 - 1e-12), below);
  loss.Evaluate(tau * tau * (1 + 1e-12), above);
  EXPECT_NEAR(below[0], above[0], 1e-10);
  EXPECT_NEAR(below[1], 0.0, 1e-10);  // ρ′ → 0 from the left: C¹
  EXPECT_EQ(above[1], 0.0);
  EXPECT_EQ(above[2], 0.0);
  // Unit slope at the origin, like every Ceres loss.
  double zero[3];
  loss.Evaluate(0.0, zero);
  EXPECT_EQ(zero[0], 0.0);
  EXPECT_EQ(zero[1], 1.0);
}

}  // namespace
}  // namespace ceres_asker
