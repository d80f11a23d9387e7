"""CasADi Functions called through their buffers: numpy in, numpy out.

A plain call converts every argument to a CasADi DM and every result back (10-20 us each, more than a
compiled flight map takes to run); `Function.buffer()` binds numpy arrays to the function's inputs and
outputs instead (1.5-2.5 us a call with the copies in and out). One buffer per thread.
"""
from __future__ import annotations

import threading

import casadi as ca
import numpy as np


class Buffered:
    """fn(*args) -> tuple of dense numpy arrays of fn's output shapes (a vector as 1-D, a 1 x 1 as a float)."""

    def __init__(self, fn: ca.Function):
        self.fn = fn
        if not all(fn.sparsity_in(i).is_dense() for i in range(fn.n_in())):
            raise ValueError(f"{fn.name()}: a buffered call needs dense inputs")
        self.sizes = [fn.numel_in(i) for i in range(fn.n_in())]
        self.layouts = []  # per output: (shape, None) for dense, (shape, (rows, cols)) for sparse
        for i in range(fn.n_out()):
            sp = fn.sparsity_out(i)
            shape = (sp.size1(),) if sp.size2() == 1 else (sp.size1(), sp.size2())
            self.layouts.append((shape, None if sp.is_dense() else tuple(np.array(v) for v in sp.get_triplet())))
        self._converters = [self._converter(layout) for layout in self.layouts]
        self._local = threading.local()

    def __repr__(self):
        return f"Buffered({self.fn.name()})"

    def _buffer(self):
        b = getattr(self._local, "b", None)
        if b is None:
            buf, trigger = self.fn.buffer()
            args = [np.zeros(n) for n in self.sizes]
            res = [np.zeros(self.fn.nnz_out(i)) for i in range(self.fn.n_out())]
            for i, a in enumerate(args):
                buf.set_arg(i, memoryview(a))
            for i, r in enumerate(res):
                buf.set_res(i, memoryview(r))
            b = self._local.b = (buf, trigger, args, res)
        return b

    def __call__(self, *values):
        _, trigger, args, res = self._buffer()
        if len(values) != len(args):
            raise ValueError(f"{self.fn.name()}: {len(args)} inputs, given {len(values)}")
        for a, v in zip(args, values):
            if type(v) is not np.ndarray:
                if a.size == 1 and isinstance(v, (float, int, np.floating, np.integer)):
                    a[0] = v
                    continue
                v = np.asarray(v, dtype=float)
            if v.size != a.size:
                raise ValueError(f"{self.fn.name()}: an input of {a.size} values given {v.size}")
            a[:] = v.ravel(order="F") if v.ndim > 1 else v  # CasADi is column-major
        trigger()
        return tuple([convert(r) for convert, r in zip(self._converters, res)])

    def _converter(self, layout):
        """The function from an output's buffer to its dense numpy value (a copy; a 1 x 1 as a float)."""
        shape, triplet = layout
        if shape == (1,):
            return (lambda r: float(r[0])) if triplet is None else (lambda r: float(r[0]) if r.size else 0.0)
        if triplet is None:
            return np.ndarray.copy if len(shape) == 1 else (lambda r: r.reshape(shape, order="F").copy())
        where = triplet if len(shape) == 2 else triplet[0]

        def scatter(r):
            out = np.zeros(shape)
            out[where] = r
            return out
        return scatter


_BUFFERED: dict = {}


def buffered(fn: ca.Function) -> Buffered:
    """The one Buffered of fn (made on first use, kept with fn: for functions that live as long as the
    process, such as a model's or a cached library's)."""
    entry = _BUFFERED.get(id(fn))
    if entry is None or entry[0] is not fn:
        entry = _BUFFERED[id(fn)] = (fn, Buffered(fn))
    return entry[1]
