#!/usr/bin/env python3
"""What a callable loss costs in ceres_asker.least_squares (docs/PYTHON.md,
"A callable loss"): the line fit with 45 % outliers at 100 and 2000
residuals, each kernel by name and as a SciPy-style callable, side by side
(every method batches the callable's calls: one call per pass over the
residuals, M-HQ one per round of its liftings' searches), and SciPy's trf
with the callable; median of --repeats runs.

Usage: python benchmarks/callable_loss_benchmark.py [--repeats 5]
"""
import argparse
import os
import statistics
import sys
import time

import scipy.optimize

import ceres_asker

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "python", "tests"))
from robust_problems import line_problem  # noqa: E402
from test_callable_loss import cauchy, smooth_truncated, soft_l1  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    for n in (100, 2000):
        fun, jac, start, _ = line_problem(0, 0.45, n=n)
        solvers = [
            ("named 'smooth_truncated' (asker)", lambda: ceres_asker.least_squares(
                fun, start, jac=jac, loss="smooth_truncated")),
            ("callable smooth_truncated (asker)", lambda: ceres_asker.least_squares(
                fun, start, jac=jac, loss=smooth_truncated)),
            ("named 'soft_l1' (irls)", lambda: ceres_asker.least_squares(
                fun, start, jac=jac, loss="soft_l1", method="irls")),
            ("callable soft_l1 (irls)", lambda: ceres_asker.least_squares(
                fun, start, jac=jac, loss=soft_l1, method="irls")),
            ("named 'soft_l1' (ceres)", lambda: ceres_asker.least_squares(
                fun, start, jac=jac, loss="soft_l1", method="ceres")),
            ("callable soft_l1 (ceres)", lambda: ceres_asker.least_squares(
                fun, start, jac=jac, loss=soft_l1, method="ceres")),
            ("named 'cauchy' (mhq)", lambda: ceres_asker.least_squares(
                fun, start, jac=jac, loss="cauchy", method="mhq")),
            ("callable cauchy (mhq)", lambda: ceres_asker.least_squares(
                fun, start, jac=jac, loss=cauchy, method="mhq")),
            ("scipy trf, callable soft_l1", lambda: scipy.optimize.least_squares(
                fun, start, jac=jac, loss=soft_l1)),
        ]
        for label, solve in solvers:
            times = []
            for _ in range(args.repeats):
                t = time.perf_counter()
                r = solve()
                times.append(time.perf_counter() - t)
            print("%5d residuals  %-36s %9.2f ms  nfev %d" %
                  (n, label, 1e3 * statistics.median(times), r.nfev))


if __name__ == "__main__":
    main()
