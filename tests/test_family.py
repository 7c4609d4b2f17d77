"""analysis: family and the workspaces (the paper's Figs. 2, 4, 9, 10), run from the committed
scenario files (some with fewer angles, to stay cheap) and checked against closed forms, the
paper's statements and the paper's shooting."""

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

from hmdyn.model.physics import Beam
from hmdyn.orchestrator import compute
from hmdyn.scenario import loads
from hmdyn.statics import shooting

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def run_scenario(name, **replace):
    """The computed tree (hmdyn.orchestrator.compute) of scenarios/<name>.yaml, with text
    replacements (e.g. fewer angles)."""
    text = (SCENARIOS / f"{name}.yaml").read_text()
    for old, new in replace.items():
        assert old in text
        text = text.replace(old, new)
    sc = loads(text, f"{name}.yaml")
    tree, _ = compute(sc)
    curves = [tree["family"][k] for k in sorted(tree["family"]) if k.startswith("c")]
    return sc, curves, tree.get("workspace")


def alpha_of(curve):
    return float(curve["@attrs"]["alpha_deg"])


def elastica(theta_L, alpha):
    """Wang et al.'s inextensible hard-magnetic elastica in closed form (first integral of
    theta'' + P sin(alpha - theta) = 0, theta(0) = 0, theta'(1) = 0):
    theta'^2 = 2 P (cos(alpha - theta_L) - cos(alpha - theta)), so that
    sqrt(2 P) = int_0^theta_L dtheta / sqrt(cos(alpha - theta_L) - cos(alpha - theta)),
    and the tip (dx, dy) = int_0^theta_L (cos, sin)(theta) dtheta / theta'. Substituting
    theta = theta_L - u^2 and cos A - cos B = 2 sin((A + B)/2) sin((B - A)/2) removes the
    square-root singularity at the tip.
    Returns (P, dx, dy) for a B2 shape (0 < theta_L < alpha)."""
    c = alpha - theta_L

    def integral(f):
        def g(u):
            # 2u / sqrt(cos c - cos(c + u^2)), with sin(u^2/2) / (u^2/2) = sinc(u^2 / 2pi)
            return 2.0 * f(theta_L - u * u) / np.sqrt(np.sin(c + 0.5 * u * u)
                                                       * np.sinc(u * u / (2 * np.pi)))

        return quad(g, 0.0, np.sqrt(theta_L), epsabs=1e-13, epsrel=1e-12, limit=200)[0]

    root2P = integral(lambda th: 1.0)
    return (0.5 * root2P**2, integral(np.cos) / root2P, integral(np.sin) / root2P)


# --------------------------------------------------------------------------- Fig. 2
def test_fig2_b2_at_90_deg_for_three_aspect_ratios():
    """Fig. 2: B2 under a perpendicular field for L/h = 10, 20.5, 40 (S = 12 (L/h)^2). At small
    P the linear solution theta'' = -P gives theta_L = P/2 (the first point, P = 0.014..0.017:
    within 1e-4 relative, measured 1.8e-5 to 2.7e-5, the O(P) next term); theta_L rises
    monotonically toward alpha = 90 deg without reaching it (Sec. 4); the end of each curve is
    the shooting equilibrium at P* = 0.01 (measured 6.4e-13 at most; held to 1e-11, where 1e-9
    stood)."""
    sc, curves, _ = run_scenario("fig2_alpha90_aspect_ratios")
    assert [c["@attrs"]["slenderness"] for c in curves] == [10.0, 20.5, 40.0]
    for c in curves:
        P, th = np.asarray(c["P"]), np.asarray(c["theta_L"])
        assert P[0] == 0.0 and th[0] == 0.0
        assert th[1] / P[1] == pytest.approx(0.5, rel=1e-4)
        assert np.all(np.diff(th) > 0) and th[-1] < np.pi / 2
        beam = Beam(12.0 * c["@attrs"]["slenderness"] ** 2)
        theta = np.asarray(c["theta"])
        s = shooting.solve(P[-1], np.pi / 2, beam, float(_D0(theta.shape[1] - 1) @ theta[-1]))
        assert th[-1] == pytest.approx(shooting.shoot(s, P[-1], np.pi / 2, beam).theta[-1, 0],
                                       abs=1e-11)


