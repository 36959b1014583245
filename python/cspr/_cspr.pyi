"""Type stubs of the compiled module cspr._cspr (re-exported by cspr)."""

import os
from typing import (
    Any,
    Callable,
    ClassVar,
    Dict,
    List,
    Literal,
    NamedTuple,
    Optional,
    Protocol,
    Tuple,
    TypedDict,
    Union,
    final,
)

import numpy as np
import numpy.typing as npt

from .general import TrackResult

__version__: str
__all__ = [
    "CascadePD",
    "ConvergenceError",
    "CsprError",
    "ExistingFileError",
    "Feasibility",
    "FileError",
    "InternalError",
    "BusyError",
    "InvalidInputError",
    "MissingFileError",
    "ParseError",
    "Plan",
    "Robot",
    "CableRobot",
    "Scenario",
    "Segment",
    "SimResult",
    "SingularError",
    "__version__",
    "plan_pick_place",
    "simulate",
    "simulate_batch",
    "simd",
    "track",
    "tune_cascade_pd",
    "option_schema",
    "Gains",
    "State",
    "_paper_constants",
    "_csv_rows",
    "workspace",
    "ElasticPlant",
    "ElasticEquilibrium",
    "Sample",
    "PathPoint",
    "Repaired",
    "InfeasibleError",
    "distribute",
    "max_min_margin",
    "TENSION_METHODS",
    "wrench_feasible",
    "workspace_hull",
    "ComputedTorque",
    "WinchPD",
    "move",
]

# (4,) for one value or (N, 4) for a batch; payload: a float or (N,).
_F64 = npt.NDArray[np.float64]
_Array = npt.ArrayLike
_Payload = Union[float, npt.ArrayLike]
_Path = Union[str, "os.PathLike[str]"]

class CsprError(Exception):
    """Base class of every cspr error."""

    field: Optional[str]
    """The field or argument the error names, if any."""
    row: Optional[int]
    """The batch row the error happened in, if any."""

class InvalidInputError(CsprError, ValueError):
    """Bad input: a non-finite, non-positive or negative number, a wrong
    array shape, degenerate geometry, a pose outside the frame."""

class ParseError(InvalidInputError):
    """A TOML or JSON document could not be parsed or has a bad or missing key."""

class SingularError(CsprError):
    """A matrix is singular at the given pose (or the result is not finite)."""

class ConvergenceError(CsprError):
    """An iteration (forward kinematics, an equilibrium, a tension-distribution
    solver) did not converge."""

class InfeasibleError(CsprError):
    """No cable tensions within their bounds hold the wrench at this pose (or
    the closed-form method found none)."""

    margin: float
    """How far from feasible, N (< 0): the margin of the closed form's
    tensions, or the max-min margin for min_norm and max_min."""
    method: str
    """The tension-distribution method, one of TENSION_METHODS."""

class FileError(CsprError, OSError):
    """A file could not be read or written."""

class MissingFileError(FileError, FileNotFoundError):
    """The file does not exist."""

class ExistingFileError(FileError, FileExistsError):
    """The file exists and overwriting was not asked for."""

class InternalError(CsprError):
    """A bug in cspr (a Rust panic, caught before it reached Python):
    internal error, please report it with the message."""

class BusyError(CsprError, RuntimeError):
    """The object is in use by another thread (for example an ElasticPlant
    during its step()): use one per thread. Also a RuntimeError."""

