"""Every public function and method of ``cspr._cspr`` on hostile input.

:data:`CALLS` holds one valid call of each public callable, by name. For
each of its arguments, hypothesis replaces that one argument with a value of
a bad input class (NaN, inf, negative, zero, huge, tiny; strings, bytes,
bools, complex, containers, objects; wrong shapes) and the call must either
return finite numbers or raise a typed error (TypeError, ValueError or a
cspr.CsprError) with a message, never another exception, a crash or a NaN.
``test_every_public_callable_is_covered`` fails when a public callable has no
entry, so that a new binding cannot escape the check. (Inputs that could make
a call allocate without bound run under a memory cap in test_api_fuzz.py.)
"""

import inspect
import math
import pathlib

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import cspr  # noqa: E402

from conftest import SHORT  # noqa: E402
ROBOT = cspr.Robot.paper()
Q = np.array([0.6, 0.6, 0.5, 0.0])
TAU = ROBOT.holding_torques(Q)
SCENARIO = cspr.Scenario.from_toml_str(SHORT)
PLAN = SCENARIO.plan(ROBOT)
SEGMENT = cspr.plan_pick_place(ROBOT, [0.55, 0.6, 0.45, 0.05], [0.65, 0.62, 0.47, -0.05])
RESULT = cspr.simulate(ROBOT, SCENARIO)
REF = PLAN.sample_every(1e-3)
N = len(REF["t"])

#: The typed errors a bad input may raise.
TYPED = (TypeError, ValueError, cspr.CsprError)

#: One value of each bad input class.
BAD = [
    math.nan, math.inf, -math.inf, -1.0, 0.0, 1e308, -1e-300, 5e-324, 10**30, -(10**30),
    "0.1", "q", b"1", True, False, 1 + 2j, None, [], [1.0], [math.nan] * 4, {"a": 1}, object(),
    np.full(4, np.nan), np.zeros(3), np.zeros((2, 3)), np.zeros((1, 1, 4)), np.array(["a"] * 4),
    np.ma.masked_array(np.zeros(4), mask=[1, 0, 0, 0]), np.datetime64("2026-01-01"),
    10**400, -(10**400), np.bool_(True), np.float64(np.nan), np.int64(-3), np.float32(1e30),
]


#: IPAnema 1 and a pose of it.
CABLE = cspr.CableRobot.builtin("ipanema1")
CABLE_POSE = np.array([0.1, 0.2, 1.0, 1.0, 0.0, 0.0, 0.0])

#: A planar point mass on three cables that all pull upwards (no cable
#: pretensions the others, so the max-min margin is finite without f_max).
PLANAR_W = np.array([[-0.6, 0.0, 0.6], [0.8, 1.0, 0.8]])
_DATA = pathlib.Path(__file__).resolve().parents[2] / "crates" / "cspr-core" / "data"


def elastic_plant():
    return cspr.ElasticPlant(ROBOT, Q)


#: A point mass on four elastic cables, its winches held.
POINT4 = cspr.CableRobot.builtin("point4").with_cables(ea=1e4, ca=1.0)


def general_plant():
    return cspr.ElasticPlant(POINT4, POINT4.home, hold_winches=True)


#: The same robot with free winches, and a short move of it.
POINT4_FREE = POINT4.with_winches(radius=0.02, inertia=1e-3, friction=0.0)
MOVE = {"robot": POINT4_FREE, "pose_a": POINT4.home, "pose_b": POINT4.home + [0.01, 0.0, 0.01],
        "duration": 0.05, "law": "quintic", "dt": 1e-3}
STEP = {"state": general_plant().state(), "pose": POINT4.home, "twist": np.zeros(3),
        "accel": np.zeros(3), "payload": 0.1}


