"""Bundle adjustment with NumPy arrays: read_bal, write_bal, bundle_adjust,
synthetic_bal_scene (over the C++ examples/bal and examples/ba_runner)."""

from __future__ import annotations

import os
from typing import Any, Callable, Optional, Tuple

import numpy as np

from . import _core
from ._types import (STEP_LINEAR_SOLVERS, Bunch, check_callback, check_choice, check_name,
                     check_nonnegative_int, check_positive, check_positive_int,
                     check_readable_file, check_writable_dir, finish,
                     float_array, index_array, make_summary, schur_preconditioner)

BA_METHODS = ("asker", "asker_paper", "asker_reference", "irls", "gnc", "moo",
              "mhq", "ceres", "drop_in")
BA_LOSSES = ("smooth_truncated", "huber", "cauchy", "soft_l1", "arctan",
             "tukey", "none")
CAMERA_MODELS = ("bal", "ssba")


def _problem(raw: dict) -> Bunch:
    p = Bunch(cameras=raw["cameras"], points=raw["points"],
              camera_index=raw["camera_index"], point_index=raw["point_index"],
              xy=raw["observations"])
    p.observations = (p.camera_index, p.point_index, p.xy)
    return p


def read_bal(path: Any) -> Bunch:
    """Reads a BAL file ("Bundle Adjustment in the Large"; plain text or
    bzip2, told by its content).

    Returns a Bunch of arrays that view the C++ reader's storage (no copy):
    ``cameras`` (n, 9) float64 (angle-axis, translation, f, k1, k2),
    ``points`` (p, 3), ``camera_index`` and ``point_index`` (k,) int32,
    ``xy`` (k, 2) pixels, and ``observations``, the tuple (camera_index,
    point_index, xy) that bundle_adjust takes.

    Raises OSError if the file cannot be opened and ValueError with
    "path:line: what was expected, got 'token'" for malformed content.
    """
    path = check_readable_file(path)
    return _problem(_core.read_bal(path))


def _observations(observations: Any, num_cameras: int, num_points: int):
    try:
        camera_index, point_index, xy = observations
    except (TypeError, ValueError):
        raise ValueError("`observations` must be a tuple (camera_index, "
                         "point_index, xy).") from None
    camera_index = index_array("camera_index", camera_index, num_cameras)
    k = camera_index.size
    point_index = index_array("point_index", point_index, num_points, k)
    xy = float_array("xy", xy, 2, k)
    return camera_index, point_index, xy


def write_bal(path: Any, cameras: Any, points: Any, observations: Any) -> None:
    """Writes a plain-text BAL file (17 significant digits: read_bal gives
    the same numbers back)."""
    cameras = float_array("cameras", cameras, 9)
    points = float_array("points", points, 3)
    ci, pi, xy = _observations(observations, cameras.shape[0], points.shape[0])
    path = os.fspath(path)
    check_writable_dir(path)
    try:
        _core.write_bal(path, cameras, points, ci, pi, xy)
    except ValueError as e:
        raise OSError(str(e)) from None


