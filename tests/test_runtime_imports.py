import pkgutil
import subprocess
import sys

import bounding



def test_import_every_runtime_module_without_sympy():
    """Importing every module of bounding/ pulls in no SymPy (the runtime uses generated/ only). Import cycles
    and layers: tests/test_layout.py."""
    names = ["bounding"] + [m.name for m in pkgutil.walk_packages(bounding.__path__, "bounding.")
                            if not m.name.endswith("__main__")]
    assert len(names) > 20
    code = (f"import importlib, sys\nfor name in {names!r}:\n    importlib.import_module(name)\n"
            "    assert 'sympy' not in sys.modules, 'sympy imported by ' + name\n")
    subprocess.run([sys.executable, "-c", code], check=True)