@final
class Robot:
    """A cable-suspended parallel robot (8 cables, 4 motors). Immutable.

    Poses are q = [x, y, z, delta] in m and rad. Every method takes a single
    (4,) value or a batch (N, 4) (payload: a float or (N,), in kg) and
    returns (4,) / (4, 4) or (N, 4) / (N, 4, 4). Single arguments broadcast
    against batched ones. NaN or inf in any argument raises
    InvalidInputError naming the argument.
    """

    @staticmethod
    def paper() -> Robot:
        """The robot of the paper (Table 2) with the same-side cable geometry."""
    @staticmethod
    def from_toml(path: _Path) -> Robot:
        """Reads and validates a robot from a TOML file."""
    @staticmethod
    def from_json(path: _Path) -> Robot:
        """Reads and validates a robot from a JSON file."""
    @staticmethod
    def from_toml_str(text: str) -> Robot:
        """Parses and validates a robot from TOML text."""
    @staticmethod
    def from_json_str(text: str) -> Robot:
        """Parses and validates a robot from JSON text."""
    @staticmethod
    def from_dict(params: Dict[str, Any]) -> Robot:
        """Builds and validates a robot from a dict shaped like to_dict()."""
    def to_toml(self) -> str:
        """The description as TOML text."""
    def to_json(self) -> str:
        """The description as JSON text."""
    def to_dict(self) -> Dict[str, Any]:
        """The description as a dict: frame, end_effector, pairs, drums, gravity."""
    def to_file(self, path: _Path, overwrite: bool = False) -> None:
        """Writes the description (.json: JSON, .toml: TOML). Raises
        ExistingFileError if the file exists, unless overwrite=True."""

    @property
    def home(self) -> _F64:
        """Home pose (W/2, L/2, H/2, 0), where every motor angle is zero."""
    @property
    def home_lengths(self) -> _F64:
        """Cable lengths at home L0, m, (4,)."""
    @property
    def frame_width(self) -> float:
        """Frame width W (along X), m."""
    @property
    def frame_length(self) -> float:
        """Frame length L (along Y), m."""
    @property
    def frame_height(self) -> float:
        """Frame height H (along Z), m."""
    @property
    def ee_width(self) -> float:
        """End-effector width w (along its x axis), m."""
    @property
    def ee_length(self) -> float:
        """End-effector length l (along its y axis), m."""
    @property
    def ee_height(self) -> float:
        """End-effector height h, m."""
    @property
    def mass(self) -> float:
        """End-effector mass without payload, kg."""
    @property
    def inertia_z(self) -> float:
        """End-effector moment of inertia about Z without payload, kg m^2."""
    @property
    def drum_inertia(self) -> _F64:
        """Drum inertias J, kg m^2, (4,)."""
    @property
    def drum_friction(self) -> _F64:
        """Drum viscous frictions nu, N m s/rad, (4,)."""
    @property
    def drum_radius(self) -> _F64:
        """Drum radii r, m, (4,)."""
    @property
    def gravity(self) -> float:
        """Gravity g, m/s^2 (acts along -Z)."""
    @property
    def pairs(self) -> List[Dict[str, List[float]]]:
        """The four cable pairs: exit_upper, exit_lower (world frame) and
        attach_upper, attach_lower (end-effector frame), m."""

    def cable_vectors(self, q: _Array) -> _F64:
        """Cable vectors from the end-effector to the frame, m: (4, 3) or (N, 4, 3)."""
    def cable_lengths(self, q: _Array) -> _F64:
        """Cable lengths L(q), m."""
    def motor_angles(self, q: _Array) -> _F64:
        """Motor angles alpha(q) = (L(q) - L0) / r (eq 6), rad; alpha > 0 pays out."""
    def motor_rates(self, q: _Array, qd: _Array) -> _F64:
        """Drum rates alpha' = -A^T q' / r, rad/s."""
    def structure_matrix(self, q: _Array) -> _F64:
        """Structure matrix A(q), (4, 4) or (N, 4, 4): the cable wrench is A T."""
    def structure_matrix_dot(self, q: _Array, qd: _Array) -> _F64:
        """Time derivative dA/dt at (q, q'), (4, 4) or (N, 4, 4)."""
    def forward_kinematics(
        self,
        alpha: _Array,
        guess: Optional[_Array] = None,
        tol: float = 1e-12,
        max_iter: int = 50,
    ) -> _F64:
        """The pose whose motor angles are alpha (step-limited Newton from
        guess, default home). Raises ConvergenceError after max_iter
        iterations and InvalidInputError when the solution is outside the frame."""
    def forward_dynamics(self, q: _Array, qd: _Array, tau: _Array, payload: _Payload = 0.0) -> _F64:
        """Forward dynamics q''(q, q', tau, payload), m/s^2 and rad/s^2; tau in N m (> 0 reels in)."""
    def cable_tensions(self, q: _Array, qd: _Array, tau: _Array, payload: _Payload = 0.0) -> _F64:
        """Pair tensions T, N. A value <= 0 means the pair is slack. The same
        as pair_tensions (its former name)."""
    def pair_tensions(self, q: _Array, qd: _Array, tau: _Array, payload: _Payload = 0.0) -> _F64:
        """Pair tensions T (upper + lower cable), N, (4,) or (N, 4). A value
        <= 0 means the pair is slack."""
    def elastic_equilibrium(self, q: _Array, payload: float = 0.0) -> ElasticEquilibrium:
        """Elastic equilibrium at pose q, drums locked at IK(q): a named tuple
        (position (3,) m, rotation (3, 3), tensions (4, 2) N, torques (4,) N m,
        roll_pitch (2,) rad: the tilt, large where level_margin(q) < 0)."""
    def level_split(self, q: _Array, payload: _Payload = 0.0) -> _F64:
        """Drum-given split of the 8 cable tensions at the level pose q, N:
        (4, 2) by pair then [upper, lower], (N, 4, 2) for a batch. The
        stiffness-weighted least-norm solution of W T + w = 0, no sign
        constraint: a negative entry is a cable that goes slack."""
    def level_margin(self, q: _Array, payload: _Payload = 0.0) -> Union[float, _F64]:
        """Smallest entry of level_split(q, payload), N: a float or (N,)."""
    def level_capacity(self, q: _Array, payload: _Payload = 0.0) -> Union[float, _F64]:
        """Best split's smallest tension at the level pose q (an LP over the
        6x8 wrench matrix), N: a float or (N,); >= level_margin."""
    def natural_frequencies(self, q: _Array, payload: float = 0.0) -> _F64:
        """Natural frequencies (6,) Hz, ascending, at the elastic equilibrium
        of q with the drums locked."""
    def yaw_range(
        self,
        xyz: _Array,
        payload: float = 0.0,
        tension_min: float = 0.0,
        tension_max: float = ...,
        search: Tuple[float, float] = ...,
    ) -> Any:
        """Feasible yaw intervals [(lo, hi), ...] (rad) at position xyz (3,),
        edges exact to 1e-9 rad; a list of such lists for (N, 3)."""
    def holding_torques(self, q: _Array, payload: _Payload = 0.0) -> _F64:
        """Holding torques (statics) at pose q with the payload, N m."""
    def inverse_dynamics(self, q: _Array, qd: _Array, qdd: _Array, payload: _Payload = 0.0) -> _F64:
        """Inverse dynamics tau(q, q', q'', payload), N m."""
    def energy(self, q: _Array, qd: _Array, payload: _Payload = 0.0) -> Union[float, _F64]:
        """Mechanical energy 1/2 q'^T M q' + 1/2 J |alpha'|^2 + m g z, J: a float or (N,)."""
    def rk4_step(
        self, q: _Array, qd: _Array, tau: _Array, h: float, payload: _Payload = 0.0
    ) -> State:
        """One classical RK4 step of size h (s) with tau held constant: State(q_next, qd_next)."""
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]
    def __reduce__(self) -> Tuple[Any, Tuple[str]]: ...