def bundle_adjust(cameras: Any, points: Any, observations: Any,
                  camera_model: str = "bal", method: str = "asker",
                  loss: str = "smooth_truncated", tau: float = 1.0,
                  max_iterations: int = 100, num_threads: int = 1,
                  linear_solver: str = "SPARSE_SCHUR",
                  fix_intrinsics: bool = False, function_tolerance: float = 0.0,
                  gnc_levels: int = 5,
                  initial_weight_floor: Optional[float] = None,
                  preconditioner: Optional[str] = None,
                  step_linear_solver: str = "native",
                  final_irls_iterations: Optional[int] = None,
                  initial_lambda: Optional[float] = None,
                  relative_damping_floor: float = 1e-8,
                  verbose: bool = False,
                  callback: Optional[Callable[[dict], Any]] = None,
                  half_h: Optional[bool] = None) -> Bunch:
    """Robust bundle adjustment of a BAL-style scene with ASKER or a baseline.

    The problem, losses and solver set-up are those of the C++
    bundle_adjuster example (examples/ba_runner): one residual block per
    observation (the reprojection error in pixels, analytic Jacobians), the
    loss with threshold ``tau`` on each, points eliminated by the Schur
    complement.

    Parameters
    ----------
    cameras : array_like (n, 9)
        Angle-axis rotation, translation, f, k1, k2 per camera (BAL).
    points : array_like (p, 3)
    observations : (camera_index (k,), point_index (k,), xy (k, 2))
        Integer indices into cameras and points, and the observed pixels
        (relative to the image centre, BAL's convention).
    camera_model : {'bal', 'ssba'}
        'bal': BAL's distortion, f, k1, k2 optimised with the camera (unless
        fix_intrinsics). 'ssba': the ASKER reference code's model, f, k1, k2
        held fixed (only the 6 extrinsics are optimised).
    method : {'asker', 'asker_paper', 'asker_reference', 'irls', 'gnc', 'moo', 'mhq', 'ceres', 'drop_in'}
        'drop_in' is ceres_asker::Solve(ceres::Solver::Options, ...), the
        drop-in replacement of ceres::Solve (ASKER's graduation, then Ceres
        on Ψ). On Ctrl-C or a callback stop in its Ceres part the result is
        what Ceres leaves: the start of that part, the graduation's best
        iterate.
    loss : {'smooth_truncated', 'huber', 'cauchy', 'soft_l1', 'arctan', 'tukey', 'none'}
        Ceres' loss of that name with parameter tau (as ba_runner builds it).
    tau : float > 0
        The inlier threshold in pixels.
    max_iterations, num_threads, function_tolerance, gnc_levels
        As the bundle_adjuster flags of those names (function_tolerance 0:
        run every iteration).
    linear_solver : str
        A Ceres linear solver type (case-insensitive): 'SPARSE_SCHUR' (the
        default), 'DENSE_SCHUR', 'ITERATIVE_SCHUR', 'CGNR',
        'SPARSE_NORMAL_CHOLESKY', ... The points are eliminated first for
        the Schur solvers.
    preconditioner : str or None
        A Ceres preconditioner type for the iterative solvers:
        'ITERATIVE_SCHUR' takes 'IDENTITY', 'JACOBI', 'SCHUR_JACOBI',
        'CLUSTER_JACOBI', 'CLUSTER_TRIDIAGONAL'; 'CGNR' takes 'IDENTITY',
        'JACOBI'. None: 'JACOBI' for CGNR, else 'SCHUR_JACOBI' (ba_runner's
        default). Ignored by the direct solvers. Another combination is a
        ValueError (Ceres would abort the process on some).
    step_linear_solver : {'native', 'ceres'}
        What solves each step of ceres_asker's methods
        (Options::step_linear_solver): 'native', ceres_asker's own normal
        equations (falls back to 'ceres' where it does not apply; the
        summary's ``step_linear_solver_used`` says which ran), or 'ceres', a
        ceres::Solve of the linear model.
    initial_weight_floor : float in [0, 1) or None
        Options::initial_weight_floor (None: the library's default).
    final_irls_iterations : int >= 0 or None
        Options::final_irls_iterations, the closing IRLS iterations (None:
        the default, 10; 0 disables them).
    initial_lambda : float > 0 or None
        Options::initial_lambda, the first damping (None: the default).
    relative_damping_floor : float >= 0
        Options::relative_damping_floor (1e-8; 0: exactly lambda * I).
    verbose : bool
        Print one line per iteration (the C++ solver's, to stdout).
    half_h : bool or None
        Options::half_h_in_step, the reference code's ½h in the cooperative
        step (None: the default, True; False: the paper's h). An experiment
        switch (README, "Two formulations").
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
        ``cameras``, ``points``: the refined arrays (new arrays, the inputs
        are not modified); ``residual_norms`` (k,) ‖r_k‖ in pixels;
        ``weights`` (k,) the IRLS weight max(0, ρ'(‖r_k‖²)) of the loss;
        ``inliers`` (k,) bool, ‖r_k‖ < tau (for the smooth truncated
        kernel exactly weight > 0; one test for every loss, so masks
        compare); ``cost``, ``initial_cost`` (½ Σ ρ(‖r_k‖²));
        ``inlier_fraction``, ``initial_inlier_fraction``; ``time``;
        ``success``, ``message``, ``stopped_by_callback``; ``summary`` (a Summary: brief_report(),
        full_report(), trace).

    Raises
    ------
    ValueError
        Wrong shapes or dtypes, NaN or inf, indices out of range, unknown
        names, invalid options.
    KeyboardInterrupt
        On Ctrl-C: the solve stops after the current iteration; the
        exception's ``result`` holds the best iterate.
    """
    check_choice("camera_model", camera_model, CAMERA_MODELS)
    check_choice("method", method, BA_METHODS)
    check_choice("loss", loss, BA_LOSSES)
    tau = check_positive("tau", tau)
    max_iterations = check_positive_int("max_iterations", max_iterations)
    num_threads = check_positive_int("num_threads", num_threads)
    gnc_levels = check_positive_int("gnc_levels", gnc_levels)
    if not (function_tolerance >= 0):
        raise ValueError(f"`function_tolerance` must be >= 0; got {function_tolerance!r}.")
    if initial_weight_floor is not None and not (0 <= initial_weight_floor < 1):
        raise ValueError("`initial_weight_floor` must be None or in [0, 1); got "
                         f"{initial_weight_floor!r}.")
    check_choice("step_linear_solver", step_linear_solver, STEP_LINEAR_SOLVERS)
    if final_irls_iterations is not None:
        final_irls_iterations = check_nonnegative_int("final_irls_iterations",
                                                      final_irls_iterations)
    if initial_lambda is not None:
        initial_lambda = check_positive("initial_lambda", initial_lambda)
    if not (isinstance(relative_damping_floor, (int, float, np.floating))
            and 0 <= relative_damping_floor < np.inf):
        raise ValueError("`relative_damping_floor` must be a finite number >= 0; got "
                         f"{relative_damping_floor!r}.")
    cameras = float_array("cameras", cameras, 9)
    points = float_array("points", points, 3)
    ci, pi, xy = _observations(observations, cameras.shape[0], points.shape[0])
    raw = _core.bundle_adjust(
        cameras, points, ci, pi, xy, camera_model, method, loss, tau,
        max_iterations, num_threads, check_name("linear_solver", linear_solver),
        bool(fix_intrinsics), float(function_tolerance), gnc_levels,
        -1.0 if initial_weight_floor is None else float(initial_weight_floor),
        False, preconditioner=schur_preconditioner(preconditioner, linear_solver),
        step_linear_solver=step_linear_solver,
        final_irls_iterations=-1 if final_irls_iterations is None else final_irls_iterations,
        initial_lambda=-1.0 if initial_lambda is None else initial_lambda,
        relative_damping_floor=float(relative_damping_floor), progress=bool(verbose),
        callback=check_callback(callback),
        half_h=-1 if half_h is None else int(bool(half_h)))
    return _ba_result(raw)


