"""Chebyshev kernels against polynomials, where they must be exact."""

import pickle

import numpy as np
import pytest

from hmdyn.model.cheb import BeamGrid, ccweights, chebpts, diffmat, interp, intmat


@pytest.mark.parametrize("N", [4, 9, 16, 33])
def test_derivative_and_integral_exact_on_polynomials(N):
    z = chebpts(N)
    rng = np.random.default_rng(N)
    c = rng.normal(size=N + 1)  # degree-N polynomial in zeta
    p = np.polynomial.Polynomial(c)
    f = p(z)
    scale = np.abs(c).sum()
    assert np.allclose(diffmat(N) @ f, p.deriv()(z), atol=1e-11 * scale * N**2)
    assert np.allclose(intmat(N) @ f, p.integ()(z) - p.integ()(0.0), atol=1e-13 * scale * N)
    assert ccweights(N) @ f == pytest.approx(p.integ()(1.0) - p.integ()(0.0), abs=1e-13 * scale)


def test_nodes_and_interpolation():
    z = chebpts(12)
    assert z[0] == 0.0 and z[-1] == 1.0 and np.all(np.diff(z) > 0)
    p = np.polynomial.Polynomial([1.0, -2.0, 0.5, 3.0])
    zo = np.linspace(0, 1, 17)
    assert np.allclose(interp(p(z), zo), p(zo), atol=1e-14)
    assert interp(p(z), 0.3) == pytest.approx(p(0.3), abs=1e-14)


def test_boundary_extension_imposes_clamp_and_free_end():
    g = BeamGrid(20)
    th = g.full(np.random.default_rng(0).normal(size=g.n))
    assert th[0] == 0.0
    assert abs(g.D[-1] @ th) < 1e-11
    assert np.allclose(g.D2E, (g.D2 @ g.E)[1:-1])


def test_grid_pickles_small():
    g = BeamGrid(24)
    _ = g.D2E  # caches must not be shipped
    blob = pickle.dumps(g)
    assert len(blob) < 200
    assert pickle.loads(blob).N == 24


def test_spectral_convergence_of_integral():
    errs = [abs(ccweights(N) @ np.exp(np.sin(3 * chebpts(N))) -
                ccweights(64) @ np.exp(np.sin(3 * chebpts(64)))) for N in (8, 16, 24)]
    assert errs[1] < 1e-3 * errs[0] and errs[2] < 1e-12


@pytest.mark.parametrize("N", [8, 16, 40])
def test_tail_sees_exactly_the_last_three_coefficients(N):
    """BeamGrid.tail is the largest of the last three Chebyshev coefficients over the largest:
    a polynomial whose top coefficient is T_{N-3} has none there (round-off: measured 1e-15 at
    most), one with T_{N-2} has the whole of its coefficient there (tail 1)."""
    g = BeamGrid(N)
    x = 2.0 * g.zeta - 1.0  # the grid's [0, 1] mapped to the Chebyshev interval

    def T(k):
        return np.cos(k * np.arccos(np.clip(x, -1.0, 1.0)))

    assert g.tail(T(N - 3) + 0.5 * T(1)) < 1e-12
    assert g.tail(T(N - 2) + 0.5 * T(1)) == pytest.approx(1.0, rel=1e-9)


def test_interpolation_works_row_by_row():
    """interp takes the nodal values on the last axis: a stack of two shapes is the two shapes
    interpolated one at a time, and each is exact for a polynomial of the grid's degree."""
    N = 12
    z = chebpts(N)
    zq = np.linspace(0.0, 1.0, 7)
    rows = np.stack([z**3 - z, z**12])
    np.testing.assert_allclose(interp(rows, zq), [zq**3 - zq, zq**12], atol=1e-13)
    np.testing.assert_allclose(interp(rows, zq)[1], interp(rows[1], zq), rtol=0, atol=1e-15)