@final
class CableRobot:
    """A cable robot: one platform ("spatial": a rigid body with 6 DOF,
    "point": a point mass with 3 DOF, "planar": a point mass in the x-z
    plane with 2 DOF), m cables from exit points (world frame) to
    attachment points (platform frame), each with force limits and wound
    on one of k winches. Immutable.

    A pose is (7,) = x, y, z, qw, qx, qy, qz (unit quaternion; one within
    1e-6 of unit length is normalised, another refused) for spatial, (3,)
    for point, (2,) = x, z for planar; methods take one pose or a batch
    (N, size). Lengths in m, forces in N, wrenches about the platform's
    reference point.
    """

    @staticmethod
    def from_caspr(
        bodies_xml: _Path, cables_xml: _Path, cable_set: Optional[str] = None
    ) -> CableRobot:
        """A robot from CASPR's model files (paths of *_bodies.xml and *_cables.xml)."""
    @staticmethod
    def from_wirex(path: _Path) -> CableRobot:
        """A robot from a WireX .wcrfx file."""
    @staticmethod
    def from_file(path: _Path) -> CableRobot:
        """A robot from a cspr TOML or JSON file (by extension)."""
    @staticmethod
    def from_toml_str(text: str) -> CableRobot:
        """A robot from cspr TOML text."""
    @staticmethod
    def from_json_str(text: str) -> CableRobot:
        """A robot from cspr JSON text."""
    @staticmethod
    def from_robot(robot: Robot) -> CableRobot:
        """A robot of today's 8-cable, 4-drum format as a general robot."""
    @staticmethod
    def paper() -> CableRobot:
        """The paper's robot: 6 DOF, 8 cables, 4 winches (the drums)."""
    @staticmethod
    def builtin(name: str) -> CableRobot:
        """A built-in robot by name (see builtins())."""
    @staticmethod
    def builtins() -> List[str]:
        """The names of the built-in robots."""
    def with_cables(self, ea: float, ca: float = 0.0) -> CableRobot:
        """This robot with every cable's axial stiffness ea (N, > 0) and
        damping ca (N s, >= 0): what ElasticPlant needs."""
    def with_winches(self, radius: float, inertia: float, friction: float = 0.0) -> CableRobot:
        """This robot with every winch's radius (m), inertia (kg m^2) and
        viscous friction (N m s/rad)."""
    def to_toml(self) -> str:
        """The description as cspr TOML."""
    def to_json(self) -> str:
        """The description as cspr JSON."""
    @property
    def name(self) -> str:
        """The name (may be empty)."""
    @property
    def dof(self) -> int:
        """Degrees of freedom n: 6, 3 or 2."""
    @property
    def cable_count(self) -> int:
        """Number of cables m."""
    @property
    def winch_count(self) -> int:
        """Number of winches k."""
    @property
    def redundancy(self) -> int:
        """Redundancy m - n (negative: fewer cables than DOF)."""
    @property
    def kind(self) -> Literal["spatial", "point", "planar"]:
        """"spatial", "point" or "planar"."""
    @property
    def mass(self) -> float:
        """Platform mass, kg."""
    @property
    def com(self) -> _F64:
        """Centre of mass in the platform frame, (3,), m."""
    @property
    def inertia(self) -> _F64:
        """Inertia tensor at the centre of mass, platform axes, (3, 3), kg m^2."""
    @property
    def gravity(self) -> float:
        """Gravity g, m/s^2, along -Z."""
    @property
    def home(self) -> _F64:
        """Home pose, where every winch angle is zero."""
    @property
    def home_lengths(self) -> _F64:
        """Cable lengths at home, (m,), m."""
    @property
    def exits(self) -> _F64:
        """Exit points, world frame, (m, 3), m."""
    @property
    def attachments(self) -> _F64:
        """Attachment points, platform frame, (m, 3), m."""
    @property
    def f_min(self) -> _F64:
        """Smallest allowed tension of each cable, (m,), N."""
    @property
    def f_max(self) -> _F64:
        """Largest allowed tension of each cable, (m,), N (inf: no limit)."""
    @property
    def winch(self) -> npt.NDArray[np.int64]:
        """The winch of each cable, (m,) int."""
    @property
    def winch_radius(self) -> _F64:
        """Drum radius of each winch, (k,), m."""
    def cable_lengths(self, pose: _Array) -> _F64:
        """Cable lengths at pose: (m,) for one pose, (N, m) for a batch, m."""
    def wrench_matrix(self, pose: _Array) -> _F64:
        """The wrench matrix W at pose: (n, m), or (N, n, m) for a batch."""
    def gravity_wrench(self, pose: _Array, payload: _Payload = 0.0) -> _F64:
        """The gravity wrench at pose, (n,) or (N, n), N and N m about the
        reference point: the platform and the payload (a float or (N,), kg)
        weigh at the centre of mass."""
    def forward_kinematics(
        self,
        lengths: _Array,
        guess: Optional[_Array] = None,
        tol: float = 1e-12,
        max_iter: int = 100,
    ) -> _F64:
        """Forward kinematics: the pose whose cable lengths are lengths ((m,) or (N, m))."""
    def tension_distribution(
        self,
        pose: _Array,
        wrench: Optional[_Array] = None,
        method: str = "min_norm",
        f_min: Union[None, float, _Array] = None,
        f_max: Union[None, float, _Array] = None,
        payload: float = 0.0,
    ) -> _F64:
        """Cable tensions (m,) or (N, m), N, with W f + wrench = 0 within [f_min, f_max], by `method` (one of TENSION_METHODS); InfeasibleError where none are found."""
    def max_min_tension(
        self, pose: _Array, wrench: Optional[_Array] = None, payload: float = 0.0
    ) -> Union[float, _F64]:
        """The max-min tension at `pose`, N (>= 0 iff feasible); (N,) for a batch."""
    def mass_matrix(self, pose: _Array, payload: float = 0.0) -> _F64:
        """The mass matrix M (n, n) at one pose carrying `payload` (kg): kg, kg m, kg m^2 about the reference point, world axes."""
    def forward_dynamics(
        self,
        pose: _Array,
        twist: _Array,
        forces: _Array,
        wrench: Optional[_Array] = None,
        payload: float = 0.0,
    ) -> _F64:
        """The acceleration (n,), m/s^2 and rad/s^2, with M a + C + G = W f + wrench; twist (n,) m/s and rad/s, forces (m,) N, wrench N and N m, payload kg."""
    def inverse_dynamics(
        self,
        pose: _Array,
        twist: _Array,
        accel: _Array,
        method: str = "min_norm",
        f_min: Union[None, float, _Array] = None,
        f_max: Union[None, float, _Array] = None,
        wrench: Optional[_Array] = None,
        payload: float = 0.0,
    ) -> Dict[str, Any]:
        """A dict: "wrench" (n,) N and N m the cables supply, "forces" (m,) N, "margin" N, "winch_rates" (k,) rad/s, "winch_accelerations" (k,) rad/s^2, "winch_torques" (k,) N m (> 0 reels in)."""
    def step(
        self,
        pose: _Array,
        twist: _Array,
        forces: _Array,
        h: float,
        wrench: Optional[_Array] = None,
        payload: float = 0.0,
    ) -> Tuple[_F64, _F64]:
        """One RK4 step of h s with the forces (m,) N held: (pose, twist (n,) m/s and rad/s)."""
    def energy(
        self, pose: _Array, twist: _Array, payload: float = 0.0
    ) -> Tuple[float, float]:
        """(kinetic, potential) energy, J; the potential is m g z of the centre of mass."""
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]
    def __reduce__(self) -> Tuple[Any, Tuple[str]]: ...

# ---- control ----

_Gain = Union[float, npt.ArrayLike]

class Gains(NamedTuple):
    """Cascade PD gains per motor: kp (N m/rad, (4,)) and kd (N m s/rad, (4,))."""

    kp: _F64
    kd: _F64

class State(NamedTuple):
    """A plant state: pose q (m, rad, (4,)) and pose rate qd (m/s, rad/s, (4,))."""

    q: _F64
    qd: _F64

class Sample(NamedTuple):
    """A reference sample: pose q (m, rad), rate qd (m/s, rad/s) and acceleration qdd (m/s^2, rad/s^2); (4,) each for one time, (N, 4) each for N times."""

    q: _F64
    qd: _F64
    qdd: _F64

class PathPoint(NamedTuple):
    """A point of a geometric path: pose q (m, rad) and its first (1, rad/m) and second (1/m, rad/m^2) derivatives in the path variable s; (4,) each for one s, (N, 4) each for N values."""

    q: _F64
    dq_ds: _F64
    d2q_ds2: _F64

class Repaired(NamedTuple):
    """A repaired scenario and the list of its changes (dicts: index, name, field, old, new, reason, text)."""

    scenario: Scenario
    changes: List[Dict[str, Any]]