def _ba_result(raw: dict) -> Bunch:
    summary = make_summary(raw["summary"])
    result = Bunch(cameras=raw["cameras"], points=raw["points"],
                   residual_norms=raw["residual_norms"], weights=raw["weights"],
                   inliers=raw["inliers"], cost=raw["cost"],
                   initial_cost=raw["initial_cost"],
                   inlier_fraction=raw["inlier_fraction"],
                   initial_inlier_fraction=raw["initial_inlier_fraction"],
                   time=raw["time"], success=bool(summary.get("usable")),
                   message=summary.get("message", ""), summary=summary)
    return finish(raw, result, "bundle_adjust")


def synthetic_bal_scene(num_cameras: int = 10, num_points: int = 500,
                        observation_probability: float = 0.6,
                        pixel_noise: float = 0.3, outlier_fraction: float = 0.3,
                        outlier_magnitude: float = 300.0,
                        min_outlier_offset: float = 20.0, focal: float = 500.0,
                        camera_rotation_perturbation: float = 0.02,
                        camera_translation_perturbation: float = 0.05,
                        point_perturbation: float = 0.1,
                        seed: int = 42) -> Tuple[Bunch, Bunch, np.ndarray]:
    """The generated scene of the C++ benchmarks (examples/bal/
    synthetic_scene.h): cameras on a ring looking at points in a cube,
    Gaussian pixel noise, a fraction of gross outliers, a perturbed start.

    Returns (start, truth, is_outlier): two problems as read_bal returns them
    (the same observations) and the (k,) mask of the gross outliers.
    """
    start, truth, is_outlier = _core.synthetic_bal_scene(
        check_positive_int("num_cameras", num_cameras),
        check_positive_int("num_points", num_points),
        float(observation_probability), float(pixel_noise),
        float(outlier_fraction), float(outlier_magnitude),
        float(min_outlier_offset), float(focal),
        float(camera_rotation_perturbation),
        float(camera_translation_perturbation), float(point_perturbation),
        int(seed))
    return _problem(start), _problem(truth), is_outlier