#: name -> (a factory of the callable, the keyword arguments of a valid call).
#: Factories make a fresh object where the call changes its state.
CALLS = {
    "CableRobot.paper": (lambda: cspr.CableRobot.paper, {}),
    "CableRobot.builtin": (lambda: cspr.CableRobot.builtin, {"name": "point4"}),
    "CableRobot.builtins": (lambda: cspr.CableRobot.builtins, {}),
    "CableRobot.from_caspr": (
        lambda: cspr.CableRobot.from_caspr,
        {
            "bodies_xml": str(_DATA / "caspr" / "Example_point_XZ_bodies.xml"),
            "cables_xml": str(_DATA / "caspr" / "Example_point_XZ_cables.xml"),
            "cable_set": "4_cables",
        },
    ),
    "CableRobot.from_wirex": (
        lambda: cspr.CableRobot.from_wirex, {"path": str(_DATA / "wirex" / "IPAnema.wcrfx")}
    ),
    "CableRobot.from_file": (lambda: cspr.CableRobot.from_file, {"path": "cable_robot.toml"}),
    "CableRobot.from_toml_str": (lambda: cspr.CableRobot.from_toml_str, {"text": CABLE.to_toml()}),
    "CableRobot.from_json_str": (lambda: cspr.CableRobot.from_json_str, {"text": CABLE.to_json()}),
    "CableRobot.from_robot": (lambda: cspr.CableRobot.from_robot, {"robot": ROBOT}),
    "CableRobot.with_cables": (lambda: CABLE.with_cables, {"ea": 2e5, "ca": 10.0}),
    "CableRobot.with_winches": (
        lambda: CABLE.with_winches, {"radius": 0.05, "inertia": 0.05, "friction": 0.01}
    ),
    "move": (lambda: cspr.move, MOVE),
    "ComputedTorque": (
        lambda: cspr.ComputedTorque,
        {"robot": POINT4_FREE, "kp": 100.0, "kd": 20.0, "method": "min_norm", "measure": "pose",
         "stretch_compensation": True, "winch_kp": 1.0, "winch_kd": 0.1},
    ),
    "ComputedTorque.torques": (lambda: cspr.ComputedTorque(POINT4_FREE).torques, STEP),
    "WinchPD": (
        lambda: cspr.WinchPD,
        {"robot": POINT4_FREE, "kp": 1.0, "kd": 0.1, "method": "min_norm"},
    ),
    "WinchPD.torques": (lambda: cspr.WinchPD(POINT4_FREE).torques, STEP),
    "CableRobot.to_toml": (lambda: CABLE.to_toml, {}),
    "CableRobot.to_json": (lambda: CABLE.to_json, {}),
    "CableRobot.cable_lengths": (lambda: CABLE.cable_lengths, {"pose": CABLE_POSE}),
    "CableRobot.wrench_matrix": (lambda: CABLE.wrench_matrix, {"pose": CABLE_POSE}),
    "CableRobot.gravity_wrench": (
        lambda: CABLE.gravity_wrench, {"pose": CABLE_POSE, "payload": 0.5}
    ),
    "CableRobot.forward_kinematics": (
        lambda: CABLE.forward_kinematics,
        {"lengths": CABLE.cable_lengths(CABLE_POSE), "guess": CABLE.home, "tol": 1e-12, "max_iter": 50},
    ),
    "Robot.paper": (lambda: cspr.Robot.paper, {}),
    "Robot.from_toml": (lambda: cspr.Robot.from_toml, {"path": "robot.toml"}),
    "Robot.from_json": (lambda: cspr.Robot.from_json, {"path": "robot.json"}),
    "Robot.from_toml_str": (lambda: cspr.Robot.from_toml_str, {"text": ROBOT.to_toml()}),
    "Robot.from_json_str": (lambda: cspr.Robot.from_json_str, {"text": ROBOT.to_json()}),
    "Robot.from_dict": (lambda: cspr.Robot.from_dict, {"params": ROBOT.to_dict()}),
    "Robot.to_toml": (lambda: ROBOT.to_toml, {}),
    "Robot.to_json": (lambda: ROBOT.to_json, {}),
    "Robot.to_dict": (lambda: ROBOT.to_dict, {}),
    "Robot.to_file": (lambda: ROBOT.to_file, {"path": "out.toml", "overwrite": True}),
    "Robot.cable_vectors": (lambda: ROBOT.cable_vectors, {"q": Q}),
    "Robot.cable_lengths": (lambda: ROBOT.cable_lengths, {"q": Q}),
    "Robot.motor_angles": (lambda: ROBOT.motor_angles, {"q": Q}),
    "Robot.structure_matrix": (lambda: ROBOT.structure_matrix, {"q": Q}),
    "Robot.motor_rates": (lambda: ROBOT.motor_rates, {"q": Q, "qd": np.ones(4)}),
    "Robot.structure_matrix_dot": (lambda: ROBOT.structure_matrix_dot, {"q": Q, "qd": np.ones(4)}),
    "Robot.forward_kinematics": (
        lambda: ROBOT.forward_kinematics,
        {"alpha": ROBOT.motor_angles(Q), "guess": Q, "tol": 1e-12, "max_iter": 50},
    ),
    "Robot.forward_dynamics": (
        lambda: ROBOT.forward_dynamics, {"q": Q, "qd": np.zeros(4), "tau": TAU, "payload": 0.1}
    ),
    "Robot.cable_tensions": (
        lambda: ROBOT.cable_tensions, {"q": Q, "qd": np.zeros(4), "tau": TAU, "payload": 0.1}
    ),
    "Robot.pair_tensions": (
        lambda: ROBOT.pair_tensions, {"q": Q, "qd": np.zeros(4), "tau": TAU, "payload": 0.1}
    ),
    "Robot.holding_torques": (lambda: ROBOT.holding_torques, {"q": Q, "payload": 0.1}),
    "Robot.inverse_dynamics": (
        lambda: ROBOT.inverse_dynamics, {"q": Q, "qd": np.zeros(4), "qdd": np.ones(4), "payload": 0.1}
    ),
    "Robot.energy": (lambda: ROBOT.energy, {"q": Q, "qd": np.ones(4), "payload": 0.1}),
    "Robot.rk4_step": (
        lambda: ROBOT.rk4_step, {"q": Q, "qd": np.zeros(4), "tau": TAU, "h": 1e-3, "payload": 0.0}
    ),
    "Robot.yaw_range": (
        lambda: ROBOT.yaw_range,
        {"xyz": Q[:3], "payload": 0.1, "tension_min": 0.0, "tension_max": 20.0, "search": (-1.0, 1.0)},
    ),
    "Robot.elastic_equilibrium": (lambda: ROBOT.elastic_equilibrium, {"q": Q, "payload": 0.1}),
    "Robot.natural_frequencies": (lambda: ROBOT.natural_frequencies, {"q": Q, "payload": 0.1}),
    "Robot.level_split": (lambda: ROBOT.level_split, {"q": Q, "payload": 0.1}),
    "Robot.level_margin": (lambda: ROBOT.level_margin, {"q": Q, "payload": 0.1}),
    "Robot.level_capacity": (lambda: ROBOT.level_capacity, {"q": Q, "payload": 0.1}),
    "tune_cascade_pd": (
        lambda: cspr.tune_cascade_pd, {"robot": ROBOT, "crossover": 260.0, "phase_margin_deg": 72.0}
    ),
    "CascadePD": (
        lambda: cspr.CascadePD,
        {"kp": 40.0, "kd": 0.15, "feedforward": "full", "damping": "error", "mass": "nominal",
         "model": ROBOT},
    ),
    "CascadePD.tuned": (
        lambda: cspr.CascadePD.tuned,
        {"robot": ROBOT, "crossover": 200.0, "phase_margin_deg": 60.0, "feedforward": "paper",
         "damping": "measured", "mass": "known", "model": ROBOT},
    ),
    "plan_pick_place": (
        lambda: cspr.plan_pick_place,
        {"robot": ROBOT, "qa": [0.55, 0.6, 0.45, 0.05], "qb": [0.65, 0.62, 0.47, -0.05],
         "payload": 0.1, "controller": None, "h0": 0.02, "b1": 0.02, "rule": "tension",
         "grid": 1e-3, "samples": 200, "time_law": "quintic"},
    ),
    "Segment.path": (lambda: SEGMENT.path, {"s": 0.5 * SEGMENT.length}),
    "Segment.at": (lambda: SEGMENT.at, {"t": np.array([0.0, 0.1])}),
    "Segment.sample": (lambda: SEGMENT.sample, {"t": 0.1}),
    "Scenario.paper": (lambda: cspr.Scenario.paper, {}),
    "Scenario.from_toml": (lambda: cspr.Scenario.from_toml, {"path": "scenario.toml"}),
    "Scenario.from_toml_str": (lambda: cspr.Scenario.from_toml_str, {"text": SHORT}),
    "Scenario.plan": (lambda: SCENARIO.plan, {"robot": ROBOT, "controller": None, "samples": 200}),
    "Scenario.repaired": (
        lambda: SCENARIO.repaired, {"robot": ROBOT, "tension_min": 0.2, "level": False}
    ),
    "Plan.sample_every": (lambda: PLAN.sample_every, {"dt": 1e-2}),
    "Plan.sample": (lambda: PLAN.sample, {"dt": 1e-2}),
    "Plan.feasibility": (lambda: PLAN.feasibility, {"robot": ROBOT, "rules": False}),
    "Feasibility.to_dict": (lambda: PLAN.feasibility(ROBOT).to_dict, {}),
    "workspace": (
        lambda: cspr.workspace,
        {"robot": ROBOT, "x": [0.4, 0.6], "y": [0.6], "z": [0.3], "payload": 0.1,
         "tension_min": 0.0, "tension_max": 20.0, "search": (-1.0, 1.0), "level": True,
         "level_delta": 0.1},
    ),
    "simulate": (
        lambda: cspr.simulate,
        {"robot": ROBOT, "scenario": SCENARIO, "controller": None, "dt": 1e-3, "substeps": 2,
         "on_slack": "flag", "slack_threshold": 0.0, "progress": None, "plant": "cspr"},
    ),
    "track": (
        lambda: cspr.track,
        {"robot": ROBOT, "q_ref": REF["q"], "qd_ref": REF["qd"], "qdd_ref": REF["qdd"],
         "payload": 0.2, "controller": None, "dt": 1e-3, "substeps": 1, "q0": REF["q"][0],
         "qd0": np.zeros(4), "on_slack": "flag", "slack_threshold": 0.0, "progress": None,
         "plant": "cspr", "segment": np.zeros(N, dtype=np.int64)},
    ),
    "simulate_batch": (
        lambda: cspr.simulate_batch,
        {"robot": ROBOT, "runs": [{"scenario": SCENARIO, "payloads": [0.1]},
                                  {"scenario": SCENARIO, "plant": "elastic"}],
         "threads": 1, "progress": False, "logs": False, "plant": "cspr"},
    ),
    "SimResult.summary": (lambda: RESULT.summary, {}),
    "SimResult.report": (lambda: RESULT.report, {"names": SCENARIO.names}),
    "ElasticPlant": (
        lambda: cspr.ElasticPlant,
        {"robot": ROBOT, "q0": Q, "payload": 0.1, "timestep": 1e-4, "settle": True},
    ),
    "ElasticPlant.state": (lambda: elastic_plant().state, {}),
    "ElasticPlant.set_state": (lambda: elastic_plant().set_state, {"x": elastic_plant().state()}),
    "ElasticPlant.step": (lambda: elastic_plant().step, {"tau": TAU, "n": 3}),
    "ElasticPlant.pose": (lambda: elastic_plant().pose, {}),
    "ElasticPlant.drums": (lambda: elastic_plant().drums, {}),
    "ElasticPlant.tensions": (lambda: elastic_plant().tensions, {"tau": TAU}),
    "ElasticPlant.pair_tensions": (lambda: elastic_plant().pair_tensions, {"tau": TAU}),
    "ElasticPlant.cable_tensions": (lambda: elastic_plant().cable_tensions, {"tau": TAU}),
    "ElasticPlant.pose_rate": (lambda: elastic_plant().pose_rate, {}),
    "ElasticPlant.set_payload": (lambda: elastic_plant().set_payload, {"kg": 0.1}),
    "ElasticPlant.hold_drums": (lambda: elastic_plant().hold_drums, {"hold": True}),
    "ElasticPlant.holding_torques": (lambda: elastic_plant().holding_torques, {}),
    "ElasticPlant.energy": (lambda: elastic_plant().energy, {}),
    "ElasticPlant.highest_frequency": (lambda: elastic_plant().highest_frequency, {}),
    "ElasticPlant.winches": (lambda: general_plant().winches, {}),
    "ElasticPlant.hold_winches": (lambda: general_plant().hold_winches, {"hold": True}),
    "ElasticPlant.natural_frequencies": (lambda: general_plant().natural_frequencies, {}),
    "simd": (lambda: cspr.simd, {}),
    "distribute": (
        lambda: cspr.distribute,
        {"wrench_matrix": PLANAR_W, "wrench": [0.0, -9.81], "f_min": 1.0, "f_max": 100.0,
         "method": "min_norm"},
    ),
    "wrench_feasible": (
        lambda: cspr.wrench_feasible,
        {"robot": CABLE, "poses": CABLE_POSE, "wrench": None, "payload": 0.5,
         "method": "max_min", "f_min": 1.0, "f_max": 100.0},
    ),
    "workspace_hull": (
        lambda: cspr.workspace_hull,
        {"robot": CABLE, "center": [0.0, 0.0, 1.0], "method": "closed_form", "f_min": 1.0,
         "f_max": 10.0, "wrench": np.zeros(6), "subdivisions": 1, "tol": 1e-2, "payload": 0.0,
         "orientation": [1.0, 0.0, 0.0, 0.0], "search_max": 4.0},
    ),
    "CableRobot.tension_distribution": (
        lambda: CABLE.tension_distribution,
        {"pose": CABLE_POSE, "wrench": np.zeros(6), "method": "min_norm", "f_min": 1.0,
         "f_max": 100.0, "payload": 0.5},
    ),
    "CableRobot.max_min_tension": (
        lambda: CABLE.max_min_tension,
        {"pose": CABLE_POSE, "wrench": None, "payload": 0.5},
    ),
    "CableRobot.mass_matrix": (
        lambda: CABLE.mass_matrix, {"pose": CABLE_POSE, "payload": 0.5}
    ),
    "CableRobot.forward_dynamics": (
        lambda: CABLE.forward_dynamics,
        {"pose": CABLE_POSE, "twist": np.full(6, 0.1), "forces": np.full(8, 20.0),
         "wrench": np.zeros(6), "payload": 0.5},
    ),
    "CableRobot.inverse_dynamics": (
        lambda: CABLE.inverse_dynamics,
        {"pose": CABLE_POSE, "twist": np.full(6, 0.1), "accel": np.full(6, 0.1),
         "method": "min_norm", "f_min": 1.0, "f_max": 1000.0, "wrench": np.zeros(6),
         "payload": 0.5},
    ),
    "CableRobot.step": (
        lambda: CABLE.step,
        {"pose": CABLE_POSE, "twist": np.full(6, 0.1), "forces": np.full(8, 20.0),
         "h": 1e-3, "wrench": np.zeros(6), "payload": 0.5},
    ),
    "CableRobot.energy": (
        lambda: CABLE.energy,
        {"pose": CABLE_POSE, "twist": np.full(6, 0.1), "payload": 0.5},
    ),
    "max_min_margin": (
        lambda: cspr.max_min_margin,
        {"wrench_matrix": PLANAR_W, "wrench": [0.0, -9.81], "f_min": 1.0, "f_max": 100.0},
    ),
    "option_schema": (lambda: cspr.option_schema, {}),
}

