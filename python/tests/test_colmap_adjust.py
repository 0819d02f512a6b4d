"""colmap_bundle_adjust against the C++ colmap::RunAdjustment (the runner
colmap_adjuster runs) on generated models: the same model, per-observation
arrays, costs and trace; against the colmap_adjuster program itself when a
C++ build of it is found; the robust story; argument and model errors;
Ctrl-C."""
import csv
import glob
import os
import re
import subprocess

import numpy as np
import pytest

import ceres_asker
from ceres_asker import _core
from conftest import REPO, shared_file
from test_colmap import assert_same_model

CORRUPTION = dict(outlier_fraction=0.3, rotation_perturbation=0.01,
                  translation_perturbation=0.005, point_perturbation=0.005, seed=5)


def corrupted(num_points=120, **kw):
    """A generated model with 30 % gross outliers and a perturbed start."""
    opts = dict(CORRUPTION)
    opts.update(kw)
    model = ceres_asker.synthetic_colmap_model(num_points=num_points)
    return ceres_asker.corrupt_colmap_model(model, **opts)


def raw(model):
    return {k: dict(model[k]) for k in ("cameras", "images", "points")}


def reference(model, method, tau=2.0, max_iterations=40, initial_scale=-1.0):
    """colmap::RunAdjustment itself (no interrupt check), on the same model."""
    return _core.colmap_bundle_adjust(raw(model), method, tau, 1.0, max_iterations,
                                      initial_scale, 1, True, False, True, True,
                                      True, False, True)


@pytest.mark.parametrize("method", ["asker", "irls", "gnc", "moo", "ceres",
                                    "ceres_trivial", "ceres_soft_l1"])
def test_colmap_bundle_adjust_is_the_cpp_runner(method):
    model, _ = corrupted()
    r = ceres_asker.colmap_bundle_adjust(model, method=method, tau=2.0,
                                         max_iterations=40)
    ref = reference(model, method)
    assert r.initial_cost == ref["initial_cost"]
    assert r.num_iterations == ref["num_iterations"] > 0
    for key in ("outliers", "observation_image_id", "observation_point2D_idx",
                "observation_point3D_id"):
        np.testing.assert_array_equal(r[key], ref[key], err_msg=key)
    if method in ("asker", "irls", "gnc", "moo"):
        # ceres_asker's own step solver: bit for bit
        assert r.cost == ref["cost"]
        assert_same_model(r.model, ceres_asker._colmap._model(ref))
        for key in ("residual_norms", "weights"):
            np.testing.assert_array_equal(r[key], ref[key], err_msg=key)
        np.testing.assert_array_equal(r.summary.trace.cost,
                                      ref["summary"]["trace"]["cost"])
    else:
        # Ceres' own solves are not bit-reproducible here: two identical
        # reference runs of 'ceres' differed in the 15th digit of the cost
        # (its sparse Schur path; threaded BLAS), so these compare closely.
        # The trivial loss's costs reach 1e29 on the way, which magnifies
        # those differences to ~1e-9 relative in the points.
        assert r.cost == pytest.approx(ref["cost"], rel=1e-9)
        np.testing.assert_allclose(r.model.points.xyz, ref["points"]["xyz"], rtol=1e-6,
                                   atol=1e-9)
        for key in ("residual_norms", "weights"):
            np.testing.assert_allclose(r[key], ref[key], rtol=1e-6, atol=1e-9,
                                       err_msg=key)
        np.testing.assert_allclose(r.summary.trace.cost, ref["summary"]["trace"]["cost"],
                                   rtol=1e-8)
    np.testing.assert_array_equal(r.inliers, ~r.outliers)
    assert r.success and r.cost <= r.initial_cost
    assert r.termination.split(":")[0] == r.summary.termination
    # the adjusted model is a new one: the input holds the start
    assert not np.array_equal(r.model.points.xyz, model.points.xyz)
    k = r.residual_norms.size
    assert k == model.points.track_image_id.size  # one per track element
    np.testing.assert_array_equal(r.outliers, r.residual_norms >= 2.0)


