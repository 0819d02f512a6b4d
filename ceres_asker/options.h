/// \file
/// Options for ceres_asker::Solve: the method, the paper's constants and the
/// ceres::Solver::Options used for the linear algebra of every step.
#ifndef CERES_ASKER_OPTIONS_H_
#define CERES_ASKER_OPTIONS_H_

#include <string>
#include <vector>

#include "ceres/solver.h"

namespace ceres_asker {

struct IterationRecord;

/// Which robust estimator Solve runs. All of them run on the same machinery
/// (the same linear solver, threads and per-iteration trace), so comparing them
/// compares the methods and nothing else.
enum class Method {
  /// Adaptive Scaling of KERnels, the graduated filter method of Le & Zach,
  /// "A Graduated Filter Method for Large Scale Robust Estimation", CVPR 2020.
  kAsker,
  /// Iteratively re-weighted least squares with Levenberg–Marquardt damping;
  /// a step is kept only if the robust cost Ψ decreases.
  kIrls,
  /// Graduated non-convexity: IRLS on the kernels η_k² ψ(t/η_k), η_k = 2^k,
  /// for k = gnc_levels − 1, …, 0 (Zach & Bourmaud, ECCV 2018).
  kGnc,
  /// LM-MOO (Zach & Bourmaud, ICCV 2019): at each GNC level the gradients of
  /// the true and the smoothed cost are combined as in multi-objective
  /// optimisation; a step is kept only if Ψ decreases.
  kLmMoo,
  /// Plain ceres::Solve with the problem's own losses: what Ceres users run.
  kCeres,
  /// Multiplicative half-quadratic lifting (M-HQ; Zach, "Robust bundle
  /// adjustment revisited", ECCV 2014), the paper's fifth method: every
  /// robust block gets a weight w_i and Levenberg–Marquardt minimises the
  /// lifted cost Σ ½(w_i² ‖r_i‖² + κ_i(w_i)²), whose minimum over w is Ψ.
  /// κ is the half-quadratic dual of the block's own loss (closed form for
  /// SmoothTruncatedLoss, numeric for any other concave ρ). A step is kept
  /// only if the lifted cost decreases.
  kMhq,
};

/// How the per-residual scales s_i enter the linear system of a cooperative
/// step (asker-method.md §4).
enum class ScaleHandling {
  /// s is eliminated in closed form, block by block; Ceres solves a system
  /// with exactly the structure of the user's problem. The default.
  kEliminated,
  /// Each s_i is a real 1-dimensional Ceres parameter block. Mathematically
  /// the same step; kept as the reference the eliminated path is tested
  /// against. Much slower with Schur solvers.
  kExplicitBlocks,
};

/// How λ damps each tangent coordinate of a step (every method but kCeres).
enum class DampingScaling {
  /// λ on every coordinate: the paper's λI (with relative_damping_floor).
  kIdentity,
  /// λ·d_k on coordinate k, where d_k is the largest squared norm of
  /// column k of the model Jacobian (√w-weighted, as the step's normal
  /// matrix has it) seen so far in the run, 1 for a column that was zero at
  /// the start: Moré's scaling (MINPACK's lmder, SciPy's x_scale='jac'). The
  /// steps are then the same whatever units the parameters are in. Only the
  /// native step solver has it; Options::IsValid refuses it otherwise, and
  /// a problem whose steps would fall back to Ceres' solvers fails with a
  /// message saying so.
  kJacobianColumnNorms,
};

/// What solves the linear system of each step (every method but kCeres;
/// with ScaleHandling::kExplicitBlocks it is always kCeres).
enum class StepLinearSolver {
  /// ceres_asker's own normal equations, read straight from the user's
  /// Jacobians: for the Schur linear solvers (SPARSE_SCHUR, DENSE_SCHUR) the
  /// parameter blocks Ceres would eliminate (the first group of
  /// solver_options.linear_solver_ordering, or an independent set chosen as
  /// Ceres chooses it) are eliminated block by block and CHOLMOD factors the
  /// rest; for SPARSE_NORMAL_CHOLESKY and DENSE_NORMAL_CHOLESKY CHOLMOD
  /// factors the whole system. ITERATIVE_SCHUR (preconditioner IDENTITY,
  /// JACOBI or SCHUR_JACOBI) and CGNR (IDENTITY, JACOBI, or SUBSET with
  /// residual_blocks_for_subset_preconditioner, whose normal matrix CHOLMOD
  /// factors once per step) are solved by
  /// ceres_asker's own preconditioned conjugate gradients on the implicit
  /// reduced system, with Ceres' eta and min/max_linear_solver_iterations.
  /// Bounds are honoured as Ceres honours them (each trial projected onto
  /// the box). One pass over the residual blocks per step and no second copy
  /// of the problem (the conjugate gradients keep one copy of the model
  /// Jacobian of the rows without an eliminated block). Where it does not apply (another linear_solver_type or
  /// preconditioner, an ordering whose first group is not an independent
  /// set) kCeres is used; Summary says which ran.
  kNative,
  /// Each step is a ceres::Solve of a shadow problem holding the linear
  /// model: every linear solver, preconditioner and bound Ceres supports.
  kCeres,
};

const char* MethodToString(Method method);
const char* StepLinearSolverToString(StepLinearSolver type);
const char* DampingScalingToString(DampingScaling scaling);
/// Accepts what DampingScalingToString returns: "identity",
/// "jacobian_column_norms".
bool StringToDampingScaling(const std::string& name, DampingScaling* scaling);
/// Accepts "asker", "irls", "gnc", "moo" (or "lm_moo"), "mhq", "ceres".
bool StringToMethod(const std::string& name, Method* method);

/// Called once per outer iteration, after the iteration's record is complete.
/// Returning ceres::SOLVER_ABORT or ceres::SOLVER_TERMINATE_SUCCESSFULLY stops
/// the run; the best iterate seen is left in the problem either way.
class IterationCallback {
 public:
  virtual ~IterationCallback() = default;
  virtual ceres::CallbackReturnType operator()(
      const IterationRecord& record) = 0;
};

struct Options {
  /// The defaults are the paper's constants with the formulation that
  /// measured best (README, "Which formulation"): the reference code's ½h in
  /// the cooperative step and initial λ 0.1, plus final_irls_iterations = 10.
  /// On the three BAL instances of asker-method.md §9 they end at or below
  /// the reference implementation's Ψ; the paper's own text (Paper()) ends
  /// about 1 % above it.
  Options();

