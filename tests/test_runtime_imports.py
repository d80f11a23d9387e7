import pkgutil
import subprocess
import sys

import bounding


def test_import_every_runtime_module_without_sympy_and_without_cycles():
    """Every module of bounding/ imports on its own in a fresh interpreter (an import cycle would fail one
    of them), and none pulls in SymPy."""
    names = ["bounding"] + [m.name for m in pkgutil.walk_packages(bounding.__path__, "bounding.")]
    assert len(names) > 20
    for name in names:
        code = f"import sys, {name}; assert 'sympy' not in sys.modules, 'sympy imported by {name}'"
        subprocess.run([sys.executable, "-c", code], check=True)
