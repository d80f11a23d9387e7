import ast
import pathlib
import pkgutil
import subprocess
import sys

import bounding

ROOT = pathlib.Path(bounding.__file__).parent


def _module_imports(name: str) -> set[str]:
    """The bounding modules that module `name` imports at module level (imports inside functions are
    deferred: they cannot make a cycle at import time)."""
    path = ROOT.joinpath(*name.split(".")[1:])
    path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
    out = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("bounding")}
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("bounding"):
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names}
    return out


def test_import_every_runtime_module_without_sympy_and_without_cycles():
    """No module of bounding/ imports another that imports it back (the module-level import graph has no
    cycle), and importing every one of them pulls in no SymPy."""
    names = ["bounding"] + [m.name for m in pkgutil.walk_packages(bounding.__path__, "bounding.")]
    assert len(names) > 20
    graph = {n: {m for m in _module_imports(n) if m in names and m != n} for n in names}
    state = {}

    def visit(n, path):
        if state.get(n) == "done":
            return
        assert state.get(n) != "open", "import cycle: " + " -> ".join(path + [n])
        state[n] = "open"
        for m in sorted(graph[n] - ({"bounding"} if n.startswith("bounding.") else set())):
            visit(m, path + [n])
        state[n] = "done"

    for n in names:
        visit(n, [])
    code = (f"import importlib, sys\nfor name in {names!r}:\n    importlib.import_module(name)\n"
            "    assert 'sympy' not in sys.modules, 'sympy imported by ' + name\n")
    subprocess.run([sys.executable, "-c", code], check=True)
