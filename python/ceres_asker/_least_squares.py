"""ceres_asker.least_squares: robust nonlinear least squares in SciPy's style."""

from __future__ import annotations

import math
from typing import Any, Callable, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from ._types import Bunch, check_positive_int

LOSSES = ("linear", "soft_l1", "huber", "cauchy", "arctan", "smooth_truncated")
METHODS = ("asker", "irls", "gnc", "moo", "mhq", "ceres")
_SCIPY_METHODS = ("trf", "dogbox", "lm")
_EPS = np.finfo(float).eps
# SciPy's default relative steps per finite-difference scheme.
_REL_STEP = {"2-point": _EPS ** 0.5, "3-point": _EPS ** (1 / 3), "cs": _EPS ** 0.5}

# SciPy's status codes (scipy.optimize.least_squares), plus -2 for a stop by
# the callback or Ctrl-C as in SciPy.
_STATUS_OF_TERMINATION = {"NO_CONVERGENCE": 0, "USER_SUCCESS": -2,
                          "USER_FAILURE": -2, "FAILURE": -1}


class OptimizeResult(Bunch):
    """The result of least_squares: a dict whose keys are also attributes,
    like scipy.optimize.OptimizeResult.

    Attributes
    ----------
    x : ndarray (n,)
        The solution: the iterate with the lowest robust cost seen.
    cost : float
        The robust cost at x, ½ Σ f_scale² ρ((f_i / f_scale)²) (SciPy's).
    fun : ndarray (m,)
        The residuals at x.
    status : int
        SciPy's codes: 1 gradient, 2 function, 3 parameter tolerance reached;
        0 iteration or time limit; -1 failure (linear solver); -2 stopped by
        the callback or Ctrl-C.
    success : bool
        status > 0, as in SciPy. An iteration limit (status 0) still leaves
        the best iterate in x: see usable.
    usable : bool
        x is a usable result (convergence, iteration or time limit, callback).
    message : str
        Why the solver stopped, with the numbers that stopped it.
    nfev, njev : int
        Calls of fun (finite-difference calls not counted, as in SciPy's
        'trf') and Jacobian evaluations (analytic or by finite differences).
    nit : int
        Iterations.
    weights : ndarray (m,)
        The IRLS weight ρ'((f_i / f_scale)²) of each residual at x, clamped
        to ≥ 0: 1 for a perfect inlier, 0 beyond a redescending kernel's
        threshold. All 1 for loss='linear'.
    scales : ndarray (m,)
        ASKER's scale s_i of each residual at the end (0 for the other
        methods).
    trace : OptimizeResult of ndarrays, one entry per iteration (0 = start)
        iteration, cost, best_cost, f, h (ASKER's scaled objective and
        constraint violation), lambda, time (cumulative seconds), step_kind.
    initial_cost, method, loss, brief_report, full_report, time
    """

    def __repr__(self) -> str:
        keys = ("message", "success", "status", "x", "cost", "nfev", "njev",
                "nit", "method", "loss")
        return "\n".join(f"{k:>8}: {self[k]!r}" for k in keys if k in self)


def _prepare_bounds(bounds: Any, n: int) -> Tuple[np.ndarray, np.ndarray]:
    if hasattr(bounds, "lb") and hasattr(bounds, "ub"):  # scipy.optimize.Bounds
        lb, ub = bounds.lb, bounds.ub
    else:
        try:
            if len(bounds) != 2:
                raise ValueError("`bounds` must contain 2 elements.")
        except TypeError:
            raise ValueError("`bounds` must contain 2 elements.") from None
        lb, ub = bounds
    lb = np.asarray(lb, dtype=float)
    ub = np.asarray(ub, dtype=float)
    if lb.ndim == 0:
        lb = np.resize(lb, n)
    if ub.ndim == 0:
        ub = np.resize(ub, n)
    return lb, ub


