// The multiplicative half-quadratic lifting of a loss (Geman & Reynolds;
// Zach, "Robust bundle adjustment revisited", ECCV 2014): for a concave ρ,
//
//   ½ ρ(s) = min_w ½ (w² s + κ(w)²),   ½ κ(w)² = ½ (ρ(s_u) − u s_u),
//
// with u = w² and s_u the squared norm at which ρ′(s_u) = u (the minimising
// w of a residual with ‖r‖² = s is √ρ′(s)). M-HQ minimises the lifted cost
// over the parameters and the weights jointly.
#ifndef CERES_ASKER_INTERNAL_HALF_QUADRATIC_H_
#define CERES_ASKER_INTERNAL_HALF_QUADRATIC_H_

#include <vector>

#include "ceres/loss_function.h"
#include "ceres_asker/vectorized_loss_function.h"

namespace ceres_asker {
namespace internal {

struct Lifting {
  double kappa = 0.0;      // κ(w)
  double dkappa_dw = 0.0;  // dκ/dw
};

// κ(w) and its derivative for the loss. SmoothTruncatedLoss has the closed
// form κ = (τ/√2)(1 − w²) (continued smoothly past w² = 1); any other loss
// is treated numerically: s_u by bisection on ρ′ (which must be
// non-increasing: ρ concave); where u ≥ ρ′(0), κ continues as the quadratic
// expansion of ρ at 0 gives it, (ρ′(0) − u)/√(−2ρ″(0)) (0 if ρ″(0) = 0).
Lifting LiftLoss(const ceres::LossFunction& loss, double w);

// The searches of LiftLosses, kept between calls (no allocation per call).
struct LiftingScratch {
  struct Search {
    int k;
    int phase;       // bracketing, bisecting, or the final evaluation
    int iterations;  // of the bisection
    double u, lo, hi, argument;
  };
  std::vector<Search> searches;
  std::vector<double> arguments;
  std::vector<double> rho;
};

// LiftLoss(loss, w[k]) into out[k] for k < count, for blocks that share one
// vectorized loss that is not a SmoothTruncatedLoss: each block's search
// evaluates the loss at the same arguments as LiftLoss's (so the results
// are LiftLoss's, bit for bit), but the searches advance together, one
// EvaluateMany per round over those still running, instead of one Evaluate
// per block and step: a Python callable is then called about 60 times per
// lifting of the whole problem instead of about 60 times per block.
void LiftLosses(const VectorizedLossFunction& loss, int count, const double* w,
                Lifting* out, LiftingScratch* scratch);

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_HALF_QUADRATIC_H_
