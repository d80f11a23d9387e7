"""Generated C, compiled once and cached: a CasADi Function emitted as C by CasADi's code generator,
compiled with the system C compiler into a shared library and loaded back with the same signature
(`ca.external`). A kernel (a function that many graphs call, such as a model's integration step) has a
library of its own. The graphs that call kernels (a gait's shooting systems: loops over the step, impact maps,
guards) are not compiled: they are stored in the cache serialized (`graphs`) and run on CasADi's virtual
machine, as fast as compiled, since the kernels are their arithmetic.

The cache lives in $BOUNDING_CACHE (default: $XDG_CACHE_HOME/bounding or ~/.cache/bounding), one
library per hash of its C source, the compiler flags and the CasADi version, so a second process
reuses it without calling the compiler. A library is built under a temporary name in the cache folder
and renamed into place: two processes building it at once never load a half-written file.
BOUNDING_COMPILE=0 turns compilation off; without a C compiler the toolkit runs CasADi's virtual
machine and says so once on stderr.
"""
from __future__ import annotations

import fcntl
import functools
import hashlib
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time
import zlib
from typing import Callable

import casadi as ca

from bounding.numerics.budget import check, remaining

# -Og: -O1 without its costliest passes: a third to a half less compile time than -O1 (a case-2 gait's libraries
# 10.8 -> 7.2 s of gcc), 0-8 % slower calls (its Newton step 18-19 ms either way; a family 4 % slower), the same
# numbers to the bit (no FMA contraction at either level); -O1 was as fast as -O2 and faster than -O3 (measured)
FLAGS = ("-Og", "-fPIC", "-shared")
_warned: set = set()
_loaded: dict = {}