  /// The paper as written (supplement §10–13): h in the step (g_h = 2s,
  /// H_h = 2(1 + λ_h)), initial λ 0.5, no final IRLS iterations, every s_i
  /// starting at initial_scale (initial_weight_floor 0).
  static Options Paper();

  /// The conventions of the authors' SSBA-based implementation, so that its
  /// published numbers can be regressed against (asker-method.md §4–5):
  /// initial λ 0.1, ½h in the cooperative step (g_h = s, the s diagonal gets
  /// μ_h + λ_h), no final IRLS iterations, every s_i starting at
  /// initial_scale. Its latent bugs are not reproduced.
  static Options Reference();

  /// True if every field is usable. Otherwise *error (if not null) names the
  /// field, its value and the constraint it violates.
  bool IsValid(std::string* error) const;

  Method method = Method::kAsker;

  /// Outer iterations: for ASKER one cooperative attempt each (a restoration
  /// does not count); for the baselines one linear solve each.
  int max_num_iterations = 100;

  /// Wall time limit. The best iterate seen so far is returned when it hits.
  double max_solver_time_in_seconds = 1e9;

  /// --- ASKER (paper §5, supplement §10–13) ---------------------------------

  /// s_i starts here, i.e. σ_i = 1 + s_i² = 26: the kernels are widened so
  /// much that the problem is nearly convex. Supplement §11.2: s0 ≥ 3 works
  /// (for bundle adjustment). The kernel's threshold τ acts like σ0·τ at the
  /// start: when all residuals lie within a few τ (e.g. dense stereo over a
  /// bounded disparity range), a large s0 forgets a good start; there
  /// σ0·τ ≈ 2τ (s0 = 1) measured best (docs/STEREO.md).
  double initial_scale = 5.0;

