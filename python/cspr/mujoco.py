"""A multibody model of a cspr robot in MuJoCo: an independent second plant.

The model is built from the robot's description only (frame exits, end-effector
attachments, box, mass, drums, gravity); it does not use cspr's reduced
equations. It is the cspr counterpart of the paper's MSC-ADAMS check (Fig. 6)
and a plant that a Python control loop can drive.

Model (MJCF, see :func:`model_xml`):

- the end-effector is a free 6-DOF body with the robot's mass; its inertia is
  the box value for ``ixx`` and ``iyy`` and the robot's ``inertia_z`` for
  ``izz``. A payload is a point mass at the box centre (optionally with an
  inertia about Z), changed at run time by :meth:`MujocoPlant.set_payload`;
- the 8 cables are spatial tendons from a frame site to an end-effector site;
- each drum is a hinge joint with armature ``J`` and damping ``nu``. A fixed
  tendon of length ``r * alpha`` stands for the cable wound on the drum, and
  one tendon equality constraint per cable ties the cable to it:
  ``L - L0 = r * alpha`` (``alpha > 0`` pays cable out, docs/model.md). The
  reference configuration ``qpos0`` is the home pose with every drum at 0, so
  ``L0`` are the home lengths and ``alpha`` equals cspr's motor angles;
- each motor is a torque actuator on its drum joint with gear -1, so that
  ``tau > 0`` reels in (docs/model.md);
- gravity ``(0, 0, -g)``; contacts are disabled (cables and box do not touch).

Pair tensions are read from the forces of the equality constraints. With the
constraint written ``(L - L0) - r alpha = 0``, its force ``f`` acts on the
end-effector as ``f dL/dq`` and on the drum as ``-r f``; a cable in tension
pulls the end-effector so as to shorten itself, so the cable tension is
``-f`` and the drum feels ``r T`` (paying out), as in the drum equation of docs/model.md.

The constraints are bilateral, like cspr's rigid cables: a cable of the
MuJoCo model can push. A pair tension <= 0 from :meth:`MujocoPlant.tensions`
means that pair would be slack and neither model holds any more; the plant
reports it and does not hide it, the caller decides what to do.

Units: SI throughout (m, rad, s, kg, N, N m).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import mujoco
import numpy as np

from . import CsprError, Robot
from ._check import integer, invalid, real, show

__all__ = [
    "default_solref",
    "DEFAULT_SOLIMP",
    "DEFAULT_TOLERANCE",
    "DEFAULT_ITERATIONS",
    "robot_params",
    "home_pose",
    "model_xml",
    "MujocoPlant",
    "MujocoUnstableError",
    "MAX_TORQUE",
]


#: Allowed MuJoCo time steps, s: below, the default constraint stiffness
#: overflows and a run would take forever; above, the cable constraint is
#: too soft (and a NaN pose follows for very large steps).
TIMESTEP_RANGE = (1e-7, 1e-2)


def default_solref(timestep: float = 1e-4) -> tuple[float, float]:
    """Default ``solref`` of the cable constraints for a time step (s): direct
    stiffness k = 1e7 (1e-4 / timestep)^2 1/s^2 and critical damping
    b = 2 sqrt(k) 1/s (MuJoCo's negative form), so that b * timestep = 0.63.

    At 1e-4 s, k = 1e7: a cable stretches by about its velocity-product term
    over k (4e-7 m at most in the paper's Fig. 6 motion); a stiffer k shrinks
    that but makes the tensions noisier, and RK4 blows up beyond b h of about
    2.8 (docs/validation.md measures both). A longer step gets a softer
    constraint, so that it stays stable, and a stretch that grows as timestep^2.
    """
    k = 1e7 * (1e-4 / _check_timestep(timestep)) ** 2
    return (-k, -2.0 * math.sqrt(k))


def _check_timestep(timestep: Any) -> float:
    """`timestep` (s) as a float in :data:`TIMESTEP_RANGE`: TypeError for a
    non-number, ValueError outside the range."""
    timestep = real("timestep", timestep)
    lo, hi = TIMESTEP_RANGE
    if not (math.isfinite(timestep) and lo <= timestep <= hi):
        raise invalid(
            "timestep",
            f"expected a finite value in [{lo:g}, {hi:g}] s (the range in which the "
            f"default cable constraint stays finite and stable), got {timestep:.6g}",
        )
    return float(timestep)


#: Default ``solimp`` of the cable constraints: impedance 0.9999 (MuJoCo's
#: maximum) at every violation, so the regularisation is as small as allowed.
DEFAULT_SOLIMP: tuple[float, float, float, float, float] = (0.9999, 0.9999, 0.001, 0.5, 2.0)
#: Default solver tolerance (MuJoCo ``option/tolerance``), dimensionless.
DEFAULT_TOLERANCE: float = 1e-12
#: Default maximum number of solver iterations (MuJoCo ``option/iterations``).
DEFAULT_ITERATIONS: int = 100

_INTEGRATORS = ("Euler", "RK4", "implicit", "implicitfast")


def robot_params(robot: Any) -> dict:
    """The robot description as a dict in the schema of ``Robot.to_json()``.

    ``robot`` is a ``cspr.Robot`` (anything with ``to_json()``), a JSON string
    or a mapping with that schema. Strings and mappings are validated by
    ``cspr.Robot``, whose error names the bad field.
    """
    if hasattr(robot, "to_json"):
        return json.loads(robot.to_json())
    if isinstance(robot, str):
        return json.loads(Robot.from_json_str(robot).to_json())
    if isinstance(robot, Mapping):
        return json.loads(Robot.from_dict(dict(robot)).to_json())
    raise TypeError(f"robot: expected a cspr.Robot, a JSON string or a dict, got {type(robot).__name__}")


def home_pose(robot: Any) -> np.ndarray:
    """Home pose Q0 = (W/2, L/2, H/2, 0) of the frame, m and rad."""
    fr = robot_params(robot)["frame"]
    return np.array([fr["width"] / 2.0, fr["length"] / 2.0, fr["height"] / 2.0, 0.0])


def _num(x: float) -> str:
    """A float written so that MuJoCo's parser reads back the same double."""
    return repr(float(x))


def _vec(v: Sequence[float]) -> str:
    return " ".join(_num(x) for x in v)


def _check_vector(name: str, value: Any, n: int) -> np.ndarray:
    """`value` as a (n,) float array of finite numbers: TypeError naming
    `name` for anything but integers and floats (bools, strings, objects,
    masked arrays), InvalidInputError for a wrong shape or a non-finite value."""
    try:
        raw = None if isinstance(value, np.ma.MaskedArray) else np.asarray(value)
    except (TypeError, ValueError):
        raw = None
    if raw is None or raw.dtype.kind not in "iuf":
        raise TypeError(f"{name}: expected {n} real numbers (int or float), got {value!r:.60}")
    arr = raw.astype(float)
    if arr.shape != (n,):
        raise invalid(name, f"expected shape ({n},), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise invalid(name, f"non-finite value {arr.tolist()}")
    return arr


#: MuJoCo's ``mjMAXVAL``: a control, position or velocity of that size or
#: more is "bad" to MuJoCo, which zeroes the controls (warning BADCTRL) or
#: resets the state (BADQPOS, BADQVEL, BADQACC).
MJ_MAXVAL = 1e10
#: Largest drum torque the plant takes, N m (|tau| below it): MuJoCo would
#: silently apply zero torque for a control of :data:`MJ_MAXVAL` or more.
#: (A torque far below it can still make MuJoCo unstable:
#: :class:`MujocoUnstableError`.)
MAX_TORQUE = MJ_MAXVAL


def _check_torque(name: str, value: Any) -> np.ndarray:
    """Drum torques (4,), N m, finite and below :data:`MAX_TORQUE` in size."""
    tau = _check_vector(name, value, 4)
    if (np.abs(tau) < MAX_TORQUE).all():
        return tau
    raise invalid(
        name,
        f"drum torque {float(tau[np.argmax(np.abs(tau))]):.6g} N m is beyond the bound "
        f"|tau| < {MAX_TORQUE:g} N m (MAX_TORQUE: MuJoCo would silently apply zero torque)",
    )


#: Most control steps of one :meth:`MujocoPlant.run` (its log is Python
#: lists, and each step calls Python: about 0.3 ms, so 10^6 steps take
#: minutes and hold about a gigabyte).
MAX_RUN_TICKS = 1_000_000


def _check_count(name: str, value: Any, most: int = 2**31 - 1) -> int:
    """`value` as an integer in [1, most] (MuJoCo's step counts are C ints):
    TypeError for a bool, float or other non-integer, ValueError out of range."""
    value = integer(name, value)
    if not 1 <= value <= most:
        raise invalid(name, f"expected an integer in [1, {most}], got {show(value)}")
    return int(value)


def _check_non_negative(name: str, value: Any) -> float:
    v = real(name, value)
    if not math.isfinite(v) or v < 0.0:
        raise invalid(name, f"expected a finite value >= 0, got {v:.6g}")
    return v


def model_xml(
    robot: Any,
    *,
    timestep: float = 1e-4,
    integrator: str = "RK4",
    solref: Sequence[float] | None = None,
    solimp: Sequence[float] = DEFAULT_SOLIMP,
    tolerance: float = DEFAULT_TOLERANCE,
    iterations: int = DEFAULT_ITERATIONS,
) -> str:
    """The MJCF model of ``robot`` (a ``cspr.Robot`` or its JSON dict).

    The end-effector body stands at the home pose, drums at 0: that is
    MuJoCo's ``qpos0``, the reference of the cable equality constraints.

    Args:
        timestep: MuJoCo time step, s. Default 1e-4.
        integrator: ``"RK4"`` (default), ``"Euler"``, ``"implicit"`` or ``"implicitfast"``.
        solref: ``solref`` of the 8 cable constraints (default :func:`default_solref` of ``timestep``).
        solimp: ``solimp`` of the 8 cable constraints (default :data:`DEFAULT_SOLIMP`).
        tolerance: solver tolerance (default 1e-12).
        iterations: maximum solver iterations (default 100).
    """
    p = robot_params(robot)
    _check_timestep(timestep)
    iterations = _check_count("iterations", iterations, 1_000_000)
    tolerance = _check_non_negative("tolerance", tolerance)
    if integrator not in _INTEGRATORS:
        raise invalid("integrator", f"expected one of {_INTEGRATORS}, got {integrator!r:.60}")
    solref = _check_vector("solref", default_solref(timestep) if solref is None else solref, 2)
    solimp = _check_vector("solimp", solimp, 5)
    ee = p["end_effector"]
    w, l, h, m = ee["width"], ee["length"], ee["height"], ee["mass"]
    ixx = m * (l * l + h * h) / 12.0
    iyy = m * (w * w + h * h) / 12.0
    izz = ee["inertia_z"]
    home = home_pose(p)
    g = p["gravity"]
    eq_attr = f'solref="{_vec(solref)}" solimp="{_vec(solimp)}"'

    exits, attaches, drums, cables, fixed, equality, motors = [], [], [], [], [], [], []
    for i, (pair, drum) in enumerate(zip(p["pairs"], p["drums"])):
        for side in ("upper", "lower"):
            s = side[0]
            exits.append(f'    <site name="exit_{s}{i}" pos="{_vec(pair["exit_" + side])}"/>')
            attaches.append(f'      <site name="attach_{s}{i}" pos="{_vec(pair["attach_" + side])}"/>')
            cables.append(
                f'    <spatial name="cable_{s}{i}"><site site="exit_{s}{i}"/><site site="attach_{s}{i}"/></spatial>'
            )
            equality.append(
                f'    <tendon name="couple_{s}{i}" tendon1="cable_{s}{i}" tendon2="wound{i}" '
                f'polycoef="0 1 0 0 0" {eq_attr}/>'
            )
        # MuJoCo needs a positive body inertia on a moving body: a tiny one on
        # the axis, and the armature makes up the rest, so the drum's inertia
        # about its axis is J.
        j = drum["inertia"]
        eps = 1e-9 * j
        drums.append(
            f'    <body name="drum{i}" pos="{_vec(pair["exit_upper"])}">\n'
            f'      <inertial pos="0 0 0" mass="{_num(1e-9)}" diaginertia="{_vec((eps, eps, eps))}"/>\n'
            f'      <joint name="drum{i}" type="hinge" axis="1 0 0" armature="{_num(j - eps)}" '
            f'damping="{_num(drum["friction"])}"/>\n'
            f"    </body>"
        )
        fixed.append(f'    <fixed name="wound{i}"><joint joint="drum{i}" coef="{_num(drum["radius"])}"/></fixed>')
        motors.append(f'    <motor name="motor{i}" joint="drum{i}" gear="-1"/>')

    nl = "\n"
    return f"""<mujoco model="cspr">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{_num(timestep)}" integrator="{integrator}" gravity="0 0 {_num(-g)}"
          solver="Newton" tolerance="{_num(tolerance)}" ls_tolerance="1e-12" iterations="{iterations}"
          jacobian="dense">
    <flag contact="disable" warmstart="enable"/>
  </option>
  <worldbody>
{nl.join(exits)}
    <body name="end_effector" pos="{_vec(home[:3])}">
      <freejoint name="end_effector"/>
      <inertial pos="0 0 0" mass="{_num(m)}" diaginertia="{_vec((ixx, iyy, izz))}"/>
      <geom type="box" size="{_vec((w / 2, l / 2, h / 2))}" contype="0" conaffinity="0" mass="0"/>
{nl.join(attaches)}
    </body>
{nl.join(drums)}
  </worldbody>
  <tendon>
{nl.join(cables)}
{nl.join(fixed)}
  </tendon>
  <equality>
{nl.join(equality)}
  </equality>
  <actuator>
{nl.join(motors)}
  </actuator>
</mujoco>
"""


class MujocoUnstableError(CsprError, RuntimeError):
    """MuJoCo's integration blew up: a position, velocity or acceleration
    beyond MuJoCo's bound (warnings BADQPOS, BADQVEL, BADQACC; MuJoCo then
    resets the state), or a control beyond it (BADCTRL; MuJoCo then applies
    zero torque). Usually the settings are too stiff for the step or the
    torques too large. A ``cspr.CsprError`` (and a RuntimeError)."""


#: MuJoCo's warnings of a bad value, with what each means here.
_BAD_VALUES = {
    mujoco.mjtWarning.mjWARN_BADQPOS: "bad position",
    mujoco.mjtWarning.mjWARN_BADQVEL: "bad velocity",
    mujoco.mjtWarning.mjWARN_BADQACC: "bad acceleration",
    mujoco.mjtWarning.mjWARN_BADCTRL: "bad control",
}


_BAD_INDEX = np.array([int(w) for w in _BAD_VALUES])


def _bad_counts(warnings: np.ndarray) -> list:
    """How many times MuJoCo has raised each warning of :data:`_BAD_VALUES`,
    from the counts `warnings` of an MjData (``d.warning.number``, a view)."""
    return warnings[_BAD_INDEX].tolist()


def _check_bad_values(d: mujoco.MjData, warnings: np.ndarray, before: list, t0: float) -> None:
    """Raises :class:`MujocoUnstableError` if MuJoCo raised a bad-value
    warning on `d` (whose ``warning.number`` is `warnings`) since the counts
    `before`, taken at time `t0` (s)."""
    now = _bad_counts(warnings)
    if now == before:
        return
    for (w, what), n, m in zip(_BAD_VALUES.items(), before, now):
        if n != m:
            # MuJoCo resets the state (or zeroes the controls): never hand that back as a result.
            raise MujocoUnstableError(
                f"MuJoCo became unstable after t = {t0:.6g} s ({what} at index "
                f"{d.warning[w].lastinfo}; solref, solimp or timestep too stiff for the "
                "integrator, or torques too large); MuJoCo reset the state"
            )


#: Wall time of one slice of :meth:`MujocoPlant.step`, s: the steps go to
#: MuJoCo in slices of about this length, and Ctrl-C is acted on between
#: two slices.
STEP_SLICE = 0.02


def _quat_yaw(yaw: float) -> np.ndarray:
    return np.array([math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0)])


def _roll_pitch_yaw(quat: np.ndarray) -> tuple[float, float, float]:
    """Z-Y-X Euler angles (yaw about Z, then pitch about Y, then roll about X) of a unit quaternion."""
    w, x, y, z = quat
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


class MujocoPlant:
    """The MuJoCo model of a cspr robot as a plant driven by drum torques.

    Args:
        robot: a ``cspr.Robot`` or its JSON dict.
        q0: initial pose [x, y, z, delta], m and rad; the end-effector starts
            with roll = pitch = 0 and the drums at the matching angles.
        timestep: MuJoCo time step, s. Default 1e-4.
        payload: initial payload, kg (point mass at the EE centre). Default 0.
        qd0: initial pose rate [x', y', z', delta'], m/s and rad/s. Default 0 (at rest).
        **options: ``integrator``, ``solref``, ``solimp``, ``tolerance``,
            ``iterations`` as in :func:`model_xml`.

    The MuJoCo objects are public as ``model`` and ``data``.
    """

    def __init__(
        self,
        robot: Any,
        q0: Sequence[float],
        timestep: float = 1e-4,
        payload: float = 0.0,
        qd0: Sequence[float] | None = None,
        **options: Any,
    ) -> None:
        self.params = robot_params(robot)
        self.model = mujoco.MjModel.from_xml_string(model_xml(self.params, timestep=timestep, **options))
        self.data = mujoco.MjData(self.model)
        self._scratch = mujoco.MjData(self.model)
        m = self.model
        name = mujoco.mj_name2id
        self._ee = name(m, mujoco.mjtObj.mjOBJ_BODY, "end_effector")
        self._ee_qpos = m.jnt_qposadr[name(m, mujoco.mjtObj.mjOBJ_JOINT, "end_effector")]
        self._ee_dof = m.jnt_dofadr[name(m, mujoco.mjtObj.mjOBJ_JOINT, "end_effector")]
        drum_joints = [name(m, mujoco.mjtObj.mjOBJ_JOINT, f"drum{i}") for i in range(4)]
        self._drum_qpos = m.jnt_qposadr[drum_joints].copy()
        self._drum_dof = m.jnt_dofadr[drum_joints].copy()
        self._cable = np.array([[name(m, mujoco.mjtObj.mjOBJ_TENDON, f"cable_{s}{i}") for s in "ul"] for i in range(4)])
        self._exit = np.array([[name(m, mujoco.mjtObj.mjOBJ_SITE, f"exit_{s}{i}") for s in "ul"] for i in range(4)])
        self._attach = np.array([[name(m, mujoco.mjtObj.mjOBJ_SITE, f"attach_{s}{i}") for s in "ul"] for i in range(4)])
        self._couple = np.array(
            [[name(m, mujoco.mjtObj.mjOBJ_EQUALITY, f"couple_{s}{i}") for s in "ul"] for i in range(4)]
        )
        self.radius = np.array([d["radius"] for d in self.params["drums"]])
        self._mass0 = float(m.body_mass[self._ee])
        self._inertia0 = m.body_inertia[self._ee].copy()
        self.payload = 0.0
        #: Time steps per slice of :meth:`step`, adapted to the measured speed.
        self._slice = 16
        self.set_payload(payload)
        self.reset(q0, qd0)

    # ----------------------------------------------------------------- state
    def reset(self, q0: Sequence[float], qd0: Sequence[float] | None = None) -> None:
        """Puts the end-effector at pose ``q0`` with rate ``qd0`` (default at
        rest), roll = pitch = 0, and the drums at the angles and rates that
        keep every cable on its constraint. Time restarts at 0; torques are
        zeroed. A rate that would give MuJoCo a velocity beyond its bound
        :data:`MJ_MAXVAL` (a drum rate of r^-1 L') is refused
        (``cspr.InvalidInputError`` naming ``qd0``), the plant unchanged."""
        q0 = _check_vector("q0", q0, 4)
        qd0 = np.zeros(4) if qd0 is None else _check_vector("qd0", qd0, 4)
        # Set up on the scratch data, copied to the plant's once accepted.
        m, d = self.model, self._scratch
        mujoco.mj_resetData(m, d)
        a, b = self._ee_qpos, self._ee_dof
        d.qpos[a : a + 3] = q0[:3]
        d.qpos[a + 3 : a + 7] = _quat_yaw(q0[3])
        d.qvel[b : b + 3] = qd0[:3]
        d.qvel[b + 3 : b + 6] = (0.0, 0.0, qd0[3])  # body frame; Z is world Z at roll = pitch = 0
        mujoco.mj_forward(m, d)
        # Cable length and rate from MuJoCo's own tendon kinematics.
        length = d.ten_length[self._cable[:, 0]] - m.tendon_length0[self._cable[:, 0]]
        rate = d.ten_velocity[self._cable[:, 0]]
        d.qpos[self._drum_qpos] = length / self.radius
        d.qvel[self._drum_dof] = rate / self.radius
        if not np.all(np.abs(d.qvel) < MJ_MAXVAL):
            raise invalid(
                "qd0",
                f"the rate {qd0.tolist()} gives MuJoCo velocities up to "
                f"{np.max(np.abs(d.qvel)):.6g}, beyond its bound {MJ_MAXVAL:g} (it would reset them)",
            )
        mujoco.mj_forward(m, d)
        mujoco.mj_copyData(self.data, m, d)

    @property
    def time(self) -> float:
        """Simulated time since the last reset, s."""
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        """MuJoCo's time step, s (``model.opt.timestep``): the time of one
        :meth:`step`. A closed loop (``cspr.simulate(plant=...)``) checks
        that it is ``dt / substeps``."""
        return float(self.model.opt.timestep)

    def set_payload(self, kg: float, inertia_z: float = 0.0) -> None:
        """Sets the payload: ``kg`` kg at the EE centre, with ``inertia_z``
        kg m^2 about the vertical axis (default 0, a point mass). Recomputes
        MuJoCo's mass-dependent constants (``mj_setConst``)."""
        kg = _check_non_negative("payload", kg)
        inertia_z = _check_non_negative("inertia_z", inertia_z)
        m = self.model
        m.body_mass[self._ee] = self._mass0 + kg
        m.body_inertia[self._ee] = self._inertia0 + np.array([0.0, 0.0, inertia_z])
        # mj_setConst works from qpos0 and overwrites the data it is given: use a scratch copy.
        mujoco.mj_setConst(m, self._scratch)
        self.payload = kg

    def step(self, tau: Sequence[float], n: int = 1) -> None:
        """Holds drum torques ``tau`` (N m, > 0 reels in, each below
        :data:`MAX_TORQUE` in size) for ``n`` time steps.

        The steps go to MuJoCo in slices of about :data:`STEP_SLICE` s of
        wall time: Ctrl-C is acted on between two slices (KeyboardInterrupt,
        the plant left at the end of the last whole slice), and MuJoCo's
        warnings are checked after each. Raises :class:`MujocoUnstableError`
        if MuJoCo's positions, velocities or accelerations blow up."""
        tau = _check_torque("tau", tau)
        n = _check_count("n", n)
        d = self.data
        d.ctrl[:] = tau
        warnings = d.warning.number
        left = n
        while left:
            k = min(left, self._slice)
            before, t0 = _bad_counts(warnings), d.time
            start = time.perf_counter()
            mujoco.mj_step(self.model, d, nstep=k)
            took = time.perf_counter() - start
            _check_bad_values(d, warnings, before, t0)
            left -= k
            if k == self._slice:
                self._slice = max(1, min(4 * k, int(k * STEP_SLICE / max(took, 1e-9))))

    def run(
        self,
        controller: Callable[[float, np.ndarray, np.ndarray], Sequence[float]],
        duration: float,
        dt: float = 1e-3,
        payload: Callable[[float], float] | None = None,
    ) -> dict[str, np.ndarray]:
        """Closed loop at the control period ``dt`` (s) with zero-order hold.

        At each tick ``t`` the payload is set to ``payload(t)`` (kg; default:
        unchanged), the encoders are read, ``tau = controller(t, alpha,
        alpha_dot)`` (N m) is held for ``dt``, which must be a whole number of
        time steps. Returns one row per tick, taken at the tick before the
        step: ``t``, ``q``, ``roll_pitch``, ``alpha``, ``alpha_dot``, ``tau``,
        ``tension`` (pair tensions under ``tau``) and ``payload``.
        """
        dt, duration = real("dt", dt), real("duration", duration)
        per = dt / self.model.opt.timestep
        if not (math.isfinite(dt) and dt > 0.0 and math.isfinite(per)
                and abs(per - round(per)) < 1e-9 and round(per) >= 1):
            raise invalid("dt", f"expected a positive multiple of the time step {self.timestep:g} s, got {dt:.6g}")
        if not (math.isfinite(duration) and duration >= 0.0):
            raise invalid("duration", f"expected a finite value >= 0, got {duration:.6g}")
        if duration / dt > MAX_RUN_TICKS:
            raise invalid(
                "duration",
                f"{duration:.6g} s at dt = {dt:.6g} s is {duration / dt:.3g} control steps, "
                f"more than the {MAX_RUN_TICKS} a Python closed loop is allowed (MAX_RUN_TICKS)",
            )
        n = int(round(duration / dt))
        log: dict[str, list] = {
            k: [] for k in ("t", "q", "roll_pitch", "alpha", "alpha_dot", "tau", "tension", "payload")
        }
        t0 = self.time
        for k in range(n):
            t = t0 + k * dt
            if payload is not None:
                kg = payload(t)
                if kg != self.payload:
                    self.set_payload(kg)
            alpha, alpha_dot = self.drums()
            tau = _check_torque("controller output", controller(t, alpha, alpha_dot))
            q, rp = self.pose()
            for key, value in zip(log, (t, q, rp, alpha, alpha_dot, tau, self.tensions(tau), self.payload)):
                log[key].append(value)
            self.step(tau, int(round(per)))
        return {k: np.array(v) for k, v in log.items()}

    # --------------------------------------------------------------- read out
    def _evaluate(self, tau: np.ndarray | None = None) -> mujoco.MjData:
        """MuJoCo's forward dynamics at the current state under ``tau``
        (default: the current torques), on a scratch copy: read-outs leave the
        simulation's own data untouched, so reading does not change the
        trajectory."""
        d, s = self.data, self._scratch
        s.time = d.time
        s.qpos[:] = d.qpos
        s.qvel[:] = d.qvel
        s.ctrl[:] = d.ctrl if tau is None else tau
        s.qacc_warmstart[:] = d.qacc_warmstart
        warnings = s.warning.number
        before = _bad_counts(warnings)
        mujoco.mj_forward(self.model, s)
        _check_bad_values(s, warnings, before, d.time)
        return s

    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """``(q, roll_pitch)``: q = [x, y, z, delta] (m, rad) of the EE centre,
        and the roll and pitch (rad) that the reduced model holds at zero."""
        a = self._ee_qpos
        roll, pitch, yaw = _roll_pitch_yaw(self.data.qpos[a + 3 : a + 7])
        q = np.array([*self.data.qpos[a : a + 3], yaw])
        return q, np.array([roll, pitch])

    def pose_rate(self) -> np.ndarray:
        """Q' = [x', y', z', delta'] of the EE (m/s, rad/s); delta' is the rate of
        the Z-Y-X yaw, (w_y sin(roll) + w_z cos(roll)) / cos(pitch) with w the
        body-frame angular velocity (= w_z while roll = pitch = 0)."""
        d, a, b = self.data, self._ee_qpos, self._ee_dof
        roll, pitch, _ = _roll_pitch_yaw(d.qpos[a + 3 : a + 7])
        w = d.qvel[b + 3 : b + 6]
        yaw_rate = (w[1] * math.sin(roll) + w[2] * math.cos(roll)) / math.cos(pitch)
        return np.array([*d.qvel[b : b + 3], yaw_rate])

    def drums(self) -> tuple[np.ndarray, np.ndarray]:
        """``(alpha, alpha_dot)``: drum angles (rad, > 0 pays out) and rates (rad/s)."""
        return self.data.qpos[self._drum_qpos].copy(), self.data.qvel[self._drum_dof].copy()

    def cable_tensions(self, tau: Sequence[float] | None = None) -> np.ndarray:
        """Tension of each cable, N, shape (4, 2): [pair, (upper, lower)], at the
        current state under ``tau`` (as in :meth:`tensions`). How a pair's tension splits between its two
        cables is not fixed by rigid-body mechanics (the parallelogram is
        statically indeterminate); MuJoCo's regularisation chooses it."""
        m, d = self.model, self._evaluate(None if tau is None else _check_torque("tau", tau))
        force = np.zeros(m.neq)
        rows = d.efc_type[: d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        force[d.efc_id[: d.nefc][rows]] = d.efc_force[: d.nefc][rows]
        return -force[self._couple]

    def constraint_violation(self) -> np.ndarray:
        """Violation ``(L - L0) - r alpha`` of each cable's constraint, m, shape
        (4, 2): [pair, (upper, lower)]. Positive: the cable is stretched. With
        soft constraints it is about the cable's velocity-product term
        ``(dJ/dt q')`` over the stiffness ``k`` of ``solref``."""
        m, d = self.model, self._evaluate()
        viol = np.zeros(m.neq)
        rows = d.efc_type[: d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        viol[d.efc_id[: d.nefc][rows]] = d.efc_pos[: d.nefc][rows]
        return viol[self._couple]

    def velocity_product(self) -> np.ndarray:
        """The part of each cable's L'' that does not depend on the
        accelerations, ``(dJ/dt q')_i``, m/s^2, shape (4, 2): [pair, (upper, lower)].

        For a cable from a fixed exit f to a point p of the end-effector
        (p - c = rho, c the centre, omega the angular velocity, u = (f - p) / L):
        ``L'' = -u . p'' + (|p'|^2 - (u . p')^2) / L`` with
        ``p'' = (terms linear in q'') + omega x (omega x rho)``. MuJoCo's
        constraint reference acts on ``J q''`` only, so in steady motion a
        cable stretches by about this term over the stiffness of ``solref``
        (see :meth:`constraint_violation`)."""
        d = self._evaluate()
        b = self._ee_dof
        omega = d.xmat[self._ee].reshape(3, 3) @ d.qvel[b + 3 : b + 6]
        out = np.zeros((4, 2))
        for i in range(4):
            for j in range(2):
                p = d.site_xpos[self._attach[i, j]]
                u = d.site_xpos[self._exit[i, j]] - p
                length = np.linalg.norm(u)
                u /= length
                rho = p - d.xpos[self._ee]
                pd = d.qvel[b : b + 3] + np.cross(omega, rho)
                out[i, j] = -u @ np.cross(omega, np.cross(omega, rho)) + (pd @ pd - (u @ pd) ** 2) / length
        return out

    def tensions(self, tau: Sequence[float] | None = None) -> np.ndarray:
        """Pair tensions T_i = upper + lower, N, at the current state under the
        drum torques ``tau`` (N m; default: the torques of the last step), from
        the constraint forces. Compare with cspr's ``cable_tensions``; a value
        <= 0 means the pair is slack."""
        return self.cable_tensions(tau).sum(axis=1)

    def pair_tensions(self, tau: Sequence[float] | None = None) -> np.ndarray:
        """Pair tensions, N, shape (4,): the same as :meth:`tensions`, under
        the name of ``cspr.Robot.pair_tensions``. (:meth:`cable_tensions` gives
        each cable, (4, 2).)"""
        return self.tensions(tau)
