"""``analysis: critical_points`` and ``hmdyn folds``, which goes through it: the first critical
points at one field angle, held to shooting, to the linearised Eq. 18b and to a symmetry."""

import json
import math
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from references import FOLD1_PSTAR_170, FOLD2_PSTAR_170, assert_shooting_critical

import hmdyn
from hmdyn.model.physics import Beam
from hmdyn.scenario import ScenarioError, loads

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "scenarios" / "critical_points_alpha170.yaml"
HMDYN = [sys.executable, "-m", "hmdyn"]


def _scene(alpha, count=2, beam="slenderness: 20.5"):
    return loads(f"analysis: critical_points\nbeam: {{{beam}}}\nfield: {{alpha_deg: {alpha}}}\n"
                 f"critical_points: {{count: {count}}}\n", "cp.yaml")


def test_the_folds_at_170_deg_are_those_of_shooting():
    """Both folds at 170 deg (L/h = 20.5) equal the paper's shooting: the table's P* to half a
    unit of its last digit, 5e-11 (plus the measured collocation-shooting difference, 3e-13
    relative, hence 6e-11) and the 13-digit second fold to 1e-10 relative (measured 2.5e-12);
    and each stored shape is, shot from its clamp slope, an equilibrium with a singular
    Jacobi field (references.assert_shooting_critical)."""
    r = hmdyn.run(hmdyn.load(SHIPPED).replace({"critical_points.count": 2}))
    assert r.kind == ["fold", "fold"]
    assert r.pstar[0] == pytest.approx(FOLD1_PSTAR_170, abs=6e-11)
    assert r.pstar[1] == pytest.approx(FOLD2_PSTAR_170, rel=1e-10)
    beam = Beam(12 * 20.5**2, extensible=True)
    for i in range(2):
        assert_shooting_critical(beam, 170.0, SimpleNamespace(theta=r.theta[i], P=r.P[i]))
    # the stored centerline ends at the stored tip (Eq. 17 on the same shape; round-off)
    np.testing.assert_allclose(r.x[:, -1], r.dx, atol=1e-12)
    np.testing.assert_allclose(r.y[:, -1], r.dy, atol=1e-12)


@pytest.mark.parametrize("extensible", [False, True])
def test_the_pitchforks_at_180_deg_are_those_of_the_linearised_eq18b(extensible):
    """At 180 deg, Eq. 18b linearised about the straight beam is theta'' + (P - P^2/S) theta = 0
    (sin(pi - theta) ~ theta, sin(2 pi - 2 theta) ~ -2 theta) with theta(0) = theta'(1) = 0:
    pitchforks where P - P^2/S = ((2n - 1) pi / 2)^2, the smaller root P = (S - sqrt(S^2 - 4 S
    k^2)) / 2; without the stretching term P = ((2n - 1) pi / 2)^2 (2.4674, 22.207, 61.685).
    Tolerance 1e-12 relative: the discrete eigenvalue of the spectral operator, measured within
    1.4e-14 (inextensible) and 5e-15 (extensible)."""
    S = 12 * 20.5**2
    r = hmdyn.run(_scene(180, 3, f"slenderness: 20.5, extensible: {str(extensible).lower()}"))
    k2 = np.array([((2 * n - 1) * math.pi / 2) ** 2 for n in (1, 2, 3)])
    P = (S - np.sqrt(S * S - 4 * S * k2)) / 2 if extensible else k2
    assert r.kind == ["pitchfork"] * 3
    np.testing.assert_allclose(r.P, P, rtol=1e-12)
    assert np.all(r.theta_L == 0.0) and np.all(np.abs(r.theta) < 1e-12)  # the straight beam


