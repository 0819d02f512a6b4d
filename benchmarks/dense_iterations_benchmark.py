#!/usr/bin/env python3
"""Where ceres_asker.least_squares(method='asker') spends its time on the
dense fits, against scipy.optimize.least_squares (docs/PYTHON.md, "Not
done"): per fit (line and circle with 45 % outliers, seed 0, 2000 and 5000
residuals) ASKER's time and iterations, its 1-iteration call, its cost per
further iteration, and SciPy trf's fastest robust loss with its nfev and
time per evaluation; medians of --repeats calls.

Usage: python benchmarks/dense_iterations_benchmark.py [--repeats 15]
"""
import argparse
import os
import sys
import time

import numpy as np
import scipy.optimize

import ceres_asker

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "python", "tests"))
from robust_problems import circle_problem, line_problem  # noqa: E402


def median_call(solve, repeats):
    times, r = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        r = solve()
        times.append(time.perf_counter() - t)
    return r, 1e3 * float(np.median(times))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    for name, make, tau in (("line", line_problem, 1.0), ("circle", circle_problem, 0.25)):
        for n in (2000, 5000):
            fun, jac, start, _ = make(0, 0.45, n=n)
            r, t = median_call(lambda: ceres_asker.least_squares(
                fun, start, jac=jac, loss="smooth_truncated", f_scale=tau), args.repeats)
            _, t1 = median_call(lambda: ceres_asker.least_squares(
                fun, start, jac=jac, loss="smooth_truncated", f_scale=tau, max_iterations=1),
                args.repeats)
            best = None
            for loss in ("soft_l1", "huber", "cauchy", "arctan"):
                s, ts = median_call(lambda: scipy.optimize.least_squares(
                    fun, start, jac=jac, loss=loss, f_scale=tau), args.repeats)
                if best is None or ts < best[1]:
                    best = (loss, ts, s.nfev)
            per = (t - t1) / max(1, r.nit - 1)
            print(f"{name} {n}: ASKER {t:.2f} ms, {r.nit} iterations, 1-iteration call "
                  f"{t1:.2f} ms, per further iteration {per:.3f} ms | SciPy fastest "
                  f"{best[0]} {best[1]:.2f} ms, nfev {best[2]}, per evaluation "
                  f"{best[1] / best[2]:.3f} ms", flush=True)


if __name__ == "__main__":
    main()
