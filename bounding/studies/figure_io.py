"""Writing figures and their data: Matplotlib without a screen, CSVs without NaN, and every file under a
temporary name in its folder, renamed into place (never half-written)."""
from __future__ import annotations

import contextlib
import csv
import math
import os
import pathlib

import numpy as np


def plt():
    """matplotlib.pyplot on the Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as pyplot

    return pyplot


@contextlib.contextmanager
def atomic(path: pathlib.Path):
    """Yield a temporary path in path's folder; on success rename it to path, on failure remove it."""
    tmp = path.parent / f".{path.name}.part"
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def nan_if_none(v):
    """v, or NaN for a quantity that does not exist (drawn as a gap, written as an empty CSV cell)."""
    return math.nan if v is None else v


def write_csv(path, header, rows):
    """A CSV whose cells hold no NaN or infinity: a quantity that does not exist is an empty cell."""
    def cell(v):
        return "" if isinstance(v, (float, np.floating)) and not math.isfinite(v) else v

    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows([cell(v) for v in row] for row in rows)


def save(pyplot, fig, out: pathlib.Path, name: str, header, rows, **savefig) -> pathlib.Path:
    """The figure as name.png and, with a header, the data behind it as name.csv, each written atomically;
    returns the PNG's path."""
    png = out / f"{name}.png"
    try:
        with atomic(png) as tmp_png:
            fig.savefig(tmp_png, format="png", **({"dpi": 120} | savefig))
            if header is not None:
                with atomic(out / f"{name}.csv") as tmp_csv:
                    write_csv(tmp_csv, header, rows)
    finally:
        pyplot.close(fig)
    return png
