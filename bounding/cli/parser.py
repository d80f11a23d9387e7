"""The parsers of `bounding`: every command's flags with unit, default and valid range (argparse refusals
state the range too), a description and an example per command."""
from __future__ import annotations

import argparse
import re
import sys

from bounding.cli import design_flags
from bounding.cli.help import DESCRIPTIONS, EXAMPLES


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):  # no abbreviations: --m is the mass, never --max-seconds
        super().__init__(*args, **{"allow_abbrev": False, **kwargs})

    def error(self, message):  # argparse's own errors: exit 2 with one line, like ours
        flag, sep, rest = message.partition(": ")
        name = flag[len("argument "):].split("/")[0] if flag.startswith("argument ") else ""
        if sep and rest.startswith(name + " "):
            message = rest  # our own type check already names the flag
        elif name in VALID:
            message += f" ({name} takes {VALID[name]})"  # e.g. "expected one argument": say what it takes
        elif message == "the following arguments are required: command":
            message = f"a command is required, one of: {', '.join(EXAMPLES)} (bounding COMMAND --help for each)"
        print(f"bounding: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _range(name: str) -> str:
    """The valid range of a model parameter, from parameters.DOMAIN."""
    from bounding.parameters import domain_text

    return domain_text(name)


VALID = {}
"""The valid range of every numeric flag, as its help states it (for argparse's own refusals)."""


INFINITIES = {"inf", "+inf", "-inf", "infinity", "+infinity", "-infinity"}


def _number(flag: str, valid: str):
    """argparse type: a float, or a refusal naming the flag as typed and its valid range. A number too large
    for a float is refused as what it is (not as inf); a long value is echoed shortened."""
    VALID[flag] = f"a number in {valid}"

    def parse(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} must be a number in {valid}, got {_shown(text)}") from None
        if value in (float("inf"), float("-inf")) and text.strip().lower() not in INFINITIES:
            digits = sum(c.isdigit() for c in text)
            raise argparse.ArgumentTypeError(f"{flag} must be a number in {valid}, got a {digits}-digit number "
                                             "beyond the floating-point range")
        return value
    return parse


def _integer(flag: str, lo: int, hi: int):
    """argparse type: an integer in [lo, hi], or a refusal naming the flag and the range."""
    VALID[flag] = f"an integer in [{lo}, {hi}]"
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            v = None
        if v is None or not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{flag} must be an integer in [{lo}, {hi}], got {_shown(text)}")
        return v
    return parse


def _num(p, flag, valid, help, **kw):
    dest = kw.pop("dest", flag.lstrip("-").replace("-", "_"))
    default = kw.get("default")
    text = f"{help}; in {valid}" + (f"; default {default}" if default is not None else "")
    p.add_argument(flag, type=_number(flag, valid), dest=dest, metavar=dest.upper(), help=text, **kw)


N_MAX = 20
"""The largest n: beyond it the flow's steps (8 n per flight, doubled on refinement) make a solve take
minutes, and at n = 40 it no longer converges."""
MAX_POINTS = {"family": 10_000, "gait-family": 1_000}
KT = "the torsional spring k_t [N m/rad]"


def _add_params(p, leg=False, leg_span=False):
    g = p.add_argument_group("model parameters (default: the paper's, Sec. II-A)")
    from generated.parameters import DEFAULTS

    for name, what in (("m", "mass of each body"), ("J", "inertia of each body about its COM"),
                       ("L", "distance from each body's COM to its hip (L < l)"), ("l", "leg length"),
                       ("g", "gravity")):
        valid = _range(name) + (" and < l" if name == "L" else "")
        text = f"{what}; in {valid}; default {DEFAULTS[name]:g}"
        g.add_argument(f"--{name}", type=_number(f"--{name}", valid), default=None,
                       metavar=name.upper() if name != "l" else "LEG", help=text)
    if leg:
        g.add_argument("--k-leg", type=(_span_or_number if leg_span else _number)("--k-leg", _range("k_leg")),
                       default=None, dest="k_leg", metavar="K_LEG",
                       help=f"leg spring stiffness; in {_range('k_leg')}; default {DEFAULTS['k_leg']:g}"
                            + ("; with --over kt,k_leg: the box A:B" if leg_span else ""))
        g.add_argument("--D", type=_number("--D", _range("D")), default=None, dest="D", metavar="D",
                       help=f"hip offset: distance from each body's COM to its hip along the body, the joint staying "
                            f"at L (a common robot layout has D < L); in {_range('D')}; default L (the paper's "
                            "layout, today's answers)")
        a = p.add_argument_group("fore/hind asymmetry (1 hind, 2 fore; default: the symmetric value above)")
        for name, what in (("m", "mass of the {} body"), ("J", "inertia of the {} body about its COM"),
                           ("L", "distance from the {} body's COM to the joint (and to its hip, unless --D)"),
                           ("l", "{} leg length"), ("k_leg", "{} leg spring stiffness")):
            for side, which in (("1", "hind"), ("2", "fore")):
                flag = f"--{name.replace('_', '-')}{side}"
                valid = _range(name) + (f" and < l{side}" if name == "L" else "")
                a.add_argument(flag, type=_number(flag, valid), default=None, dest=name + side,
                               metavar=(name.upper() if name != "l" else "LEG") + side,
                               help=f"{what.format(which)}; in {valid}; default --{name.replace('_', '-')}")
        for side, which in (("1", "hind"), ("2", "fore")):
            a.add_argument(f"--D{side}", type=_number(f"--D{side}", _range("D")), default=None, dest=f"D{side}",
                           metavar=f"D{side}", help=f"distance from the {which} body's COM to its hip; in "
                                                    f"{_range('D')}; default --D")
    p.add_argument("--json", action="store_true", help="print JSON (the public contract) instead of a table")


def _kt_grid(p, points):
    _num(p, "--kt-min", _range("k_t"), "least k_t of the grid [N m/rad]", required=True)
    _num(p, "--kt-max", _range("k_t") + " and > --kt-min", "largest k_t of the grid [N m/rad]", required=True)
    p.add_argument("--points", type=_integer("--points", 2, MAX_POINTS[p.prog.split()[-1]]), default=points,
                   metavar="POINTS", help=f"k_t grid points, log-spaced (geometric) from --kt-min to --kt-max; "
                                          f"in [2, {MAX_POINTS[p.prog.split()[-1]]}]; default {points}")
    p.add_argument("--partial", action="store_true",
                   help="exit 0 when some members were found (default: exit 3 unless every grid point has one)")
    p.add_argument("--csv", metavar="PATH",
                   help="also write the members as CSV: one row each, the JSON's scalar fields as columns (the "
                        "table of .to_dataframe(), whose df.attrs hold the units)")


def _numbers(flag: str, names: str, count: int | None):
    """argparse type: comma-separated finite numbers (count of them, if given), or a refusal naming the flag."""
    VALID[flag] = f"{count or 'several'} comma-separated numbers {names}"

    def parse(text):
        try:
            values = [float(v) for v in text.split(",")]
        except ValueError:
            values = None
        if values is None or (count is not None and len(values) != count) or not all(
                v == v and abs(v) != float("inf") for v in values):
            raise argparse.ArgumentTypeError(f"{flag} must be {VALID[flag]} (finite), got {_shown(text)}")
        return values
    return parse


def _span(flag: str, valid: str):
    """argparse type: a range A:B of finite numbers with A < B, or a refusal naming the flag."""
    VALID[flag] = f"a range A:B with A < B, in {valid}"

    def parse(text):
        parts = text.split(":")
        try:
            lo, hi = (float(v) for v in parts) if len(parts) == 2 else (None, None)
        except ValueError:
            lo = hi = None
        if lo is None or not (lo == lo and hi == hi and abs(lo) != float("inf") and abs(hi) != float("inf")
                              and lo < hi):
            raise argparse.ArgumentTypeError(f"{flag} must be {VALID[flag]}, got {_shown(text)}")
        return lo, hi
    return parse


def _span_or_number(flag: str, valid: str):
    """argparse type: a range A:B (as _span) or one finite number, or a refusal naming the flag."""
    span, number = _span(flag, valid), _number(flag, valid)
    VALID[flag] = f"a range A:B with A < B, or one number, in {valid}"

    def parse(text):
        return span(text) if ":" in text else number(text)
    return parse


def _shown(text: str) -> str:
    """A value as typed, shortened where it is long."""
    return repr(text) if len(text) <= 60 else f"{text[:40]!r}... ({len(text)} characters)"


def _gait_args(p, required=True):
    _num(p, "--E0", "(E0_floor(k_t), inf) J, E0_floor = min over theta1 of 2 m g (l + L sin theta1) + 2 k_t theta1^2 "
         "(2 m g l for --model rigid)", "E_0 = 2 m g y_c(0) + 2 k_t theta1(0)^2 at the apex [J]", required=required)
    _num(p, "--xdot", "(-inf, inf) m/s, finite", "forward speed xdot_c(0) at the apex [m/s]", required=required)
    _num(p, "--thetadot", "(-inf, inf) rad/s, finite", "pitch rate thetadot1(0) at the apex [rad/s]",
         required=required)
    p.add_argument("--model", choices=("flexible", "rigid"), default="flexible",
                   help="flexible: the spine joint with k_t; rigid: the joint locked (Sec. IV-C); default flexible")


def _orbit_args(p):
    """An orbit's flags (bounding orbit, animate orbit): k_t, n, one anchor, the impact map."""
    _num(p, "--kt", _range("k_t"), KT, required=True)
    _n(p)
    anchor = p.add_mutually_exclusive_group(required=True)
    _num(anchor, "--phi", "[1e-06, pi - 1e-06] rad", "anchor: phase at take-off, read as in (9b) [rad]")
    _num(anchor, "--energy", "(E_floor(k_t), inf) J, E_floor the model at rest on its feet (below 2 m g l)",
         "anchor: flight energy [J]")
    _num(anchor, "--apex-height", "(l, h_max(k_t, n)) m, h_max the highest apex (17) reaches",
         "anchor: COM height at the apex [m]", dest="apex_height")
    _num(anchor, "--period", "(2 (n-1) pi, 2 n pi) / omega s, omega = sqrt(2 k_t / J)", "anchor: period [s]")
    _impact(p)


def _n(p):
    p.add_argument("--n", type=_integer("--n", 1, N_MAX), default=1, metavar="N",
                   help=f"body-spring oscillations per cycle (13); in [1, {N_MAX}]; default 1")


def _impact(p):
    p.add_argument("--impact", choices=("paper", "lagrangian"), default="paper",
                   help="impact map: paper = (3) from (34)-(35); lagrangian = the constrained-Lagrangian one; "
                        "default paper")



def _sub(sub, name, help):
    return sub.add_parser(name, help=help, description=DESCRIPTIONS[name], epilog=f"example: {EXAMPLES[name]}")


def build(description: str) -> argparse.ArgumentParser:
    """The parser of `bounding` and every command."""
    from bounding import __version__

    ap = _Parser(prog="bounding", description=description)
    ap.add_argument("--version", action="version", version=f"bounding {__version__}")
    ap.add_argument("--debug", action="store_true", help="show the traceback of an unexpected error")
    ap.add_argument("--max-seconds", type=_number("--max-seconds", "(0, 86400] s"), default=3600.0,
                    dest="max_seconds", metavar="S",
                    help="time budget of the command: past it, stop with exit 3; in (0, 86400] s; default 3600")
    ap.add_argument("--max-iterations", type=_integer("--max-iterations", 1, 1000), default=None,
                    dest="max_iterations", metavar="N",
                    help="cap on every Newton solve's iterations (a solve that reaches it ends not converged, with "
                         "its residual: exit 3); in [1, 1000]; default each solver's own (40 for orbits)")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = _sub(sub, "approx", "the approximate periodic solution (17) for (k_t, n, phi)")
    _num(p, "--kt", _range("k_t"), KT, required=True)
    _n(p)
    _num(p, "--phi", "[1e-06, pi - 1e-06] rad", "phase of the body oscillation at take-off (9b) [rad]", required=True)
    _add_params(p)

    p = _sub(sub, "orbit", "a periodic orbit of the nonlinear model (1)-(3)")
    _orbit_args(p)
    p.add_argument("--sensitivities", action="store_true", help="add d(output)/d(parameter) at the fixed anchor")
    _add_params(p)

    p = _sub(sub, "thresholds", "phi_E (22) and phi_Gamma (25)")
    _add_params(p)

    p = _sub(sub, "family", "nonlinear orbits along k_t at fixed energy (Fig. 4)")
    _n(p)
    _num(p, "--energy", "(E_floor(--kt-min), inf) J", "flight energy of every member [J]", required=True)
    _kt_grid(p, 50)
    _impact(p)
    p.add_argument("--special-points", action="store_true", dest="special_points",
                   help='print {"members": [...], "special_points": [...]}: folds, Floquet crossings, grazing and '
                        "branch ends, located on the traced curve")
    _add_params(p)

    p = _sub(sub, "gait", "a periodic gait of the bounding gait model (Sec. IV-C)")
    _num(p, "--kt", _range("k_t"), KT + " (required for --model flexible; the rigid body has no spine spring)")
    _gait_args(p, required=False)
    s = p.add_argument_group("which gait (default: the paper's branch, Sec. IV-C)")
    s.add_argument("--all", action="store_true",
                   help="every periodic gait the multi-start search finds at this point, as a JSON list sorted by "
                        "period (bounding.gait.multistart)")
    s.add_argument("--max-gaits", type=_integer("--max-gaits", 1, 100), default=10, dest="max_gaits",
                   metavar="N", help="with --all: at most N gaits; in [1, 100]; default 10")
    s.add_argument("--guess", type=_numbers("--guess", "THETA1,GAMMA1,GAMMA2", 3), metavar="THETA1,GAMMA1,GAMMA2",
                   help="refine your own fixed point from its apex pitch theta1(0) and touchdown angles [rad], as "
                        "the JSON reports them, at the given --E0, --xdot, --thetadot")
    s.add_argument("--apex-state", type=_numbers("--apex-state", "X,Y,TH1,TH2,XD,YD,TH1D,TH2D", None),
                   dest="apex_state", metavar="X,Y,TH1,TH2,XD,YD,TH1D,TH2D",
                   help="refine a full apex state from your own code, in the order of apex_state_keys (6 numbers "
                        "for --model rigid), with --touchdown-angles; E0, xdot and thetadot are taken from it")
    s.add_argument("--touchdown-angles", type=_numbers("--touchdown-angles", "G1,G2", 2), dest="touchdown_angles",
                   metavar="G1,G2", help="with --apex-state: the touchdown angles gamma1, gamma2 [rad]")
    _add_params(p, leg=True)

    p = _sub(sub, "gait-family", "periodic gaits along a k_t grid (Fig. 7)")
    _kt_grid(p, 10)
    p.add_argument("--special-points", action="store_true", dest="special_points",
                   help='print {"members": [...], "special_points": [...]}: folds, grazing touchdowns or '
                        "liftoffs and branch ends located on the traced curve, Floquet crossings between members")
    p.add_argument("--switch", action="store_true",
                   help='also "switched": the period-2 gaits born at each Floquet -1 crossing (two strides, at the '
                        "crossing's touchdown angles), traced over the k_t range, and at each +1 crossing (kind "
                        "branch) whether another branch of gaits passes at its touchdown angles (at a gait whose events "
                        "are simultaneous, the hop, the branch that parts them, traced), with the evidence; "
                        "implies --special-points' JSON")
    _gait_args(p)
    _add_params(p, leg=True)

    p = _sub(sub, "atlas", "a design atlas over a grid of axes, on Dask, stored as Zarr (resumable)")
    p.add_argument("--model", choices=("flexible", "gait"), required=True,
                   help="flexible: the flexible body model's orbits (Fig. 4's families); gait: the bounding gait "
                        "model's gaits (Fig. 7's), each with the rigid body's for comparison")
    axis = "A:B:K (K points from A to B) or one value"
    p.add_argument("--kt", required=True, metavar="A:B:K",
                   help=f"k_t axis [N m/rad]: {axis}, log-spaced (geometric); K >= 2; in {_range('k_t')}")
    p.add_argument("--n", type=_integer("--n", 1, N_MAX), default=1, metavar="N",
                   help=f"flexible: body-spring oscillations per cycle (13); in [1, {N_MAX}]; default 1")
    _impact(p)
    p.add_argument("--energy", metavar="A:B:K", help=f"flexible: energy axis [J], {axis}, linear; above the floor")
    p.add_argument("--phi", metavar="A:B:K", help=f"flexible: phi axis [rad] instead of --energy, {axis}, linear")
    p.add_argument("--E0", metavar="A:B:K", help=f"gait: E0 axis [J], {axis}, linear; above E0_floor(k_t) (see gait)")
    p.add_argument("--xdot", metavar="A:B:K", help=f"gait: forward speed axis [m/s], {axis}, linear")
    p.add_argument("--thetadot-ratio", dest="thetadot_ratio", metavar="A:B:K",
                   help=f"gait: thetadot1(0) / xdot_c(0) axis [rad/m], {axis}, linear (Fig. 7: -0.4)")
    p.add_argument("--thetadot", metavar="A:B:K", help=f"gait: thetadot1(0) axis [rad/s] instead of the ratio, {axis}")
    g = p.add_argument_group("model parameters as axes or fixed values (default: the paper's)")
    for name in ("m", "J", "L", "l", "g", "k_leg"):
        flag = "--k-leg" if name == "k_leg" else f"--{name}"
        g.add_argument(flag, dest=name, metavar="A:B:K", help=f"{name}: {axis}, linear; in {_range(name)}")
    from bounding.parameters import PAIRED

    for name in PAIRED:
        for side, which in (("1", "hind"), ("2", "fore")):
            g.add_argument(f"--{name.replace('_', '-')}{side}", dest=name + side, metavar="A:B:K",
                           help=f"gait: {which} {name}: {axis}, linear; in {_range(name)}; default --{name}")
    p.add_argument("--store", required=True, help="the Zarr store (a folder; made if missing, completed if partial)")
    p.add_argument("--workers", type=_integer("--workers", 1, 256), default=None, metavar="W",
                   help="worker processes of the embedded Dask LocalCluster; in [1, 256]; default one per core")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="tcp://host:port of a running dask.distributed scheduler instead (its workers need only the "
                        "installed package), or 'synchronous' (this process, Dask's synchronous scheduler)")
    p.add_argument("--json", action="store_true",
                   help="print {store, points, computed, skipped, failed, seconds} as JSON")

    design_flags.add(sub, sys.modules[__name__])  # optimize, plot, animate, curves (bounding.cli.design)

    p = _sub(sub, "atlas-plot", "heat maps of an atlas store over its two last axes")
    p.add_argument("path", help="the atlas store (bounding atlas --store)")
    p.add_argument("--out", default="figures", help="folder for the PNG files (made if missing); default figures")

    p = _sub(sub, "export-c", "the derived functions of a model as C sources and a header, for controllers")
    p.add_argument("--model", choices=("flexible", "rigid", "gait", "gait-rigid", "gait-asymmetric",
                                       "gait-rigid-asymmetric"), required=True,
                   help="flexible / rigid: Fig. 1(b) and Sec. IV-B; gait / gait-rigid: Fig. 1(a) with the joint "
                        "free / locked")
    p.add_argument("--out", required=True, help="folder for bounding_<model>.c, .h and README.md (made if missing)")
    p.add_argument("--controller", metavar="GAITJSON", default=None,
                   help="the JSON of `bounding control --json` (a file): adds its law, controller_step(apex_state) "
                        "-> touchdown_angles, and controller_nominal() to the export (--model gait or gait-rigid)")

    p = _sub(sub, "figures", "Figs. 2-8, A1, B1, B2 and C1 as PNG with the CSV behind each")
    p.add_argument("--out", default="figures", help="folder for the PNG and CSV files (made if missing); "
                                                    "default figures")
    p.add_argument("--quick", action="store_true", help="coarse grids, Floquet crossings of the gait families not "
                                                        "located (the test suite's preview)")
    p.add_argument("--only", nargs="+", choices=[str(k) for k in range(2, 9)] + ["A1", "B1", "B2", "C1"], default=None,
                   metavar="K", help="draw only these of Figs. 2-7, 8 (fore/hind asymmetry), A1 (the atlas), B1 "
                                     "(where the gaits exist and are stable), B2 (period doubling), C1 (the "
                                     "controller) (default: all)")
    _add_params(p)
    return ap


_NEGATIVE = re.compile(r"^-(inf(inity)?|nan|\d|\.\d)", re.IGNORECASE)


def join_negative_values(argv: list[str]) -> list[str]:
    """`--kt -inf` as `--kt=-inf`: argparse would read a value such as -inf or -1e5 as an unknown flag."""
    out, i = [], 0
    while i < len(argv):
        tok = argv[i]
        if tok.startswith("--") and "=" not in tok and i + 1 < len(argv) and _NEGATIVE.match(argv[i + 1]):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
        else:
            out.append(tok)
            i += 1
    return out
