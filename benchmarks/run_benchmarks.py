#!/usr/bin/env python3
"""Benchmark driver: runs bundle_adjuster for every instance x method.

For each instance (the BAL problems Ladybug-49, Trafalgar-21, Trafalgar-39
when present, a set of synthetic ring scenes of growing size and outlier
fraction, and any city scenes asked for with --city) and each method it runs the example binary once, from the same
start, and collects

  OUT/traces/<instance>.<method>.csv  per-iteration trace (iteration, seconds,
                                      cost, best_cost, f, h, step, lambda)
  OUT/ply/<instance>.<method>.ply     final reconstruction (asker and irls)
  OUT/logs/<instance>.<method>.log    the binary's stdout and stderr
  OUT/summary.csv                     one row per instance x method
  OUT/manifest.json                   arguments and command lines

Method labels: gnc2, gnc3, gnc5 (and moo2, moo3, ...) run the binary's
"gnc" ("moo") with --gnc_levels=2/3/5; the label replaces the method field
of the summary row. Any other label is passed to --method as is.

Examples:
  python3 benchmarks/run_benchmarks.py --quick
  python3 benchmarks/run_benchmarks.py --skip_bal --methods=asker,irls
  python3 benchmarks/run_benchmarks.py --synthetic 20x2000x30,40x8000x40
  python3 benchmarks/run_benchmarks.py --skip_bal --synthetic= \
      --city 31843x4.1x650x30,36455x3.22x1736x30

Only the Python standard library is needed. Exits non-zero (after showing
the binary's stderr) if a run fails.
"""

import argparse
import csv
import json
import os
import re
import shlex
import subprocess
import sys
import tempfile
import time

SUMMARY_HEADER = [
    "instance", "method", "cost_0", "cost_10", "cost_25", "cost_50",
    "cost_100", "best_cost", "mean_cost", "inliers_0577", "inliers_1",
    "seconds", "seconds_per_iteration", "threads",
]

DEFAULT_METHODS = "asker,asker_paper,asker_reference,irls,gnc2,gnc3,gnc5,moo,mhq,ceres"

# (cameras, points, outlier percent): growing size and outlier fraction.
# 30x4000 has about 72k observations, a little more than Trafalgar-39.
DEFAULT_SYNTHETIC = "10x500x20,20x2000x30,30x4000x40"

# name -> path relative to --bal_dir
BAL_INSTANCES = [
    ("ladybug-49", "ladybug/problem-49-7776-pre.txt.bz2"),
    ("trafalgar-21", "trafalgar/problem-21-11315-pre.txt.bz2"),
    ("trafalgar-39", "trafalgar/problem-39-18060-pre.txt.bz2"),
]

PLY_METHODS = "asker,irls"


def log(message):
    print(message, file=sys.stderr, flush=True)


def parse_synthetic(spec):
    """'10x500x20,20x2000x30' -> [(10, 500, 20.0), (20, 2000, 30.0)]."""
    scenes = []
    for item in spec.split(","):
        item = item.strip()
        if not item:
            continue
        match = re.fullmatch(r"(\d+)x(\d+)x(\d+(?:\.\d+)?)", item)
        if match is None:
            raise argparse.ArgumentTypeError(
                "bad synthetic scene '%s': expected CAMERASxPOINTSxOUTLIER_PERCENT, "
                "e.g. 20x2000x30" % item)
        cameras, points, percent = int(match.group(1)), int(match.group(2)), float(match.group(3))
        if cameras < 2 or points < 1 or not 0.0 <= percent < 100.0:
            raise argparse.ArgumentTypeError(
                "bad synthetic scene '%s': need >= 2 cameras, >= 1 point, "
                "0 <= outliers < 100 %%" % item)
        scenes.append((cameras, points, percent))
    return scenes


def synthetic_name(cameras, points, percent):
    return "synthetic-%d-%d-o%s" % (cameras, points, ("%g" % percent).replace(".", "p"))


def parse_city(spec):
    """'31843x4.1x650x30' -> [(31843, 4.1, 650.0, 30.0)]: city scenes
    OBSERVATIONSxMEAN_TRACK_LENGTHxOBSERVATIONS_PER_CAMERAxOUTLIER_PERCENT."""
    scenes = []
    number = r"(\d+(?:\.\d+)?)"
    for item in spec.split(","):
        item = item.strip()
        if not item:
            continue
        match = re.fullmatch(r"(\d+)x%sx%sx%s" % (number, number, number), item)
        if match is None:
            raise argparse.ArgumentTypeError(
                "bad city scene '%s': expected OBSERVATIONSxTRACK_LENGTHxOBS_PER_CAMERAx"
                "OUTLIER_PERCENT, e.g. 31843x4.1x650x30" % item)
        observations = int(match.group(1))
        track, per_camera, percent = (float(match.group(i)) for i in (2, 3, 4))
        if observations < 3 or not 2.0 <= track <= 20.0 or per_camera <= 0.0 \
                or not 0.0 <= percent < 100.0:
            raise argparse.ArgumentTypeError(
                "bad city scene '%s': need >= 3 observations, 2 <= track length <= 20, "
                "observations per camera > 0, 0 <= outliers < 100 %%" % item)
        scenes.append((observations, track, per_camera, percent))
    return scenes


