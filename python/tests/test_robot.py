"""cspr.Robot from Python: the paper's numbers, derivative and inverse checks,
batches, files, and typed errors for every bad input."""

import math
import pickle

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

import cspr


def _box(*bounds):
    return st.tuples(*(st.floats(lo, hi) for lo, hi in bounds)).map(np.array)


#: Workspace poses [x, y, z, delta] (m, rad).
poses = _box((0.15, 1.05), (0.2, 1.0), (0.1, 0.9), (-0.6, 0.6))
#: Pose rates (m/s, rad/s).
rates = _box(*[(-2.0, 2.0)] * 4)


# ---------------------------------------------------------------- paper numbers


def test_home_lengths_equal_eq3(robot):
    eq3 = 0.5 * math.sqrt(
        (robot.frame_width - robot.ee_width) ** 2
        + (robot.frame_length - robot.ee_length) ** 2
        + (robot.frame_height - robot.ee_height) ** 2
    )
    assert_allclose(robot.home_lengths, [eq3] * 4, rtol=0, atol=1e-12)
    assert_allclose(robot.home_lengths, [0.8958236] * 4, rtol=0, atol=5e-8)
    assert_allclose(robot.cable_lengths(robot.home), robot.home_lengths, rtol=0, atol=1e-15)
    assert_allclose(robot.motor_angles(robot.home), np.zeros(4), rtol=0, atol=1e-15)


def test_paper_parameters(robot):
    assert (robot.frame_width, robot.frame_length, robot.frame_height) == (1.2, 1.2, 1.2)
    assert (robot.ee_width, robot.ee_length, robot.ee_height) == (0.1, 0.2, 0.2)
    assert robot.mass == 1.0
    assert_allclose(robot.inertia_z, (0.1**2 + 0.2**2) / 12.0, rtol=1e-15)
    assert_array_equal(robot.drum_inertia, [2.6e-4] * 4)
    assert_array_equal(robot.drum_friction, [2.1e-2] * 4)
    assert_array_equal(robot.drum_radius, [0.075] * 4)
    assert robot.gravity == 9.81
    assert_array_equal(robot.home, [0.6, 0.6, 0.6, 0.0])
    assert len(robot.pairs) == 4
    assert robot.pairs[0]["exit_upper"] == [0.0, 0.0, 1.2]
    assert robot.pairs[2]["attach_lower"] == [0.05, 0.1, -0.1]


def test_equal_tensions_at_centre(robot):
    q = np.array([0.6, 0.6, 0.6, 0.0])
    tau = robot.holding_torques(q)
    t = robot.cable_tensions(q, np.zeros(4), tau)
    assert_allclose(t, [4.394] * 4, rtol=0, atol=5e-4)
    assert_allclose(t, [t[0]] * 4, rtol=1e-12)
    # Statics: the cable wrench A T balances gravity, and nothing accelerates.
    a = robot.structure_matrix(q)
    assert_allclose(a @ t, [0.0, 0.0, robot.mass * robot.gravity, 0.0], atol=1e-12)
    assert_allclose(robot.forward_dynamics(q, np.zeros(4), tau), np.zeros(4), atol=1e-12)


def test_holding_torque_paper_pose(robot):
    tau = robot.holding_torques([0.6, 0.6, 0.2, 0.0])
    assert_allclose(tau, [0.238559] * 4, rtol=0, atol=5e-7)
    # A payload adds its weight: the torque scales with the total mass.
    tau_p = robot.holding_torques([0.6, 0.6, 0.2, 0.0], payload=0.5)
    assert_allclose(tau_p, tau * 1.5, rtol=1e-12)


# ------------------------------------------------------- derivatives and inverses


@given(q=poses)
def test_structure_matrix_is_minus_length_gradient(robot, q):
    # Duality: dL_i/dq_j = -A[j, i], by central differences.
    h = 1e-6
    e = np.eye(4) * h
    dl = (robot.cable_lengths(q + e) - robot.cable_lengths(q - e)) / (2 * h)  # row j: dL/dq_j
    assert_allclose(dl, -robot.structure_matrix(q), rtol=0, atol=1e-8)


