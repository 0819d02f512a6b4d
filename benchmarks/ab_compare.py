#!/usr/bin/env python3
"""Compares two candidates of benchmarks/ab_study.sh on their Ψ instances.

  python3 benchmarks/ab_compare.py OUT_DIR A B [--tolerance 1e-6]

Reads OUT_DIR/{A,B}/seed*/summary.csv (city), OUT_DIR/{A,B}/summary.csv (the
BAL files) and OUT_DIR/{A,B}/colmap.txt (COLMAP), pairs the instances both
have and prints, for B against A: how many are lower, higher and equal by
more than the relative tolerance, the mean, median, best and worst of
Ψ_B/Ψ_A − 1, and each instance that differs.
"""
import argparse
import csv
import glob
import os
import statistics
import sys


def read_costs(directory):
    """{instance: Ψ} of one candidate's runs (cost_100 of the BAL-like runs,
    the final cost of the COLMAP ones)."""
    costs = {}
    paths = sorted(glob.glob(os.path.join(directory, "seed*", "summary.csv")))
    for path in paths + [os.path.join(directory, "summary.csv")]:
        if not os.path.exists(path):
            continue
        seed = os.path.basename(os.path.dirname(path))
        prefix = seed + "/" if seed.startswith("seed") else ""
        with open(path) as f:
            for row in csv.DictReader(f):
                costs[prefix + row["instance"]] = float(row["cost_100"])
    colmap = os.path.join(directory, "colmap.txt")
    if os.path.exists(colmap):
        with open(colmap) as f:
            for number, line in enumerate(f, 1):
                fields = line.split()
                if len(fields) != 5 or fields[2:4] != ["final", "cost"]:
                    sys.exit(f"{colmap}:{number}: expected 'MODEL FRACTION final cost X', "
                             f"got {line.strip()!r}")
                costs[f"colmap/{fields[0]}_{fields[1]}"] = float(fields[4])
    return costs


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out_dir")
    parser.add_argument("a")
    parser.add_argument("b")
    parser.add_argument("--tolerance", type=float, default=1e-6)
    args = parser.parse_args()
    a = read_costs(os.path.join(args.out_dir, args.a))
    b = read_costs(os.path.join(args.out_dir, args.b))
    common = sorted(set(a) & set(b))
    if not common:
        sys.exit(f"ab_compare.py: no instance in both {args.a} and {args.b} under {args.out_dir}")
    for name in sorted(set(a) ^ set(b)):
        print(f"only in one candidate (skipped): {name}")
    changes = [b[k] / a[k] - 1.0 for k in common]
    lower = sum(1 for c in changes if c < -args.tolerance)
    higher = sum(1 for c in changes if c > args.tolerance)
    print(f"{len(common)} instances, {args.b} against {args.a}: lower {lower}, higher {higher}, "
          f"equal {len(common) - lower - higher} (relative tolerance {args.tolerance:g})")
    print(f"Psi_{args.b}/Psi_{args.a} - 1: mean {statistics.mean(changes):+.4%}, "
          f"median {statistics.median(changes):+.4%}, best {min(changes):+.4%}, "
          f"worst {max(changes):+.4%}")
    for k, c in zip(common, changes):
        if abs(c) > args.tolerance:
            print(f"  {k}: {a[k]:.6f} -> {b[k]:.6f} ({c:+.4%})")


if __name__ == "__main__":
    main()