def test_the_mirror_angle_mirrors_the_points_and_zero_has_none():
    """Eq. 18b is odd under (alpha, theta) -> (360 deg - alpha, -theta), so the folds at 190
    deg are those of 170 deg. hmdyn.statics.folds gets them by mirroring the 170-deg locus, so
    they are held here to what shooting finds at 190 deg itself, with no mirror (issue 21: they
    were held to the code's own mirror): the 170-deg shooting folds of tests/references.py (as
    in the test above: measured 2.8e-11 and 2.4e-12), the fold shooting locates at 190 deg
    from a seed 0.1 % off (measured 1.8e-12 relative; held to 1e-10), each stored shape a
    singular equilibrium of the 190-deg shooting (references.assert_shooting_critical), its
    tip angle the shot's (measured 3e-14; held to 1e-11) and of the other sign than at 170 deg
    (-1.0986 and +0.4881 there: +1.0986 and -0.4881 here). At 0 deg the
    straight beam is stable for every P (no critical point, empty arrays)."""
    from hmdyn.model.cheb import BeamGrid
    from hmdyn.statics import shooting

    b = hmdyn.run(_scene(190))
    assert b.kind == ["fold", "fold"]
    assert b.pstar[0] == pytest.approx(FOLD1_PSTAR_170, abs=6e-11)
    assert b.pstar[1] == pytest.approx(FOLD2_PSTAR_170, rel=1e-10)
    beam, a = Beam(12 * 20.5**2, extensible=True), math.radians(190.0)
    for i in range(2):
        assert_shooting_critical(beam, 190.0, SimpleNamespace(theta=b.theta[i], P=b.P[i]))
        s0 = float(BeamGrid(len(b.theta[i]) - 1).D[0] @ b.theta[i])
        _, P_fold = shooting.fold(1.001 * b.P[i], 1.001 * s0, a, beam)
        assert b.P[i] == pytest.approx(P_fold, rel=1e-10)
        shot = shooting.shoot(s0, b.P[i], a, beam).theta[-1, 0]
        assert b.theta_L[i] == pytest.approx(shot, abs=1e-11)
    assert b.theta_L[0] > 0 > b.theta_L[1]  # the mirror of 170 deg's signs (-, +)
    none = hmdyn.run(_scene(0))
    assert len(none.kind) == 0 and none.pstar.shape == (0,) and none.theta.shape[0] == 0