def _finite_difference_jacobian(fun: Callable[[np.ndarray], np.ndarray],
                                scheme: str, lb: np.ndarray, ub: np.ndarray,
                                rel_step: Optional[float],
                                map_fn: Callable[..., Any] = map):
    """SciPy's default steps: h_j = rel_step · sign(x_j) · max(1, |x_j|),
    rel_step = √ε ('2-point'), ε^(1/3) ('3-point'), ε ('cs', complex step).
    A forward step that leaves the bounds is taken backwards. The perturbed
    points of one Jacobian are evaluated by one call map_fn(fun, points)
    (SciPy's `workers`), then combined column by column."""
    if rel_step is None:
        rel_step = _REL_STEP[scheme]

    def jac(x: np.ndarray, f0: np.ndarray) -> np.ndarray:
        n, m = x.size, f0.size
        sign = np.where(x >= 0, 1.0, -1.0)
        h = rel_step * sign * np.maximum(1.0, np.abs(x))
        points: list = []
        plan: list = []  # per column: (kind, column, step, first point)
        for j in range(n):
            if scheme == "cs":
                xc = x.astype(complex)
                xc[j] += 1j * h[j]
                plan.append(("cs", j, h[j], len(points)))
                points.append(xc)
                continue
            hj = h[j]
            if x[j] + hj > ub[j] or x[j] + hj < lb[j]:
                hj = -hj
            if scheme == "2-point":
                xj = x.copy()
                xj[j] = x[j] + hj
                plan.append(("forward", j, xj[j] - x[j], len(points)))
                points.append(xj)
                continue
            xp, xm = x.copy(), x.copy()
            xp[j] = x[j] + hj
            xm[j] = x[j] - hj
            if xm[j] < lb[j] or xm[j] > ub[j]:  # one-sided, 2nd order
                xm[j] = x[j] + 2 * hj
                plan.append(("one-sided", j, xp[j] - x[j], len(points)))
            else:
                plan.append(("central", j, xp[j] - xm[j], len(points)))
            points += [xp, xm]
        values = _map_points(map_fn, fun, points)
        J = np.empty((m, n))
        for kind, j, dx, k in plan:
            if kind == "cs":
                J[:, j] = np.asarray(values[k]).imag / dx
            elif kind == "forward":
                J[:, j] = (np.asarray(values[k], dtype=float) - f0) / dx
            elif kind == "one-sided":
                fp = np.asarray(values[k], dtype=float)
                f2 = np.asarray(values[k + 1], dtype=float)
                J[:, j] = (-3 * f0 + 4 * fp - f2) / (2 * dx)
            else:
                J[:, j] = (np.asarray(values[k], dtype=float) -
                           np.asarray(values[k + 1], dtype=float)) / dx
        return J

    return jac


def _map_points(map_fn: Callable[..., Any], fun: Callable[[np.ndarray], Any],
                points: list) -> list:
    """map_fn(fun, points) as a list, checked to hold one value per point."""
    values = list(map_fn(fun, points))
    if len(values) != len(points):
        raise ValueError(f"`workers` returned {len(values)} values for {len(points)} "
                         "points; a map-like callable must return one per item.")
    return values


class _Residuals:
    """fun with its args and kwargs bound, as the finite differences call it
    (a class, not a closure, so that a process pool can pickle it when fun
    itself can be)."""

    def __init__(self, fun: Callable[..., Any], args: Sequence[Any],
                 kwargs: Mapping[str, Any]):
        self.fun, self.args, self.kwargs = fun, tuple(args), dict(kwargs)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(self.fun(x, *self.args, **self.kwargs))


