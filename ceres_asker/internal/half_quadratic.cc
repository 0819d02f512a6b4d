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

void LiftLosses(const VectorizedLossFunction& loss, int count, const double* w,
                Lifting* out, LiftingScratch* scratch) {
  // LiftLoss, step by step: its ρ(0), its closed form where u ≥ ρ′(0), its
  // bracketing (lo, hi) = (hi, 4 hi) while ρ′(hi) > u and hi < 1e300, its
  // bisection of up to 200 steps while hi − lo > 1e-15 hi, its final ρ at
  // s = (lo + hi) / 2.
  enum Phase { kBracket, kBisect, kFinal };
  double rho0[3];
  const double zero = 0.0;
  loss.EvaluateMany(1, &zero, rho0);
  std::vector<LiftingScratch::Search>& searches = scratch->searches;
  searches.clear();
  for (int k = 0; k < count; ++k) {
    const double u = w[k] * w[k];
    out[k] = Lifting();
    if (u >= rho0[1]) {
      if (rho0[2] < 0.0) {
        const double root = std::sqrt(-2.0 * rho0[2]);
        out[k].kappa = (rho0[1] - u) / root;
        out[k].dkappa_dw = -2.0 * w[k] / root;
      }
      continue;
    }
    searches.push_back({k, kBracket, 0, u, 0.0, 1.0, 0.0});
  }
  std::vector<double>& arguments = scratch->arguments;
  std::vector<double>& rho = scratch->rho;
  while (!searches.empty()) {
    const size_t n = searches.size();
    arguments.resize(n);
    rho.resize(3 * n);
    for (size_t j = 0; j < n; ++j) {
      LiftingScratch::Search& q = searches[j];
      if (q.phase == kBisect && !(q.iterations < 200 && q.hi - q.lo > 1e-15 * q.hi)) {
        q.phase = kFinal;
      }
      q.argument = q.phase == kBracket ? q.hi : 0.5 * (q.lo + q.hi);
      arguments[j] = q.argument;
    }
    loss.EvaluateMany(static_cast<int>(n), arguments.data(), rho.data());
    size_t kept = 0;
    for (size_t j = 0; j < n; ++j) {
      LiftingScratch::Search q = searches[j];
      const double weight = rho[3 * j + 1];
      if (q.phase == kBracket) {
        if (weight > q.u && q.hi < 1e300) {
          q.lo = q.hi;
          q.hi *= 4.0;
        } else {
          q.phase = kBisect;
        }
      } else if (q.phase == kBisect) {
        (weight > q.u ? q.lo : q.hi) = q.argument;
        ++q.iterations;
      } else {
        const double s = q.argument;
        Lifting& l = out[q.k];
        l.kappa = std::sqrt(std::max(0.0, rho[3 * j] - q.u * s));
        l.dkappa_dw = l.kappa > 0.0 ? -w[q.k] * s / l.kappa : 0.0;
        continue;  // done
      }
      searches[kept++] = q;
    }
    searches.resize(kept);
  }
}

}  // namespace internal
}  // namespace ceres_asker
