#!/usr/bin/env python3
"""Two builds of pose_graph_solver side by side: ASKER on the same pose-graph
runs with each build, alternating (base, new, new, base, base, new per run),
so that both see the same machine load. For a change that should keep the
results and change the time (the 2026-12-23 CHOLMOD thread bound,
docs/POSE_GRAPH.md): prints, per run, each build's median time, the ratio,
and whether Ψ, ATE, iterations and the verdict are identical.

Usage: python3 benchmarks/pose_graph_ab.py --base_build=/path/base/build \
           --new_build=build [--data_dir=../shared/data/g2o] [--out=ab.jsonl]
The default runs: the 400-pose walks at 50-90 % (the timing study's slowest
cells), FR079 at 30 and 90 %, intel at 30 %, MITb at 50 %, M3500, sphere2500
and parking-garage at 10 %, and the timing study's runs above 0.2x GTSAM's
time (synthetic_3d at 10 % and 30 %, synthetic_2d at 30 % plausible), and
M3500 at 30 % and intel at 50 % uniform; 1 thread, at most 100 iterations
and 60 s.
Graphs whose file is missing are skipped.

Two BLAS libraries with one build (docs/POSE_GRAPH.md, "The BLAS"): pass the
same build twice and --base_lib_dir / --new_lib_dir (each side's
LD_LIBRARY_PATH), e.g.
    python3 benchmarks/pose_graph_ab.py --base_build=build --new_build=build \
        --base_lib_dir=/usr/lib/x86_64-linux-gnu/atlas \
        --new_lib_dir=/usr/lib/x86_64-linux-gnu/openblas-pthread \
        --runs=FR079:0.9:plausible:2,intel:0.3:uniform:1 --repeats=4
OpenBLAS' own threads are held to the runs' one (OPENBLAS_NUM_THREADS=1
unless set)."""
import argparse
import json
import os
import statistics
import subprocess
import sys

from pose_graph_benchmark import blas_threads_env

RUNS = ([("synthetic_2d", p, m, (1, 2, 3)) for p, m in
         ((0.5, "plausible"), (0.7, "plausible"), (0.9, "plausible"), (0.5, "uniform"))] +
        [("synthetic_3d", 0.7, "plausible", (1, 2, 3)), ("FR079", 0.3, "uniform", (1, 2, 3)),
         ("FR079", 0.9, "plausible", (1,)), ("intel", 0.3, "uniform", (1,)),
         ("MITb", 0.5, "uniform", (1,)), ("M3500", 0.1, "uniform", (1,)),
         ("sphere2500", 0.1, "uniform", (1,)), ("parking-garage", 0.1, "uniform", (1,))] +
        # The timing study's runs above 0.2x GTSAM's time (2026-12-23).
        [("synthetic_3d", 0.1, m, (1, 2, 3)) for m in ("plausible", "uniform")] +
        [("synthetic_3d", 0.3, "uniform", (2,)), ("synthetic_2d", 0.3, "plausible", (2,))] +
        # Where the reduced matrix fills in enough for METIS to be tried.
        [("M3500", 0.3, "uniform", (1,)), ("intel", 0.5, "uniform", (1,))])
KEPT = ("final_cost", "ate", "iterations", "success")


def solver(build):
    return os.path.join(build, "examples", "pose_graph", "pose_graph_solver")


def run(cmd, lib_dir=""):
    env = blas_threads_env(1)  # the runs' one thread
    if lib_dir:
        env["LD_LIBRARY_PATH"] = lib_dir
    out = subprocess.run(cmd, capture_output=True, text=True, env=env).stdout
    for line in out.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[len("RESULT "):])
    raise RuntimeError(f"no RESULT line from {' '.join(cmd)}")


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--base_build", required=True)
    parser.add_argument("--new_build", required=True)
    parser.add_argument("--data_dir", default=os.path.join(os.path.dirname(__file__), "..", "..",
                                                           "shared", "data", "g2o"))
    parser.add_argument("--work", default="pose_graph_ab", help="references and raw runs")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--datasets", default="", help="only these (comma-separated)")
    parser.add_argument("--runs", default="",
                        help="instead of the default runs: dataset:p:model:seed,...")
    parser.add_argument("--base_lib_dir", default="", help="LD_LIBRARY_PATH of the base runs")
    parser.add_argument("--new_lib_dir", default="", help="LD_LIBRARY_PATH of the new runs")
    args = parser.parse_args()
    builds = {"base": args.base_build, "new": args.new_build}
    lib_dirs = {"base": args.base_lib_dir, "new": args.new_lib_dir}
    runs = RUNS
    if args.runs:
        runs = []
        for spec in args.runs.split(","):
            try:
                dataset, p, model, seed = spec.split(":")
                runs.append((dataset, float(p), model, (int(seed),)))
            except ValueError:
                sys.exit(f"pose_graph_ab.py: --runs: '{spec}' is not dataset:p:model:seed")
    for b in builds.values():
        if not os.path.exists(solver(b)):
            sys.exit(f"pose_graph_ab.py: no {solver(b)}")
    os.makedirs(args.work, exist_ok=True)
    ratios = []
    print("| graph | p | model | seed | base s | new s | new / base | same result |")
    print("|---|---:|---|---:|---:|---:|---:|---|")
    only = set(filter(None, args.datasets.split(",")))
    for dataset, p, model, seeds in runs:
        if only and dataset not in only:
            continue
        inp = ([f"--input={dataset}"] if dataset.startswith("synthetic") else
               [f"--input={os.path.join(args.data_dir, dataset + '.g2o')}"])
        if not dataset.startswith("synthetic") and not os.path.exists(inp[0][len("--input="):]):
            continue
        ref = os.path.join(args.work, dataset + ".reference.csv")
        if not os.path.exists(ref):
            run([solver(args.new_build)] + inp + ["--method=l2", "--outlier_fraction=0",
                                                  f"--write_reference={ref}"])
        for seed in seeds:
            times = {"base": [], "new": []}
            kept = {}
            for rep in range(args.repeats):
                for b in (("base", "new") if rep % 2 == 0 else ("new", "base")):
                    r = run([solver(builds[b])] + inp + [
                        f"--reference={ref}", "--method=asker", f"--outlier_fraction={p}",
                        f"--outlier_model={model}", f"--seed={seed}", "--num_threads=1",
                        "--max_solver_time_in_seconds=60"], lib_dirs[b])
                    times[b].append(r["time"])
                    kept[b] = tuple(r[k] for k in KEPT)
            base, new = statistics.median(times["base"]), statistics.median(times["new"])
            ratios.append(new / base)
            same = "yes" if kept["base"] == kept["new"] else f"NO: {kept}"
            print(f"| {dataset} | {p:.0%} | {model} | {seed} | {base:.3f} | {new:.3f} | "
                  f"{new / base:.2f} | {same} |", flush=True)
    if ratios:
        print(f"\n{len(ratios)} runs; new / base: median {statistics.median(ratios):.2f}, "
              f"{min(ratios):.2f}-{max(ratios):.2f}")


if __name__ == "__main__":
    main()