  /// A robust block whose IRLS weight at σ0 = 1 + initial_scale² is below
  /// this fraction of its weight at 0 starts with the smallest scale that
  /// gives it this fraction (per block, from its own loss). The paper's s0
  /// is meant to make the problem nearly convex; a block far beyond the
  /// widened kernel is not, and carries no gradient at all. Measured: a 3D
  /// pose graph (200 poses, no outliers) started from chained odometry,
  /// where every loop closure lies beyond 26 τ, is a stationary point of f
  /// with a fixed s0 (ATE 5.03 m, the start); with 0.5 ASKER reaches ATE
  /// 0.076 m. On the three BAL files it raises 35 / 339 / 334 scales and
  /// Ψ@100 moves 2036.03 → 2035.58, 3429.62 → 3427.74, 6723.14 → 6722.26.
  /// 0 starts every block at initial_scale (the paper).
  double initial_weight_floor = 0.5;

  /// Weights of f and h in the cooperative step, eq. 12 (μ_f + μ_h = 1).
  double mu_f = 0.7;
  double mu_h = 0.3;

  /// Filter margin α (Alg. 1). Supplement §11.1: 1e-4 works best.
  double filter_margin = 1e-4;

  /// Levenberg–Marquardt damping of the cooperative step (supplement Alg. 2):
  /// λ ← λ / lambda_decrease after an accepted step (never below its floor,
  /// min_lambda at the start: bundle adjustment has a 7-dof gauge freedom and
  /// the undamped system is singular), reset to initial_lambda after a
  /// rejection, multiplied by lambda_increase after a failed linear solve.
  /// The floor is not scale invariant, so it adapts: after a kept step at
  /// the floor in which λ‖δ‖² exceeded the problem's own curvature
  /// δᵀJᵀWJδ along the step, the floor is divided by lambda_decrease, never
  /// below min_lambda · 1e-8 (and raised again, never above min_lambda, if a
  /// solve then fails). Measured:
  /// it never acts on the three BAL files (largest share 0.043), acts on
  /// parking-garage (share up to 32; ATE 6.26 → 0.53 m) and on the generated
  /// city scenes from about iteration 30 (final Ψ equal to 7 digits).
  double initial_lambda = 0.1;
  double min_lambda = 1e-5;
  double lambda_decrease = 10.0;
  double lambda_increase = 10.0;

  /// λ ← λ / final_lambda_decrease after a kept step once the graduation
  /// has ended (every s_i is 0 and the step is damped IRLS on Ψ; from the
  /// start if no block is robust), instead of lambda_decrease. Ceres' own
  /// Levenberg–Marquardt never lowers μ by more than 3 after a successful
  /// step (its radius grows by at most 3, Nielsen's rule). With 10, the
  /// final phase alternated between a kept step at some λ and a refused one
  /// at λ/10 for many iterations (M3500 with 10 % outliers: λ cycling
  /// 1e-3/1e-4, Ψ falling 0.05 per kept step; docs/POSE_GRAPH.md). The
  /// default 3 is the pre-registered study's pick (docs/DEFAULT_STUDY.md):
  /// 70 of 132 pose-graph runs succeed against 67 with 10 (none lost), and
  /// the 45 city scenes, three BAL files and six COLMAP cases end at the
  /// same Ψ to every printed digit (their final phases sit at the λ floor).
  /// Paper() and Reference() use lambda_decrease.
  double final_lambda_decrease = 3.0;

  /// Extra damping of the scale block, eq. 26: H_h = 2(1 + λ_h) I.
  /// λ_h ← lambda_h_decrease · λ_h after an accepted step, reset otherwise.
  double initial_lambda_h = 2.0;
  double lambda_h_decrease = 0.9;

