"""Sweeps of independent tasks (families, gaits, gait families) in a process pool over all cores,
with a progress bar on a terminal; results come back in the order of the tasks."""
from __future__ import annotations

from bounding.numerics.pool import parallel_map
from bounding.numerics.progress import progress


def run_task(task):
    """One task of a sweep: ("family", kwargs), ("gait", kwargs), ("gait_family", kwargs), ("control", kwargs)
    (Fig. C1's controller of one case), ("existence", kwargs) (Fig. B1's curves of one panel),
    ("period_doublings", kwargs) (a gait family and Fig. B2's branches on it) or ("asymmetry", kwargs): a split of
    fore/hind parameters (bounding.studies.asymmetry_figure)."""
    kind, kwargs = task
    if kind == "family":
        from bounding.flexible.family import family

        return family(**kwargs)
    if kind == "gait":
        from bounding.gait import solve_gait

        return solve_gait(raise_on_failure=False, **kwargs)
    if kind == "gait_family":
        from bounding.gait import gait_family

        return gait_family(**kwargs)
    if kind == "control":
        from bounding.gait.control import figure_task

        return figure_task(**kwargs)
    if kind == "existence":
        from bounding.studies.existence_figure import curves_task

        return curves_task(**kwargs)
    if kind == "period_doublings":
        from bounding.studies.bifurcation_figure import family_and_branches

        return family_and_branches(**kwargs)
    if kind == "asymmetry":
        from bounding.studies.asymmetry_figure import members_along_split

        return members_along_split(**kwargs)
    raise ValueError(f"unknown sweep task {kind!r}")


def sweep(tasks, workers=None, desc="families"):
    """Run independent tasks [(kind, kwargs), ...] (see run_task) over `workers` processes (default: all
    cores; 1: in this process)."""
    if not tasks:
        return []
    bar = progress(len(tasks), desc)
    results = parallel_map(run_task, tasks, workers=workers, bar=bar)
    bar.close()
    return results
