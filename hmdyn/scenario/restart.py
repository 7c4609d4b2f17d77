"""The state a dynamic run restarts from (``initial.from``): the last state of an earlier
result file, checked before the work starts. Used by the pre-flight and by
:func:`hmdyn.analyses.dynamic_run.initial_state`; a module of its own so neither imports the
other."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..errors import ScenarioError, one_line
from .scenario_type import Scenario

__all__ = ["restart_state"]


def _resolve(sc: Scenario) -> Path:
    src = Path(sc.initial.from_path)
    return src if src.is_absolute() else Path(sc.base_dir) / src


def restart_state(sc: Scenario):
    """``(theta, theta_tau, zeta, tau)`` of the last state of ``initial.from``, checked: the file
    exists, is HDF5, is a dynamic result (/state/theta, /state/theta_tau, /grid/zeta,
    /time/tau), the widths agree and the last state is finite. Each failure is one line."""
    from ..results import io

    src = _resolve(sc)
    where = f"{sc.source}: initial.from: {one_line(str(src))}"
    if not src.exists():
        raise ScenarioError(f"{where}: no such file")
    if src.is_dir():
        raise ScenarioError(f"{where}: is a folder, not a result file")
    if not os.access(src, os.R_OK):
        raise ScenarioError(f"{where}: cannot read it (permission denied)")
    names = ("state/theta", "state/theta_tau", "grid/zeta", "time/tau")
    try:
        got = io.read_last(src, names)
    except io.ResultFileError as exc:
        why = str(exc).removeprefix(f"{src}: ")
        if why.startswith("not a readable HDF5 file"):
            why = "not an HDF5 file, or a truncated one (it cannot be opened)"
        raise ScenarioError(one_line(f"{where}: {why}")) from None
    try:
        if any(got[k] is None for k in names):
            raise ValueError
        (sth, th), (som, om), (_, zeta), (stau, tau) = (
            (got[k][0], np.asarray(got[k][1], dtype=float)) for k in names)
    except (TypeError, ValueError):
        raise ScenarioError(f"{where}: not a dynamic result file (it needs /state/theta, "
                            "/state/theta_tau, /grid/zeta and /time/tau, numbers)") from None
    n = zeta.size
    if zeta.ndim != 1 or n < 5:
        raise ScenarioError(f"{where}: /grid/zeta has {zeta.shape} values (allowed: one row "
                            "of N + 1 >= 5 nodes)")
    for name, shape in (("theta", sth), ("theta_tau", som)):
        if len(shape) != 2 or shape[1] != n or shape[0] < 1:
            raise ScenarioError(f"{where}: /state/{name} has shape {shape}, not (times, "
                                f"{n}) as /grid/zeta ({n} nodes)")
    if sth[0] != som[0] or tuple(stau) != (sth[0],):
        raise ScenarioError(f"{where}: /state/theta, /state/theta_tau and /time/tau hold "
                            f"different numbers of times ({sth[0]}, {som[0]}, "
                            f"{stau[0] if stau else 0})")
    tau = np.atleast_1d(tau)
    if not (np.isfinite(th).all() and np.isfinite(om).all() and np.isfinite(tau[-1])):
        raise ScenarioError(f"{where}: the last state (tau = {tau[-1]:g}) is not finite "
                            "(NaN or inf in /state/theta or /state/theta_tau)")
    return th, om, zeta, float(tau[-1])
