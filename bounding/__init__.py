"""bounding: periodic gaits of a quadruped with a flexible spine (Kamimura et al. 2018).

`import bounding as bd` gives the keyword API (bounding.api: names as the CLI's commands and flags) and the
result types, each imported on first use; a gait or an orbit draws itself (`gait.plot(path)`,
`gait.animate(path)`) through these names (`import bounding` alone loads neither CasADi nor NumPy):

    bd.solve_orbit, bd.orbit_family, bd.solve_gait, bd.solve_gaits, bd.gait_family, bd.atlas, bd.special_curves,
    bd.optimize, bd.switch_branch, bd.open_atlas, bd.plot_gait, bd.plot_orbit, bd.animate_gait, bd.animate_orbit,
    bd.control,
    bd.Parameters, bd.PAPER, bd.Orbit, bd.Family,
    bd.Gait, bd.GaitFamily, bd.GaitList

The runtime uses only the CasADi functions in generated/ (emitted by derive/), never SymPy.
"""

from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("bounding")  # single source: pyproject.toml
except _metadata.PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"

_LAZY = {name: "bounding.api" for name in ("solve_orbit", "orbit_family", "solve_gait", "solve_gaits",
                                          "gait_family", "atlas", "special_curves", "optimize", "switch_branch",
                                          "open_atlas", "plot_gait", "plot_orbit", "animate_gait", "animate_orbit",
                                          "control")} | {
    "Parameters": "bounding.parameters", "PAPER": "bounding.parameters", "Orbit": "bounding.flexible.orbit",
    "Family": "bounding.flexible.family", "Gait": "bounding.gait.result", "GaitFamily": "bounding.gait.family",
    "GaitList": "bounding.gait.multistart"}
__all__ = ["__version__", *_LAZY]


def __getattr__(name):  # PEP 562: the API's modules on first use
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'bounding' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