def tune_cascade_pd(
    robot: Robot, crossover: float = 260.0, phase_margin_deg: float = 72.0
) -> Gains:
    """Gains of eq (26) for each motor of robot: Gains(kp, kd), each a (4,) array
    (N m/rad, N m s/rad). Kp = w_c^2 J / cos(phi_m), Kd = w_c J tan(phi_m) - nu
    place the gain crossover of the loop (24) at crossover (rad/s) with
    phase margin phase_margin_deg (degrees, in (0, 90)). Raises
    InvalidInputError (field "kd") when the crossover is too low for the
    drum friction."""

@final
class CascadePD:
    """Feedforward + cascade PD controller (section 3, signs as in docs/model.md).

    tau = tau_ff - Kp (alpha* - alpha) + Kd alpha'            (damping "measured")
    tau = tau_ff - Kp (alpha* - alpha) - Kd (alpha*' - alpha')  (damping "error")

    feedforward "paper" (eq 19: end-effector inertia and gravity) or "full"
    (adds drum inertia and friction: the model's exact inverse dynamics);
    mass "known" (the reference's payload) or "nominal" (end-effector mass
    only). model is the controller's robot model; None uses the plant's.
    Bad mode strings raise InvalidInputError listing the choices.
    """

    def __new__(
        cls,
        kp: _Gain,
        kd: _Gain,
        feedforward: Literal["paper", "full"] = "paper",  # controller.feedforward
        damping: Literal["measured", "error"] = "measured",  # controller.damping
        mass: Literal["known", "nominal"] = "known",  # controller.mass
        model: Optional[Robot] = None,
    ) -> CascadePD:
        """kp (N m/rad, > 0) and kd (N m s/rad, >= 0): a float for every
        motor or a (4,) array."""
    @staticmethod
    def tuned(
        robot: Robot,
        crossover: float = 260.0,  # controller.crossover
        phase_margin_deg: float = 72.0,  # controller.phase_margin_deg
        *,
        feedforward: Literal["paper", "full"] = "paper",  # controller.feedforward
        damping: Literal["measured", "error"] = "measured",  # controller.damping
        mass: Literal["known", "nominal"] = "known",  # controller.mass
        model: Optional[Robot] = None,
    ) -> CascadePD:
        """The gains of eq (26) on each motor of robot, with the given modes."""
    @property
    def kp(self) -> _F64:
        """Proportional gains Kp, N m/rad, (4,)."""
    @property
    def kd(self) -> _F64:
        """Derivative gains Kd, N m s/rad, (4,)."""
    @property
    def feedforward(self) -> str:
        """"paper" or "full"."""
    @property
    def damping(self) -> str:
        """"measured" or "error"."""
    @property
    def mass(self) -> str:
        """"known" or "nominal"."""
    @property
    def model(self) -> Optional[Robot]:
        """The controller's robot model, or None (the plant's robot)."""

# ---- trajectories ----

_Times = Union[float, npt.ArrayLike]

@final
class Segment:
    """One pick-and-place segment from a to b: vertical rise, quintic blend,
    horizontal line, blend down, vertical descent (docs/trajectory.md)."""

    @property
    def duration(self) -> float:
        """Duration T, s."""
    @property
    def payload(self) -> float:
        """Payload mass carried, kg."""
    @property
    def time_law(self) -> str:
        """"cubic" or "quintic" (rules az and tension)."""
    @property
    def rule(self) -> str:
        """The rule that chose the duration: "az", "tension", "optimal", "taut",
        "level"."""
    @property
    def taut(self) -> Optional[Dict[str, float]]:
        """Rule taut's choice: floor_cap (N), window (s), closed_loop_min (N),
        optimal_duration (s); None for other rules."""
    @property
    def level(self) -> Optional[Dict[str, Any]]:
        """Rule level's verified choice: plant ("rigid" or "elastic"),
        stretch (slow-down factor), closed_loop_min (N, the segment alone
        after the payload step), unverified_duration (s); None when not
        verified."""
    @property
    def shaper(self) -> Optional[Dict[str, Any]]:
        """The input shaper of the time law: kind, frequency (Hz), length (s),
        amplitudes, times (s); None without one."""
    def path(self, s: _Times) -> PathPoint:
        """(Q, dQ/ds, d2Q/ds2) of the geometric path at s in [0, length] (m):
        (4,) each for a float, (N, 4) each for N values."""
    def at(self, t: _Times) -> Sample:
        """(q, qd, qdd) at time t (s from the segment start): (4,) each for a
        float, (N, 4) each for N times. Before 0 the start pose is held at
        rest, after T the end pose."""
    @property
    def start(self) -> _F64:
        """Start pose a, (4,)."""
    @property
    def end(self) -> _F64:
        """End pose b, (4,)."""
    @property
    def length(self) -> float:
        """Path length S, m."""
    @property
    def corners(self) -> Optional[_F64]:
        """Corner poses P1..P4, (4, 4), or None for a straight vertical move."""
    def sample(self, t: _Times) -> Sample:
        """The old name of at(t)."""

def plan_pick_place(
    robot: Robot,
    qa: _Array,
    qb: _Array,
    payload: float = 0.0,
    controller: Optional[CascadePD] = None,
    *,
    h0: float = 0.1,
    h1: float = 0.1,
    b0: float = 0.1,
    b1: float = 0.1,
    b2: float = 0.1,
    time_law: str = "cubic",
    rule: str = "az",
    az_min: float = -0.8 * 9.81,
    tension_min: float = 0.0,
    grid: float = 1e-3,
    samples: int = 1000,
    max_duration: float = 60.0,
    tension_max: Optional[float] = 20.0,
    torque_max: Optional[float] = None,
    shaper: str = "none",
    verify: str = "none",
    verify_min: float = 0.05,
) -> Segment:
    """Plans one segment from pose qa to qb carrying payload (kg), with the
    shortest duration on the grid (s) that keeps the reference Z
    acceleration >= az_min (m/s^2, rule "az") or every reference pair
    tension >= tension_min (N, rule "tension"), checked at samples + 1
    times; rule "optimal" is the time-optimal law with the reference
    tensions in [tension_min, tension_max] (and |tau| <= torque_max, N m);
    rule "taut" the shortest law whose closed-loop tensions with
    `controller` stay above tension_min (docs/planning.md); rule "level"
    the time-optimal law with the 8 cable tensions of the rigid level
    motion (the drum-given split) in [tension_min, tension_max]. h0, h1: minimum rise above a and descent to b; b0, b2:
    horizontal extents of the blends; b1: their height (m). An unknown
    option raises TypeError, a bad value InvalidInputError naming
    "planner.<option>"."""

