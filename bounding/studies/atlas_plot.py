"""Heat maps of an atlas store (bounding.studies.atlas) over k_t and its first other axis: the impulse relative to
the rigid body, the peak GRF (gait), the largest Floquet modulus; grid points without an admissible orbit
shaded; the special points of each line (folds, grazing, branch ends, Floquet crossings) on top."""
from __future__ import annotations

import os
import pathlib

import numpy as np

from bounding.studies import figure_io
from bounding.studies.atlas_store import KINDS

PANELS = {
    "flexible": (("impulse_ratio", "impulse / rigid body's", "viridis"), ("period", "period [s]", "cividis"),
                 ("largest_floquet_modulus", "largest Floquet modulus", "magma")),
    "gait": (("impulse_ratio", "per-leg vertical impulse / rigid body's", "viridis"),
             ("peak_grf_max", "larger peak GRF [N]", "cividis"),
             ("largest_floquet_modulus", "largest Floquet modulus", "magma")),
}
MARKERS = {"fold": ("o", "white"), "branch_end": ("x", "red"), "grazing": ("^", "orange"),
           "floquet_crossing": ("s", "cyan"), "sequence_change": ("D", "magenta")}


CURVE_STYLES = {"fold": ("white", "-"), "floquet_+1": ("cyan", "--"), "floquet_-1": ("lime", "-."),
                "grazing": ("orange", ":"), "branch_end": ("red", "-")}


def plot_store(path: str, out_dir: str, name: str | None = None, title: str | None = None, curves=()) -> list:
    """Draw the atlas at `path` into out_dir/<name>.png (default: the store's name); returns the paths.
    curves: (kind, k_t values, values of the map's vertical axis) drawn as lines on every panel (the
    continued curves of special points, bounding.numerics.curves)."""
    import xarray as xr

    ds = xr.open_zarr(path)
    model = ds.attrs["model"]
    line_axes = [d for d in ds["done"].dims]
    if not line_axes:
        raise ValueError(f"the atlas {path!r} has only the k_t axis: nothing to map over two axes")
    y_axis, rest = line_axes[0], line_axes[1:]
    sel = {a: 0 for a in rest}
    ds = ds.isel(sel).load()
    kt, y = ds["kt"].values, ds[y_axis].values
    plt = figure_io.plt()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4), constrained_layout=True)
    bad = ~(ds["admissible"].values == 1)
    for ax, (var, label, cmap) in zip(axes, PANELS[model]):
        z = ds[var].values
        if np.all(np.isnan(z)):
            ax.text(0.5, 0.5, "no orbit found", transform=ax.transAxes, ha="center")
        else:
            mesh = ax.pcolormesh(kt, y, np.ma.masked_invalid(z), shading="nearest", cmap=cmap)
            fig.colorbar(mesh, ax=ax, label=label)
        ax.pcolormesh(kt, y, np.ma.masked_where(~bad, np.ones_like(z)), shading="nearest", cmap="Greys",
                      vmin=0, vmax=2.5, alpha=0.55)
        for k, kind in enumerate(KINDS):
            codes, kts = ds["special_kind"].values, ds["special_kt"].values
            rows, cols = np.nonzero(codes == k)
            if rows.size:
                marker, color = MARKERS[kind]
                edge = {} if marker in ("x", "+") else {"edgecolor": "black", "linewidth": 0.4}  # line markers: no edge
                ax.scatter(kts[rows, cols], y[rows], marker=marker, s=16, color=color, label=kind.replace("_", " "),
                           zorder=3, **edge)
        drawn = set()
        for kind, c_kt, c_y in curves:
            color, style = CURVE_STYLES[kind]
            ax.plot(c_kt, c_y, style, color=color, linewidth=1.6, zorder=4,
                    label=None if kind in drawn else f"{kind.replace('_', ' ')} curve")
            drawn.add(kind)
        ax.set_xscale("log")
        ax.set_xlabel("k_t [N m/rad]")
        ax.set_ylabel(f"{y_axis} [{ds[y_axis].attrs.get('units', '')}]")
        ax.set_title(label + ("" if not rest else f" ({', '.join(f'{a} = {ds[a].values:g}' for a in rest)})"),
                     fontsize=10)
    handles, labels = axes[0].get_legend_handles_labels()
    shade = plt.Rectangle((0, 0), 1, 1, color="grey", alpha=0.55)
    fig.legend([shade] + handles, ["no admissible orbit"] + labels, loc="lower center", ncol=6, fontsize=8,
               facecolor="0.75", bbox_to_anchor=(0.5, -0.08))  # grey: the white fold markers and lines show
    fig.suptitle(title or f"atlas {os.path.basename(path.rstrip('/'))}: {model} model")
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [figure_io.save(plt, fig, out, name or pathlib.Path(path.rstrip("/")).stem, None, None, dpi=110,
                           bbox_inches="tight")]


FIGA1_KT = (20.0, 1000.0)
FIGA1_ENERGY = (200.0, 400.0)


def fig_a1(out: pathlib.Path, params, quick: bool, say=print):
    """Fig. A1 of `make paper`: the flexible body atlas, n = 1, k_t 20-1000 N m/rad x E 200-400 J, on Dask
    into figA1.zarr (reused by the next run when the grid is the same), with figA1.csv; the PNG's path."""
    import shutil

    import xarray as xr

    from bounding.studies import atlas as AT

    fixed = {k: v for k, v in params.as_dict().items() if k != "k_t" and v is not None}
    spec = AT.AtlasSpec("flexible", {"energy": np.linspace(*FIGA1_ENERGY, 6 if quick else 11),
                                     "kt": np.geomspace(*FIGA1_KT, 10 if quick else 25)},
                        {"parameters": fixed, "n": 1, "impact": "paper"})
    store = out / "figA1.zarr"
    run = dict(scheduler="synchronous" if quick else None, command="bounding figures")
    try:
        summary = AT.build(spec, str(store), **run)
    except AT.StoreMismatch:  # a store of another grid or other parameters, from an earlier run: redo it
        shutil.rmtree(store)
        summary = AT.build(spec, str(store), **run)
    say(f"Fig. A1 atlas: {summary['computed']} points computed, {summary['skipped']} reused from {store.name}")
    from bounding.flexible.curves import special_curves

    found = special_curves(1, kt=FIGA1_KT, energy=FIGA1_ENERGY, seeds=2 if quick else 3, params=params)
    lines = [(c.kind, [p["kt"] for p in c.points], [p["energy"] for p in c.points]) for c in found]
    png = plot_store(str(store), str(out), name="figA1", curves=lines,
                     title="Fig. A1: flexible body atlas, n = 1 (shaded: no admissible orbit; lines: the special "
                           "points continued in E)")[0]
    ds = xr.open_zarr(store).load()
    names = ("impulse", "impulse_ratio", "period", "largest_floquet_modulus", "admissible", "success")
    rows = [[float(E), float(kt), *[float(ds[v].values[i, j]) for v in names]]
            for i, E in enumerate(ds["energy"].values) for j, kt in enumerate(ds["kt"].values)]
    with figure_io.atomic(out / "figA1.csv") as tmp:
        figure_io.write_csv(tmp, ["energy", "kt", *names], rows)
    with figure_io.atomic(out / "figA1_curves.csv") as tmp:
        figure_io.write_csv(tmp, ["kind", "curve", "kt", "energy", "residual", "defining"],
                            [[c.kind, i, p["kt"], p["energy"], p["residual"], p["defining"]]
                             for i, c in enumerate(found) for p in c.points])
    return png
