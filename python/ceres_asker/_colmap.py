"""COLMAP sparse models with NumPy arrays: read_colmap, write_colmap,
colmap_bundle_adjust, synthetic_colmap_model, corrupt_colmap_model (over the
C++ examples/colmap readers, writers, generator and adjuster)."""

from __future__ import annotations

import errno
import os
from typing import Any, Callable, Optional, Tuple

import numpy as np

from . import _core
from ._types import (Bunch, check_callback, check_name, check_positive_int, finish,
                     make_summary, schur_preconditioner)

#: images.points2D_point3D_id of a 2-d point without a 3-d point (2^64 - 1,
#: what images.bin stores; images.txt writes -1).
INVALID_POINT3D_ID = (1 << 64) - 1

_FILES = ("cameras", "images", "points3D")


def _model(raw: dict) -> Bunch:
    return Bunch(cameras=Bunch(raw["cameras"]), images=Bunch(raw["images"]),
                 points=Bunch(raw["points"]), format=raw.get("format"))


def read_colmap(path: Any, format: Optional[str] = None) -> Bunch:
    """Reads the COLMAP sparse model in folder ``path``: cameras, images and
    points3D as .bin (preferred when all three exist, as COLMAP does) or .txt.

    Returns a Bunch with ``format`` and three Bunches of arrays (rows in file
    order, COLMAP's identifiers):

    - ``cameras``: camera_id (c,) uint32, model (list of COLMAP names),
      width, height (c,) uint64, params (list of float64 arrays);
    - ``images``: image_id (i,) uint32, qvec (i, 4) (qw, qx, qy, qz,
      world-to-camera), tvec (i, 3), camera_id (i,), name (list of str),
      points2D_xy (t, 2), points2D_point3D_id (t,) uint64
      (INVALID_POINT3D_ID: none), points2D_offsets (i + 1,): image k's 2-d
      points are rows offsets[k]:offsets[k + 1];
    - ``points``: point3D_id (p,) uint64, xyz (p, 3), rgb (p, 3) uint8,
      error (p,), track_image_id, track_point2D_idx (u,) uint32,
      track_offsets (p + 1,).

    Raises OSError if the folder or its files are missing, ValueError with
    "path:line: ..." (text) or "path: byte N: ..." (binary) for malformed or
    inconsistent content.
    """
    path = os.fspath(path)
    if not os.path.isdir(path):
        if not os.path.exists(path):
            raise FileNotFoundError(errno.ENOENT, os.strerror(errno.ENOENT), path)
        raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), path)
    exts = ("bin", "txt") if format is None else (format,)
    if format is not None and format not in ("txt", "bin"):
        raise ValueError(f"`format` must be None, 'txt' or 'bin'; got {format!r}.")
    if not any(all(os.path.isfile(os.path.join(path, f"{f}.{e}")) for f in _FILES)
               for e in exts):
        raise FileNotFoundError(
            errno.ENOENT, "no COLMAP model (cameras, images and points3D ."
            + " or .".join(exts) + ")", path)
    return _model(_core.read_colmap(path, format or ""))


def write_colmap(path: Any, model: Any, format: str = "txt",
                 overwrite: bool = False) -> None:
    """Writes ``model`` (read_colmap's Bunch, or a dict with its keys) into
    folder ``path`` (created if missing) as COLMAP's three files. Numbers
    are written so that read_colmap gives back the identical arrays.

    Raises ValueError for an inconsistent model (the C++ IndexModel check:
    unknown camera, a track naming a missing 2-d point, ...), FileExistsError
    if a model file exists and not overwrite, OSError if it cannot write.
    """
    path = os.fspath(path)
    if format not in ("txt", "bin"):
        raise ValueError(f"`format` must be 'txt' or 'bin'; got {format!r}.")
    raw = _raw(model)
    try:
        _core.write_colmap(path, raw, format, bool(overwrite))
    except ValueError as e:
        text = str(e)
        if "not overwriting" in text:
            raise FileExistsError(errno.EEXIST, text, path) from None
        if "cannot" in text and "inconsistent" not in text:
            raise OSError(text) from None
        raise


COLMAP_METHODS = ("asker", "irls", "gnc", "moo", "ceres", "ceres_trivial",
                  "ceres_soft_l1")


def _raw(model: Any) -> dict:
    try:
        return {k: dict(model[k]) for k in ("cameras", "images", "points")}
    except (KeyError, TypeError):
        raise ValueError("`model` must be read_colmap's Bunch (or a dict with "
                         "its keys cameras, images, points).") from None