#: Arguments that take any object and are not numbers (a file name, a
#: report's names) are still fed the bad values; these take any Python
#: value by design, so only "no crash and typed or finite" is checked.
CASES = [(name, arg) for name, (_, kw) in CALLS.items() for arg in kw]


def finite(x):
    """Whether every number in a result (array, tuple, dict, list) is finite."""
    if isinstance(x, (tuple, list)):
        return all(finite(v) for v in x)
    if isinstance(x, dict):
        if "stop_time" in x and "stopped" in x:
            # simulate_batch's table: stop_time is NaN exactly for the runs
            # that did not stop (numpy's missing value), finite for the others.
            stop, stopped = np.asarray(x["stop_time"]), np.asarray(x["stopped"])
            if not np.array_equal(np.isnan(stop), ~stopped):
                return False
            x = {k: v for k, v in x.items() if k != "stop_time"}
        if "plant" in x:
            # ... and the elastic plant's columns are NaN exactly for rigid runs.
            rigid = np.asarray(x["plant"]) != "elastic"
            for k in ("max_roll", "max_pitch", "lowest_frequency"):
                if not np.array_equal(np.isnan(np.asarray(x[k])), rigid):
                    return False
            x = {k: v for k, v in x.items() if k not in ("max_roll", "max_pitch", "lowest_frequency")}
        return all(finite(v) for v in x.values())
    if x is None or isinstance(x, (str, bytes, bool)):
        return True
    try:
        a = np.asarray(x)
    except Exception:  # an object of cspr: checked by its own methods
        return True
    return a.dtype.kind not in "fc" or bool(np.isfinite(a).all())


