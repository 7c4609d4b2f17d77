"""The installed version of hmdyn: one fact that the result files, the sweeps and the command
line record, kept in a module of its own so that none of them imports the package's facade."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("hmdyn")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.1.0+unknown"

__all__ = ["__version__"]
