"""Pose graphs with NumPy arrays: read_g2o, write_g2o, chain_odometry,
optimize_pose_graph, synthetic_pose_graph (over the C++ examples/pose_graph)."""

from __future__ import annotations

import os
from typing import Any, Callable, Optional, Tuple, Union

import numpy as np

from . import _core
from ._types import (STEP_LINEAR_SOLVERS, Bunch, check_callback, check_choice, check_name,
                     check_nonnegative_int,
                     check_positive_int, check_readable_file,
                     check_writable_dir, finish, make_summary)

POSE_GRAPH_METHODS = ("asker", "irls", "gnc", "moo", "ceres_cauchy",
                      "ceres_huber", "dcs", "l2")


def read_g2o(path: Any) -> Bunch:
    """Reads a g2o pose graph (VERTEX_SE2 / EDGE_SE2 or VERTEX_SE3:QUAT /
    EDGE_SE3:QUAT, FIX).

    Returns a Bunch: ``dimension`` (2 or 3); per pose ``ids`` (the file's,
    increasing), ``vertices`` (n, 3) rows x, y, θ or (n, 7) rows x, y, z, qx,
    qy, qz, qw, ``has_vertex``, ``is_fixed``; per edge ``edge_from``,
    ``edge_to`` (pose indices), ``measurements`` (e, 3 | 7), ``information``
    (e, 3, 3 | 6, 6), ``is_odometry`` (consecutive ids), ``is_outlier``
    (False for a file), ``line`` (of the file).

    Raises OSError if the file cannot be opened and ValueError with
    "path:line: ..." for malformed content.
    """
    path = check_readable_file(path)
    return Bunch(_core.read_g2o(path))


def write_g2o(path: Any, graph: Any, vertices: Optional[Any] = None) -> None:
    """Writes the graph as g2o text with ``vertices`` (default: the graph's)
    as its VERTEX lines, 17 significant digits."""
    path = os.fspath(path)
    check_writable_dir(path)
    v = graph["vertices"] if vertices is None else vertices
    try:
        _core.write_g2o(path, dict(graph), np.asarray(v, dtype=float))
    except ValueError as e:
        if "cannot open" in str(e):
            raise OSError(str(e)) from None
        raise


def chain_odometry(graph: Any) -> np.ndarray:
    """The initial guess every method starts from by default: the odometry
    chained from the first pose (examples/pose_graph/chained_odometry.h)."""
    return _core.chain_odometry(dict(graph))