@given(q=poses, qd=rates)
def test_structure_matrix_dot_matches_time_difference(robot, q, qd):
    h = 1e-6
    fd = (robot.structure_matrix(q + qd * h) - robot.structure_matrix(q - qd * h)) / (2 * h)
    assert_allclose(robot.structure_matrix_dot(q, qd), fd, rtol=0, atol=1e-7)


@given(q=poses, qd=rates)
def test_motor_rates_are_time_derivative_of_angles(robot, q, qd):
    h = 1e-6
    fd = (robot.motor_angles(q + qd * h) - robot.motor_angles(q - qd * h)) / (2 * h)
    assert_allclose(robot.motor_rates(q, qd), fd, rtol=0, atol=1e-7)


@given(q=poses)
def test_forward_kinematics_inverts_motor_angles(robot, q):
    alpha = robot.motor_angles(q)
    assert_allclose(robot.forward_kinematics(alpha), q, rtol=0, atol=1e-9)


def test_forward_kinematics_batch_and_guess(robot, states):
    q = states[0]
    alpha = robot.motor_angles(q)
    assert_allclose(robot.forward_kinematics(alpha), q, rtol=0, atol=1e-9)
    # Seeded at the answer, Newton stops at once.
    assert_array_equal(robot.forward_kinematics(alpha, guess=q), q)


def test_inverse_dynamics_inverts_forward_dynamics(robot, states):
    q, qd, tau = states
    payload = np.linspace(0.0, 0.5, len(q))
    qdd = robot.forward_dynamics(q, qd, tau, payload)
    assert_allclose(robot.inverse_dynamics(q, qd, qdd, payload), tau, rtol=1e-10, atol=1e-12)
    # The tensions satisfy the end-effector equation M q'' = A T + w_g.
    t = robot.cable_tensions(q, qd, tau, payload)
    m = robot.mass + payload
    mdiag = np.stack([m, m, m, robot.inertia_z + 0 * m], axis=1)
    weight = np.stack([0 * m, 0 * m, -m * robot.gravity, 0 * m], axis=1)
    a = robot.structure_matrix(q)
    assert_allclose(mdiag * qdd, np.einsum("nij,nj->ni", a, t) + weight, rtol=0, atol=1e-10)


def _run(robot, q0, tau, t_end, h):
    q, qd = q0, np.zeros(4)
    for _ in range(round(t_end / h)):
        q, qd = robot.rk4_step(q, qd, tau, h)
    return np.concatenate([q, qd])