def city_name(observations, track, per_camera, percent):
    def g(x):
        return ("%g" % x).replace(".", "p")
    return "city-%d-t%s-c%s-o%s" % (observations, g(track), g(per_camera), g(percent))


def split_method(label):
    """Label -> (binary method, extra flags). gnc5 -> ('gnc', ['--gnc_levels=5'])."""
    match = re.fullmatch(r"(gnc|moo)(\d+)", label)
    if match is not None:
        levels = int(match.group(2))
        if levels < 1:
            raise ValueError("bad method label '%s': levels must be >= 1" % label)
        return match.group(1), ["--gnc_levels=%d" % levels]
    if label == "asker_floor0":  # every scale at s0 (before initial_weight_floor)
        return "asker", ["--initial_weight_floor=0"]
    if label == "asker_last":  # the s = 0 phase from the graduation's last iterate
        return "asker", ["--final_phase_from_best=0"]
    if label == "asker_stationary":  # graduation ends when the filter stalls
        return "asker", ["--graduation_stationary_tolerance=1e-6"]
    return label, []


def parse_args(argv):
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--binary", default="build/examples/bundle_adjuster",
                        help="the bundle_adjuster example binary")
    parser.add_argument("--bal_dir", default="../shared/data/bal",
                        help="folder with ladybug/ and trafalgar/ (skipped if absent)")
    parser.add_argument("--out", default="results", help="output folder")
    parser.add_argument("--methods", default=DEFAULT_METHODS,
                        help="comma-separated method labels")
    parser.add_argument("--num_iterations", type=int, default=100)
    parser.add_argument("--num_threads", type=int, default=1)
    parser.add_argument("--synthetic", default=DEFAULT_SYNTHETIC,
                        help="comma-separated synthetic scenes CAMERASxPOINTSxOUTLIER_PERCENT "
                             "(empty: none)")
    parser.add_argument("--city", default="",
                        help="comma-separated city scenes (examples/bal/city_scene.h) "
                             "OBSERVATIONSxTRACK_LENGTHxOBS_PER_CAMERAxOUTLIER_PERCENT, "
                             "e.g. 31843x4.1x650x30 (empty: none)")
    parser.add_argument("--city_perturbation_scale", type=float, default=1.0,
                        help="city scenes: one factor on the generator's three initial-guess "
                             "perturbations (camera rotation 0.01 rad, camera translation "
                             "0.1 m, points 0.1 m)")
    parser.add_argument("--synthetic_noise", type=float, default=0.3,
                        help="pixel noise (std) of the synthetic and city scenes")
    parser.add_argument("--seed", type=int, default=42,
                        help="seed of the synthetic and city scenes")
    parser.add_argument("--quick", action="store_true",
                        help="smoke run: 10 iterations, only the smallest synthetic scene "
                             "(and the smallest city scene, if any), no BAL")
    parser.add_argument("--skip_bal", action="store_true", help="run no BAL instance")
    parser.add_argument("--instances", default="",
                        help="comma-separated instance names to run (default: all)")
    parser.add_argument("--ply_methods", default=PLY_METHODS,
                        help="methods whose final reconstruction is written as PLY")
    parser.add_argument("--fresh", action="store_true",
                        help="start OUT/summary.csv empty (default: keep the rows of "
                             "instance x method pairs that are not re-run)")
    parser.add_argument("--keep_going", action="store_true",
                        help="after a failed run, go on with the others (still exit non-zero)")
    parser.add_argument("--timeout", type=float, default=0,
                        help="seconds per run before it counts as failed (0: none)")
    parser.add_argument("--dry_run", action="store_true", help="print the commands only")
    parser.add_argument("--extra", default="",
                        help="extra flags for every run, e.g. '--camera_model=bal'")
    args = parser.parse_args(argv)

    try:
        args.scenes = parse_synthetic(args.synthetic)
    except argparse.ArgumentTypeError as e:
        parser.error(str(e))
    try:
        args.city_scenes = parse_city(args.city)
    except argparse.ArgumentTypeError as e:
        parser.error(str(e))
    if not (args.city_perturbation_scale >= 0.0):
        parser.error("--city_perturbation_scale must be >= 0")
    args.method_list = [m.strip() for m in args.methods.split(",") if m.strip()]
    if not args.method_list:
        parser.error("--methods is empty")
    if len(set(args.method_list)) != len(args.method_list):
        parser.error("--methods lists a method twice")
    try:
        for m in args.method_list:
            split_method(m)
    except ValueError as e:
        parser.error(str(e))
    if args.quick:
        args.num_iterations = 10
        args.skip_bal = True
        if args.scenes:
            args.scenes = [min(args.scenes, key=lambda s: (s[0] * s[1], s[2]))]
        if args.city_scenes:
            args.city_scenes = [min(args.city_scenes, key=lambda s: (s[0], s[3]))]
    if args.num_iterations < 0:
        parser.error("--num_iterations must be >= 0")
    if args.num_threads < 1:
        parser.error("--num_threads must be >= 1")
    args.ply_set = {m.strip() for m in args.ply_methods.split(",") if m.strip()}
    args.instance_filter = {i.strip() for i in args.instances.split(",") if i.strip()}
    return args


