"""SciPy's remaining least_squares arguments: max_nfev (a limit on the calls
of fun), x_scale (the problem solved in x / x_scale), and tr_solver,
tr_options, workers (accepted where they change nothing, refused with a
message where they would)."""
import numpy as np
import pytest

import ceres_asker
from robust_problems import line_problem


def counted(fun):
    calls = [0]

    def f(x):
        calls[0] += 1
        return fun(x)
    return f, calls


@pytest.mark.parametrize("method,max_nfev", [
    ("asker", 1), ("asker", 2), ("asker", 4), ("asker", 12),
    ("irls", 1), ("irls", 2), ("irls", 4), ("ceres", 1), ("ceres", 2), ("ceres", 4)])
def test_max_nfev_bounds_the_calls_of_fun(method, max_nfev):
    fun, jac, start, _ = line_problem(1, 0.3, n=200)
    full = ceres_asker.least_squares(fun, start, jac=jac, loss="smooth_truncated",
                                     method=method)
    assert full.nfev > max_nfev  # the limit is below what the solve takes
    f, calls = counted(fun)
    r = ceres_asker.least_squares(f, start, jac=jac, loss="smooth_truncated",
                                  method=method, max_nfev=max_nfev)
    assert calls[0] <= max_nfev
    assert r.nfev == calls[0]
    assert r.status == 0 and not r.success
    assert "max_nfev" in r.message
    if max_nfev == 1:
        np.testing.assert_array_equal(r.x, start)  # no iteration was taken
    # The best iterate: its cost is the least the trace saw.
    assert r.cost == pytest.approx(np.min(r.trace.best_cost), rel=1e-12)
    assert r.cost <= r.initial_cost


@pytest.mark.parametrize("method", ["moo", "mhq", "gnc"])
def test_max_nfev_holds_where_an_iteration_evaluates_twice(method):
    # LM-MOO and M-HQ take a second evaluation in some iterations: the
    # wrapper refuses the call that would exceed the limit. The residuals
    # of the best iterate may then have left the 4-point cache, and one
    # more call returns them (counted in nfev).
    fun, jac, start, _ = line_problem(1, 0.3, n=200)
    extra = 0
    for max_nfev in range(1, 12):
        f, calls = counted(fun)
        r = ceres_asker.least_squares(f, start, jac=jac, loss="smooth_truncated",
                                      method=method, max_nfev=max_nfev)
        assert calls[0] <= max_nfev + 1 and r.nfev == calls[0], max_nfev
        extra += calls[0] > max_nfev
        assert r.status in (0, 1, 2, 3), (max_nfev, r.status, r.message)
        assert np.isfinite(r.cost) and r.fun is not None
        assert r.cost == pytest.approx(np.min(r.trace.best_cost), rel=1e-12)
        np.testing.assert_allclose(r.fun, fun(r.x), rtol=0, atol=0)
    assert extra <= 6, extra  # the exception, not the rule (measured: 7 of 29 limits for moo)


def test_max_nfev_above_the_need_changes_nothing():
    fun, jac, start, _ = line_problem(1, 0.3, n=200)
    full = ceres_asker.least_squares(fun, start, jac=jac, loss="smooth_truncated")
    r = ceres_asker.least_squares(fun, start, jac=jac, loss="smooth_truncated",
                                  max_nfev=full.nfev + 5)
    np.testing.assert_array_equal(r.x, full.x)
    assert (r.status, r.nfev, r.message) == (full.status, full.nfev, full.message)


def test_max_nfev_with_finite_differences_counts_only_the_residual_calls():
    fun, _, start, _ = line_problem(1, 0.3, n=200)
    f, calls = counted(fun)
    r = ceres_asker.least_squares(f, start, loss="smooth_truncated", max_nfev=6)
    assert r.status == 0
    assert r.nfev <= 6
    assert calls[0] > r.nfev  # the '2-point' differences call fun too


def test_max_nfev_and_the_users_callback_both_stop():
    fun, jac, start, _ = line_problem(1, 0.3, n=200)
    r = ceres_asker.least_squares(fun, start, jac=jac, loss="smooth_truncated",
                                  max_nfev=50, callback=lambda info: info["iteration"] >= 3)
    assert r.status == -2 and r.nit == 3  # the callback first


# The line problem in u is well scaled; f(x) = fun(x / S) is the same
# problem in x = S u.
S = np.array([1e3, 1e-2])


