"""A periodic gait of the bounding model, with the evidence that it is one (bounding.results)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bounding.gait.model import EVENTS, STATE_KEYS
from bounding.gait.model import model as model_of
from bounding.parameters import Parameters
from bounding.results import Status, Verdict, discipline, finite_or_none

PHASES = {(0, 0): "flight", (1, 0): "hind stance", (0, 1): "fore stance", (1, 1): "double stance"}


@dataclass
class Gait(Verdict):
    """A gait at (k_t, E0, xdot_c(0), thetadot1(0)). w = [theta1(0), gamma1, gamma2, tau_1..tau_K] over
    the segment list `segments`; measured fields stay None unless the gait was found."""

    kt: float
    E0: float
    xdot: float
    thetadot: float
    model: str
    params: Parameters
    w: np.ndarray | None
    segments: tuple
    residual: float
    iterations: int
    converged: bool
    status: Status = Status.NOT_CONVERGED
    message: str = ""
    steps: int = 16  # integration steps per phase (segments.STEPS)
    period: float | None = None
    jump_height: float | None = None
    apex: dict | None = None
    duty_factors: list | None = None
    peak_grf: list | None = None  # per leg (hind, fore): the located maximum of |F_i|
    peak_grf_vertical: list | None = None  # per leg: the located maximum of the vertical component F_iy
    impulse: dict = field(default_factory=dict)
    energy_b: float | None = None
    admissible: bool = False  # the event-located simulation reproduces it and no violation is listed
    violations: list = field(default_factory=list)
    flags: list = field(default_factory=list)
    checks: dict = field(default_factory=dict)
    floquet: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    stability: str = "unknown"
    floquet_nontrivial: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))  # without energy's 1
    simulation: object = None
    peaks: list = field(default_factory=list)  # (peak, segment k, fraction of segment k) per leg
    vertical_peaks: list = field(default_factory=list)  # the same of the vertical component F_iy's peaks
    asymmetric: bool = False  # solved in the fore/hind asymmetric model (w ends with theta2(0), thetadot2(0))

    @classmethod
    def not_found(cls, kt, E0, xdot, thetadot, model, params, message, residual=math.inf,
                  status=Status.NO_START) -> "Gait":
        """A request without a periodic gait: no numbers, the status and the reason."""
        return cls(kt, E0, xdot, thetadot, model, params, None, (), residual, 0, False, status, message,
                   asymmetric=not params.symmetric)

    @property
    def dynamics(self):
        """The GaitModel this gait was solved in (symmetric or fore/hind asymmetric)."""
        return model_of(self.model, self.asymmetric)

    @property
    def p(self) -> np.ndarray:
        """The parameter vector of `dynamics` at this gait's k_t."""
        return self.dynamics.vector(self.params, self.kt)

    @property
    def durations(self) -> np.ndarray:
        return np.asarray(self.w[3:3 + len(self.segments)], float)

    @property
    def phases(self) -> list:
        return [seg.mode for seg in self.segments]

    @property
    def ends(self) -> list:
        return [seg.guards for seg in self.segments]

    @property
    def strides(self) -> int:
        """Apex-to-apex strides in one period: 1, or 2 for a period-doubled gait (its segments pass the apex
        between its two strides; bounding.gait.switch)."""
        return max(1, sum(4 in seg.guards for seg in self.segments))

    @property
    def swing_foot_below_ground(self) -> bool:
        return "swing_foot_below_ground_after_liftoff" in self.flags

    @property
    def touchdown_angles(self):
        return None if self.w is None else [float(self.w[1]), float(self.w[2])]

    def trajectory(self, samples: int = 200):
        """One cycle from the apex as a pandas DataFrame: t, the states (STATE_KEYS), each leg's GRF (x, y) and
        the phase (flight, hind stance, fore stance, double stance), from the event-located simulation with
        `samples` steps a cycle (the events' own samples included); units in df.attrs["units"]."""
        import pandas as pd

        if not self.found:
            raise ValueError(f"no trajectory of a gait that was not found ({self.message})")
        sim = self.simulated(self.period / samples)
        keys = STATE_KEYS[self.model]
        df = pd.DataFrame(sim.X[:, :len(keys)], columns=list(keys))
        df.insert(0, "t", sim.t)
        for k, name in enumerate(("grf_hind_x", "grf_hind_y", "grf_fore_x", "grf_fore_y")):
            df[name] = sim.grf[:, k]
        df["phase"] = [PHASES[(int(a), int(b))] for a, b in sim.stance]
        from bounding.units import unit

        df.attrs["units"] = {c: ("s" if c == "t" else "N" if c.startswith("grf") else unit(c)) for c in df.columns}
        df.attrs["events"] = [(float(t), name) for t, name in sim.events]
        return df

    def plot(self, path, samples: int = 400):
        """This gait's own picture over one cycle as a PNG at path, its trajectory as CSV beside it (bd.plot_gait,
        `bounding plot gait`): y_c, the pitches and the bend with the phases shaded, both legs' GRF with the
        located peaks, the stick figure at the events. The path written."""
        import bounding  # the drawing lives in the figures' layer; the package names it (bounding.api)

        return bounding.plot_gait(self, path, samples)

    def animate(self, path, strides: int = 3, fps: int = 30, speed: float = 0.25) -> dict:
        """This gait as an animation at path: a GIF by Pillow, or MP4 where ffmpeg is present (bd.animate_gait,
        `bounding animate gait`): {path, frames, size, writer, data}."""
        import bounding

        return bounding.animate_gait(self, path, strides=strides, fps=fps, speed=speed)

    def apex_state(self) -> np.ndarray:
        """The apex state of the gait (under (31) in the symmetric model), x = [q, qdot]."""
        return np.array(self.dynamics.apex_of(self.w, len(self.segments), [self.E0, self.xdot, self.thetadot],
                                              self.p)).ravel()

    def simulated(self, h=None):
        """One cycle from the apex by the event-located simulation (its Simulation), sampled every h (default
        T/400)."""
        from bounding.gait.simulate import simulate

        return simulate(self.apex_state(), self.w[1:3], self.kt, self.params, self.model, t_max=3 * self.period,
                        h=h or self.period / 400, asymmetric=self.asymmetric)

    @property
    def largest_floquet_modulus(self) -> float | None:
        return float(np.max(np.abs(self.floquet_nontrivial))) if self.found and self.floquet_nontrivial.size else None

    def as_dict(self) -> dict:
        """The JSON form of `bounding gait --json` (measured fields null when the gait was not found)."""
        found = self.found
        m = (lambda v: v) if found else (lambda v: None)  # noqa: E731
        return {
            "period": m(self.period), "jump_height": m(self.jump_height), "touchdown_angles": m(self.touchdown_angles),
            "apex": m(self.apex), "phase_sequence": m([EVENTS[e] for g in self.ends for e in g]),
            "duty_factors": m(self.duty_factors), "peak_grf": m(self.peak_grf),
            "peak_grf_vertical": m(self.peak_grf_vertical),
            "impulse": m(self.impulse), "energy_b": m(self.energy_b),
            "converged": self.converged, "admissible": self.admissible,
            "swing_foot_below_ground": m(self.swing_foot_below_ground),
            "floquet": m([[float(v.real), float(v.imag)] for v in self.floquet]),
            "largest_floquet_modulus": self.largest_floquet_modulus, "stability": m(self.stability),
            "kt": self.kt, "E0": self.E0, "xdot": self.xdot, "thetadot": self.thetadot, "model": self.model,
            "checks": _finite(self.checks), "joint_oscillations": self.checks.get("joint_oscillations"),
            "apex_state": [float(v) for v in self.apex_state()] if found else None,
            "apex_state_keys": list(STATE_KEYS[self.model]),
            "parameters": self.params.gait_dict(self.kt), "asymmetric": self.asymmetric,
            "strides": self.strides, "steps_per_phase": self.steps,
            "floquet_steps_per_phase": self.steps if found else None,
            **discipline(self),
        }


def _finite(obj):
    """obj with every non-finite float as None (JSON has no NaN or infinity)."""
    if isinstance(obj, float):
        return finite_or_none(obj)
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj
