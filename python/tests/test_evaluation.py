"""How fun and jac are called: once per point with the whole vector (the
cost function shared by the per-residual blocks caches the evaluation), and
what happens when they raise or the user presses Ctrl-C."""
import os
import signal
import threading
import traceback

import numpy as np
import pytest

from ceres_asker import least_squares
from robust_problems import circle_problem, line_problem


class Counted:
    def __init__(self, f):
        self.f, self.points = f, []

    def __call__(self, x):
        self.points.append(np.array(x, dtype=float))
        return self.f(x)


@pytest.mark.parametrize("method", ("asker", "irls", "gnc", "moo", "mhq", "ceres"))
def test_fun_is_called_once_per_point_not_once_per_residual(method):
    fun, jac, start, _ = circle_problem(0, 0.45, n=300)
    counted = Counted(fun)
    jac_calls = []
    r = least_squares(counted, start, jac=lambda q: jac_calls.append(1) or jac(q),
                      loss="smooth_truncated", f_scale=0.25, method=method)
    calls = len(counted.points)
    assert calls == r.nfev
    assert len(jac_calls) == r.njev
    # Once per point: no two consecutive calls at the same point, and far
    # fewer calls than one per residual per iteration would make.
    for a, b in zip(counted.points, counted.points[1:]):
        assert not np.array_equal(a, b)
    assert calls <= 2 * (r.nit + 1) + 2
    assert calls < 300


def test_finite_differences_call_fun_n_times_per_jacobian():
    fun, _, start, _ = circle_problem(1, 0.3)
    counted = Counted(fun)
    r = least_squares(counted, start, loss="cauchy", f_scale=0.25)
    assert len(counted.points) == r.nfev + 3 * r.njev  # n = 3, '2-point'


def test_two_threads_give_the_same_result():
    fun, jac, start, _ = circle_problem(2, 0.45, n=400)
    one = least_squares(fun, start, jac=jac, loss="smooth_truncated", f_scale=0.25)
    two = least_squares(fun, start, jac=jac, loss="smooth_truncated", f_scale=0.25,
                        num_threads=2)
    # The same iterates up to round-off (the parallel sums are ordered
    # differently): 9e-9 relative measured.
    np.testing.assert_allclose(two.x, one.x, rtol=1e-6)
    assert two.cost == pytest.approx(one.cost, rel=1e-12)


class Boom(RuntimeError):
    pass


def exploding_fun_after(k):
    fun, _, _, _ = line_problem(0, 0.3)
    calls = []

    def fun_that_explodes(p):
        calls.append(1)
        if len(calls) > k:
            raise Boom(f"raised at call {len(calls)}")
        return fun(p)

    return fun_that_explodes, calls


@pytest.mark.parametrize("method", ("asker", "irls", "ceres"))
def test_exception_in_fun_reaches_the_caller_with_its_traceback(method):
    fun, calls = exploding_fun_after(3)
    with pytest.raises(Boom, match="raised at call 4") as info:
        least_squares(fun, [0.0, 0.0], loss="cauchy", method=method)
    frames = [f.name for f in traceback.extract_tb(info.value.__traceback__)]
    assert "fun_that_explodes" in frames
    assert len(calls) == 4  # the solve stopped at once: fun is not called again


def test_exception_in_jac_reaches_the_caller():
    fun, jac, start, _ = line_problem(0, 0.3)

    def bad_jac(p):
        raise ZeroDivisionError("in jac")

    with pytest.raises(ZeroDivisionError, match="in jac"):
        least_squares(fun, start, jac=bad_jac, loss="cauchy")


def test_exception_in_the_first_call_is_not_wrapped():
    def fun(x):
        raise KeyError("first")

    with pytest.raises(KeyError, match="first"):
        least_squares(fun, [1.0])


def test_the_solver_still_works_after_an_exception():
    fun, _ = exploding_fun_after(2)
    with pytest.raises(Boom):
        least_squares(fun, [0.0, 0.0])
    r = least_squares(lambda x: x - 1.0, [0.0, 0.0])
    np.testing.assert_allclose(r.x, [1.0, 1.0])


