"""read_bal, write_bal and bundle_adjust against the C++ ba_runner on the
same generated scenes, argument errors, reader errors, Ctrl-C, leaks."""
import gc
import sys
import threading
import time
import tracemalloc

import numpy as np
import pytest

import ceres_asker
from ceres_asker import _core
from conftest import shared_file


def scene(**kw):
    opts = dict(num_cameras=6, num_points=120, outlier_fraction=0.3, seed=3)
    opts.update(kw)
    return ceres_asker.synthetic_bal_scene(**opts)


def reference(start, camera_model, method, loss="smooth_truncated", tau=1.0,
              max_iterations=40, linear_solver="SPARSE_SCHUR"):
    """bal::RunBundleAdjustment itself (the C++ runner), on the same data."""
    return _core.bundle_adjust(start.cameras, start.points, start.camera_index,
                               start.point_index, start.xy, camera_model, method,
                               loss, tau, max_iterations, 1, linear_solver,
                               False, 0.0, 5, -1.0, True)


@pytest.mark.parametrize("camera_model,method,loss", [
    ("ssba", "asker", "smooth_truncated"), ("bal", "asker", "smooth_truncated"),
    ("ssba", "irls", "smooth_truncated"), ("ssba", "gnc", "smooth_truncated"),
    ("ssba", "moo", "smooth_truncated"), ("ssba", "mhq", "smooth_truncated"),
    ("ssba", "ceres", "cauchy"), ("bal", "asker_reference", "smooth_truncated"),
    ("ssba", "asker", "huber"), ("ssba", "irls", "none"), ("ssba", "drop_in", "smooth_truncated")])
def test_bundle_adjust_is_the_cpp_runner(camera_model, method, loss):
    start, _, _ = scene()
    r = ceres_asker.bundle_adjust(start.cameras, start.points, start.observations,
                                  camera_model=camera_model, method=method,
                                  loss=loss, max_iterations=40)
    ref = reference(start, camera_model, method, loss)
    assert r.cost == ref["cost"] and r.initial_cost == ref["initial_cost"]
    np.testing.assert_array_equal(r.cameras, ref["cameras"])
    np.testing.assert_array_equal(r.points, ref["points"])
    np.testing.assert_array_equal(r.inliers, ref["inliers"])
    assert r.inlier_fraction == ref["inlier_fraction"]
    np.testing.assert_array_equal(r.summary.trace.cost, ref["summary"]["trace"]["cost"])
    assert r.success and r.cost <= r.initial_cost


def test_the_inputs_are_not_modified_and_results_are_new_arrays():
    start, _, _ = scene()
    cameras, points = start.cameras.copy(), start.points.copy()
    r = ceres_asker.bundle_adjust(start.cameras, start.points, start.observations,
                                  camera_model="ssba", max_iterations=5)
    np.testing.assert_array_equal(start.cameras, cameras)
    np.testing.assert_array_equal(start.points, points)
    assert not np.shares_memory(r.cameras, start.cameras)
    assert r.cameras.shape == cameras.shape and r.points.shape == points.shape
    assert not np.array_equal(r.points, points)


def test_asker_finds_the_inliers_irls_does_not_and_reports_them():
    start, truth, is_outlier = scene(num_cameras=8, num_points=200, seed=5)
    asker = ceres_asker.bundle_adjust(start.cameras, start.points, start.observations,
                                      camera_model="ssba", method="asker")
    irls = ceres_asker.bundle_adjust(start.cameras, start.points, start.observations,
                                     camera_model="ssba", method="irls")
    assert asker.cost < irls.cost
    # the mask is the weights' (smooth truncated: weight 0 exactly beyond tau)
    np.testing.assert_array_equal(asker.inliers, asker.weights > 0)
    np.testing.assert_array_equal(asker.inliers, asker.residual_norms < 1.0)
    assert np.mean(asker.inliers == ~is_outlier) > 0.9
    assert asker.inliers.dtype == bool and asker.weights.shape == is_outlier.shape
    assert "asker" in asker.summary.brief_report()
    assert "Residual blocks" in asker.summary.full_report()
    assert asker.summary.trace.cost.shape == asker.summary.trace.iteration.shape


def test_read_bal_reads_what_write_bal_wrote(workdir):
    start, _, _ = scene()
    path = workdir / "scene.txt"
    ceres_asker.write_bal(path, start.cameras, start.points, start.observations)
    p = ceres_asker.read_bal(path)
    for key in ("cameras", "points", "camera_index", "point_index", "xy"):
        np.testing.assert_array_equal(p[key], start[key])
    assert p.camera_index.dtype == np.int32 and p.xy.shape == (start.xy.shape[0], 2)
    # the arrays view the reader's storage, which they keep alive
    cams = p.cameras
    del p
    gc.collect()
    np.testing.assert_array_equal(cams, start.cameras)


def test_read_bal_errors_name_the_file_and_line(workdir):
    bad = workdir / "bad.txt"
    bad.write_text("1 2 2\n0 0 1.0 2.0\n0 1 3.0 x\n")
    with pytest.raises(ValueError, match=rf"{bad}:3:.*'x'"):
        ceres_asker.read_bal(bad)
    with pytest.raises(FileNotFoundError):
        ceres_asker.read_bal(workdir / "missing.txt")
    with pytest.raises(IsADirectoryError):
        ceres_asker.read_bal(workdir)


def args_of(start):
    return start.cameras, start.points, start.observations


