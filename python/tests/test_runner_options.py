"""The runners' linear-algebra and ASKER options from Python
(bundle_adjust: BaRunOptions, optimize_pose_graph: pose_graph::RunOptions):
each reaches the C++ runner (the private reference path, given the same
option, gives the same run), changes the run, ends within tolerance of the
default where it should, and bad values are ValueErrors, not aborts."""
import numpy as np
import pytest

import ceres_asker
from ceres_asker import _core


@pytest.fixture(scope="module")
def bal_scene():
    start, _, _ = ceres_asker.synthetic_bal_scene(num_cameras=6, num_points=120,
                                                  outlier_fraction=0.3, seed=3)
    return start


def ba(start, **kw):
    return ceres_asker.bundle_adjust(start.cameras, start.points, start.observations,
                                     camera_model="ssba", max_iterations=40, **kw)


def ba_reference(start, linear_solver="SPARSE_SCHUR", **kw):
    """bal::RunBundleAdjustment itself with the same options."""
    return _core.bundle_adjust(start.cameras, start.points, start.camera_index,
                               start.point_index, start.xy, "ssba", "asker",
                               "smooth_truncated", 1.0, 40, 1, linear_solver, False,
                               0.0, 5, -1.0, True, **kw)


@pytest.mark.parametrize("linear_solver,preconditioner", [
    ("ITERATIVE_SCHUR", None), ("ITERATIVE_SCHUR", "JACOBI"), ("CGNR", None),
    ("dense_schur", None)])
def test_bundle_adjust_linear_solvers_agree_with_the_direct_one(
        bal_scene, linear_solver, preconditioner):
    direct = ba(bal_scene)
    r = ba(bal_scene, linear_solver=linear_solver, preconditioner=preconditioner)
    # The same minimum (the points differ by the gauge, so compare costs)
    # within what CG's tolerance leaves, measured 3e-8 (ITERATIVE_SCHUR),
    # 6e-3 (CGNR, whose normal equations CG solves far less well).
    rel = 1e-2 if linear_solver == "CGNR" else 1e-5
    assert r.cost == pytest.approx(direct.cost, rel=rel)
    assert r.summary.num_iterations == direct.summary.num_iterations
    if linear_solver != "dense_schur":  # an iterative solver ran: not the same numbers
        assert not np.array_equal(r.summary.trace.cost, direct.summary.trace.cost)
    ref = ba_reference(bal_scene, linear_solver.upper(),
                       preconditioner=preconditioner or
                       ("JACOBI" if linear_solver == "CGNR" else "SCHUR_JACOBI"))
    assert r.cost == ref["cost"]
    np.testing.assert_array_equal(r.cameras, ref["cameras"])


def test_bundle_adjust_step_linear_solver(bal_scene):
    native = ba(bal_scene)
    ceres = ba(bal_scene, step_linear_solver="ceres")
    assert native.summary.step_linear_solver_used == "native"
    assert ceres.summary.step_linear_solver_used == "ceres"
    # the same step up to round-off (measured 4e-13 relative in the cost)
    assert ceres.cost == pytest.approx(native.cost, rel=1e-9)
    assert ceres.summary.trace.cost.shape == native.summary.trace.cost.shape
    ref = ba_reference(bal_scene, step_linear_solver="ceres")
    assert ceres.cost == ref["cost"]


@pytest.mark.parametrize("kw", [dict(final_irls_iterations=0), dict(initial_lambda=10.0),
                                dict(relative_damping_floor=0.0)])
def test_bundle_adjust_asker_constants_reach_the_runner(bal_scene, kw):
    default = ba(bal_scene)
    r = ba(bal_scene, **kw)
    assert not np.array_equal(r.summary.trace.cost, default.summary.trace.cost)
    ref = ba_reference(bal_scene, **kw)
    assert r.cost == ref["cost"]
    np.testing.assert_array_equal(r.summary.trace.cost, ref["summary"]["trace"]["cost"])


def test_bundle_adjust_half_h_reaches_the_runner(bal_scene):
    default = ba(bal_scene)
    half = ba(bal_scene, half_h=True)  # the default formulation
    np.testing.assert_array_equal(half.summary.trace.cost, default.summary.trace.cost)
    paper = ba(bal_scene, half_h=False)
    assert not np.array_equal(paper.summary.trace.cost, default.summary.trace.cost)
    ref = ba_reference(bal_scene, half_h=0)
    np.testing.assert_array_equal(paper.summary.trace.cost, ref["summary"]["trace"]["cost"])


