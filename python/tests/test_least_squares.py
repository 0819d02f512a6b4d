"""least_squares against scipy.optimize.least_squares on easy problems, and
SciPy-compatible argument handling and errors."""
import numpy as np
import pytest
import scipy.optimize
import scipy.sparse

import ceres_asker
from ceres_asker import least_squares

ROBUST_LOSSES = ("soft_l1", "huber", "cauchy", "arctan")


def rosenbrock(x):
    return np.array([10 * (x[1] - x[0] ** 2), 1 - x[0]])


def rosenbrock_jac(x):
    return np.array([[-20 * x[0], 10], [-1, 0]])


def exponential_problem():
    """y = 3 exp(-0.7 t) + 0.5 with small noise: one minimum for every loss."""
    rng = np.random.default_rng(0)
    t = np.linspace(0, 5, 40)
    y = 3 * np.exp(-0.7 * t) + 0.5 + rng.normal(0, 0.02, t.size)

    def fun(p):
        return p[0] * np.exp(-p[1] * t) + p[2] - y

    def jac(p):
        e = np.exp(-p[1] * t)
        return np.c_[e, -p[0] * t * e, np.ones_like(t)]

    return fun, jac, np.array([1.0, 0.2, 0.0])


@pytest.mark.parametrize("method", ceres_asker.METHODS)
def test_every_method_solves_rosenbrock(method):
    r = least_squares(rosenbrock, [-1.2, 1.0], jac=rosenbrock_jac, method=method,
                      ftol=1e-12, gtol=1e-14, xtol=1e-14)
    np.testing.assert_allclose(r.x, [1.0, 1.0], atol=1e-6)
    assert r.cost < 1e-12
    assert r.usable


@pytest.mark.parametrize("loss", ("linear",) + ROBUST_LOSSES)
@pytest.mark.parametrize("method", ("asker", "ceres", "irls"))
def test_same_minimum_and_cost_as_scipy(loss, method):
    fun, jac, x0 = exponential_problem()
    ref = scipy.optimize.least_squares(fun, x0, jac=jac, loss=loss, f_scale=0.05,
                                       ftol=1e-14, xtol=1e-14, gtol=1e-14)
    r = least_squares(fun, x0, jac=jac, loss=loss, f_scale=0.05, method=method,
                      ftol=1e-14, xtol=1e-14, gtol=1e-14, max_iterations=200)
    np.testing.assert_allclose(r.x, ref.x, rtol=1e-5, atol=1e-7)
    assert r.cost == pytest.approx(ref.cost, rel=1e-8)
    np.testing.assert_allclose(r.fun, fun(r.x), rtol=0, atol=1e-15)


SCIPY_RHO = {  # scipy.optimize.least_squares' documentation
    "linear": lambda z: z,
    "soft_l1": lambda z: 2 * (np.sqrt(1 + z) - 1),
    "huber": lambda z: np.where(z <= 1, z, 2 * np.sqrt(z) - 1),
    "cauchy": np.log1p,
    "arctan": np.arctan,
}


@pytest.mark.parametrize("loss", ("linear",) + ROBUST_LOSSES)
@pytest.mark.parametrize("f_scale", (0.1, 2.0))
def test_cost_is_scipys_definition_with_f_scale(loss, f_scale):
    fun, _, x0 = exponential_problem()
    ref = scipy.optimize.least_squares(fun, x0, loss=loss, f_scale=f_scale)
    # Our cost at SciPy's solution (the start, before any step) is SciPy's.
    r = least_squares(fun, ref.x, loss=loss, f_scale=f_scale, max_iterations=1)
    assert r.initial_cost == pytest.approx(ref.cost, rel=1e-12)
    z = (fun(ref.x) / f_scale) ** 2
    assert r.initial_cost == pytest.approx(
        0.5 * f_scale ** 2 * np.sum(SCIPY_RHO[loss](z)), rel=1e-12)


def test_smooth_truncated_cost_and_weights():
    fun, _, x0 = exponential_problem()
    tau = 0.3
    r = least_squares(fun, x0, loss="smooth_truncated", f_scale=tau, max_iterations=1)
    z = (fun(x0) / tau) ** 2
    expected = 0.5 * tau ** 2 * np.sum(np.where(z <= 1, z - z ** 2 / 2, 0.5))
    assert r.initial_cost == pytest.approx(expected, rel=1e-12)
    r = least_squares(fun, x0, loss="smooth_truncated", f_scale=tau)
    z = (r.fun / tau) ** 2
    np.testing.assert_allclose(r.weights, np.where(z <= 1, 1 - z, 0.0), atol=1e-12)


def test_finite_differences_match_the_analytic_jacobian():
    fun, jac, x0 = exponential_problem()
    for scheme in (None, "2-point", "3-point", "cs"):
        r = least_squares(fun, x0, jac=scheme, loss="cauchy", f_scale=0.05, ftol=1e-12)
        ref = least_squares(fun, x0, jac=jac, loss="cauchy", f_scale=0.05, ftol=1e-12)
        np.testing.assert_allclose(r.x, ref.x, rtol=1e-5)


