"""C export (`bounding export-c`): the sources compile with the system C compiler, and a small C program
built against them gives the Python functions' values at random points to 1e-12."""
import shutil
import subprocess

import numpy as np
import pytest

from bounding.cli.main import main
from bounding.cli.export_c import MODELS, functions
from bounding.parameters import PAPER

CC = shutil.which("cc") or shutil.which("gcc")
DRIVER = r"""
#include <stdio.h>
#include <string.h>
#include "HEADER"

typedef int (*fn_t)(const casadi_real**, casadi_real**, casadi_int*, casadi_real*, int);
typedef const casadi_int* (*sp_t)(casadi_int);
typedef int (*work_t)(casadi_int*, casadi_int*, casadi_int*, casadi_int*);

static casadi_int nnz(const casadi_int* sp) { return sp[0] * sp[1]; }  /* every argument is dense */

static int run(fn_t f, casadi_int n_in, casadi_int n_out, sp_t sp_in, sp_t sp_out, work_t work) {
    static casadi_real in[64][64], out[64][64], w[100000];
    static casadi_int iw[10000];
    const casadi_real* arg[64]; casadi_real* res[64];
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    for (casadi_int i = 0; i < n_in; ++i) {
        for (casadi_int k = 0; k < nnz(sp_in(i)); ++k) if (scanf("%lf", &in[i][k]) != 1) return 2;
        arg[i] = in[i];
    }
    for (casadi_int j = 0; j < n_out; ++j) res[j] = out[j];
    if (f(arg, res, iw, w, 0)) return 3;
    for (casadi_int j = 0; j < n_out; ++j)
        for (casadi_int k = 0; k < nnz(sp_out(j)); ++k) printf("%.17g\n", out[j][k]);
    return 0;
}

int main(int argc, char** argv) {
CASES
    return 1;
}
"""


def _inputs(fn, rng):
    """Random points inside the model's domain: parameters near the paper's, states near its orbits."""
    values = []
    for i in range(fn.n_in()):
        name, size = fn.name_in(i), fn.nnz_in(i)
        if name == "p":
            v = (PAPER.gait_vector(250.0) if size == len(PAPER.gait_vector(250.0)) else PAPER.vector(250.0)) \
                * rng.uniform(0.9, 1.1, size)
        elif name == "n":
            v = np.array([float(rng.integers(1, 3))])
        elif name in ("E0", "E"):
            v = rng.uniform(300, 400, size)
        elif name in ("t", "alpha"):
            v = rng.uniform(0.01, 0.1, size)
        elif name == "phi":
            v = rng.uniform(0.3, 2.8, size)
        elif name == "x" and size >= 6:  # gait state: x_c, y_c near standing height, angles, rates
            v = rng.uniform(-0.3, 0.3, size)
            v[1] = rng.uniform(0.55, 0.65)
        elif name == "q":
            v = rng.uniform(-0.3, 0.3, size)
            v[0] = rng.uniform(0.55, 0.65)
        else:
            v = rng.uniform(-0.3, 0.3, size)
        values.append(v)
    return values


@pytest.mark.skipif(CC is None, reason="no C compiler on this machine")
@pytest.mark.parametrize("model", list(MODELS))
def test_exported_c_matches_the_python_functions_at_random_points(model, tmp_path, capsys):
    assert main(["export-c", "--model", model, "--out", str(tmp_path)]) == 0
    stem = f"bounding_{model.replace('-', '_')}"
    assert {p.name for p in tmp_path.iterdir()} == {f"{stem}.c", f"{stem}.h", "README.md"}
    fns = functions(model)
    cases = "\n".join(f'    if (!strcmp(argv[1], "{f.name()}")) return run({f.name()}, {f.name()}_n_in(), '
                      f'{f.name()}_n_out(), {f.name()}_sparsity_in, {f.name()}_sparsity_out, {f.name()}_work);'
                      for f in fns)
    (tmp_path / "driver.c").write_text(DRIVER.replace("HEADER", f"{stem}.h").replace("CASES", cases))
    exe = tmp_path / "driver"
    subprocess.run([CC, "-O1", "-std=c99", "-o", str(exe), str(tmp_path / "driver.c"), str(tmp_path / f"{stem}.c"),
                    "-lm"], check=True, capture_output=True, timeout=120)
    import importlib

    import casadi as ca

    generated = {f.name(): f for f in vars(importlib.import_module(f"generated.{MODELS[model]}")).values()
                 if isinstance(f, ca.Function)}  # the committed functions themselves, not the exported copies
    rng = np.random.default_rng(20261216)
    for fn in fns:
        for _ in range(3):
            args = _inputs(fn, rng)
            expected = np.concatenate([np.array(ca.densify(o)).ravel(order="F")
                                       for o in generated[fn.name()].call([ca.DM(a) for a in args])])
            run = subprocess.run([str(exe), fn.name()], input="\n".join(f"{x:.17g}" for a in args for x in a),
                                 capture_output=True, text=True, timeout=30)
            assert run.returncode == 0, (fn.name(), run.returncode)
            got = np.array([float(v) for v in run.stdout.split()])
            assert got.shape == expected.shape, fn.name()
            assert np.all(np.abs(got - expected) <= 1e-12 * np.maximum(1.0, np.abs(expected))) or \
                np.array_equal(got, expected, equal_nan=True), (fn.name(), np.max(np.abs(got - expected)))
            assert np.isfinite(expected).any(), fn.name()  # the random point is inside the function's domain