  /// The reference code's ½h instead of the paper's h in the cooperative
  /// step. With it, s = 0 is an unstable point of the surrogate for some
  /// residuals and h never reaches 0 by itself (asker-method.md §4), but the
  /// scales fall more slowly, the graduation lasts longer and Ψ ends lower on
  /// every BAL instance measured (README); final_irls_iterations then takes
  /// the iterate to a minimum of Ψ itself.
  bool half_h_in_step = true;

  /// The last final_irls_iterations of max_num_iterations run with every s_i
  /// set to 0 (and a fresh filter): the problem is then the original one and
  /// the cooperative step is damped IRLS on Ψ (supplement §12: "when all s_i
  /// are set to 0, our algorithm reverts to IRLS"). With ½h the scales never
  /// reach 0 by themselves (asker-method.md §4), and these few iterations
  /// take the iterate to a minimum of Ψ itself. Applies only when
  /// max_num_iterations > final_irls_iterations. 0 disables.
  int final_irls_iterations = 10;

  /// Before the final_irls_iterations, this many iterations end the
  /// graduation gradually instead of setting every s_i to 0 at once: each
  /// halves every s_i (the restoration step with γ = ½, a fresh filter) and
  /// takes one θ step at those scales held fixed (damped IRLS on the scaled
  /// kernels; a refused step raises λ and tries again). With ½h the scales
  /// level off well above 0 (a 200-pose 3-D pose graph: h ≈ 22 over 8 loop
  /// closures), and zeroing them at once decided which blocks became
  /// outliers by the phase of the filter's cycles: ASKER succeeded there at
  /// 2 of 8 iteration budgets from 60 to 150, and at all 8 with 6 halvings
  /// (docs/POSE_GRAPH.md, "The graduation's end"). Also ends a graduation
  /// stopped by graduation_stationary_tolerance. Applies only with
  /// final_irls_iterations > 0, never takes the graduation's last
  /// iteration, and is not used with stop_after_graduation. 0 disables.
  int final_scale_halvings = 6;

  /// The graduation also ends early (as if final_irls_iterations began
  /// there) when two kept cooperative steps in a row each change Ψ by at
  /// most this times |Ψ|: θ has settled and the scales alone no longer move
  /// it (with ½h some scales never reach 0 and h levels off, so h itself
  /// cannot tell); or when for 10 iterations the best Ψ has not fallen by
  /// more than this times itself (the filter trades f against h without
  /// finding a lower Ψ). The end then comes through final_scale_halvings
  /// like the fixed one. 0 disables (Paper() and Reference(), whose
  /// graduations run to the end); the drop-in Solve(ceres::Solver::Options,
  /// …) sets it from the user's function_tolerance. The default, 1e-6, is
  /// the confirmatory study's pick (docs/DEFAULT_STUDY.md): on the 90 fresh
  /// city scenes Ψ@100 is lower than without it on 87, the three BAL files'
  /// runs never end early, and on pose graphs up to 50 % outliers (the
  /// generated walks, intel, FR079, MITb) ASKER ends at the same Ψ in
  /// 30–55 iterations instead of 91–100. It was not
  /// adopted before final_scale_halvings: ending the graduation by setting
  /// s to 0 at once, it failed a 3-D pose-graph test (ATE 1.13 m).
  double graduation_stationary_tolerance = 1e-6;

  /// Stop when the graduation ends (h ≤ constraint_tolerance, stationary,
  /// or final_irls_iterations reached) instead of running on with s = 0:
  /// the run ends with NO_CONVERGENCE, Summary::graduation_end_iteration
  /// says where, and the best iterate is in the problem. The drop-in uses
  /// it to hand the problem to ceres::Solve for the s = 0 part.
  bool stop_after_graduation = false;

  /// When the graduation ends, start the s = 0 phase from the iterate with
  /// the lowest Ψ seen so far instead of the graduation's last iterate,
  /// where that one's Ψ is higher (Summary::final_phase_start_iteration
  /// says which). The graduation can end above a Ψ it has passed, even
  /// above the start's (intel at 90 % plausible outliers, the COLMAP
  /// statue model), and Levenberg–Marquardt from there stays in that
  /// basin. The pre-registered study's pick (docs/DEFAULT_STUDY.md, "The
  /// final phase's start"): 3 of 54 bundle-adjustment Ψ lower (the statue
  /// model, 1.9–2.4 %), none higher, the same pose-graph successes under
  /// its 30 s limit and 3 more without it. The drop-in's ceres::Solve part
  /// starts from the best iterate in any case. Paper() and Reference()
  /// turn it off: both run on from the last iterate.
  bool final_phase_from_best_iterate = true;

