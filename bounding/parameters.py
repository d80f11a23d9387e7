"""Physical parameters and input validation.

The parameter vector of every generated function is ``(k_t, m, J, L, l, k_leg, g)``
(``generated.parameters.NAMES``, indexed by ``INDEX``); the paper's values (Sec. II-A) are the defaults.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from generated.parameters import DEFAULTS, GAIT_NAMES, NAMES

INDEX = {name: i for i, name in enumerate(NAMES)}
"""Position of each parameter in the vector p of every generated function."""
GAIT_INDEX = {name: i for i, name in enumerate(GAIT_NAMES)}
"""Position of each parameter in the vector p of the asymmetric gait models (hind 1, fore 2)."""
PAIRED = ("m", "J", "L", "l", "k_leg")
"""The parameters the asymmetric gait model gives each body and leg its own value of (m -> m1, m2, ...)."""
SIDES = tuple(f"{n}{i}" for n in PAIRED for i in (1, 2))
"""Their hind (1) and fore (2) names: m1, m2, J1, ..."""

DOMAIN = {  # name: (lower bound, upper bound, unit); and L < l
    "k_t": (1e-3, 1e5, "N m/rad"), "m": (1e-3, 1e4, "kg"), "J": (1e-6, 1e3, "kg m^2"), "L": (1e-3, 10.0, "m"),
    "l": (1e-3, 10.0, "m"), "k_leg": (1.0, 1e7, "N/m"), "g": (1e-2, 100.0, "m/s^2"), "D": (0.0, 10.0, "m"),
}
"""The input domain of every model parameter: wide around the paper's values (lengths from 1 mm, masses
from 1 g), and narrow enough that the closed forms and the solvers stay well conditioned (outside it they
overflow or lose all digits: at L = 1e-9 m phi_E (22) moves within 1e-6 of pi, where (17) is singular; at
k_t = 1e-308 N m/rad the period (17c) overflows)."""


def domain_text(name: str) -> str:
    """The valid range of a parameter as text, e.g. '(0, 100000] N m/rad' or '[0.001, 10] m'."""
    lower, upper, unit = DOMAIN[name]
    return f"{'(0' if lower == 0 else f'[{lower:g}'}, {upper:g}] {unit}"


def require_parameter(name: str, value, label: str | None = None) -> float:
    """A parameter within its DOMAIN, or a ValueError naming it (as label: m1 for the hind mass), its
    range and unit."""
    lower, upper, _ = DOMAIN[name]
    label = label or name
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{label} must be a number in {domain_text(name)}, got {value!r}") from None
    if not (math.isfinite(v) and (0 < v if lower == 0 else lower <= v) and v <= upper):
        raise ValueError(f"{label} must be in {domain_text(name)}, got {value!r}")
    return v


def require_positive(name: str, value) -> float:
    """A finite number > 0, or a ValueError that names the parameter and the valid range."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number in (0, inf), got {value!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be in (0, inf), got {value!r}")
    return v


