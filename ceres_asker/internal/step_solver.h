// One damped Gauss–Newton step on a per-block re-weighted linear model of the
// user's problem, solved by Ceres' own linear algebra.
//
// Every step the solver computes, for ASKER and for the baselines alike, is
// the minimiser over the tangent step δ (and, with explicit scales, Δs) of
//
//   ½ Σ_i ‖ε_i r_i + α_i (J_i δ − β_i r_i r_iᵀ J_i δ / ‖r_i‖²) + c_i r_i Δs_i‖²
//     + ½ Σ_i (√q_i Δs_i + g_i)² + ½ λ ‖(δ, Δs)‖²,
//
// with r_i, J_i the user's residuals and Jacobians at the linearisation point
// and the per-block scalars set by the method:
// - IRLS with weight w:        α = ε = √w, β = 0.
// - ASKER, eliminated scales:  the corrected residual and Jacobian of
//   asker-method.md §4 (I − b bᵀ/d = MᵀM), which are again multiples of r
//   and of the rank-one correction above because b_i ∝ r_i.
// - ASKER, explicit scales:    α = ε = √(μ_f ω)/σ, β = 0, c = ∂/∂s of the
//   scaled residual, and the quadratic model of μ_h h in (q, g).
//
// The model is handed to Ceres as a shadow ceres::Problem over the user's own
// parameter arrays, built once: each residual block is a LinearModelCost
// wrapping its block's linearisation. Its value at a trial point is the
// model's, so Ceres' trust-region test always accepts the step it computed;
// the method decides for itself. Damping is λI with a relative floor:
// Ceres' LM adds clamp(diag(JᵀJ), min_lm_diagonal, ∞) / radius, so with
// radius = 1/η and min_lm_diagonal = λ/η (no Jacobi scaling) coordinate k
// gets max(λ, η (JᵀJ)_kk); with η = 0, min = max_lm_diagonal = 1 and
// radius = 1/λ it is exactly λI.
#ifndef CERES_ASKER_INTERNAL_STEP_SOLVER_H_
#define CERES_ASKER_INTERNAL_STEP_SOLVER_H_

#include <memory>
#include <string>
#include <vector>

#include "ceres/evaluation_callback.h"
#include "ceres/problem.h"
#include "ceres/solver.h"
#include "ceres_asker/internal/problem_data.h"

namespace ceres_asker {
namespace internal {

struct BlockModel {
  double alpha = 1.0;
  double beta = 0.0;
  double epsilon = 1.0;
  // Explicit scales only: residual += scale_coefficient · r · Δs.
  double scale_coefficient = 0.0;
};

enum class StepStatus {
  kSuccess,
  // Ceres could not compute a step (e.g. the factorisation failed).
  kLinearSolverFailure,
  // The step is not finite or absurdly large.
  kInvalidStep,
};

class StepSolver : public ceres::EvaluationCallback {
 public:
  // data and problem are not owned and must outlive the solver. problem is
  // only read (bounds). With explicit_scales each robust block gets a real
  // 1-d parameter block.
  // relative_damping_floor: see Options::relative_damping_floor.
  StepSolver(ProblemData* data, const ceres::Problem& problem,
             const ceres::Solver::Options& solver_options,
             bool explicit_scales, double relative_damping_floor);
  ~StepSolver() override;

  // Per residual block coefficients, set by the method before Compute().
  std::vector<BlockModel>& models() { return models_; }
  // Explicit scales: √q_i and g_i of the scale prior, per robust block.
  std::vector<double>& scale_prior_sqrt_curvature() { return prior_sqrt_q_; }
  std::vector<double>& scale_prior_offset() { return prior_g_; }
  bool explicit_scales() const { return explicit_scales_; }
  // Explicit scales: the current s, per robust block (the model's origin).
  void SetScales(const std::vector<double>& scales) { scale_origin_ = scales; }

  // Solves the model at the linearisation point `state` (which the parameter
  // arrays hold on entry) with damping λ. On kSuccess the parameter arrays
  // hold the trial point, tangent_delta() is δ and (explicit scales)
  // scale_delta() is Δs. Otherwise the parameter arrays hold `state` again.
  // max_relative_block_step > 0 refuses steps that move a block by more than
  // that times max(1, ‖block‖).
  StepStatus Compute(double lambda, const std::vector<double>& state,
                     double max_relative_block_step, std::string* message);

  const std::vector<double>& tangent_delta() const { return tangent_delta_; }
  const std::vector<double>& scale_delta() const { return scale_delta_; }
  // J_i δ of the last step (at the linearisation point), per residual.
  const std::vector<double>& jacobian_times_delta() const { return j_delta_; }

  const ceres::Solver::Summary& last_ceres_summary() const {
    return ceres_summary_;
  }

  // ceres::EvaluationCallback: computes the ambient displacement of every
  // parameter block before Ceres evaluates the model.
  void PrepareForEvaluation(bool evaluate_jacobians,
                            bool new_evaluation_point) override;

  // For LinearModelCost.
  const ProblemData& data() const { return *data_; }
  const double* ambient_delta() const { return ambient_delta_.data(); }
  const BlockModel& model(int block) const { return models_[block]; }
  double scale_origin(int robust) const { return scale_origin_[robust]; }

 private:
  void ComputeAmbientDelta();

  ProblemData* data_;
  bool explicit_scales_;
  double relative_damping_floor_;
  ceres::Solver::Options options_;
  std::unique_ptr<ceres::Problem> shadow_;
  std::vector<BlockModel> models_;
  std::vector<double> prior_sqrt_q_;
  std::vector<double> prior_g_;
  std::vector<double> scale_values_;  // explicit scales: the s blocks
  std::vector<double> scale_origin_;
  const std::vector<double>* state_ = nullptr;
  std::vector<double> tangent_delta_;
  std::vector<double> ambient_delta_;
  std::vector<double> scale_delta_;
  std::vector<double> j_delta_;
  ceres::Solver::Summary ceres_summary_;
};

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_STEP_SOLVER_H_