@pytest.mark.parametrize("method", ["asker", "irls"])
def test_x_scale_solves_the_problem_in_the_scaled_variables(method):
    fun, jac, start, truth = line_problem(2, 0.45, n=300)
    in_u = ceres_asker.least_squares(fun, start, jac=jac, loss="smooth_truncated",
                                     method=method)

    def f(x):
        return fun(x / S)

    def fjac(x):
        return jac(x / S) / S
    # Badly scaled in x: λ·I damps the two coordinates 1e10 apart.
    plain = ceres_asker.least_squares(f, start * S, jac=fjac, loss="smooth_truncated",
                                      method=method)
    scaled = ceres_asker.least_squares(f, start * S, jac=fjac, loss="smooth_truncated",
                                       method=method, x_scale=S)
    # With x_scale the iterates are those of the well-scaled problem.
    np.testing.assert_allclose(scaled.x / S, in_u.x, rtol=1e-9)
    assert scaled.nit == in_u.nit
    np.testing.assert_allclose(scaled.trace.cost, in_u.trace.cost, rtol=1e-9)
    assert not np.allclose(plain.x / S, in_u.x, rtol=1e-6)


@pytest.mark.parametrize("method", ["asker", "irls"])
@pytest.mark.parametrize("sparse", [False, True])
def test_x_scale_jac_makes_the_iterates_independent_of_the_units(method, sparse):
    # SciPy's iterative scaling: the badly scaled problem in x = S u runs
    # as the well-scaled one in u, without the caller knowing S.
    fun, jac, start, truth = line_problem(2, 0.45, n=300)
    kw = {"jac_sparsity": np.ones((300, 2))} if sparse else {}
    in_u = ceres_asker.least_squares(fun, start, jac=jac, loss="smooth_truncated",
                                     method=method, x_scale="jac", **kw)

    def f(x):
        return fun(x / S)

    def fjac(x):
        return jac(x / S) / S
    in_x = ceres_asker.least_squares(f, start * S, jac=fjac, loss="smooth_truncated",
                                     method=method, x_scale="jac", **kw)
    assert in_u.success
    assert in_x.nit == in_u.nit
    np.testing.assert_allclose(in_x.x / S, in_u.x, rtol=1e-7)
    np.testing.assert_allclose(in_x.trace.cost, in_u.trace.cost, rtol=1e-9)
    assert "lambda diag(max column norms^2)" in in_x.full_report
    # Without it the two runs differ (what this test would see if 'jac'
    # were ignored).
    plain = ceres_asker.least_squares(f, start * S, jac=fjac, loss="smooth_truncated",
                                      method=method, **kw)
    assert not np.allclose(plain.trace.cost[:5], in_u.trace.cost[:5], rtol=1e-6)
    if method == "asker":
        np.testing.assert_allclose(in_u.x, truth, atol=0.05)


def test_x_scale_jac_with_finite_differences_and_plain_ceres():
    fun, jac, start, truth = line_problem(2, 0.45, n=300)

    def f(x):
        return fun(x / S)
    r = ceres_asker.least_squares(f, start * S, loss="smooth_truncated", x_scale="jac")
    assert r.success
    np.testing.assert_allclose(r.x / S, truth, atol=0.05)
    # Ceres' own Levenberg–Marquardt: accepted, its damping is diag(JᵀJ).
    c = ceres_asker.least_squares(f, start * S, loss="cauchy", method="ceres",
                                  x_scale="jac")
    assert c.status >= 0


def test_x_scale_with_finite_differences_bounds_and_sparsity():
    fun, jac, start, _ = line_problem(2, 0.45, n=300)

    def f(x):
        return fun(x / S)
    lb, ub = np.array([-np.inf, 0.0]), np.array([np.inf, 120.0])
    for kw in ({}, {"jac_sparsity": np.ones((300, 2))}):
        r = ceres_asker.least_squares(f, start * S, loss="smooth_truncated",
                                      x_scale=S, bounds=(lb, ub), **kw)
        assert r.success
        assert np.all(r.x >= lb) and np.all(r.x <= ub)
        # The same basin as the well-scaled problem (truth 2, 1): x = S u.
        np.testing.assert_allclose(r.x / S, [2.0, 1.0], atol=0.05)


def test_x_scale_one_is_no_scaling():
    fun, jac, start, _ = line_problem(2, 0.45, n=300)
    ref = ceres_asker.least_squares(fun, start, jac=jac, loss="smooth_truncated")
    for one in (1.0, [1.0, 1.0]):
        r = ceres_asker.least_squares(fun, start, jac=jac, loss="smooth_truncated",
                                      x_scale=one)
        np.testing.assert_array_equal(r.x, ref.x)


