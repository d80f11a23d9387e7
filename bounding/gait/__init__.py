"""The bounding gait model of Fig. 1(a) (Sec. IV-C): hybrid simulation and periodic gaits.

One job per module: `model` (the derived model as a hybrid system), `simulate` (event-located
simulation), `segments` (segment lists, the reversor's half cycles, the shooting systems), `starts`
(cold starts: hops, branch points), `shooting` (one shooting solve, confirmed), `measure` (what a gait
is measured by), `result` (the Gait), `branch` (one branch continued in k_t, its special points),
`solve` (`solve_gait`: cold, warm, or continued from the reference k_t), `family` (gaits on a k_t grid),
`sensitivity` (IFT sensitivities, rank), `multistart` (every gait at a point, a user's own start), `asymmetry` (fore/hind asymmetric gaits by continuation from the
paper's).
"""
from bounding.gait.family import GaitFamily, gait_family
from bounding.gait.model import EVENTS, model
from bounding.gait.multistart import GaitList, refine_guess, solve_gaits
from bounding.gait.result import Gait
from bounding.gait.sensitivity import GAIT_SENSITIVITY_PARAMETERS, gait_sensitivities, rank_report
from bounding.gait.simulate import Simulation, simulate
from bounding.gait.shooting import TOLERANCE
from bounding.gait.solve import GaitNotFound, solve_gait
from bounding.gait.starts import NoStart, hops, symmetric_start

__all__ = ["EVENTS", "GAIT_SENSITIVITY_PARAMETERS", "Gait", "GaitFamily", "GaitList", "GaitNotFound", "NoStart", "Simulation",
           "TOLERANCE", "gait_family", "gait_sensitivities", "hops", "model", "rank_report", "refine_guess",
           "simulate", "solve_gait", "solve_gaits", "symmetric_start"]