def public_callables():
    """Qualified names of the public functions, classes and methods."""
    out = set()
    for name in cspr._cspr.__all__:
        if name.startswith("_"):
            continue
        obj = getattr(cspr._cspr, name)
        if inspect.isclass(obj):
            if issubclass(obj, (BaseException, tuple)):
                continue  # exceptions and named tuples of results
            if obj.__text_signature__ is not None:
                out.add(name)  # constructible from Python
            out |= {f"{name}.{k}" for k, v in vars(obj).items()
                    if not k.startswith("_") and callable(v)}
        elif callable(obj):
            out.add(name)
    return out


@pytest.fixture(autouse=True, scope="module")
def in_a_scratch_folder(tmp_path_factory):
    """File-taking calls read and write in a folder of their own."""
    folder = tmp_path_factory.mktemp("api")
    (folder / "robot.toml").write_text(ROBOT.to_toml())
    (folder / "robot.json").write_text(ROBOT.to_json())
    (folder / "scenario.toml").write_text(SHORT)
    (folder / "cable_robot.toml").write_text(CABLE.to_toml())
    mp = pytest.MonkeyPatch()
    mp.chdir(folder)
    yield folder
    mp.undo()


def test_every_public_callable_is_covered():
    missing = public_callables() - set(CALLS)
    assert not missing, f"no entry in CALLS for {sorted(missing)}"
    assert not set(CALLS) - public_callables()