@final
class Plan:
    """A planned sequence of segments: the reference of a closed-loop run."""

    @property
    def duration(self) -> float:
        """Total duration, s."""
    @property
    def names(self) -> List[str]:
        """Waypoint names, one more than the segments."""
    @property
    def waypoints(self) -> _F64:
        """Waypoint poses, (segments + 1, 4)."""
    @property
    def start_times(self) -> _F64:
        """Start time of each segment, s."""
    @property
    def segments(self) -> List[Segment]:
        """The segments."""
    def __len__(self) -> int: ...
    def sample_every(self, dt: float) -> Dict[str, _F64]:
        """The reference every dt s from 0 to the end, as a control loop at
        period dt sees it: a dict of arrays t (N,), q, qd, qdd (N, 4),
        payload (N,, kg) and segment (N,, int64). Size checked first."""
    def sample(self, dt: float) -> Dict[str, _F64]:
        """The old name of sample_every(dt)."""
    @property
    def verified_min_tension(self) -> Optional[float]:
        """Closed-loop minimum pair tension verified on the rigid plant (rule
        taut, or rule level with verify="rigid"), N."""
    @property
    def verified_min_cable_tension(self) -> Optional[float]:
        """Closed-loop minimum cable tension verified on the elastic plant
        (rule level with verify="elastic"), N."""
    @property
    def verified_plant(self) -> Optional[str]:
        """The plant the plan was verified on: "rigid", "elastic" or None."""
    def feasibility(
        self,
        robot: Robot,
        rules: bool = False,
        controller: Optional[CascadePD] = None,
        **planner_options: Any,
    ) -> Feasibility:
        """Static tensions at every waypoint (with the payload held there)
        and the lowest reference tension of every segment; with rules=True
        also each segment's duration under every rule."""

@final
class Feasibility:
    """Feasibility of a plan. str() is the printed report (it names every
    infeasible waypoint with its tensions); to_dict() gives the data."""

    @property
    def feasible(self) -> bool:
        """True when every waypoint tension and every segment's lowest
        reference tension is > 0."""
    @property
    def infeasible_waypoints(self) -> List[str]:
        """Names of the waypoints with a static pair tension <= 0."""
    def to_dict(self) -> Dict[str, Any]:
        """feasible; waypoints: index, name, q, payload (kg), tension (N, 4
        values), feasible, level_margin (N, the weakest of the 8 cables held
        level), level (no cable slack at rest); segments: index, from, to, duration (s), payload,
        min_tension (N), min_pair (0-based), min_time (s), min_az (m/s^2),
        min_az_time (s), level_margin (N, the lowest over the reference
        poses at the check times, held level at rest with the segment's
        payload), level_margin_q and level_margin_time (s) where it occurs,
        level (every pose along the segment can be held level)."""

@final
class Scenario:
    """A pick-and-place scenario: a start pose, moves carrying payloads,
    planner options and controller options."""

    @staticmethod
    def paper() -> Scenario:
        """Table 3 of the paper: Q0 -> 1a -> 1b -> ... -> 5b -> Q0, 11 segments."""
    @staticmethod
    def from_toml(path: _Path) -> Scenario:
        """Reads a scenario from a TOML file (docs/trajectory.md). A bad file
        raises ParseError naming the key and the line."""
    @staticmethod
    def from_toml_str(text: str) -> Scenario:
        """Parses a scenario from TOML text."""
    def plan(
        self, robot: Robot, controller: Optional[CascadePD] = None, **planner_options: Any
    ) -> Plan:
        """Plans every move with the scenario's planner options overridden by
        planner_options (as in plan_pick_place); controller for rule taut."""
    def repaired(
        self, robot: Robot, tension_min: float = 0.5, level: bool = False
    ) -> Repaired:
        """A copy whose every waypoint holds at rest with static tensions >=
        tension_min (N), and the changes (index, name, field, old, new,
        reason, text). level=True: every cable of the drum-given level split
        >= tension_min instead (Robot.level_margin)."""
    @property
    def names(self) -> List[str]:
        """Waypoint names."""
    @property
    def waypoints(self) -> _F64:
        """Waypoint poses, (moves + 1, 4)."""
    @property
    def payloads(self) -> List[float]:
        """Payload mass of every move, kg."""
    @property
    def moves(self) -> List[Dict[str, Any]]:
        """The moves: from, to (names), payload (kg)."""
    @property
    def planner(self) -> Dict[str, Any]:
        """The planner options."""
    @property
    def controller(self) -> Dict[str, Any]:
        """The controller options: kp, kd (None: tuned), crossover (rad/s),
        phase_margin_deg, feedforward, damping, mass."""
    def __len__(self) -> int: ...

# ---- workspace ----

def workspace(
    robot: Robot,
    x: _Times,
    y: _Times,
    z: _Times,
    payload: float = 0.0,
    tension_min: float = 0.0,
    tension_max: float = ...,
    search: Tuple[float, float] = ...,
    level: bool = False,
    level_delta: float = 0.0,
) -> Dict[str, Any]:
    """The static workspace on the grid x * y * z (m): feasible_fraction,
    yaw_width (nx, ny, nz, rad), feasible_at_zero (nx, ny, nz), x, y, z.
    With level=True also level_margin and level_capacity (nx, ny, nz, N) at
    yaw level_delta, level_fraction and capacity_fraction (>= tension_min)."""

# ---- closed loop ----

class _PlantObject(Protocol):
    """What a plant object passed as plant= must provide. Per control step
    the loop calls set_payload(kg) when the payload changes, then per
    substep, with tau the held torques ((4,), N m), tensions(tau) (the pair
    tensions at the current state under tau, N: those of the substep's
    start, as the rigid plant logs them) and then step(tau, 1); it reads
    pose() and drums() at the control instants. pose_rate() -> (4,) is
    optional: without it Q' is solved from the drum rates,
    A^T Q' = -r alpha'."""

    def set_payload(self, kg: float) -> None: ...
    def step(self, tau: _F64, n: int) -> None: ...
    def pose(self) -> Tuple[_Array, _Array]: ...
    def drums(self) -> Tuple[_Array, _Array]: ...
    def tensions(self, tau: _F64) -> _Array: ...

_Plant = Union[str, _PlantObject]
_Progress = Union[None, bool, Callable[[float], Any]]

# The option sets, from the core's schema (cspr._cspr.option_schema()).
# generated:option-sets
class _ControllerOptions(TypedDict, total=False):
    """The controller options (docs/options.md)."""

    kp: Optional[float]
    """Proportional gain Kp for every motor, N m/rad. Default: none (tuned)."""
    kd: Optional[float]
    """Derivative gain Kd for every motor, N m s/rad. Default: none (tuned)."""
    crossover: float
    """Gain crossover w_c for tuning, rad/s. Default 260."""
    phase_margin_deg: float
    """Phase margin phi_m for tuning, degrees. Default 72."""
    feedforward: Literal["paper", "full"]
    """Feedforward term. Default `paper`."""
    damping: Literal["measured", "error"]
    """Damping mode. Default `measured`."""
    mass: Literal["known", "nominal"]
    """Mass model. Default `known`."""

