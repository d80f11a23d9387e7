import subprocess
import sys


def test_import_bounding_does_not_import_sympy():
    code = "import sys, bounding, bounding.cli; assert 'sympy' not in sys.modules, 'sympy imported'"
    subprocess.run([sys.executable, "-c", code], check=True)