@pytest.mark.parametrize("kw,message", [
    (dict(x_scale="max"), "x_scale.*'jac'"),
    (dict(options={"damping_scaling": "more"}), "damping_scaling.*identity"),
    (dict(x_scale=[1.0, -1.0]), "x_scale.*positive"),
    (dict(x_scale=[1.0, 2.0, 3.0]), r"x_scale.*shape \(2,\)"),
    (dict(x_scale=[1.0, np.inf]), "x_scale.*finite"),
    (dict(max_nfev=0), "max_nfev.*positive integer"),
    (dict(max_nfev=2.5), "max_nfev.*positive integer"),
    (dict(tr_solver="cg"), "tr_solver"),
    (dict(tr_solver="lsmr", tr_options={"damp": 1.0}), r"tr_options\['damp'\] = 1.0"),
    (dict(tr_solver="lsmr", tr_options={"regularize": False}), "regularize.*changes"),
    (dict(workers=0), "workers.*-1 or >= 1"),
    (dict(workers=-2), "workers.*-1 or >= 1"),
    (dict(workers="all"), "workers.*map-like callable"),
    (dict(workers=True), "workers"),
])
def test_scipy_arguments_we_cannot_honour_are_refused(kw, message):
    fun, jac, start, _ = line_problem(0, 0.3, n=50)
    with pytest.raises(ValueError, match=message):
        ceres_asker.least_squares(fun, start, jac=jac, **kw)


def test_tr_solver_and_empty_tr_options_are_accepted_and_change_nothing():
    fun, jac, start, _ = line_problem(0, 0.3, n=50)
    ref = ceres_asker.least_squares(fun, start, jac=jac, loss="soft_l1")
    for kw in (dict(tr_solver="exact"), dict(tr_solver="lsmr", tr_options={}),
               dict(workers=None),
               # SciPy ignores tr_options with 'exact' (the default with a
               # dense Jacobian), whatever they are.
               dict(tr_options={"damp": 1.0, "anything": 3}),
               dict(tr_solver="exact", tr_options={"regularize": False}),
               # lsmr's own stopping rules, start and printing, and SciPy's
               # defaults: only how exactly SciPy solves each step.
               dict(tr_solver="lsmr", tr_options={"atol": 1e-4, "btol": 1e-4,
                                                  "conlim": 1e6, "maxiter": 3,
                                                  "show": False, "x0": np.ones(2),
                                                  "regularize": True, "damp": 0.0})):
        r = ceres_asker.least_squares(fun, start, jac=jac, loss="soft_l1", **kw)
        np.testing.assert_array_equal(r.x, ref.x)


def test_tr_options_lsmr_does_not_take_are_a_type_error_as_in_scipy():
    fun, jac, start, _ = line_problem(0, 0.3, n=50)
    with pytest.raises(TypeError, match="unexpected keyword argument 'tol'"):
        ceres_asker.least_squares(fun, start, jac=jac, tr_solver="lsmr",
                                  tr_options={"tol": 1e-3})
    # The default is 'lsmr' where the Jacobian at x0 is sparse, as SciPy's
    # is: finite differences over jac_sparsity; and 'exact' for a callable
    # jac that returns a dense array, jac_sparsity or not (SciPy uses that
    # only for finite differences), so tr_options are ignored then.
    pattern = np.ones((50, 2))
    with pytest.raises(ValueError, match="damp"):
        ceres_asker.least_squares(fun, start, jac_sparsity=pattern,
                                  tr_options={"damp": 0.5})
    ref = ceres_asker.least_squares(fun, start, jac=jac, jac_sparsity=pattern)
    r = ceres_asker.least_squares(fun, start, jac=jac, jac_sparsity=pattern,
                                  tr_options={"damp": 0.5, "anything": 1})
    np.testing.assert_array_equal(r.x, ref.x)
    # SciPy's lsmr takes regularize as a truth value.
    ceres_asker.least_squares(fun, start, jac=jac, tr_solver="lsmr",
                              tr_options={"regularize": np.True_})
    # And SciPy does the same with these, and ignores any with 'exact'.
    import scipy.optimize
    scipy.optimize.least_squares(fun, start, jac=jac,
                                 tr_options={"damp": 1.0, "anything": 3})
    scipy.optimize.least_squares(fun, start, jac=jac, jac_sparsity=pattern,
                                 tr_options={"damp": 0.5, "anything": 1})
    scipy.optimize.least_squares(fun, start, jac=jac, tr_solver="lsmr",
                                 tr_options={"regularize": np.True_})
    # (There SciPy's lsmr takes damp, which changes its step; ceres_asker
    # refuses it, above, and the unknown name is SciPy's TypeError.)
    with pytest.raises(TypeError, match="unexpected keyword argument 'anything'"):
        scipy.optimize.least_squares(fun, start, jac_sparsity=pattern,
                                     tr_options={"damp": 0.5, "anything": 1})
    with pytest.raises(TypeError, match="unexpected keyword argument 'tol'"):
        scipy.optimize.least_squares(fun, start, jac=jac, tr_solver="lsmr",
                                     tr_options={"tol": 1e-3})