class _SimulationOptions(TypedDict, total=False):
    """The simulation options (docs/options.md)."""

    dt: float
    """Control period, s (> 0). Default 1e-3 (`DEFAULT_DT`)."""
    substeps: int
    """RK4 substeps per control period (>= 1). Default 1 (`DEFAULT_SUBSTEPS`, from the convergence study)."""
    on_slack: Literal["flag", "stop"]
    """What a run does when a pair goes slack: `flag` (record every slack interval and go on) or `stop` (at the first slack substep). Default `flag`."""
    slack_threshold: float
    """A pair is slack when its tension is at or below this, N (>= 0). Default 0."""

class _ModelErrorOptions(TypedDict, total=False):
    """The model_error options (docs/options.md)."""

    mass: float
    """End-effector mass error (> -1), dimensionless. Default 0. With mass model `known` the payload itself is known exactly."""
    inertia: float
    """Drum inertia J error, all drums (> -1), dimensionless. Default 0."""
    friction: float
    """Drum friction nu error, all drums (>= -1), dimensionless. Default 0."""

class _PlannerOptions(TypedDict, total=False):
    """The planner options (docs/options.md)."""

    h0: float
    """Minimum vertical rise above `a` before the first blend, m. Default 0.1."""
    h1: float
    """Minimum vertical descent to `b` after the second blend, m. Default 0.1."""
    b0: float
    """Horizontal extent of the first blend, m. Default 0.1."""
    b1: float
    """Height of both blends, m. Default 0.1."""
    b2: float
    """Horizontal extent of the second blend, m. Default 0.1."""
    time_law: Literal["cubic", "quintic"]
    """Time law. Default `cubic`."""
    rule: Literal["az", "tension", "optimal", "taut", "level"]
    """Duration rule. Default `az`."""
    az_min: float
    """Lowest reference Z acceleration allowed by rule `az`, m/s^2 (< 0). Default -0.8 * 9.81."""
    tension_min: float
    """Lowest pair tension allowed by rules `tension`, `optimal` and `taut`, and lowest cable tension of the level motion allowed by rule `level`, N. Default 0."""
    grid: float
    """Durations are multiples of this, s. Default 1e-3."""
    samples: int
    """A candidate duration is checked at `samples + 1` equally spaced times of the segment (the same fractions `t / T` for every candidate), and so is the feasibility report. Default 1000."""
    max_duration: float
    """Longest duration tried, s; planning fails beyond. Default 60, at most `MAX_DURATION`."""
    tension_max: Optional[float]
    """Highest pair tension allowed by rules `optimal` and `taut` (highest cable tension of the level motion for rule `level`), N. Default `DEFAULT_TENSION_MAX`. Rules `optimal`, `taut` and `level` need it or `torque_max`: with neither, stopping at the end of a downward move takes no time (an unbounded upward pull), and the optimum depends on the grid."""
    torque_max: Optional[float]
    """Highest drum torque magnitude `|tau_i|` allowed by rules `optimal`, `taut` and `level`, N m, with the drum inertia and friction terms included. Default none (unbounded)."""
    shaper: Literal["none", "zv", "zvd", "ei"]
    """Input shaper of the time law of rules `optimal` and `level` (`none`, `zv`, `zvd`, `ei`), at the lowest drum-visible natural frequency along each segment (`trajectory::shaper`). Default `none`."""
    verify: Literal["none", "rigid", "elastic"]
    """Closed-loop verification of rule `level` (`none`, `rigid`, `elastic`; `trajectory::verify`). Default `none`."""
    verify_min: float
    """Lowest closed-loop tension the verification accepts, N (a cable on the elastic plant, a pair on the rigid one; >= 0). Default 0.05."""
# /generated:option-sets

_Controller = Union[CascadePD, _ControllerOptions, None]

@final
class SimResult:
    """A closed-loop run: arrays with one row per control step t_k = k dt."""

    t: _F64
    """Time, s, (N,)."""
    q: _F64
    """Plant pose Q, (N, 4)."""
    qd: _F64
    """Plant pose rate Q', (N, 4)."""
    q_ref: _F64
    """Reference pose Q*, (N, 4)."""
    alpha: _F64
    """Measured drum angles, rad, (N, 4)."""
    alpha_ref: _F64
    """Reference drum angles IK(Q*) of the controller's model, rad, (N, 4)."""
    tau: _F64
    """Torques held over each step, N m, (N, 4)."""
    tau_ff: _F64
    """Feedforward part of tau, N m, (N, 4)."""
    tau_fb: _F64
    """Feedback part of tau, N m, (N, 4)."""
    tension: _F64
    """Pair tensions, the minimum over the step's substeps, N, (N, 4)."""
    payload: _F64
    """Payload carried by the plant, kg, (N,)."""
    segment: npt.NDArray[np.int64]
    """Segment index, (N,)."""
    final_time: float
    """End of the last control step run, s."""
    @property
    def roll_pitch(self) -> Optional[_F64]:
        """Roll and pitch (N, 2), rad, of a run on the elastic plant; else None."""
    @property
    def cable_tension(self) -> Optional[_F64]:
        """Cable tensions (N, 4, 2), N (pair, [upper, lower]), of a run on the
        elastic plant; else None."""
    @property
    def final_state(self) -> State:
        """Plant state State(q, qd) at final_time."""
    @property
    def stopped(self) -> Optional[Dict[str, Any]]:
        """With on_slack="stop": time (s), pair (0-based), tension (N) and
        segment of the first slack substep; else None."""
    def summary(self) -> Dict[str, Any]:
        """overall and segments (list): steps, duration (s), max_error_x/y/z
        (m), max_error_delta (rad), max_error_3d (m), min_tension and
        max_tension (N), slack_time (s), min_ref_accel_z (m/s^2),
        slack_intervals (pair, start, end, min_tension, segment); stopped;
        dt; substeps; slack_threshold (N; also as tension_min)."""
    def report(self, names: Optional[List[str]] = None) -> str:
        """The summary as a text table: a row per segment (labelled by the
        waypoint names when given) and overall, errors in mm and degrees,
        tensions in N; the slack intervals; where the run stopped."""
    def __len__(self) -> int: ...