class _Workers:
    """SciPy's `workers`, as least_squares checked it: None or 1 (the
    built-in map), a map-like callable (used as it is), or an int -1 or > 1
    (a multiprocessing pool of that many processes, -1 = one per core,
    until close())."""

    def __init__(self, workers: Any):
        self._pool = None
        self.map = map
        if callable(workers):
            self.map = workers
        elif workers is not None and workers != 1:
            import multiprocessing
            self._pool = multiprocessing.Pool(None if workers == -1 else int(workers))
            self.map = self._pool.map

    def close(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None


# lsmr's keywords that decide only how inexactly SciPy solves each step,
# from where, or what it prints: ceres_asker solves its step exactly.
_LSMR_SOLVE_OPTIONS = ("atol", "btol", "conlim", "maxiter", "show", "x0")


def _check_tr_options(tr_solver: str, tr_options: Optional[Mapping[str, Any]]) -> None:
    """SciPy's tr_options: ignored with tr_solver='exact', as SciPy ignores
    them; with 'lsmr' the options of scipy.sparse.linalg.lsmr and 'regularize'.
    Those that only change how exactly the step is solved are accepted with
    no effect; those that change the step itself are refused, and a name
    lsmr does not take is a TypeError, as it is in SciPy (here before the
    solve; SciPy finds it at its first lsmr call)."""
    if not tr_options or tr_solver == "exact":
        return
    for key, value in dict(tr_options).items():
        # (regularize=True and damp=0 are SciPy's own defaults.)
        if (key in _LSMR_SOLVE_OPTIONS or (key == "regularize" and value)
                or (key == "damp" and value == 0)):
            continue
        if key in ("regularize", "damp"):
            raise ValueError(f"`tr_options['{key}'] = {value!r}` changes SciPy's lsmr "
                             "step; ceres_asker's damped step has no equivalent of it "
                             "(accepted: regularize=True, damp=0, and lsmr's "
                             + ", ".join(_LSMR_SOLVE_OPTIONS) + ", which only decide "
                             "how exactly the step is solved; ceres_asker solves it "
                             "exactly).")
        raise TypeError(f"lsmr() got an unexpected keyword argument '{key}'")


def _is_sparse(J: Any) -> bool:
    return hasattr(J, "tocsr") and not isinstance(J, np.ndarray)


class _Sparsity:
    """The Jacobian's sparsity pattern (m x n, CSR with sorted columns) as
    Ceres blocks: columns with the same set of rows form one parameter block
    (in bundle adjustment: a camera, a point), each residual's blocks are
    those its row touches. Maps a Jacobian (dense or scipy.sparse) to the
    pattern's values in CSR order, which is what the C++ side reads."""

    def __init__(self, pattern: Any, m: int, n: int):
        import scipy.sparse
        P = scipy.sparse.csr_matrix(pattern, dtype=float)
        if P.shape != (m, n):
            raise ValueError(f"`jac_sparsity` has shape {P.shape}, expected {(m, n)}.")
        P.sum_duplicates()
        P.sort_indices()
        self.m, self.n = m, n
        self.row_ptr = P.indptr.astype(np.int32)
        self.cols = P.indices.astype(np.int32)
        self.nnz = int(self.cols.size)
        self.rows = np.repeat(np.arange(m), np.diff(P.indptr))
        self.keys = self.rows.astype(np.int64) * n + self.cols
        C = P.tocsc()
        C.sort_indices()
        groups: Dict[bytes, list] = {}
        for j in range(n):
            key = C.indices[C.indptr[j]:C.indptr[j + 1]].tobytes()
            groups.setdefault(key, []).append(j)
        blocks = list(groups.values())
        self.permutation = np.fromiter((j for b in blocks for j in b), np.int32, n)
        self.block_start = np.r_[0, np.cumsum([len(b) for b in blocks])].astype(np.int32)
        self._csc = C

    def arrays(self) -> Dict[str, np.ndarray]:
        return {"row_ptr": self.row_ptr, "cols": self.cols,
                "permutation": self.permutation, "block_start": self.block_start}

    def values(self, J: Any) -> np.ndarray:
        """J's entries at the pattern, in CSR order; a nonzero outside it is
        a ValueError."""
        if _is_sparse(J):
            J = J.tocsr()
            if J.shape != (self.m, self.n):
                raise ValueError("The return value of `jac` has wrong shape: "
                                 f"expected {(self.m, self.n)}, actual {J.shape}.")
            J.sum_duplicates()
            keys = np.repeat(np.arange(self.m), np.diff(J.indptr)).astype(np.int64) \
                * self.n + J.indices
            slots = np.searchsorted(self.keys, keys)
            inside = slots < self.nnz
            inside[inside] = self.keys[slots[inside]] == keys[inside]
            data = np.asarray(J.data, dtype=float)
            if not np.all(inside) and np.any(data[~inside] != 0):
                raise ValueError("`jac` returned nonzeros outside `jac_sparsity` "
                                 "(or outside the sparsity of its value at x0).")
            out = np.zeros(self.nnz)
            out[slots[inside]] = data[inside]
            return out
        J = np.atleast_2d(np.asarray(J, dtype=float))
        if J.shape != (self.m, self.n):
            raise ValueError("The return value of `jac` has wrong shape: "
                             f"expected {(self.m, self.n)}, actual {J.shape}.")
        return np.ascontiguousarray(J[self.rows, self.cols])

    def finite_differences(self, fun: Callable[[np.ndarray], np.ndarray],
                           scheme: str, lb: np.ndarray, ub: np.ndarray,
                           rel_step: Optional[float],
                           map_fn: Callable[..., Any] = map):
        """SciPy's schemes and steps ('2-point', '3-point', 'cs'; as
        _finite_difference_jacobian takes them column by column), on groups
        of columns that share no row (greedy colouring): one point per
        group, two for '3-point', all evaluated by one map_fn(fun, points).
        A row depends on one column of a group at most, so each column of it
        may take its own kind of difference."""
        C, m = self._csc, self.m
        color = np.empty(self.n, dtype=np.int64)
        used: list = []  # per colour, the rows its columns touch
        for j in range(self.n):
            rows = C.indices[C.indptr[j]:C.indptr[j + 1]]
            for c, mask in enumerate(used):
                if not mask[rows].any():
                    break
            else:
                c = len(used)
                used.append(np.zeros(m, dtype=bool))
            used[c][rows] = True
            color[j] = c
        slot_color = color[self.cols]
        by_color = [np.flatnonzero(slot_color == c) for c in range(len(used))]
        columns = [np.flatnonzero(color == c) for c in range(len(used))]
        if rel_step is None:
            rel_step = _REL_STEP[scheme]

        def jac(x: np.ndarray, f0: np.ndarray) -> np.ndarray:
            h = rel_step * np.where(x >= 0, 1.0, -1.0) * np.maximum(1.0, np.abs(x))
            points: list = []
            plan: list = []  # per group: what combines its values
            for cols, slots in zip(columns, by_color):
                rows, slot_cols = self.rows[slots], self.cols[slots]
                if scheme == "cs":
                    xc = x.astype(complex)
                    xc[cols] += 1j * h[cols]
                    plan.append((slots, rows, h[slot_cols], None))
                    points.append(xc)
                    continue
                hj = h[cols]
                flip = (x[cols] + hj > ub[cols]) | (x[cols] + hj < lb[cols])
                hj = np.where(flip, -hj, hj)
                xs = x.copy()
                xs[cols] = x[cols] + hj
                dx = np.zeros(self.n)
                dx[cols] = xs[cols] - x[cols]
                points.append(xs)
                if scheme == "2-point":
                    plan.append((slots, rows, dx[slot_cols], None))
                    continue
                # Central where x − h is inside the bounds, else one-sided of
                # second order through x + 2h; both in one point.
                xm = x[cols] - hj
                central = np.zeros(self.n, dtype=bool)
                central[cols] = (xm >= lb[cols]) & (xm <= ub[cols])
                xq = x.copy()
                xq[cols] = np.where(central[cols], xm, x[cols] + 2 * hj)
                points.append(xq)
                span = dx.copy()
                span[cols] = np.where(central[cols], xs[cols] - xq[cols], dx[cols])
                plan.append((slots, rows, span[slot_cols], central[slot_cols]))
            values = iter(_map_points(map_fn, fun, points))
            out = np.empty(self.nnz)
            for slots, rows, step, central in plan:
                if scheme == "cs":
                    out[slots] = np.asarray(next(values)).imag[rows] / step
                    continue
                fp = np.asarray(next(values), dtype=float)
                if scheme == "2-point":
                    out[slots] = (fp - f0)[rows] / step
                    continue
                fq = np.asarray(next(values), dtype=float)
                fp_s, fq_s, f0_s = fp[rows], fq[rows], f0[rows]
                out[slots] = np.where(central, (fp_s - fq_s) / step,
                                      (-3 * f0_s + 4 * fp_s - fq_s) / (2 * step))
            return out

        return jac


def least_squares(
    fun: Callable[..., Any],
    x0: Union[float, Sequence[float], np.ndarray],
    jac: Union[str, Callable[..., Any], None] = None,
    bounds: Any = (-np.inf, np.inf),
    loss: Union[str, Callable[[np.ndarray], Any]] = "linear",
    f_scale: float = 1.0,
    method: str = "asker",
    max_iterations: int = 100,
    ftol: Optional[float] = None,
    xtol: Optional[float] = None,
    gtol: Optional[float] = None,
    diff_step: Optional[float] = None,
    max_time: Optional[float] = None,
    verbose: int = 0,
    args: Sequence[Any] = (),
    kwargs: Optional[Mapping[str, Any]] = None,
    callback: Optional[Callable[[Dict[str, Any]], Any]] = None,
    num_threads: int = 1,
    options: Optional[Mapping[str, Any]] = None,
    jac_sparsity: Any = None,
    max_nfev: Optional[int] = None,
    x_scale: Any = None,
    tr_solver: Optional[str] = None,
    tr_options: Optional[Mapping[str, Any]] = None,
    workers: Any = None,
) -> OptimizeResult:
    """Minimise ½ Σ f_scale² ρ((f_i(x) / f_scale)²) over x, robustly.

    The arguments, loss names and f_scale semantics are those of
    scipy.optimize.least_squares: every component f_i of fun(x) gets the loss
    (ρ(z) = z for 'linear'). What differs is the solver: method='asker' is
    ASKER (Le & Zach, CVPR 2020), a graduated filter method that widens every
    residual's kernel first and lets a filter decide how fast each returns,
    so that with a redescending loss ('cauchy', 'arctan', 'smooth_truncated')
    it escapes the poor local minima where IRLS-like solvers (SciPy's 'trf'
    with a robust loss, method='irls', method='ceres') stay.

    Parameters
    ----------
    fun : callable ``fun(x, *args, **kwargs) -> array_like (m,)``
        The residuals. Called once per point with the whole vector x (a
        fresh float64 array), never once per residual.
    x0 : array_like (n,) or float
        The start. Must be finite and within the bounds.
    jac : callable, '2-point', '3-point', 'cs' or None
        ``jac(x, *args, **kwargs) -> (m, n)`` ndarray or scipy.sparse matrix.
        A sparse matrix (at x0) or ``jac_sparsity`` makes the problem sparse
        (see jac_sparsity); otherwise it is stored as one n-dimensional
        parameter block with dense rows, so n should stay moderate.
        Otherwise finite differences with SciPy's steps (None = '2-point').
    bounds : 2-tuple of array_like or scipy.optimize.Bounds
        Lower and upper bounds (±inf: none), scalars broadcast.
    loss : {'linear', 'soft_l1', 'huber', 'cauchy', 'arctan', 'smooth_truncated'} or callable
        SciPy's losses, plus the paper's smooth truncated kernel
        ρ(z) = z − z²/2 for z ≤ 1, ½ beyond (a residual beyond f_scale carries
        no weight). A callable is SciPy's: loss(z) returns the (3, m) array
        ρ(z), ρ'(z), ρ''(z) at z = (f / f_scale)². It is checked once on the
        whole vector at x0, as SciPy does. During the solve every method
        calls it with the whole z, a few times per iteration (about 1.3-2.3x
        a named loss's time); 'mhq' also with the z of the residuals whose
        lifting is still being searched, one call per round of its search
        (about 2x a named loss's time).
    f_scale : float > 0
        The soft inlier/outlier margin, as in SciPy.
    method : {'asker', 'irls', 'gnc', 'moo', 'mhq', 'ceres'}
        ASKER; IRLS with Levenberg–Marquardt damping; graduated
        non-convexity; LM-MOO; multiplicative half-quadratic lifting; plain
        ceres::Solve with the loss (what Ceres users run).
    max_iterations : int > 0
        Outer iterations. ASKER's last 10 are IRLS on the true cost when
        max_iterations > 10 (options['final_irls_iterations']).
    ftol, xtol, gtol : float or None
        Function tolerance (all methods); parameter and gradient tolerance
        (method='ceres'). None: the library's defaults (ftol 1e-6).
    diff_step : float or None
        Relative finite-difference step (SciPy's meaning).
    max_time : float or None
        Wall-time limit in seconds; the best iterate so far is returned.
    verbose : {0, 1, 2}
        2 prints one line per iteration.
    args, kwargs
        Extra arguments of fun and jac.
    callback : callable ``callback(info: dict) -> bool`` or None
        Called after every iteration with iteration, cost, best_cost, f, h,
        step_kind. Returning True or raising StopIteration stops the solve
        (status -2) with the best iterate.
    num_threads : int
        Threads of the linear algebra and of the per-residual evaluation
        (fun itself always runs under the GIL, once per point).
    options : dict or None
        ASKER's constants (ceres_asker::Options): initial_scale,
        initial_weight_floor, mu_f, mu_h,
        filter_margin, initial_lambda, min_lambda, lambda_decrease,
        lambda_increase, initial_lambda_h, lambda_h_decrease,
        final_irls_iterations, graduation_stationary_tolerance,
        restoration_grid_size, restoration_max_gamma, constraint_tolerance,
        max_relative_block_step, relative_damping_floor,
        max_linear_solver_failures, irls_initial_lambda, irls_min_lambda,
        gnc_levels, moo_cosine_threshold, half_h_in_step,
        final_scale_halvings, final_lambda_decrease, final_phase_from_best_iterate,
        damping_scaling ('identity' or 'jacobian_column_norms'; x_scale='jac'
        sets the latter), and linear_solver_type (a Ceres name such as
        'DENSE_QR'; DENSE_QR's steps are Ceres' own, which cannot take
        damping_scaling).
    jac_sparsity : array_like or scipy.sparse matrix (m, n), or None
        Which entries of the Jacobian may be nonzero (SciPy's argument). The
        problem is then built sparse: columns with the same rows form one
        Ceres parameter block, each residual depends on the blocks its row
        touches, the normal equations are factored by CHOLMOD
        (SPARSE_NORMAL_CHOLESKY). Finite differences (any of jac's schemes)
        take one call of fun per group of columns that share no row (two for
        '3-point'). Without it,
        a jac that returns a scipy.sparse matrix at x0 gives its pattern.
    max_nfev : int > 0 or None
        SciPy's limit on the calls of fun, the first one at x0 included and
        the finite differences' not: the solve stops (status 0, the best
        iterate) before an iteration that would exceed it, and a call that
        would exceed it inside an iteration (LM-MOO and M-HQ may evaluate
        twice) is not made. One more call is made, and counted, only if the
        best iterate's residuals are no longer cached then. None: no limit
        but max_iterations (SciPy's default is 100 n).
    x_scale : None, float, array_like (n,) > 0 or 'jac'
        SciPy's characteristic scale of each variable: the problem is solved
        in xs = x / x_scale, so λ's damping (λ·I in xs) is shaped by it, as
        SciPy's trust region is. None or 1: no scaling. 'jac': SciPy's
        iterative scaling, x_scale_k = 1 / (the largest norm of the
        Jacobian's column k so far); ceres_asker's methods then damp
        coordinate k by λ times its largest squared column norm (the
        option damping_scaling='jacobian_column_norms'), so the iterates do
        not depend on the units of x. method='ceres' ignores it: Ceres'
        Levenberg–Marquardt scales its damping by diag(JᵀJ) anyway.
    tr_solver, tr_options
        SciPy's choice of trust-region subproblem solver and its options:
        accepted for compatibility, with no effect: ceres_asker solves its
        damped normal equations exactly itself (dense, or CHOLMOD with
        jac_sparsity). tr_solver is None, 'exact' or 'lsmr'. tr_options are
        ignored with 'exact' (None with a dense Jacobian), as SciPy ignores
        them; with 'lsmr' lsmr's atol, btol, conlim, maxiter, show and x0
        (how exactly and from where SciPy solves each step) and
        regularize=True, damp=0 (its defaults) are accepted, a regularize
        or damp that changes the step is a ValueError, and any other name a
        TypeError, as in SciPy.
    workers : None, map-like callable or int
        SciPy's: how the finite differences' points are evaluated, as
        ``workers(fun, points)`` once per Jacobian (e.g.
        ``multiprocessing.Pool(4).map``, whose fun must then be picklable,
        or ``concurrent.futures.ThreadPoolExecutor().map``). None or 1: the
        built-in map; an int -1 or > 1: a process pool of that many (-1:
        one per core) for this call. No effect with a callable jac. The
        Jacobian is the same to the bit whatever evaluates the points.

    Returns
    -------
    OptimizeResult
        x, cost, fun, status, message, success, nfev, njev, nit, weights,
        scales, trace (per-iteration arrays), initial_cost, usable,
        brief_report, full_report, time. See OptimizeResult.

    Raises
    ------
    ValueError
        For arguments SciPy would refuse (wrong shapes, x0 not finite or out
        of bounds, residuals not finite at x0, unknown loss or method) and
        for invalid options.
    Whatever fun or jac raises, with its traceback (the solve is stopped).
    KeyboardInterrupt
        On Ctrl-C; the solve stops cleanly after the current iteration and
        the exception's ``result`` attribute holds the best iterate.

    Examples
    --------
    >>> import numpy as np, ceres_asker
    >>> t = np.linspace(0, 1, 50); y = 2 * t + 1
    >>> y[::3] += 5                      # a third are outliers
    >>> r = ceres_asker.least_squares(lambda p: p[0] * t + p[1] - y, [0, 0],
    ...                               loss='smooth_truncated', f_scale=0.5)
    >>> np.round(r.x, 6).tolist()
    [2.0, 1.0]
    """
    if kwargs is None:
        kwargs = {}
    if options is None:
        options = {}
    if not isinstance(method, str) or method not in METHODS:
        hint = (" ('trf', 'dogbox' and 'lm' are SciPy's: use "
                "scipy.optimize.least_squares)" if method in _SCIPY_METHODS else "")
        raise ValueError(f"`method` must be one of {METHODS}{hint}; got {method!r}.")
    if not callable(loss) and loss not in LOSSES:
        raise ValueError(f"`loss` must be one of {LOSSES} or a callable; got {loss!r}.")
    if not (jac is None or callable(jac) or jac in ("2-point", "3-point", "cs")):
        raise ValueError("`jac` must be '2-point', '3-point', 'cs', a callable "
                         "or None.")
    if verbose not in (0, 1, 2):
        raise ValueError("`verbose` must be in [0, 1, 2].")
    try:
        f_scale = float(f_scale)
    except (TypeError, ValueError):
        raise ValueError(f"`f_scale` must be a positive number; got {f_scale!r}.") from None
    if not (f_scale > 0 and math.isfinite(f_scale)):
        raise ValueError(f"`f_scale` must be positive and finite; got {f_scale}.")
    check_positive_int("max_iterations", max_iterations)
    for name, tol in (("ftol", ftol), ("xtol", xtol), ("gtol", gtol)):
        if tol is not None and not (tol >= 0 and math.isfinite(tol)):
            raise ValueError(f"`{name}` must be None or a finite number ≥ 0; got {tol!r}.")
    if max_time is not None and not max_time > 0:
        raise ValueError(f"`max_time` must be None or positive; got {max_time!r}.")
    if isinstance(num_threads, bool) or not isinstance(num_threads, (int, np.integer)) \
            or num_threads < 1:
        raise ValueError(f"`num_threads` must be a positive integer; got {num_threads!r}.")
    if max_nfev is not None:
        max_nfev = check_positive_int("max_nfev", max_nfev)
    if tr_solver not in (None, "exact", "lsmr"):
        raise ValueError(f"`tr_solver` must be None, 'exact' or 'lsmr'; got {tr_solver!r}.")
    if not (workers is None or callable(workers) or
            (isinstance(workers, (int, np.integer)) and not isinstance(workers, bool) and
             (workers == -1 or workers >= 1))):
        raise ValueError("`workers` must be None, a map-like callable or an int "
                         f"-1 or >= 1; got {workers!r}.")

    if np.iscomplexobj(x0):
        raise ValueError("`x0` must be real.")
    try:
        x0 = np.atleast_1d(np.asarray(x0, dtype=float))
    except (TypeError, ValueError) as e:
        raise ValueError(f"`x0` must be an array of numbers: {e}") from None
    if x0.ndim > 1:
        raise ValueError(f"`x0` must have at most 1 dimension; its shape is {x0.shape}.")
    if x0.size == 0:
        raise ValueError("`x0` must not be empty.")
    if not np.all(np.isfinite(x0)):
        bad = int(np.flatnonzero(~np.isfinite(x0))[0])
        raise ValueError(f"`x0` must be finite; x0[{bad}] = {x0[bad]}.")
    n = x0.size

    jac_scale = isinstance(x_scale, str) and x_scale == "jac"
    scale = None if jac_scale else _prepare_x_scale(x_scale, n)
    if jac_scale and method != "ceres":
        options = dict(options)
        options.setdefault("damping_scaling", "jacobian_column_norms")
    lb, ub = _prepare_bounds(bounds, n)
    if lb.shape != x0.shape or ub.shape != x0.shape:
        raise ValueError("Inconsistent shapes between bounds and `x0`.")
    if np.any(lb >= ub):
        raise ValueError("Each lower bound must be strictly less than each "
                         "upper bound.")
    if np.any(x0 < lb) or np.any(x0 > ub):
        raise ValueError("Initial guess is outside of provided bounds")

    num_calls = [0]  # of evaluate, for max_nfev

    def evaluate(x: np.ndarray) -> np.ndarray:
        num_calls[0] += 1
        f = np.atleast_1d(np.asarray(fun(x, *args, **kwargs), dtype=float))
        if f.ndim != 1:
            raise ValueError("`fun` must return at most 1-d array_like. "
                             f"f.shape: {f.shape}")
        return f

    def fun_wrapped(x: np.ndarray) -> np.ndarray:
        if max_nfev is not None and num_calls[0] >= max_nfev:
            # (An iteration that needs a second evaluation: LM-MOO, M-HQ.)
            raise _EvaluationLimit()
        return evaluate(x)

    f0 = fun_wrapped(x0.copy())
    if not np.all(np.isfinite(f0)):
        raise ValueError("Residuals are not finite in the initial point.")
    m = f0.size
    if callable(loss):
        # As SciPy checks it: once, on the whole vector at x0.
        rho0 = np.asarray(loss((f0 / f_scale) ** 2))
        if rho0.shape != (3, m):
            raise ValueError("The return value of `loss` callable has wrong shape: "
                             f"expected (3, {m}), got {rho0.shape}.")

    sparsity = None
    J0 = None
    pool = None
    if callable(jac):
        # Once at x0, as SciPy does: a sparse matrix there sets the pattern;
        # either way the solver is given it and does not ask again.
        J0 = jac(x0.copy(), *args, **kwargs)
        if jac_sparsity is None and _is_sparse(J0):
            jac_sparsity = J0
    if jac_sparsity is not None:
        sparsity = _Sparsity(jac_sparsity, m, n)
    # SciPy's default tr_solver: 'exact' for a dense Jacobian at x0, else
    # 'lsmr'. A callable jac's value at x0 decides (SciPy uses jac_sparsity
    # only for finite differences); without one, jac_sparsity does.
    sparse_j0 = _is_sparse(J0) if J0 is not None else jac_sparsity is not None
    _check_tr_options(tr_solver or ("lsmr" if sparse_j0 else "exact"), tr_options)
    if callable(jac) and sparsity is not None:
        def jac_wrapped(x: np.ndarray, f: np.ndarray) -> np.ndarray:
            return sparsity.values(jac(x, *args, **kwargs))
    elif callable(jac):
        def jac_wrapped(x: np.ndarray, f: np.ndarray) -> np.ndarray:
            J = jac(x, *args, **kwargs)
            if _is_sparse(J):
                J = J.toarray()  # dense rows (no jac_sparsity was given)
            J = np.atleast_2d(np.asarray(J, dtype=float))
            if J.shape != (m, n):
                raise ValueError("The return value of `jac` has wrong shape: "
                                 f"expected {(m, n)}, actual {J.shape}.")
            return np.ascontiguousarray(J)
    else:
        # Finite differences, their points through `workers` (SciPy: only
        # the numerical differentiation is parallel; a pool of processes is
        # made only here, where it is used, and closed when the solve ends).
        pool = _Workers(workers)
        fd_fun = _Residuals(fun, args, kwargs)
        scheme = "2-point" if jac is None else jac
        if sparsity is not None:
            jac_wrapped = sparsity.finite_differences(fd_fun, scheme, lb, ub, diff_step,
                                                      pool.map)
        else:
            jac_wrapped = _finite_difference_jacobian(fd_fun, scheme, lb, ub, diff_step,
                                                      pool.map)
    j0 = None
    if J0 is not None:
        j0 = sparsity.values(J0) if sparsity is not None else _dense_jacobian(J0, m, n)

    # max_nfev: after each iteration (one call of fun each), stop if the
    # next one would exceed it; the user's callback runs first.
    nfev_exhausted = [False]
    solve_callback = callback
    if max_nfev is not None:
        def solve_callback(info: Dict[str, Any]) -> Any:
            if callback is not None and callback(info):
                return True
            if num_calls[0] + 1 > max_nfev:
                nfev_exhausted[0] = True
                return True
            return False

    solve_fun, solve_jac, solve_x0, solve_lb, solve_ub = \
        fun_wrapped, jac_wrapped, x0, lb, ub
    if scale is not None:
        # xs = x / x_scale: the solver sees the scaled problem; fun and jac
        # (and their finite differences) are evaluated at x = x_scale * xs.
        solve_x0, solve_lb, solve_ub = x0 / scale, lb / scale, ub / scale
        solve_fun = lambda xs: fun_wrapped(xs * scale)  # noqa: E731
        column_scale = scale if sparsity is None else scale[sparsity.cols]
        solve_jac = lambda xs, f: jac_wrapped(xs * scale, f) * column_scale  # noqa: E731
        if j0 is not None:
            j0 = j0 * column_scale

    nan = float("nan")
    try:
        raw = _core.solve(
            solve_fun, solve_jac, solve_x0, f0, solve_lb, solve_ub, loss, f_scale, method,
            int(max_iterations), 1e9 if max_time is None else float(max_time),
            nan if ftol is None else float(ftol), nan if xtol is None else float(xtol),
            nan if gtol is None else float(gtol), int(verbose), int(num_threads),
            dict(options), solve_callback,
            None if sparsity is None else sparsity.arrays(), j0, _EvaluationLimit)
    finally:
        if pool is not None:
            pool.close()
    if scale is not None:
        raw["x"] = raw["x"] * scale
    # The initial evaluation was fun's first call (and jac's, if callable).
    raw["nfev"] += 1
    raw["njev"] += J0 is not None
    return _make_result(raw, method, loss, f_scale, evaluate, max_nfev, nfev_exhausted[0])


class _EvaluationLimit(Exception):
    """Raised by least_squares' wrapper of fun instead of a call beyond
    max_nfev; the compiled solve treats it as a stop with the best iterate."""


def _robust_cost(f: np.ndarray, loss: Any, f_scale: float) -> Tuple[float, np.ndarray]:
    """½ Σ c² ρ((f_i / c)²) and the weights max(0, ρ'), for a name or a
    callable loss (SciPy's convention)."""
    if not callable(loss):
        return _core.robust_cost(f, loss, f_scale)
    rho = np.asarray(loss((np.asarray(f) / f_scale) ** 2), dtype=float)
    return 0.5 * f_scale ** 2 * float(np.sum(rho[0])), np.maximum(0.0, rho[1])


def _prepare_x_scale(x_scale: Any, n: int) -> Optional[np.ndarray]:
    """None if there is nothing to scale, else the (n,) positive scales."""
    if x_scale is None:
        return None
    if isinstance(x_scale, str):
        raise ValueError("`x_scale` must be None, 'jac', a positive number or an "
                         f"array of them; got {x_scale!r}.")
    try:
        scale = np.asarray(x_scale, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"`x_scale` must be positive numbers; got {x_scale!r}.") from None
    if scale.ndim > 1 or (scale.ndim == 1 and scale.size != n):
        raise ValueError(f"`x_scale` must be a number or have shape ({n},); "
                         f"its shape is {scale.shape}.")
    if not np.all(np.isfinite(scale)) or not np.all(scale > 0):
        raise ValueError(f"`x_scale` must be positive and finite; got {x_scale!r}.")
    scale = np.broadcast_to(scale, (n,)).copy()
    return None if np.all(scale == 1.0) else scale


def _dense_jacobian(J: Any, m: int, n: int) -> np.ndarray:
    if _is_sparse(J):
        J = J.toarray()
    J = np.atleast_2d(np.asarray(J, dtype=float))
    if J.shape != (m, n):
        raise ValueError("The return value of `jac` has wrong shape: "
                         f"expected {(m, n)}, actual {J.shape}.")
    return np.ascontiguousarray(J)


def _make_result(raw: Dict[str, Any], method: str, loss: str, f_scale: float,
                 evaluate: Callable[[np.ndarray], np.ndarray], max_nfev: Optional[int],
                 stopped_for_max_nfev: bool) -> OptimizeResult:
    """stopped_for_max_nfev: the callback stopped the solve before an
    iteration that would exceed max_nfev. An evaluation refused for it
    (raw's evaluation_limit) ends the same way."""
    interrupted = raw.pop("interrupted")
    evaluation_limit = raw.pop("evaluation_limit")
    stopped_by_callback = raw.pop("stopped_by_callback")
    termination = raw.pop("termination")
    if termination == "CONVERGENCE":
        message = raw["message"]
        status = 1 if "Gradient" in message else 3 if "Parameter" in message else 2
    else:
        status = _STATUS_OF_TERMINATION.get(termination, -1)
    if stopped_by_callback or interrupted:
        status = -2
    if stopped_for_max_nfev or evaluation_limit:
        status = 0
        raw["message"] = ("The maximum number of function evaluations is exceeded "
                          f"(max_nfev = {max_nfev}); the best iterate is returned.")
    result = OptimizeResult(raw)
    result.status = status
    result.success = status > 0
    result.method = method
    result.loss = loss
    result.termination = termination
    result.trace = OptimizeResult(raw["trace"])
    result.trace.step_kind = np.asarray(raw["trace"]["step_kind"], dtype=object)
    refresh = interrupted
    if (interrupted or evaluation_limit) and result.fun is None:
        # The solve stopped in the middle of an evaluation, and the best
        # iterate's residuals were no longer cached.
        result.fun = evaluate(result.x.copy())
        result.nfev += 1
        refresh = True
    if refresh:  # (Ctrl-C: the cost and weights of the best iterate, here)
        result.cost, result.weights = _robust_cost(result.fun, loss, f_scale)
    if interrupted:
        error = KeyboardInterrupt(
            f"ceres_asker.least_squares interrupted after {result.nit} "
            "iterations; the best iterate is in this exception's `result`.")
        error.result = result  # type: ignore[attr-defined]
        raise error
    return result