@pytest.mark.parametrize("kw,message", [
    (dict(preconditioner="FOO"), r"`preconditioner` must be a Ceres preconditioner type"),
    (dict(preconditioner=3), r"`preconditioner` must be a string"),
    (dict(linear_solver="CGNR", preconditioner="SCHUR_JACOBI"),
     r"SCHUR_JACOBI does not go with CGNR \(it takes IDENTITY or JACOBI\)"),
    (dict(linear_solver="CGNR", preconditioner="SUBSET"), r"SUBSET does not go with CGNR"),
    (dict(linear_solver="ITERATIVE_SCHUR", preconditioner="SUBSET"),
     r"SUBSET does not go with ITERATIVE_SCHUR"),
    (dict(step_linear_solver="cholmod"), r"`step_linear_solver` must be one of"),
    (dict(final_irls_iterations=-1), r"`final_irls_iterations` must be an integer >= 0"),
    (dict(final_irls_iterations=2.5), r"`final_irls_iterations`"),
    (dict(initial_lambda=0.0), r"`initial_lambda` must be positive"),
    (dict(initial_lambda=float("inf")), r"`initial_lambda`"),
    (dict(relative_damping_floor=-1e-8), r"`relative_damping_floor` must be a finite"),
    (dict(relative_damping_floor=float("nan")), r"`relative_damping_floor`"),
])
def test_bundle_adjust_refuses_bad_solver_options(bal_scene, kw, message):
    with pytest.raises(ValueError, match=message):
        ba(bal_scene, **kw)


@pytest.fixture(scope="module")
def graph():
    g, _ = ceres_asker.synthetic_pose_graph(dimension=2, num_poses=150,
                                            outlier_fraction=0.3)
    return g


def pg_reference(graph, method="asker", linear_solver="SPARSE_NORMAL_CHOLESKY", **kw):
    """pose_graph::RunMethod itself with the same options."""
    return _core.optimize_pose_graph(dict(graph), ceres_asker.chain_odometry(graph),
                                     method, "loop_closures", 100, 1e9, 1,
                                     linear_solver, 0.0, True, **kw)


@pytest.mark.parametrize("method", ["asker", "ceres_cauchy"])
def test_pose_graph_cgnr_subset_agrees_with_the_direct_solver(graph, method):
    direct = ceres_asker.optimize_pose_graph(graph, method=method)
    r = ceres_asker.optimize_pose_graph(graph, method=method, linear_solver="cgnr",
                                        preconditioner="subset", eta=1e-6,
                                        max_linear_solver_iterations=1000)
    # measured: 1e-11 relative in the cost, 1e-6 in the poses (asker)
    assert r.cost == pytest.approx(direct.cost, rel=1e-6)
    np.testing.assert_allclose(r.poses, direct.poses, atol=1e-3)
    np.testing.assert_array_equal(r.inliers, direct.inliers)
    assert r.summary.num_iterations > 0
    # a loose CG (Ceres' eta 0.1) is a different run
    loose = ceres_asker.optimize_pose_graph(graph, method=method, linear_solver="CGNR",
                                            preconditioner="SUBSET")
    assert loose.cost != r.cost
    ref = pg_reference(graph, method, "CGNR", preconditioner="SUBSET", eta=1e-6,
                       max_linear_solver_iterations=1000)
    assert r.cost == pytest.approx(ref["cost"], rel=1e-12)


def test_pose_graph_subset_max_index_gap(graph):
    """The SUBSET preconditioner's local edges (subset_max_index_gap): with
    every edge in the subset CG needs far fewer iterations than with the
    odometry chain alone, and the default is the C++ runner's."""
    kw = dict(linear_solver="CGNR", preconditioner="SUBSET", eta=0.01, max_iterations=10)
    chain = ceres_asker.optimize_pose_graph(graph, subset_max_index_gap=1, **kw)
    every = ceres_asker.optimize_pose_graph(graph, subset_max_index_gap=10**6, **kw)
    assert every.summary.num_linear_solver_iterations > 0
    assert (4 * every.summary.num_linear_solver_iterations
            < chain.summary.num_linear_solver_iterations)
    # the default gap, without naming it, is the C++ runner's (RunOptions)
    default = ceres_asker.optimize_pose_graph(graph, linear_solver="CGNR",
                                              preconditioner="SUBSET", eta=0.01)
    ref = pg_reference(graph, "asker", "CGNR", preconditioner="SUBSET", eta=0.01)
    assert default.cost == ref["cost"]
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="`subset_max_index_gap` must be an integer >= 0"):
            ceres_asker.optimize_pose_graph(graph, subset_max_index_gap=bad, **kw)


