#include "ceres_asker/internal/kernel_batch.h"

#include "ceres_asker/vectorized_loss_function.h"

namespace ceres_asker {
namespace internal {

KernelBatch::KernelBatch(const std::vector<const ceres::LossFunction*>& losses)
    : losses_(losses) {
  // One dynamic_cast per change of loss object, not per block: a bundle
  // adjustment's million blocks usually share one loss.
  const ceres::LossFunction* last = nullptr;
  const VectorizedLossFunction* last_vectorized = nullptr;
  auto vectorized = [&](const ceres::LossFunction* loss) {
    if (loss != last) {
      last = loss;
      last_vectorized = dynamic_cast<const VectorizedLossFunction*>(loss);
    }
    return last_vectorized;
  };
  const int n = static_cast<int>(losses_.size());
  for (int k = 0; k < n;) {
    Run run;
    run.begin = k;
    run.vectorized = vectorized(losses_[k]);
    if (run.vectorized != nullptr) {
      vectorized_ = true;
      while (k < n && losses_[k] == losses_[run.begin]) ++k;
    } else {
      while (k < n && vectorized(losses_[k]) == nullptr) ++k;
    }
    run.end = k;
    runs_.push_back(run);
  }
  // Nothing to batch: the passes keep their own loops and never call
  // Evaluate(), so the per-block list need not be kept.
  if (!vectorized_) {
    losses_.clear();
    losses_.shrink_to_fit();
    runs_.clear();
    return;
  }
  arguments_.assign(n, 0.0);
  rho_.assign(3 * static_cast<size_t>(n), 0.0);
}

const double* KernelBatch::EvaluateArguments() const {
  const double* arguments = arguments_.data();
  double* rho = rho_.data();
  for (const Run& run : runs_) {  // (empty unless vectorized())
    if (run.vectorized != nullptr) {
      run.vectorized->EvaluateMany(run.end - run.begin, arguments + run.begin,
                                   rho + 3 * run.begin);
      continue;
    }
    for (int k = run.begin; k < run.end; ++k) {
      losses_[k]->Evaluate(arguments[k], rho + 3 * k);
    }
  }
  return rho;
}

}  // namespace internal
}  // namespace ceres_asker