def optimize_pose_graph(graph: Any, initial: Union[str, Any] = "odometry",
                        method: str = "asker",
                        robust_edges: str = "loop_closures",
                        max_iterations: int = 100,
                        max_time: Optional[float] = None, num_threads: int = 1,
                        linear_solver: str = "SPARSE_NORMAL_CHOLESKY",
                        initial_scale: float = 0.0,
                        preconditioner: str = "JACOBI",
                        step_linear_solver: str = "native",
                        max_linear_solver_iterations: int = 500,
                        eta: float = 0.1, dynamic_sparsity: bool = False,
                        threshold_rule: str = "chi2_99",
                        callback: Optional[Callable[[dict], Any]] = None,
                        sparse_linear_algebra_library: str = "SUITE_SPARSE",
                        subset_max_index_gap: int = 100) -> Bunch:
    """Robust pose-graph optimisation, as the C++ pose_graph_solver runs it
    (examples/pose_graph/runner.h): pose 0 (and every FIX pose) held,
    whitened residuals, the smooth truncated kernel at τ = √χ²_dof(0.99) on
    the robust edges for ceres_asker's methods.

    Parameters
    ----------
    graph : Bunch from read_g2o or synthetic_pose_graph (or a dict with its keys)
    initial : 'odometry' (chained odometry), 'vertices' (the graph's), or an
        array shaped like graph.vertices
    method : {'asker', 'irls', 'gnc', 'moo', 'ceres_cauchy', 'ceres_huber', 'dcs', 'l2'}
        ceres_asker's methods, or ceres::Solve with Cauchy, Huber, DCS or no
        kernel.
    robust_edges : {'loop_closures', 'all'}
    max_iterations, max_time, num_threads
    linear_solver : str
        A Ceres linear solver type (case-insensitive):
        'SPARSE_NORMAL_CHOLESKY' (the default), 'CGNR', 'DENSE_QR', ...
    initial_scale : float
        ASKER's s0: 0 the library's default, < 0 the rule of
        docs/POSE_GRAPH.md (from the start's largest robust residual).
    preconditioner : str
        A Ceres preconditioner type for 'CGNR' ('JACOBI', the default;
        'SUBSET': the odometry edges and the edges spanning at most
        `subset_max_index_gap` poses; 'IDENTITY'); 'ITERATIVE_SCHUR' takes 'IDENTITY',
        'JACOBI', 'SCHUR_JACOBI', 'CLUSTER_JACOBI', 'CLUSTER_TRIDIAGONAL'.
        Ignored by the direct solvers. Another combination is a ValueError
        (Ceres would abort the process on some).
    step_linear_solver : {'native', 'ceres'}
        What solves each step of ceres_asker's methods
        (Options::step_linear_solver; 'native' falls back to 'ceres' where it
        does not apply). The result's ``step_linear_solver_used`` says which
        ran ('ceres' for the Ceres baselines).
    subset_max_index_gap : int >= 0
        For 'SUBSET': edges joining poses at most this many apart in the
        graph's order join the odometry chain in the preconditioner (1: the
        chain alone; docs/POSE_GRAPH.md, "Local edges in the SUBSET
        preconditioner").
    max_linear_solver_iterations : int >= 1, eta : float in (0, 1)
        CGNR's limits (Ceres' Solver::Options of those names): CG stops when
        its residual is below eta times the right-hand side's.
    dynamic_sparsity : bool
        Ceres' dynamic_sparsity for 'SPARSE_NORMAL_CHOLESKY'.
    threshold_rule : {'chi2_99', 'convex_chi2_99', 'tls_chi2_99'}
        The kernel threshold: tau^2 = chi2_dof(0.99), 3 chi2_dof(0.99)
        (the 99 % quantile in the smooth truncated kernel's convex part), or
        2 chi2_dof(0.99) (its cap tau^2/4 equals truncated least squares'
        chi2/2; docs/POSE_GRAPH.md measures all three).
    sparse_linear_algebra_library : str
        Ceres' sparse_linear_algebra_library_type for SPARSE_NORMAL_CHOLESKY
        ('SUITE_SPARSE', the default; 'EIGEN_SPARSE' where Ceres was built
        with it); one Ceres does not have is a ValueError. It acts where
        Ceres factors: the Ceres methods and step_linear_solver='ceres'
        (ceres_asker's native steps factor with CHOLMOD).
    callback : callable ``callback(info: dict) -> bool`` or None
        Called at the start (iteration 0) and after every iteration with
        ``iteration`` and ``cost`` (and,
        from ceres_asker's methods, ``best_cost``, ``f``, ``h`` and
        ``step_kind``; from plain Ceres ``step_is_successful``). Returning
        True or raising StopIteration stops the solve with the best iterate
        (the result's ``stopped_by_callback`` is True); any other exception
        stops it and reaches the caller.

    Returns
    -------
    Bunch
        ``poses`` (the refined trajectory, shaped like graph.vertices),
        ``inliers`` (per edge: kept; final IRLS weight > 0 for ceres_asker's
        methods, ‖r‖ < tau for the Ceres ones; odometry always, unless
        robust_edges='all'), ``residual_norms`` (whitened ‖r_e‖), ``tau``
        (of threshold_rule), ``step_linear_solver_used``,
        ``cost``, ``initial_cost``, ``time``, ``success``, ``message``, ``stopped_by_callback``,
        ``summary`` (brief_report(), full_report(), trace).

    Raises ValueError for a malformed graph or argument; KeyboardInterrupt on
    Ctrl-C with the best iterate in its ``result``.
    """
    check_choice("method", method, POSE_GRAPH_METHODS)
    check_choice("robust_edges", robust_edges, ("loop_closures", "all"))
    max_iterations = check_positive_int("max_iterations", max_iterations)
    num_threads = check_positive_int("num_threads", num_threads)
    if max_time is not None and not max_time > 0:
        raise ValueError(f"`max_time` must be None or positive; got {max_time!r}.")
    check_choice("step_linear_solver", step_linear_solver, STEP_LINEAR_SOLVERS)
    check_choice("threshold_rule", threshold_rule, ("chi2_99", "convex_chi2_99", "tls_chi2_99"))
    max_linear_solver_iterations = check_positive_int(
        "max_linear_solver_iterations", max_linear_solver_iterations)
    subset_max_index_gap = check_nonnegative_int("subset_max_index_gap",
                                                 subset_max_index_gap)
    if not (isinstance(eta, (int, float, np.floating)) and 0 < eta < 1):
        raise ValueError(f"`eta` must be in (0, 1); got {eta!r}.")
    g = dict(graph)
    if isinstance(initial, str):
        check_choice("initial", initial, ("odometry", "vertices"))
        start = _core.chain_odometry(g) if initial == "odometry" else g["vertices"]
    else:
        start = initial
    if np.iscomplexobj(start):
        raise ValueError("`initial` must be real.")
    raw = _core.optimize_pose_graph(
        g, np.asarray(start, dtype=float), method, robust_edges, max_iterations,
        1e9 if max_time is None else float(max_time), num_threads,
        check_name("linear_solver", linear_solver), float(initial_scale), False,
        preconditioner=check_name("preconditioner", preconditioner),
        step_linear_solver=step_linear_solver,
        max_linear_solver_iterations=max_linear_solver_iterations,
        eta=float(eta), dynamic_sparsity=bool(dynamic_sparsity),
        threshold_rule=threshold_rule, callback=check_callback(callback),
        sparse_linear_algebra_library=check_name("sparse_linear_algebra_library",
                                                 sparse_linear_algebra_library),
        subset_max_index_gap=subset_max_index_gap)
    return _result(raw)


def _result(raw: dict) -> Bunch:
    summary = make_summary(raw["summary"])
    result = Bunch(poses=raw["poses"], inliers=raw["inliers"],
                   residual_norms=raw["residual_norms"], tau=raw["tau"],
                   step_linear_solver_used=raw["step_linear_solver_used"],
                   cost=raw["cost"], initial_cost=raw["initial_cost"],
                   time=raw["time"], success=bool(summary.get("usable")),
                   message=summary.get("message", ""), summary=summary)
    return finish(raw, result, "optimize_pose_graph")


def synthetic_pose_graph(dimension: int = 2, num_poses: int = 400,
                         seed: int = 7, outlier_fraction: float = 0.0,
                         outlier_model: str = "uniform",
                         outlier_seed: int = 1) -> Tuple[Bunch, np.ndarray]:
    """A generated "city walk" graph with known truth
    (examples/pose_graph/synthetic_graph.h), with wrong loop closures added
    as the robust-SLAM literature adds them (outliers.h; is_outlier marks
    them). Returns (graph, truth poses)."""
    graph, truth = _core.synthetic_pose_graph(
        int(dimension), check_positive_int("num_poses", num_poses), int(seed),
        float(outlier_fraction), outlier_model, int(outlier_seed))
    return Bunch(graph), truth
