"""least_squares' `workers` (SciPy's): the finite differences' points
evaluated by a map-like callable or a process pool, to the same bits as
serially."""
import concurrent.futures
import os

import numpy as np
import pytest

import ceres_asker
from robust_problems import line_problem


def _exp_residuals(x, t, y):
    """Module level, so that a process pool can pickle it."""
    return x[0] * np.exp(-x[1] * t) + x[2] - y


def _exp_data(seed=0, m=200, outliers=0.3):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 4.0, m)
    y = 2.0 * np.exp(-1.3 * t) + 0.5 + rng.normal(0.0, 0.01, m)
    bad = rng.permutation(m)[: int(outliers * m)]
    y[bad] += rng.uniform(-3.0, 3.0, bad.size)
    return t, y


class CountingMap:
    """A map-like callable that records how many points it was given."""

    def __init__(self):
        self.calls = []

    def __call__(self, fun, points):
        points = list(points)
        self.calls.append(len(points))
        return [fun(p) for p in points]


@pytest.mark.parametrize("scheme", ["2-point", "3-point", "cs"])
def test_a_map_like_gives_the_serial_bits_and_one_call_per_jacobian(scheme):
    t, y = _exp_data()
    x0 = np.array([1.0, 1.0, 0.0])
    kw = dict(jac=scheme, args=(t, y), loss="smooth_truncated", f_scale=0.1,
              bounds=([0.0, 0.0, -1.0], [10.0, 10.0, 1.0]))
    serial = ceres_asker.least_squares(_exp_residuals, x0, **kw)
    counting = CountingMap()
    mapped = ceres_asker.least_squares(_exp_residuals, x0, workers=counting, **kw)
    np.testing.assert_array_equal(mapped.x, serial.x)
    assert mapped.cost == serial.cost and mapped.nit == serial.nit
    # One call per Jacobian, with every perturbed point of it.
    assert len(counting.calls) == mapped.njev
    assert set(counting.calls) == {3 if scheme != "3-point" else 6}
    np.testing.assert_allclose(serial.x, [2.0, 1.3, 0.5], atol=0.05)


def test_a_map_like_serves_the_sparse_finite_differences_too():
    fun, _, start, _ = line_problem(1, 0.45, n=300)
    pattern = np.ones((300, 2))
    serial = ceres_asker.least_squares(fun, start, jac_sparsity=pattern,
                                       loss="smooth_truncated")
    counting = CountingMap()
    mapped = ceres_asker.least_squares(fun, start, jac_sparsity=pattern,
                                       loss="smooth_truncated", workers=counting)
    np.testing.assert_array_equal(mapped.x, serial.x)
    # A dense pattern is two groups of one column: two points per Jacobian.
    assert counting.calls and set(counting.calls) == {2}


def test_threads_and_processes_give_the_serial_bits():
    t, y = _exp_data(seed=3)
    x0 = np.array([1.0, 1.0, 0.0])
    kw = dict(args=(t, y), loss="smooth_truncated", f_scale=0.1)
    serial = ceres_asker.least_squares(_exp_residuals, x0, **kw)
    with concurrent.futures.ThreadPoolExecutor(2) as executor:
        threaded = ceres_asker.least_squares(_exp_residuals, x0, workers=executor.map, **kw)
    np.testing.assert_array_equal(threaded.x, serial.x)
    if not hasattr(os, "fork"):
        pytest.skip("no fork: a process pool would re-import this test module")
    pooled = ceres_asker.least_squares(_exp_residuals, x0, workers=2, **kw)
    np.testing.assert_array_equal(pooled.x, serial.x)
    assert pooled.nit == serial.nit


def test_workers_is_not_called_with_an_analytic_jacobian():
    fun, jac, start, _ = line_problem(0, 0.3, n=100)
    counting = CountingMap()
    ceres_asker.least_squares(fun, start, jac=jac, workers=counting)
    assert counting.calls == []


def test_a_map_that_drops_points_is_an_error():
    def short_map(fun, points):
        return [fun(p) for p in list(points)[:-1]]
    t, y = _exp_data()
    with pytest.raises(ValueError, match="returned 2 values for 3 points"):
        ceres_asker.least_squares(_exp_residuals, np.array([1.0, 1.0, 0.0]),
                                  args=(t, y), workers=short_map)


def test_an_error_in_a_worker_reaches_the_caller():
    def failing(x, t, y):
        if x[0] != 1.0:  # the perturbed points of the first Jacobian
            raise RuntimeError("worker failed")
        return _exp_residuals(x, t, y)
    t, y = _exp_data()
    with concurrent.futures.ThreadPoolExecutor(2) as executor:
        with pytest.raises(RuntimeError, match="worker failed"):
            ceres_asker.least_squares(failing, np.array([1.0, 1.0, 0.0]), args=(t, y),
                                      workers=executor.map)
