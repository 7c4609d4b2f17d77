"""hmdyn: statics and dynamics of hard-magnetic soft cantilevers."""

from .version import __version__

__all__ = ["__version__", "load", "run", "open", "Result"]


from .api import Result, load, open, run  # noqa: E402, A004 - hmdyn.open reads a result
