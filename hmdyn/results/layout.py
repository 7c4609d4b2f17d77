"""What a result file must hold before it is read: checked on the file's structure alone
(names, shapes, links, sizes; no data read), so a file that hmdyn did not write, a damaged one or
one that declares gigabytes it does not hold is refused in one line naming the file and the
missing or wrong part, instead of being read whole or used.

:func:`survey` refuses links (hmdyn writes none: a dangling one is a traceback in h5py, an
external one reads another file), datasets that declare values they do not hold, and files
whose datasets add up to more than :data:`READ_LIMIT` bytes in memory. :func:`check_layout`
holds a file to the layout its ``analysis`` attribute claims (docs/output.md), as
:data:`LAYOUTS` lists it.
"""

from __future__ import annotations

import h5py
import numpy as np

__all__ = ["READ_LIMIT", "LAYOUTS", "survey", "check_layout"]

#: most bytes of datasets a result file may hold to be read into memory whole: the default
#: limits.memory_gib (4 GiB) of the run that wrote it, twice (a run's history is a part of
#: its memory); a file above it was not written by a run within the default limits
READ_LIMIT = 8 * 2**30

#: the datasets each analysis's file holds (docs/output.md), by path; ``branches`` and
#: ``verify`` hold one diagram (``/branches``, ``/folds``) or several (``/diagrams``)
LAYOUTS = {
    "dynamics": ("grid/zeta", "time/tau", "field/alpha_deg", "field/pstar", "state/theta",
                 "state/theta_tau", "tip/theta_L", "tip/dx", "tip/dy", "energy/kinetic",
                 "energy/potential"),
    "branches": (),
    "verify": ("verify/branch", "verify/pstar", "verify/theta_L", "verify/agree"),
    "fold_locus": ("fold_locus/alpha_deg", "fold_locus/pstar", "fold_locus/theta_L"),
    "family": (),
    "critical_points": ("critical_points/kind", "critical_points/pstar", "critical_points/P",
                        "critical_points/theta_L", "critical_points/theta"),
    "sweep": ("sweep/keys", "cells/index", "cells/hash", "cells/status"),
}
#: groups of which a file must hold one (a diagram alone, or several under /diagrams)
_ONE_OF = {"branches": ("folds", "diagrams"), "verify": ("folds", "diagrams"),
           "family": ("family",)}
#: per-time series of a dynamic file, each as long as /time/tau
_SERIES = ("field/alpha_deg", "field/pstar", "tip/theta_L", "tip/dx", "tip/dy",
           "energy/kinetic", "energy/potential")


class _Refusal(Exception):
    """One problem of the file's structure (turned into the caller's ResultFileError)."""


def _nbytes(ds: h5py.Dataset) -> int:
    return int(ds.size) * int(max(ds.dtype.itemsize, 1))


def _walk(f: h5py.File, g: h5py.Group, total: list[int], limit: float):
    for k in g:
        link = g.get(k, getlink=True)
        path = f"{g.name.rstrip('/')}/{k}"
        if isinstance(link, h5py.ExternalLink):
            raise _Refusal(f"{path} is a link into another file ({link.filename}); a result "
                           "file holds its own data")
        if isinstance(link, h5py.SoftLink):
            where = "nowhere" if link.path not in f else link.path
            raise _Refusal(f"{path} is a link (to {where}); hmdyn writes no links")
        obj = g.get(k)
        if isinstance(obj, h5py.Group):
            _walk(f, obj, total, limit)
        elif isinstance(obj, h5py.Dataset):
            n = _nbytes(obj)
            if n and obj.id.get_storage_size() == 0:
                raise _Refusal(f"{path} declares {obj.shape} values of {obj.dtype} but holds "
                               "none (never written)")
            total[0] += n
            if total[0] > limit:
                raise _Refusal(f"{path} ({obj.shape} of {obj.dtype}) takes the datasets to "
                               f"{total[0] / 2**30:.3g} GiB in memory (allowed: at most "
                               f"{limit / 2**30:g} GiB read whole)")
        else:
            raise _Refusal(f"{path} is neither a group nor a dataset")


def survey(f: h5py.File, limit: float | None = None) -> str | None:
    """Why the open file ``f`` cannot be read (links, datasets never written, more than
    ``limit`` bytes of datasets when it is read whole; default READ_LIMIT), or None. Reads
    names, shapes and storage sizes only."""
    try:
        _walk(f, f, [0], READ_LIMIT if limit is None else limit)
    except _Refusal as exc:
        return str(exc)
    return None


def _dataset(f: h5py.File, path: str):
    obj = f.get(path, getlink=False)
    return obj if isinstance(obj, h5py.Dataset) else None


def check_layout(f: h5py.File, want: str | None = None) -> str | None:
    """Why the open file ``f`` is not a result of analysis ``want`` (any analysis hmdyn
    writes, with None) in the layout its ``analysis`` attribute claims, or None."""
    if "hmdyn_version" not in f.attrs:
        return "not a result file written by hmdyn (it has no hmdyn_version attribute)"
    analysis = f.attrs.get("analysis")
    analysis = analysis.decode() if isinstance(analysis, bytes) else analysis
    if analysis not in LAYOUTS:
        return (f"its analysis attribute {analysis!r} is not one hmdyn writes (allowed: "
                f"{', '.join(LAYOUTS)})")
    if want is not None and analysis != want:
        return f"a result of analysis {analysis!r}, not {want!r}"
    missing = [f"/{p}" for p in LAYOUTS[analysis] if _dataset(f, p) is None]
    groups = _ONE_OF.get(analysis)
    if groups and not any(isinstance(f.get(g), h5py.Group) for g in groups):
        missing.append(" or ".join(f"/{g}" for g in groups))
    if missing:
        return (f"an {analysis!r} result without {', '.join(missing)} (the layout of "
                "docs/output.md)")
    if analysis == "dynamics":
        return _dynamic_shapes(f)
    if analysis == "sweep":
        n = _dataset(f, "cells/hash").shape
        bad = [p for p in ("cells/index", "cells/status") if _dataset(f, p).shape != n]
        if bad:
            return f"/{bad[0]} has {_dataset(f, bad[0]).shape} rows, /cells/hash {n}"
    return None


def _dynamic_shapes(f: h5py.File) -> str | None:
    tau, zeta = _dataset(f, "time/tau"), _dataset(f, "grid/zeta")
    if tau.ndim != 1 or zeta.ndim != 1:
        return "/time/tau and /grid/zeta must be 1-D"
    n, m = tau.shape[0], zeta.shape[0]
    for p in ("state/theta", "state/theta_tau"):
        if _dataset(f, p).shape != (n, m):
            return (f"/{p} is {_dataset(f, p).shape}, not ({n}, {m}) (one row per /time/tau, "
                    "one column per /grid/zeta)")
    for p in _SERIES:
        if _dataset(f, p).shape != (n,):
            return f"/{p} is {_dataset(f, p).shape}, not ({n},) (one value per /time/tau)"
    if not np.issubdtype(tau.dtype, np.number):
        return f"/time/tau holds {tau.dtype}, not numbers"
    return None