def test_pose_graph_step_linear_solver_and_its_summary(graph):
    native = ceres_asker.optimize_pose_graph(graph)
    ceres = ceres_asker.optimize_pose_graph(graph, step_linear_solver="ceres")
    assert native.step_linear_solver_used == "native"
    assert ceres.step_linear_solver_used == "ceres"
    assert ceres.cost == pytest.approx(native.cost, rel=1e-9)
    # the summary is ceres_asker's (it used to be the empty Ceres one when
    # Ceres solved ASKER's steps)
    assert ceres.summary.method == "asker"
    assert ceres.summary.num_iterations == native.summary.num_iterations > 0
    assert ceres.summary.trace.cost.size == native.summary.trace.cost.size
    assert ceres.summary.step_linear_solver_used == "ceres"
    cauchy = ceres_asker.optimize_pose_graph(graph, method="ceres_cauchy")
    assert cauchy.step_linear_solver_used == "ceres" and cauchy.summary.method == "ceres"


def test_pose_graph_threshold_rule_and_dynamic_sparsity(graph):
    default = ceres_asker.optimize_pose_graph(graph)
    convex = ceres_asker.optimize_pose_graph(graph, threshold_rule="convex_chi2_99")
    assert convex.tau == pytest.approx(np.sqrt(3) * default.tau, rel=1e-12)
    assert convex.cost != default.cost
    ref = pg_reference(graph, threshold_rule="convex_chi2_99")
    assert convex.cost == ref["cost"] and convex.tau == ref["tau"]
    tls = ceres_asker.optimize_pose_graph(graph, threshold_rule="tls_chi2_99")
    assert tls.tau == pytest.approx(np.sqrt(2) * default.tau, rel=1e-12)
    assert tls.cost == pg_reference(graph, threshold_rule="tls_chi2_99")["cost"]
    dynamic = ceres_asker.optimize_pose_graph(graph, dynamic_sparsity=True)
    assert dynamic.cost == pytest.approx(default.cost, rel=1e-9)


@pytest.mark.parametrize("method,step", [("ceres_cauchy", "native"), ("asker", "ceres")])
def test_pose_graph_sparse_linear_algebra_library(graph, method, step):
    suite = ceres_asker.optimize_pose_graph(graph, method=method, step_linear_solver=step)
    eigen = ceres_asker.optimize_pose_graph(graph, method=method, step_linear_solver=step,
                                            sparse_linear_algebra_library="eigen_sparse")
    # Another factorisation of the same systems: the same optimum.
    assert eigen.cost == pytest.approx(suite.cost, rel=1e-9)
    if method == "ceres_cauchy":  # Ceres' own report names the library
        assert "EIGEN_SPARSE" in eigen.summary.full_report()
        assert "EIGEN_SPARSE" not in suite.summary.full_report()


@pytest.mark.parametrize("kw,message", [
    (dict(sparse_linear_algebra_library="MKL"),
     r"`sparse_linear_algebra_library` must be a Ceres sparse library"),
    (dict(preconditioner="FOO"), r"`preconditioner` must be a Ceres preconditioner type"),
    (dict(linear_solver="CGNR", preconditioner="SCHUR_JACOBI"),
     r"SCHUR_JACOBI does not go with CGNR \(it takes IDENTITY, JACOBI or SUBSET\)"),
    (dict(step_linear_solver="x"), r"`step_linear_solver` must be one of"),
    (dict(max_linear_solver_iterations=0), r"`max_linear_solver_iterations` must be a positive"),
    (dict(eta=0.0), r"`eta` must be in \(0, 1\)"),
    (dict(eta=1.0), r"`eta`"),
    (dict(threshold_rule="chi2_95"), r"`threshold_rule` must be one of"),
])
def test_optimize_pose_graph_refuses_bad_solver_options(graph, kw, message):
    with pytest.raises(ValueError, match=message):
        ceres_asker.optimize_pose_graph(graph, **kw)
