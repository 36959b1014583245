"""cspr: models, simulation and control of cable-suspended parallel robots.

The first robot is the 4-DOF, 8-cable, 4-motor pick-and-place robot of
Castillo-Garcia et al. (2018). Units are SI; poses are q = [x, y, z, delta]
in m and rad. Every method takes a single (4,) value or a batch (N, 4).

>>> import cspr
>>> robot = cspr.Robot.paper()
>>> robot.home_lengths.round(7)
array([0.8958236, 0.8958236, 0.8958236, 0.8958236])

Pick and place in closed loop (the paper's scenario, Table 3):

>>> result = cspr.simulate(robot, cspr.Scenario.paper())
>>> result.q.shape == (len(result), 4)
True
>>> len(result.summary()["segments"])
11

Also: cspr.tune_cascade_pd and cspr.CascadePD (controller),
cspr.plan_pick_place (one segment), Scenario.plan (a Plan, with
.feasibility), cspr.track (any reference sampled at the control rate).
"""

from . import _cspr
from ._cspr import *  # noqa: F401,F403  (Robot and the exception classes)
from ._cspr import __version__
from .batch import simulate_batch  # noqa: E402,F811  (client= dispatches to cspr.dask)

__all__ = list(_cspr.__all__)

from .replay import replay  # noqa: E402  (the 3D replay; needs the viz extra)

__all__ += ["replay"]

from . import paper  # noqa: E402,F401  (the paper's constants, cspr.paper)
from . import general  # noqa: E402,F401  (cspr.general.TrackResult, of cspr.track with a CableRobot)
