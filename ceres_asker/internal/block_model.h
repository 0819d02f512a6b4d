// The per-residual-block coefficients of the linear model every step solves
// (see step_solver.h for the model itself), and the interface through which
// a method computes them where the step solver needs them.
#ifndef CERES_ASKER_INTERNAL_BLOCK_MODEL_H_
#define CERES_ASKER_INTERNAL_BLOCK_MODEL_H_

namespace ceres_asker {
namespace internal {

struct BlockModel {
  double alpha = 1.0;
  double beta = 0.0;
  double epsilon = 1.0;
  // (With explicit scales the model's Δs term has its own coefficients:
  // StepSolver::scale_coefficients(), kept out of here because this is
  // stored once per residual block.)
};

// The model Jacobian of one parameter block, α (J − (β/‖r‖²) r rᵀJ) with
// J p × n row-major, into out (row stride out_stride). beta_over_r2 is
// β/‖r‖², or 0 when ‖r‖ = 0. Both step solvers call this, so that they
// compute the same bits.
inline void ModelJacobianBlock(const BlockModel& m, double beta_over_r2,
                               const double* r, int p, const double* J, int n,
                               double* out, int out_stride) {
  for (int c = 0; c < n; ++c) {
    double rj = 0.0;
    for (int row = 0; row < p; ++row) rj += r[row] * J[row * n + c];
    const double g = beta_over_r2 * rj;
    for (int row = 0; row < p; ++row) {
      out[row * out_stride + c] = m.alpha * (J[row * n + c] - g * r[row]);
    }
  }
}

// Computes one block's model from its squared residual norm at the
// linearisation point. A method whose per-block coefficients depend only on
// the block itself provides one, and the step solver then computes the
// models where it linearises (in Ceres' parallel Jacobian evaluation, or in
// the native solver's parallel pass) instead of the method doing it in a
// pass of its own: see StepSolver::SetModeler.
class BlockModeler {
 public:
  virtual ~BlockModeler() = default;
  virtual BlockModel Model(int block, double squared_norm) const = 0;
  // Called once before a pass of Model() over every block at the
  // linearisation point (Model(i, ProblemData::squared_norm(i)) for all i):
  // a modeler may evaluate every kernel there in one batch
  // (VectorizedLossFunction) and have Model() read the result. Model()
  // must give the same without it: the fused linearisation never calls it.
  virtual void PrepareModels() const {}
};

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_BLOCK_MODEL_H_