def colmap_bundle_adjust(model: Any, method: str = "asker", tau: float = 8.0,
                         max_iterations: int = 100,
                         initial_scale: Optional[float] = None,
                         num_threads: int = 1, soft_l1_scale: float = 1.0,
                         refine_focal_length: bool = True,
                         refine_principal_point: bool = False,
                         refine_extra_params: bool = True,
                         refine_extrinsics: bool = True, fix_gauge: bool = True,
                         verbose: bool = False,
                         filter_outliers: bool = False,
                         callback: Optional[Callable[[dict], Any]] = None,
                         linear_solver: str = "SPARSE_SCHUR",
                         preconditioner: Optional[str] = None) -> Bunch:
    """Robust bundle adjustment of a COLMAP model, as the C++ colmap_adjuster
    runs it (examples/colmap/adjuster.h, RunAdjustment): one reprojection
    residual per observation with COLMAP's camera models, COLMAP's defaults
    for what is refined and its gauge (the first image's pose and the
    second's t_x held), points eliminated by the Schur complement.

    Parameters
    ----------
    model : read_colmap's Bunch (or a dict with its keys); not modified
    method : {'asker', 'irls', 'gnc', 'moo', 'ceres', 'ceres_trivial', 'ceres_soft_l1'}
        ceres_asker's methods with the smooth truncated kernel ('ceres':
        ceres::Solve with that kernel), or plain ceres::Solve as COLMAP runs
        it: 'ceres_trivial' (no loss, COLMAP's bundle_adjuster) or
        'ceres_soft_l1' (SoftLOneLoss(soft_l1_scale), COLMAP's mapper).
    tau : float > 0
        Threshold of the smooth truncated kernel, pixels (8: its convex part
        holds what COLMAP's 4 px filter kept; docs/COLMAP.md).
    max_iterations : int >= 0
    initial_scale : float >= 0 or None
        ASKER's s0 (None: the library's default, 5). A COLMAP model is
        already a good start, which s0 = 5 widens away (docs/COLMAP.md).
    num_threads : int >= 1
    soft_l1_scale : float > 0
        'ceres_soft_l1' only: COLMAP's loss_function_scale.
    refine_focal_length, refine_principal_point, refine_extra_params, refine_extrinsics : bool
        What is optimised (COLMAP's defaults; the flags of colmap_adjuster).
    fix_gauge : bool
        Hold COLMAP's gauge (see above); without it the problem has a
        7-dimensional null space.
    verbose : bool
        Print one line per iteration (the C++ solver's, to stdout).
    filter_outliers : bool
        As colmap_adjuster --filter_outliers: remove the flagged
        observations from the returned model (their 2-d points lose their
        3-d point) and then every point left with fewer than two
        (colmap::FilterObservations). The per-observation arrays stay those
        of the adjusted model before the removal.
    callback : callable ``callback(info: dict) -> bool`` or None
        Called at the start (iteration 0) and after every iteration with
        ``iteration`` and ``cost`` (and,
        from ceres_asker's methods, ``best_cost``, ``f``, ``h`` and
        ``step_kind``; from plain Ceres ``step_is_successful``). Returning
        True or raising StopIteration stops the solve with the best iterate
        (the result's ``stopped_by_callback`` is True); any other exception
        stops it and reaches the caller.
    linear_solver : str
        Ceres' linear solver of every method's steps, case-insensitive:
        'SPARSE_SCHUR' (the default, the points eliminated first, as for
        every Schur solver), 'DENSE_SCHUR', 'ITERATIVE_SCHUR',
        'SPARSE_NORMAL_CHOLESKY', 'CGNR', ...
    preconditioner : str or None
        For 'ITERATIVE_SCHUR' and 'CGNR' (None: SCHUR_JACOBI, or JACOBI for
        CGNR); a pair Ceres cannot run is a ValueError.

    Returns
    -------
    Bunch
        ``model``: the adjusted model, a new Bunch shaped as read_colmap
        returns it (write_colmap writes it); per observation, in
        colmap_adjuster's inlier_report.csv order (point by point, along
        each track): ``residual_norms`` ‖r_k‖ in pixels, ``weights`` the IRLS
        weight max(0, ρ'(‖r_k‖²)) of the method's loss (1 for
        'ceres_trivial'), ``outliers`` (bool, ‖r_k‖ ≥ tau: weight 0 under
        the smooth truncated kernel; one test for every method, so masks
        compare), ``inliers`` (its negation), ``observation_image_id``,
        ``observation_point2D_idx``, ``observation_point3D_id``; ``cost``,
        ``initial_cost`` (the method's own ½ Σ ρ(‖r_k‖²)), ``num_iterations``,
        ``termination`` ("CONVERGENCE: message"), ``time``, ``success``, ``stopped_by_callback``,
        ``message``, ``summary`` (brief_report(), full_report(), trace);
        ``num_observations_removed``, ``num_points_removed`` (0 unless
        filter_outliers).

    Raises
    ------
    ValueError
        An unknown method, tau ≤ 0, another invalid option (the C++
        ValidateAdjusterOptions message), or an inconsistent model (the C++
        IndexModel message: unknown camera, a track naming a missing 2-d
        point, ...).
    KeyboardInterrupt
        On Ctrl-C: the solve stops after the current iteration; the
        exception's ``result`` holds the last iterate (the best one for
        ceres_asker's methods).
    """
    if isinstance(max_iterations, bool) or not isinstance(max_iterations, (int, np.integer)) \
            or max_iterations < 0:
        raise ValueError(f"`max_iterations` must be an integer >= 0; got {max_iterations!r}.")
    if isinstance(num_threads, bool) or not isinstance(num_threads, (int, np.integer)):
        raise ValueError(f"`num_threads` must be a positive integer; got {num_threads!r}.")
    if initial_scale is not None:
        try:
            ok = bool(np.isfinite(float(initial_scale)) and float(initial_scale) >= 0)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ValueError(f"`initial_scale` must be None or a finite number >= 0; "
                             f"got {initial_scale!r}.")
    if not isinstance(method, str):
        raise ValueError(f"`method` must be one of {COLMAP_METHODS}; got {method!r}.")
    try:
        tau, soft_l1_scale = float(tau), float(soft_l1_scale)
    except (TypeError, ValueError):
        raise ValueError("`tau` and `soft_l1_scale` must be numbers; got "
                         f"{tau!r}, {soft_l1_scale!r}.") from None
    raw = _core.colmap_bundle_adjust(
        _raw(model), method, tau, soft_l1_scale, int(max_iterations),
        -1.0 if initial_scale is None else float(initial_scale), int(num_threads),
        bool(refine_focal_length), bool(refine_principal_point),
        bool(refine_extra_params), bool(refine_extrinsics), bool(fix_gauge),
        bool(verbose), False, filter_outliers=bool(filter_outliers),
        callback=check_callback(callback),
        linear_solver=check_name("linear_solver", linear_solver),
        preconditioner=schur_preconditioner(preconditioner, linear_solver))
    return _adjustment(raw)


