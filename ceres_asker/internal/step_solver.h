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
//
// Files, one per way of solving a step: step_solver.cc (what every path
// shares, and the native path's glue), normal_equations_solver.h (native:
// the points eliminated, then the reduced system solved by CHOLMOD,
// reduced_system_cholmod.cc, or by conjugate gradients,
// reduced_system_conjugate_gradients.cc), step_solver_shadow.cc (Ceres on
// the shadow problem).
//
// By default (Options::step_linear_solver = kNative, eliminated scales, and
// a linear_solver_type it takes) a NormalEquationsSolver solves the
// model straight from the ProblemData's buffers: one pass over the blocks
// per step, no second copy of the Jacobian, and nothing below applies.
//
// Otherwise the model is handed to Ceres as a shadow ceres::Problem over the
// user's own parameter arrays, built once: each residual block is a
// LinearModelCost wrapping its block's linearisation.
//
// Eliminated scales (the default) run ONE ceres::Solve for many steps, so
// that Ceres' preprocessing (program, ordering, symbolic factorisation) is
// paid once instead of every iteration. The Solve runs on a worker thread
// and is steered through the shadow problem's EvaluationCallback: when
// Ceres asks for the cost of its trial point, the worker hands the trial
// (already in the parameter arrays) to the method and waits. If the method
// keeps it (Accept, then the next Compute), the model returns a zero cost so
// Ceres accepts and linearises there — with the model the method has set
// meanwhile. If the method refuses it (Reject), the model fails to evaluate,
// Ceres rejects the step and the iteration callback ends the Solve; the next
// Compute starts a new one; so does a change of λ, since Ceres' damping is
// fixed for a Solve (λ changes only for the first few steps, until it
// reaches its floor, and after a refusal). Ceres judges a step by comparing
// costs across linearisations, which here belong to different models; so
// one more residual block, with a zero Jacobian, adds a constant to Ceres'
// cost that falls by far more than any model change with every kept step
// (OffsetCost). Ceres then accepts every kept trial, and the step it
// computes is untouched.
//
// Explicit scales keep the simple form: one one-iteration Solve per step,
// whose model value at the trial point makes Ceres accept it. Damping is λI with a relative floor:
// Ceres' LM adds clamp(diag(JᵀJ), min_lm_diagonal, ∞) / radius, so with
// radius = 1/η and min_lm_diagonal = λ/η (no Jacobi scaling) coordinate k
// gets max(λ, η (JᵀJ)_kk); with η = 0, min = max_lm_diagonal = 1 and
// radius = 1/λ it is exactly λI.
#ifndef CERES_ASKER_INTERNAL_STEP_SOLVER_H_
#define CERES_ASKER_INTERNAL_STEP_SOLVER_H_

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "ceres/evaluation_callback.h"
#include "ceres/problem.h"
#include "ceres/solver.h"
#include "ceres_asker/internal/block_model.h"
#include "ceres_asker/internal/normal_equations_solver.h"
#include "ceres_asker/internal/problem_data.h"

namespace ceres_asker {
namespace internal {

enum class StepStatus {
  kSuccess,
  // Ceres could not compute a step (e.g. the factorisation failed).
  kLinearSolverFailure,
  // The step is not finite or absurdly large.
  kInvalidStep,
  // Ceres refused the problem itself (its preprocessing failed, e.g. an
  // ordering whose first group is not an independent set): no damping can
  // help.
  kUnsolvable,
};

class StepSolver : public ceres::EvaluationCallback {
 public:
  // data and problem are not owned and must outlive the solver. problem is
  // only read (bounds). With explicit_scales each robust block gets a real
  // 1-d parameter block. With native (and without explicit scales) the
  // steps are solved by a NormalEquationsSolver where it applies (see
  // Options::step_linear_solver), and no shadow problem is built.
  // relative_damping_floor: see Options::relative_damping_floor.
  StepSolver(ProblemData* data, const ceres::Problem& problem,
             const ceres::Solver::Options& solver_options,
             bool explicit_scales, double relative_damping_floor,
             bool native);
  ~StepSolver() override;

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
    modeler_ = persistent_ || native_ != nullptr ? modeler : nullptr;
  }
  // Whether the NormalEquationsSolver computes the steps.
  bool native() const { return native_ != nullptr; }
  // Linear-solver iterations of the last Compute() (conjugate gradients'
  // for an inexact step, 1 for a direct one), as Ceres counts them.
  int last_linear_solver_iterations() const;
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
  void Accept() { native_trial_pending_ = false; }
  void Reject();
  void Finish();