def collect_instances(args):
    """[(name, [flags])] in run order: BAL first, then synthetic, then city."""
    instances = []
    if args.skip_bal:
        log("BAL instances skipped (--skip_bal%s)" % (" / --quick" if args.quick else ""))
    elif not os.path.isdir(args.bal_dir):
        log("BAL instances skipped: folder %s not found" % args.bal_dir)
    else:
        for name, relative in BAL_INSTANCES:
            path = os.path.join(args.bal_dir, relative)
            if os.path.isfile(path):
                instances.append((name, ["--input=%s" % path]))
            else:
                log("%s skipped: %s not found" % (name, path))
    for cameras, points, percent in args.scenes:
        instances.append((synthetic_name(cameras, points, percent), [
            "--synthetic",
            "--synthetic_cameras=%d" % cameras,
            "--synthetic_points=%d" % points,
            "--synthetic_outliers=%g" % (percent / 100.0),
            "--synthetic_noise=%g" % args.synthetic_noise,
            "--seed=%d" % args.seed,
        ]))
    k = args.city_perturbation_scale
    for observations, track, per_camera, percent in args.city_scenes:
        flags = [
            "--synthetic_scene=city",
            "--city_observations=%d" % observations,
            "--city_track_length=%g" % track,
            "--city_observations_per_camera=%g" % per_camera,
            "--synthetic_outliers=%g" % (percent / 100.0),
            "--synthetic_noise=%g" % args.synthetic_noise,
            "--seed=%d" % args.seed,
        ]
        if k != 1.0:  # the binary's defaults otherwise (an older binary needs no new flag)
            flags += [
                "--city_camera_rotation_perturbation=%.10g" % (0.01 * k),
                "--city_camera_translation_perturbation=%.10g" % (0.1 * k),
                "--city_point_perturbation=%.10g" % (0.1 * k),
            ]
        instances.append((city_name(observations, track, per_camera, percent), flags))
    if args.instance_filter:
        known = {name for name, _ in instances}
        for name in sorted(args.instance_filter - known):
            log("--instances: %s is not among the available instances (%s)"
                % (name, ", ".join(sorted(known)) or "none"))
        instances = [i for i in instances if i[0] in args.instance_filter]
    return instances


def read_rows(path):
    if not os.path.isfile(path):
        return []
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames is None:
            return []
        if reader.fieldnames[:2] != ["instance", "method"]:
            raise RuntimeError("%s: unexpected header %s" % (path, reader.fieldnames))
        return list(reader)


def write_rows(path, rows):
    fields = list(SUMMARY_HEADER)
    for row in rows:  # keep columns a newer binary may add
        fields += [k for k in row if k not in fields and k is not None]
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore", restval="",
                                lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow(row)
    os.replace(tmp, path)


def show_failure(label, command, proc_stdout, proc_stderr, log_path):
    log("FAILED: %s" % label)
    log("  command: %s" % " ".join(shlex.quote(c) for c in command))
    stderr = (proc_stderr or "").strip()
    if stderr:
        log("  stderr:\n" + "\n".join("    " + line for line in stderr.splitlines()[-40:]))
    else:
        tail = (proc_stdout or "").strip().splitlines()[-15:]
        log("  (no stderr; last lines of stdout)\n" + "\n".join("    " + l for l in tail))
    log("  full output: %s" % log_path)


