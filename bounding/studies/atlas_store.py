"""The Zarr store of an atlas (bounding.studies.atlas), made by xarray: created whole (metadata and coordinates under
a temporary name, then renamed), uncompressed, one chunk per line, each line written into its chunks as it
finishes (LineWriter), its data before its done flag; a store of another grid is refused."""
from __future__ import annotations

import contextlib
import fcntl
import glob
import json
import os
import shutil
import warnings

import numpy as np

SCHEMA = 1  # the store's layout (variables, chunks, attributes): a store of another schema is refused
SPECIAL = 8  # special points kept per line
KINDS = ("fold", "branch_end", "grazing", "floquet_crossing", "sequence_change")


class StoreMismatch(ValueError):
    """The store at PATH holds another grid."""


def _template(spec: "AtlasSpec", command: str):
    """The empty atlas as an xarray Dataset of lazy NaN (dask) arrays, one chunk per line."""
    import dask.array as da
    import xarray as xr

    from bounding import __version__

    dims = list(spec.axes)
    line_dims = spec.line_axes
    chunks = tuple([1] * len(line_dims) + [len(spec.axes["kt"])])
    line_shape = spec.shape[:-1]
    data = {}
    for name, (unit, what) in spec.variables().items():
        data[name] = xr.Variable(dims, da.full(spec.shape, np.nan, chunks=chunks), {"units": unit,
                                                                                   "long_name": what})
    sp_chunks = tuple([1] * len(line_dims) + [SPECIAL])
    data["special_kt"] = xr.Variable(line_dims + ["special"], da.full(line_shape + (SPECIAL,), np.nan,
                                                                       chunks=sp_chunks),
                                     {"units": "N m/rad", "long_name": "k_t of the line's special points"})
    data["special_kind"] = xr.Variable(line_dims + ["special"], da.full(line_shape + (SPECIAL,), np.nan,
                                                                         chunks=sp_chunks),
                                       {"long_name": "kind of each special point: " +
                                                     ", ".join(f"{i} {k}" for i, k in enumerate(KINDS))})
    data["done"] = xr.Variable(line_dims, da.zeros(line_shape, chunks=tuple([1] * len(line_dims)), dtype="int8"),
                               {"long_name": "1: the line is written"})
    coords = {a: (a, np.asarray(v, float), {"units": UNITS.get(a, ""), "long_name": LONG_NAMES.get(a, a)})
              for a, v in spec.axes.items()}
    params = spec.parameters()
    attrs = {"atlas": spec.identity(), "model": spec.model, "toolkit_version": __version__, "schema": SCHEMA,
             "command": command,
             "parameters": json.dumps(params.as_dict()),
             "kt_spacing": "geometric (log-spaced)", "conventions": "NaN where no orbit was found; booleans 1/0"}
    return xr.Dataset(data, coords=coords, attrs=attrs)


UNITS = {"kt": "N m/rad", "energy": "J", "phi": "rad", "E0": "J", "xdot": "m/s", "thetadot": "rad/s",
         "thetadot_ratio": "rad/m", "m": "kg", "J": "kg m^2", "L": "m", "l": "m", "g": "m/s^2", "k_leg": "N/m"}


LONG_NAMES = {"kt": "spine stiffness k_t", "energy": "flight energy E", "phi": "phase at take-off phi",
              "E0": "apex energy E0", "xdot": "forward speed at the apex", "thetadot": "pitch rate at the apex",
              "thetadot_ratio": "pitch rate / forward speed at the apex", "m": "body mass m", "J": "body inertia J",
              "L": "half body length L", "l": "leg length l", "g": "gravity g", "k_leg": "leg stiffness k_leg"}


def _opened(path: str, label: str):
    """The store at path as an xarray Dataset, or a StoreMismatch (named by label) where it is not an atlas
    store or has another schema."""
    import xarray as xr

    try:
        ds = xr.open_zarr(path)
    except Exception as exc:  # noqa: BLE001 - not a store: say so in one line
        raise StoreMismatch(f"{label} is not an atlas store ({type(exc).__name__})") from None
    if ds.attrs.get("schema") != SCHEMA:
        raise StoreMismatch(f"{label} has the layout of schema {ds.attrs.get('schema', 'none')} (written by bounding "
                            f"{ds.attrs.get('toolkit_version', 'unknown')}); this toolkit reads and writes schema "
                            f"{SCHEMA}")
    return ds


def open_atlas(path: str):
    """An atlas store as an xarray Dataset (lazy, dask): every variable and axis with its units and long name
    (CF-style), so that ds.peak_grf.plot() labels its axes. A store of another schema is refused."""
    ds = _opened(path, repr(path))
    for name in ds.coords:
        ds[name].attrs.setdefault("long_name", LONG_NAMES.get(name, name))
        ds[name].attrs.setdefault("units", UNITS.get(name, ""))
    return ds


