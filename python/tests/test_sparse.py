"""least_squares on large sparse problems: a jac returning scipy.sparse, or
jac_sparsity, builds the problem from Ceres blocks; it must give the dense
path's result, call jac once per point and refuse entries off the pattern."""
import re

import numpy as np
import pytest
import scipy.sparse

from ceres_asker import least_squares


def chain_problem(n=200, seed=0):
    """x_i observed (30 % gross outliers) and x_{i+1} - x_i measured: a
    banded Jacobian, every column its own set of rows."""
    rng = np.random.default_rng(seed)
    y = np.cumsum(rng.normal(0, 1, n))
    obs = y + rng.normal(0, 0.05, n)
    obs[rng.random(n) < 0.3] += 5
    d = np.diff(y) + rng.normal(0, 0.05, n - 1)
    D = scipy.sparse.diags([-np.ones(n - 1), np.ones(n - 1)], [0, 1], shape=(n - 1, n))
    J = scipy.sparse.vstack([scipy.sparse.eye(n), D]).tocsr()
    return (lambda x: np.r_[x - obs, np.diff(x) - d]), J, obs.copy()


@pytest.mark.parametrize("method", ["asker", "irls", "gnc", "ceres"])
def test_sparse_jac_gives_the_dense_result(method):
    fun, J, x0 = chain_problem()
    kw = dict(loss="cauchy", f_scale=0.2, method=method)
    dense = least_squares(fun, x0, jac=lambda x: J.toarray(), **kw)
    sparse = least_squares(fun, x0, jac=lambda x: J, **kw)
    pattern = least_squares(fun, x0, jac_sparsity=J != 0, **kw)
    assert sparse.cost == pytest.approx(dense.cost, rel=1e-10)
    np.testing.assert_allclose(sparse.x, dense.x, atol=1e-9)
    assert sparse.nit == dense.nit and sparse.njev == dense.njev
    assert pattern.cost == pytest.approx(dense.cost, rel=1e-6)  # finite differences
    np.testing.assert_allclose(pattern.x, dense.x, atol=1e-5)
    assert "SPARSE_NORMAL_CHOLESKY" in sparse.full_report


def test_jac_is_called_once_per_point():
    fun, J, x0 = chain_problem(100)
    points = []

    def jac(x):
        points.append(x.copy())
        return J
    r = least_squares(fun, x0, jac=jac, loss="smooth_truncated", f_scale=0.3)
    assert r.njev == len(points) and r.njev <= r.nit + 2
    for a, b in zip(points, points[1:]):
        assert not np.array_equal(a, b)


def test_columns_with_the_same_rows_form_one_block():
    # residual k touches (a_k, b_k) of pair k only: 50 blocks of 2 columns
    rng = np.random.default_rng(1)
    target = rng.normal(size=(50, 2))
    fun = lambda x: (x.reshape(-1, 2) - target).sum(axis=1) + \
        0.1 * (x.reshape(-1, 2) ** 2).sum(axis=1)  # noqa: E731
    pattern = scipy.sparse.kron(scipy.sparse.eye(50), np.ones((1, 2)))
    r = least_squares(fun, np.zeros(100), jac_sparsity=pattern)
    blocks = re.search(r"Parameter blocks\s+(\d+)", r.full_report).group(1)
    assert blocks == "50"
    assert r.cost < 1e-12


def test_bounds_in_the_sparse_form():
    fun, J, x0 = chain_problem(60)
    lb = np.full(60, -np.inf)
    lb[10:20] = x0[10:20] - 0.01
    kw = dict(loss="soft_l1", f_scale=0.2, bounds=(lb, np.inf), method="irls")
    dense = least_squares(fun, x0, jac=lambda x: J.toarray(), **kw)
    sparse = least_squares(fun, x0, jac=lambda x: J, **kw)
    assert np.all(sparse.x >= lb)
    np.testing.assert_allclose(sparse.x, dense.x, atol=1e-7)


