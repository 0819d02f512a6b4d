// The robust blocks' kernels evaluated in one pass, with one EvaluateMany
// call per run of consecutive blocks that share a VectorizedLossFunction.
//
// Only used where some loss is vectorized (vectorized()): the passes over
// the blocks then gather their kernel arguments first and evaluate them
// here, instead of calling Evaluate block by block. Everywhere else they
// keep their one loop, so a problem without such a loss runs exactly as it
// did (and its bits are unchanged).
#ifndef CERES_ASKER_INTERNAL_KERNEL_BATCH_H_
#define CERES_ASKER_INTERNAL_KERNEL_BATCH_H_

#include <vector>

#include "ceres/loss_function.h"

namespace ceres_asker {

class VectorizedLossFunction;

namespace internal {

class KernelBatch {
 public:
  KernelBatch() = default;
  // losses[k]: robust block k's loss (not owned, not null).
  explicit KernelBatch(const std::vector<const ceres::LossFunction*>& losses);

  bool vectorized() const { return vectorized_; }

  // Only where vectorized(): a pass writes robust block k's argument into
  // arguments()[k], for every k, and Evaluate() returns ρ, ρ', ρ'' of block
  // k at [3k, 3k + 3). Both are scratch of the solving thread, valid until
  // the next pass (a pass that wants the values later copies them).
  double* arguments() const { return arguments_.data(); }
  const double* Evaluate() const;

 private:
  // Blocks [begin, end) share `vectorized` (null: Evaluate block by block).
  struct Run {
    int begin = 0;
    int end = 0;
    const VectorizedLossFunction* vectorized = nullptr;
  };
  std::vector<const ceres::LossFunction*> losses_;
  std::vector<Run> runs_;
  bool vectorized_ = false;
  mutable std::vector<double> arguments_;
  mutable std::vector<double> rho_;
};

// ρ' of every robust block at the arguments of the last Update(): a
// BlockModeler evaluates them in one batch in PrepareModels() and Model()
// reads its block's back, by argument (a block whose argument differs, as
// in the fused linearisation, evaluates its own).
class KernelDerivatives {
 public:
  // The caller has written every robust block's argument into
  // kernels.arguments() (kernels.vectorized()): evaluates them in one batch,
  // unless they are the arguments already held.
  void Update(const KernelBatch& kernels, int num_robust);
  // ρ' of robust block k if `argument` is the one held for it.
  bool Find(int k, double argument, double* derivative) const {
    if (arguments_.empty() || !(arguments_[k] == argument)) return false;
    *derivative = derivatives_[k];
    return true;
  }

 private:
  std::vector<double> arguments_;  // NaN until evaluated: never found
  std::vector<double> derivatives_;
};

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_KERNEL_BATCH_H_
