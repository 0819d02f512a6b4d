#include "ceres_asker/internal/step_solver.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "glog/logging.h"

namespace ceres_asker {
namespace internal {
namespace {

// A step Ceres refuses is taken to be δ = 0 (and not a failure) beyond this
// damping, or when the model's gradient is below Ceres' default
// gradient_tolerance: its predicted decrease is then below round-off.
constexpr double kZeroStepLambda = 1e12;
constexpr double kStationaryGradient = 1e-10;

}  // namespace

bool StepSolver::NativeApplies() const {
  // Ceres re-derives the factorisation's pattern from each Jacobian's
  // non-zeros (exact zeros of blocks a truncated kernel gave up on); the
  // native solvers keep the structural pattern, so Ceres does these.
  if (options_.dynamic_sparsity) return false;
  switch (options_.linear_solver_type) {
    case ceres::SPARSE_SCHUR:
    case ceres::DENSE_SCHUR:
    case ceres::SPARSE_NORMAL_CHOLESKY:
    case ceres::DENSE_NORMAL_CHOLESKY:
      return true;
    case ceres::ITERATIVE_SCHUR:
      // The visibility-based preconditioners are Ceres' only.
      return options_.preconditioner_type == ceres::IDENTITY ||
             options_.preconditioner_type == ceres::JACOBI ||
             options_.preconditioner_type == ceres::SCHUR_JACOBI;
    case ceres::CGNR:
      return options_.preconditioner_type == ceres::IDENTITY ||
             options_.preconditioner_type == ceres::JACOBI;
    default:
      return false;
  }
}

void StepSolver::ReadBounds(const ceres::Problem& problem) {
  lower_bounds_.clear();
  upper_bounds_.clear();
  bool any = false;
  std::vector<double> lower(data_->ambient_size(), -std::numeric_limits<double>::max());
  std::vector<double> upper(data_->ambient_size(), std::numeric_limits<double>::max());
  for (const ParameterBlock& p : data_->parameters()) {
    if (p.constant) continue;
    for (int k = 0; k < p.size; ++k) {
      lower[p.state_offset + k] = problem.GetParameterLowerBound(p.values, k);
      upper[p.state_offset + k] = problem.GetParameterUpperBound(p.values, k);
      any = any || lower[p.state_offset + k] > -std::numeric_limits<double>::max() ||
            upper[p.state_offset + k] < std::numeric_limits<double>::max();
    }
  }
  if (any) {
    lower_bounds_ = std::move(lower);
    upper_bounds_ = std::move(upper);
  }
}

void StepSolver::ProjectOntoBounds() const {
  if (lower_bounds_.empty()) return;
  // What Ceres' ParameterBlock::Plus does after the manifold's Plus.
  for (const ParameterBlock& p : data_->parameters()) {
    if (p.constant) continue;
    for (int k = 0; k < p.size; ++k) {
      p.values[k] = std::min(std::max(p.values[k], lower_bounds_[p.state_offset + k]),
                             upper_bounds_[p.state_offset + k]);
    }
  }
}

StepSolver::StepSolver(ProblemData* data, const ceres::Problem& problem,
                       const ceres::Solver::Options& solver_options,
                       bool explicit_scales, double relative_damping_floor,
                       bool native)
    : data_(data),
      explicit_scales_(explicit_scales),
      relative_damping_floor_(relative_damping_floor),
      options_(solver_options) {
  const int num_blocks = static_cast<int>(data->residual_blocks().size());
  const int num_robust = data->num_robust();
  models_.assign(num_blocks, BlockModel());
  if (explicit_scales) scale_coefficients_.assign(num_blocks, 0.0);
  prior_sqrt_q_.assign(num_robust, 1.0);
  prior_g_.assign(num_robust, 0.0);
  scale_values_.assign(num_robust, 0.0);
  scale_origin_.assign(num_robust, 0.0);
  tangent_delta_.assign(data->tangent_size(), 0.0);
  ambient_delta_.assign(data->ambient_size(), 0.0);
  scale_delta_.assign(num_robust, 0.0);

  // Ceres starts from the projection of the initial point onto the bounds
  // (Solve() has checked that every variable block's box is not empty).
  ReadBounds(problem);
  ProjectOntoBounds();
  if (native && !explicit_scales && NativeApplies()) {
    const ceres::LinearSolverType type = options_.linear_solver_type;
    const bool eliminate = type == ceres::SPARSE_SCHUR || type == ceres::DENSE_SCHUR ||
                           type == ceres::ITERATIVE_SCHUR;
    NormalEquationsSolver::IterativeOptions iterative;
    iterative.preconditioner = options_.preconditioner_type;
    iterative.eta = options_.eta;
    iterative.min_num_iterations = options_.min_linear_solver_iterations;
    iterative.max_num_iterations = options_.max_linear_solver_iterations;
    const bool inexact = type == ceres::ITERATIVE_SCHUR || type == ceres::CGNR;
    native_ = std::make_unique<NormalEquationsSolver>(
        *data, eliminate, options_.linear_solver_ordering.get(),
        inexact ? &iterative : nullptr);
    if (native_->ok()) return;
    // Ceres reports what is wrong with the structure when it solves.
    VLOG(1) << "native step solver not used: " << native_->error();
    native_.reset();
  }

  BuildShadowProblem(problem);
}

StepSolver::~StepSolver() { Finish(); }

void StepSolver::Reject() {
  if (native_ != nullptr) {
    if (native_trial_pending_ && state_ != nullptr) data_->RestoreState(*state_);
    native_trial_pending_ = false;
    return;
  }
  if (!worker_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (phase_ == Phase::kTrialReady) {
      phase_ = Phase::kRejected;
      changed_.notify_all();
    }
  }
  worker_.join();
  phase_ = Phase::kIdle;
}

void StepSolver::Finish() { Reject(); }

void StepSolver::ComputeAmbientDelta() {
  if (state_ == nullptr) return;
  data_->TangentDelta(*state_, tangent_delta_.data());
  for (const ParameterBlock& p : data_->parameters()) {
    if (p.constant) continue;
    const double* d = tangent_delta_.data() + p.tangent_offset;
    double* u = ambient_delta_.data() + p.state_offset;
    if (p.manifold == nullptr) {
      std::copy(d, d + p.size, u);
      continue;
    }
    const double* P = data_->plus_jacobian(
        static_cast<int>(&p - data_->parameters().data()));
    for (int row = 0; row < p.size; ++row) {
      double sum = 0.0;
      for (int c = 0; c < p.tangent_size; ++c) {
        sum += P[row * p.tangent_size + c] * d[c];
      }
      u[row] = sum;
    }
  }
}

StepStatus StepSolver::Compute(double lambda, const std::vector<double>& state,
                               double max_relative_block_step,
                               std::string* message) {
  state_ = &state;
  native_trial_pending_ = false;
  StepStatus status = native_ != nullptr ? ComputeNative(lambda, message)
                      : persistent_      ? ComputePersistent(lambda, message)
                                         : ComputeOnce(lambda, message);
  if (status == StepStatus::kLinearSolverFailure &&
      (lambda >= kZeroStepLambda ||
       refused_gradient_max_norm_ <= kStationaryGradient)) {
    // The model's decrease is below round-off, so Ceres refuses the step;
    // the step is δ = 0 (with explicit scales, the scales stay too).
    data_->RestoreState(state);
    if (explicit_scales_) scale_values_ = scale_origin_;
    status = StepStatus::kSuccess;
  }
  if (status != StepStatus::kSuccess) {
    data_->RestoreState(state);
    state_ = nullptr;
    return status;
  }
  return FinishStep(state, max_relative_block_step, message);
}

StepStatus StepSolver::ComputeNative(double lambda, std::string* message) {
  if (!data_->jacobians_valid()) {
    // After a refused speculative trial: the parameters hold the
    // linearisation point again.
    std::string error;
    if (!data_->Linearize(&error)) {
      if (message != nullptr) *message = error;
      refused_gradient_max_norm_ = std::numeric_limits<double>::infinity();
      return StepStatus::kLinearSolverFailure;
    }
  }
  double gradient_max_norm = 0.0;
  if (!native_->Solve(modeler_, &models_, lambda, relative_damping_floor_,
                      tangent_delta_.data(), &gradient_max_norm, message)) {
    refused_gradient_max_norm_ = gradient_max_norm;
    return StepStatus::kLinearSolverFailure;
  }
  if (!data_->SetStatePlus(*state_, tangent_delta_.data())) {
    if (message != nullptr) *message = "Manifold::Plus failed on the step";
    return StepStatus::kInvalidStep;
  }
  // The step's tangent and ambient displacements are recomputed from the
  // projected trial (FinishStep), so the scales' back-substitution sees the
  // step that was taken.
  ProjectOntoBounds();
  native_trial_pending_ = true;
  return StepStatus::kSuccess;
}

StepStatus StepSolver::FinishStep(const std::vector<double>& state,
                                  double max_relative_block_step,
                                  std::string* message) {
  ComputeAmbientDelta();
  bool valid = true;
  for (const ParameterBlock& p : data_->parameters()) {
    if (p.constant) continue;
    double step2 = 0.0, x2 = 0.0;
    const double* d = tangent_delta_.data() + p.tangent_offset;
    for (int k = 0; k < p.tangent_size; ++k) step2 += d[k] * d[k];
    const double* x0 = state.data() + p.state_offset;
    for (int k = 0; k < p.size; ++k) x2 += x0[k] * x0[k];
    if (!std::isfinite(step2) ||
        (max_relative_block_step > 0.0 &&
         std::sqrt(step2) >
             max_relative_block_step * std::max(1.0, std::sqrt(x2)))) {
      valid = false;
      break;
    }
  }
  if (explicit_scales_) {
    for (size_t k = 0; k < scale_values_.size(); ++k) {
      scale_delta_[k] = scale_values_[k] - scale_origin_[k];
      if (!std::isfinite(scale_delta_[k])) valid = false;
    }
  }
  if (!valid) {
    Reject();
    data_->RestoreState(state);
    if (message != nullptr) {
      *message = "the step is not finite or exceeds max_relative_block_step";
    }
    state_ = nullptr;
    return StepStatus::kInvalidStep;
  }
  return StepStatus::kSuccess;
}

int StepSolver::last_linear_solver_iterations() const {
  return native_ != nullptr ? native_->last_linear_solver_iterations() : 1;
}

double StepSolver::ResidualDotJacobianDelta(int block) const {
  // Row by row, each row's J δ summed over the parameter blocks in order:
  // the same arithmetic as JacobianTimesDelta followed by the dot product.
  const ResidualBlock& b = data_->residual_blocks()[block];
  const double* r = data_->residuals(block);
  double dot = 0.0;
  for (int row = 0; row < b.num_residuals; ++row) {
    double jd = 0.0;
    for (size_t k = 0; k < b.parameter_blocks.size(); ++k) {
      const double* J = b.jacobian_pointers[k];
      if (J == nullptr) continue;
      const ParameterBlock& p = data_->parameters()[b.parameter_blocks[k]];
      const double* u = ambient_delta_.data() + p.state_offset;
      const double* Jr = J + row * p.size;
      double sum = 0.0;
      for (int c = 0; c < p.size; ++c) sum += Jr[c] * u[c];
      jd += sum;
    }
    dot += r[row] * jd;
  }
  return dot;
}

}  // namespace internal
}  // namespace ceres_asker