# --------------------------------------------------------------------------- Fig. 4
def test_fig4ab_b2_is_wangs_elastica():
    """Fig. 4a-b (inextensible, P up to 10, alpha = 30..180 deg): every point of every B2
    curve lies on Wang et al.'s closed-form elastica (P from theta_L to 1e-10 relative, tip to
    1e-11; measured 3.9e-13 and 9e-14; the comparison the paper makes). Sec. 4: theta_L rises
    monotonically and tends to alpha without touching it; delta_y rises monotonically for
    alpha <= 90 deg and rises then falls for alpha > 90 deg: measured, with its maximum at
    P = 5.4 (150 deg) and 4.3 (180 deg); at 120 deg it is still rising at the window's end,
    P = 10, so only its slowing is checked there."""
    sc, curves, _ = run_scenario("fig4ab_wang_alpha_sweep")
    assert [alpha_of(c) for c in curves] == [30.0, 60.0, 90.0, 120.0, 150.0, 180.0]
    for c in curves:
        a = np.radians(alpha_of(c))
        P, th = np.asarray(c["P"]), np.asarray(c["theta_L"])
        dx, dy = np.asarray(c["dx"]), np.asarray(c["dy"])
        bent = th > 1e-3  # at 180 deg the branch starts straight, up to the pitchfork
        for k in np.nonzero(bent)[0][::4]:
            Pk, dxk, dyk = elastica(th[k], a)
            assert P[k] == pytest.approx(Pk, rel=1e-10)
            assert (dx[k], dy[k]) == pytest.approx((dxk, dyk), abs=1e-11)
        assert np.all(np.diff(th[bent]) > 0) and th[-1] < a
        k_max = int(np.argmax(dy))
        if alpha_of(c) <= 90.0:
            assert k_max == len(dy) - 1 and np.all(np.diff(dy[bent]) > 0)
        elif alpha_of(c) == 120.0:
            slope = np.diff(dy) / np.diff(P)
            assert slope[-1] < 0.1 * np.max(slope)
        else:
            assert 0 < k_max < len(dy) - 1 and dy[-1] < dy[k_max] - 1e-2


def test_fig4c_b2_workspace():
    """Fig. 4c (inextensible, B2 from P = 0 to theta_L = 0.999 alpha): the lower edge of the
    workspace is the undeformed tip (1, 0) at every angle (Sec. 4), from P = 0, or at 180 deg
    from the pitchfork P = (pi/2)^2 (the inextensible Eq. 26); the upper edge is Wang's
    elastica at theta_L = 0.999 alpha (P to 1e-10 relative, tip to 1e-11)."""
    sc, curves, ws = run_scenario("fig4c_b2_workspace", **{"num: 18": "num: 4"})
    S = sc.beam.S
    alphas = np.array([alpha_of(c) for c in curves])
    np.testing.assert_allclose(ws["lower"]["alpha_deg"], alphas)
    np.testing.assert_allclose(ws["lower"]["dx"], 1.0, atol=1e-12)
    np.testing.assert_allclose(ws["lower"]["dy"], 0.0, atol=1e-12)
    pf = 3.0 * (np.pi / 2) ** 2 / S  # P* = 3 P / S at P = (pi / 2)^2
    np.testing.assert_allclose(ws["lower"]["pstar"], np.where(alphas == 180.0, pf, 0.0),
                               rtol=1e-8, atol=1e-15)
    for c, a_deg, ux, uy, up in zip(curves, alphas, ws["upper"]["dx"], ws["upper"]["dy"],
                                    ws["upper"]["pstar"], strict=True):
        a = np.radians(a_deg)
        assert c["theta_L"][-1] == pytest.approx(0.999 * a, abs=1e-10)
        P, dx, dy = elastica(0.999 * a, a)
        assert up == pytest.approx(3.0 * P / S, rel=1e-10)
        assert (ux, uy) == pytest.approx((dx, dy), abs=1e-11)


