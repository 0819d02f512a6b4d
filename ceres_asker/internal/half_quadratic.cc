#include "ceres_asker/internal/half_quadratic.h"

#include <algorithm>
#include <cmath>

#include "ceres_asker/internal/weight_threshold.h"
#include "ceres_asker/smooth_truncated_loss.h"

namespace ceres_asker {
namespace internal {
namespace {

// The search for s_u, shared by LiftLoss and LiftLosses: brackets grow by
// kBracketFactor from 1 while ρ′(hi) > u and hi < kBracketLimit, then up
// to kMaxBisections halvings while hi − lo > kBisectionTolerance · hi.
constexpr double kBracketFactor = 4.0;
constexpr double kBracketLimit = 1e300;
constexpr int kMaxBisections = 200;
constexpr double kBisectionTolerance = 1e-15;

// u ≥ ρ′(0), so s_u = 0. Continued as the quadratic ρ ≈ ρ′(0)s + ½ρ″(0)s²
// continues past it (the truncated kernel's closed form does the same), so
// that κ′ at w² = ρ′(0) is the limit from below, where every run starts.
Lifting AtZero(const double rho0[3], double u, double w) {
  Lifting out;
  if (rho0[2] < 0.0) {
    const double root = std::sqrt(-2.0 * rho0[2]);
    out.kappa = (rho0[1] - u) / root;
    out.dkappa_dw = -2.0 * w / root;
  }
  return out;
}

// κ and κ′ from ρ(s_u) = rho_s.
Lifting AtSolution(double rho_s, double u, double s, double w) {
  Lifting out;
  const double kappa2 = std::max(0.0, rho_s - u * s);
  out.kappa = std::sqrt(kappa2);
  // d(κ²)/du = −s_u (envelope theorem), so dκ/dw = −w s_u / κ.
  out.dkappa_dw = out.kappa > 0.0 ? -w * s / out.kappa : 0.0;
  return out;
}

}  // namespace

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
  if (u >= rho0[1]) return AtZero(rho0, u, w);
  // Bracket s_u: ρ′(lo) > u ≥ ρ′(hi).
  double lo = 0.0, hi = 1.0;
  while (KernelWeight(loss, hi) > u && hi < kBracketLimit) {
    lo = hi;
    hi *= kBracketFactor;
  }
  for (int k = 0; k < kMaxBisections && hi - lo > kBisectionTolerance * hi; ++k) {
    const double mid = 0.5 * (lo + hi);
    (KernelWeight(loss, mid) > u ? lo : hi) = mid;
  }
  const double s = 0.5 * (lo + hi);
  double rho[3];
  loss.Evaluate(s, rho);
  return AtSolution(rho[0], u, s, w);
}

void LiftLosses(const VectorizedLossFunction& loss, int count, const double* w,
                Lifting* out, LiftingScratch* scratch) {
  // LiftLoss, step by step: its ρ(0), its closed form where u ≥ ρ′(0), its
  // bracketing, its bisection, its final ρ at s = (lo + hi) / 2.
  enum Phase { kBracket, kBisect, kFinal };
  double rho0[3];
  const double zero = 0.0;
  loss.EvaluateMany(1, &zero, rho0);
  std::vector<LiftingScratch::Search>& searches = scratch->searches;
  searches.clear();
  for (int k = 0; k < count; ++k) {
    const double u = w[k] * w[k];
    if (u >= rho0[1]) {
      out[k] = AtZero(rho0, u, w[k]);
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
      if (q.phase == kBisect &&
          !(q.iterations < kMaxBisections && q.hi - q.lo > kBisectionTolerance * q.hi)) {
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
        if (weight > q.u && q.hi < kBracketLimit) {
          q.lo = q.hi;
          q.hi *= kBracketFactor;
        } else {
          q.phase = kBisect;
        }
      } else if (q.phase == kBisect) {
        (weight > q.u ? q.lo : q.hi) = q.argument;
        ++q.iterations;
      } else {
        out[q.k] = AtSolution(rho[3 * j], q.u, q.argument, w[q.k]);
        continue;  // done
      }
      searches[kept++] = q;
    }
    searches.resize(kept);
  }
}

}  // namespace internal
}  // namespace ceres_asker