def open_or_create(spec: "AtlasSpec", path: str, command: str):
    """The store at path for this grid: created (metadata and coordinates only) if missing; a StoreMismatch
    if it holds another grid. Returns the done flags of the lines."""
    if os.path.exists(path):
        try:
            ds = _opened(path, f"--store {path!r}")
        except StoreMismatch as exc:
            raise StoreMismatch(f"{exc}: give a new path") from None
        if ds.attrs.get("atlas") != spec.identity():
            raise StoreMismatch(f"--store {path!r} holds another atlas grid (model, axes or fixed settings differ): "
                                "give a new path")
        return np.asarray(ds["done"].values, dtype=bool)
    tmp = path.rstrip("/") + ".creating"
    shutil.rmtree(tmp, ignore_errors=True)
    with warnings.catch_warnings():  # consolidated metadata is not in the Zarr 3 spec yet; xarray reads it
        warnings.simplefilter("ignore")
        template = _template(spec, command)
        # uncompressed: a line's chunk is 8 bytes a k_t, and Zstandard cost a fifth of each line's write
        template.to_zarr(tmp, compute=False, mode="w-", consolidated=True,
                         encoding={name: {"compressors": None} for name in template.data_vars})
    os.replace(tmp, path)  # a store appears whole, with its metadata, or not at all
    return np.zeros(spec.shape[:-1], dtype=bool)


class StoreBusy(ValueError):
    """Another process is writing into the store at PATH."""


class LineWriter:
    """The one writer of a store (an exclusive lock on its `.writer.lock` while it is open): each finished line
    written into its own chunks, its values and special points before its done flag. A line fills whole
    chunks, and the store keeps them uncompressed, so each is its values' little-endian bytes (the Zarr v3
    `bytes` codec alone): written as one file under the chunk's key (the array's own encode_chunk_key), by a
    temporary file renamed into place, 0.1-0.2 ms a chunk against about 1 ms through Zarr's setitem (its
    async store layer alone 0.55 ms). An array with any other layout is written by Zarr."""

    def __init__(self, spec: "AtlasSpec", path: str):
        import zarr

        self.root = os.path.abspath(path)
        self.lock = open(os.path.join(self.root, ".writer.lock"), "w")
        try:
            fcntl.flock(self.lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self.lock.close()
            raise StoreBusy(f"--store {path!r} is being written by another bounding atlas: wait for it, or give "
                            "a new path") from None
        group = zarr.open_group(path, mode="r+")
        self.names = list(spec.variables()) + ["special_kt", "special_kind"]
        self.arrays = {name: group[name] for name in self.names + ["done"]}
        lines = len(spec.line_axes)
        self.raw = {name: _raw_chunks(a, lines) for name, a in self.arrays.items()}
        for left in glob.glob(os.path.join(glob.escape(self.root), ".*.writing")):  # an interrupted write's file
            with contextlib.suppress(FileNotFoundError):  # (its line is not done)
                os.remove(left)

    def close(self):
        self.lock.close()

    def write(self, result: dict):
        """The line's chunks, each fsynced before it is renamed into place, then their folders fsynced, then
        the done flag the same way: after a power loss a line marked done has its data."""
        index = tuple(result["index"])
        folders = set()
        for name in self.names:
            values = result[name] if name.startswith("special_") else result["values"][name]
            folders.add(self._put(name, index, np.asarray(values)))
        _fsync_folders(folders - {None})
        _fsync_folders({self._put("done", index, np.asarray(1))} - {None})

    def _put(self, name: str, index: tuple, values: np.ndarray):
        """Write one chunk; the folder it was renamed into (None where Zarr wrote it)."""
        array = self.arrays[name]
        if not self.raw[name]:
            array[index] = values.astype(array.dtype)
            return None
        coords = index + (0,) * (array.ndim - len(index))  # the line's chunk: whole along the other axes
        target = os.path.join(self.root, name, *array.metadata.encode_chunk_key(coords).split("/"))
        os.makedirs(os.path.dirname(target), exist_ok=True)
        data = np.ascontiguousarray(values, dtype=array.dtype.newbyteorder("<")).reshape(array.chunks)
        tmp = os.path.join(self.root, f".{name}.writing")  # this writer's alone: it holds the store's lock
        with open(tmp, "wb") as fh:
            fh.write(data.tobytes())
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)  # a chunk appears whole or not at all, like Zarr's own writes
        return os.path.dirname(target)


def _fsync_folders(folders):
    """fsync each folder, so that the renames into it are durable."""
    for folder in sorted(folders):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _raw_chunks(array, lines: int) -> bool:
    """Is each chunk of this Zarr array one line (1 along the `lines` line axes, whole along the others) of
    its values' little-endian bytes (v3, the bytes codec alone)?"""
    from zarr.codecs import BytesCodec
    from zarr.core.metadata import ArrayV3Metadata

    meta = array.metadata
    return (isinstance(meta, ArrayV3Metadata) and len(meta.codecs) == 1 and isinstance(meta.codecs[0], BytesCodec)
            and str(getattr(meta.codecs[0].endian, "value", "little")) == "little"
            and array.dtype.kind in "fiub" and array.dtype.itemsize in (1, 2, 4, 8)
            and tuple(array.chunks) == (1,) * lines + tuple(array.shape[lines:]))


def write_line(spec: "AtlasSpec", path: str, result: dict):
    """Write one finished line (a LineWriter of its own)."""
    writer = LineWriter(spec, path)
    try:
        writer.write(result)
    finally:
        writer.close()