# --------------------------------------------------------------------------- Fig. 9
def test_fig9_b3_family_follows_the_papers_description():
    """Fig. 9 (B3, L/h = 20.5, P* up to 0.05). Sec. 4: theta_L decreases monotonically toward
    -2 pi + alpha; delta_y first decreases then rises for alpha > 150 deg and rises
    monotonically for alpha <= 150 deg. Measured: monotone at 30..120 deg, a dip at 170 and
    180 deg, and a dip at 150 deg too (by 0.011, from -0.771 to -0.782): the paper's boundary
    lies a little below 150 deg. Each curve starts at its first fold: at 180 deg the
    pitchfork of Eq. 26 (straight beam), elsewhere a fold of the paper's shooting."""
    sc, curves, _ = run_scenario("fig9_b3_family")
    beam = sc.beam
    for c in curves:
        a_deg = alpha_of(c)
        a = np.radians(a_deg)
        th, dy = np.asarray(c["theta_L"]), np.asarray(c["dy"])
        assert np.all(np.diff(th) < 0) and th[-1] > -2 * np.pi + a
        k_min = int(np.argmin(dy))
        if a_deg >= 150.0:
            assert 0 < k_min < len(dy) - 1 and dy[k_min] < dy[0] - 1e-2
        else:
            assert np.all(np.diff(dy) > 0)
        P0 = float(c["P"][0])
        if a_deg == 180.0:
            assert c["pstar"][0] == pytest.approx(1.5 * (1 - np.sqrt(1 - np.pi**2 / beam.S)),
                                                  rel=1e-9)
        elif a_deg in (30.0, 120.0):  # two angles by shooting (each fold costs ~1 s)
            s0 = float(np.asarray(c["theta"])[0] @ _D0(np.asarray(c["theta"]).shape[1] - 1))
            _, P_fold = shooting.fold(1.001 * P0, 1.001 * s0, a, beam)
            assert P0 == pytest.approx(P_fold, rel=1e-9)


def _D0(N):
    from hmdyn.model.cheb import BeamGrid

    return BeamGrid(N).D[0]


# --------------------------------------------------------------------------- Fig. 10
def test_fig10_b3_workspace():
    """Fig. 10 (B3 from the first fold to theta_L = 0.999 (-2 pi + alpha)): at 180 deg the
    lower edge is the straight beam at the pitchfork of Eq. 26, compressed by the stretch
    eps = (P/S) cos(alpha) = -P/S (dx = 1 - P/S, dy = 0); the lower edge's P* falls as alpha
    rises toward 180 deg (the Fig. 8 locus); the upper edge ends each curve on the stop
    condition, an equilibrium of the paper's shooting: its tip angle to 2e-7 (measured 6.9e-8
    at 30 deg, where P = 84.7 and the family's N = 40 leaves a Chebyshev tail of 1e-8, above
    statics.RESOLUTION_TOL; 1.1e-9 at 80 deg; <= 1e-10 at 130 and 180 deg)."""
    sc, curves, ws = run_scenario("fig10_b3_workspace", **{"num: 16": "num: 4"})
    beam = sc.beam
    alphas = ws["lower"]["alpha_deg"]
    assert list(alphas) == [30.0, 80.0, 130.0, 180.0]
    pf = 1.5 * (1 - np.sqrt(1 - np.pi**2 / beam.S))  # Eq. 26, n = 1
    P_pf = beam.P(pf)
    assert ws["lower"]["pstar"][-1] == pytest.approx(pf, rel=1e-9)
    assert ws["lower"]["dx"][-1] == pytest.approx(1.0 - P_pf / beam.S, abs=1e-10)
    assert ws["lower"]["dy"][-1] == pytest.approx(0.0, abs=1e-10)
    assert np.all(np.diff(ws["lower"]["pstar"]) < 0)
    for c, a_deg in zip(curves, alphas, strict=True):
        a = np.radians(a_deg)
        target = 0.999 * (a - 2 * np.pi)
        assert c["theta_L"][-1] == pytest.approx(target, abs=1e-10)
        theta = np.asarray(c["theta"])
        P = float(c["P"][-1])
        s = shooting.solve(P, a, beam, float(_D0(theta.shape[1] - 1) @ theta[-1]))
        assert shooting.shoot(s, P, a, beam).theta[-1, 0] == pytest.approx(target, abs=2e-7)
