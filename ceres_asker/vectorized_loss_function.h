/// \file
/// A ceres::LossFunction that can evaluate many arguments in one call.
#ifndef CERES_ASKER_VECTORIZED_LOSS_FUNCTION_H_
#define CERES_ASKER_VECTORIZED_LOSS_FUNCTION_H_

#include "ceres/loss_function.h"

namespace ceres_asker {

/// ceres::LossFunction evaluates one argument per call, and Ceres calls it
/// once per residual block. Where a call has a large fixed cost (a kernel
/// computed in Python or on a GPU, say), implement EvaluateMany as well:
/// ceres_asker::Solve then evaluates the kernels of consecutive residual
/// blocks that share one such loss object in one call wherever it
/// evaluates the kernels of every block at once (the objective, the step's
/// weights, the restoration's grid, the initial weight floor's check, the
/// final cost and weights), and still calls Evaluate for a single block.
/// Every method but Method::kCeres batches; Method::kMhq's lifting, a
/// search per block, advances the searches of a run together with one
/// EvaluateMany per round. Add the residual blocks that
/// share the loss one after another: a batch is a run of blocks in the
/// problem's order.
///
/// EvaluateMany must give what Evaluate gives, argument by argument; the
/// solver's iterates then do not depend on how the arguments are batched
/// (Summary::final_cost is then summed by ceres_asker: the same with one
/// thread, its last bits may differ from ceres::Problem::Evaluate's with
/// several). EvaluateMany is called by one thread at a time: the solving
/// thread, or with the Ceres-backed step solver (Options::
/// step_linear_solver = kCeres, or a linear solver the native one does not
/// cover, e.g. DENSE_QR) Ceres' own solving thread while the method waits.
/// Evaluate, for single blocks, may also come from the evaluation threads
/// when num_threads > 1. Plain ceres::Solve, and the Ceres part of the
/// drop-in, call Evaluate only.
class VectorizedLossFunction : public ceres::LossFunction {
 public:
  /// rho[3 k], rho[3 k + 1], rho[3 k + 2] = ρ, ρ', ρ'' at s[k], k < count.
  virtual void EvaluateMany(int count, const double* s, double* rho) const = 0;

  /// One argument: EvaluateMany(1, &s, rho) unless overridden.
  void Evaluate(double s, double rho[3]) const override {
    EvaluateMany(1, &s, rho);
  }
};

}  // namespace ceres_asker

#endif  // CERES_ASKER_VECTORIZED_LOSS_FUNCTION_H_