def test_asker_recovers_the_cameras_where_the_trivial_loss_does_not():
    # As the C++ story test: the reference is the least-squares adjustment
    # of the clean model, the corrupted copy starts from it.
    clean = ceres_asker.colmap_bundle_adjust(
        ceres_asker.synthetic_colmap_model(num_points=250),
        method="ceres_trivial").model
    model, is_outlier = ceres_asker.corrupt_colmap_model(clean, **CORRUPTION)
    asker = ceres_asker.colmap_bundle_adjust(model, method="asker", tau=2.0)
    trivial = ceres_asker.colmap_bundle_adjust(model, method="ceres_trivial", tau=2.0)

    def max_rotation_error_deg(m):
        dots = np.abs(np.sum(m.images.qvec * clean.images.qvec, axis=1))
        return np.degrees(2 * np.arccos(np.clip(dots, 0, 1))).max()
    assert max_rotation_error_deg(asker.model) < 0.1
    assert max_rotation_error_deg(trivial.model) > 0.1
    # the flags are the injected outliers
    assert np.mean(asker.outliers == is_outlier) > 0.95
    assert asker.weights[asker.outliers].max() == 0.0
    assert "Residual blocks" in asker.summary.full_report()
    assert "asker" in asker.summary.brief_report()


def test_the_result_is_a_model_write_colmap_writes(workdir):
    model, _ = corrupted(num_points=60)
    r = ceres_asker.colmap_bundle_adjust(model, max_iterations=10)
    ceres_asker.write_colmap(workdir / "out", r.model, format="bin")
    assert_same_model(ceres_asker.read_colmap(workdir / "out"), r.model)
    # everything but the adjusted numbers is the input's
    np.testing.assert_array_equal(r.model.images.image_id, model.images.image_id)
    np.testing.assert_array_equal(r.model.points.track_offsets,
                                  model.points.track_offsets)
    np.testing.assert_array_equal(r.model.images.points2D_xy, model.images.points2D_xy)