def simulate(
    robot: Robot,
    scenario: Union[Scenario, Plan],
    controller: _Controller = None,
    dt: float = 0.001,  # simulation.dt
    substeps: int = 1,  # simulation.substeps
    on_slack: Literal["flag", "stop"] = "flag",  # simulation.on_slack
    slack_threshold: float = 0.0,  # simulation.slack_threshold
    tension_min: Optional[float] = None,
    progress: _Progress = None,
    plant: Optional[_Plant] = "cspr",
    **planner_options: Any,
) -> SimResult:
    """Closed-loop run of a scenario (planned here, tension_min and
    planner_options overriding its planner options) or a plan on robot.
    controller: a CascadePD, a dict of controller options over the
    scenario's, or None (the scenario's controller options; the defaults
    for a plan). on_slack: "flag" or "stop". slack_threshold (N): a pair at
    or below it is slack. tension_min (N): the planner's bound for
    rule="tension" (pair tensions) or rule="level" (the 8 cable tensions).
    progress: called with the fraction done, last 1.0
    (True: a line on stderr). plant: "cspr" (rigid model, run without the
    GIL), "mujoco" (cspr.mujoco.MujocoPlant, timestep dt / substeps;
    ImportError when not installed) or a PlantObject. Options of the wrong
    type raise TypeError, bad values InvalidInputError, both naming
    "simulation.<name>" (see option_schema())."""

def track(
    robot: Union[Robot, CableRobot],
    q_ref: _Array,
    qd_ref: _Array,
    qdd_ref: _Array,
    payload: _Payload,
    controller: _Controller = None,
    dt: float = 0.001,  # simulation.dt
    substeps: int = 1,  # simulation.substeps
    q0: Optional[_Array] = None,
    qd0: Optional[_Array] = None,
    on_slack: Literal["flag", "stop"] = "flag",  # simulation.on_slack
    slack_threshold: float = 0.0,  # simulation.slack_threshold
    tension_min: Optional[float] = None,
    progress: _Progress = None,
    plant: Optional[_Plant] = "cspr",
    segment: Optional[npt.ArrayLike] = None,
    settle: Optional[bool] = None,
    pretension: Optional[bool] = None,
) -> Union[SimResult, TrackResult]:
    """Closed-loop tracking of a reference sampled at dt: q_ref, qd_ref,
    qdd_ref (N, 4), payload (kg, float or (N,)), segment (N,) ints. The
    plant starts at q0 (default: the first reference pose) and qd0
    (default: at rest); a plant object starts in its own state. controller
    as in simulate() (None: the default controller options). tension_min:
    the former name of slack_threshold (DeprecationWarning).

    With a CableRobot: its elastic plant (plant "elastic"), controller a
    ComputedTorque (default) or a WinchPD, q_ref (N, P), qd_ref and qdd_ref
    (N, n) (cspr.move makes them), payload a float, substeps default 10,
    settle (default True: at rest at the elastic equilibrium near the
    first reference pose), pretension (default False: the winches at the
    angles that stretch the cables to the closed-form tensions there);
    returns a cspr.general.TrackResult. A reference sample without a
    feasible tension distribution is refused before the run
    (InfeasibleError with margin and pose)."""

@final
class ComputedTorque:
    """Computed-torque control with tension distribution for a CableRobot
    (docs/control_general.md): task-space PD (kp 1/s^2, kd 1/s, a float or
    (n,)), feedforward M q''* + C + G, the tension distribution of method,
    winch torques r sum f - J alpha''* - nu alpha'* with a PD on the winch
    angles (winch_kp N m/rad, winch_kd N m s/rad). measure: "pose" or
    "winches" (the pose estimated by forward kinematics)."""
    def __new__(
        cls,
        robot: CableRobot,
        kp: Optional[_Payload] = None,
        kd: Optional[_Payload] = None,
        method: str = "min_norm",
        measure: Literal["pose", "winches"] = "pose",
        stretch_compensation: bool = True,
        winch_kp: Optional[_Payload] = None,
        winch_kd: Optional[_Payload] = None,
    ) -> ComputedTorque: ...
    @property
    def gains(self) -> tuple[_F64, _F64]: ...
    @property
    def winch_gains(self) -> tuple[_F64, _F64]: ...
    @property
    def method(self) -> str: ...
    @property
    def measure(self) -> str: ...
    def torques(
        self, state: _Array, pose: _Array, twist: _Array, accel: _Array, payload: float = 0.0
    ) -> _F64:
        """The winch torques (k,) of one step (a fresh controller)."""

@final
class WinchPD:
    """Joint-space PD on the winch angles of a CableRobot with the statics
    feedforward (kp N m/rad, kd N m s/rad, a float or (k,))."""
    def __new__(
        cls,
        robot: CableRobot,
        kp: Optional[_Payload] = None,
        kd: Optional[_Payload] = None,
        method: str = "min_norm",
    ) -> WinchPD: ...
    @property
    def gains(self) -> tuple[_F64, _F64]: ...
    @property
    def method(self) -> str: ...
    def torques(
        self, state: _Array, pose: _Array, twist: _Array, accel: _Array, payload: float = 0.0
    ) -> _F64:
        """The winch torques (k,) of one step (a fresh controller)."""

def move(
    robot: CableRobot,
    pose_a: _Array,
    pose_b: _Array,
    duration: float,
    law: Literal["quintic", "cubic", "linear"] = "quintic",
    dt: float = 0.001,
) -> Dict[str, _F64]:
    """Pose-to-pose move of a CableRobot's platform (straight line, slerp)
    on law, sampled every dt: t (N,), q (N, P), qd (N, n), qdd (N, n)."""

def simulate_batch(
    robot: Robot,
    runs: List[Dict[str, Any]],
    threads: Optional[int] = None,
    progress: _Progress = True,
    logs: bool = False,
    plant: Optional[str] = "cspr",
    lanes: bool = True,
) -> Dict[str, Any]:
    """Many closed-loop runs of robot (the plant, rigid model) in parallel,
    without the GIL. Each run is a dict of simulate() keyword arguments
    (scenario: Scenario or Plan, default Scenario.paper(); controller; the
    simulation options dt, substeps, on_slack, slack_threshold; planner
    options, tension_min among them) and variations: payloads (kg, one per
    object of the scenario), model_error (dict of relative errors "mass",
    "inertia", "friction" of the controller's model), the controller
    options kp, kd, crossover, phase_margin_deg, feedforward, damping, mass
    (instead of controller), q0_offset (4,) added to the initial pose. {}
    is simulate(robot, Scenario.paper()).

    threads: worker threads (None: one per core); the results do not depend
    on it. progress: as in simulate(): True (a line on stderr), False/None,
    or a callable taking the fraction done (last 1.0); cspr.simulate_batch,
    with or without client=, also calls a callable that requires two
    positional arguments with (runs finished, total) (cspr.sim.takes_counts). logs: also return "logs", a
    list of SimResult (None for a failed run). lanes: True (default)
    advances four runs at once per thread, one per SIMD lane (runs on the
    rigid plant; elastic runs go one at a time beside them); False one run
    at a time; the results are the same bit for bit.

    Returns arrays with one row per run: max_error (N, 4), max_error_3d,
    min_tension, max_tension, slack_time, slack_intervals, steps, stopped,
    stop_time, final_time, error (message of a failed run, else ""); NaN
    where a run failed. A bad run dict raises before anything runs, naming
    runs[i] and the key. Ctrl-C stops after the runs under way and raises
    KeyboardInterrupt saying how many runs finished.

    plant: "cspr" (rigid, default) or "elastic" (the 6-DOF elastic-cable
    plant from the elastic equilibrium of the first reference pose; no
    q0_offset), for the runs without their own "plant" key. Also returned:
    plant per run, max_roll and max_pitch (rad), lowest_frequency (Hz),
    cable_slack_intervals; NaN and 0 for the rigid runs. Logs of elastic
    runs have roll_pitch and cable_tension."""