def test_callback_stops_the_solve_with_the_best_iterate():
    fun, jac, start, _ = circle_problem(0, 0.45)
    seen = []

    def callback(info):
        seen.append(info)
        return info["iteration"] >= 5

    r = least_squares(fun, start, jac=jac, loss="smooth_truncated", f_scale=0.25,
                      callback=callback)
    assert r.status == -2 and not r.success
    assert r.nit == 5 and [s["iteration"] for s in seen] == list(range(6))
    assert r.cost == pytest.approx(min(s["best_cost"] for s in seen))
    np.testing.assert_allclose(r.fun, fun(r.x))


def test_callback_stop_iteration_stops_too():
    def callback(info):
        if info["iteration"] == 2:
            raise StopIteration

    r = least_squares(lambda x: np.array([10 * (x[1] - x[0] ** 2), 1 - x[0]]),
                      [-1.2, 1.0], callback=callback)
    assert r.status == -2 and r.nit == 2


def slow_problem():
    """A solve of about 1.6 s (2-core VM), most of it in C++: 300 000
    residuals, 48 iterations of about 30 ms."""
    fun, jac, start, _ = circle_problem(0, 0.45, n=300_000)
    return fun, jac, start, dict(loss="smooth_truncated", f_scale=0.25,
                                 max_iterations=10 ** 6, ftol=0.0, max_time=120,
                                 options={"final_irls_iterations": 0,
                                          "constraint_tolerance": 0.0})


def test_ctrl_c_during_the_solve_stops_it_with_the_best_iterate():
    # A timer started by the second Jacobian call sends the signal 0.1 s
    # later, some iterations before the solve would end by itself, most
    # likely while C++ runs without the GIL (then the signal check after the
    # iteration raises it), else inside fun or jac (then Python does): the
    # result must be the same. No callback is given, so no Python code runs
    # between iterations. (A timer started before the call raced the
    # solve's own end once the solve had become shorter: 0.52 s against a
    # 0.5 s timer.)
    fun, jac, start, kw = slow_problem()
    timer = threading.Timer(0.1, os.kill, (os.getpid(), signal.SIGINT))
    jac_calls = []

    def jac_starting_the_timer(q):
        jac_calls.append(1)
        if len(jac_calls) == 2:
            timer.start()
        return jac(q)

    try:
        with pytest.raises(KeyboardInterrupt) as info:
            least_squares(fun, start, jac=jac_starting_the_timer, **kw)
    finally:
        timer.cancel()
    r = info.value.result
    assert r.status == -2
    assert r.nit > 0
    assert r.cost == pytest.approx(np.min(r.trace.best_cost))
    assert r.cost <= r.initial_cost
    np.testing.assert_allclose(r.fun, fun(r.x))


def test_ctrl_c_inside_fun_stops_the_solve_too():
    fun, jac, start, kw = slow_problem()
    calls = []

    def fun_pressing_ctrl_c(q):
        calls.append(1)
        if len(calls) == 10:
            signal.raise_signal(signal.SIGINT)  # raises in this frame
        return fun(q)

    with pytest.raises(KeyboardInterrupt) as info:
        least_squares(fun_pressing_ctrl_c, start, jac=jac, **kw)
    assert len(calls) == 10
    r = info.value.result
    assert r.status == -2 and r.cost <= r.initial_cost


@pytest.mark.parametrize("method", ["asker", "irls", "ceres"])
def test_ctrl_c_from_the_callback_keeps_the_best_iterate(method):
    # Plain Ceres (method='ceres') would leave x0 on its SOLVER_ABORT; the
    # result must be the best iterate whatever the method.
    fun, jac, start, _ = circle_problem(0, 0.3, n=400)

    def press_ctrl_c_at_3(info):
        if info["iteration"] == 3:
            os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(KeyboardInterrupt) as info:
        least_squares(fun, start, jac=jac, loss="cauchy", f_scale=0.25, method=method,
                      callback=press_ctrl_c_at_3)
    r = info.value.result
    assert r.status == -2 and r.nit == 3  # (raised inside the callback)
    assert r.cost == pytest.approx(np.min(r.trace.best_cost), rel=1e-12)
    assert r.cost < r.initial_cost
    assert not np.array_equal(r.x, start)
    np.testing.assert_allclose(r.fun, fun(r.x))
