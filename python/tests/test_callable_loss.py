"""A callable loss, SciPy's convention: loss(z) -> (3, m) array of ρ, ρ', ρ''
at z = (f / f_scale)². The same kernel as a callable and by name gives the
same solve; errors in it reach the caller."""
import numpy as np
import pytest

import ceres_asker
from robust_problems import circle_problem, line_problem


def soft_l1(z):
    """SciPy's soft_l1 (scipy/optimize/_lsq/least_squares.py's formula)."""
    t = 1 + z
    return np.vstack([2 * (t ** 0.5 - 1), t ** -0.5, -0.5 * t ** -1.5])


def cauchy(z):
    return np.vstack([np.log1p(z), 1 / (1 + z), -1 / (1 + z) ** 2])


def smooth_truncated(z):
    inside = z <= 1
    return np.vstack([np.where(inside, z - z * z / 2, 0.5),
                      np.where(inside, 1 - z, 0.0),
                      np.where(inside, -1.0, 0.0)])


@pytest.mark.parametrize("name,kernel", [("soft_l1", soft_l1), ("cauchy", cauchy),
                                         ("smooth_truncated", smooth_truncated)])
@pytest.mark.parametrize("method", ["asker", "irls", "ceres"])
def test_a_callable_gives_the_named_losss_solve(name, kernel, method):
    fun, jac, start, _ = line_problem(3, 0.3, n=150)
    named = ceres_asker.least_squares(fun, start, jac=jac, loss=name, f_scale=0.7,
                                      method=method)
    mine = ceres_asker.least_squares(fun, start, jac=jac, loss=kernel, f_scale=0.7,
                                     method=method)
    np.testing.assert_allclose(mine.x, named.x, rtol=1e-9, atol=1e-12)
    assert mine.cost == pytest.approx(named.cost, rel=1e-9)
    np.testing.assert_allclose(mine.weights, named.weights, rtol=1e-7, atol=1e-12)
    assert mine.nit == named.nit and mine.status == named.status
    assert mine.loss is kernel


def test_asker_with_a_callable_kernel_finds_the_global_minimum():
    fun, jac, start, truth = circle_problem(1, 0.45, n=200)
    star = ceres_asker.least_squares(fun, truth, jac=jac, loss="smooth_truncated",
                                     method="irls", ftol=1e-12).cost
    r = ceres_asker.least_squares(fun, start, jac=jac, loss=smooth_truncated)
    assert r.cost == pytest.approx(star, rel=1e-4)


@pytest.mark.parametrize("method", ["asker", "ceres"])
def test_a_callable_loss_with_jac_sparsity(method):
    fun, jac, start, _ = line_problem(3, 0.3, n=150)
    pattern = np.ones((150, 2))
    sizes = []

    def recording(z):
        sizes.append(len(z))
        return cauchy(z)

    named = ceres_asker.least_squares(fun, start, jac=jac, loss="cauchy",
                                      jac_sparsity=pattern, method=method)
    mine = ceres_asker.least_squares(fun, start, jac=jac, loss=recording,
                                     jac_sparsity=pattern, method=method)
    np.testing.assert_allclose(mine.x, named.x, rtol=1e-9)
    assert mine.nit == named.nit
    # Batched in the sparse form too (its points are the problem's own z).
    assert len(sizes) - sum(size == 150 for size in sizes) < 50, sizes


