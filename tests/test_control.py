"""The stride-to-stride controller (bounding.gait.control, bounding control): its linearisation and its
closed loop checked against the event-located simulation alone (central differences of simulated strides),
and a zero gain reproducing the passive gait's divergence."""
import json
import subprocess

import numpy as np
import pytest

from bounding.gait import solve_gait
from bounding.gait import control as C
from tests.test_export_c import CC, DRIVER

pytestmark = pytest.mark.xdist_group("control")  # one worker: case 2 solved once


@pytest.fixture(scope="module")
def case2():
    """The paper's case 2 at k_t 250, E0 300 J: unstable (largest Floquet modulus 1.84)."""
    return solve_gait(250, 300, 0.5, -0.2)


def _sorted(values):
    return np.sort_complex(np.round(np.asarray(values, complex), 8))


def test_the_linearisation_on_the_energy_level_has_the_gaits_multipliers_and_the_simulations(case2):
    A, B, N, x0, on = C.linearised(case2)
    ours = np.linalg.eigvals(N.T @ A @ N)
    assert np.allclose(_sorted(ours), _sorted(case2.floquet_nontrivial), atol=1e-6)
    simulated = C.simulated_multipliers(case2, np.zeros((2, len(x0))))
    assert np.allclose(np.sort(np.abs(simulated)), np.sort(np.abs(ours)), atol=1e-3)
    assert max(abs(ours)) == pytest.approx(1.8366, abs=1e-4)


def test_the_lqr_closed_loop_is_inside_the_unit_circle_and_the_simulated_strides_agree(case2):
    A, B, N, x0, on = C.linearised(case2)
    AT, BT = N.T @ A @ N, N.T @ B
    K = C.lqr(AT, BT, np.eye(AT.shape[0]), C.R_DEFAULT * np.eye(2))
    closed = np.linalg.eigvals(AT - BT @ K)
    assert max(abs(closed)) < 1.0
    gain = np.zeros((2, len(x0)))
    gain[:, on] = -K @ N.T
    simulated = C.simulated_multipliers(case2, gain)
    assert np.allclose(np.sort(np.abs(simulated)), np.sort(np.abs(closed)), atol=1e-3)


def test_a_zero_gain_reproduces_the_open_loops_divergence(case2):
    _, _, N, x0, on = C.linearised(case2)
    d = N[:, np.argmax(np.abs(N.T @ np.eye(len(on))[:, 0]))]  # any direction of the level
    x = x0.copy()
    x[on] += 1e-4 * d
    x = C._on_level(case2, x, on)
    dev = []
    for _ in range(12):
        x = C.stride(case2, x, case2.w[1:3])  # the passive gait's own angles, stride after stride
        if x is None:
            break
        dev.append(float(np.max(np.abs((x - x0)[on]))))
    assert x is None or dev[-1] > 20 * dev[0]  # it grows (1.84 a stride) or falls


