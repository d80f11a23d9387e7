"""Shared pieces of every derivation: the parameter vector and the SymPy -> CasADi emitter.

The physical parameters travel as one vector ``p`` in the order of ``PARAMETERS``; every generated
function takes it last. The paper's values (Sec. II-A) are the defaults; k_t has none, it is the
quantity the paper varies.
"""
from __future__ import annotations

import sympy as sp

# (name, meaning, unit, paper's value or None)
PARAMETERS = (
    ("k_t", "torsional spring constant of the body joint", "N m/rad", None),
    ("m", "mass of each body (hind, fore)", "kg", 18.4),
    ("J", "moment of inertia of each body about its COM", "kg m^2", 0.18),
    ("L", "distance from each body's COM to its hip (half body length)", "m", 0.19),
    ("l", "natural length of the leg springs", "m", 0.57),
    ("k_leg", "leg spring constant", "N/m", 8000.0),
    ("g", "gravitational acceleration", "m/s^2", 9.81),
)
PARAMETER_NAMES = tuple(name for name, *_ in PARAMETERS)

# The bounding gait model with fore/hind asymmetry (the paper's future work): hind (1) and fore (2) bodies
# and legs each with their own values, and each hip at its own distance D_i from its body's COM (a common
# robot layout puts the hips inside the body, D < L); the paper's values are the defaults of both.
GAIT_PARAMETERS = (
    ("k_t", "torsional spring constant of the body joint", "N m/rad", None),
    ("m1", "mass of the hind body", "kg", 18.4),
    ("m2", "mass of the fore body", "kg", 18.4),
    ("J1", "moment of inertia of the hind body about its COM", "kg m^2", 0.18),
    ("J2", "moment of inertia of the fore body about its COM", "kg m^2", 0.18),
    ("L1", "distance from the hind body's COM to the joint", "m", 0.19),
    ("L2", "distance from the fore body's COM to the joint", "m", 0.19),
    ("l1", "natural length of the hind leg spring", "m", 0.57),
    ("l2", "natural length of the fore leg spring", "m", 0.57),
    ("k_leg1", "hind leg spring constant", "N/m", 8000.0),
    ("k_leg2", "fore leg spring constant", "N/m", 8000.0),
    ("g", "gravitational acceleration", "m/s^2", 9.81),
    ("D1", "distance from the hind body's COM to the hind hip (the paper's layout: D1 = L1)", "m", 0.19),
    ("D2", "distance from the fore body's COM to the fore hip (the paper's layout: D2 = L2)", "m", 0.19),
)
GAIT_PARAMETER_NAMES = tuple(name for name, *_ in GAIT_PARAMETERS)

k_t, m, J, L, l, k_leg, g = PARAMETER_SYMBOLS = sp.symbols(PARAMETER_NAMES, positive=True)
GAIT_PARAMETER_SYMBOLS = tuple(sp.Symbol(name, positive=True) for name in GAIT_PARAMETER_NAMES)  # k_t, g shared


class CasadiPrinter(sp.printing.str.StrPrinter):
    """Prints SymPy expressions as Python source over CasADi's elementwise functions."""

    def _print_Pow(self, expr, rational=False):
        base, exp = expr.as_base_exp()
        if exp == sp.Rational(1, 2):
            return f"sqrt({self._print(base)})"
        if exp == -sp.Rational(1, 2):
            return f"1/sqrt({self._print(base)})"
        if exp.is_Integer and exp < 0:
            return f"1/({self._print(sp.Pow(base, -exp))})"
        return super()._print_Pow(expr, rational)

    def _print_Rational(self, expr):
        return f"({expr.p}/{expr.q})"

    def _print_Float(self, expr):
        return repr(float(expr))


_PRINTER = CasadiPrinter({"order": "none"})


def to_source(expr) -> str:
    return _PRINTER.doprint(expr)


class Fn:
    """One generated CasADi Function: named inputs (lists of SymPy symbols) and named outputs."""

    def __init__(self, name, doc, inputs, outputs):
        self.name, self.doc = name, doc
        self.inputs = [(n, list(s) if isinstance(s, (list, tuple)) else [s]) for n, s in inputs]
        self.outputs = [(n, sp.Matrix(e) if not isinstance(e, sp.Matrix) else e) for n, e in outputs]

    def emit(self, prefix: str) -> str:
        lines = [f"def _{self.name}():", f'    """{self.doc}"""']
        for name, syms in self.inputs:
            if len(syms) == 1 and str(syms[0]) == name:
                lines.append(f"    {name} = SX.sym({name!r})")
                continue
            lines.append(f"    {name} = SX.sym({name!r}, {len(syms)})")
            for i, s in enumerate(syms):
                lines.append(f"    {s} = {name}[{i}]")
        flat = [e for _, mat in self.outputs for e in mat]
        repl, reduced = sp.cse(flat, symbols=sp.numbered_symbols("t_"), order="canonical")
        for sym, e in repl:
            lines.append(f"    {sym} = {to_source(e)}")
        k = 0
        outs = []
        for name, mat in self.outputs:
            rows, cols = mat.shape
            entries = [to_source(reduced[k + i]) for i in range(rows * cols)]
            k += rows * cols
            if cols == 1:
                body = ", ".join(entries)
                lines.append(f"    {name} = SX(vertcat({body}))")
            else:
                row_src = [f"horzcat({', '.join(entries[r * cols:(r + 1) * cols])})" for r in range(rows)]
                lines.append(f"    {name} = SX(vertcat({', '.join(row_src)}))")
            outs.append(name)
        ins = [n for n, _ in self.inputs]
        lines.append(
            f"    return Function({prefix + self.name!r}, [{', '.join(ins)}], [{', '.join(outs)}], "
            f"{ins!r}, {outs!r})"
        )
        lines.append("")
        lines.append("")
        lines.append(f"{self.name} = _{self.name}()")
        lines.append("")
        lines.append("")
        return "\n".join(lines)


def module_source(source_script: str, doc: str, prefix: str, functions, extra: str = "") -> str:
    head = [
        f"# GENERATED by `make derive` from {source_script}. DO NOT EDIT: change the derivation instead.",
        f'"""{doc}"""',
        "from casadi import SX, Function, cos, horzcat, pi, sin, sqrt, tan, vertcat  # noqa: F401",
        "",
    ]
    if extra:
        head += [extra, ""]
    head.append("")
    return "\n".join(head) + "".join(f.emit(prefix) for f in functions).rstrip() + "\n"
