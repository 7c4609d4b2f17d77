"""The histories of a run at given times (field, theta, its rate, tip, energies), each computed
when first read.

:func:`hmdyn.dynamics.integrate.integrate` reads them all for its outputs; the events sample the
solver's interpolant at many times and often read one of them (the settling time's root search
reads theta_L alone, at each of its iterations), so :func:`histories` computes none until it is
read: the same numbers, by the same formulas, as when all are computed at once.
"""

from __future__ import annotations

from collections.abc import MutableMapping

import numpy as np

from ..model.geometry import tip

__all__ = ["KEYS", "Histories", "histories"]

#: what a history holds, in the order of :class:`hmdyn.dynamics.solver_options.DynamicResult`
KEYS = ("tau", "alpha_deg", "pstar", "theta", "theta_tau", "theta_L", "dx", "dy", "kinetic",
        "potential")


class Histories(MutableMapping):
    """``{key: array}`` for :data:`KEYS` at the times ``tau``, each computed on first read,
    and whatever a caller adds (a dense window's ``spacing``)."""

    def __init__(self, model, program, tau, Y, YP):
        self._model, self._program, self._Y, self._YP = model, program, Y, YP
        self._v = {"tau": tau}  # the histories read so far (and the shared pieces, "_...")
        self._extra: dict = {}

    def __getitem__(self, key):
        if key in self._extra:
            return self._extra[key]
        if key not in self._v:
            if key not in KEYS:
                raise KeyError(key)
            self._v[key] = getattr(self, "_" + key)()
        return self._v[key]

    def __setitem__(self, key, value):
        if key in KEYS:
            self._v[key] = value
        else:
            self._extra[key] = value

    def __delitem__(self, key):
        del self._extra[key]

    def __iter__(self):
        yield from KEYS
        yield from self._extra

    def __len__(self):
        return len(KEYS) + len(self._extra)

    # the field at the times
    def _alpha_deg(self):
        return np.asarray(self._program.alpha_deg(self["tau"]), dtype=float)

    def _pstar(self):
        return np.asarray(self._program.pstar(self["tau"]), dtype=float)

    def _field(self):
        """``(P, alpha)`` at the times (Eq. 15; alpha in radians)."""
        if "_field" not in self._v:
            self._v["_field"] = (self._model.beam.P(self["pstar"]), np.deg2rad(self["alpha_deg"]))
        return self._v["_field"]

    def _split(self):
        if "_split" not in self._v:
            self._v["_split"] = self._model.split(self._Y)
        return self._v["_split"]

    # the state
    def _theta(self):
        return self._model.full(self._split()[0])

    def _theta_tau(self):
        model, omega = self._model, self._split()[1]
        if self._YP is not None:
            rate = self._YP[:, : model.n]
        elif omega is not None:
            rate = omega
        else:  # overdamped: theta_tau is the right-hand side itself
            P, alpha = self._field()
            rate = np.array([model.rhs(yk, Pk, ak)
                             for yk, Pk, ak in zip(self._Y, P, alpha, strict=True)])
        return model.full(rate)

    def _theta_L(self):
        return self["theta"][:, -1].copy()

    def _tip(self):
        if "_tip" not in self._v:
            P, alpha = self._field()
            m = self._model
            self._v["_tip"] = tip(self["theta"], m.grid, P[:, None], alpha[:, None], m.beam,
                                  m._mag_full)
        return self._v["_tip"]

    def _dx(self):
        return np.asarray(self._tip()[0])

    def _dy(self):
        return np.asarray(self._tip()[1])

    # the energies
    def _kinetic(self):
        theta, omega = self._split()
        if omega is not None:
            return self._model.kinetic_energy(theta, omega)
        return np.zeros(self["tau"].size)

    def _potential(self):
        P, alpha = self._field()
        return self._model.potential_energy(self._split()[0], P, alpha)


def histories(model, program, tau, Y, YP=None) -> Histories:
    """The histories at the times ``tau`` of the states ``Y`` (and, for IDA, their derivatives
    ``YP``) of ``model`` under ``program``, each computed on first read."""
    return Histories(model, program, tau, Y, YP)
