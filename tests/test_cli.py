"""The command line: JSON keys and exit codes are a public contract (issue text)."""
import json
import math
import subprocess
import sys

import pytest

from bounding.cli.main import main

ORBIT_KEYS = {"period", "impulse", "energy", "apex_height", "q0", "phi", "n", "kt", "residual", "converged",
              "iterations", "admissible", "margin", "floquet", "success", "status", "violations", "flags", "message"}


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_approx_json(capsys):
    code, out, _ = run(capsys, "approx", "--kt", "500", "--n", "1", "--phi", "1.5707963267948966", "--json")
    d = json.loads(out)
    assert code == 0 and d["n"] == 1 and d["period"] == pytest.approx(math.pi / math.sqrt(2 * 500 / 0.18), rel=1e-12)


@pytest.mark.parametrize("anchor", [["--phi", "1.5"], ["--energy", "250"], ["--apex-height", "0.6"], ["--period", "0.03"]])
def test_orbit_json_keys(capsys, anchor):
    code, out, _ = run(capsys, "orbit", "--kt", "500", "--n", "1", *anchor, "--json")
    d = json.loads(out)
    assert code == 0 and ORBIT_KEYS <= set(d)
    assert d["converged"] is True and d["residual"] <= 1e-10 and len(d["q0"]) == 4
    assert all(len(f) == 2 for f in d["floquet"])


def test_orbit_lagrangian_impact_and_parameter_override(capsys):
    code, out, _ = run(capsys, "orbit", "--kt", "500", "--phi", "1.5", "--impact", "lagrangian", "--m", "20",
                       "--J", "0.2", "--L", "0.2", "--l", "0.6", "--g", "9.8", "--json")
    d = json.loads(out)
    assert code == 0 and d["impulse"] == pytest.approx(2 * 20 * 9.8 * d["period"], rel=1e-10)


def test_thresholds_json(capsys):
    code, out, _ = run(capsys, "thresholds", "--json")
    d = json.loads(out)
    assert code == 0 and set(d) == {"phi_E", "phi_Gamma"}
    assert 2.2 < d["phi_E"] < 2.35 and 2.15 < d["phi_Gamma"] < 2.25


@pytest.mark.xdist_group("flexible")  # shares the flows built for Figs. 2-5
def test_family_json(capsys):
    code, out, _ = run(capsys, "family", "--n", "1", "--energy", "300", "--kt-min", "200", "--kt-max", "400",
                       "--points", "5", "--json")
    rows = json.loads(out)
    assert code == 0 and len(rows) == 5 and all(ORBIT_KEYS <= set(r) for r in rows)
    assert all(r["energy"] == pytest.approx(300, rel=1e-10) for r in rows)


@pytest.mark.parametrize("argv,name", [
    (["orbit", "--kt", "0", "--phi", "1"], "--kt"), (["orbit", "--kt", "100", "--n", "0", "--phi", "1"], "--n"),
    (["orbit", "--kt", "100", "--phi", "4"], "--phi"), (["orbit", "--kt", "100", "--energy", "100"], "--energy"),
    (["approx", "--kt", "nan", "--phi", "1"], "--kt"), (["approx", "--kt", "100", "--phi", "1", "--m", "-2"], "--m"),
    (["orbit", "--kt", "100", "--phi", "1", "--J", "inf"], "--J"), (["thresholds", "--m", "1e308"], "--m"),
    (["approx", "--kt", "1e308", "--phi", "1"], "--kt"), (["orbit", "--kt", "500", "--phi", "1", "--L", "0.6"], "--L"),
    (["family", "--energy", "300", "--kt-min", "100", "--kt-max", "200", "--points", "1000000"], "--points"),
    (["figures", "--out", "/etc/passwd"], "--out"),
])
def test_invalid_input_exits_2_with_one_line(capsys, argv, name):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and name in err
    assert "(" in err or "[" in err or "a folder" in err  # the valid range, or what is expected


