"""HDF5 files: the only module that imports h5py, and only when a file is written or read
(checking a scenario or building an in-memory result loads no HDF5). Writes are atomic
(temporary name + rename).

A result is written as a *tree*: nested dicts whose leaves are arrays, strings or numbers, and
whose ``"@attrs"`` entries become HDF5 attributes. The analysis-specific layouts (the contracts
documented in docs/output.md) are built by the ``*_tree`` functions below from result objects.
"""

from __future__ import annotations

import datetime as _dt
import functools
import os
import platform
import tempfile
import uuid
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from ..version import __version__

__all__ = [
    "atomic_path",
    "write_tree",
    "read_tree",
    "roundtrip",
    "read_last",
    "provenance",
    "diagram_tree",
    "locus_tree",
    "family_tree",
    "verify_tree",
    "magnetization_tree",
    "read_magnetization",
    "ResultFileError",
]


#: h5py's variable-length UTF-8 string type (``h5py.string_dtype()``, which it equals), for the
#: empty string columns of the layouts, without importing h5py to build a tree
STRING_DTYPE = np.dtype("O", metadata={"vlen": str})


def _h5py():
    import h5py

    return h5py


class ResultFileError(ValueError):
    """A result file that cannot be read or lacks what is asked of it."""


@contextmanager
def atomic_path(final: str | Path):
    """Yield a temporary path next to ``final``; rename it to ``final`` only on success.

    An exception or an interrupt (KeyboardInterrupt) removes the temporary file and leaves any
    earlier ``final`` untouched.
    """
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        # mkstemp makes the file private (0600); a result is an ordinary file (0666 - umask)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, final)
    except BaseException as exc:
        if isinstance(exc, OSError) and exc.strerror and exc.filename is None:
            exc.filename = str(final)  # a failed write says which file it was writing
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


@functools.cache
def _dist_version(dist: str) -> str:
    """The installed version of ``dist`` from its metadata (read once per process: the lookup
    scans every installed distribution, 1-2 ms a call, which every run and sweep cell paid)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(dist)
    except PackageNotFoundError:  # pragma: no cover - a dependency
        return "missing"


def provenance(scenario_text: str = "", **extra) -> dict:
    """Root attributes every hmdyn file carries."""
    import scipy

    # versions from the installed metadata: a static run must not import the solvers
    sk = _dist_version("scikit-sundae")
    nb = _dist_version("numba")
    attrs = {
        "hmdyn_version": __version__,
        "scenario": scenario_text,
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "numpy_version": np.__version__,
        "scipy_version": scipy.__version__,
        "sksundae_version": sk,
        "numba_version": nb,
        "python_version": platform.python_version(),
    }
    attrs.update({k: v for k, v in extra.items() if v is not None})
    return attrs


def _write(group, tree: dict):
    for k, v in tree.items():
        if k == "@attrs":
            for ak, av in v.items():
                if av is None:
                    continue
                group.attrs[ak] = av
        elif isinstance(v, dict):
            _write(group.create_group(k), v)
        elif isinstance(v, str):
            group.create_dataset(k, data=v, dtype=STRING_DTYPE)
        elif isinstance(v, list | tuple) and v and isinstance(v[0], str):
            group.create_dataset(k, data=np.array(v, dtype=object), dtype=STRING_DTYPE)
        else:
            arr = np.asarray(v)
            kw = {"compression": "gzip", "compression_opts": 4} if arr.size > 4096 else {}
            group.create_dataset(k, data=arr, **kw)


@contextmanager
def _in_memory(tree: dict):
    """An HDF5 file holding ``tree``, open in memory (the core driver, no backing store)."""
    # the name only has to be unique in the process
    with _h5py().File(f"hmdyn-{uuid.uuid4().hex}.h5", "w", driver="core",
                   backing_store=False) as f:
        _write(f, tree)
        f.flush()
        yield f


def hdf5_image(tree: dict) -> bytes:
    """The bytes of an HDF5 file holding ``tree``, built in memory.

    HDF5 never touches the disk here: when its own writes failed (a full disk), closing the file
    left dangling object ids and h5py 3.16 / HDF5 2.0 then crashed with a segmentation fault in
    ``File.close``. Built in memory, a failed write is an ordinary :class:`OSError` from Python.
    """
    with _in_memory(tree) as f:
        return f.id.get_file_image()


def write_bytes(tmp: str | Path, data: bytes):
    """Write ``data`` to ``tmp`` and flush it to the disk (a full disk raises here, not later)."""
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def write_tree(path: str | Path, tree: dict) -> Path:
    """Write ``tree`` to ``path`` atomically; returns the path."""
    data = hdf5_image(tree)
    with atomic_path(path) as tmp:
        write_bytes(tmp, data)
    return Path(path)


def _read(obj) -> dict:
    h5py = _h5py()
    out: dict = {"@attrs": {k: _py(v) for k, v in obj.attrs.items()}}
    for k, v in obj.items():
        if isinstance(v, h5py.Group):
            out[k] = _read(v)
        else:
            data = v[()]
            if isinstance(data, bytes):
                data = data.decode()
            elif isinstance(data, np.ndarray) and data.dtype == object:
                data = [x.decode() if isinstance(x, bytes) else x for x in data]
            out[k] = data
    return out


def _py(v):
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.generic):
        return v.item()
    return v


def roundtrip(tree: dict) -> dict:
    """``tree`` as :func:`read_tree` would give it back from a file (what an in-memory result
    holds is exactly what its file would hold).

    Built in Python (:func:`_plain`) for the kinds of values hmdyn's layouts hold, which is
    what :func:`_write` and :func:`_read` make of them; a tree with any other kind of value
    goes through an HDF5 file in memory instead. On the main job the HDF5 image cost 0.1-0.2 s
    of a 1 s run (45 arrays, gzip for the large ones), the Python copy a few ms."""
    try:
        return _plain(tree)
    except _NotPlain:
        with _in_memory(tree) as f:
            return _read(f)


class _NotPlain(TypeError):
    """A value :func:`_plain` does not know how HDF5 would give back."""


#: numpy kinds an HDF5 dataset gives back as they are: bool, integers, floats, bytes
_PLAIN_KINDS = "biufS"


def _plain_attr(v):
    if isinstance(v, np.generic):  # before float: np.float64 is one
        if v.dtype.kind in _PLAIN_KINDS:
            return _py(v)
    elif isinstance(v, str | bool | int | float):
        return v
    raise _NotPlain(type(v).__name__)


def _plain_leaf(v):
    if isinstance(v, str):
        return v
    if isinstance(v, list | tuple) and v and all(isinstance(x, str) for x in v):
        return list(v)
    arr = np.asarray(v)
    if arr.dtype == object and arr.size == 0:  # an empty string dataset: read back as []
        return []
    if arr.dtype.kind not in _PLAIN_KINDS:
        raise _NotPlain(str(arr.dtype))
    return arr[()] if arr.ndim == 0 else arr.copy()


def _plain(tree: dict) -> dict:
    """What :func:`_read` returns for a file :func:`_write` made of ``tree``: attributes
    (None left out) as Python scalars, strings as ``str``, lists of strings as lists, arrays
    as copies with their dtype, 0-d values as numpy scalars; raises :class:`_NotPlain` for
    any other kind of value."""
    out: dict = {"@attrs": {k: _plain_attr(v) for k, v in tree.get("@attrs", {}).items()
                            if v is not None}}
    for k, v in tree.items():
        if k == "@attrs":
            continue
        out[k] = _plain(v) if isinstance(v, dict) else _plain_leaf(v)
    return out


def read_tree(path: str | Path, layout: str | bool | None = None) -> dict:
    """The whole file as a nested dict (datasets as numpy arrays, attributes under ``@attrs``).

    Before anything is read, the file's structure is checked (:func:`.layout.survey`: no links,
    no dataset that declares values it does not hold, at most ``READ_LIMIT`` bytes in all);
    with ``layout`` (True: any analysis; a name: that analysis) it must also hold the layout
    its ``analysis`` attribute claims (:func:`.layout.check_layout`).

    Raises
    ------
    ResultFileError
        Naming the file and the missing or wrong part.
    """
    from .layout import check_layout, survey

    p = Path(path)
    if not p.exists():
        raise ResultFileError(f"{p}: no such file")
    if p.is_dir():
        raise ResultFileError(f"{p}: is a folder, not a result file")
    try:
        with _h5py().File(p, "r") as f:
            why = survey(f)
            if why is None and layout:
                why = check_layout(f, None if layout is True else layout)
            if why:
                raise ResultFileError(f"{p}: {why}")
            return _read(f)
    except OSError as exc:
        raise ResultFileError(f"{p}: not a readable HDF5 file ({exc})") from None


def read_last(path: str | Path, names) -> dict:
    """``{name: (shape, value)}`` of datasets of an HDF5 file without reading them whole: a
    2-D dataset gives its last row, a 1-D one its values (its last when longer than 10^6; a
    restart needs the last state of a run whose history may be gigabytes). A missing name maps
    to None.

    Raises
    ------
    ResultFileError
        When the file does not exist or is not a readable HDF5 file.
    """
    p = Path(path)
    if not p.exists():
        raise ResultFileError(f"{p}: no such file")
    from .layout import survey

    out: dict = {}
    h5py = _h5py()
    try:
        with h5py.File(p, "r") as f:
            why = survey(f, limit=float("inf"))  # only the last rows are read
            if why:
                raise ResultFileError(f"{p}: {why}")
            for name in names:
                ds = f.get(name)
                if not isinstance(ds, h5py.Dataset):
                    out[name] = None
                elif ds.ndim >= 2 and ds.shape[0] > 0 or ds.ndim == 1 and ds.shape[0] > 10**6:
                    out[name] = (ds.shape, np.asarray(ds[-1]))
                else:
                    out[name] = (ds.shape, np.asarray(ds[()]))
    except OSError as exc:
        raise ResultFileError(f"{p}: not a readable HDF5 file ({exc})") from None
    return out


# --- static layouts --------------------------------------------------------------------------
def _branch_group(b) -> dict:
    return {
        "@attrs": {"alpha_deg": b.alpha_deg, "S": b.S, "extensible": b.extensible,
                   "label": b.label},
        "pstar": b.pstar, "P": b.P, "theta_L": b.theta_L, "dx": b.dx, "dy": b.dy,
        "energy": b.energy, "min_eig": b.min_eig, "stable": b.stable.astype(np.int8),
        "n_unstable": b.n_unstable, "theta": b.theta, "x": b.x, "y": b.y,
    }


def _cp_group(cps) -> dict:
    cps = list(cps)
    return {
        "kind": [c.kind for c in cps] or np.array([], dtype=STRING_DTYPE),
        "pstar": np.array([c.pstar for c in cps]),
        "P": np.array([c.P for c in cps]),
        "theta_L": np.array([c.theta_L for c in cps]),
        "dx": np.array([c.dx for c in cps]),
        "dy": np.array([c.dy for c in cps]),
        "alpha_deg": np.array([c.alpha_deg for c in cps]),
        "branches": [",".join(c.branches) for c in cps] or np.array([], dtype=STRING_DTYPE),
    }


def diagram_tree(d) -> dict:
    """``/branches/<B..>/...`` and ``/folds/...`` of one :class:`~hmdyn.statics.BranchDiagram`."""
    return {
        "@attrs": {"alpha_deg": d.alpha_deg, "S": d.beam.S, "extensible": d.beam.extensible,
                   "N": d.N, "pstar_max": d.pstar_max},
        "branches": {lab: _branch_group(d.branches[lab]) for lab in d.labels()},
        "folds": _cp_group(d.critical),
    }


def magnetization_tree(magnetization) -> dict:
    """``/magnetization/{to, magnitude, angle_start_deg, angle_end_deg}``: one row per segment
    of a programmed magnetization (attribute ``description``); empty for the uniform beam (its
    files are as they always were)."""
    if magnetization.uniform:
        return {}
    segs = magnetization.segments
    return {"magnetization": {
        "@attrs": {"description": magnetization.describe()},
        "to": np.array([s.to for s in segs]),
        "magnitude": np.array([s.magnitude for s in segs]),
        "angle_start_deg": np.array([s.angle_deg[0] for s in segs]),
        "angle_end_deg": np.array([s.angle_deg[1] for s in segs])}}


def read_magnetization(tree: dict):
    """The :class:`~hmdyn.model.magnetization.Magnetization` of a result tree (the uniform one
    when it has no ``/magnetization``)."""
    from ..model.magnetization import UNIFORM, Magnetization

    g = tree.get("magnetization")
    if not isinstance(g, dict):
        return UNIFORM
    rows = zip(*(np.atleast_1d(g[k]) for k in ("to", "magnitude", "angle_start_deg",
                                               "angle_end_deg")), strict=True)
    return Magnetization.of([(float(t), float(m), (float(a), float(b))) for t, m, a, b in rows])


def locus_tree(cps, mode: int = 1) -> dict:
    """``/fold_locus/...``: one critical point per angle."""
    g = _cp_group(cps)
    g["@attrs"] = {"mode": mode}
    g["theta"] = np.array([c.theta for c in cps]) if cps else np.zeros((0, 0))
    return g


def verify_tree(verdicts, margin: float) -> dict:
    """``/verify/...``: one row per perturbed equilibrium."""
    v = list(verdicts)

    def col(k, dtype=float):
        return np.array([getattr(x, k) for x in v], dtype=dtype)

    def txt(k):
        return [getattr(x, k) for x in v] or np.array([], dtype=STRING_DTYPE)

    return {"@attrs": {"margin": margin},
            "branch": txt("branch"), "alpha_deg": col("alpha_deg"), "pstar": col("pstar"),
            "theta_L": col("theta_L"), "min_eig": col("min_eig"),
            "hessian_stable": col("hessian_stable", np.int8),
            "predicted_rate": col("predicted_rate"), "perturbation": txt("perturbation"),
            "rate": col("rate"), "ends_on": txt("ends_on"), "agree": col("agree", np.int8),
            "marginal": col("marginal", np.int8)}


def family_tree(branches, key: str) -> dict:
    """``/family/c00, c01, ...``: one branch per angle (or per slenderness)."""
    out = {"@attrs": {"sweep": key}}
    for i, b in enumerate(branches):
        g = _branch_group(b)
        g["@attrs"]["slenderness"] = float(np.sqrt(b.S / 12.0))
        out[f"c{i:02d}"] = g
    return out