def test_the_problem_options_reach_the_runner():
    model, _ = corrupted(num_points=60)
    # held extrinsics: the poses do not move, the points do
    r = ceres_asker.colmap_bundle_adjust(model, refine_extrinsics=False,
                                         max_iterations=10)
    # (quaternions come back normalised: equal to round-off)
    np.testing.assert_allclose(r.model.images.qvec, model.images.qvec, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(r.model.images.tvec, model.images.tvec)
    assert not np.array_equal(r.model.points.xyz, model.points.xyz)
    # the principal point is held by default and refined on request
    held = ceres_asker.colmap_bundle_adjust(model, max_iterations=10)
    moved = ceres_asker.colmap_bundle_adjust(model, refine_principal_point=True,
                                             max_iterations=10)
    assert held.cost != moved.cost
    # s0: the library's default 5 and an explicit 5 are the same run
    # (on this easy start the runs meet after one step: the first f shows s0)
    trace = lambda r: r.summary.trace.f
    five = ceres_asker.colmap_bundle_adjust(model, initial_scale=5.0, max_iterations=10)
    np.testing.assert_array_equal(trace(five), trace(held))
    one = ceres_asker.colmap_bundle_adjust(model, initial_scale=1.0, max_iterations=10)
    assert not np.array_equal(trace(one), trace(held))


@pytest.mark.parametrize("method", ["asker", "ceres_trivial"])
def test_the_linear_solver_reaches_the_runner(method):
    model, _ = corrupted(num_points=80)
    runs = {}
    for solver in ("SPARSE_SCHUR", "dense_schur", "SPARSE_NORMAL_CHOLESKY", "ITERATIVE_SCHUR"):
        r = ceres_asker.colmap_bundle_adjust(model, method=method, tau=2.0,
                                             max_iterations=20, linear_solver=solver)
        assert r.summary.linear_solver_type == solver.upper()
        runs[solver.upper()] = r.cost
    base = runs["SPARSE_SCHUR"]
    assert runs["DENSE_SCHUR"] == pytest.approx(base, rel=1e-6)
    assert runs["SPARSE_NORMAL_CHOLESKY"] == pytest.approx(base, rel=1e-6)
    assert runs["ITERATIVE_SCHUR"] == pytest.approx(base, rel=1e-2)
    # The same run as the C++ runner given that solver (the reference path).
    r = ceres_asker.colmap_bundle_adjust(model, method=method, tau=2.0, max_iterations=20,
                                         linear_solver="CGNR")
    ref = _core.colmap_bundle_adjust(raw(model), method, 2.0, 1.0, 20, -1.0, 1, True,
                                     False, True, True, True, False, True,
                                     linear_solver="CGNR", preconditioner="JACOBI")
    assert r.cost == pytest.approx(ref["cost"], rel=1e-9)
    assert r.summary.linear_solver_type == "CGNR"


@pytest.mark.parametrize("kw,message", [
    (dict(linear_solver="CGNR", preconditioner="SCHUR_JACOBI"), "SCHUR_JACOBI.*CGNR"),
    (dict(linear_solver="FAST_SCHUR"), "`linear_solver` must be a Ceres linear solver"),
    (dict(preconditioner="MAGIC"), "`preconditioner` must be a Ceres preconditioner"),
])
def test_a_linear_solver_it_cannot_run_is_refused(kw, message):
    model, _ = corrupted(num_points=40)
    with pytest.raises(ValueError, match=message):
        ceres_asker.colmap_bundle_adjust(model, **kw)


def test_filter_outliers_removes_the_flagged_observations(workdir):
    model, _ = corrupted()
    kept = ceres_asker.colmap_bundle_adjust(model, tau=2.0, max_iterations=40)
    r = ceres_asker.colmap_bundle_adjust(model, tau=2.0, max_iterations=40,
                                         filter_outliers=True)
    assert kept.num_observations_removed == 0 and kept.num_points_removed == 0
    # the same solve; the arrays are the adjusted model's before the removal
    assert r.cost == kept.cost
    np.testing.assert_array_equal(r.outliers, kept.outliers)
    k = model.points.track_image_id.size
    assert r.model.points.track_image_id.size == k - r.num_observations_removed
    assert r.num_observations_removed >= r.outliers.sum() > 0
    assert (model.points.point3D_id.size - r.model.points.point3D_id.size
            == r.num_points_removed)
    assert np.all(np.diff(r.model.points.track_offsets) >= 2)
    # the filtered model is consistent: it adjusts and writes
    again = ceres_asker.colmap_bundle_adjust(r.model, tau=2.0, max_iterations=1)
    assert again.residual_norms.size == k - r.num_observations_removed
    ceres_asker.write_colmap(workdir / "filtered", r.model)  # consistent


def inconsistent(model):
    m = raw(model)
    m["points"]["track_image_id"] = m["points"]["track_image_id"].copy()
    m["points"]["track_image_id"][3] = 999999
    return m


@pytest.mark.parametrize("kw,message", [
    (dict(method="trf"), r"unknown method 'trf' \(expected asker, irls"),
    (dict(method=3), r"`method` must be one of"),
    (dict(tau=0.0), r"tau must be a positive number of pixels, got 0"),
    (dict(tau=float("nan")), r"tau must be a positive number"),
    (dict(tau="x"), r"`tau` and `soft_l1_scale` must be numbers"),
    (dict(soft_l1_scale=0.0), r"soft_l1_scale must be > 0"),
    (dict(num_threads=0), r"num_threads must be >= 1"),
    (dict(num_threads=1.5), r"num_threads"),
    (dict(max_iterations=-1), r"max_iterations"),
    (dict(initial_scale=-1.0), r"initial_scale"),
    (dict(initial_scale="a"), r"`initial_scale` must be None or a finite number"),
])
def test_colmap_bundle_adjust_refuses_bad_options(kw, message):
    model, _ = corrupted(num_points=30)
    with pytest.raises(ValueError, match=message):
        ceres_asker.colmap_bundle_adjust(model, **kw)


def test_colmap_bundle_adjust_refuses_an_inconsistent_model():
    model, _ = corrupted(num_points=30)
    with pytest.raises(ValueError, match=r"999999"):
        ceres_asker.colmap_bundle_adjust(inconsistent(model))
    with pytest.raises(ValueError, match=r"`model` must be read_colmap's Bunch"):
        ceres_asker.colmap_bundle_adjust({"cameras": {}})
    bad = raw(model)
    bad["images"]["qvec"] = bad["images"]["qvec"][:, :3]
    with pytest.raises(ValueError, match=r"model.images.qvec: wrong shape"):
        ceres_asker.colmap_bundle_adjust(bad)


def test_corrupt_colmap_model_is_deterministic_and_checked():
    model = ceres_asker.synthetic_colmap_model(num_points=40)
    a, out_a = ceres_asker.corrupt_colmap_model(model, seed=3)
    b, out_b = ceres_asker.corrupt_colmap_model(model, seed=3)
    assert_same_model(a, b)
    np.testing.assert_array_equal(out_a, out_b)
    assert abs(out_a.mean() - 0.3) < 0.01 and out_a.dtype == bool
    moved = np.any(a.images.points2D_xy != model.images.points2D_xy, axis=1)
    assert moved.sum() == out_a.sum()  # each outlier moves one 2-d point
    with pytest.raises(ValueError, match="outlier_fraction"):
        ceres_asker.corrupt_colmap_model(model, outlier_fraction=1.5)


def test_ctrl_c_stops_colmap_bundle_adjust_with_the_best_iterate(ctrl_c_after_iteration_1):
    model, _ = corrupted(num_points=2500)
    with pytest.raises(KeyboardInterrupt) as info:
        ceres_asker.colmap_bundle_adjust(model, method="asker", tau=2.0,
                                         max_iterations=10 ** 6,
                                         callback=ctrl_c_after_iteration_1)
    r = info.value.result
    assert r.summary.termination == "USER_FAILURE"
    assert 0 < r.summary.num_iterations and r.cost <= r.initial_cost
    assert r.cost == pytest.approx(np.min(r.summary.trace.best_cost))
    # r.model holds that iterate: its cost under the method's own kernel
    # (ASKER's final cost is the smooth truncated cost at tau) is r.cost
    again = ceres_asker.colmap_bundle_adjust(r.model, method="irls", tau=2.0,
                                             max_iterations=1)
    assert again.initial_cost == pytest.approx(r.cost, rel=1e-9)


# --- the colmap_adjuster program -------------------------------------------

def colmap_adjuster():
    """The C++ program, from $CERES_ASKER_COLMAP_ADJUSTER or the newest one
    in a build folder of the repository; the test skips without one."""
    path = os.environ.get("CERES_ASKER_COLMAP_ADJUSTER")
    found = [path] if path else glob.glob(str(REPO / "build*" / "examples" / "colmap"
                                               / "colmap_adjuster"))
    found = [p for p in found if os.access(p, os.X_OK)]
    if not found:
        pytest.skip("no colmap_adjuster build (set CERES_ASKER_COLMAP_ADJUSTER)")
    return max(found, key=os.path.getmtime)


@pytest.mark.parametrize("method,filter_outliers", [("asker", False),
                                                    ("ceres_trivial", False),
                                                    ("asker", True)])
def test_against_the_colmap_adjuster_program(workdir, method, filter_outliers):
    program = colmap_adjuster()
    source = workdir / "generated"
    _core.write_synthetic_colmap_model(str(source), "bin", 150, 7)
    c = CORRUPTION
    out = subprocess.run(
        [program, f"--input_path={source}", f"--output_path={workdir / 'out'}",
         f"--corrupted_path={workdir / 'corrupted'}", f"--method={method}",
         "--tau=2", "--max_num_iterations=40", "--progress=false",
         f"--inject_outliers={c['outlier_fraction']}",
         f"--perturb_rotation={c['rotation_perturbation']}",
         f"--perturb_translation={c['translation_perturbation']}",
         f"--perturb_points={c['point_perturbation']}", f"--seed={c['seed']}"]
        + (["--filter_outliers"] if filter_outliers else []),
        capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    line = re.search(r"method \S+: initial cost (\S+), final cost (\S+), (\d+) iterations",
                     out.stdout)
    assert line, out.stdout
    # the program's corruption is corrupt_colmap_model's
    model, is_outlier = ceres_asker.corrupt_colmap_model(
        ceres_asker.read_colmap(source), **c)
    assert_same_model(ceres_asker.read_colmap(workdir / "corrupted"), model)
    with open(workdir / "corrupted" / "injected_outliers.csv") as f:
        injected = [row["is_outlier"] == "1" for row in csv.DictReader(f)]
    np.testing.assert_array_equal(injected, is_outlier)

    r = ceres_asker.colmap_bundle_adjust(model, method=method, tau=2.0,
                                         max_iterations=40,
                                         filter_outliers=filter_outliers)
    if filter_outliers:
        removed = re.search(r"filter_outliers: removed (\d+) observations and (\d+) points",
                            out.stdout)
        assert removed, out.stdout
        assert int(removed.group(1)) == r.num_observations_removed >= r.outliers.sum() > 0
        assert int(removed.group(2)) == r.num_points_removed
    # the printed costs (6 significant digits) and iterations
    assert float(line.group(1)) == pytest.approx(r.initial_cost, rel=1e-5)
    assert float(line.group(2)) == pytest.approx(r.cost, rel=1e-5)
    assert int(line.group(3)) == r.num_iterations
    # the written model (binary: every bit; equal for ceres_asker's own step
    # solver, and to ~1e-9 for ceres::Solve, not bit-reproducible here, see
    # test_colmap_bundle_adjust_is_the_cpp_runner) and inlier_report.csv
    rtol, atol = (1e-9, 1e-12) if method == "asker" else (1e-6, 1e-9)
    written = ceres_asker.read_colmap(workdir / "out")
    for group, key in (("images", "points2D_point3D_id"), ("points", "point3D_id"),
                       ("points", "track_image_id"), ("points", "track_offsets")):
        np.testing.assert_array_equal(written[group][key], r.model[group][key])
    for group, key in (("images", "qvec"), ("images", "tvec"), ("points", "xyz")):
        np.testing.assert_allclose(written[group][key], r.model[group][key],
                                   rtol=rtol, atol=atol, err_msg=key)
    for p, q in zip(written.cameras.params, r.model.cameras.params):
        np.testing.assert_allclose(p, q, rtol=rtol, atol=atol)
    with open(workdir / "out" / "inlier_report.csv") as f:
        rows = list(csv.DictReader(f))
    np.testing.assert_array_equal([int(x["image_id"]) for x in rows], r.observation_image_id)
    np.testing.assert_array_equal([int(x["point2D_idx"]) for x in rows],
                                  r.observation_point2D_idx)
    np.testing.assert_array_equal([int(x["point3D_id"]) for x in rows],
                                  r.observation_point3D_id)
    np.testing.assert_allclose([float(x["residual_px"]) for x in rows], r.residual_norms,
                               rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose([float(x["weight"]) for x in rows], r.weights,
                               rtol=1e-5, atol=1e-9)
    np.testing.assert_array_equal([x["inlier"] == "1" for x in rows], r.inliers)


def test_shared_model_if_available():
    src = shared_file("colmap", "statue_of_liberty")
    model = ceres_asker.read_colmap(src)
    r = ceres_asker.colmap_bundle_adjust(model, max_iterations=3)
    ref = reference(model, "asker", tau=8.0, max_iterations=3)
    assert r.cost == ref["cost"] and r.cost <= r.initial_cost
    assert r.residual_norms.size == model.points.track_image_id.size