def valid_call(calls, name):
    """Makes the valid call `name` of `calls`: its output is finite."""
    make, kw = calls[name]
    out = make()(**kw)
    assert finite(out), f"{name} returned non-finite {out!r}"


#: The calls whose documented answer may be infinite: a max-min margin is
#: +inf where it is unbounded (an f_max of inf with cables that can
#: pretension each other) and -inf where no f <= f_max holds the wrench
#: (their docstrings say so).
INFINITE_MARGIN = {"max_min_margin", "wrench_feasible"}


def documented_margin(name, out):
    """Whether `out` of `name` is a margin (or (feasible, margin)) with no
    NaN whose infinities are the documented ones: feasible iff >= 0."""
    if name not in INFINITE_MARGIN:
        return False
    feasible, margin = out if isinstance(out, tuple) else (None, out)
    margin = np.asarray(margin, dtype=float)
    if np.isnan(margin).any():
        return False
    return feasible is None or bool(np.all(np.asarray(feasible) == (margin >= 0)))


def hostile_call(calls, name, arg, bad, typed=TYPED):
    """The call `name` of `calls` with argument `arg` replaced by `bad`:
    a typed error with a message, or finite output (or a documented
    unbounded margin)."""
    make, kw = calls[name]
    f = make()
    try:
        out = f(**{**kw, arg: bad})
    except typed as e:
        assert str(e), f"{name}({arg}={bad!r}): {type(e).__name__} without a message"
        return
    assert finite(out) or documented_margin(name, out), \
        f"{name}({arg}={bad!r}) returned non-finite {out!r}"


