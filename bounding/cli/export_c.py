"""C export for controllers: the derived functions of one model (generated/) as self-contained C sources
and a header, by CasADi's code generator, with the parameters as an argument. Every output is dense
(column-major), so a controller indexes it without CasADi's sparsity patterns. With a stride-to-stride
controller (`bounding control --json`), its law gamma = gamma* + K (apex - apex*) is exported too."""
from __future__ import annotations

import json
import math
import os
import pathlib
import tempfile

import casadi as ca

MODELS = {"flexible": "flexible_body", "rigid": "rigid_body", "gait": "bounding_gait",
          "gait-rigid": "bounding_gait_rigid", "gait-asymmetric": "bounding_gait_asymmetric",
          "gait-rigid-asymmetric": "bounding_gait_rigid_asymmetric"}
WHAT = {
    "flexible": "the flexible body model of Fig. 1(b): state q = [y, theta, ydot, thetadot]",
    "rigid": "the rigid body model of Sec. IV-B: state q = [y, ydot]",
    "gait": "the bounding gait model of Fig. 1(a), flexible body: x = [x_c, y_c, theta1, theta2, and their rates]",
    "gait-rigid": "the bounding gait model of Fig. 1(a), joint locked: x = [x_c, y_c, theta, and their rates]",
    "gait-asymmetric": "the bounding gait model with fore/hind asymmetry and hip offsets: x as for gait, p over the "
                       "hind (1) and fore (2) values and each hip's distance D1, D2 from its body's COM "
                       "(generated.parameters.GAIT_NAMES)",
    "gait-rigid-asymmetric": "the bounding gait model with fore/hind asymmetry, joint locked: x as for gait-rigid, p "
                             "as for gait-asymmetric",
}


def functions(model: str) -> list[ca.Function]:
    """Every derived function of the model (generated/), its outputs made dense."""
    import importlib

    if model not in MODELS:
        raise ValueError(f"model must be one of {tuple(MODELS)}, got {model!r}")
    mod = importlib.import_module(f"generated.{MODELS[model]}")
    out = []
    for fn in (v for v in vars(mod).values() if isinstance(v, ca.Function)):
        args = [ca.SX.sym(fn.name_in(i), fn.sparsity_in(i)) for i in range(fn.n_in())]
        res = fn.call(args)
        out.append(ca.Function(fn.name(), args, [ca.densify(r) for r in res],
                               [fn.name_in(i) for i in range(fn.n_in())], [fn.name_out(i) for i in range(fn.n_out())]))
    return out


CONTROLLER_MODELS = {"flexible": ("gait", "gait-asymmetric"), "rigid": ("gait-rigid", "gait-rigid-asymmetric")}
"""The gait models whose state a controller of `bounding control --model M` reads, by M."""


def read_controller(path: str, model: str) -> dict:
    """The controller that `bounding control --json` wrote to `path`, checked against the exported model: a
    successful design, its apex state and touchdown angles finite, its gain 2 x len(apex_state)."""
    flag = f"--controller {path!r}"
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except OSError as exc:
        raise ValueError(f"{flag} must be a readable file ({exc.strerror or exc})") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{flag} must hold the JSON of `bounding control --json` (not JSON: {exc})") from None
    needed = ("model", "apex_state", "apex_state_keys", "touchdown_angles", "gain", "success")
    if not isinstance(data, dict) or any(k not in data for k in needed):
        raise ValueError(f"{flag} must hold the JSON of `bounding control --json`, with the keys {', '.join(needed)}")
    if model not in CONTROLLER_MODELS.get(data["model"], ()):
        raise ValueError(f"{flag}: a controller of the {data['model']!r} gait model goes with --model "
                         f"{' or '.join(CONTROLLER_MODELS.get(data['model'], ('(none)',)))}, got --model {model}")
    if data["success"] is not True:
        raise ValueError(f"{flag}: that design did not succeed ({data.get('message', 'no message')}); "
                         "nothing to export")
    n = len(data["apex_state_keys"])
    shapes = {"apex_state": (n,), "touchdown_angles": (2,), "gain": (2, n)}
    for key, shape in shapes.items():
        try:
            value = [float(v) for v in (data[key] if len(shape) == 1 else
                                        [v for row in data[key] if len(row) == shape[1] for v in row])]
        except (TypeError, ValueError):
            value = []
        if len(value) != math.prod(shape) or not all(math.isfinite(v) for v in value):
            raise ValueError(f"{flag}: {key} must be {' x '.join(map(str, shape))} finite numbers")
    return data


