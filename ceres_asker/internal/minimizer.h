// What every method shares: the problem's data, the step solver, the clock,
// the best iterate, the iteration records and the callbacks.
#ifndef CERES_ASKER_INTERNAL_MINIMIZER_H_
#define CERES_ASKER_INTERNAL_MINIMIZER_H_

#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "ceres/problem.h"
#include "ceres_asker/internal/problem_data.h"
#include "ceres_asker/internal/step_solver.h"
#include "ceres_asker/options.h"
#include "ceres_asker/summary.h"

namespace ceres_asker {
namespace internal {

class Minimizer {
 public:
  Minimizer(const Options& options, ceres::Problem* problem, Summary* summary);
  virtual ~Minimizer() = default;

  // Runs the method and fills the summary. The parameters are left at the
  // best iterate.
  void Run();

 protected:
  // The method's loop. Returns with termination set (SetTermination).
  virtual void Minimize() = 0;

  // Evaluates the linearisation at the start; false (with FAILURE set) if
  // the starting point cannot be evaluated.
  bool Start();
  // Records an iteration (fills times, best cost; tracks the best state
  // from the current parameter values when record.cost is the lowest) and
  // runs the callbacks. Returns false if the run must stop (a callback said
  // so, or the time limit passed); the termination is then set.
  bool EndIteration(IterationRecord* record);
  void SetTermination(ceres::TerminationType type, const std::string& message);
  double Elapsed() const;
  bool OutOfTime() const;

  // Re-linearises at the current parameters; on failure sets FAILURE.
  bool Linearize();
  // Evaluates the trial residual norms at the current parameters. When the
  // step solver is fused and the last trial was kept, the trial's
  // Jacobians are evaluated in the same pass: this one is then likely kept
  // too, and its Jacobians are the next linearisation's without a second
  // call of the cost functions. NoteTrialOutcome() tells it what happened.
  bool EvaluateTrial();
  void NoteTrialOutcome(bool kept) { last_trial_kept_ = kept; }
  // Makes sure the Jacobian buffers hold the linearisation point's (after
  // a refused speculative trial); on failure sets FAILURE.
  bool EnsureJacobians();
  // A trial the method would keep must be a point the next step can be
  // computed from: evaluates its Jacobians (unless the speculative pass
  // has), into the buffers the next step uses. Returns false if they
  // cannot be evaluated or are not finite; the trial must then be refused
  // (as Ceres refuses a step whose cost cannot be evaluated), and the
  // linearisation at the current point is what the buffers hold again.
  bool LinearizeTrial();
  // The trial point the last step left in the parameters (its
  // linearisation made by LinearizeTrial) becomes the current point:
  // state_ and current_cost_ follow it.
  void KeepTrial();
  // The parameters return to the current point.
  void RefuseTrial();
  // The best iterate becomes the current point, linearised, with any
  // pending step solve ended (it holds the old point). False (with FAILURE
  // set) if it can no longer be evaluated.
  bool MoveToBestIterate();
  // The Levenberg–Marquardt bookkeeping the IRLS family and M-HQ share:
  // keeps or refuses the trial, divides λ by 10 (floor irls_min_lambda) or
  // multiplies it by 10, counts the step and marks the record.
  void FinishLmStep(bool accepted, double* lambda, IterationRecord* record);
  // Timed StepSolver::Compute.
  StepStatus ComputeStep(double lambda, std::string* message);
  // Computes a step, multiplying *lambda by `increase` after each failed
  // linear solve (counted in *record); `prepare` (may be empty) sets the
  // model for a λ before each try. Returns false, with FAILURE set, after
  // max_linear_solver_failures failures.
  bool ComputeStepRaisingLambda(double* lambda, double increase,
                                const std::function<void(double)>& prepare,
                                IterationRecord* record);

  const Options& options_;
  ceres::Problem* problem_;
  Summary* summary_;
  ProblemData data_;
  StepSolver step_solver_;
  std::vector<double> state_;       // the linearisation point
  std::vector<double> best_state_;  // lowest Ψ so far
  double best_cost_ = 0.0;
  int best_iteration_ = 0;          // the iteration best_state_ is from
  double current_cost_ = 0.0;      // Ψ at the current iterate
  bool terminated_ = false;
  // Why the run cannot start (set by the constructor; Start() reports it).
  std::string setup_error_;
  std::vector<double> final_scales_;  // per robust block, for the summary

 private:
  void Finish();
  std::chrono::steady_clock::time_point start_;
  double evaluation_time_ = 0.0;
  double solve_time_ = 0.0;
  double last_record_time_ = 0.0;
  bool last_trial_kept_ = true;
};

// The method-specific minimisers.
void RunAsker(const Options& options, ceres::Problem* problem,
              Summary* summary);
void RunIrlsFamily(const Options& options, ceres::Problem* problem,
                   Summary* summary);
void RunMhq(const Options& options, ceres::Problem* problem, Summary* summary);
void RunCeres(const Options& options, ceres::Problem* problem,
              Summary* summary);

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_MINIMIZER_H_
