#!/usr/bin/env python3
"""Tests of scripts/plot_stereo.py on a tiny hand-made stereo_demo CSV.

Writes 8-bit grey disparity PNGs (disparity x 4, as stereo_demo writes them)
and a CSV with stereo_demo's header into a temporary folder: two scenes, two
starts, a stale row that a later one must supersede, and PNG paths that only
resolve next to the CSV. Checks the row reading (last row wins, keys in the
CSV's order), the PNG lookup, that the program writes one disparity figure
and one objective chart per start as real PNGs, and that an empty CSV is an
error with a message. Needs numpy, matplotlib and Pillow (Debian:
python3-matplotlib pulls python3-pil), not the C++ binaries or ../shared.
"""

import csv
import importlib.util
import os
import subprocess
import sys
import tempfile
import unittest

SCRIPTS = os.environ.get(
    "CERES_ASKER_SCRIPTS_DIR",
    os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
PLOT = os.path.join(SCRIPTS, "plot_stereo.py")

HEADER = ("scene,method,width,height,num_candidates,eta,tau_data,tau_reg,"
          "smoothness_weight,init,initial_cost,final_cost,last_cost,bad_pixel_rate,"
          "seconds,iterations,threads,termination,disparity_png,gt_png").split(",")
SCENES = ["synthetic-a", "synthetic-b"]
METHODS = ["init", "gnc", "moo", "irls", "asker"]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def load_module():
    spec = importlib.util.spec_from_file_location("plot_stereo", PLOT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def write_png(path, disparity):
    import numpy as np
    from PIL import Image
    Image.fromarray(np.clip(disparity * 4.0, 0, 255).astype(np.uint8), "L").save(path)


def write_inputs(root):
    """The CSV path; PNGs are written next to it but named in the CSV by a
    path that does not exist (as after moving the output folder)."""
    import numpy as np
    rows = []
    y, x = np.mgrid[0:24, 0:32]
    for s, scene in enumerate(SCENES):
        truth = 10.0 + 20.0 * (x > 16) + s
        write_png(os.path.join(root, "%s_gt.png" % scene), truth)
        for init in ("best", "constant"):
            for m, method in enumerate(METHODS):
                name = "%s_%s_%s.png" % (scene, init, method)
                write_png(os.path.join(root, name), truth + (m % 3) * (y % 2))
                rows.append({
                    "scene": scene, "method": method, "width": 32, "height": 24,
                    "num_candidates": 3, "eta": 4, "tau_data": 2, "tau_reg": 2,
                    "smoothness_weight": 1, "init": init, "initial_cost": 1000.0,
                    "final_cost": 1000.0 - 10.0 * m - s, "last_cost": 1000.0 - 10.0 * m,
                    "bad_pixel_rate": 0.05 * (5 - m), "seconds": 0.1, "iterations": 150,
                    "threads": 1, "termination": "NO_CONVERGENCE",
                    "disparity_png": os.path.join("/nonexistent/moved", name),
                    "gt_png": os.path.join("/nonexistent/moved", "%s_gt.png" % scene)})
    # A stale first run of ASKER on the first scene, superseded by the later
    # row with the same (scene, init, method).
    stale = dict(rows[4], final_cost=5555.0)
    rows.insert(0, stale)
    path = os.path.join(root, "stereo.csv")
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=HEADER, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    return path


class PlotStereoTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.root = self.tmp.name
        self.csv = write_inputs(self.root)
        self.module = load_module()

    def tearDown(self):
        self.tmp.cleanup()

    def test_reads_last_row_per_run_in_csv_order(self):
        runs = self.module.read_rows([self.csv])
        self.assertEqual(list(runs), [(s, i) for s in SCENES for i in ("best", "constant")])
        first = runs[(SCENES[0], "best")]
        self.assertEqual(sorted(first), sorted(METHODS))
        self.assertEqual(float(first["asker"]["final_cost"]), 960.0)

    def test_finds_png_next_to_the_csv(self):
        runs = self.module.read_rows([self.csv])
        row = runs[(SCENES[1], "constant")]["gnc"]
        found = self.module.find_png(row, "disparity_png")
        self.assertEqual(os.path.realpath(found),
                         os.path.realpath(os.path.join(self.root, "%s_constant_gnc.png" % SCENES[1])))
        self.assertIsNone(self.module.find_png(dict(row, disparity_png="absent.png"),
                                               "disparity_png"))

    def test_orders_methods_like_the_paper(self):
        self.assertEqual(self.module.ordered_methods({"asker", "zeta", "init", "gnc"}),
                         ["init", "gnc", "asker", "zeta"])

    def test_writes_both_figures_per_start(self):
        out = os.path.join(self.root, "img")
        result = subprocess.run([sys.executable, PLOT, "--csv", self.csv, "--out", out],
                                capture_output=True, text=True, timeout=120)
        self.assertEqual(result.returncode, 0, result.stderr)
        for init in ("best", "constant"):
            for kind in ("disparities", "objectives"):
                path = os.path.join(out, "stereo_%s_%s.png" % (kind, init))
                self.assertTrue(os.path.isfile(path), path)
                with open(path, "rb") as f:
                    self.assertEqual(f.read(8), PNG_SIGNATURE, path)
                self.assertGreater(os.path.getsize(path), 2000, path)
                self.assertIn("wrote %s" % path, result.stdout)

    def test_empty_csv_is_an_error(self):
        empty = os.path.join(self.root, "empty.csv")
        with open(empty, "w") as f:
            f.write(",".join(HEADER) + "\n")
        result = subprocess.run([sys.executable, PLOT, "--csv", empty, "--out",
                                 os.path.join(self.root, "none")],
                                capture_output=True, text=True, timeout=120)
        self.assertEqual(result.returncode, 1)
        self.assertIn("no rows", result.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.root, "none")))


if __name__ == "__main__":
    unittest.main()
