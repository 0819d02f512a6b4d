// Where a robust kernel's weight ρ'(z) falls to a given level: the start of
// ASKER's graduation (Options::initial_weight_floor) widens every block whose
// kernel gives it too little weight, and how far depends on the block only
// through its residual, so the level's argument is found once per kernel.
#ifndef CERES_ASKER_INTERNAL_WEIGHT_THRESHOLD_H_
#define CERES_ASKER_INTERNAL_WEIGHT_THRESHOLD_H_

#include "ceres/loss_function.h"

namespace ceres_asker {
namespace internal {

// The kernel's weight ρ'(z) at z = ‖r‖².
inline double KernelWeight(const ceres::LossFunction& loss, double z) {
  double rho[3];
  loss.Evaluate(z, rho);
  return rho[1];
}

// For a kernel whose weight ρ'(z) does not increase with z ≥ 0 (every
// robust loss in Ceres and this library), a z > 0 with ρ'(z) ≥ target,
// within a relative 2⁻⁶⁰ of the largest such z, found by bracketing in
// factors of 2 from z = 1 and then bisection (about 60 + |log₂ z| loss
// evaluations). The weight at the result is at least target; a kernel
// whose weight stays ≥ target up to z = 1e300 gives 1e300, one whose
// weight is below target down to z = 1e-300 gives 1e-300. target must be
// > 0 and at most ρ'(0).
double LargestArgumentWithWeight(const ceres::LossFunction& loss, double target);

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_WEIGHT_THRESHOLD_H_