def cache_dir() -> pathlib.Path:
    root = os.environ.get("BOUNDING_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "bounding")
    return pathlib.Path(root)


def compiler() -> str | None:
    """The C compiler: $CC if set (and found), else cc or gcc on PATH; None if there is none."""
    names = [os.environ["CC"]] if os.environ.get("CC") else ["cc", "gcc"]
    for name in names:
        found = shutil.which(name)
        if found:
            return found
    return None


def active() -> bool:
    """Compile? Not with BOUNDING_COMPILE=0; not without a compiler (said once on stderr)."""
    if os.environ.get("BOUNDING_COMPILE", "1") == "0":
        return False
    if compiler() is None:
        _warn_once("cc", "no C compiler found (set CC, or install gcc): running CasADi's virtual machine")
        return False
    return True


def _warn_once(key: str, message: str):
    if key not in _warned:
        _warned.add(key)
        print(f"bounding: {message}", file=sys.stderr)


def _source(fns) -> str:
    """C source of the functions, in one file (the code they share, such as a loop's body, once)."""
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator("f.c", {"with_header": False})
        for fn in fns:
            gen.add(fn)
        gen.generate(tmp + os.sep)
        return pathlib.Path(tmp, "f.c").read_text()


def kernel(name: str, fn: ca.Function, expand: bool = True) -> ca.Function:
    """fn (an SX function; with expand=False an MX one) and its forward derivative in one direction in a library
    of their own (`cached_many`: loaded by a later process without generating its C again, 0.4 s for a gait
    model's step), loaded back as the External `name`, which the graphs of one model (`graphs`: loops over fn)
    call, so that fn is compiled once between them. fn itself where compilation is off. expand=False: fn's MX
    graph as it is (its calls to other functions kept as calls), not its straight-line SX expansion."""
    if not active():
        return fn

    def build():
        sym = fn.sx_in() if expand else fn.mx_in()
        named = ca.Function(name, sym, fn.call(sym), fn.name_in(), fn.name_out(), {"max_num_dir": 1})
        return named, named.forward(1)

    return cached_many(name, build)[0]


def cached(name: str, build: Callable[[], ca.Function]) -> ca.Function:
    """build()'s function `name` as a compiled library, built on first use, then loaded from the cache (build()
    itself where compilation is off, impossible or fails, said once on stderr). When this toolkit's code
    (bounding/, generated/), CasADi and the flags are those that built its library before, the library is
    loaded without calling build (building the symbolic graph and its Jacobians is most of a cold start). A
    small recipe file in the cache names the library (itself keyed by its C source)."""
    return cached_many(name, lambda: (build(),))[0]


def cached_many(name: str, build: Callable[[], tuple]) -> tuple:
    """`cached` for several functions in one library: one compiler run, and the code they share (the
    flow's loop body, the model's derivatives) compiled once."""
    if not active():
        return tuple(build())
    recipe = cache_dir() / f"{name}-{_code_key()}.recipe"
    return _locked(recipe, lambda: _from_recipe(name, recipe, build))


def graphs(name: str, build: Callable[[], tuple]) -> tuple:
    """build()'s functions, graphs whose arithmetic is in kernels (`kernel`: a gait's shooting systems, loops
    over its model's step kernel), not compiled but stored in the cache serialized (CasADi's serializer), so
    that a later process loads them (0.03 s) without building them (0.35 s for a case-2 gait's). They run on
    CasADi's virtual machine as fast as compiled, the kernels being their arithmetic: a case-2 gait's Newton
    function 9.6 ms either way, its Poincare map 11.8 against 11.3 ms, its residual 0.6 ms, the same numbers to
    the bit; compiled, each gait's took 1-4 s of gcc. build() itself where compilation is off."""
    if not active():
        return tuple(build())
    path = cache_dir() / f"{name}-{_code_key()}.casadi"
    return _locked(path, lambda: _stored(path, build))


def _locked(path: pathlib.Path, make: Callable[[], tuple]) -> tuple:
    """make() under the lock of the cache file at path: one process builds what it names, the others wait,
    then load what it built; without a lock (a read-only cache), make() alone."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        lock = open(path.parent / f".{path.name}.lock", "w")
    except OSError:
        return make()
    with lock:
        _wait_for(lock)
        return make()


def _stored(path: pathlib.Path, build: Callable[[], tuple]) -> tuple:
    """The graphs stored at path, else build()'s, stored there (written under a temporary name, renamed)."""
    try:
        return tuple(ca.StringDeserializer(zlib.decompress(path.read_bytes()).decode()).unpack())
    except (OSError, zlib.error, UnicodeDecodeError, RuntimeError):  # none yet, damaged, or a kernel gone
        pass
    fns = tuple(build())
    packed = ca.StringSerializer()
    packed.pack(list(fns))
    tmp = None
    try:
        with tempfile.NamedTemporaryFile("wb", dir=path.parent, prefix=".graphs-", delete=False) as fh:
            tmp = fh.name
            fh.write(zlib.compress(packed.encode().encode(), 1))  # its hexadecimal text 12 times smaller
        os.replace(tmp, path)
    except OSError:  # a full disk or a read-only cache: the graphs serve this process unstored, no part of a file left
        if tmp is not None:
            pathlib.Path(tmp).unlink(missing_ok=True)
    return fns


def _from_recipe(name: str, recipe: pathlib.Path, build: Callable[[], tuple]) -> tuple:
    try:
        lib, *names = recipe.read_text().split()
        path = cache_dir() / lib
        if path.is_file() and names:
            return tuple(_load(n, path) for n in names)
    except (OSError, ValueError, RuntimeError):  # RuntimeError: a library whose kernel is gone does not load
        pass
    fns = tuple(build())
    path = _library(fns, name)
    if path is None:
        return fns
    try:
        with tempfile.NamedTemporaryFile("w", dir=recipe.parent, prefix=".recipe-", delete=False) as fh:
            fh.write("\n".join([path.name, *(fn.name() for fn in fns)]))
        os.replace(fh.name, recipe)  # atomic, like the libraries
    except OSError:
        pass
    return tuple(_load(fn.name(), path) for fn in fns)


@functools.lru_cache(maxsize=None)
def _code_key() -> str:
    """A hash of every source file of the runtime and of generated/, CasADi's version and the flags."""
    root = pathlib.Path(__file__).resolve().parents[1]  # bounding/
    h = hashlib.sha256(" ".join([ca.__version__, *FLAGS]).encode())
    for folder in (root, root.parent / "generated"):
        for f in sorted(folder.rglob("*.py")):
            h.update(f.name.encode() + f.read_bytes())
    return h.hexdigest()[:20]


def _load(name: str, path: pathlib.Path) -> ca.Function:
    if (str(path), name) not in _loaded:
        _loaded[(str(path), name)] = ca.external(name, str(path))
    return _loaded[(str(path), name)]


def _library(fns, name: str) -> pathlib.Path | None:
    """The cached library of the functions fns (keyed by their C source, the flags and CasADi's version),
    built if missing; None where compiling fails (said once on stderr)."""
    try:
        source = _source(fns)
        flags = " ".join(FLAGS)
        key = hashlib.sha256("\n".join([source, flags, ca.__version__]).encode()).hexdigest()[:20]
        path = cache_dir() / f"{name}-{key}.so"
        if not path.exists():
            path.parent.mkdir(parents=True, exist_ok=True)
            with open(path.parent / f".{path.name}.lock", "w") as lock:
                _wait_for(lock)  # one builder per library; the others wait for it, then load
                if not path.exists():
                    _build(source, path)
        return path
    except (OSError, subprocess.SubprocessError, RuntimeError) as exc:
        _warn_once("fail", f"compiling {name} failed ({str(exc).splitlines()[0][:120]}): "
                           "running CasADi's virtual machine")
        return None


def _wait_for(lock):
    """An exclusive lock on the open file, waited for within the time budget (bounding.numerics.budget)."""
    while True:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return
        except BlockingIOError:
            check()
            time.sleep(0.05)


def _build(source: str, path: pathlib.Path):
    """Compile source into the library at path, under a temporary name in its folder, renamed into place."""
    with tempfile.TemporaryDirectory(dir=path.parent, prefix=".build-") as tmp:
        src, lib = pathlib.Path(tmp, "f.c"), pathlib.Path(tmp, "f.so")
        src.write_text(source)
        try:  # within the command's time budget (bounding.numerics.budget): the compiler is killed at the deadline
            subprocess.run([compiler(), *FLAGS, str(src), "-o", str(lib), "-lm"], check=True,
                           capture_output=True, timeout=max(0.01, min(600.0, remaining())))
        except subprocess.TimeoutExpired:
            check()  # the budget ran out: BudgetExceeded, and the half-built library goes with tmp
            raise
        os.replace(lib, path)  # atomic: a concurrent builder's identical library is replaced whole