@pytest.mark.parametrize("method", ["asker", "irls", "gnc", "moo", "ceres"])
def test_a_callable_loss_is_called_with_every_residual_at_once(method):
    # As SciPy calls it: once per pass over the residuals with the whole
    # array, not once per residual (with method='ceres' too, although Ceres
    # evaluates a loss per residual block: the batch is evaluated before
    # each of its evaluations).
    m = 300
    fun, jac, start, _ = line_problem(2, 0.4, n=m)
    sizes = []

    def recording(z):
        sizes.append(len(z))
        return cauchy(z)

    r = ceres_asker.least_squares(fun, start, jac=jac, loss=recording, method=method)
    named = ceres_asker.least_squares(fun, start, jac=jac, loss="cauchy", method=method)
    # (NumPy's log1p and Ceres' log(1 + s) may differ in the last bit.)
    np.testing.assert_allclose(r.x, named.x, rtol=1e-12)
    assert r.nit == named.nit
    full = sum(size == m for size in sizes)
    assert full >= r.nit and full <= 12 * (r.nit + 1), (full, r.nit)
    # The few single-residual calls (a block's own search) do not scale with m.
    assert len(sizes) - full < 50, sizes


def test_the_shape_is_checked_at_x0_as_scipy_does():
    fun, jac, start, _ = line_problem(0, 0.3, n=40)
    with pytest.raises(ValueError, match=r"`loss` callable has wrong shape.*\(3, 40\)"):
        ceres_asker.least_squares(fun, start, jac=jac, loss=lambda z: z)


class Boom(Exception):
    pass


def test_an_exception_in_the_loss_reaches_the_caller_mid_solve():
    fun, jac, start, _ = line_problem(0, 0.3, n=40)
    calls = [0]

    def exploding(z):
        calls[0] += 1
        if calls[0] > 5:  # (a solve calls it once per pass over the residuals)
            raise Boom("loss gave up")
        return cauchy(z)

    with pytest.raises(Boom, match="loss gave up") as info:
        ceres_asker.least_squares(fun, start, jac=jac, loss=exploding)
    assert any(tb.name == "exploding" for tb in info.traceback)


def test_a_wrong_shape_mid_solve_is_a_value_error():
    fun, jac, start, _ = line_problem(0, 0.3, n=40)
    calls = [0]

    def changing(z):
        calls[0] += 1
        return cauchy(z) if calls[0] <= 5 else np.zeros(3)

    with pytest.raises(ValueError, match="`loss` callable has wrong shape"):
        ceres_asker.least_squares(fun, start, jac=jac, loss=changing)


@pytest.mark.parametrize("method", ["asker", "ceres", "mhq"])
def test_a_callable_loss_with_two_threads(method):
    # Blocks evaluated on the thread pool take the GIL for the loss (with
    # 'ceres', Ceres' evaluation threads read the batch made before).
    fun, jac, start, _ = line_problem(3, 0.3, n=300)
    named = ceres_asker.least_squares(fun, start, jac=jac, loss="cauchy", num_threads=2,
                                      method=method)
    mine = ceres_asker.least_squares(fun, start, jac=jac, loss=cauchy, num_threads=2,
                                     method=method)
    np.testing.assert_allclose(mine.x, named.x, rtol=1e-9)
    assert mine.nit == named.nit


def test_mhq_lifts_a_callable_loss_in_rounds_not_per_residual():
    # M-HQ's lifting searches each residual's weight by ~60 evaluations of
    # the loss; the searches advance together, one call per round, so the
    # calls do not grow with m (they did: 3.4 million calls, 47 s, for
    # 2000 residuals).
    calls = {}
    for m in (100, 1000):
        fun, jac, start, _ = line_problem(2, 0.4, n=m)
        sizes = []

        def recording(z):
            sizes.append(len(z))
            return cauchy(z)

        r = ceres_asker.least_squares(fun, start, jac=jac, loss=recording, method="mhq")
        named = ceres_asker.least_squares(fun, start, jac=jac, loss="cauchy", method="mhq")
        np.testing.assert_allclose(r.x, named.x, rtol=1e-7)
        assert r.cost == pytest.approx(named.cost, rel=1e-9)
        assert r.nit > 2
        assert max(sizes) == m
        calls[m] = len(sizes)
        assert calls[m] < 1000 * (r.nit + 1), (calls[m], r.nit)
    assert calls[1000] < 2 * calls[100], calls