def _adjustment(raw: dict) -> Bunch:
    summary = make_summary(raw["summary"])
    result = Bunch(model=_model(raw), residual_norms=raw["residual_norms"],
                   weights=raw["weights"], outliers=raw["outliers"],
                   inliers=~raw["outliers"],
                   observation_image_id=raw["observation_image_id"],
                   observation_point2D_idx=raw["observation_point2D_idx"],
                   observation_point3D_id=raw["observation_point3D_id"],
                   cost=raw["cost"], initial_cost=raw["initial_cost"],
                   num_iterations=raw["num_iterations"],
                   termination=raw["termination"], time=raw["time"],
                   num_observations_removed=raw["num_observations_removed"],
                   num_points_removed=raw["num_points_removed"],
                   success=bool(summary.get("usable")),
                   message=summary.get("message", ""), summary=summary)
    return finish(raw, result, "colmap_bundle_adjust")


def synthetic_colmap_model(num_points: int = 200, pixel_noise: float = 0.3,
                           seed: int = 7) -> Bunch:
    """The model the C++ tests generate (examples/colmap/synthetic_model.h):
    cameras of every supported COLMAP model on a ring around a point cloud,
    exact projections plus Gaussian noise (``pixel_noise`` px per
    coordinate), 2-d points without a 3-d point, irregular identifiers.
    Returned as read_colmap returns a model."""
    return _model(_core.synthetic_colmap_model(
        check_positive_int("num_points", num_points), float(pixel_noise), int(seed)))


def corrupt_colmap_model(model: Any, outlier_fraction: float = 0.3,
                         outlier_magnitude: float = 300.0,
                         min_outlier_offset: float = 20.0,
                         rotation_perturbation: float = 0.0,
                         translation_perturbation: float = 0.0,
                         point_perturbation: float = 0.0,
                         seed: int = 42) -> Tuple[Bunch, np.ndarray]:
    """colmap_adjuster's --inject_outliers / --perturb_* corruption
    (examples/colmap/corruption.h): that fraction of the observations moved
    by an offset in [-outlier_magnitude, outlier_magnitude]² px (at least
    min_outlier_offset long), and Gaussian noise on the rotations (radians),
    translations and points (fractions of the scene size), COLMAP's gauge
    left alone. Deterministic for a seed (the same as colmap_adjuster's
    --seed). Returns (corrupted model, is_outlier per observation in
    colmap_bundle_adjust's order); ``model`` is not modified."""
    corrupted, is_outlier = _core.corrupt_colmap_model(
        _raw(model), float(outlier_fraction), float(outlier_magnitude),
        float(min_outlier_offset), float(rotation_perturbation),
        float(translation_perturbation), float(point_perturbation), int(seed))
    return _model(corrupted), is_outlier
