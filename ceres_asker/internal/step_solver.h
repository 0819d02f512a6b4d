// One damped Gauss–Newton step on a per-block re-weighted linear model of the
// user's problem, solved by ceres_asker's own normal equations or by Ceres'
// own linear algebra.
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
// The damping λ has a relative floor: coordinate k gets max(λ, η (JᵀJ)_kk),
// η = relative_damping_floor (exactly λ with η = 0).
//
// How a step is solved is a LinearModelSolver (linear_model_solver.h), chosen
// once by CreateLinearModelSolver: step_solver_native.cc (ceres_asker's own
// normal equations, normal_equations_solver.h: by default, with
// Options::step_linear_solver = kNative, eliminated scales and a
// linear_solver_type it takes; one pass over the blocks per step, no second
// copy of the Jacobian) or step_solver_shadow.cc (Ceres on a shadow
// ceres::Problem whose residual blocks hold the model; that file explains
// how its Solve is steered). This file and step_solver.cc hold what every
// way shares: the models, the bounds, the step's displacements and its
// checks.
#ifndef CERES_ASKER_INTERNAL_STEP_SOLVER_H_
#define CERES_ASKER_INTERNAL_STEP_SOLVER_H_

#include <memory>
#include <string>
#include <vector>

#include "ceres/problem.h"
#include "ceres/solver.h"
#include "ceres_asker/internal/block_model.h"
#include "ceres_asker/internal/problem_data.h"
#include "ceres_asker/internal/linear_model_solver.h"

namespace ceres_asker {
namespace internal {

class StepSolver {
 public:
  // data and problem are not owned and must outlive the solver. problem is
  // only read (bounds). With explicit_scales each robust block gets a real
  // 1-d parameter block. With native (and without explicit scales) the
  // steps are solved by the native LinearModelSolver where it applies (see
  // Options::step_linear_solver), and no shadow problem is built.
  // relative_damping_floor: see Options::relative_damping_floor.
  StepSolver(ProblemData* data, const ceres::Problem& problem,
             const ceres::Solver::Options& solver_options,
             bool explicit_scales, double relative_damping_floor,
             bool native);
  ~StepSolver();
  StepSolver(const StepSolver&) = delete;
  StepSolver& operator=(const StepSolver&) = delete;

  // Per residual block coefficients, set by the method before Compute().
  std::vector<BlockModel>& models() { return models_; }
  // Explicit scales: the coefficient c_i of Δs_i in block i's model (the
  // method sets it with the models; empty otherwise).
  std::vector<double>& scale_coefficients() { return scale_coefficients_; }
  double scale_coefficient(int block) const { return scale_coefficients_[block]; }
  // Explicit scales: √q_i and g_i of the scale prior, per robust block.
  std::vector<double>& scale_prior_sqrt_curvature() { return prior_sqrt_q_; }
  std::vector<double>& scale_prior_offset() { return prior_g_; }
  bool explicit_scales() const { return explicit_scales_; }
  // With a modeler (native solver or persistent Solve; not owned), the
  // linearisation (the native solver's pass, or Ceres' Jacobian evaluation)
  // computes each block's model into models() from the ProblemData's
  // linearisation buffers, which the method fills before Accept() by
  // evaluating the kept trial with its Jacobians and
  // ProblemData::AdoptTrialResiduals(). A step that starts where they are
  // not valid (after a refused speculative trial) re-linearises first.
  void SetModeler(const BlockModeler* modeler) {
    modeler_ = linear_solver_->takes_modeler() ? modeler : nullptr;
  }
  // Whether ceres_asker's own normal equations compute the steps.
  bool native() const { return linear_solver_->native(); }
  // See LinearModelSolver::ScaleDampingByColumnNorms.
  bool ScaleDampingByColumnNorms() { return linear_solver_->ScaleDampingByColumnNorms(); }
  // Linear-solver iterations of the last Compute() (conjugate gradients'
  // for an inexact step, 1 for a direct one), as Ceres counts them.
  int last_linear_solver_iterations() const {
    return linear_solver_->last_linear_solver_iterations();
  }
  bool fused() const { return modeler_ != nullptr; }
  const BlockModeler* modeler() const { return modeler_; }


  // Explicit scales: the current s, per robust block (the model's origin).
  void SetScales(const std::vector<double>& scales) { scale_origin_ = scales; }

  // Solves the model at the linearisation point `state` (which the parameter
  // arrays hold on entry) with damping λ. On kSuccess the parameter arrays
  // hold the trial point and (explicit scales)
  // scale_delta() is Δs. Otherwise the parameter arrays hold `state` again.
  // max_relative_block_step > 0 refuses steps that move a block by more than
  // that times max(1, ‖block‖).
  StepStatus Compute(double lambda, const std::vector<double>& state,
                     double max_relative_block_step, std::string* message);
  // After kSuccess, the method must either keep the trial point (Accept(),
  // then re-linearise there and set the next model before Compute()) or
  // refuse it (Reject(), after which the parameter arrays hold the
  // linearisation point again). Finish() ends any Solve in progress; it must
  // be called before the parameters are written by anyone else.
  void Accept() { linear_solver_->Accept(); }
  void Reject();
  void Finish();

  const std::vector<double>& scale_delta() const { return scale_delta_; }
  // r_iᵀ J_i δ of the last step for residual block i, both at the
  // linearisation point (ASKER's back-substitution of the scales needs no
  // more of J δ). Thread-safe for different blocks.
  double ResidualDotJacobianDelta(int block) const;

  const ceres::Solver::Summary& last_ceres_summary() const {
    return linear_solver_->last_ceres_summary();
  }

  // For the LinearModelSolvers and the shadow problem's cost functions.
  const ProblemData& data() const { return *data_; }
  const double* ambient_delta() const { return ambient_delta_.data(); }
  const BlockModel& model(int block) const { return models_[block]; }
  BlockModel* mutable_model(int block) const {
    return const_cast<BlockModel*>(&models_[block]);
  }
  double scale_origin(int robust) const { return scale_origin_[robust]; }

 private:
  // The ways of solving a step reach the shared state directly.
  friend class NativeLinearModelSolver;
  friend class ShadowLinearModelSolver;

  // The ambient displacement of every parameter block from the tangent
  // step (the trial's, from the parameter arrays).
  void ComputeAmbientDelta();
  // Bounds of the problem's variable blocks, and the projection of the
  // parameter arrays onto them.
  void ReadBounds(const ceres::Problem& problem);
  void ProjectOntoBounds() const;
  StepStatus FinishStep(const std::vector<double>& state,
                        double max_relative_block_step, std::string* message);

  ProblemData* data_;
  bool explicit_scales_;
  double relative_damping_floor_;
  std::vector<BlockModel> models_;
  std::vector<double> scale_coefficients_;
  std::vector<double> prior_sqrt_q_;
  std::vector<double> prior_g_;
  std::vector<double> scale_values_;  // explicit scales: the s blocks
  std::vector<double> scale_origin_;
  // The linearisation point of the last Compute() (null after a failed
  // one).
  const std::vector<double>* state_ = nullptr;
  std::vector<double> tangent_delta_;
  std::vector<double> ambient_delta_;
  std::vector<double> scale_delta_;
  // Per ambient coordinate (state order); empty without any bound.
  std::vector<double> lower_bounds_, upper_bounds_;
  const BlockModeler* modeler_ = nullptr;

  // How the steps are solved. Declared last, so destroyed first: the shadow
  // problem's cost functions read the members above.
  std::unique_ptr<LinearModelSolver> linear_solver_;
};

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_STEP_SOLVER_H_