def test_the_command_reports_the_gain_multipliers_and_basin_and_its_c_export_steers_the_same_strides(
        case2, capsys, monkeypatch, tmp_path):
    """The command's JSON; then `export-c --controller` on it: the C law (compiled by the system compiler)
    commands, stride after stride of the event-located simulation, the angles the toolkit's closed loop
    commanded, to 1e-12, and the strides' deviations are the JSON's basin run's."""
    from bounding.cli.main import main

    monkeypatch.setattr(C, "SIZES", (1e-3,))  # one size a direction here (the command tries five)
    code = main(["control", "--kt", "250", "--E0", "300", "--xdot", "0.5", "--thetadot", "-0.2", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["success"]
    assert np.shape(out["gain"]) == (2, 8) and out["apex_state_keys"][0] == "x_c"
    assert np.allclose(np.array(out["gain"])[:, [0, 5]], 0.0)  # x_c and ydot_c play no part
    assert out["largest_closed_loop_modulus"] < 1.0 < max(np.hypot(*zip(*out["open_loop_multipliers"])))
    assert len(out["basin"]) == 5 and all(b["largest_converging"] > 0 for b in out["basin"])
    assert all(len(b["deviation_per_stride"]) == out["strides_simulated"] for b in out["basin"])

    if CC is None:
        pytest.skip("no C compiler on this machine: the controller's C export is not compiled")
    path = tmp_path / "case2.json"
    path.write_text(json.dumps(out))
    folder = tmp_path / "c"
    assert main(["export-c", "--model", "gait", "--controller", str(path), "--out", str(folder)]) == 0
    capsys.readouterr()
    assert "controller_step(apex_state) -> touchdown_angles" in (folder / "README.md").read_text()
    cases = "\n".join(f'    if (!strcmp(argv[1], "{f}")) return run({f}, {f}_n_in(), {f}_n_out(), {f}_sparsity_in, '
                      f'{f}_sparsity_out, {f}_work);' for f in ("controller_step", "controller_nominal"))
    (folder / "driver.c").write_text(DRIVER.replace("HEADER", "bounding_gait.h").replace("CASES", cases))
    subprocess.run([CC, "-O1", "-std=c99", "-o", str(folder / "driver"), str(folder / "driver.c"),
                    str(folder / "bounding_gait.c"), "-lm"], check=True, capture_output=True, timeout=120)

    def c(name, values=()):
        run = subprocess.run([str(folder / "driver"), name], input="\n".join(f"{v:.17g}" for v in values),
                             capture_output=True, text=True, timeout=30)
        assert run.returncode == 0, (name, run.returncode)
        return np.array([float(v) for v in run.stdout.split()])

    x0, gamma0, gain = (np.array(out[k]) for k in ("apex_state", "touchdown_angles", "gain"))
    assert np.array_equal(c("controller_nominal"), np.r_[x0, gamma0, gain.ravel(order="F")])
    N, x0_level, on = C.linearised(case2)[2:]
    x = x0.copy()
    x[on] += 1e-3 * N[:, 0]  # the basin's first run: direction 0, size 1e-3
    x = C._on_level(case2, x, on)
    deviations = []
    for k in range(8):
        angles = c("controller_step", x)
        assert np.allclose(angles, gamma0 + gain @ (x - x0), rtol=0, atol=1e-12)
        assert np.allclose(angles, out["commanded_touchdown_angles"][k], rtol=0, atol=1e-12)
        x = C.stride(case2, x, angles)
        deviations.append(float(np.max(np.abs((x - x0)[on]))))
    assert np.allclose(deviations, out["basin"][0]["deviation_per_stride"][:8], rtol=1e-9, atol=0)


def test_export_c_refuses_a_controller_it_cannot_use(tmp_path, capsys):
    from bounding.cli.main import main

    bad = {"missing.json": None, "not.json": "{", "failed.json": {"model": "flexible", "apex_state": [0.0] * 8,
           "apex_state_keys": ["k"] * 8, "touchdown_angles": [0, 0], "gain": [[0] * 8] * 2, "success": False,
           "message": "not stabilised"}}
    for name, content in bad.items():
        if content is not None:
            (tmp_path / name).write_text(content if isinstance(content, str) else json.dumps(content))
    expected = {"missing.json": "must be a readable file", "not.json": "not JSON", "failed.json": "did not succeed"}
    for name, words in expected.items():
        code = main(["export-c", "--model", "gait", "--controller", str(tmp_path / name), "--out", str(tmp_path / "o")])
        err = capsys.readouterr().err
        assert code == 2 and f"--controller '{tmp_path / name}'" in err and words in err, err
    nan = dict(bad["failed.json"], success=True, gain=[[float("nan")] * 8] * 2)
    (tmp_path / "nan.json").write_text(json.dumps(nan))
    assert main(["export-c", "--model", "gait-rigid", "--controller", str(tmp_path / "nan.json"), "--out",
                 str(tmp_path / "o")]) == 2
    assert "goes with --model gait or gait-asymmetric, got --model gait-rigid" in capsys.readouterr().err
    assert main(["export-c", "--model", "gait", "--controller", str(tmp_path / "nan.json"), "--out",
                 str(tmp_path / "o")]) == 2
    assert "gain must be 2 x 8 finite numbers" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()  # refused before anything was written
