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

#include <limits>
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
  // The number of robust blocks (0 unless vectorized()).
  int size() const { return static_cast<int>(arguments_.size()); }

  // Only where vectorized(): ρ, ρ', ρ'' of robust block k at argument(k),
  // for every k, at [3k, 3k + 3). Scratch of the solving thread, valid
  // until the next call (a pass that wants the values later copies them).
  template <typename Argument>
  const double* Evaluate(const Argument& argument) const {
    for (size_t k = 0; k < arguments_.size(); ++k) {
      arguments_[k] = argument(static_cast<int>(k));
    }
    return EvaluateArguments();
  }

 private:
  // Blocks [begin, end) share `vectorized` (null: Evaluate block by block).
  struct Run {
    int begin = 0;
    int end = 0;
    const VectorizedLossFunction* vectorized = nullptr;
  };
  const double* EvaluateArguments() const;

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
  // ρ' of every robust block k at argument(k) (kernels.vectorized()), in
  // one batch, unless those are the arguments already held.
  template <typename Argument>
  void Update(const KernelBatch& kernels, const Argument& argument) {
    const int n = kernels.size();
    if (arguments_.empty()) {
      arguments_.assign(n, std::numeric_limits<double>::quiet_NaN());
      derivatives_.assign(n, 0.0);
    }
    bool same = true;
    for (int k = 0; k < n; ++k) {
      const double a = argument(k);
      same = same && arguments_[k] == a;
      arguments_[k] = a;
    }
    if (same) return;
    const double* rho = kernels.Evaluate([this](int k) { return arguments_[k]; });
    for (int k = 0; k < n; ++k) derivatives_[k] = rho[3 * k + 1];
  }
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