def controller_functions(ctrl: dict) -> list[ca.Function]:
    """controller_step(apex_state) -> touchdown_angles, the law gamma* + K (apex - apex*), and
    controller_nominal() -> (apex_state, touchdown_angles, gain): the design's numbers."""
    x0, g0, K = (ca.DM(ctrl[k]) for k in ("apex_state", "touchdown_angles", "gain"))
    apex = ca.SX.sym("apex_state", x0.numel())
    step = ca.Function("controller_step", [apex], [ca.densify(g0 + K @ (apex - x0))], ["apex_state"],
                       ["touchdown_angles"])
    nominal = ca.Function("controller_nominal", [], [ca.densify(x0), ca.densify(g0), ca.densify(K)], [],
                          ["apex_state", "touchdown_angles", "gain"])
    return [step, nominal]


def _controller_readme(ctrl: dict, path: str) -> str:
    keys = ", ".join(ctrl["apex_state_keys"])
    rho = ctrl.get("largest_closed_loop_modulus")
    kt, E0, xdot, thetadot = (ctrl.get(k, float("nan")) for k in ("kt", "E0", "xdot", "thetadot"))
    return f"""
## The stride-to-stride controller

From `{pathlib.Path(path).name}` (`bounding control --json`): the gait at k_t = {kt:g} N m/rad,
E0 = {E0:g} J, xdot = {xdot:g} m/s, thetadot = {thetadot:g} rad/s,
stabilised on its energy level (largest closed-loop multiplier {rho if rho is None else format(rho, '.4g')}).
At each apex, the touchdown angles of the next stride are

    touchdown_angles = touchdown_angles* + gain (apex_state - apex_state*)

with the apex state in the order {keys}. `controller_step(apex_state) -> touchdown_angles` computes it
(same calling convention as above); `controller_nominal() -> (apex_state*, touchdown_angles*, gain)` gives
the design's numbers (the gain 2 x {len(ctrl['apex_state_keys'])}, column-major).
"""


def export(model: str, out_dir, controller: str | None = None) -> list[pathlib.Path]:
    """Write bounding_<model>.c, bounding_<model>.h and README.md into out_dir (each under a temporary name,
    then renamed); return their paths. controller: the JSON file of `bounding control --json`, whose law is
    added as controller_step and controller_nominal (read_controller checks it first)."""
    from generated import parameters as P

    ctrl = None if controller is None else read_controller(controller, model)
    rows_p = P.GAIT_PARAMETERS if model.endswith("asymmetric") else P.PARAMETERS
    names, defaults = [row[0] for row in rows_p], {row[0]: row[3] for row in rows_p if row[3] is not None}
    fns = functions(model) + ([] if ctrl is None else controller_functions(ctrl))
    stem = f"bounding_{model.replace('-', '_')}"
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator(f"{stem}.c", {"with_header": True})
        for fn in fns:
            gen.add(fn)
        gen.generate(tmp + os.sep)
        texts = {f"{stem}.c": pathlib.Path(tmp, f"{stem}.c").read_text(),
                 f"{stem}.h": pathlib.Path(tmp, f"{stem}.h").read_text()}
    rows = []
    for fn in fns:
        ins = ", ".join(f"{fn.name_in(i)} ({fn.size1_in(i)}x{fn.size2_in(i)})" for i in range(fn.n_in()))
        outs = ", ".join(f"{fn.name_out(i)} ({fn.size1_out(i)}x{fn.size2_out(i)})" for i in range(fn.n_out()))
        rows.append(f"| `{fn.name()}` | {ins} | {outs} |")
    params = ", ".join(f"p[{i}] = {n} (paper: {defaults[n]:g})" if n in defaults else f"p[{i}] = {n}"
                       for i, n in enumerate(names))
    texts["README.md"] = f"""# {stem}: derived functions of {WHAT[model]}

Generated by `bounding export-c --model {model}` from the SymPy derivation (`derive/`, emitted as
`generated/{MODELS[model]}.py`), through CasADi's C code generator. Self-contained: C99 and libm only.

    cc -O2 -c {stem}.c        # then link {stem}.o into the controller; #include "{stem}.h"

Each function `f` has CasADi's calling convention:

    int f(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);

`arg[i]` points to input i, `res[j]` to output j, every one dense and column-major (a 2x2 matrix M is
M[0][0], M[1][0], M[0][1], M[1][1]); `f_work(&n_arg, &n_res, &n_iw, &n_w)` gives the sizes of the work
arrays, to allocate once. It returns 0 on success. `casadi_real` is
double.

The parameter vector `p` ({len(names)} values): {params}. SI units throughout: N m/rad, kg, kg m^2, m, N/m, m/s^2.

| function | inputs | outputs |
| --- | --- | --- |
""" + "\n".join(rows) + "\n" + ("" if ctrl is None else _controller_readme(ctrl, controller))
    written = []
    for name, text in texts.items():
        path, tmp = out / name, out / f".{name}.part"
        tmp.write_text(text)
        os.replace(tmp, path)
        written.append(path)
    return written
