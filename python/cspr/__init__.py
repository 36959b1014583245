"""cspr: models, simulation and control of cable-suspended parallel robots.

The first robot is the 4-DOF, 8-cable, 4-motor pick-and-place robot of
Castillo-Garcia et al. (2018). Units are SI; poses are q = [x, y, z, delta]
in m and rad. Every method takes a single (4,) value or a batch (N, 4).

>>> import cspr
>>> robot = cspr.Robot.paper()
>>> robot.home_lengths.round(7)
array([0.8958236, 0.8958236, 0.8958236, 0.8958236])
"""

from . import _cspr
from ._cspr import *  # noqa: F401,F403  (Robot and the exception classes)
from ._cspr import __version__

__all__ = list(_cspr.__all__)
