"""The paper's constants, from cspr-core (``cspr_core::paper``): one home for
each, used by the tests, the scripts and the docs.

>>> import cspr.paper
>>> cspr.paper.FIG6_TAU
array([0.4956, 0.5956, 0.6956, 0.7956])
"""

import numpy as np

from . import _cspr

_C = _cspr._paper_constants()

#: Fig. 6: start pose at rest, m and rad, (4,).
FIG6_Q0: np.ndarray = np.array(_C["FIG6_Q0"])
#: Fig. 6: torque of motor 1, N m.
FIG6_TAU0: float = _C["FIG6_TAU0"]
#: Fig. 6: torque step from one motor to the next, N m.
FIG6_TAU_STEP: float = _C["FIG6_TAU_STEP"]
#: Fig. 6: the held torques tau_i = FIG6_TAU0 + (i - 1) FIG6_TAU_STEP, N m, (4,).
FIG6_TAU: np.ndarray = np.array(_C["FIG6_TAU"])
#: Eq (30): the printed proportional gain, N m/rad.
EQ30_KP: float = _C["EQ30_KP"]
#: Eq (30): the printed derivative gain, N m s/rad.
EQ30_KD: float = _C["EQ30_KD"]
#: Eq (26) tuning point: gain crossover, rad/s.
CROSSOVER: float = _C["CROSSOVER"]
#: Eq (26) tuning point: phase margin, degrees.
PHASE_MARGIN_DEG: float = _C["PHASE_MARGIN_DEG"]

__all__ = [
    "FIG6_Q0",
    "FIG6_TAU0",
    "FIG6_TAU_STEP",
    "FIG6_TAU",
    "EQ30_KP",
    "EQ30_KD",
    "CROSSOVER",
    "PHASE_MARGIN_DEG",
]
