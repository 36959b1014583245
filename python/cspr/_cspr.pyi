"""Type stubs of the compiled module cspr._cspr (re-exported by cspr)."""

import os
from typing import Any, ClassVar, Dict, List, Optional, Tuple, Union, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "ConvergenceError",
    "CsprError",
    "ExistingFileError",
    "FileError",
    "InvalidInputError",
    "MissingFileError",
    "ParseError",
    "Robot",
    "SingularError",
    "__version__",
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
    """An iteration (forward kinematics) did not converge."""

class FileError(CsprError, OSError):
    """A file could not be read or written."""

class MissingFileError(FileError, FileNotFoundError):
    """The file does not exist."""

class ExistingFileError(FileError, FileExistsError):
    """The file exists and overwriting was not asked for."""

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
        """Pair tensions T, N. A value <= 0 means the pair is slack."""
    def holding_torques(self, q: _Array, payload: _Payload = 0.0) -> _F64:
        """Holding torques (statics) at pose q with the payload, N m."""
    def inverse_dynamics(self, q: _Array, qd: _Array, qdd: _Array, payload: _Payload = 0.0) -> _F64:
        """Inverse dynamics tau(q, q', q'', payload), N m."""
    def energy(self, q: _Array, qd: _Array, payload: _Payload = 0.0) -> Union[float, _F64]:
        """Mechanical energy 1/2 q'^T M q' + 1/2 J |alpha'|^2 + m g z, J: a float or (N,)."""
    def rk4_step(
        self, q: _Array, qd: _Array, tau: _Array, h: float, payload: _Payload = 0.0
    ) -> Tuple[_F64, _F64]:
        """One classical RK4 step of size h (s) with tau held constant: (q_next, qd_next)."""
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]
    def __reduce__(self) -> Tuple[Any, Tuple[str]]: ...
