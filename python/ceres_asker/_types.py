"""Result containers and argument checks shared by the problem families."""

from __future__ import annotations

import errno
import os
from typing import Any, Optional, Sequence

import numpy as np


class Bunch(dict):
    """A dict whose keys are also attributes (like SciPy's OptimizeResult)."""

    def __getattr__(self, name: str) -> Any:
        try:
            return self[name]
        except KeyError as e:
            raise AttributeError(name) from e

    __setattr__ = dict.__setitem__  # type: ignore[assignment]
    __delattr__ = dict.__delitem__  # type: ignore[assignment]

    def __dir__(self):
        return list(self.keys())

    def __repr__(self) -> str:
        def short(v: Any) -> str:
            if isinstance(v, np.ndarray):
                return f"array(shape={v.shape}, dtype={v.dtype})"
            if isinstance(v, (dict, list, tuple)):
                return f"{type(v).__name__}({len(v)})"
            return repr(v)
        return f"{type(self).__name__}(" + ", ".join(
            f"{k}={short(v)}" for k, v in self.items()) + ")"


class Summary(Bunch):
    """What the solver reports: ``brief_report()`` (one line) and
    ``full_report()`` (the table) of the C++ Summary, and its fields:
    method, termination, message, usable, initial_cost, final_cost,
    num_iterations, time, and ``trace`` (per-iteration arrays: iteration,
    cost, best_cost, f, h, lambda, time, step_kind)."""

    def brief_report(self) -> str:  # type: ignore[override]
        return dict.get(self, "brief_report", "")

    def full_report(self) -> str:  # type: ignore[override]
        return dict.get(self, "full_report", "")

    def __repr__(self) -> str:
        return f"Summary({self.brief_report()!r})"


def make_summary(raw: dict) -> Summary:
    s = Summary(raw)
    if "trace" in raw:
        trace = Bunch(raw["trace"])
        trace["step_kind"] = np.asarray(trace["step_kind"], dtype=object)
        s["trace"] = trace
    return s


def finish(raw: dict, result: Bunch, what: str) -> Bunch:
    """The problem families' common ending: ``stopped_by_callback`` into the
    result, and on Ctrl-C during the solve a KeyboardInterrupt with the best
    iterate in its ``result`` attribute, as least_squares does."""
    result["stopped_by_callback"] = raw["stopped_by_callback"]
    if raw.get("interrupted"):
        summary = result.get("summary")
        nit = summary.get("num_iterations", 0) if summary else 0
        error = KeyboardInterrupt(
            f"ceres_asker.{what} interrupted after {nit} iterations; the best "
            "iterate is in this exception's `result`.")
        error.result = result  # type: ignore[attr-defined]
        raise error
    return result


def check_callback(callback: Any) -> Any:
    """None or a callable (the problem families' ``callback=``)."""
    if callback is not None and not callable(callback):
        raise ValueError(f"`callback` must be None or callable; got {callback!r}.")
    return callback


def check_choice(name: str, value: Any, choices: Sequence[str]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"`{name}` must be one of {tuple(choices)}; got {value!r}.")
    return value


def check_positive_int(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"`{name}` must be a positive integer; got {value!r}.")
    return int(value)


def check_nonnegative_int(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValueError(f"`{name}` must be an integer >= 0; got {value!r}.")
    return int(value)


#: Options::step_linear_solver's names.
STEP_LINEAR_SOLVERS = ("native", "ceres")


def check_name(name: str, value: Any) -> str:
    """A Ceres enum name (linear solver, preconditioner), case-insensitive;
    the C++ side says whether Ceres knows it."""
    if not isinstance(value, str):
        raise ValueError(f"`{name}` must be a string; got {value!r}.")
    return value.upper()


def schur_preconditioner(preconditioner: Any, linear_solver: Any) -> str:
    """The preconditioner of a bundle adjustment: the one given, else
    SCHUR_JACOBI (Ceres' default), or JACOBI for CGNR, which takes no Schur
    preconditioner."""
    if preconditioner is not None:
        return check_name("preconditioner", preconditioner)
    cgnr = isinstance(linear_solver, str) and linear_solver.upper() == "CGNR"
    return "JACOBI" if cgnr else "SCHUR_JACOBI"


def check_positive(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"`{name}` must be a positive number; got {value!r}.") from None
    if not (v > 0 and np.isfinite(v)):
        raise ValueError(f"`{name}` must be positive and finite; got {value!r}.")
    return v


def float_array(name: str, a: Any, columns: Optional[int] = None,
                rows: Optional[int] = None) -> np.ndarray:
    """a as a C-contiguous float64 array of shape (rows, columns) (columns
    None: 1-D), real and finite. No copy if it already is one."""
    if np.iscomplexobj(a):
        raise ValueError(f"`{name}` must be real.")
    try:
        arr = np.ascontiguousarray(a, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"`{name}` must be an array of numbers: {e}") from None
    ndim = 1 if columns is None else 2
    shape_ok = arr.ndim == ndim and (columns is None or arr.shape[1] == columns) \
        and (rows is None or arr.shape[0] == rows)
    if not shape_ok:
        want = ("k" if rows is None else str(rows)) + \
            ("" if columns is None else f", {columns}")
        raise ValueError(f"`{name}` must have shape ({want}); its shape is {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        where = bad[0] if len(bad) == 1 else bad
        raise ValueError(f"`{name}` must be finite; {name}[{where}] = {arr[bad]}.")
    return arr


def index_array(name: str, a: Any, bound: int, size: Optional[int] = None) -> np.ndarray:
    """a as a 1-D int32 array of integers in [0, bound)."""
    arr = np.asarray(a)
    if arr.dtype == bool or not np.issubdtype(arr.dtype, np.integer):
        raise ValueError(f"`{name}` must be an array of integers; its dtype is {arr.dtype}.")
    if arr.ndim != 1 or (size is not None and arr.size != size):
        want = "k" if size is None else str(size)
        raise ValueError(f"`{name}` must have shape ({want},); its shape is {arr.shape}.")
    if arr.size and (arr.min() < 0 or arr.max() >= bound):
        bad = int(np.flatnonzero((arr < 0) | (arr >= bound))[0])
        raise ValueError(f"`{name}` must be in [0, {bound}); {name}[{bad}] = {arr[bad]}.")
    return np.ascontiguousarray(arr, dtype=np.int32)


def check_readable_file(path: Any) -> str:
    """OSError (FileNotFoundError, IsADirectoryError, PermissionError) for a
    path the readers could not open; their own errors are ValueErrors."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(errno.ENOENT, os.strerror(errno.ENOENT), path)
    if os.path.isdir(path):
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), path)
    if not os.access(path, os.R_OK):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), path)
    return path


def check_writable_dir(path: str) -> None:
    parent = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(parent):
        raise FileNotFoundError(errno.ENOENT, "the folder does not exist", parent)
