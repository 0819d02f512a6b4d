"""least_squares(workers=...) against serial finite differences on an
expensive model: 20 000 residuals, 6 parameters, about 20 ms of NumPy per
call of fun, '2-point' differences (6 calls per Jacobian). Median of 3
solves of 10 iterations each; x must be the same either way.

Usage: python benchmarks/workers_benchmark.py [--workers 2]
"""
import argparse
import time

import numpy as np

import ceres_asker


def residuals(x, t, y):
    """Module level, so that the process pool can pickle it."""
    wiggle = np.zeros_like(t)
    for k in range(200):  # the expensive part
        wiggle += np.sin(x[k % 6] * t + k) * 1e-3
    return (x[0] * np.exp(-x[1] * t) + x[2] * np.cos(x[3] * t) + x[4] + x[5] * t +
            wiggle - y)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 4.0, 20000)
    y = (2.0 * np.exp(-1.3 * t) + 0.5 * np.cos(2.0 * t) + 0.3 + 0.1 * t +
         rng.normal(0.0, 0.01, t.size))
    x0 = np.array([1.0, 1.0, 0.4, 1.9, 0.0, 0.0])
    xs = []
    for workers in (None, args.workers):
        times = []
        for _ in range(3):
            start = time.perf_counter()
            r = ceres_asker.least_squares(residuals, x0, args=(t, y), loss="soft_l1",
                                          f_scale=0.05, workers=workers, max_iterations=10)
            times.append(time.perf_counter() - start)
        xs.append(r.x)
        print(f"workers={workers}: median {np.median(times):.2f} s, nit {r.nit}, "
              f"njev {r.njev}, x {np.round(r.x, 4)}")
    print("same x:", bool(np.array_equal(xs[0], xs[1])))


if __name__ == "__main__":
    main()
