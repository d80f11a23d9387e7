"""`bounding animate gait` and `animate orbit` (bounding.studies.animation): a GIF a person can open (Pillow
reads its frames), whose feet stand on the ground exactly in the stance phases and for the share of the
stride the gait's confirmation measured (its duty factors); an orbit's feet at its touchdowns alone."""
import numpy as np
import pytest
from PIL import Image

import bounding as bd
from bounding.cli.main import main

CASE3 = ["--kt", "250", "--E0", "300", "--xdot", "1.0", "--thetadot", "-0.4"]


def test_the_command_writes_a_gif_of_the_frames_it_says(tmp_path, capsys):
    out = tmp_path / "case3.gif"
    assert main(["animate", "gait", *CASE3, "--out", str(out), "--strides", "1", "--fps", "12"]) == 0
    said = capsys.readouterr().out
    frames = int(said.split("(")[1].split()[0])
    with Image.open(out) as im:
        assert im.format == "GIF" and im.n_frames == frames > 5 and im.size == (640, 288)
    assert not list(tmp_path.glob(".*part*"))  # written whole


def test_feet_touch_the_ground_exactly_in_stance_and_for_the_measured_duty_factor():
    from bounding.studies.animation import frames

    gait = bd.solve_gait(kt=250, E0=300, xdot=1.0, thetadot=-0.4)
    data = frames(gait, strides=2, fps=60, speed=0.2)
    stance = np.array(data["stance"])
    feet_y = np.array([f[:, 1] for f in data["feet"]])
    assert np.all(feet_y[stance == 1] == 0.0)
    # a swing foot is above the ground, except just after its liftoff where the gait says so: the paper's
    # swing leg takes its touchdown angle at once (flag swing_foot_below_ground_after_liftoff)
    liftoffs = [t for t, name in data["events"] if name.endswith("liftoff")]
    for i, leg in np.argwhere((stance == 0) & (feet_y <= 0.0)):
        assert "swing_foot_below_ground_after_liftoff" in gait.flags
        assert min(data["t"][i] - t for t in liftoffs if t <= data["t"][i]) < 0.1 * gait.period
    n = len(data["t"])
    for leg in range(2):  # frames evenly in time: the stance share within two frames of the duty factor
        assert stance[:, leg].mean() == pytest.approx(gait.duty_factors[leg], abs=4.0 / n)
    assert {"flight", "double stance"} <= set(data["phase"])


def test_an_mp4_without_ffmpeg_or_another_suffix_is_refused_at_the_door(tmp_path, capsys):
    import shutil

    assert main(["animate", "gait", *CASE3, "--out", str(tmp_path / "g.png")]) == 2
    assert "--out must end in .gif or .mp4" in capsys.readouterr().err
    if shutil.which("ffmpeg") is None:
        assert main(["animate", "gait", *CASE3, "--out", str(tmp_path / "g.mp4")]) == 2
        assert "MP4 needs ffmpeg" in capsys.readouterr().err


def test_an_orbits_feet_touch_the_ground_at_its_touchdowns_alone_and_the_command_writes_its_gif(tmp_path, capsys):
    """The flexible body orbit (k_t 300, n = 1, 300 J): foot height -r(q) from the orbit's flow, zero at each
    period's start (the touchdown, to the solver's 1e-10) and above the ground in every other frame."""
    from bounding.studies.animation import orbit_frames

    orbit = bd.solve_orbit(300.0, n=1, energy=300.0)
    data = orbit_frames(orbit, periods=2, fps=30, speed=0.05)
    feet_y = np.array([f[:, 1] for f in data["feet"]])
    impact = np.array(data["impact"])
    assert np.flatnonzero(impact).tolist() == [0, len(impact) // 2]  # each period's first frame
    assert data["t"][len(impact) // 2] == pytest.approx(orbit.period, rel=1e-12)
    assert np.all(np.abs(feet_y[impact]) < 1e-9) and np.all(feet_y[~impact] > 1e-4)
    out = tmp_path / "orbit.gif"
    assert main(["animate", "orbit", "--kt", "300", "--n", "1", "--energy", "300", "--out", str(out), "--periods", "1",
                 "--fps", "10"]) == 0
    frames = int(capsys.readouterr().out.split("(")[1].split()[0])
    with Image.open(out) as im:
        assert im.format == "GIF" and im.n_frames == frames >= 3 and im.size == (480, 320)
    assert main(["animate", "orbit", "--kt", "300", "--n", "1", "--out", str(out)]) == 2  # no anchor
    assert "one of the arguments --phi --energy --apex-height --period is required" in capsys.readouterr().err