def require_finite(name: str, value, valid: str = "(-inf, inf)") -> float:
    """A finite number, or a ValueError that names the parameter and its valid range."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number in {valid}, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be a finite number in {valid}, got {value!r}")
    return v


def require_n(n) -> int:
    """n, the number of body-spring oscillations per cycle (13): a positive integer."""
    if isinstance(n, bool) or not (isinstance(n, (int, np.integer)) or (isinstance(n, float) and n.is_integer())):
        raise ValueError(f"n must be a positive integer (1, 2, ...), got {n!r}")
    if int(n) < 1:
        raise ValueError(f"n must be a positive integer (1, 2, ...), got {n!r}")
    return int(n)


PHI_MARGIN = 1e-6
"""phi is kept this far from the ends of (0, pi), where (17) is singular: nearer, its energy loses every
digit to cancellation (E < 0 at pi - 1e-12) or overflows (NaN at 1e-200)."""


def require_phi(phi) -> float:
    """phi, the phase of the body oscillation at take-off (9b): in [PHI_MARGIN, pi - PHI_MARGIN]."""
    valid = f"[{PHI_MARGIN:g}, pi - {PHI_MARGIN:g}] rad"
    v = require_finite("phi", phi, valid)
    if not PHI_MARGIN <= v <= math.pi - PHI_MARGIN:
        raise ValueError(f"phi must be in {valid}, got {phi!r}")
    return v


def require_kt_grid(kt_min, kt_max, points, least: int):
    """A k_t grid: lower <= kt_min < kt_max <= upper (DOMAIN) and an integer number of points >= least."""
    lower, upper, unit = DOMAIN["k_t"]
    kt_min, kt_max = (require_finite(name, v, f"[{lower:g}, {upper:g}] {unit}") for name, v in (("kt_min", kt_min),
                                                                                              ("kt_max", kt_max)))
    if not lower <= kt_min < upper:
        raise ValueError(f"kt_min must be in [{lower:g}, {upper:g}) {unit}, got {kt_min!r}")
    if not kt_min < kt_max <= upper:
        raise ValueError(f"kt_max must be in (kt_min, {upper:g}] = ({kt_min:g}, {upper:g}] {unit}, got {kt_max!r}")
    if isinstance(points, bool) or int(points) != points or points < least:
        raise ValueError(f"points must be an integer in [{least}, inf), got {points!r}")
    return kt_min, kt_max, int(points)


@dataclass(frozen=True)
class Parameters:
    """Every model parameter (Sec. II-A). k_t has no default (it is what the paper varies): give it here
    or to `vector`."""

    m: float = DEFAULTS["m"]
    J: float = DEFAULTS["J"]
    L: float = DEFAULTS["L"]
    l: float = DEFAULTS["l"]  # noqa: E741 (the paper's name)
    k_leg: float = DEFAULTS["k_leg"]
    g: float = DEFAULTS["g"]
    k_t: float | None = None
    # Fore/hind asymmetry (the gait model only): hind (1) and fore (2) values; None takes the symmetric one.
    m1: float | None = None
    m2: float | None = None
    J1: float | None = None
    J2: float | None = None
    L1: float | None = None
    L2: float | None = None
    l1: float | None = None
    l2: float | None = None
    k_leg1: float | None = None
    k_leg2: float | None = None
    # Hip offset (the gait model only): each hip D_i from its body's COM along the body; None: the paper's
    # layout, the hip at the body's far end (D_i = L_i; D, when given, for both sides).
    D: float | None = None
    D1: float | None = None
    D2: float | None = None

    def __post_init__(self):
        for name, value in asdict(self).items():
            if value is not None:
                object.__setattr__(self, name, require_parameter(name.rstrip("12"), value, name))
            elif name != "k_t" and not name.startswith("D"):
                object.__setattr__(self, name, getattr(self, name.rstrip("12")))
        for L, l, which in (("L", "l", "hips above the feet"), ("L1", "l1", "hind hip above its foot"),
                            ("L2", "l2", "fore hip above its foot")):
            if getattr(self, L) >= getattr(self, l):
                raise ValueError(f"{L} must be in (0, {l}) = (0, {getattr(self, l):g}) m (the {which}), got "
                                 f"{getattr(self, L)!r}")

    def vector(self, kt: float | None = None, *, domain: bool = True) -> np.ndarray:
        """The parameter vector p in the order of generated.parameters.NAMES (k_t: the argument, else the field).
        Only for equal fore and hind values: the symmetric models have one of each. domain=False: k_t need only
        be positive (a continuation's trial point may step past the input domain's edge)."""
        if not self.symmetric:
            what = (f"the fore and hind values of {', '.join(self._unequal())} differ" if self._unequal() else
                    f"the hips sit at D = ({self.hip_offset(1):g}, {self.hip_offset(2):g}) m, not at L")
            raise ValueError(f"{what}: only the bounding gait model has fore/hind asymmetry and hip offsets "
                             "(Parameters.gait_vector, bounding.gait.solve_gait)")
        return self._vector(NAMES, kt, domain)

    def gait_vector(self, kt: float | None = None, *, domain: bool = True) -> np.ndarray:
        """The parameter vector of the asymmetric gait models, in the order of generated.parameters.GAIT_NAMES."""
        return self._vector(GAIT_NAMES, kt, domain)

    def _vector(self, names, kt, domain=True) -> np.ndarray:
        kt = self.k_t if kt is None else kt
        kt = require_parameter("k_t", kt) if domain else require_positive("k_t", kt)
        return np.array([kt if name == "k_t" else self.hip_offset(int(name[1])) if name in ("D1", "D2")
                         else getattr(self, name) for name in names], dtype=float)

    def hip_offset(self, side: int) -> float:
        """D_side: the distance from body side's COM to its hip (1 hind, 2 fore): D1 / D2, else D, else L1 / L2."""
        own = getattr(self, f"D{side}")
        return own if own is not None else self.D if self.D is not None else getattr(self, f"L{side}")

    @property
    def papers_layout(self) -> bool:
        """Each hip at its body's far end, L_i from its COM (D_i = L_i), as in the paper's Fig. 1(a)."""
        return all(self.hip_offset(i) == getattr(self, f"L{i}") for i in (1, 2))

    def _unequal(self) -> list[str]:
        """The paired parameters whose hind, symmetric and fore values are not all equal."""
        return [n for n in PAIRED if not getattr(self, n + "1") == getattr(self, n) == getattr(self, n + "2")]

    def as_dict(self, kt: float | None = None) -> dict:
        """Every parameter by name, k_t included when known; the hind and fore values too where they differ."""
        if kt or self.k_t:
            sym = dict(zip(NAMES, self._vector(NAMES, kt).tolist()))
        else:
            sym = {k: v for k, v in asdict(self).items() if not k.endswith(("1", "2"))}
        if self.symmetric:
            return sym
        return sym | {n: (self.hip_offset(int(n[1])) if n in ("D1", "D2") else getattr(self, n))
                      for n in GAIT_NAMES if n not in sym}

    def gait_dict(self, kt: float | None = None) -> dict:
        """Every value the gait models use, by name: k_t, the hind and fore values, g (and m, J, ... when
        the two sides are equal)."""
        own = dict(zip(GAIT_NAMES, self.gait_vector(kt).tolist()))
        return (dict(zip(NAMES, self.vector(kt).tolist())) | own) if self.symmetric else own

    def replace(self, **changes) -> "Parameters":
        """A copy with these values; a symmetric value given here also replaces both sides' values that
        followed it (m -> m1 and m2 where those equalled m)."""
        now = asdict(self)
        for name in PAIRED:
            if changes.get(name) is not None:
                for side in (name + "1", name + "2"):
                    if now[side] == now[name] and changes.get(side) is None:
                        now[side] = None
        return Parameters(**(now | {k: v for k, v in changes.items() if v is not None}))

    @property
    def symmetric(self) -> bool:
        """Fore and hind equal in every paired value, each hip at L from its COM (the paper's model, which the
        symmetric generated models are): otherwise the gait is solved in the asymmetric model, whose p has
        each side's values and the hip offsets D1, D2."""
        return not self._unequal() and self.papers_layout

    def mean(self) -> "Parameters":
        """The symmetric model with each pair replaced by its mean: the start of the homotopy to asymmetry."""
        means = {n: (getattr(self, n + "1") + getattr(self, n + "2")) / 2 for n in PAIRED}
        return Parameters(**means, g=self.g, k_t=self.k_t)

    @property
    def ground_energy(self) -> float:
        """2 m g l (g (m1 l1 + m2 l2) with asymmetry): the energy of the model standing level on straight
        legs, the floor of every hop (the hips then stand at l, the COMs with them, wherever the hips sit)."""
        return self.g * (self.m1 * self.l1 + self.m2 * self.l2) if self._unequal() else 2 * self.m * self.g * self.l


PAPER = Parameters()
