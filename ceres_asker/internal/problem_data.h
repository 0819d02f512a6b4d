// A flat, read-only description of the user's ceres::Problem plus the buffers
// that hold one evaluation of it (residuals, Jacobians, Plus-Jacobians).
//
// Everything is sized once, when the solve starts; the iterations only write
// into these buffers. Cost functions are called directly, in parallel over
// residual blocks, with the parameter arrays the problem holds.
#ifndef CERES_ASKER_INTERNAL_PROBLEM_DATA_H_
#define CERES_ASKER_INTERNAL_PROBLEM_DATA_H_

#include <memory>
#include <string>
#include <vector>

#include "ceres/problem.h"
#include "ceres_asker/internal/kernel_batch.h"
#include "ceres_asker/internal/thread_pool.h"

namespace ceres_asker {
namespace internal {

struct ParameterBlock {
  double* values = nullptr;
  int size = 0;          // ambient
  int tangent_size = 0;
  const ceres::Manifold* manifold = nullptr;  // not owned; null = Euclidean
  bool constant = false;
  int state_offset = 0;    // into the ambient state vector
  int tangent_offset = 0;  // into the tangent vector (−1 if constant)
  int plus_jacobian_offset = 0;  // into plus_jacobians (size × tangent_size)
};

// A view of a contiguous run of T: the per-block lists below live in three
// arrays shared by all blocks, not in a vector each (one allocation each
// per residual block would cost ~170 bytes per block).
template <typename T>
class Span {
 public:
  Span() = default;
  Span(T* data, int size) : data_(data), size_(size) {}
  T* begin() const { return data_; }
  T* end() const { return data_ + size_; }
  T* data() const { return data_; }
  size_t size() const { return static_cast<size_t>(size_); }
  T& operator[](size_t i) const { return data_[i]; }

 private:
  T* data_ = nullptr;
  int size_ = 0;
};

// One per residual block, 56 bytes: at a million observations every byte
// here is a megabyte (the block's ceres::ResidualBlockId is not kept; it is
// the problem's GetResidualBlocks()[i]; nor are the user's parameter arrays
// per block: Evaluate gathers them from ProblemData::parameters).
struct ResidualBlock {
  const ceres::CostFunction* cost_function = nullptr;  // not owned
  const ceres::LossFunction* loss_function = nullptr;  // not owned; may be null
  Span<const int> parameter_blocks;  // indices into ProblemData::parameters
  // parameter_blocks.size() entries: where Evaluate writes each Jacobian
  // (null for constant blocks), one after another from jacobian_offset.
  double* const* jacobian_pointers = nullptr;
  int num_residuals = 0;
  int residual_offset = 0;
  int jacobian_offset = 0;
  int robust_index = -1;  // index among robust blocks, −1 if plain
};
static_assert(sizeof(void*) != 8 || sizeof(ResidualBlock) == 56,
              "ResidualBlock is stored once per residual block");

class ProblemData {
 public:
  // Reads the structure of *problem (not owned; must outlive this object).
  explicit ProblemData(const ceres::Problem& problem, int num_threads);
  // The blocks' spans point into this object's arrays.
  ProblemData(const ProblemData&) = delete;
  ProblemData& operator=(const ProblemData&) = delete;

  const std::vector<ParameterBlock>& parameters() const { return parameters_; }
  const std::vector<ResidualBlock>& residual_blocks() const { return blocks_; }
  const std::vector<int>& robust_blocks() const { return robust_blocks_; }
  int num_robust() const { return static_cast<int>(robust_blocks_.size()); }
  int ambient_size() const { return ambient_size_; }
  int tangent_size() const { return tangent_size_; }
  int num_residuals() const { return num_residuals_; }
  int num_threads() const { return num_threads_; }
  // The solve's threads (thread_pool.h), shared by every parallel pass.
  ThreadPool* pool() const { return pool_.get(); }

  // Evaluates every residual block at the values currently in the parameter
  // arrays. Linearize() fills the linearisation buffers (residuals,
  // Jacobians, Plus-Jacobians) that the steps are computed from;
  // EvaluateTrial() fills the trial residuals and norms, so a refused trial
  // leaves the linearisation's residuals intact. With with_jacobians it
  // also writes the trial's Jacobians into the Jacobian buffers — a
  // speculative linearisation, worth it when the trial is likely to be
  // kept: AdoptTrialResiduals() then makes them the linearisation's, and a
  // refused trial leaves jacobians_valid() false. Both return false (and
  // name the block in *error) if a cost function failed or produced a
  // non-finite value.
  bool Linearize(std::string* error) { return Evaluate(false, true, error); }
  bool EvaluateTrial(std::string* error, bool with_jacobians = false) {
    return Evaluate(true, with_jacobians, error);
  }
  // Whether the Jacobian (and Plus-Jacobian) buffers hold the Jacobians at
  // the linearisation point (the point of residuals()).
  bool jacobians_valid() const { return jacobians_valid_; }
  // Whether the last EvaluateTrial() evaluated (finite) Jacobians.
  bool trial_has_jacobians() const { return trial_has_jacobians_; }

  const double* residuals(int block) const {
    return residuals_.data() + blocks_[block].residual_offset;
  }
  // Copies the last trial's residuals and norms into the linearisation
  // buffers; the Jacobians are valid if the trial was evaluated with them.
  void AdoptTrialResiduals();
  // Plus-Jacobians of the manifold blocks at the current values; false where
  // one is not valid as Ceres judges it (false, non-finite or unwritten).
  bool ComputePlusJacobians();
  const double* plus_jacobian(int parameter_block) const {
    return plus_jacobians_.data() +
           parameters_[parameter_block].plus_jacobian_offset;
  }
  // ‖r_i‖² at the linearisation point and at the last trial point.
  double squared_norm(int block) const { return squared_norms_[block]; }
  const std::vector<double>& squared_norms() const { return squared_norms_; }
  const std::vector<double>& trial_squared_norms() const {
    return trial_squared_norms_;
  }