@pytest.mark.parametrize("argv,says", [
    (["orbit", "--kt", "100"], "one of the arguments"), (["orbit", "--n", "2.5", "--kt", "5", "--phi", "1"], "[1, 20]"),
    (["orbit", "--kt", "-inf", "--phi", "1"], "[0.001, 100000] N m/rad"), (["orbit", "--kt", "abc", "--phi", "1"],
                                                                           "[0.001, 100000] N m/rad, got 'abc'"),
    (["family", "--energy", "300", "--kt-min", "1", "--kt-max", "2", "--points", "x"], "[2, 10000]"),
    (["--max-seconds", "-1", "thresholds"], "(0, 86400] s"),
    # ranges computed from the other inputs, stated whole
    (["orbit", "--kt", "500", "--n", "1", "--energy", "0"], "(E_floor(k_t = 500), inf) = (204.599, inf) J"),
    (["orbit", "--kt", "500", "--period", "0"], "--period must be in (0, 0.0842978) s at k_t = 500, n = 1"),
    (["orbit", "--kt", "500", "--n", "2", "--period", "0.05"], "(0.0842978, 0.168596) s at k_t = 500, n = 2"),
    (["orbit", "--kt", "500", "--apex-height", "1e6"], "--apex-height must be in (0.57, 20471.8) m at k_t = 500"),
    (["approx", "--n", "1", "--phi", "1.5708", "--kt", "1e-308"], "--kt must be in [0.001, 100000] N m/rad"),
    # the flag the user typed, not one the work derived from it
    (["family", "--n", "1", "--energy", "300", "--kt-max", "1000", "--points", "5", "--kt-min", "1e-308"],
     "--kt-min must be in [0.001, 100000) N m/rad, got 1e-308"),
    # the design plane's box in k_leg (bounding curves --over kt,k_leg)
    (["curves", "--model", "gait", "--over", "kt,k_leg", "--kt", "50:1000", "--k-leg", "0.5:9000", "--E0", "300",
      "--xdot", "1", "--thetadot", "-0.4"], "--k-leg must be a range A:B with 1 <= A < B <= 1e+07 N/m, got 0.5:9000"),
    (["curves", "--model", "gait", "--over", "kt,k_leg", "--kt", "50:1000", "--E0", "300", "--xdot", "1"],
     "--over kt,k_leg needs the box in the leg stiffness: --k-leg A:B (N/m)"),
    (["curves", "--model", "gait", "--kt", "50:1000", "--k-leg", "6000:9000", "--E0", "250:450", "--xdot", "1"],
     "--k-leg is the box A:B with --over kt,k_leg, and one number otherwise"),
    (["curves", "--model", "flexible", "--over", "kt,k_leg", "--kt", "50:1000", "--k-leg", "6000:9000", "--E0",
      "300"], "the flexible body has no legs"),
])
def test_argparse_refusals_exit_2_and_state_the_range(capsys, argv, says):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and says in err, err


def test_the_version_and_every_flag_has_a_help_line(capsys):
    from bounding import __version__
    from bounding.cli.main import parser

    code, out, _ = run(capsys, "--version")
    assert code == 0 and out.strip() == f"bounding {__version__}"
    sub = next(a for a in parser()._actions if a.dest == "command")
    for name, p in sub.choices.items():
        assert p.description and p.epilog.startswith("example: bounding " + name)
        for action in p._actions:
            assert action.help, (name, action.dest)
            for nested, q in getattr(action, "choices", None).items() if hasattr(action, "add_parser") else ():
                assert q.description and all(a.help for a in q._actions), (name, nested)


def test_tables_without_json_hold_no_numpy_repr_and_give_units(capsys):
    code, out, _ = run(capsys, "gait", "--kt", "250", "--E0", "300", "--xdot", "0", "--thetadot", "0")
    assert code == 0 and "np.float64" not in out and "{" not in out
    assert any(line.split()[:1] == ["period"] and line.rstrip().endswith(" s") for line in out.splitlines())
    code, out, _ = run(capsys, "approx", "--kt", "500", "--phi", "1.5")
    assert code == 0 and "nan" not in out.lower()


def test_a_family_with_missing_members_exits_3_unless_partial_is_asked_for(capsys):
    # E = 201 J lies above the floor (and the n = 1 family's least energy) at k_t = 100 only
    argv = ["family", "--n", "1", "--energy", "201", "--kt-min", "100", "--kt-max", "1000", "--points", "4", "--json"]
    code, out, err = run(capsys, *argv)
    assert code == 3 and len(json.loads(out)) == 1 and "3 of 4 grid points have no member" in err and "--partial" in err
    code, out, _ = run(capsys, *argv, "--partial")
    assert code == 0 and len(json.loads(out)) == 1