  const std::vector<double>& scale_delta() const { return scale_delta_; }
  // r_iᵀ J_i δ of the last step for residual block i, both at the
  // linearisation point (ASKER's back-substitution of the scales needs no
  // more of J δ). Thread-safe for different blocks.
  double ResidualDotJacobianDelta(int block) const;

  const ceres::Solver::Summary& last_ceres_summary() const {
    return ceres_summary_;
  }

  // ceres::EvaluationCallback: computes the ambient displacement of every
  // parameter block before Ceres evaluates the model.
  void PrepareForEvaluation(bool evaluate_jacobians,
                            bool new_evaluation_point) override;

  // For the model's cost functions.
  enum class Phase {
    kIdle,        // no Solve in progress
    kStarting,    // a Solve has started but not yet linearised
    kSolving,     // Ceres has linearised and is solving
    kTrialReady,  // Ceres waits in the trial evaluation for a decision
    kAccepted,    // the trial is kept: evaluate it as cost 0
    kRejected,    // the trial is refused: fail its evaluation
    kNoStep,      // Ceres could not compute a step
    kEnded,       // the Solve returned
  };
  Phase phase() const { return phase_.load(std::memory_order_acquire); }
  bool persistent() const { return persistent_; }
  // The constant OffsetCost adds to Ceres' cost: falls with each kept step.
  double cost_offset() const {
    const int level = offset_level_.load(std::memory_order_acquire) +
                      (phase() == Phase::kAccepted ? 1 : 0);
    return 1e200 * (1.0 - 1e-7 * level);
  }
  const ProblemData& data() const { return *data_; }
  const double* ambient_delta() const { return ambient_delta_.data(); }
  const BlockModel& model(int block) const { return models_[block]; }
  BlockModel* mutable_model(int block) const {
    return const_cast<BlockModel*>(&models_[block]);
  }
  double scale_origin(int robust) const { return scale_origin_[robust]; }

 private:
  // The shadow problem and the Solve options of the Ceres step path
  // (step_solver_shadow.cc, with the Compute* of that path).
  void BuildShadowProblem(const ceres::Problem& problem);
  void ComputeAmbientDelta();
  StepStatus ComputeOnce(double lambda, std::string* message);
  StepStatus ComputePersistent(double lambda, std::string* message);
  StepStatus ComputeNative(double lambda, std::string* message);
  // The status and message of a Solve that ended without a step.
  StepStatus CeresFailure(std::string* message);
  // Whether the linear solver and preconditioner have a native version.
  bool NativeApplies() const;
  // Bounds of the problem's variable blocks (native path), and the
  // projection of the parameter arrays onto them.
  void ReadBounds(const ceres::Problem& problem);
  void ProjectOntoBounds() const;
  StepStatus FinishStep(const std::vector<double>& state,
                        double max_relative_block_step, std::string* message);
  void SetDamping(double lambda);
  void RunSolve();
  class Steering;

  ProblemData* data_;
  bool explicit_scales_;
  double relative_damping_floor_;
  ceres::Solver::Options options_;
  std::unique_ptr<ceres::Problem> shadow_;
  std::vector<BlockModel> models_;
  std::vector<double> scale_coefficients_;
  std::vector<double> prior_sqrt_q_;
  std::vector<double> prior_g_;
  std::vector<double> scale_values_;  // explicit scales: the s blocks
  std::vector<double> scale_origin_;
  const std::vector<double>* state_ = nullptr;
  std::vector<double> tangent_delta_;
  std::vector<double> ambient_delta_;
  std::vector<double> scale_delta_;
  ceres::Solver::Summary ceres_summary_;

  // The native solver, and whether its trial is in the parameter arrays.
  std::unique_ptr<NormalEquationsSolver> native_;
  // Per ambient coordinate (state order); empty without any bound.
  std::vector<double> lower_bounds_, upper_bounds_;
  bool native_trial_pending_ = false;

  // Persistent Solve (eliminated scales).
  bool persistent_ = false;
  const BlockModeler* modeler_ = nullptr;
  double solve_lambda_ = 0.0;  // λ of the Solve in progress
  // A Steering (step_solver_shadow.cc), held by its base class so that
  // this header need not define it.
  std::unique_ptr<ceres::IterationCallback> steering_;
  std::atomic<Phase> phase_{Phase::kIdle};
  std::atomic<int> offset_level_{0};
  // max |∇| of the model at the linearisation where Ceres refused a step.
  double refused_gradient_max_norm_ = 0.0;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::thread worker_;
};

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_STEP_SOLVER_H_
