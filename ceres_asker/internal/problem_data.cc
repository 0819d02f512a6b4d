#include "ceres_asker/internal/problem_data.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <unordered_map>

#include "ceres/cost_function.h"
#include "ceres/loss_function.h"
#include "ceres/manifold.h"
#include "glog/logging.h"

namespace ceres_asker {
namespace internal {

ProblemData::ProblemData(const ceres::Problem& problem, int num_threads)
    : problem_(&problem),
      num_threads_(std::max(1, num_threads)),
      pool_(std::make_unique<ThreadPool>(num_threads_)) {
  // Parameter blocks in order of first use by the residual blocks (which
  // Ceres keeps in insertion order), not in GetParameterBlocks' order: that
  // is by address, so every reduction over the tangent space (gradient
  // norms, step norms) would round differently with where the user's arrays
  // happen to be allocated. Blocks no residual uses go last.
  std::vector<ceres::ResidualBlockId> ids;
  problem.GetResidualBlocks(&ids);
  std::vector<double*> all_values;
  problem.GetParameterBlocks(&all_values);
  std::unordered_map<const double*, int> index_of;
  index_of.reserve(all_values.size());
  std::vector<double*> values;
  values.reserve(all_values.size());
  std::vector<double*> values_of_block;
  for (ceres::ResidualBlockId id : ids) {
    problem.GetParameterBlocksForResidualBlock(id, &values_of_block);
    for (double* v : values_of_block) {
      if (index_of.emplace(v, static_cast<int>(values.size())).second) {
        values.push_back(v);
      }
    }
  }
  for (double* v : all_values) {
    if (index_of.emplace(v, static_cast<int>(values.size())).second) {
      values.push_back(v);
    }
  }
  parameters_.resize(values.size());
  int plus_jacobian_size = 0;
  for (size_t j = 0; j < values.size(); ++j) {
    ParameterBlock& p = parameters_[j];
    p.values = values[j];
    p.size = problem.ParameterBlockSize(values[j]);
    p.tangent_size = problem.ParameterBlockTangentSize(values[j]);
    p.manifold = problem.GetManifold(values[j]);
    p.constant = problem.IsParameterBlockConstant(values[j]);
    p.state_offset = ambient_size_;
    ambient_size_ += p.size;
    p.tangent_offset = p.constant ? -1 : tangent_size_;
    if (!p.constant) tangent_size_ += p.tangent_size;
    p.plus_jacobian_offset = plus_jacobian_size;
    if (!p.constant && p.manifold != nullptr) {
      plus_jacobian_size += p.size * p.tangent_size;
    }
  }
  plus_jacobians_.assign(plus_jacobian_size, 0.0);

  blocks_.resize(ids.size());
  int total = 0;
  for (ceres::ResidualBlockId id : ids) {
    total += static_cast<int>(
        problem.GetCostFunctionForResidualBlock(id)->parameter_block_sizes().size());
  }
  // Sized once: the spans point into these arrays.
  block_parameter_indices_.resize(total);
  block_jacobian_pointers_.resize(total);
  int jacobian_size = 0;
  int next = 0;
  for (size_t i = 0; i < ids.size(); ++i) {
    ResidualBlock& b = blocks_[i];
    b.cost_function = problem.GetCostFunctionForResidualBlock(ids[i]);
    b.loss_function = problem.GetLossFunctionForResidualBlock(ids[i]);
    b.num_residuals = b.cost_function->num_residuals();
    problem.GetParameterBlocksForResidualBlock(ids[i], &values_of_block);
    const int n = static_cast<int>(values_of_block.size());
    b.residual_offset = num_residuals_;
    num_residuals_ += b.num_residuals;
    b.jacobian_offset = jacobian_size;
    for (int k = 0; k < n; ++k) {
      const int j = index_of.at(values_of_block[k]);
      block_parameter_indices_[next + k] = j;
      if (!parameters_[j].constant) {
        jacobian_size += b.num_residuals * parameters_[j].size;
      }
    }
    b.parameter_blocks = Span<const int>(block_parameter_indices_.data() + next, n);
    max_parameter_blocks_ = std::max(max_parameter_blocks_, n);
    b.jacobian_pointers = block_jacobian_pointers_.data() + next;
    next += n;
    if (b.loss_function != nullptr) {
      b.robust_index = static_cast<int>(robust_blocks_.size());
      robust_blocks_.push_back(static_cast<int>(i));
    }
  }
  // The block that tells the callback. First choice: a block on no
  // non-constant manifold block, whose evaluation through
  // Problem::EvaluateResidualBlock is its evaluation in the pass (Ceres hands
  // the cost function the pass's own buffers, as ProblemData does) and whose
  // ParameterBlock::SetState, which Ceres CHECKs, has no manifold to fail
  // on. Then one for which Ceres allocates nothing: its ResidualBlock::
  // Evaluate keeps on the stack up to 32 doubles of scratch (residuals x
  // (1 + the sizes of its blocks with a manifold)) and up to 8 parameter
  // blocks. Then the smallest scratch.
  struct Rank {
    bool on_free_manifold, allocates;
    long scratch;
    bool operator<(const Rank& o) const {
      if (on_free_manifold != o.on_free_manifold) return !on_free_manifold;
      if (allocates != o.allocates) return !allocates;
      return scratch < o.scratch;
    }
  };
  Rank best{true, true, 0};
  for (size_t i = 0; i < ids.size(); ++i) {
    const ResidualBlock& b = blocks_[i];
    long scratch = 1;
    bool on_free_manifold = false;
    for (int j : b.parameter_blocks) {
      const ParameterBlock& p = parameters_[j];
      if (p.manifold != nullptr) scratch += p.size;
      on_free_manifold |= !p.constant && p.manifold != nullptr;
    }
    scratch *= std::max(1, b.num_residuals);
    const Rank rank{on_free_manifold, scratch > 32 || b.parameter_blocks.size() > 8, scratch};
    if (notify_block_ == nullptr || rank < best) {
      best = rank;
      notify_index_ = static_cast<int>(i);
      notify_block_ = ids[i];
    }
  }
  notify_on_manifold_ = notify_block_ != nullptr && best.on_free_manifold;
  if (notify_on_manifold_) {
    // Scratch for the call's results (tangent-space Jacobians, as Ceres
    // returns them, never null for a non-constant block: cost functions may
    // rely on that) and for the PlusJacobian checks.
    const ResidualBlock& b = blocks_[notify_index_];
    notify_residuals_.assign(std::max(1, b.num_residuals), 0.0);
    int jacobian = 0, plus = 0;
    for (int j : b.parameter_blocks) {
      const ParameterBlock& p = parameters_[j];
      if (p.constant) continue;
      jacobian += b.num_residuals * p.tangent_size;
      plus = std::max(plus, p.size * p.tangent_size);
    }
    notify_jacobian_values_.assign(std::max(1, jacobian), 0.0);
    notify_plus_jacobian_.assign(std::max(1, plus), 0.0);
    notify_jacobians_.assign(b.parameter_blocks.size(), nullptr);
    int offset = 0;
    for (size_t k = 0; k < b.parameter_blocks.size(); ++k) {
      const ParameterBlock& p = parameters_[b.parameter_blocks[k]];
      if (p.constant) continue;
      notify_jacobians_[k] = notify_jacobian_values_.data() + offset;
      offset += b.num_residuals * p.tangent_size;
    }
  }
  {
    std::vector<const ceres::LossFunction*> losses(robust_blocks_.size());
    for (size_t k = 0; k < robust_blocks_.size(); ++k) {
      losses[k] = blocks_[robust_blocks_[k]].loss_function;
    }
    kernels_ = KernelBatch(losses);
  }
  evaluation_parameters_.assign(static_cast<size_t>(num_threads_) * max_parameter_blocks_,
                                nullptr);
  residuals_.assign(num_residuals_, 0.0);
  jacobians_.assign(jacobian_size, 0.0);
  squared_norms_.assign(blocks_.size(), 0.0);
  trial_residuals_.assign(num_residuals_, 0.0);
  trial_squared_norms_.assign(blocks_.size(), 0.0);
  block_ok_.assign(blocks_.size(), 1);
  next = 0;
  for (ResidualBlock& b : blocks_) {
    int offset = b.jacobian_offset;
    for (size_t k = 0; k < b.parameter_blocks.size(); ++k) {
      const ParameterBlock& p = parameters_[b.parameter_blocks[k]];
      double* pointer = nullptr;
      if (!p.constant) {
        pointer = jacobians_.data() + offset;
        offset += b.num_residuals * p.size;
      }
      block_jacobian_pointers_[next + k] = pointer;
    }
    next += static_cast<int>(b.parameter_blocks.size());
  }
}

namespace {

// Whether p's manifold has a PlusJacobian at p's values (written into
// jacobian) as Ceres' ParameterBlock::SetState judges it: it pre-fills the
// matrix with 1e302, and a PlusJacobian that returns false or leaves an
// entry non-finite or unwritten makes the point one Ceres cannot evaluate.
bool ValidPlusJacobian(const ParameterBlock& p, double* jacobian) {
  constexpr double kUnwritten = 1e302;
  const int size = p.size * p.tangent_size;
  std::fill(jacobian, jacobian + size, kUnwritten);
  if (!p.manifold->PlusJacobian(p.values, jacobian)) return false;
  for (int k = 0; k < size; ++k) {
    if (!std::isfinite(jacobian[k]) || jacobian[k] == kUnwritten) return false;
  }
  return true;
}

}  // namespace

bool ProblemData::TellOnManifold(bool with_jacobians) {
  // Ceres' SetState CHECK-fails where ValidPlusJacobian fails; such a point
  // is refused instead, as Ceres' evaluator refuses it.
  for (int j : blocks_[notify_index_].parameter_blocks) {
    const ParameterBlock& p = parameters_[j];
    if (p.constant || p.manifold == nullptr) continue;
    if (!ValidPlusJacobian(p, notify_plus_jacobian_.data())) return false;
  }
  // Its results are not used: the pass evaluates this block again, and
  // reports it if it fails.
  problem_->EvaluateResidualBlock(notify_block_, /*apply_loss_function=*/false,
                                  /*cost=*/nullptr, notify_residuals_.data(),
                                  with_jacobians ? notify_jacobians_.data() : nullptr);
  return true;
}

bool ProblemData::Evaluate(bool trial, bool with_jacobians,
                           std::string* error) {
  const int n = static_cast<int>(blocks_.size());
  ++(with_jacobians ? num_jacobian_evaluations_ : num_residual_evaluations_);
  // Adds the pass's wall time to its kind's total on every return.
  struct Timer {
    double* total;
    std::chrono::steady_clock::time_point start;
    ~Timer() {
      *total += std::chrono::duration<double>(
                    std::chrono::steady_clock::now() - start)
                    .count();
    }
  } timer{with_jacobians ? &jacobian_seconds_ : &residual_seconds_,
          std::chrono::steady_clock::now()};
  if (with_jacobians) jacobians_valid_ = false;
  if (trial) trial_has_jacobians_ = false;
  // Where block i's residuals (and, with_jacobians, Jacobians) go.
  const auto residuals_of = [&](int i) {
    return (trial ? trial_residuals_.data() : residuals_.data()) + blocks_[i].residual_offset;
  };
  const auto jacobians_of = [&](int i) {
    return with_jacobians ? const_cast<double**>(blocks_[i].jacobian_pointers) : nullptr;
  };
  // After a block's cost function ran (ok: it returned true): its squared
  // norm, and whether its residuals and Jacobians are finite.
  const auto finish = [&](int i, bool ok) {
    const ResidualBlock& b = blocks_[i];
    const double* r = residuals_of(i);
    double sq = 0.0;
    for (int k = 0; k < b.num_residuals; ++k) sq += r[k] * r[k];
    ok = ok && std::isfinite(sq);
    if (ok && with_jacobians) {
      for (size_t k = 0; k < b.parameter_blocks.size() && ok; ++k) {
        const double* J = b.jacobian_pointers[k];
        if (J == nullptr) continue;
        const int m = b.num_residuals * parameters_[b.parameter_blocks[k]].size;
        for (int e = 0; e < m; ++e) {
          if (!std::isfinite(J[e])) {
            ok = false;
            break;
          }
        }
      }
    }
    (trial ? trial_squared_norms_ : squared_norms_)[i] = sq;
    block_ok_[i] = ok ? 1 : 0;
  };
  // First, on this thread, the call that tells the problem's
  // EvaluationCallback (notify_block_ in the header).
  int told = -1;
  if (notify_block_ != nullptr && !notify_on_manifold_) {
    finish(notify_index_,
           problem_->EvaluateResidualBlock(notify_block_, /*apply_loss_function=*/false,
                                           /*cost=*/nullptr, residuals_of(notify_index_),
                                           jacobians_of(notify_index_)));
    told = notify_index_;
  } else if (notify_on_manifold_ && !TellOnManifold(with_jacobians)) {
    if (error != nullptr) {
      *error = "a manifold of residual block " + std::to_string(notify_index_) +
               " has no valid PlusJacobian at the point";
    }
    return false;
  }
  ParallelFor(pool(), n, [&](int c, int i) {
    if (i == told) return;
    const ResidualBlock& b = blocks_[i];
    const double** values = evaluation_parameters_.data() +
                            static_cast<size_t>(c) * max_parameter_blocks_;
    for (size_t k = 0; k < b.parameter_blocks.size(); ++k) {
      values[k] = parameters_[b.parameter_blocks[k]].values;
    }
    finish(i, b.cost_function->Evaluate(values, residuals_of(i), jacobians_of(i)));
  });
  for (int i = 0; i < n; ++i) {
    if (!block_ok_[i]) {
      if (error != nullptr) {
        std::ostringstream out;
        out << "residual block " << i << " (of " << n << ") "
            << (with_jacobians ? "or its Jacobian " : "")
            << "could not be evaluated or is not finite";
        *error = out.str();
      }
      return false;
    }
  }
  if (!with_jacobians) return true;
  if (!ComputePlusJacobians()) {
    if (error != nullptr) *error = "Manifold::PlusJacobian failed";
    return false;
  }
  (trial ? trial_has_jacobians_ : jacobians_valid_) = true;
  return true;
}

bool ProblemData::ComputePlusJacobians() {
  for (const ParameterBlock& p : parameters_) {
    if (p.constant || p.manifold == nullptr) continue;
    if (!ValidPlusJacobian(p, plus_jacobians_.data() + p.plus_jacobian_offset)) return false;
  }
  return true;
}

void ProblemData::AdoptTrialResiduals() {
  // Copied, not swapped: the step solver's cost functions keep pointers
  // into the linearisation buffers.
  residuals_ = trial_residuals_;
  squared_norms_ = trial_squared_norms_;
  jacobians_valid_ = trial_has_jacobians_;
  trial_has_jacobians_ = false;
}

void ProblemData::SaveState(std::vector<double>* state) const {
  state->resize(ambient_size_);
  for (const ParameterBlock& p : parameters_) {
    std::copy(p.values, p.values + p.size, state->data() + p.state_offset);
  }
}

void ProblemData::RestoreState(const std::vector<double>& state) const {
  for (const ParameterBlock& p : parameters_) {
    if (p.constant) continue;
    std::copy(state.data() + p.state_offset,
              state.data() + p.state_offset + p.size, p.values);
  }
}

bool ProblemData::TangentDelta(const std::vector<double>& state,
                               double* delta) const {
  for (const ParameterBlock& p : parameters_) {
    if (p.constant) continue;
    const double* x0 = state.data() + p.state_offset;
    double* d = delta + p.tangent_offset;
    if (p.manifold == nullptr) {
      for (int k = 0; k < p.size; ++k) d[k] = p.values[k] - x0[k];
    } else if (!p.manifold->Minus(p.values, x0, d)) {
      return false;
    }
  }
  return true;
}

bool ProblemData::SetStatePlus(const std::vector<double>& state,
                               const double* delta) const {
  for (const ParameterBlock& p : parameters_) {
    if (p.constant) continue;
    const double* x0 = state.data() + p.state_offset;
    const double* d = delta + p.tangent_offset;
    if (p.manifold == nullptr) {
      for (int k = 0; k < p.size; ++k) p.values[k] = x0[k] + d[k];
    } else if (!p.manifold->Plus(x0, d, p.values)) {
      return false;
    }
  }
  return true;
}

int ProblemData::BlockGradient(int block, double* out) const {
  const ResidualBlock& b = blocks_[block];
  const double* r = residuals_.data() + b.residual_offset;
  int n = 0;
  for (size_t k = 0; k < b.parameter_blocks.size(); ++k) {
    const double* J = b.jacobian_pointers[k];
    if (J == nullptr) continue;
    const ParameterBlock& p = parameters_[b.parameter_blocks[k]];
    double* g = out + n;
    std::fill(g, g + p.tangent_size, 0.0);
    if (p.manifold == nullptr) {
      for (int e = 0; e < b.num_residuals; ++e) {
        for (int c = 0; c < p.size; ++c) g[c] += J[e * p.size + c] * r[e];
      }
    } else {
      const double* P = plus_jacobians_.data() + p.plus_jacobian_offset;
      for (int e = 0; e < b.num_residuals; ++e) {
        for (int a = 0; a < p.size; ++a) {
          const double jr = J[e * p.size + a] * r[e];
          for (int t = 0; t < p.tangent_size; ++t) {
            g[t] += jr * P[a * p.tangent_size + t];
          }
        }
      }
    }
    n += p.tangent_size;
  }
  return n;
}

void ProblemData::AccumulateGradient(const std::vector<double>& block_weights,
                                     double* gradient) const {
  double local[256];
  for (size_t i = 0; i < blocks_.size(); ++i) {
    const double w = block_weights[i];
    if (w == 0.0) continue;
    const ResidualBlock& b = blocks_[i];
    int k = 0;
    std::vector<double> heap;
    double* g = local;
    int need = 0;
    for (int j : b.parameter_blocks) {
      if (!parameters_[j].constant) need += parameters_[j].tangent_size;
    }
    if (need > 256) {
      heap.resize(need);
      g = heap.data();
    }
    BlockGradient(static_cast<int>(i), g);
    for (int j : b.parameter_blocks) {
      const ParameterBlock& p = parameters_[j];
      if (p.constant) continue;
      for (int t = 0; t < p.tangent_size; ++t) {
        gradient[p.tangent_offset + t] += w * g[k++];
      }
    }
  }
}

double ProblemData::Cost(const std::vector<double>& squared_norms,
                         const double** kernels) const {
  if (kernels_.vectorized()) {
    const double* rho = kernels_.Evaluate(
        [&](int k) { return squared_norms[robust_blocks_[k]]; });
    if (kernels != nullptr) *kernels = rho;
    double cost = 0.0;
    for (size_t i = 0; i < blocks_.size(); ++i) {
      const int k = blocks_[i].robust_index;
      cost += 0.5 * (k < 0 ? squared_norms[i] : rho[3 * k]);
    }
    return cost;
  }
  double cost = 0.0;
  for (size_t i = 0; i < blocks_.size(); ++i) {
    const double sq = squared_norms[i];
    if (blocks_[i].loss_function == nullptr) {
      cost += 0.5 * sq;
    } else {
      double rho[3];
      blocks_[i].loss_function->Evaluate(sq, rho);
      cost += 0.5 * rho[0];
    }
  }
  return cost;
}

}  // namespace internal
}  // namespace ceres_asker