  /// Restoration step, eq. 14–15: γ on an even grid of this many points over
  /// [−restoration_max_gamma, restoration_max_gamma].
  int restoration_grid_size = 21;
  double restoration_max_gamma = 0.5;

  /// Once h ≤ constraint_tolerance every s_i is set to 0 (the graduation is
  /// over); from then on a kept step with |Δf| ≤ function_tolerance · |f|
  /// ends the run with CONVERGENCE, and a refused one raises λ.
  double constraint_tolerance = 1e-10;
  double function_tolerance = 1e-6;

  /// A trial step that moves any parameter block by more than this many times
  /// max(1, its norm) is refused as a failed solve (λ is raised): near-singular
  /// systems produce such steps and the filter alone would accept them.
  /// 0 disables the guard.
  double max_relative_block_step = 1e2;

  /// The damping actually applied to tangent coordinate k is
  /// max(λ, relative_damping_floor · (JᵀJ)_kk). With the default it equals
  /// λ (the paper's λI) except along coordinates whose curvature exceeds
  /// λ / 1e-8, where it is 1e-8 of the curvature: there λI is below what
  /// double precision resolves, Cholesky-based solvers (Ceres' Schur
  /// complement above all) report "not positive definite", and the exact-λI
  /// step in those directions is round-off (in bundle adjustment: the depth
  /// of a point left with one weighted observation). Measured on
  /// Trafalgar-21 (asker-method.md §10 setting): 1e-10 still fails in 98 of
  /// 100 iterations, 1e-8 in none. 0 gives exactly λI.
  double relative_damping_floor = 1e-8;

  /// See DampingScaling. With kJacobianColumnNorms λ is relative to the
  /// problem's own curvature, so the λ floor above does not adapt (it
  /// exists because λI is not scale invariant).
  DampingScaling damping_scaling = DampingScaling::kIdentity;

  /// How many times one iteration may raise λ after failed linear solves
  /// before the run stops with FAILURE.
  int max_linear_solver_failures = 20;

  ScaleHandling scale_handling = ScaleHandling::kEliminated;

  /// --- Baselines (asker-method.md §7) --------------------------------------

  /// IRLS (and each GNC / LM-MOO level): λ starts at irls_initial_lambda,
  /// ÷10 on success (floor irls_min_lambda), ×10 on failure.
  double irls_initial_lambda = 1e-3;
  double irls_min_lambda = 1e-8;

  /// GNC and LM-MOO: number of levels L, scales η_k = 2^k, k = L−1 … 0.
  /// GNC runs round(max_num_iterations / L) iterations per level.
  int gnc_levels = 5;

  /// LM-MOO leaves a level when cos(g_true, g_level) drops below this.
  double moo_cosine_threshold = -0.95;

  /// --- Linear algebra, threads, reporting ----------------------------------

  /// Used for every linear solve: linear_solver_type, ordering, threads,
  /// sparse library, … The fields that define the outer method
  /// (max_num_iterations, tolerances, trust region, callbacks) are ignored:
  /// the step sets them itself. For Method::kCeres it is passed on unchanged
  /// except for max_num_iterations and the time limit.
  ceres::Solver::Options solver_options;

  /// See StepLinearSolver. Both compute the same step up to round-off.
  StepLinearSolver step_linear_solver = StepLinearSolver::kNative;

  /// Print one line per iteration to stdout.
  bool minimizer_progress_to_stdout = false;

  /// Not owned. Called in order after each iteration.
  std::vector<IterationCallback*> callbacks;
};

}  // namespace ceres_asker

#endif  // CERES_ASKER_OPTIONS_H_
