// What every way of solving a step shares (step_solver.h): the bounds, the
// zero-step rule, the step's displacements and its checks.
#include "ceres_asker/internal/step_solver.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ceres_asker {
namespace internal {
namespace {

// A step Ceres refuses is taken to be δ = 0 (and not a failure) beyond this
// damping, or when the model's gradient is below Ceres' default
// gradient_tolerance: its predicted decrease is then below round-off.
constexpr double kZeroStepLambda = 1e12;
constexpr double kStationaryGradient = 1e-10;

}  // namespace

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
      relative_damping_floor_(relative_damping_floor) {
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
  linear_solver_ = CreateLinearModelSolver(this, problem, solver_options, native);
}

StepSolver::~StepSolver() { Finish(); }

void StepSolver::Reject() { linear_solver_->Reject(); }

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
  StepStatus status = linear_solver_->Solve(lambda, message);
  if (status == StepStatus::kLinearSolverFailure &&
      (lambda >= kZeroStepLambda ||
       linear_solver_->refused_gradient_max_norm() <= kStationaryGradient)) {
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
