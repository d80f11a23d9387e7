"""The wheel: `python -m build` makes one that installs into a new virtual environment, where `bounding
--version` and `bounding orbit` work away from the source tree. The wheel is installed without its
dependencies, which the new environment takes from this one (a .pth file): what is tested is that the
wheel holds every module, the generated code and the console script."""
import json
import pathlib
import site
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_the_wheel_installs_and_runs_outside_the_source_tree(tmp_path):
    subprocess.run([sys.executable, "-m", "build", "--wheel", "--outdir", str(tmp_path / "dist"), str(ROOT)],
                   check=True, capture_output=True, timeout=300, cwd=tmp_path)
    wheel, = (tmp_path / "dist").glob("bounding-*.whl")
    env_dir = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(env_dir)], check=True, timeout=120)
    py = env_dir / "bin" / "python"
    target = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                            check=True, capture_output=True, text=True).stdout.strip()
    (pathlib.Path(target) / "dependencies.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "--no-compile",
                    "--quiet", str(wheel)], check=True, capture_output=True, timeout=300)  # its console script too
    away = tmp_path / "elsewhere"
    away.mkdir()
    version = subprocess.run([str(env_dir / "bin" / "bounding"), "--version"], capture_output=True, text=True,
                             cwd=away, timeout=60)
    assert version.returncode == 0 and version.stdout.startswith("bounding 0.")
    orbit = subprocess.run([str(env_dir / "bin" / "bounding"), "orbit", "--kt", "500", "--phi", "1.5708", "--json"],
                           capture_output=True, text=True, cwd=away, timeout=120)
    assert orbit.returncode == 0, orbit.stderr
    assert json.loads(orbit.stdout)["success"] is True
    where = subprocess.run([str(py), "-c", "import bounding.gait, generated; print(bounding.__file__)"],
                           capture_output=True, text=True, cwd=away, timeout=60).stdout
    assert str(ROOT) not in where and target in where  # the wheel's copy, not the source tree
    assert (env_dir / "bin" / "bounding").read_text().startswith(f"#!{py}")
