"""bounding: periodic gaits of a quadruped with a flexible spine (Kamimura et al. 2018).

The runtime uses only the CasADi functions in generated/ (emitted by derive/), never SymPy.
"""

from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("bounding")  # single source: pyproject.toml
except _metadata.PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"