def test_a_spent_time_budget_stops_the_command_with_exit_3(capsys):
    code, out, err = run(capsys, "--max-seconds", "0.3", "gait", "--kt", "1000", "--E0", "300", "--xdot", "1.0",
                         "--thetadot", "-0.4", "--json")
    assert code == 3 and out == "" and len(err.strip().splitlines()) == 1 and "time budget of 0.3 s" in err


def test_no_convergence_exits_3_with_the_residual_or_reason(capsys):
    code, out, err = run(capsys, "orbit", "--kt", "200", "--n", "1", "--phi", "0.3", "--json")
    d = json.loads(out)
    assert code == 3 and "residual" in err and len(err.strip().splitlines()) == 1
    assert d["success"] is False and d["status"] in ("not_converged", "off_branch") and d["period"] is None


def test_inadmissible_orbit_exits_3_and_names_its_violation(capsys):
    """The paper's n = 2 orbit at k_t = 1000, phi = pi/2: converged, but the feet pass below the ground."""
    code, out, err = run(capsys, "orbit", "--kt", "1000", "--n", "2", "--phi", "1.5707963267948966", "--json")
    d = json.loads(out)
    assert code == 3 and d["converged"] is True and d["success"] is False and d["status"] == "inadmissible"
    # the event-located simulation with the model's own guard touches down at the mid-flight crossing
    assert d["violations"] == ["foot_below_ground_in_flight", "period_not_reproduced"]
    assert d["margin"] > 0 and d["period"] > 0


@pytest.mark.xdist_group("flexible")  # shares the flows built for Figs. 2-5
def test_family_special_points_json(capsys):
    code, out, _ = run(capsys, "family", "--n", "2", "--energy", "300", "--kt-min", "150", "--kt-max", "1000",
                       "--points", "6", "--special-points", "--partial", "--json")
    d = json.loads(out)
    assert code == 0 and set(d) == {"members", "special_points"} and all(ORBIT_KEYS <= set(r) for r in d["members"])
    kinds = {s["kind"] for s in d["special_points"]}
    assert "fold" in kinds and "grazing" in kinds
    for s in d["special_points"]:
        assert {"kind", "kt", "reason", "member"} <= set(s) and s["kind"] in ("fold", "branch_end", "grazing",
                                                                              "floquet_crossing")


def test_console_script_runs():
    out = subprocess.run([sys.executable, "-m", "bounding.cli", "thresholds", "--json"], capture_output=True, text=True,
                         check=True).stdout
    assert "phi_Gamma" in out


GAIT_KEYS = {"period", "jump_height", "touchdown_angles", "apex", "phase_sequence", "duty_factors", "peak_grf",
             "impulse", "energy_b", "residual", "converged", "admissible", "floquet", "success", "status",
             "violations", "flags", "message", "apex_state", "parameters"}


def test_gait_json(capsys):
    code, out, _ = run(capsys, "gait", "--kt", "250", "--E0", "300", "--xdot", "0", "--thetadot", "0", "--json")
    d = json.loads(out)
    assert code == 0 and GAIT_KEYS <= set(d) and d["converged"] and d["admissible"]
    assert set(d["apex"]) == {"y_c", "theta1", "theta2", "xdot_c", "thetadot1", "thetadot2"}
    assert d["impulse"]["total_vertical"] == pytest.approx(2 * 18.4 * 9.81 * d["period"], rel=1e-8)


def test_gait_family_json(capsys):
    code, out, _ = run(capsys, "gait-family", "--E0", "300", "--xdot", "0", "--thetadot", "0", "--kt-min", "250",
                       "--kt-max", "280", "--points", "2", "--json")
    rows = json.loads(out)
    assert code == 0 and len(rows) == 2 and all(GAIT_KEYS <= set(r) for r in rows)


