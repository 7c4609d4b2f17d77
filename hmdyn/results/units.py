"""The units of a dynamic result's figures: SI (seconds, millitesla, millimetres) for a physical
scene, the paper's dimensionless tau, P* and dx, dy otherwise. Read from the result file's root
attributes (``time_scale_s``, ``field_scale_T``, ``length_m``), so the figures stay a function of
the file alone."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["scales", "in_units", "label"]

#: quantity -> (factor, axis label) of the dimensionless figures
DIMENSIONLESS = {"tau": (1.0, r"$\tau$"), "pstar": (1.0, r"$P^*$"),
                 "dx": (1.0, r"$\delta x$"), "dy": (1.0, r"$\delta y$")}


def _positive(v) -> float | None:
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) and v > 0 else None


def scales(tree: dict) -> dict:
    """quantity -> ``(factor, label)``: the factor that turns the file's dimensionless values
    into those the figures show (seconds per tau, mT per unit P*, mm per beam length)."""
    at = tree.get("@attrs", {})
    out = dict(DIMENSIONLESS)
    T0, B, L = (_positive(at.get(k)) for k in ("time_scale_s", "field_scale_T", "length_m"))
    if T0:
        out["tau"] = (T0, "$t$ (s)")
    if B:
        out["pstar"] = (B * 1e3, r"$|B^a|$ (mT)")
    if L:
        out["dx"] = (L * 1e3, "tip $x$ (mm)")
        out["dy"] = (L * 1e3, "tip $y$ (mm)")
    return out


def label(tree: dict, quantity: str) -> str:
    """The axis label of ``quantity`` in the units :func:`in_units` gave the tree."""
    return tree.get("@units", {}).get(quantity, DIMENSIONLESS[quantity][1])


def _scaled(group: dict, sc: dict, attrs_too: bool = False) -> dict:
    g = dict(group)
    for k, (f, _) in sc.items():
        if k in g and f != 1.0:
            g[k] = np.asarray(g[k], dtype=float) * f
        if attrs_too and "@attrs" in g and f"fold_{k}" in g["@attrs"] and f != 1.0:
            g["@attrs"] = {**g["@attrs"], f"fold_{k}": float(g["@attrs"][f"fold_{k}"]) * f}
    return g


def in_units(tree: dict) -> dict:
    """A copy of a dynamic result ``tree`` whose times, field strengths and tip positions are in
    the figures' units (:func:`scales`): /time, /field, /tip, /events/snap and every
    /static/<B> (its fold attributes included); ``tree["@units"]`` holds the labels."""
    sc = scales(tree)
    out = dict(tree)
    for grp in ("time", "field", "tip"):
        if grp in out:
            out[grp] = _scaled(out[grp], sc)
    if "events" in out and "snap" in out["events"]:
        out["events"] = {**out["events"], "snap": _scaled(out["events"]["snap"], sc)}
    if "static" in out:
        out["static"] = {k: (_scaled(g, sc, True) if k != "@attrs" else g)
                         for k, g in out["static"].items()}
    out["@units"] = {k: lab for k, (_, lab) in sc.items()}
    return out
