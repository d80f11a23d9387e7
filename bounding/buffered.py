"""CasADi Functions called through their buffers: numpy in, numpy out.

A plain call converts every argument to a CasADi DM and every result back (10-20 us each, more than a
compiled flight map takes to run); `Function.buffer()` binds numpy arrays to the function's inputs and
outputs instead (about 1 us a call). One buffer per thread.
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
        for a, v in zip(args, values, strict=True):
            if np.size(v) != a.size:
                raise ValueError(f"{self.fn.name()}: an input of {a.size} values given {np.size(v)}")
            a[:] = np.ravel(v, order="F") if np.ndim(v) else v  # CasADi is column-major
        trigger()
        return tuple(self._dense(r, layout) for r, layout in zip(res, self.layouts))

    @staticmethod
    def _dense(r, layout):
        shape, triplet = layout
        if shape == (1,):
            return float(r[0]) if triplet is None else (float(r[0]) if r.size else 0.0)
        if triplet is None:
            return r.copy() if len(shape) == 1 else r.reshape(shape, order="F").copy()
        out = np.zeros(shape)
        out[triplet if len(shape) == 2 else triplet[0]] = r
        return out


_BUFFERED: dict = {}


def buffered(fn: ca.Function) -> Buffered:
    """The one Buffered of fn (made on first use, kept with fn: for functions that live as long as the
    process, such as a model's or a cached library's)."""
    entry = _BUFFERED.get(id(fn))
    if entry is None or entry[0] is not fn:
        entry = _BUFFERED[id(fn)] = (fn, Buffered(fn))
    return entry[1]
