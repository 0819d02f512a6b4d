#!/usr/bin/env python3
"""Time per iteration and peak memory of ASKER against plain ceres::Solve,
side by side, on synthetic scenes from ~10 k to ~1 M observations and on the
BAL files if present.

Each (instance, method) pair is run as its own bundle_adjuster process, so
that its peak resident memory (getrusage ru_maxrss of the child) belongs to
that run alone; both methods load the same problem, so the difference is the
solver's. Runs alternate between methods and are repeated; medians are
reported.

  python3 benchmarks/scaling.py [--binary build/examples/bundle_adjuster]
      [--iterations 10] [--repetitions 3] [--threads 1] [--out results/scaling]
      [--linear_solver sparse_schur] [--preconditioner schur_jacobi]
      [--city 100000,1000000] [--scenes ''] [--no_bal] [--tau 1]

--city adds city-sized scenes (examples/bal/city_scene.h, 30 % outliers) of
that many observations; --scenes '' drops the ring scenes.

Writes OUT/scaling.csv, OUT/scaling.md and OUT/scaling.png (if matplotlib is
available).
"""
import argparse
import csv
import os
import statistics
import subprocess
import sys
import tempfile



def run(binary, args):
    """Runs one bundle_adjuster process; returns (summary row, peak RSS MiB)."""
    with tempfile.TemporaryDirectory() as tmp:
        summary = os.path.join(tmp, "summary.csv")
        cmd = [binary] + args + ["--summary_csv=" + summary]
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        _, status, usage = os.wait4(proc.pid, 0)
        stderr = proc.stderr.read().decode(errors="replace")
        if status != 0:
            sys.exit("failed: %s\n%s" % (" ".join(cmd), stderr))
        with open(summary) as f:
            row = next(csv.DictReader(f))
        return row, usage.ru_maxrss / 1024.0


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--binary", default="build/examples/bundle_adjuster")
    p.add_argument("--bal_dir", default="../shared/data/bal")
    p.add_argument("--iterations", type=int, default=10)
    p.add_argument("--repetitions", type=int, default=3)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--scenes", default="10x1700,30x5600,50x10000,80x10500,100x16700",
                   help="synthetic scenes CAMERASxPOINTS, comma separated")
    p.add_argument("--out", default="results/scaling")
    p.add_argument("--linear_solver", default="sparse_schur")
    p.add_argument("--preconditioner", default="schur_jacobi")
    p.add_argument("--city", default="", help="city scene sizes (observations), comma separated")
    p.add_argument("--no_bal", action="store_true", help="skip the BAL files")
    p.add_argument("--tau", type=float, default=1.0, help="kernel threshold in pixels")
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)

    instances = []
    for spec in filter(None, a.scenes.split(",")):
        c, n = spec.split("x")
        instances.append(("synthetic-%s-%s" % (c, n),
                          ["--synthetic", "--synthetic_cameras=" + c,
                           "--synthetic_points=" + n, "--synthetic_outliers=0.3"]))
    for n in filter(None, a.city.split(",")):
        instances.append(("city-%s" % n, ["--synthetic_scene=city",
                                           "--city_observations=" + n,
                                           "--synthetic_outliers=0.3"]))
    for name, rel in [] if a.no_bal else [("ladybug-49", "ladybug/problem-49-7776-pre.txt.bz2"),
                      ("trafalgar-21", "trafalgar/problem-21-11315-pre.txt.bz2"),
                      ("trafalgar-39", "trafalgar/problem-39-18060-pre.txt.bz2")]:
        path = os.path.join(a.bal_dir, rel)
        if os.path.exists(path):
            instances.append((name, ["--input=" + path]))
        else:
            print("skipping %s: %s not found" % (name, path), file=sys.stderr)

    rows = []
    for name, args in instances:
        per = {"asker": [], "ceres": []}
        mem = {"asker": [], "ceres": []}
        observations = None
        for r in range(a.repetitions):
            for method in ("ceres", "asker"):
                row, rss = run(a.binary, args + [
                    "--method=" + method, "--num_iterations=%d" % a.iterations,
                    "--num_threads=%d" % a.threads, "--instance=" + name,
                    "--linear_solver=" + a.linear_solver,
                    "--preconditioner=" + a.preconditioner, "--tau=%g" % a.tau])
                per[method].append(float(row["seconds_per_iteration"]))
                mem[method].append(rss)
                print("[%s %s %d/%d] %.4f s/iter, %.0f MiB" % (
                    name, method, r + 1, a.repetitions, per[method][-1], rss),
                    file=sys.stderr)
        log = subprocess.run([a.binary] + args + ["--num_iterations=0"],
                             capture_output=True, text=True).stdout
        for word in log.split(","):
            if "observations" in word:
                observations = int(word.split()[0])
                break
        out = {"instance": name, "observations": observations,
               "threads": a.threads, "iterations": a.iterations}
        for m in ("ceres", "asker"):
            out[m + "_s_per_iter"] = statistics.median(per[m])
            out[m + "_peak_mib"] = statistics.median(mem[m])
        out["time_ratio"] = out["asker_s_per_iter"] / out["ceres_s_per_iter"]
        out["memory_ratio"] = out["asker_peak_mib"] / out["ceres_peak_mib"]
        if observations:
            for m in ("ceres", "asker"):
                out[m + "_us_per_obs_iter"] = 1e6 * out[m + "_s_per_iter"] / observations
                out[m + "_bytes_per_obs"] = 2**20 * out[m + "_peak_mib"] / observations
        rows.append(out)

    fields = list(rows[0].keys())
    with open(os.path.join(a.out, "scaling.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    with open(os.path.join(a.out, "scaling.md"), "w") as f:
        f.write("%s, %s, %d thread(s), %d iterations, medians of %d\n\n" % (
            a.linear_solver, a.preconditioner, a.threads, a.iterations, a.repetitions))
        f.write("| instance | observations | Ceres s/iter | ASKER s/iter | ratio | "
                "Ceres peak MiB | ASKER peak MiB | ratio | Ceres µs/obs/iter | "
                "ASKER µs/obs/iter | Ceres B/obs | ASKER B/obs |\n"
                "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n")
        for r in rows:
            f.write("| %s | %s | %.4f | %.4f | %.2f | %.0f | %.0f | %.2f | %.3f | %.3f | %.0f | %.0f |\n" % (
                r["instance"], r["observations"], r["ceres_s_per_iter"],
                r["asker_s_per_iter"], r["time_ratio"], r["ceres_peak_mib"],
                r["asker_peak_mib"], r["memory_ratio"],
                r.get("ceres_us_per_obs_iter", float("nan")),
                r.get("asker_us_per_obs_iter", float("nan")),
                r.get("ceres_bytes_per_obs", float("nan")),
                r.get("asker_bytes_per_obs", float("nan"))))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        syn = [r for r in rows if r["instance"].startswith(("synthetic", "city"))]
        syn.sort(key=lambda r: r["observations"])
        x = [r["observations"] for r in syn]
        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        for m, style in (("ceres", "o--"), ("asker", "s-")):
            ax[0].loglog(x, [r[m + "_s_per_iter"] for r in syn], style, label=m)
            ax[1].loglog(x, [r[m + "_peak_mib"] for r in syn], style, label=m)
        ax[0].set_xlabel("observations"); ax[0].set_ylabel("seconds per iteration")
        ax[1].set_xlabel("observations"); ax[1].set_ylabel("peak memory (MiB)")
        for axis in ax:
            axis.grid(True, which="both", alpha=0.3)
            axis.legend()
        fig.suptitle("ASKER vs plain Ceres, %d thread(s), %d iterations" % (a.threads, a.iterations))
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "scaling.png"), dpi=110)
    except ImportError:
        print("matplotlib not available: no plot", file=sys.stderr)
    print(open(os.path.join(a.out, "scaling.md")).read())


if __name__ == "__main__":
    main()