@pytest.mark.parametrize("argv,name", [
    (["gait", "--kt", "250", "--E0", "150", "--xdot", "0", "--thetadot", "0"], "--E0"),
    (["gait", "--kt", "0", "--E0", "300", "--xdot", "0", "--thetadot", "0"], "--kt"),
    (["gait", "--kt", "250", "--E0", "300", "--xdot", "nan", "--thetadot", "0"], "--xdot"),
    (["gait", "--kt", "1e308", "--E0", "300", "--xdot", "0", "--thetadot", "0"], "--kt"),
])
def test_gait_invalid_input_exits_2(capsys, argv, name):
    code, out, err = run(capsys, *argv)
    assert code == 2 and name in err and len(err.strip().splitlines()) == 1


def test_an_iteration_cap_ends_the_solve_not_converged_with_its_residual(capsys):
    argv = ["orbit", "--kt", "500", "--phi", "1.5", "--json"]
    code, out, _ = run(capsys, *argv)
    assert code == 0 and json.loads(out)["iterations"] > 1
    code, out, err = run(capsys, "--max-iterations", "1", *argv)
    d = json.loads(out)
    assert code == 3 and d["success"] is False and d["status"] == "not_converged" and d["period"] is None
    assert "residual" in err and len(err.strip().splitlines()) == 1


def test_flags_are_never_abbreviations_of_the_global_ones(capsys):
    # --m is the mass of every command, not a prefix of --max-seconds or --max-iterations
    code, out, _ = run(capsys, "orbit", "--kt", "500", "--phi", "1.5", "--m", "20", "--json")
    assert code == 0 and json.loads(out)["parameters"]["m"] == 20.0
    code, _, err = run(capsys, "--max-s", "5", "thresholds")
    assert code == 2 and ("unrecognized" in err or "invalid choice" in err)  # not read as --max-seconds


def test_bounding_alone_lists_its_commands(capsys):
    code, _, err = run(capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert all(name in err for name in ("approx", "orbit", "gait", "gait-family", "figures", "atlas", "export-c"))


@pytest.mark.parametrize("argv, flag", [
    (["export-c", "--model", "gait", "--out", "/proc/x"], "--out"),
    (["figures", "--out", "/proc/figs"], "--out"),
    (["atlas", "--model", "flexible", "--n", "1", "--energy", "200:400:6", "--kt", "50:1000:30",
      "--store", "/dev/full/a.zarr"], "--store")])
def test_an_unwritable_target_is_refused_at_the_door(capsys, argv, flag):
    """A probe file, not os.access (which says yes to root in /proc): refused in one line, exit 2, no work."""
    code, _, err = run(capsys, *argv)
    assert code == 2 and len(err.strip().splitlines()) == 1 and flag in err and "writable folder" in err


@pytest.mark.skipif(not __import__("os").path.exists("/dev/full"), reason="no /dev/full on this system")
def test_a_full_disk_while_printing_the_answer_says_so_in_one_line():
    with open("/dev/full", "w") as full:
        out = subprocess.run([sys.executable, "-m", "bounding.cli", "thresholds", "--json"], stdout=full,
                             stderr=subprocess.PIPE, text=True, timeout=120)
    assert out.returncode == 3 and out.stderr.strip() == "bounding: No space left on device writing standard output"


def test_huge_and_long_values_are_named_not_echoed_whole(capsys):
    code, _, err = run(capsys, "approx", "--n", "1", "--phi", "1.5708", "--kt", "9" * 100_000)
    assert code == 2 and "100000-digit number" in err and "inf" not in err
    code, _, err = run(capsys, "approx", "--n", "1", "--phi", "1.5708", "--kt", "0." + "1" * 5000 + "x")
    assert code == 2 and len(err) < 300 and "5003 characters" in err


def test_a_start_whose_residual_is_not_finite_says_so_without_inf(capsys):
    """orbit --kt 500 --apex-height 10: inside the stated range, but (17)'s start there (phi = 0.0022) gives a
    flight the model cannot follow: exit 3, and no 'inf' in the message (it had said 'residual inf after 0
    iterations (residual inf)')."""
    code, out, err = run(capsys, "orbit", "--kt", "500", "--apex-height", "10", "--json")
    d = json.loads(out)
    assert code == 3 and d["status"] == "not_converged" and d["residual"] is None
    assert "residual is not finite at its start" in err and "inf" not in err and len(err.strip().splitlines()) == 1
