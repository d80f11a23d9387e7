"""The stride-to-stride controller (bounding.gait.control, bounding control): its linearisation and its
closed loop checked against the event-located simulation alone (central differences of simulated strides),
and a zero gain reproducing the passive gait's divergence."""
import json

import numpy as np
import pytest

from bounding.gait import solve_gait
from bounding.gait import control as C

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


def test_the_command_reports_the_gain_multipliers_and_basin(capsys, monkeypatch):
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