def test_a_joined_grid_its_nodes_and_its_extension():
    """A grid split at joints (a programmed magnetization's breaks): each segment's nodes are
    the Chebyshev points mapped onto it (closed form), a joint appears twice with exactly the
    same value, and BeamGrid.from_zeta reads the grid back from its nodes (a result file's
    /grid/zeta). The extension E is exact on a polynomial that meets the boundary conditions
    (p(0) = 0, p'(1) = 0; degree 3 <= N on every segment): its interior values give back all
    nodal values, joints and tip included (measured 1.7e-16, held to 1e-13), and the joint
    conditions hold on random unknowns: both copies of a joint equal, theta_zeta equal from
    both sides (measured 8.5e-14 where |theta_zeta| reaches 480, held to 1e-11)."""
    N, breaks = 8, (0.3, 0.65)
    g = BeamGrid(N, breaks)
    edges = (0.0, *breaks, 1.0)
    want = np.concatenate([a + (b - a) * chebpts(N)
                           for a, b in zip(edges[:-1], edges[1:], strict=True)])
    np.testing.assert_allclose(g.zeta, want, rtol=0, atol=1e-15)
    for k, x in enumerate(breaks, start=1):
        assert g.zeta[k * (N + 1) - 1] == g.zeta[k * (N + 1)] == x
    back = BeamGrid.from_zeta(g.zeta)
    assert (back.N, back.breaks) == (N, breaks)
    assert BeamGrid.from_zeta(BeamGrid(12).zeta) == BeamGrid(12)

    # int_0^zeta of a polynomial of degree <= N, across the joints, exactly (measured 2.2e-16)
    q = np.polynomial.Polynomial([0.3, -1.1, 2.0, 0.7])
    np.testing.assert_allclose(g.J0 @ q(g.zeta), q.integ()(g.zeta), rtol=0, atol=1e-14)
    # and interpolated segment by segment, a joint included, exactly (measured 2.8e-17)
    zo = np.array([0.0, 0.1, 0.3, 0.5, 0.65, 0.9, 1.0])
    np.testing.assert_allclose(g.interp(q(g.zeta), zo), q(zo), rtol=0, atol=1e-14)
    p = np.polynomial.Polynomial([0.0, -1.2, 0.9, -0.2])  # p(0) = 0
    p = p - p.deriv()(1.0) * np.polynomial.Polynomial([0.0, 1.0])  # p'(1) = 0 (adds c z)
    full = g.E @ p(g.zeta[g.inner])
    np.testing.assert_allclose(full, p(g.zeta), rtol=0, atol=1e-13)
    th = g.full(np.random.default_rng(3).normal(size=g.n))
    dth = g.D @ th
    assert th[0] == 0.0 and abs(dth[-1]) < 1e-10
    for k in range(1, g.K):
        left, right = k * (N + 1) - 1, k * (N + 1)
        assert th[left] == pytest.approx(th[right], abs=1e-12)
        assert dth[left] == pytest.approx(dth[right], abs=1e-11)


@pytest.mark.parametrize("breaks", [(0.0,), (1.0,), (0.5, 0.5), (0.7, 0.3), (-0.1,), (1.2,)])
def test_a_break_must_make_two_segments_of_positive_length(breaks):
    """A break at an end of the beam or repeated makes a segment of no length (its Chebyshev
    map divides by the segment's length), out of order a negative one: each is refused."""
    with pytest.raises(ValueError, match="breaks must increase strictly inside"):
        BeamGrid(8, breaks)


def test_a_grid_is_recognised_from_its_nodes_only_to_round_off():
    """``BeamGrid.from_zeta`` reads a result file's nodes: they are the grid's as written (the
    same formula, to round-off); nodes moved by 1e-10 are no grid's (the check is 1e-13)."""
    g = BeamGrid(12, (0.4,))
    assert BeamGrid.from_zeta(g.zeta) == g
    z = g.zeta.copy()
    z[3] += 1e-10
    with pytest.raises(ValueError, match="not those of a Chebyshev grid"):
        BeamGrid.from_zeta(z)
