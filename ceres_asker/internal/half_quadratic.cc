#include "ceres_asker/internal/half_quadratic.h"

#include <algorithm>
#include <cmath>

#include "ceres_asker/internal/weight_threshold.h"
#include "ceres_asker/smooth_truncated_loss.h"

namespace ceres_asker {
namespace internal {
Lifting LiftLoss(const ceres::LossFunction& loss, double w) {
  Lifting out;
  const double u = w * w;
  if (const auto* truncated = dynamic_cast<const SmoothTruncatedLoss*>(&loss)) {
    const double c = truncated->tau() / std::sqrt(2.0);
    out.kappa = c * (1.0 - u);
    out.dkappa_dw = -2.0 * c * w;
    return out;
  }
  double rho0[3];
  loss.Evaluate(0.0, rho0);
  if (u >= rho0[1]) {
    // s_u = 0. Continued as the quadratic ρ ≈ ρ′(0)s + ½ρ″(0)s² continues
    // past it (the truncated kernel's closed form does the same), so that
    // κ′ at w² = ρ′(0) is the limit from below, where every run starts.
    if (rho0[2] < 0.0) {
      const double root = std::sqrt(-2.0 * rho0[2]);
      out.kappa = (rho0[1] - u) / root;
      out.dkappa_dw = -2.0 * w / root;
    }
    return out;
  }
  // Bracket s_u: ρ′(lo) > u ≥ ρ′(hi).
  double lo = 0.0, hi = 1.0;
  while (KernelWeight(loss, hi) > u && hi < 1e300) {
    lo = hi;
    hi *= 4.0;
  }
  for (int k = 0; k < 200 && hi - lo > 1e-15 * hi; ++k) {
    const double mid = 0.5 * (lo + hi);
    (KernelWeight(loss, mid) > u ? lo : hi) = mid;
  }
  const double s = 0.5 * (lo + hi);
  double rho[3];
  loss.Evaluate(s, rho);
  const double kappa2 = std::max(0.0, rho[0] - u * s);
  out.kappa = std::sqrt(kappa2);
  // d(κ²)/du = −s_u (envelope theorem), so dκ/dw = −w s_u / κ.
  out.dkappa_dw = out.kappa > 0.0 ? -w * s / out.kappa : 0.0;
  return out;
}

}  // namespace internal
}  // namespace ceres_asker