def _cli(*args):
    r = subprocess.run([*HMDYN, "folds", *args], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return r.stdout


@pytest.mark.parametrize("alpha, count", [(170, 2), (180, 3)])
def test_hmdyn_folds_prints_the_analysis_result(alpha, count):
    """``hmdyn folds`` prints the analysis's numbers in its fixed format (the lines the command
    printed before it went through the analysis, the format written out here) and its JSON
    holds them to the bit."""
    r = hmdyn.run(_scene(alpha, count))
    lines = [f"alpha = {alpha} deg, S = 5043 (L/h = 20.5)"] + [
        f"  {k:9s} P* = {ps:.10f}  P = {P:.8f}  theta_L = {t:+.6f}  (dx, dy) = ({x:.6f}, "
        f"{y:+.6f})" for k, ps, P, t, x, y in zip(r.kind, r.pstar, r.P, r.theta_L, r.dx, r.dy,
                                                  strict=True)]
    flags = ["--alpha", str(alpha), "--slenderness", "20.5", "--count", str(count)]
    assert _cli(*flags).splitlines() == lines
    d = json.loads(_cli(*flags, "--json"))
    assert d["alpha_deg"] == alpha and d["S"] == 12 * 20.5**2
    assert d["folds"] == [{"kind": k, **{q: float(r[f"critical_points/{q}"][i])
                                         for q in ("pstar", "P", "theta_L", "dx", "dy")}}
                          for i, k in enumerate(r.kind)]


def test_hmdyn_run_writes_the_file_and_figures(tmp_path):
    """``hmdyn run`` of the shipped scenario writes the layout of docs/output.md and both default
    figures; the file holds what the in-memory run gives (the same computation)."""
    r = subprocess.run([*HMDYN, "run", str(SHIPPED), "-o", str(tmp_path), "-q"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    name = SHIPPED.stem
    assert {p.name for p in tmp_path.iterdir()} == {
        f"{name}.h5", f"{name}_theta_L.png", f"{name}_shapes.png"}
    back, mem = hmdyn.open(tmp_path / f"{name}.h5"), hmdyn.run(hmdyn.load(SHIPPED))
    assert back.analysis == "critical_points" and len(back.kind) == 4
    # the first two are the shooting folds of tests/references.py (as in the first test)
    assert back.pstar[0] == pytest.approx(FOLD1_PSTAR_170, abs=6e-11)
    assert back.pstar[1] == pytest.approx(FOLD2_PSTAR_170, rel=1e-10)
    assert back["critical_points"]["@attrs"]["alpha_deg"] == 170.0
    for k in ("pstar", "P", "theta_L", "dx", "dy", "N", "zeta", "theta", "x", "y"):
        np.testing.assert_array_equal(back[f"critical_points/{k}"], mem[f"critical_points/{k}"])
    assert back.theta.shape == (4, len(back.zeta))


@pytest.mark.parametrize("N", [4, 8])
def test_a_coarse_explicit_N_is_raised_along_the_locus_and_ends(N):
    """``--N`` below 11 never grew (1.5 N rounded down to a multiple of 8 is N or less): the
    command looped forever at N = 8 and 10 and raised a traceback at N = 4. The locus now
    raises N to the next multiple of 8 at least, and the folds are those of shooting: the
    first to the table's digit (6e-11, as above), the second to 1e-9 relative (located at
    N = 24, measured 4.7e-10; at the default N = 40, 2.5e-12). A hang fails by the timeout."""
    r = subprocess.run([*HMDYN, "folds", "--alpha", "170", "--slenderness", "20.5", "--N",
                        str(N), "--json"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    ps = [f["pstar"] for f in json.loads(r.stdout)["folds"]]
    assert ps[0] == pytest.approx(FOLD1_PSTAR_170, abs=6e-11)
    assert ps[1] == pytest.approx(FOLD2_PSTAR_170, rel=1e-9)
    res = hmdyn.run(loads(f"analysis: critical_points\nbeam: {{slenderness: 20.5}}\n"
                          f"field: {{alpha_deg: 170}}\nnumerics: {{N: {N}}}\n", "cp.yaml"))
    assert np.all(res.N > N) and res.theta.shape[1] == max(res.N) + 1  # raised, stored exactly


def test_pitchforks_the_grid_does_not_resolve_are_refused():
    """At 180 deg the n-th pitchfork's critical mode is sin((2n - 1) pi zeta / 2) (the
    linearised Eq. 18b above); on the default N = 40 its Chebyshev tail passes
    RESOLUTION_TOL (1e-8) at n = 13 (3e-8), and P then drifts from the closed form (8 % by
    n = 24, where the list held repeated P). Refused, naming the N whose grid resolves the
    14th mode by the same measure (48); at it every P is ((2n - 1) pi / 2)^2 of the
    inextensible beam to 1e-12 relative (measured 2.9e-13)."""
    text = ("analysis: critical_points\nbeam: {slenderness: 20.5, extensible: false}\n"
            "field: {alpha_deg: 180}\ncritical_points: {count: 14}\n")
    with pytest.raises(ScenarioError, match=r"^cp\.yaml: numerics\.N: the automatic 40 does "
                       r"not resolve pitchfork 13 .* set numerics\.N: 48$"):
        hmdyn.run(loads(text, "cp.yaml"))
    r = hmdyn.run(loads(text + "numerics: {N: 48}\n", "cp.yaml"))
    np.testing.assert_allclose(r.P, [((2 * n - 1) * math.pi / 2) ** 2 for n in range(1, 15)],
                               rtol=1e-12)


def test_two_families_ending_on_one_point_are_refused(tmp_path):
    """Each family's fold locus is followed on its own, and two distinct families cannot share
    a critical point at one angle; at 170 deg (L/h = 20.5) the loci of the 5th and 6th
    families end on one fold at every N (P* = 0.1343958996), so a list of 6 would hold it
    twice and miss the 6th family's own. Refused in one line (scenario and command), naming
    the count below the repeat; 5 points are distinct (theta_L alternates in sign, as the
    families born at the pitchforks alternate)."""
    five = hmdyn.run(_scene(170, 5))
    assert len(set(np.round(five.pstar, 8))) == 5
    assert np.all(np.sign(five.theta_L) == [-1, 1, -1, 1, -1])
    with pytest.raises(ScenarioError, match=r"^cp\.yaml: critical_points\.count: 6: points 5 "
                       r"and 6 at alpha = 170 deg are one critical point .*lower "
                       r"critical_points\.count to 4$"):
        hmdyn.run(_scene(170, 6))
    r = subprocess.run([*HMDYN, "folds", "--alpha", "170", "--slenderness", "20.5", "--count",
                        "6"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stdout == "" and r.stderr.count("\n") == 1
    assert r.stderr.startswith("hmdyn: error: --count 6: points 5 and 6") and (
        r.stderr.rstrip().endswith("lower --count to 4"))
