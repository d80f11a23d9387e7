"""The bounding gait model of Fig. 1(a) (Sec. IV-C): hybrid simulation and periodic gaits.

One job per module: `model` (the derived model as a hybrid system), `simulate` (event-located
simulation), `segments` (segment lists, the reversor's half cycles, the shooting systems), `starts`
(cold starts: hops, branch points), `solve` (shooting and confirmation), `measure` (what a gait is
measured by), `result` (the Gait), `sensitivity` (IFT sensitivities, rank), `family` (continuation in
k_t with special points).
"""
from bounding.gait.family import GaitFamily, gait_family
from bounding.gait.model import EVENTS, model
from bounding.gait.result import Gait
from bounding.gait.sensitivity import GAIT_SENSITIVITY_PARAMETERS, gait_sensitivities, rank_report
from bounding.gait.simulate import Simulation, simulate
from bounding.gait.solve import GaitNotFound, TOLERANCE, solve_gait
from bounding.gait.starts import NoStart, hops, symmetric_start

__all__ = ["EVENTS", "GAIT_SENSITIVITY_PARAMETERS", "Gait", "GaitFamily", "GaitNotFound", "NoStart", "Simulation",
           "TOLERANCE", "gait_family", "gait_sensitivities", "hops", "model", "rank_report", "simulate",
           "solve_gait", "symmetric_start"]
