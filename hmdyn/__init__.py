"""hmdyn: statics and dynamics of hard-magnetic soft cantilevers."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("hmdyn")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.1.0+unknown"

__all__ = ["__version__", "load", "run", "open", "Result"]


from .api import Result, load, open, run  # noqa: E402, A004 - hmdyn.open reads a result