  // Adds w_b · (J_b P)ᵀ r_b of the linearisation, for every block b, to
  // gradient (tangent size): the gradient of Σ_b ½ w_b ‖r_b‖² with the
  // weights held fixed.
  void AccumulateGradient(const std::vector<double>& block_weights,
                          double* gradient) const;
  // (J_b P)ᵀ r_b of one block, its non-constant parameter blocks' tangent
  // segments one after another, into out; returns the number written.
  int BlockGradient(int block, double* out) const;

  // Copies the values of the non-constant parameter blocks to / from an
  // ambient state vector of ambient_size().
  void SaveState(std::vector<double>* state) const;
  void RestoreState(const std::vector<double>& state) const;
  // Tangent displacement Minus(current, state) of every non-constant block.
  bool TangentDelta(const std::vector<double>& state, double* delta) const;
  // Its inverse: the parameter arrays ← Plus(state, delta) (x + δ for
  // Euclidean blocks, as Ceres forms it). False if a Manifold::Plus fails.
  bool SetStatePlus(const std::vector<double>& state,
                    const double* delta) const;

  // The problem's own cost ½ Σ ρ_i(‖r_i‖²) for the given residual norms.
  // With a vectorized loss (kernels().vectorized()) the kernels are one
  // batch, and *kernels, if given, receives it (KernelBatch::Evaluate's).
  double Cost(const std::vector<double>& squared_norms,
              const double** kernels = nullptr) const;

  // The robust blocks' kernels, batched where some loss is a
  // VectorizedLossFunction (kernel_batch.h).
  const KernelBatch& kernels() const { return kernels_; }

  // Passes over the cost functions so far, as Ceres counts them: a pass
  // with Jacobians is a Jacobian evaluation, one without a residual one.
  int num_residual_evaluations() const { return num_residual_evaluations_; }
  int num_jacobian_evaluations() const { return num_jacobian_evaluations_; }
  // Their wall time, apart.
  double residual_evaluation_seconds() const { return residual_seconds_; }
  double jacobian_evaluation_seconds() const { return jacobian_seconds_; }

 private:
  bool Evaluate(bool trial, bool with_jacobians, std::string* error);
  // Where the block that tells the callback is on a manifold: checks its
  // manifolds as Ceres will, then makes the call into scratch. False where
  // Ceres could not evaluate the point (a PlusJacobian fails).
  bool TellOnManifold(bool with_jacobians);

  const ceres::Problem* problem_;  // not owned
  // The problem's EvaluationCallback must be told before every pass over the
  // cost functions (PrepareForEvaluation, with or without Jacobians), as
  // ceres::Solve tells it. Ceres 2.1 does not say whether a problem has one,
  // but Problem::EvaluateResidualBlock calls it (PrepareForEvaluation(
  // jacobians != nullptr, new_evaluation_point = true)) before it evaluates
  // the block. So each pass begins, on the solving thread, by evaluating one
  // small block through it (the constructor says which). Where that block
  // is on no manifold, that is its evaluation in the pass, into the pass's
  // buffers: nothing is evaluated twice. Where every block is on one (3-D
  // pose graphs), the call goes to scratch and the block is evaluated again
  // with the others. Ceres allocates in the call where the block needs more
  // than 32 doubles of scratch or has more than 8 parameter blocks (a 3-D
  // pose-graph edge: one allocation per pass); the choice avoids that where
  // some block allows. new_evaluation_point is always true: conservative,
  // and no copy of the state is kept to tell. Null without blocks.
  ceres::ResidualBlockId notify_block_ = nullptr;
  int notify_index_ = -1;
  bool notify_on_manifold_ = false;
  // For a block on a manifold only: the call's residuals and tangent-space
  // Jacobians (one pointer per parameter block, null for constant ones),
  // and scratch for the PlusJacobian checks.
  std::vector<double> notify_residuals_;
  std::vector<double> notify_jacobian_values_;
  std::vector<double*> notify_jacobians_;
  std::vector<double> notify_plus_jacobian_;

  std::vector<ParameterBlock> parameters_;
  std::vector<ResidualBlock> blocks_;
  // The storage behind each block's spans.
  std::vector<int> block_parameter_indices_;
  // Per thread, max_parameter_blocks_ entries: the parameter arrays of the
  // block being evaluated.
  std::vector<const double*> evaluation_parameters_;
  int max_parameter_blocks_ = 0;
  std::vector<double*> block_jacobian_pointers_;
  std::vector<int> robust_blocks_;
  KernelBatch kernels_;
  int ambient_size_ = 0;
  int tangent_size_ = 0;
  int num_residuals_ = 0;
  int num_threads_ = 1;
  std::unique_ptr<ThreadPool> pool_;
  std::vector<double> residuals_;
  std::vector<double> jacobians_;
  std::vector<double> plus_jacobians_;
  std::vector<double> squared_norms_;
  std::vector<double> trial_residuals_;
  std::vector<double> trial_squared_norms_;
  std::vector<char> block_ok_;
  bool jacobians_valid_ = false;
  bool trial_has_jacobians_ = false;
  int num_residual_evaluations_ = 0;
  int num_jacobian_evaluations_ = 0;
  double residual_seconds_ = 0.0;
  double jacobian_seconds_ = 0.0;
};

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_PROBLEM_DATA_H_
