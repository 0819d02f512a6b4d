"""read_g2o, write_g2o and optimize_pose_graph against the C++ runner on the
same generated graphs, argument and reader errors, leaks."""
import gc
import re
import sys
import tracemalloc

import numpy as np
import pytest

import ceres_asker
from ceres_asker import _core
from conftest import shared_file


def reference(graph, initial, method, robust_edges="loop_closures", max_iterations=100):
    """pose_graph::RunMethod itself (the C++ runner), on the same data."""
    return _core.optimize_pose_graph(dict(graph), np.asarray(initial, float), method,
                                     robust_edges, max_iterations, 1e9, 1,
                                     "SPARSE_NORMAL_CHOLESKY", 0.0, True)


@pytest.mark.parametrize("dimension,method", [
    (2, "asker"), (2, "irls"), (2, "gnc"), (2, "ceres_cauchy"), (2, "dcs"),
    (2, "l2"), (3, "asker"), (3, "ceres_huber")])
def test_optimize_pose_graph_is_the_cpp_runner(dimension, method):
    graph, truth = ceres_asker.synthetic_pose_graph(
        dimension=dimension, num_poses=150 if dimension == 2 else 120,
        outlier_fraction=0.3)
    start = ceres_asker.chain_odometry(graph)
    r = ceres_asker.optimize_pose_graph(graph, method=method)
    ref = reference(graph, start, method)
    assert r.cost == ref["cost"] and r.initial_cost == ref["initial_cost"]
    np.testing.assert_array_equal(r.poses, ref["poses"])
    np.testing.assert_array_equal(r.inliers, ref["inliers"])
    np.testing.assert_array_equal(r.residual_norms, ref["residual_norms"])
    assert r.summary.num_iterations == ref["summary"]["num_iterations"]
    untimed = lambda text: re.sub(r", [0-9.]+ s\.$", "", text)
    assert untimed(r.summary.brief_report()) == untimed(ref["summary"]["brief_report"])
    assert r.poses.shape == truth.shape and r.success


def test_asker_rejects_the_wrong_loop_closures():
    graph, truth = ceres_asker.synthetic_pose_graph(dimension=2, num_poses=200,
                                                    outlier_fraction=0.4)
    assert graph.is_outlier.sum() > 10
    r = ceres_asker.optimize_pose_graph(graph, method="asker")
    l2 = ceres_asker.optimize_pose_graph(graph, method="l2")
    err = lambda p: np.sqrt(np.mean(np.sum((p[:, :2] - truth[:, :2]) ** 2, 1)))
    assert err(r.poses) < 0.1 * err(l2.poses)
    assert not np.any(r.inliers & graph.is_outlier)
    assert np.all(r.inliers[graph.is_odometry])
    assert "asker" in r.summary.brief_report() and "Method" in r.summary.full_report()


def test_g2o_round_trip(workdir):
    for dimension in (2, 3):
        graph, truth = ceres_asker.synthetic_pose_graph(dimension=dimension, num_poses=60)
        path = workdir / f"g{dimension}.g2o"
        ceres_asker.write_g2o(path, graph, truth)
        back = ceres_asker.read_g2o(path)
        assert back.dimension == dimension
        np.testing.assert_array_equal(back.vertices, truth)
        for key in ("ids", "edge_from", "edge_to", "information", "is_odometry"):
            np.testing.assert_array_equal(back[key], graph[key])
        np.testing.assert_allclose(back.measurements, graph.measurements, rtol=0, atol=1e-15)
        assert back.line[0] == 1 + len(truth)  # the edges follow the vertices


def test_read_g2o_errors_name_the_file_and_line(workdir):
    bad = workdir / "bad.g2o"
    bad.write_text("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\n"
                   "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 oops\n")
    with pytest.raises(ValueError, match=rf"{bad}:3"):
        ceres_asker.read_g2o(bad)
    with pytest.raises(FileNotFoundError):
        ceres_asker.read_g2o(workdir / "missing.g2o")


def test_optimize_pose_graph_refuses_bad_arguments():
    graph, _ = ceres_asker.synthetic_pose_graph(dimension=2, num_poses=30)
    with pytest.raises(ValueError, match="method"):
        ceres_asker.optimize_pose_graph(graph, method="lm")
    with pytest.raises(ValueError, match="robust_edges"):
        ceres_asker.optimize_pose_graph(graph, robust_edges="some")
    with pytest.raises(ValueError, match=r"initial.*shape \(30, 3\)"):
        ceres_asker.optimize_pose_graph(graph, initial=np.zeros((30, 7)))
    start = ceres_asker.chain_odometry(graph)
    start[4, 1] = np.nan
    with pytest.raises(ValueError, match="finite; row 4"):
        ceres_asker.optimize_pose_graph(graph, initial=start)
    broken = ceres_asker.Bunch(graph)
    broken.edge_to = graph.edge_to.copy()
    broken.edge_to[0] = 99
    with pytest.raises(ValueError, match="edge 0 joins poses 0 and 99 of 30"):
        ceres_asker.optimize_pose_graph(broken)
    broken = ceres_asker.Bunch(graph)
    broken.information = -graph.information
    with pytest.raises(ValueError, match="not symmetric positive definite"):
        ceres_asker.optimize_pose_graph(broken)


def test_ctrl_c_stops_optimize_pose_graph_with_the_best_iterate(ctrl_c_after_iteration_1):
    # 1000 3-D poses, half the loop closures wrong: ASKER runs on for about
    # 1 s after iteration 1 (2-core VM)
    graph, _ = ceres_asker.synthetic_pose_graph(dimension=3, num_poses=1000,
                                                outlier_fraction=0.5)
    with pytest.raises(KeyboardInterrupt) as info:
        ceres_asker.optimize_pose_graph(graph, method="asker",
                                        max_iterations=10 ** 6, max_time=30,
                                        callback=ctrl_c_after_iteration_1)
    r = info.value.result
    assert r.summary.termination == "USER_FAILURE"
    assert 0 < r.summary.num_iterations and r.cost <= r.initial_cost
    assert r.cost == pytest.approx(np.min(r.summary.trace.best_cost))
    assert r.poses.shape == graph.vertices.shape and np.all(np.isfinite(r.poses))


def test_no_leak_over_repeated_calls():
    graph, _ = ceres_asker.synthetic_pose_graph(dimension=2, num_poses=40)

    def once():
        r = ceres_asker.optimize_pose_graph(graph, max_iterations=5)
        assert np.isfinite(r.cost)
    for _ in range(20):
        once()
    gc.collect()
    refs = [sys.getrefcount(a) for a in (graph, graph.vertices, graph.information)]
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    for _ in range(300):
        once()
    gc.collect()
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    assert [sys.getrefcount(a) for a in (graph, graph.vertices, graph.information)] == refs
    growth = sum(s.size_diff for s in after.compare_to(before, "filename"))
    assert growth < 64 * 1024, f"Python memory grew by {growth} bytes"


def test_intel_if_available():
    path = shared_file("g2o", "intel.g2o")
    graph = ceres_asker.read_g2o(path)
    assert graph.dimension == 2 and len(graph.ids) > 1000
    r = ceres_asker.optimize_pose_graph(graph, method="asker", max_iterations=20)
    ref = reference(graph, ceres_asker.chain_odometry(graph), "asker", max_iterations=20)
    assert r.cost == ref["cost"] and r.cost < r.initial_cost
    np.testing.assert_array_equal(r.poses, ref["poses"])