def test_sparse_jacobian_gives_the_dense_result():
    fun, jac, x0 = exponential_problem()
    dense = least_squares(fun, x0, jac=jac, loss="huber", f_scale=0.05)
    sparse = least_squares(fun, x0, jac=lambda p: scipy.sparse.csr_matrix(jac(p)),
                           loss="huber", f_scale=0.05)
    np.testing.assert_array_equal(sparse.x, dense.x)
    assert sparse.njev == dense.njev


@pytest.mark.parametrize("method", ("asker", "ceres", "irls"))
def test_inactive_bounds_give_scipys_minimum(method):
    bounds = ([-5.0, -5.0], [5.0, 5.0])
    ref = scipy.optimize.least_squares(rosenbrock, [-1.2, 1.0], jac=rosenbrock_jac,
                                       bounds=bounds, ftol=1e-14, xtol=1e-14, gtol=1e-14)
    r = least_squares(rosenbrock, [-1.2, 1.0], jac=rosenbrock_jac, bounds=bounds,
                      method=method, ftol=1e-14, xtol=1e-14, gtol=1e-14,
                      max_iterations=300)
    np.testing.assert_allclose(r.x, ref.x, atol=1e-6)


@pytest.mark.parametrize("method", ("asker", "ceres", "irls"))
def test_an_active_bound_is_respected(method):
    # SciPy's documented example: Rosenbrock with x1 >= 1.5, minimum at
    # x = (1.22437075, 1.5). Ceres' projected steps (every method here takes
    # its bounded steps from Ceres) slow down along an active bound: they end
    # within 0.3 % of SciPy's x0 and 0.2 % of its cost (docs/PYTHON.md).
    bounds = ([-np.inf, 1.5], np.inf)
    ref = scipy.optimize.least_squares(rosenbrock, [2.0, 2.0], jac=rosenbrock_jac,
                                       bounds=bounds, ftol=1e-14, xtol=1e-14, gtol=1e-14)
    r = least_squares(rosenbrock, [2.0, 2.0], jac=rosenbrock_jac, bounds=bounds,
                      method=method, ftol=1e-14, xtol=1e-14, gtol=1e-14,
                      max_iterations=300)
    assert r.x[1] == 1.5
    np.testing.assert_allclose(r.x, ref.x, rtol=3e-3)
    assert ref.cost <= r.cost <= ref.cost * 1.002
    r2 = least_squares(rosenbrock, [2.0, 2.0], jac=rosenbrock_jac, method=method,
                       bounds=scipy.optimize.Bounds([-np.inf, 1.5], [np.inf, np.inf]),
                       ftol=1e-14, xtol=1e-14, gtol=1e-14, max_iterations=300)
    np.testing.assert_array_equal(r2.x, r.x)


def test_args_and_kwargs_reach_fun_and_jac():
    t = np.linspace(0, 1, 10)

    def fun(p, t, offset=0.0):
        return p[0] * t + offset - (2 * t + 1)

    def jac(p, t, offset=0.0):
        return t[:, None]

    r = least_squares(fun, [0.0], jac=jac, args=(t,), kwargs={"offset": 1.0})
    np.testing.assert_allclose(r.x, [2.0], atol=1e-10)


def test_scalar_x0_and_result_like_scipys():
    r = least_squares(lambda x: x - 3.0, 0.0)
    for key in ("x", "cost", "fun", "status", "message", "nfev", "njev", "success",
                "weights", "trace", "nit"):
        assert key in r and getattr(r, key) is r[key]
    assert r.x.shape == (1,) and r.x[0] == pytest.approx(3.0)
    assert isinstance(r.trace.cost, np.ndarray)
    assert r.trace.cost.shape == r.trace.iteration.shape == (r.nit + 1,)
    assert r.trace.cost[0] == pytest.approx(4.5)
    assert r.success == (r.status > 0)
    assert "status" in repr(r)


def test_x0_is_not_modified_and_x_is_a_new_array():
    x0 = np.array([-1.2, 1.0])
    r = least_squares(rosenbrock, x0, jac=rosenbrock_jac)
    np.testing.assert_array_equal(x0, [-1.2, 1.0])
    assert not np.shares_memory(r.x, x0)


def test_options_reach_asker():
    fun, jac, x0 = exponential_problem()
    # h = Σ s_i² at the start: every s_i = initial_scale when no block is
    # raised by initial_weight_floor (0 turns that off).
    a = least_squares(fun, x0, jac=jac, loss="cauchy", f_scale=0.05,
                      options={"initial_weight_floor": 0.0})
    b = least_squares(fun, x0, jac=jac, loss="cauchy", f_scale=0.05,
                      options={"initial_scale": 1.0, "initial_weight_floor": 0.0,
                               "final_irls_iterations": 0})
    c = least_squares(fun, x0, jac=jac, loss="cauchy", f_scale=0.05)
    assert a.trace.h[0] == pytest.approx(40 * 25.0)
    assert b.trace.h[0] == pytest.approx(40 * 1.0)
    assert c.trace.h[0] > 40 * 25.0  # the default floor raises far blocks' s_i
    c = least_squares(fun, x0, jac=jac, method="ceres",
                      options={"linear_solver_type": "DENSE_NORMAL_CHOLESKY"})
    assert "DENSE_NORMAL_CHOLESKY" in c.full_report