@pytest.mark.parametrize("change,message", [
    (lambda c, p, o: (c[:, :6], p, o), r"cameras.*shape \(k, 9\)"),
    (lambda c, p, o: (c, p.ravel(), o), r"points.*shape"),
    (lambda c, p, o: (c, p, o[:2]), r"tuple \(camera_index"),
    (lambda c, p, o: (c, p, (o[0].astype(float), o[1], o[2])), r"camera_index.*integers"),
    (lambda c, p, o: (c, p, (o[0], o[1][:-1], o[2])), r"point_index.*shape"),
    (lambda c, p, o: (c, p, (o[0] + 100, o[1], o[2])), r"camera_index.*in \[0, 6\)"),
    (lambda c, p, o: (c, p, (o[0], -o[1] - 1, o[2])), r"point_index.*in \[0"),
    (lambda c, p, o: (c, p, (o[0], o[1], o[2][:, :1])), r"xy.*shape"),
    (lambda c, p, o: (np.where(np.arange(c.size).reshape(c.shape) == 7, np.nan, c), p, o),
     r"cameras.*finite; cameras\[\(0, 7\)\] = nan"),
    (lambda c, p, o: (c, p.astype(complex), o), r"points.*real"),
])
def test_bundle_adjust_refuses_bad_arrays(change, message):
    start, _, _ = scene()
    with pytest.raises(ValueError, match=message):
        ceres_asker.bundle_adjust(*change(*args_of(start)))


@pytest.mark.parametrize("kw,message", [
    (dict(camera_model="pinhole"), "camera_model"), (dict(method="trf"), "method"),
    (dict(method="drop_inn"), "method"), (dict(loss="l1"), "loss"),
    (dict(tau=0), "tau"), (dict(tau=float("nan")), "tau"),
    (dict(max_iterations=0), "max_iterations"), (dict(num_threads=0), "num_threads"),
    (dict(linear_solver="QR"), "linear_solver"),
    (dict(initial_weight_floor=1.5), "initial_weight_floor"),
])
def test_bundle_adjust_refuses_bad_options(kw, message):
    start, _, _ = scene()
    with pytest.raises(ValueError, match=message):
        ceres_asker.bundle_adjust(*args_of(start), **kw)


def test_ctrl_c_stops_bundle_adjust_with_the_best_iterate(ctrl_c_after_iteration_1):
    start, _, _ = scene(num_cameras=12, num_points=1500, seed=9)
    kw = dict(camera_model="ssba", method="asker", max_iterations=10 ** 6,
              callback=ctrl_c_after_iteration_1)
    with pytest.raises(KeyboardInterrupt) as info:
        ceres_asker.bundle_adjust(*args_of(start), **kw)
    r = info.value.result
    assert r.summary.termination == "USER_FAILURE"
    assert r.summary.num_iterations > 0 and r.cost <= r.initial_cost
    assert r.cost == pytest.approx(np.min(r.summary.trace.best_cost))
    # r.cameras / r.points are that iterate: solving 0 more iterations from
    # it gives its cost back (1 iteration is the least bundle_adjust runs)
    again = ceres_asker.bundle_adjust(r.cameras, r.points, start.observations,
                                      camera_model="ssba", method="irls",
                                      max_iterations=1)
    assert again.initial_cost == pytest.approx(r.cost, rel=1e-12)


def test_no_leak_over_repeated_calls(workdir):
    start, _, _ = scene(num_cameras=4, num_points=30)
    path = workdir / "s.txt"
    ceres_asker.write_bal(path, *args_of(start))

    def once():
        p = ceres_asker.read_bal(path)
        r = ceres_asker.bundle_adjust(p.cameras, p.points, p.observations,
                                      camera_model="ssba", max_iterations=3)
        assert np.isfinite(r.cost)
    for _ in range(20):
        once()
    gc.collect()
    refs = [sys.getrefcount(a) for a in (start.cameras, start.points)]
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    for _ in range(300):
        once()
    gc.collect()
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    assert [sys.getrefcount(a) for a in (start.cameras, start.points)] == refs
    growth = sum(s.size_diff for s in after.compare_to(before, "filename"))
    assert growth < 64 * 1024, f"Python memory grew by {growth} bytes"


def test_ladybug_if_available():
    path = shared_file("bal", "ladybug", "problem-49-7776-pre.txt.bz2")
    p = ceres_asker.read_bal(path)
    assert p.cameras.shape == (49, 9) and p.points.shape == (7776, 3)
    r = ceres_asker.bundle_adjust(p.cameras, p.points, p.observations,
                                  camera_model="ssba", max_iterations=5)
    ref = reference(p, "ssba", "asker", max_iterations=5)
    assert r.cost == ref["cost"] and r.cost <= r.initial_cost


def test_the_gil_is_released_during_the_solve():
    start, _, _ = scene(num_cameras=12, num_points=1500, seed=9)
    ticks, done = [], threading.Event()

    def count():
        while not done.is_set():
            ticks.append(1)
            time.sleep(0.001)
    thread = threading.Thread(target=count)
    thread.start()
    try:
        t0 = time.monotonic()
        r = ceres_asker.bundle_adjust(*args_of(start), camera_model="ssba",
                                      max_iterations=30)
        seconds = time.monotonic() - t0
    finally:
        done.set()
        thread.join()
    assert r.summary.num_iterations == 30
    # the other thread ran throughout (1 ms sleeps; a held GIL gives ~0)
    assert len(ticks) > 0.2 * seconds / 0.001
