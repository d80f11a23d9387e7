"""The flags of the design commands (bounding.cli.design): optimize, plot gait, animate gait / orbit, curves. Added by
bounding.cli.parser (and control), whose flag types and helpers they use (h: that module, handed over, not imported)."""


def add(sub, h):
    """Add the design commands to the subparsers `sub`; h: bounding.cli.parser."""
    p = h._sub(sub, "optimize", "the k_t and k_leg that minimise a gait's peak GRF or impulse (exact gradients)")
    p.add_argument("--model", choices=("gait", "rigid"), default="gait",
                   help="gait: the bounding gait model with its spine joint (Sec. IV-C); rigid: the joint locked (vary "
                        "k_leg only); default gait")
    p.add_argument("--objective", choices=("peak_grf", "peak_grf_vertical", "impulse", "max_floquet"),
                   default="peak_grf", help="peak_grf: the larger leg's located peak |GRF|; peak_grf_vertical: of its "
                   "vertical component; impulse: the total vertical impulse; max_floquet: the largest modulus of the "
                   "Floquet multipliers (touchdown angles fixed); default peak_grf")
    p.add_argument("--constraint", default=None, metavar="max_floquet<=X",
                   help="keep the largest Floquet modulus at most X, X in (0, inf) (the passive gaits are unstable: "
                        "X >= 1)")
    p.add_argument("--vary", default="kt", help="the design variables, comma-separated: kt, k_leg, E0 (with --bounds "
                   "E0=LO:HI; --E0 is then where the search starts), and the fore/hind values m1, m2, J1, J2, L1, L2, "
                   "l1, l2, k_leg1, k_leg2, D1, D2 (the asymmetric model; each with --bounds NAME=LO:HI, its start "
                   "its flag's value, e.g. --m2, where inside them; not with E0); default kt")
    p.add_argument("--bounds", default="", metavar="NAME=LO:HI,...",
                   help="bounds of the variables, e.g. kt=50:1000,k_leg=4000:16000; default kt=50:1000 and k_leg "
                        "from half to twice --k-leg")
    h._num(p, "--E0", "(E0_floor(k_t), inf) J", "E_0 at the apex [J] (see gait)", required=True)
    h._num(p, "--xdot", "(-inf, inf) m/s, finite", "forward speed xdot_c(0) at the apex [m/s]", required=True)
    h._num(p, "--thetadot", "(-inf, inf) rad/s, finite", "pitch rate thetadot1(0) at the apex [rad/s] (or "
           "--thetadot-ratio)")
    h._num(p, "--thetadot-ratio", "(-inf, inf) rad/m, finite", "thetadot1(0) / xdot_c(0) [rad/m], instead of --thetadot")
    p.add_argument("--starts", type=h._integer("--starts", 1, 20), default=3, metavar="N",
                   help="local searches, from the scan's local minima along the branch, the least first; in [1, 20]; "
                        "default 3")
    p.add_argument("--scan-points", type=h._integer("--scan-points", 3, 200), default=12, dest="scan_points",
                   metavar="N", help="k_t points of the scan along the branch; in [3, 200]; default 12")
    h._add_params(p, leg=True)

    p = h._sub(sub, "control", "a stride-to-stride controller (discrete LQR on the touchdown angles) of a gait")
    h._num(p, "--kt", h._range("k_t"), h.KT + " (required for --model flexible)")
    h._gait_args(p)
    p.add_argument("--Q", type=h._numbers("--Q", "(the state weights on the energy level, diagonal)", None),
                   default=None, help="diagonal of Q, one weight per direction of the energy level (5 for the "
                                      "flexible body, 3 for the rigid); default ones")
    p.add_argument("--R", type=h._numbers("--R", "(the two angles' weights, diagonal)", 2), default=None,
                   help="diagonal of R, two weights [rad^-2]; default 0.01,0.01")
    h._add_params(p, leg=True)

    for name, q in _subjects(sub, h, "plot", "a gait's or an orbit's own picture over one cycle (PNG, with its "
                                            "trajectory as CSV)", "picture"):
        q.add_argument("--out", default=f"{name}.png", help=f"the PNG (its folder made if missing); default {name}.png")
        q.add_argument("--samples", type=h._integer("--samples", 20, 100000), default=400, metavar="N",
                       help="samples a cycle; in [20, 100000]; default 400")
        h._add_params(q, leg=(name == "gait"))

    for name, q in _subjects(sub, h, "animate", "a gait or an orbit as an animation (GIF by Pillow; MP4 where "
                                               "ffmpeg is present)", "animation"):
        shown = "strides" if name == "gait" else "periods"
        q.add_argument("--out", default=f"{name}.gif", help=f"the .gif (or .mp4) file (its folder made if missing); "
                                                           f"default {name}.gif")
        q.add_argument(f"--{shown}", type=h._integer(f"--{shown}", 1, 20), default=3, metavar="N", dest="strides",
                       help=f"{shown} shown; in [1, 20]")
        q.add_argument("--fps", type=h._integer("--fps", 1, 60), default=30, metavar="F",
                       help="frames a second; in [1, 60]")
        h._num(q, "--speed", "[0.01, 10]", "playback speed against real time", default=0.25)
        h._add_params(q, leg=(name == "gait"))

    p = h._sub(sub, "curves", "curves of special points over (k_t, E0), (k_t, xdot) or (k_t, k_leg): folds, ends, "
                              "grazing, +-1 (the gait models' seed families and curves over every core)")
    p.add_argument("--model", choices=("flexible", "gait", "rigid"), required=True,
                   help="flexible: the flexible body's k_t families at fixed energy (Fig. 4); gait / rigid: the "
                        "bounding gait model's k_t branches (Fig. 7), flexible or rigid body")
    p.add_argument("--over", choices=("kt,E0", "kt,energy", "kt,xdot", "kt,k_leg"), default="kt,E0",
                   help="k_t and the energy (E0 and energy: one axis), or (gait models) k_t and xdot_c(0), or k_t and "
                        "the leg stiffness (the design plane, the box given by --k-leg A:B)")
    p.add_argument("--kt", type=h._span("--kt", h._range("k_t")), required=True, metavar="A:B",
                   help=f"the box in k_t [N m/rad]; in {h._range('k_t')}")
    p.add_argument("--E0", "--energy", type=h._span_or_number("--E0", "(E_floor, inf) J"), required=True, dest="E0",
                   metavar="A:B", help="the box in the energy [J] (--over kt,xdot: one value), above E_floor(k_t)")
    p.add_argument("--xdot", type=h._span_or_number("--xdot", "(-inf, inf) m/s"), default=None, metavar="V",
                   help="gait models: xdot_c(0) at the apex [m/s] (--over kt,xdot: the box A:B)")
    h._num(p, "--thetadot", "(-inf, inf) rad/s, finite", "gait models, --over kt,E0: thetadot1(0) at the apex [rad/s]")
    h._num(p, "--thetadot-ratio", "(-inf, inf) rad/m, finite", "gait models: thetadot1(0) / xdot_c(0) [rad/m] "
         "(instead of --thetadot; the one used along --over kt,xdot)")
    h._n(p)
    p.add_argument("--kinds", default=None,
                   help="comma-separated kinds: flexible among fold, floquet_+1, floquet_-1, grazing; gait models "
                        "among fold, branch_end, grazing, floquet_+1, floquet_-1; default all of the model's")
    p.add_argument("--seeds", type=h._integer("--seeds", 1, 20), default=3, metavar="K",
                   help="values of the second parameter (evenly inside the box) whose k_t families seed the "
                        "curves; in [1, 20]; default 3")
    h._impact(p)
    h._add_params(p, leg=True, leg_span=True)


def _subjects(sub, h, command, summary, what):
    """`command gait` and `command orbit`: each a subcommand with bounding gait's or bounding orbit's flags;
    [(subject, its parser)] for the command's own flags."""
    p = h._sub(sub, command, summary)
    kinds = p.add_subparsers(dest="subject", required=True, metavar="{gait,orbit}",
                             help="gait: bounding gait's flags; orbit: bounding orbit's flags")
    g = kinds.add_parser("gait", help="a gait of the bounding gait model (bounding gait's flags)",
                         description=f"The {what} of a gait of the bounding gait model (Sec. IV-C).")
    h._num(g, "--kt", h._range("k_t"), h.KT + " (required for --model flexible)")
    h._gait_args(g)
    o = kinds.add_parser("orbit", help="a periodic orbit of the flexible body model (bounding orbit's flags)",
                         description=f"The {what} of a periodic orbit of the flexible body model (Fig. 1(b)).")
    h._orbit_args(o)
    return [("gait", g), ("orbit", o)]
