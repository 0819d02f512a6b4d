"""The problem families' ``callback=`` (bundle_adjust, colmap_bundle_adjust,
optimize_pose_graph): called once per iteration with its info, True or
StopIteration stops the solve with the best iterate, any other exception
reaches the caller, for ceres_asker's methods and for plain Ceres."""
import os
import re
import signal

import numpy as np
import pytest

import ceres_asker


def bal_solve(method, callback, max_iterations=30):
    start, _, _ = ceres_asker.synthetic_bal_scene(num_cameras=6, num_points=120,
                                                  outlier_fraction=0.3, seed=3)
    loss = "cauchy" if method == "ceres" else "smooth_truncated"
    return ceres_asker.bundle_adjust(start.cameras, start.points, start.observations,
                                     camera_model="ssba", method=method, loss=loss,
                                     max_iterations=max_iterations, callback=callback)


def colmap_solve(method, callback, max_iterations=30):
    model = ceres_asker.synthetic_colmap_model(num_points=120)
    model, _ = ceres_asker.corrupt_colmap_model(model, outlier_fraction=0.3, seed=5)
    return ceres_asker.colmap_bundle_adjust(model, method=method, tau=2.0,
                                            max_iterations=max_iterations,
                                            callback=callback)


def pose_graph_solve(method, callback, max_iterations=30):
    graph, _ = ceres_asker.synthetic_pose_graph(dimension=2, num_poses=120,
                                                outlier_fraction=0.3)
    return ceres_asker.optimize_pose_graph(graph, method=method,
                                           max_iterations=max_iterations,
                                           callback=callback)


# (solve, a ceres_asker method, a plain-Ceres method of that family)
FAMILIES = [
    pytest.param(bal_solve, "asker", "ceres", id="bundle_adjust"),
    pytest.param(colmap_solve, "asker", "ceres_trivial", id="colmap_bundle_adjust"),
    pytest.param(pose_graph_solve, "asker", "ceres_cauchy", id="optimize_pose_graph"),
]


@pytest.mark.parametrize("solve,asker_method,ceres_method", FAMILIES)
def test_true_stops_after_that_iteration_with_the_best_iterate(solve, asker_method,
                                                               ceres_method):
    seen = []

    def stop_at_3(info):
        seen.append(dict(info))
        return info["iteration"] >= 3

    r = solve(asker_method, stop_at_3)
    assert r.stopped_by_callback and r.success
    assert r.summary.termination == "USER_SUCCESS"
    assert [i["iteration"] for i in seen] == [0, 1, 2, 3]  # 0: the start
    for key in ("cost", "best_cost", "f", "h", "step_kind"):
        assert key in seen[0], key
    assert r.summary.num_iterations == 3
    # The result is the best iterate the callback saw.
    assert r.cost == pytest.approx(min(i["best_cost"] for i in seen), rel=1e-12)
    # Without the callback the same solve runs on.
    full = solve(asker_method, None)
    assert not full.stopped_by_callback and full.summary.num_iterations > 3


@pytest.mark.parametrize("solve,asker_method,ceres_method", FAMILIES)
def test_stop_iteration_stops_plain_ceres_too(solve, asker_method, ceres_method):
    seen = []

    def stop_at_2(info):
        seen.append(dict(info))
        if info["iteration"] >= 2:
            raise StopIteration

    r = solve(ceres_method, stop_at_2)
    assert r.stopped_by_callback and r.success
    assert seen[-1]["iteration"] == 2
    assert all(np.isfinite(i["cost"]) for i in seen)
    assert r.cost <= r.initial_cost


class Boom(Exception):
    pass


@pytest.mark.parametrize("solve,asker_method,ceres_method", FAMILIES)
@pytest.mark.parametrize("which", ["asker", "ceres"])
def test_an_exception_in_the_callback_reaches_the_caller(solve, asker_method,
                                                         ceres_method, which):
    calls = []

    def boom(info):
        calls.append(info["iteration"])
        if len(calls) == 2:
            raise Boom("from the callback")

    with pytest.raises(Boom, match="from the callback") as info:
        solve(asker_method if which == "asker" else ceres_method, boom)
    assert len(calls) == 2  # the solve stopped there
    # The traceback goes through the callback's own frame.
    assert any(tb.name == "boom" for tb in info.traceback)


