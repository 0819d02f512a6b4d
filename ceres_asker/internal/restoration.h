// ASKER's restoration step (paper eq. 14–15, supplement Alg. 2).
//
// Only the scales move: s' = (1 − γ) s, i.e. x' = x + γ (0, −s), with γ on
// an even grid over [−γ_max, γ_max]. Among the grid points the filter
// accepts, the one whose gradient ∇f(x') (w.r.t. θ and s) makes the smallest
// angle with ∇h(x') = (0, 2s') wins: from there a cooperative step can lower
// f and h together. If no grid point is acceptable, γ = ½ (s halved).
//
// θ is never touched, so the residuals and Jacobians of the iteration's
// linearisation are reused: only the s-dependent weights change, and each
// acceptable grid point costs one pass over the robust blocks' gradients.
#ifndef CERES_ASKER_INTERNAL_RESTORATION_H_
#define CERES_ASKER_INTERNAL_RESTORATION_H_

#include <vector>

#include "ceres/loss_function.h"
#include "ceres_asker/internal/filter.h"
#include "ceres_asker/internal/kernel_batch.h"

namespace ceres_asker {
namespace internal {

// The robust blocks' gradients J_iᵀ r_i at θ, weighted, without a copy of
// them: the solver's implementation reads the ProblemData's Jacobians.
class WeightedRobustGradients {
 public:
  virtual ~WeightedRobustGradients() = default;
  // The weight of robust block k in the next AddTo().
  virtual void SetWeight(int k, double weight) = 0;
  // gradient += Σ_k weight_k J_kᵀ r_k (tangent coordinates).
  virtual void AddTo(double* gradient) const = 0;
};

// What the restoration needs about the problem at θ.
struct RestorationInput {
  // Per robust block: its loss, ‖r_i‖², and s_i.
  std::vector<const ceres::LossFunction*> losses;
  // Optional (not owned): the same losses batched, used where vectorized():
  // each grid point then evaluates every kernel in one pass.
  const KernelBatch* kernels = nullptr;
  std::vector<double> squared_norms;
  std::vector<double> scales;
  // Per robust block, J_iᵀ r_i in tangent coordinates: either through
  // `gradients` (not owned; what the solver uses) or, if that is null, as a
  // sparse row (CSR: row i is gradient_values[gradient_rows[i] ..
  // gradient_rows[i+1]) at columns gradient_cols[...]).
  WeightedRobustGradients* gradients = nullptr;
  std::vector<int> gradient_rows;
  std::vector<int> gradient_cols;
  std::vector<double> gradient_values;
  // Σ J_jᵀ r_j over the plain (loss-free) blocks, and their cost ½Σ‖r_j‖².
  std::vector<double> plain_gradient;
  double plain_cost = 0.0;
};

struct RestorationResult {
  double gamma = 0.5;
  double f = 0.0;
  double h = 0.0;
  // False if no grid point was acceptable and γ = ½ was taken by default.
  bool found_acceptable = false;
  // Angle (radians) between ∇f and ∇h at the chosen point, if found.
  double angle = 0.0;
};

// f(θ, s) and h(s) for the given scales.
void ScaledObjective(const RestorationInput& input,
                     const std::vector<double>& scales, double* f, double* h);

// Chooses γ by the rule above; writes s' into *new_scales. gradient is
// scratch of the tangent size (no allocation when it already has it).
RestorationResult ComputeRestorationStep(const RestorationInput& input,
                                         const Filter& filter, int grid_size,
                                         double max_gamma,
                                         std::vector<double>* new_scales,
                                         std::vector<double>* gradient);

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_RESTORATION_H_