def run_one(args, command, label, log_path):
    """Runs command; returns (ok, stdout, stderr, wall seconds)."""
    start = time.monotonic()
    try:
        proc = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              universal_newlines=True,
                              timeout=args.timeout if args.timeout > 0 else None)
        out, err, rc = proc.stdout, proc.stderr, proc.returncode
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
        err = (e.stderr.decode() if isinstance(e.stderr, bytes) else (e.stderr or ""))
        err += "\nrun_benchmarks.py: timed out after %g s" % args.timeout
        rc = -1
    except OSError as e:
        out, err, rc = "", "run_benchmarks.py: cannot run %s: %s" % (command[0], e), -1
    wall = time.monotonic() - start
    with open(log_path, "w") as f:
        f.write("$ %s\n" % " ".join(shlex.quote(c) for c in command))
        f.write(out)
        if err:
            f.write("\n--- stderr ---\n" + err)
        f.write("\n--- exit code %d, %.2f s wall ---\n" % (rc, wall))
    if rc != 0:
        err = (err or "").rstrip() + ("\n(exit code %d)" % rc)
    return rc == 0, out, err, wall


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    binary = args.binary
    if not args.dry_run and not (os.path.isfile(binary) and os.access(binary, os.X_OK)):
        log("run_benchmarks.py: binary %s not found or not executable; build it with\n"
            "  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release && "
            "cmake --build build --target bundle_adjuster\n"
            "or pass --binary=PATH" % binary)
        return 2

    instances = collect_instances(args)
    if not instances:
        log("run_benchmarks.py: no instance to run")
        return 2

    out = args.out
    traces_dir = os.path.join(out, "traces")
    ply_dir = os.path.join(out, "ply")
    logs_dir = os.path.join(out, "logs")
    summary_path = os.path.join(out, "summary.csv")
    if not args.dry_run:
        for d in (out, traces_dir, ply_dir, logs_dir):
            os.makedirs(d, exist_ok=True)

    rows = [] if args.fresh else read_rows(summary_path)
    if args.fresh and not args.dry_run:
        write_rows(summary_path, rows)  # header only, even if the first run fails
    runs = [(name, flags, m) for name, flags in instances for m in args.method_list]
    manifest = {
        "started": time.strftime("%Y-%m-%d %H:%M:%S"),
        "argv": sys.argv[1:] if argv is None else list(argv),
        "binary": os.path.abspath(binary),
        "num_iterations": args.num_iterations,
        "num_threads": args.num_threads,
        "methods": args.method_list,
        "instances": [name for name, _ in instances],
        "city_perturbation_scale": args.city_perturbation_scale,
        "runs": [],
    }
    extra = shlex.split(args.extra)

    failures = 0
    done = 0
    total_start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="run_benchmarks.") as tmp:
        for index, (name, flags, label) in enumerate(runs, start=1):
            method, method_flags = split_method(label)
            trace = os.path.join(traces_dir, "%s.%s.csv" % (name, label))
            row_csv = os.path.join(tmp, "%d.csv" % index)
            command = [binary] + flags + [
                "--method=%s" % method,
                "--num_iterations=%d" % args.num_iterations,
                "--num_threads=%d" % args.num_threads,
                "--instance=%s" % name,
                "--csv=%s" % trace,
                "--summary_csv=%s" % row_csv,
            ] + method_flags + extra
            ply = os.path.join(ply_dir, "%s.%s.ply" % (name, label))
            if label in args.ply_set:
                command.append("--final_ply=%s" % ply)
            manifest["runs"].append({"instance": name, "method": label, "command": command})
            prefix = "[%d/%d] %s %s" % (index, len(runs), name, label)
            if args.dry_run:
                print(" ".join(shlex.quote(c) for c in command))
                continue

            log_path = os.path.join(logs_dir, "%s.%s.log" % (name, label))
            done += 1
            for stale in (trace, row_csv, ply):
                if os.path.exists(stale):
                    os.remove(stale)
            ok, stdout, stderr, wall = run_one(args, command, prefix, log_path)
            new_rows = read_rows(row_csv) if ok else []
            if ok and len(new_rows) != 1:
                ok = False
                stderr = (stderr or "") + "\nrun_benchmarks.py: expected 1 summary row, got %d" % len(new_rows)
            if not ok:
                failures += 1
                log("%s ... failed after %.1f s" % (prefix, wall))
                show_failure(prefix, command, stdout, stderr, log_path)
                if not args.keep_going:
                    break
                continue
            row = new_rows[0]
            row["method"] = label
            rows = [r for r in rows if (r["instance"], r["method"]) != (name, label)]
            rows.append(row)
            write_rows(summary_path, rows)
            log("%s ... %.1f s, final cost %.1f (wall %.1f s)"
                % (prefix, float(row["seconds"]), float(row["best_cost"]), wall))

    manifest["finished"] = time.strftime("%Y-%m-%d %H:%M:%S")
    manifest["failures"] = failures
    if not args.dry_run:
        with open(os.path.join(out, "manifest.json"), "w") as f:
            json.dump(manifest, f, indent=1)
        log("%d of %d runs done, %d failed, %.1f s in all; summary in %s"
            % (done, len(runs), failures, time.monotonic() - total_start, summary_path))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