@pytest.mark.parametrize("solve,asker_method,ceres_method", FAMILIES)
def test_a_callback_that_is_not_callable_is_refused(solve, asker_method, ceres_method):
    with pytest.raises(ValueError, match="`callback` must be None or callable"):
        solve(asker_method, 3)


@pytest.mark.parametrize("stop_at", [3, 38])
def test_the_drop_in_calls_the_callback_in_both_parts(stop_at):
    # bundle_adjust(method='drop_in'): ceres_asker::Solve(ceres::Solver::
    # Options, ...) calls Ceres callbacks in its graduation and in its
    # Ceres part; 40 iterations leave the last ones to Ceres.
    seen = []

    def stop(info):
        seen.append(info["iteration"])
        return info["iteration"] >= stop_at

    r = bal_solve("drop_in", stop, max_iterations=40)
    full = bal_solve("drop_in", None, max_iterations=40)
    assert full.summary.num_iterations > stop_at
    graduated = int(re.search(r"ASKER graduated .* for (\d+) iterations", full.message).group(1))
    assert (stop_at < graduated) == (stop_at == 3)  # 3: graduation, 38: Ceres' part
    assert r.stopped_by_callback and r.success
    assert r.summary.termination == "USER_SUCCESS"
    assert seen[-1] == stop_at and seen == sorted(set(seen))
    assert r.cost <= r.initial_cost


def interrupt_at(k):
    """A callback that sends Ctrl-C to this process at iteration k: the
    solve stops at the next iteration's check."""
    def callback(info):
        if info["iteration"] == k:
            os.kill(os.getpid(), signal.SIGINT)
    return callback


@pytest.mark.parametrize("solve,method,k", [
    pytest.param(bal_solve, "ceres", 3, id="bundle_adjust-ceres"),
    # 38: in the drop-in's Ceres part (test_the_drop_in_calls_the_callback_in_both_parts)
    pytest.param(bal_solve, "drop_in", 38, id="bundle_adjust-drop_in"),
    # (its first four steps are refused)
    pytest.param(colmap_solve, "ceres_trivial", 8, id="colmap-ceres_trivial"),
    pytest.param(pose_graph_solve, "ceres_cauchy", 3, id="pose_graph-ceres_cauchy"),
    pytest.param(bal_solve, "asker", 3, id="bundle_adjust-asker"),
])
def test_ctrl_c_in_a_ceres_solve_keeps_the_best_iterate(solve, method, k):
    # On SOLVER_ABORT Ceres leaves the parameters where its solve started;
    # a Ctrl-C must leave the best iterate of the whole run, as it does in
    # ceres_asker's own methods.
    with pytest.raises(KeyboardInterrupt) as info:
        solve(method, interrupt_at(k), max_iterations=40)
    r = info.value.result
    assert r.summary.termination == "USER_FAILURE"
    costs = np.asarray(r.summary.trace.cost)
    assert len(costs) >= k + 1
    assert r.cost == pytest.approx(costs.min(), rel=1e-12)
    assert r.cost < costs[0]
    if method == "drop_in":
        # Below the graduation's best too: the Ceres part's progress is kept.
        full = bal_solve("drop_in", None, max_iterations=40)
        graduated = int(re.search(r"ASKER graduated .* for (\d+) iterations",
                                  full.message).group(1))
        assert graduated < k
        assert r.cost < costs[:graduated + 1].min()
    # The arrays hold that iterate: its cost, evaluated afresh from them.
    if solve is bal_solve:
        start, _, _ = ceres_asker.synthetic_bal_scene(num_cameras=6, num_points=120,
                                                      outlier_fraction=0.3, seed=3)
        loss = "cauchy" if method == "ceres" else "smooth_truncated"
        again = ceres_asker.bundle_adjust(r.cameras, r.points, start.observations,
                                          camera_model="ssba", method="irls", loss=loss,
                                          max_iterations=1)
    elif solve is colmap_solve:
        again = ceres_asker.colmap_bundle_adjust(r.model, method=method, tau=2.0,
                                                 max_iterations=1)
    else:
        graph, _ = ceres_asker.synthetic_pose_graph(dimension=2, num_poses=120,
                                                    outlier_fraction=0.3)
        again = ceres_asker.optimize_pose_graph(graph, initial=r.poses, method=method,
                                                max_iterations=1)
    assert again.initial_cost == pytest.approx(r.cost, rel=1e-12)
