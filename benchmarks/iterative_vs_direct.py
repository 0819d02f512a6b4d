#!/usr/bin/env python3
"""Where ASKER ends with inexact steps (ITERATIVE_SCHUR + SCHUR_JACOBI, Ceres'
default eta) against exact ones (SPARSE_SCHUR), and against the baselines, on
the BAL files and a city-sized scene (issue 15).

  /usr/bin/python3 benchmarks/iterative_vs_direct.py \
      [--binary build/examples/bundle_adjuster] [--bal_dir ../shared/data/bal]
      [--iterations 100] [--city 1000000] [--city_iterations 50] [--threads 2]
      [--out results/iterative]

Each run is its own bundle_adjuster process; the final cost is the returned
parameters' Ψ (the best iterate). Writes OUT/iterative.csv and
OUT/iterative.md.
"""
import argparse
import csv
import os
import subprocess
import sys
import tempfile


def run(binary, args):
    with tempfile.TemporaryDirectory() as tmp:
        summary = os.path.join(tmp, "summary.csv")
        cmd = [binary] + args + ["--summary_csv=" + summary]
        proc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if proc.returncode != 0:
            sys.exit("failed: %s\n%s" % (" ".join(cmd), proc.stderr))
        with open(summary) as f:
            return next(csv.DictReader(f))


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--binary", default="build/examples/bundle_adjuster")
    p.add_argument("--bal_dir", default="../shared/data/bal")
    p.add_argument("--iterations", type=int, default=100)
    p.add_argument("--city", default="1000000", help="city scene size ('' for none)")
    p.add_argument("--city_iterations", type=int, default=50)
    p.add_argument("--city_tau", type=float, default=4.0)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--out", default="results/iterative")
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)

    runs = []  # (instance, args, iterations, [(method, linear solver)])
    for name, rel in [("ladybug-49", "ladybug/problem-49-7776-pre.txt.bz2"),
                      ("trafalgar-21", "trafalgar/problem-21-11315-pre.txt.bz2"),
                      ("trafalgar-39", "trafalgar/problem-39-18060-pre.txt.bz2")]:
        path = os.path.join(a.bal_dir, rel)
        if not os.path.exists(path):
            print("skipping %s: %s not found" % (name, path), file=sys.stderr)
            continue
        runs.append((name, ["--input=" + path, "--tau=1"], a.iterations,
                     [("asker", "sparse_schur"), ("asker", "iterative_schur")]))
    if a.city:
        runs.append(("city-%s" % a.city,
                     ["--synthetic_scene=city", "--city_observations=" + a.city,
                      "--synthetic_outliers=0.3", "--tau=%g" % a.city_tau],
                     a.city_iterations,
                     [("asker", "sparse_schur"), ("asker", "iterative_schur"),
                      ("irls", "iterative_schur"), ("gnc", "iterative_schur"),
                      ("ceres", "iterative_schur")]))

    rows = []
    for name, args, iterations, pairs in runs:
        for method, solver in pairs:
            row = run(a.binary, args + [
                "--method=" + method, "--linear_solver=" + solver,
                "--preconditioner=schur_jacobi", "--num_iterations=%d" % iterations,
                "--num_threads=%d" % a.threads, "--instance=" + name])
            out = {"instance": name, "method": method, "linear_solver": solver,
                   "iterations": iterations, "best_cost": float(row["best_cost"]),
                   "inliers_1": row["inliers_1"], "seconds": float(row["seconds"])}
            rows.append(out)
            print("[%s %s %s] %.3f in %.1f s" % (name, method, solver, out["best_cost"],
                                                 out["seconds"]), file=sys.stderr)

    with open(os.path.join(a.out, "iterative.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    with open(os.path.join(a.out, "iterative.md"), "w") as f:
        f.write("| instance | method | linear solver | iterations | final Ψ | vs ASKER SPARSE_SCHUR "
                "| inliers (≤ τ) | seconds |\n|---|---|---|---:|---:|---:|---:|---:|\n")
        for r in rows:
            ref = next(x for x in rows if x["instance"] == r["instance"] and
                       x["method"] == "asker" and x["linear_solver"] == "sparse_schur")
            f.write("| %s | %s | %s | %d | %.3f | %+.3f %% | %s | %.1f |\n" % (
                r["instance"], r["method"], r["linear_solver"], r["iterations"],
                r["best_cost"], 100.0 * (r["best_cost"] / ref["best_cost"] - 1.0),
                r["inliers_1"], r["seconds"]))
    print(open(os.path.join(a.out, "iterative.md")).read())


if __name__ == "__main__":
    main()