def simd() -> str:
    """The instruction-set level of the hot paths: "baseline" or
    "x86-64-v3" (AVX2 + FMA), from the CPU and CSPR_SIMD (auto, baseline,
    x86-64-v3). Raises InvalidInputError naming CSPR_SIMD for a bad value."""
    ...

def option_schema() -> Dict[str, Dict[str, Dict[str, Any]]]:
    """The option sets and their fields, from the core's schema: group ->
    field -> {"type": "float" | "int" | "bool" | "str", "choices": list or
    None, "nullable", "default", "doc"} (and "minimum" for integers)."""

def _csv_rows(rows: _F64) -> str:
    """The CSV lines of the 2-D float array `rows`, each number as repr()
    writes it (logfile.write_csv writes log.csv with it)."""

def _paper_constants() -> Dict[str, Union[float, List[float]]]:
    """The paper's constants (cspr.paper reads them): FIG6_Q0, FIG6_TAU0,
    FIG6_TAU_STEP, FIG6_TAU, EQ30_KP, EQ30_KD, CROSSOVER, PHASE_MARGIN_DEG."""

# --- elastic-cable plant (docs/elastic.md) ---
class ElasticEquilibrium(NamedTuple):
    """Elastic equilibrium: position (3,) m, rotation (3, 3) EE to world, cable
    tensions (4, 2) N (pair, [upper, lower]), holding torques (4,) N m, and
    roll_pitch (2,) rad, how far the end-effector tilts (R = R_z R_y(pitch)
    R_x(roll)): about 1e-5 rad where the pose can be held level, more where
    level_margin < 0 and a cable goes slack."""

    position: _F64
    rotation: _F64
    tensions: _F64
    torques: _F64
    roll_pitch: _F64

@final
class ElasticPlant:
    """The elastic, tension-only plant (docs/elastic.md): of the paper's
    robot from a Robot (the method names of MujocoPlant), or of any cable
    robot from a CableRobot (pose (P,), tensions (m,), winches (k,))."""
    def __new__(
        cls,
        robot: Union[Robot, CableRobot],
        q0: Any,
        payload: float = 0.0,
        timestep: float = 1e-4,
        settle: bool = True,
        hold_winches: bool = False,
    ) -> ElasticPlant: ...
    def state(self) -> Any: ...
    def set_state(self, x: Any) -> None: ...
    def step(self, tau: Any, n: int = 1) -> None: ...
    def pose(self) -> Any:
        """(q (4,), roll_pitch (2,)) for a Robot; the pose (P,) for a CableRobot."""
    def drums(self) -> tuple[Any, Any]: ...
    def winches(self) -> tuple[Any, Any]: ...
    def pose_rate(self) -> Any: ...
    def tensions(self, tau: Any = None) -> Any: ...
    def pair_tensions(self, tau: Any = None) -> Any: ...
    def cable_tensions(self, tau: Any = None) -> Any: ...
    def set_payload(self, kg: float) -> None: ...
    def hold_drums(self, hold: bool = True) -> None: ...
    def hold_winches(self, hold: bool = True) -> None: ...
    def holding_torques(self) -> Any: ...
    def energy(self) -> float: ...
    def highest_frequency(self) -> float: ...
    def natural_frequencies(self) -> Any: ...
    @property
    def timestep(self) -> float: ...
    @property
    def time(self) -> float: ...

TENSION_METHODS: Tuple[str, ...]
"""The tension-distribution methods: closed_form, improved_closed_form,
min_norm, max_min (docs/statics.md)."""

def distribute(
    wrench_matrix: _Array,
    wrench: _Array,
    f_min: _Payload,
    f_max: _Payload,
    method: str = "min_norm",
) -> _F64:
    """The cable tensions (N) that hold `wrench` with the wrench matrix
    (W f + wrench = 0) within f_min <= f <= f_max, by `method` (one of
    TENSION_METHODS). wrench_matrix (n, m) or (N, n, m); wrench (n,) or
    (N, n); f_min, f_max a float or (m,). Returns (m,) or (N, m). Raises
    InfeasibleError where no tensions are found, SingularError where W W^T
    is singular (closed forms)."""

def max_min_margin(
    wrench_matrix: _Array,
    wrench: _Array,
    f_min: _Payload,
    f_max: _Payload,
) -> Union[float, _F64]:
    """The max-min margin (N): the largest t with W f + wrench = 0 and
    f_min + t <= f <= f_max; >= 0 iff a feasible distribution exists. A
    float, or (N,) for a batch. +inf where t is unbounded: an f_max of inf
    with cables that can pretension each other."""

def wrench_feasible(
    robot: Any,
    poses: _Array,
    wrench: Optional[_Array] = None,
    payload: float = 0.0,
    method: str = "max_min",
    f_min: Optional[_Payload] = None,
    f_max: Optional[_Payload] = None,
) -> Tuple[Any, Any]:
    """Wrench feasibility of the poses of a CableRobot: (feasible (N,),
    margin (N,)), or two scalars for one pose. With max_min or min_norm the
    margin is the max-min margin (feasible iff >= 0); with a closed form,
    the margin of its tensions (+inf where unbounded, as in max_min_margin).
    wrench=None: gravity with `payload` (kg)."""

class _Hull(TypedDict):
    volume: float
    surface: float
    vertices: _F64
    triangles: npt.NDArray[np.int64]
    center: _F64
    center_feasible: bool

def workspace_hull(
    robot: Any,
    center: _Array,
    method: str = "closed_form",
    f_min: Optional[_Payload] = None,
    f_max: Optional[_Payload] = None,
    wrench: Optional[_Array] = None,
    subdivisions: int = 3,
    tol: float = 1e-4,
    payload: float = 0.0,
    orientation: Optional[_Array] = None,
    search_max: float = 12.0,
) -> _Hull:
    """The hull of a CableRobot's wrench-feasible workspace around `center`
    (3,) at constant orientation, by ray bisection (docs/statics.md): volume
    (m^3), surface (m^2), vertices (V, 3), triangles (T, 3)."""