def test_final_phase_from_best_iterate_reaches_asker():
    # tests/graduation_end_test.cc's case: a 1-D mean, 60 % of the values
    # at 0 and 40 % at 4, started at 0. The widened kernels pull x towards
    # the mean of all (1.6) and raise Ψ; a graduation ended after iteration
    # 2 leaves every residual beyond the kernel's threshold. From there the
    # s = 0 phase finds nothing and the start is returned; from the best
    # iterate (the start) it improves on it.
    v = np.where(np.arange(50) % 5 < 3, 0.0, 4.0) + np.random.default_rng(5).normal(0, 0.3, 50)
    fun = lambda x: x[0] - v
    common = dict(loss="smooth_truncated", f_scale=1.0, max_iterations=6, ftol=0.0)
    fixed_end = {"final_irls_iterations": 4, "final_scale_halvings": 0,
                 "graduation_stationary_tolerance": 0.0}
    last = least_squares(fun, [0.0], options={**fixed_end,
                                              "final_phase_from_best_iterate": False}, **common)
    best = least_squares(fun, [0.0], options=fixed_end, **common)  # the default
    assert last.graduation_end_iteration == best.graduation_end_iteration == 2
    assert last.trace.cost[2] > last.trace.cost[0]  # the premise
    assert (last.final_phase_start_iteration, best.final_phase_start_iteration) == (2, 0)
    assert last.x[0] == 0.0
    assert "s = 0 phase started from" not in last.full_report
    assert "s = 0 phase started from     0" in best.full_report
    assert best.cost < last.cost
    assert 0.0 < abs(best.x[0]) < 0.3


# ---- errors -----------------------------------------------------------------

@pytest.mark.parametrize("kwargs, match", [
    (dict(x0=[[1.0, 2.0]]), "at most 1 dimension"),
    (dict(x0=[1.0, np.nan]), r"finite; x0\[1\] = nan"),
    (dict(x0=[np.inf, 1.0]), r"finite; x0\[0\] = inf"),
    (dict(x0=[1.0 + 1j, 2.0]), "must be real"),
    (dict(x0=[]), "must not be empty"),
    (dict(loss="tukey"), "`loss` must be one of"),
    (dict(loss=lambda z: z), "`loss` callable has wrong shape"),
    (dict(method="trf"), "SciPy's"),
    (dict(method="newton"), "`method` must be one of"),
    (dict(jac="4-point"), "`jac` must be"),
    (dict(f_scale=0.0), "`f_scale` must be positive"),
    (dict(f_scale=-1.0), "`f_scale` must be positive"),
    (dict(max_iterations=0), "`max_iterations` must be a positive integer"),
    (dict(verbose=3), "`verbose`"),
    (dict(bounds=([0.0, 0.0, 0.0], np.inf)), "Inconsistent shapes between bounds"),
    (dict(bounds=(0.0,)), "`bounds` must contain 2 elements"),
    (dict(bounds=(2.0, 1.0)), "strictly less"),
    (dict(bounds=(0.0, np.inf), x0=[-1.0, 1.0]), "outside of provided bounds"),
    (dict(options={"no_such_option": 1}), "unknown key 'no_such_option'"),
    (dict(options={"initial_scale": -1.0}), "initial_scale"),
    (dict(options={"linear_solver_type": "MAGIC"}), "not a Ceres linear solver"),
])
def test_bad_arguments_raise_value_error(kwargs, match):
    args = dict(fun=rosenbrock, x0=[-1.2, 1.0])
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        least_squares(**args)


def test_fun_returning_a_matrix_is_refused():
    with pytest.raises(ValueError, match="at most 1-d"):
        least_squares(lambda x: np.ones((2, 2)) * x[0], [1.0])


def test_residuals_not_finite_at_x0_are_refused():
    with pytest.raises(ValueError, match="not finite in the initial point"):
        least_squares(lambda x: np.array([np.nan * x[0]]), [-1.0])


def test_jacobian_of_the_wrong_shape_is_refused():
    with pytest.raises(ValueError, match=r"wrong shape: expected \(2, 2\)"):
        least_squares(rosenbrock, [-1.2, 1.0], jac=lambda x: np.eye(3))


def test_fun_changing_its_length_is_refused():
    calls = []

    def fun(x):
        calls.append(1)
        return rosenbrock(x) if len(calls) < 3 else np.zeros(5)

    with pytest.raises(ValueError, match="different shape"):
        least_squares(fun, [-1.2, 1.0], jac=rosenbrock_jac)
