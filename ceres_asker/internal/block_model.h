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
  // Explicit scales only: residual += scale_coefficient · r · Δs.
  double scale_coefficient = 0.0;
};

// Computes one block's model from its squared residual norm at the
// linearisation point. A method whose per-block coefficients depend only on
// the block itself provides one, and the step solver then computes the
// models inside its own (parallel) pass over the blocks instead of in a
// separate one: see StepSolver::SetModeler.
class BlockModeler {
 public:
  virtual ~BlockModeler() = default;
  virtual BlockModel Model(int block, double squared_norm) const = 0;
};

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_BLOCK_MODEL_H_