@pytest.mark.parametrize("name", list(CALLS))
def test_the_valid_call_works(name):
    valid_call(CALLS, name)


@pytest.mark.parametrize("name, arg", CASES)
@settings(max_examples=len(BAD), deadline=None, suppress_health_check=list(HealthCheck))
@given(bad=st.sampled_from(BAD))
def test_each_bad_class_gives_a_typed_error_or_finite_output(name, arg, bad):
    hostile_call(CALLS, name, arg, bad)


#: The arguments whose valid value is a real number (int or float, not a
#: bool): each must refuse a bool, name itself for an int beyond the float
#: range, and take a numpy scalar of its value.
SCALARS = [(name, arg) for name, (_, kw) in CALLS.items() for arg, v in kw.items()
           if isinstance(v, (int, float)) and not isinstance(v, bool)]


def test_every_scalar_argument_is_listed():
    names = {name for name, _ in SCALARS}
    assert {"ElasticPlant", "Robot.yaw_range", "workspace", "simulate_batch", "track",
            "Scenario.repaired", "plan_pick_place"} <= names, names


@pytest.mark.parametrize("name, arg", SCALARS)
@pytest.mark.parametrize("flag", [True, False, np.bool_(True)])
def test_bools_are_refused_for_every_scalar_argument(name, arg, flag):
    make, kw = CALLS[name]
    with pytest.raises(TypeError):
        make()(**{**kw, arg: flag})


@pytest.mark.parametrize("name, arg", SCALARS)
@pytest.mark.parametrize("sign", [1, -1])
def test_a_huge_int_names_its_argument(name, arg, sign):
    make, kw = CALLS[name]
    try:
        out = make()(**{**kw, arg: sign * 10**400})
    except OverflowError as e:  # a bare OverflowError names nothing
        pytest.fail(f"{name}({arg}=10**400): OverflowError {e}")
    except TYPED as e:
        assert arg in str(e) or getattr(e, "field", None) == arg, f"{name}({arg}): {e}"
        return
    assert finite(out), f"{name}({arg}=10**400) returned non-finite {out!r}"


@pytest.mark.parametrize("name, arg", SCALARS)
def test_numpy_scalars_are_taken_as_their_value(name, arg):
    make, kw = CALLS[name]
    v = kw[arg]
    scalar = np.int64(v) if isinstance(v, int) else np.float64(v)
    out = make()(**{**kw, arg: scalar})
    assert finite(out), f"{name}({arg}={scalar!r}) returned non-finite {out!r}"
