"""Reference counting and memory over 1000 small solves."""
import gc
import sys
import tracemalloc

import numpy as np

from ceres_asker import least_squares

T = np.linspace(0, 1, 12)
Y = 2 * T + 1
Y[::4] += 3


def fun(p, t, y):
    return p[0] * t + p[1] - y


def jac(p, t, y):
    return np.c_[t, np.ones_like(t)]


def rss_kib():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4


def test_no_leak_over_1000_solves():
    x0 = np.array([0.0, 0.0])
    args = (T, Y)
    def solve():
        r = least_squares(fun, x0, jac=jac, args=args, loss="cauchy", f_scale=0.5,
                          max_iterations=20)
        assert np.isfinite(r.cost)
    for _ in range(50):  # warm-up: caches, first allocations
        solve()
    gc.collect()
    refs = [sys.getrefcount(o) for o in (fun, jac, x0, args, T, Y)]
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    rss0 = rss_kib()
    for _ in range(1000):
        solve()
    gc.collect()
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    rss1 = rss_kib()
    assert [sys.getrefcount(o) for o in (fun, jac, x0, args, T, Y)] == refs
    growth = sum(s.size_diff for s in after.compare_to(before, "filename"))
    assert growth < 64 * 1024, f"Python memory grew by {growth} bytes"
    assert rss1 - rss0 < 8 * 1024, f"RSS grew by {rss1 - rss0} KiB"


def test_a_kept_result_holds_no_reference_to_fun():
    class Fun:
        def __call__(self, p):
            return fun(p, T, Y)
    f = Fun()
    r = least_squares(f, [0.0, 0.0], loss="cauchy")
    gc.collect()
    assert sys.getrefcount(f) == 2  # f itself and getrefcount's argument
    assert np.isfinite(r.cost)


def cauchy(z):
    return np.vstack([np.log1p(z), 1 / (1 + z), -1 / (1 + z) ** 2])


def test_no_leak_with_a_callable_loss_callback_and_x_scale():
    # The arguments added on 2026-12-23: a callable loss (called from C++
    # with the GIL per residual), the callback, max_nfev, x_scale.
    x0 = np.array([0.0, 0.0])
    args = (T, Y)
    seen = []

    def callback(info):
        seen.append(info["iteration"])
        return False

    def solve():
        r = least_squares(fun, x0, jac=jac, args=args, loss=cauchy, f_scale=0.5,
                          max_iterations=10, callback=callback, max_nfev=8,
                          x_scale=[2.0, 0.5])
        assert np.isfinite(r.cost)
    for _ in range(20):
        solve()
    gc.collect()
    refs = [sys.getrefcount(o) for o in (fun, jac, x0, args, cauchy, callback)]
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    for _ in range(300):
        solve()
        seen.clear()
    gc.collect()
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    assert [sys.getrefcount(o) for o in (fun, jac, x0, args, cauchy, callback)] == refs
    growth = sum(s.size_diff for s in after.compare_to(before, "filename"))
    assert growth < 64 * 1024, f"Python memory grew by {growth} bytes"