def test_rk4_error_falls_16x_when_h_halves(robot):
    q0 = np.array([0.6, 0.6, 0.6, 0.0])
    tau = robot.holding_torques(q0) + np.array([0.02, -0.01, 0.015, 0.0])
    reference = _run(robot, q0, tau, 0.2, 1e-4)
    errors = [np.abs(_run(robot, q0, tau, 0.2, h) - reference).max() for h in (4e-3, 2e-3, 1e-3)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(13.0 < r < 19.0 for r in ratios), (errors, ratios)


def test_rk4_holds_at_rest_and_energy_never_rises_without_torque(robot):
    q = np.array([0.6, 0.6, 0.2, 0.0])
    q1, qd1 = robot.rk4_step(q, np.zeros(4), robot.holding_torques(q), 1e-3)
    assert_allclose(q1, q, atol=1e-12)
    assert_allclose(qd1, np.zeros(4), atol=1e-12)
    # tau = 0: the power -tau . alpha' - nu |alpha'|^2 is <= 0.
    qd = np.zeros(4)
    q = np.array([0.6, 0.6, 0.6, 0.0])
    energy = [robot.energy(q, qd)]
    for _ in range(100):
        q, qd = robot.rk4_step(q, qd, np.zeros(4), 1e-3)
        energy.append(robot.energy(q, qd))
    drops = np.diff(energy)
    assert drops.max() <= 1e-12, drops.max()
    assert energy[0] - energy[-1] > 1e-3


# ------------------------------------------------------------------------ batches


def test_batch_results_equal_per_row_results(robot, states):
    q, qd, tau = states
    payload = np.linspace(0.0, 0.3, len(q))
    qdd = robot.forward_dynamics(q, qd, tau, payload)
    calls = {
        "cable_lengths": ((q,), 4),
        "cable_vectors": ((q,), (4, 3)),
        "motor_angles": ((q,), 4),
        "motor_rates": ((q, qd), 4),
        "structure_matrix": ((q,), (4, 4)),
        "structure_matrix_dot": ((q, qd), (4, 4)),
        "forward_kinematics": ((robot.motor_angles(q),), 4),
        "forward_dynamics": ((q, qd, tau, payload), 4),
        "cable_tensions": ((q, qd, tau, payload), 4),
        "holding_torques": ((q, payload), 4),
        "inverse_dynamics": ((q, qd, qdd, payload), 4),
        "energy": ((q, qd, payload), ()),
    }
    for name, (args, shape) in calls.items():
        method = getattr(robot, name)
        batch = method(*args)
        inner = shape if isinstance(shape, tuple) else (shape,)
        assert batch.shape == (len(q),) + inner, name
        rows = np.array([method(*(a[k] for a in args)) for k in range(len(q))])
        assert_array_equal(batch, rows, err_msg=name)
    q1, qd1 = robot.rk4_step(q, qd, tau, 1e-3, payload)
    for k in range(len(q)):
        a, b = robot.rk4_step(q[k], qd[k], tau[k], 1e-3, payload[k])
        assert_array_equal(q1[k], a)
        assert_array_equal(qd1[k], b)


def test_single_arguments_broadcast_against_batches(robot, states):
    q, qd, tau = states
    t = robot.cable_tensions(q, np.zeros(4), tau[0], 0.1)
    for k in range(len(q)):
        assert_array_equal(t[k], robot.cable_tensions(q[k], np.zeros(4), tau[0], 0.1))
    # A batch of payloads alone makes a batch.
    hold = robot.holding_torques(q[0], np.array([0.0, 0.2]))
    assert hold.shape == (2, 4)
    assert_array_equal(hold[1], robot.holding_torques(q[0], 0.2))
    # Lists and integer arrays are accepted; an empty batch gives an empty result.
    assert_array_equal(robot.cable_lengths([0.6, 0.6, 0.6, 0]), robot.home_lengths)
    assert robot.cable_lengths(np.zeros((0, 4))).shape == (0, 4)
    assert isinstance(robot.energy(q[0], qd[0]), float)


# -------------------------------------------------------------- files and objects


def test_toml_and_json_round_trip_through_files(robot, tmp_path):
    for ext, load in (("toml", cspr.Robot.from_toml), ("json", cspr.Robot.from_json)):
        path = tmp_path / f"robot.{ext}"
        robot.to_file(path)
        assert load(path) == robot
        assert load(str(path)) == robot
    assert (tmp_path / "robot.toml").read_text() == robot.to_toml()
    assert (tmp_path / "robot.json").read_text() == robot.to_json()
    assert cspr.Robot.from_toml_str(robot.to_toml()) == robot
    assert cspr.Robot.from_json_str(robot.to_json()) == robot


def test_to_file_never_overwrites_unless_asked(robot, tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text("keep me")
    with pytest.raises(cspr.ExistingFileError) as info:
        robot.to_file(path)
    assert isinstance(info.value, FileExistsError)
    assert isinstance(info.value, cspr.CsprError)
    assert str(path) in str(info.value)
    assert path.read_text() == "keep me"
    robot.to_file(path, overwrite=True)
    assert cspr.Robot.from_toml(path) == robot
    with pytest.raises(cspr.InvalidInputError, match="path"):
        robot.to_file(tmp_path / "robot.yaml")
    with pytest.raises(cspr.FileError):
        robot.to_file(tmp_path / "no-such-dir" / "robot.json")


def test_dict_pickle_equality_and_repr(robot):
    d = robot.to_dict()
    assert cspr.Robot.from_dict(d) == robot
    d["end_effector"]["mass"] = 2.0
    heavy = cspr.Robot.from_dict(d)
    assert heavy != robot
    assert heavy.mass == 2.0
    assert_allclose(heavy.holding_torques(robot.home), 2 * robot.holding_torques(robot.home), rtol=1e-12)
    assert pickle.loads(pickle.dumps(robot)) == robot
    assert pickle.loads(pickle.dumps(heavy)) == heavy
    assert repr(robot).startswith("Robot(frame=(1.2, 1.2, 1.2) m")
    assert cspr.Robot.paper() == robot


# ------------------------------------------------------------------------- errors


def test_exception_hierarchy():
    assert issubclass(cspr.InvalidInputError, cspr.CsprError)
    assert issubclass(cspr.InvalidInputError, ValueError)
    assert issubclass(cspr.ParseError, cspr.InvalidInputError)
    assert issubclass(cspr.SingularError, cspr.CsprError)
    assert issubclass(cspr.ConvergenceError, cspr.CsprError)
    assert issubclass(cspr.FileError, cspr.CsprError)
    assert issubclass(cspr.FileError, OSError)
    assert issubclass(cspr.MissingFileError, FileNotFoundError)
    assert issubclass(cspr.ExistingFileError, FileExistsError)
    for cls in (cspr.SingularError, cspr.ConvergenceError, cspr.FileError):
        assert not issubclass(cls, ValueError)
    assert cspr.CsprError.__module__ == "cspr"


# (method, argument names) for every array argument of every method.
SIGNATURES = {
    "cable_lengths": ("q",),
    "cable_vectors": ("q",),
    "motor_angles": ("q",),
    "motor_rates": ("q", "qd"),
    "structure_matrix": ("q",),
    "structure_matrix_dot": ("q", "qd"),
    "forward_kinematics": ("alpha", "guess"),
    "forward_dynamics": ("q", "qd", "tau"),
    "cable_tensions": ("q", "qd", "tau"),
    "holding_torques": ("q",),
    "inverse_dynamics": ("q", "qd", "qdd"),
    "energy": ("q", "qd"),
    "rk4_step": ("q", "qd", "tau"),
}


def _good_args(robot, name):
    q = np.array([0.5, 0.6, 0.4, 0.1])
    values = {"q": q, "qd": np.full(4, 0.1), "tau": robot.holding_torques(q),
              "qdd": np.zeros(4), "alpha": robot.motor_angles(q), "guess": robot.home}
    kwargs = {arg: values[arg] for arg in SIGNATURES[name]}
    if name == "rk4_step":
        kwargs["h"] = 1e-3
    return kwargs


@pytest.mark.parametrize("name", sorted(SIGNATURES))
def test_good_arguments_work(robot, name):
    out = getattr(robot, name)(**_good_args(robot, name))
    assert np.all(np.isfinite(out))


@pytest.mark.parametrize("name", sorted(SIGNATURES))
@pytest.mark.parametrize("bad_shape", [(3,), (5,), (2, 3), (2, 2, 4), ()])
def test_wrong_shape_names_the_argument(robot, name, bad_shape):
    for arg in SIGNATURES[name]:
        kwargs = _good_args(robot, name)
        kwargs[arg] = np.zeros(bad_shape)
        expected = f"{arg} must have shape (4,) or (N, 4), got {bad_shape}"
        with pytest.raises(cspr.InvalidInputError) as info:
            getattr(robot, name)(**kwargs)
        assert isinstance(info.value, ValueError)
        assert str(info.value) == expected
        assert info.value.field == arg


@pytest.mark.parametrize("name", sorted(SIGNATURES))
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_argument_is_an_error_naming_it(robot, name, bad):
    for arg in SIGNATURES[name]:
        kwargs = _good_args(robot, name)
        kwargs[arg] = kwargs[arg].copy()
        kwargs[arg][2] = bad
        with pytest.raises(cspr.InvalidInputError, match=rf"`{arg}\[2\]` must be finite"):
            getattr(robot, name)(**kwargs)
        # In a batch the entry is named by row and column.
        kwargs[arg] = np.stack([_good_args(robot, name)[arg]] * 3)
        kwargs[arg][1, 3] = bad
        with pytest.raises(cspr.InvalidInputError, match=rf"`{arg}\[1, 3\]` must be finite"):
            getattr(robot, name)(**kwargs)


@pytest.mark.parametrize("name", ["forward_dynamics", "cable_tensions", "holding_torques",
                                  "inverse_dynamics", "energy", "rk4_step"])
def test_bad_payload_is_an_error(robot, name):
    kwargs = _good_args(robot, name)
    method = getattr(robot, name)
    assert np.all(np.isfinite(method(**kwargs, payload=0.25)))
    for bad, message in ((np.nan, "`payload` must be finite"), (-0.1, "`payload` must be >= 0"),
                         (np.array([0.1, -1.0]), r"`payload\[1\]` must be >= 0"),
                         (np.array([0.1, np.inf]), r"`payload\[1\]` must be finite")):
        with pytest.raises(cspr.InvalidInputError, match=message):
            method(**kwargs, payload=bad)
    with pytest.raises(cspr.InvalidInputError, match=r"payload must be a float or have shape \(N,\), got \(2, 2\)"):
        method(**kwargs, payload=np.zeros((2, 2)))


def test_other_bad_arguments(robot):
    q = np.array([0.5, 0.6, 0.4, 0.1])
    z = np.zeros(4)
    for h, message in ((0.0, "`h` must be > 0"), (-1e-3, "`h` must be > 0"), (np.nan, "`h` must be finite")):
        with pytest.raises(cspr.InvalidInputError, match=message):
            robot.rk4_step(q, z, z, h)
    with pytest.raises(cspr.InvalidInputError, match="q has 3 rows but qd has 2"):
        robot.motor_rates(np.tile(q, (3, 1)), np.zeros((2, 4)))
    with pytest.raises(TypeError, match="q must be an array of floats, got None"):
        robot.cable_lengths(None)
    with pytest.raises(cspr.InvalidInputError, match="q must be an array of floats"):
        robot.cable_lengths([[0.1, 0.2], [0.3]])
    with pytest.raises(cspr.InvalidInputError, match="`tol` must be > 0"):
        robot.forward_kinematics(z, tol=0.0)
    with pytest.raises(cspr.InvalidInputError, match="invalid `max_iter` = 0"):
        robot.forward_kinematics(z, max_iter=0)


def test_forward_kinematics_errors(robot):
    alpha = robot.motor_angles([0.2, 0.3, 0.2, 0.4])
    with pytest.raises(cspr.ConvergenceError, match="did not converge in 2 iterations"):
        robot.forward_kinematics(alpha, max_iter=2)
    # In a batch the failing row is named.
    with pytest.raises(cspr.ConvergenceError, match="^row 1: ") as info:
        robot.forward_kinematics(np.stack([np.zeros(4), alpha]), max_iter=2)
    assert info.value.row == 1
    # The lengths of a pose above the exits are reachable only outside the frame.
    above = np.array([0.6, 0.6, 1.5, 0.0])
    with pytest.raises(cspr.InvalidInputError, match="outside the frame"):
        robot.forward_kinematics(robot.motor_angles(above), guess=above)


def test_degenerate_pose_raises_instead_of_nan(robot):
    # A robot with dyadic dimensions, so that a pose can put the attachment of
    # pair 0 exactly on its frame exit: zero cable length, no unit vector.
    d = robot.to_dict()
    d["frame"] = {"width": 1.0, "length": 1.0, "height": 1.0}
    d["end_effector"].update(width=0.125, length=0.25, height=0.25)
    corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
    signs = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
    for pair, (cx, cy), (sx, sy) in zip(d["pairs"], corners, signs):
        pair.update(exit_upper=[cx, cy, 1.0], exit_lower=[cx, cy, 0.75],
                    attach_upper=[sx * 0.0625, sy * 0.125, 0.125],
                    attach_lower=[sx * 0.0625, sy * 0.125, -0.125])
    dyadic = cspr.Robot.from_dict(d)
    q = np.array([0.0625, 0.125, 0.875, 0.0])
    assert dyadic.cable_lengths(q)[0] == 0.0
    for method, args in ((dyadic.structure_matrix, (q,)), (dyadic.holding_torques, (q,)),
                         (dyadic.forward_dynamics, (q, np.zeros(4), np.zeros(4))),
                         (dyadic.rk4_step, (q, np.zeros(4), np.zeros(4), 1e-3))):
        with pytest.raises(cspr.SingularError, match=r"^singular .* at pose q = \[0.0625, 0.125, 0.875, 0.0\]"):
            method(*args)


def test_bad_files(robot, tmp_path):
    with pytest.raises(cspr.MissingFileError) as info:
        cspr.Robot.from_toml(tmp_path / "missing.toml")
    assert isinstance(info.value, FileNotFoundError)
    assert "missing.toml" in str(info.value)
    assert info.value.errno == 2

    text = robot.to_toml()
    mass_line = text.splitlines().index("mass = 1.0") + 1
    cases = {
        "heavy.toml": (text.replace("mass = 1.0", 'mass = "heavy"'), cspr.ParseError,
                       f"TOML parse error at line {mass_line}"),
        "nogravity.toml": (text.replace("gravity = 9.81\n", ""), cspr.ParseError, "gravity"),
        "zero.toml": (text.replace("mass = 1.0", "mass = 0.0"), cspr.InvalidInputError,
                      r"`end_effector.mass` must be > 0, got 0"),
        "negative.toml": (text.replace("mass = 1.0", "mass = -2.0"), cspr.InvalidInputError,
                          r"`end_effector.mass` must be > 0, got -2"),
        "nan.toml": (text.replace("mass = 1.0", "mass = nan"), cspr.InvalidInputError,
                     r"`end_effector.mass` must be finite, got NaN"),
        "radius.toml": (text.replace("radius = 0.075", "radius = -0.075", 1), cspr.InvalidInputError,
                        r"`drums\[0\].radius` must be > 0"),
    }
    for name, (content, exc, message) in cases.items():
        path = tmp_path / name
        path.write_text(content)
        with pytest.raises(exc, match=message) as info:
            cspr.Robot.from_toml(path)
        assert isinstance(info.value, ValueError), name
    bad_json = tmp_path / "bad.json"
    bad_json.write_text(robot.to_json().replace('"mass": 1.0', '"mass": -1.0'))
    with pytest.raises(cspr.InvalidInputError, match="end_effector.mass") as info:
        cspr.Robot.from_json(bad_json)
    assert info.value.field == "end_effector.mass"
    bad_json.write_text("{ not json")
    with pytest.raises(cspr.ParseError, match="JSON parse error at line 1"):
        cspr.Robot.from_json(bad_json)


def test_bad_geometry_in_dict_is_named(robot):
    d = robot.to_dict()
    d["pairs"][2]["exit_upper"] = d["pairs"][1]["exit_upper"]
    d["pairs"][2]["exit_lower"] = d["pairs"][1]["exit_lower"]
    with pytest.raises(cspr.InvalidInputError, match=r"pairs\[1\].exit_upper.*pairs\[2\].exit_upper"):
        cspr.Robot.from_dict(d)
    d = robot.to_dict()
    d["pairs"][0]["attach_lower"][2] = -0.05
    with pytest.raises(cspr.InvalidInputError, match="pair 0: cables do not form a vertical parallelogram"):
        cspr.Robot.from_dict(d)
    d = robot.to_dict()
    d["end_effector"]["length"] = 0.1
    for pair in d["pairs"]:
        for key in ("attach_upper", "attach_lower"):
            pair[key][1] = math.copysign(0.05, pair[key][1])
    with pytest.raises(cspr.InvalidInputError, match="yaw is uncontrollable"):
        cspr.Robot.from_dict(d)