def test_entries_off_the_pattern_are_refused():
    fun, J, x0 = chain_problem(30)
    off = J.tolil()
    off[0, 29] = 1.0
    with pytest.raises(ValueError, match="outside `jac_sparsity`"):
        least_squares(fun, x0, jac=lambda x: off.tocsr(), jac_sparsity=J != 0)
    with pytest.raises(ValueError, match=r"jac_sparsity.*shape"):
        least_squares(fun, x0, jac_sparsity=J[:, :5])
    with pytest.raises(ValueError, match="`jac` must be"):
        least_squares(fun, x0, jac="4-point", jac_sparsity=J)


def nonlinear_chain(n=40, seed=2):
    """A banded, nonlinear residual that also takes complex x ('cs')."""
    rng = np.random.default_rng(seed)
    obs = rng.normal(0, 1, n)
    d = rng.normal(0, 0.5, n - 1)
    fun = lambda x: np.r_[x + 0.1 * x ** 2 - obs, np.sin(np.diff(x)) - d]  # noqa: E731
    D = scipy.sparse.diags([-np.ones(n - 1), np.ones(n - 1)], [0, 1], shape=(n - 1, n))
    return fun, scipy.sparse.vstack([scipy.sparse.eye(n), D]).tocsr(), obs.copy()


@pytest.mark.parametrize("scheme", ["2-point", "3-point", "cs"])
def test_grouped_differences_equal_the_column_by_column_ones(scheme):
    # The pattern's groups (here 2 calls of fun, or 4 for '3-point') give
    # the dense scheme's values, bounds included: x_0 sits on its upper bound
    # (the forward step flips) and x_1 within a step of its lower one (the
    # 3-point step is one-sided there).
    from ceres_asker._least_squares import _Sparsity, _finite_difference_jacobian
    fun, J, x = nonlinear_chain()
    lb, ub = np.full(x.size, -np.inf), np.full(x.size, np.inf)
    ub[0] = x[0]
    lb[1] = x[1] - 1e-7
    pattern = _Sparsity(J != 0, *J.shape)
    calls = []

    def counted(z):
        calls.append(1)
        return fun(z)
    f0 = fun(x)
    grouped = pattern.finite_differences(counted, scheme, lb, ub, None)(x, f0)
    dense = _finite_difference_jacobian(fun, scheme, lb, ub, None)(x, f0)
    np.testing.assert_allclose(grouped, pattern.values(dense), rtol=1e-12, atol=1e-12)
    assert len(calls) == (4 if scheme == "3-point" else 2)
    # and against the analytic Jacobian, to each scheme's accuracy
    exact = pattern.values(scipy.sparse.vstack([
        scipy.sparse.diags(1 + 0.2 * x),
        scipy.sparse.diags(np.cos(np.diff(x))) @ (J[x.size:])]).tocsr())
    tol = {"2-point": 1e-6, "3-point": 1e-9, "cs": 1e-14}[scheme]
    np.testing.assert_allclose(grouped, exact, atol=tol)


@pytest.mark.parametrize("scheme", ["3-point", "cs"])
def test_jac_sparsity_with_each_scheme_gives_the_analytic_result(scheme):
    fun, J, x0 = nonlinear_chain()
    kw = dict(loss="cauchy", f_scale=0.2, method="irls")
    n = x0.size
    analytic = least_squares(fun, x0, jac=lambda x: scipy.sparse.vstack([
        scipy.sparse.diags(1 + 0.2 * x),
        scipy.sparse.diags(np.cos(np.diff(x))) @ J[n:]]).tocsr(), **kw)
    pattern = least_squares(fun, x0, jac=scheme, jac_sparsity=J != 0, **kw)
    np.testing.assert_allclose(pattern.x, analytic.x, atol=1e-7)
    assert pattern.cost == pytest.approx(analytic.cost, rel=1e-10)
