"""Shared fixtures. BLAS threads are pinned to one: the dense solves here are small."""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import pytest  # noqa: E402

from hmdyn.model.physics import Beam, slenderness_to_S  # noqa: E402

#: the paper's beam (Secs. 3-4): L/h = 20.5
PAPER_SLENDERNESS = 20.5


@pytest.fixture(scope="session")
def paper_beam():
    return Beam(slenderness_to_S(PAPER_SLENDERNESS), extensible=True)


@pytest.fixture(scope="session")
def make_scene():
    """``make_scene(overrides=None, **kw)``: the base dynamic scene of tests/scenes.py with
    key-path overrides (``{"model.damping.viscous": 0.2}`` or ``model__damping__viscous=0.2``)."""
    from scenes import make_scene

    return make_scene


@pytest.fixture(scope="session")
def diagram170(paper_beam):
    from hmdyn.statics import branch_diagram

    return branch_diagram(paper_beam, 170.0, 0.02)


@pytest.fixture(scope="session")
def diagram180(paper_beam):
    from hmdyn.statics import branch_diagram

    return branch_diagram(paper_beam, 180.0, 0.02)


@pytest.fixture(scope="session")
def fd_main_ramp():
    """The main job's ramp (0.14 deg/tau at P* = 0.004, default damping) through the B3 fold,
    by the independent finite-difference reference (tests/reference_fd.py) on n = 32 and 64.

    Time is counted from ``tau0``, where the main job's field (180 deg at tau = 0, 110 deg at
    tau = 500) passes 127 deg, 1.8 deg before the fold; the beam starts there on B3 at rest.
    The quasi-static motion it leaves out is too slow to matter: a start at 126 deg gives
    the same snap to 4e-5 tau. Returns ``{"tau0", "program", "every", 32: run, 64: run}``
    with ``run = (tau, alpha_deg, theta_L)``.
    """
    from reference_fd import FDBeam
    from reference_fd import simulate as fd_simulate

    S = slenderness_to_S(PAPER_SLENDERNESS)
    tau0 = 500.0 * (180.0 - 127.0) / 70.0
    program = [(0.0, 127.0, 0.004), (400.0 - tau0, 124.0, 0.004), (425.0 - tau0, 124.0, 0.004)]
    out = {"tau0": tau0, "program": program, "every": 0.05}
    P = S * 0.004 / 3.0  # Eq. 15: P = S P* / 3
    for n in (32, 64):
        beam = FDBeam(S, n, c=0.3, eta=0.01)
        out[n] = fd_simulate(beam, program, beam.b3(P, 127.0), out["every"])
    return out
