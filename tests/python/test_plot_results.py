#!/usr/bin/env python3
"""Smoke test of scripts/plot_results.py on a tiny hand-made result folder.

Writes a summary.csv (two instances x three methods, plus a duplicate row
that must be superseded), per-iteration traces and two PLY files into a
temporary folder, runs plot_results.py on it as a program and checks that
every PNG exists and is a non-empty PNG, and that the Markdown table has the
expected rows. Needs numpy and matplotlib, not the C++ binary or ../shared.
"""

import csv
import os
import subprocess
import sys
import tempfile
import unittest

SCRIPTS = os.environ.get(
    "CERES_ASKER_SCRIPTS_DIR",
    os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
PLOT = os.path.join(SCRIPTS, "plot_results.py")

HEADER = ["instance", "method", "cost_0", "cost_10", "cost_25", "cost_50", "cost_100",
          "best_cost", "mean_cost", "inliers_0577", "inliers_1", "seconds",
          "seconds_per_iteration", "threads"]
SMALL, LARGE = "synthetic-10-500-o20", "synthetic-20-2000-o30"
METHODS = ["asker", "irls", "gnc5"]
# instance -> method -> (Ψ0, final Ψ, iterations run)
RUNS = {
    SMALL: {"asker": (756.0, 281.0, 30), "irls": (756.0, 753.5, 12), "gnc5": (756.0, 293.1, 30)},
    LARGE: {"asker": (6003.1, 2836.8, 30), "irls": (6003.1, 5978.8, 8), "gnc5": (6003.1, 2874.1, 30)},
}
PNGS = [
    "best_cost_vs_time.png", "best_cost_vs_iteration.png",
    "best_cost_vs_time_zoom.png", "best_cost_vs_iteration_zoom.png",
    "performance_profile_best_cost.png", "performance_profile_mean_cost.png",
    "top_view.png",
]


def best_after(psi0, final, iterations, k):
    """Best Ψ after k iterations of a run that decays geometrically."""
    k = min(k, iterations)
    return final + (psi0 - final) * 0.5 ** k


def write_results(root):
    os.makedirs(os.path.join(root, "traces"))
    os.makedirs(os.path.join(root, "ply"))
    with open(os.path.join(root, "summary.csv"), "w", newline="") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(HEADER)
        # A stale row, superseded by the later one for the same pair.
        writer.writerow([SMALL, "asker", 756, 999, 999, 999, 999, 999, 999, 0.1, 0.1, 9, 0.09, 1])
        for instance, runs in RUNS.items():
            for method, (psi0, final, n) in runs.items():
                at = [best_after(psi0, final, n, k) for k in (10, 25, 50, 100)]
                mean = sum(best_after(psi0, final, n, k) for k in range(1, 101)) / 100
                inliers = 0.5 if final < psi0 / 2 else 0.01
                seconds = 0.05 * n
                writer.writerow([instance, method, psi0] + at +
                                [final, mean, inliers, inliers + 0.05, seconds, seconds / n, 1])
                with open(os.path.join(root, "traces", "%s.%s.csv" % (instance, method)), "w") as t:
                    t.write("iteration,seconds,cost,best_cost,f,h,step,lambda\n")
                    for k in range(n + 1):
                        best = best_after(psi0, final, n, k)
                        t.write("%d,%.6f,%.10g,%.10g,%.10g,0,%s,0.001\n"
                                % (k, 0.05 * k, best * (1.01 if k % 3 == 2 else 1.0), best,
                                   2 * best, "none" if k == 0 else "step"))
    # PLYs: both methods on the large instance, only asker on the small one,
    # and stale files of a larger instance that is not in the summary: the
    # top view must pick the large one.
    for instance, methods in ((LARGE, ("asker", "irls")), (SMALL, ("asker",)),
                              ("synthetic-40-8000-o40", ("asker", "irls"))):
        for index, method in enumerate(methods):
            with open(os.path.join(root, "ply", "%s.%s.ply" % (instance, method)), "w") as p:
                cameras = [(6.0 * ((k % 3) - 1), 0.2 * k, 6.0 * ((k // 3) - 1)) for k in range(5)]
                points = [((j % 10) * 0.3 - 1.5 + 0.01 * index, 0.05 * (j % 7),
                           (j // 10) * 0.3 - 1.5) for j in range(100)]
                points.append((1e6, 1e6, 1e6))  # a far-away point the view must cope with
                p.write("ply\nformat ascii 1.0\nelement vertex %d\n"
                        "property float x\nproperty float y\nproperty float z\n"
                        "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                        "end_header\n" % (len(cameras) + len(points)))
                for c in cameras:
                    p.write("%g %g %g 0 255 0\n" % c)
                for q in points:
                    p.write("%g %g %g 255 255 255\n" % q)


def markdown_rows(path):
    rows = []
    with open(path) as f:
        for line in f:
            if line.startswith("| ") and not line.startswith("| instance"):
                rows.append([cell.strip() for cell in line.strip().strip("|").split("|")])
    return rows


class PlotResultsSmokeTest(unittest.TestCase):

    def run_plot(self, root, *extra):
        env = dict(os.environ, MPLBACKEND="Agg", MPLCONFIGDIR=os.path.join(root, "mpl"))
        return subprocess.run([sys.executable, PLOT, "--results", root] + list(extra),
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              universal_newlines=True, env=env, timeout=120)

    def test_figures_and_markdown(self):
        with tempfile.TemporaryDirectory() as root:
            write_results(root)
            img = os.path.join(root, "img")
            table = os.path.join(root, "docs", "results_table.md")
            proc = self.run_plot(root, "--out", img, "--markdown", table)
            self.assertEqual(proc.returncode, 0, proc.stdout + proc.stderr)
            self.assertIn("top_view.png (%s)" % LARGE, proc.stdout)

            for name in PNGS:
                path = os.path.join(img, name)
                self.assertTrue(os.path.isfile(path), name)
                self.assertGreater(os.path.getsize(path), 1000, name)
                with open(path, "rb") as f:
                    self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n", name)

            rows = markdown_rows(table)
            self.assertEqual([(r[0], r[1]) for r in rows],
                             [(i, m) for i in (SMALL, LARGE) for m in METHODS])
            for r in rows:
                self.assertEqual(len(r), 12, r)
            asker_small = rows[0]
            # Ψ0, Ψ@100 (the lowest of the instance, in bold), inliers, s/iter.
            self.assertEqual(asker_small[2], "756.0")
            self.assertEqual(asker_small[6], "**281.0**")
            self.assertEqual(asker_small[7], "50.00 %")
            self.assertEqual(asker_small[8], "55.00 %")
            self.assertEqual(asker_small[9], "1.50")
            self.assertEqual(asker_small[10], "0.0500")
            self.assertEqual(asker_small[11], "1")
            self.assertEqual(rows[1][6], "753.5")           # irls, not bold
            self.assertEqual(rows[3][6], "**2836.8**")      # asker on the large one
            self.assertEqual(sum("**" in r[6] for r in rows), 2)

    def test_missing_ply_of_requested_instance_fails_before_plotting(self):
        with tempfile.TemporaryDirectory() as root:
            write_results(root)
            img = os.path.join(root, "img")
            proc = self.run_plot(root, "--out", img, "--top_view_instance", SMALL)
            self.assertEqual(proc.returncode, 2, proc.stdout + proc.stderr)
            self.assertIn("%s.irls.ply" % SMALL, proc.stderr)
            self.assertFalse(os.path.exists(os.path.join(img, "best_cost_vs_time.png")))

    def test_missing_summary_fails(self):
        with tempfile.TemporaryDirectory() as root:
            proc = self.run_plot(root, "--out", os.path.join(root, "img"))
            self.assertEqual(proc.returncode, 2)
            self.assertIn("summary.csv", proc.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
