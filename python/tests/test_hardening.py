"""Hostile input (docs/robustness.md): bounds checked before the work,
Ctrl-C, panics, singular poses, the frame box, numbers taken only as
numbers, overflow, exact files. The cases that could allocate run in a
subprocess under a memory cap."""

import pathlib

import datetime
import re
import importlib.util
import json
import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import cspr

# The subprocess's address space cap: far below what the refused requests
# would need (tens to hundreds of GB), above what an import and a short run use.
MEMORY_CAP = 3 << 30

from conftest import SHORT  # noqa: E402


@pytest.fixture(scope="module")
def robot():
    return cspr.Robot.paper()


def run_capped(body: str, timeout: float = 120) -> subprocess.CompletedProcess:
    """Runs `body` in a fresh interpreter whose address space is capped at
    MEMORY_CAP: an allocation of the refused size would fail there (abort
    or MemoryError) instead of passing unnoticed."""
    script = textwrap.dedent(
        f"""
        import resource
        resource.setrlimit(resource.RLIMIT_AS, ({MEMORY_CAP}, {MEMORY_CAP}))
        import cspr
        SHORT = {SHORT!r}
        """
    ) + textwrap.dedent(body)
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=timeout)


def assert_ok(p: subprocess.CompletedProcess) -> str:
    assert p.returncode == 0, (p.stdout, p.stderr)
    return p.stdout


# ---- bounds before the work ----

@pytest.mark.parametrize("dt", [1e-9, 3e-8, 1e-12])
def test_simulate_refuses_a_log_too_large(dt):
    out = assert_ok(run_capped(f"""
        try:
            cspr.simulate(cspr.Robot.paper(), cspr.Scenario.from_toml_str(SHORT), dt={dt!r})
        except cspr.InvalidInputError as e:
            print(e.field, "|", e)
    """))
    field, message = out.strip().split(" | ")
    assert field == "dt"
    assert "bytes of log" in message or "control steps" in message, message


@pytest.mark.parametrize("dt", [1e-17, 1e-18, 1e-19, 1e-300, 5e-324])
def test_a_step_count_that_would_wrap_is_refused(dt):
    out = assert_ok(run_capped(f"""
        try:
            r = cspr.simulate(cspr.Robot.paper(), cspr.Scenario.from_toml_str(SHORT), dt={dt!r})
            print("ran", len(r))
        except cspr.InvalidInputError as e:
            print(e.field, "|", e)
    """))
    assert out.startswith("dt | ") and "control steps" in out, out


def test_batch_logs_are_refused_before_allocating():
    out = assert_ok(run_capped("""
        runs = [{"scenario": cspr.Scenario.from_toml_str(SHORT), "dt": 2e-8}] * 3
        r = cspr.simulate_batch(cspr.Robot.paper(), runs, progress=False, logs=True)
        print(repr(list(r["error"])))
        print(r["logs"])
    """))
    errors, logs = out.strip().splitlines()
    assert errors.count("asks for") == 3 and "bytes of log" in errors, errors
    assert logs == "[None, None, None]"


def test_cli_dt_goes_through_the_same_check(tmp_path):
    script = textwrap.dedent(f"""
        import resource, sys
        resource.setrlimit(resource.RLIMIT_AS, ({MEMORY_CAP}, {MEMORY_CAP}))
        from cspr.cli import main
        sys.exit(main(["simulate", "--dt", "1e-7", "--out", {str(tmp_path / "out")!r}]))
    """)
    p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert p.returncode == 1, (p.stdout, p.stderr)
    assert "bytes of log" in p.stderr and "`dt`" in p.stderr, p.stderr


@pytest.mark.parametrize("kwargs, field", [
    ({"substeps": 10**6}, "substeps"),
    ({"substeps": 20_000}, "substeps"),
])
def test_simulate_options_are_bounded(robot, kwargs, field):
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.simulate(robot, cspr.Scenario.from_toml_str(SHORT), **kwargs)
    assert e.value.field == field, str(e.value)


def test_threads_are_bounded(robot):
    with pytest.raises(cspr.InvalidInputError, match="threads") as e:
        cspr.simulate_batch(robot, [{}], threads=10**6, progress=False)
    assert e.value.field == "threads"


@pytest.mark.parametrize("max_iter", [0, -3, 10**5, 10**9])
def test_fk_max_iter_is_bounded(robot, max_iter):
    with pytest.raises(cspr.InvalidInputError, match="max_iter"):
        robot.forward_kinematics(np.zeros(4), max_iter=max_iter)


def hold(n):
    q = np.tile([0.6, 0.6, 0.6, 0.0], (n, 1))
    return q, np.zeros((n, 4)), np.zeros((n, 4))


@pytest.mark.parametrize("segment, bad", [
    ([0, 0, -1, 1], "segment[2]"),
    ([0, 2, 1, 3], "segment[2]"),
    ([0, 0, 0, 4], "segment[3]"),
    ([0, 0, 0, 10**15], "segment[3]"),
])
def test_track_segments_are_checked(robot, segment, bad):
    q, qd, qdd = hold(4)
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.track(robot, q, qd, qdd, 0.0, None, segment=segment)
    assert e.value.field == bad, str(e.value)


def test_track_stops_when_the_plant_leaves_the_frame(robot):
    q, qd, qdd = hold(200)
    with pytest.raises(cspr.CsprError, match="left the frame") as e:
        cspr.track(robot, q, qd, qdd, 0.0, None, q0=[0.6, 0.6, 0.05, 0.0], qd0=[0.0, 0.0, -10.0, 0.0])
    assert "t = " in str(e.value)


def test_file_size_is_bounded(tmp_path):
    big = tmp_path / "robot.toml"
    with open(big, "w") as f:
        f.write(cspr.Robot.paper().to_toml())
        f.write("#" * (17 << 20))
    with pytest.raises(cspr.InvalidInputError, match="bytes"):
        cspr.Robot.from_toml(big)
    big_s = tmp_path / "scenario.toml"
    big_s.write_text(SHORT + "#" * (17 << 20))
    with pytest.raises(cspr.InvalidInputError, match="bytes"):
        cspr.Scenario.from_toml(big_s)


# ---- Ctrl-C and panics ----

def _latency_script():
    path = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "interrupt_latency.py"
    spec = importlib.util.spec_from_file_location("interrupt_latency", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


LATENCY = _latency_script()


@pytest.mark.parametrize("name", list(LATENCY.CALLS))
def test_ctrl_c_stops_the_work_quickly(name):
    # Each call runs for many seconds: it must stop on the signal, with a
    # KeyboardInterrupt, not finish. (How often the hook is asked is tested
    # in the core: interrupt::tests; the time it takes is measured by
    # scripts/interrupt_latency.py, not asserted here.)
    last, took = LATENCY.interrupt_after(LATENCY.CALLS[name], delay=0.5)
    assert took is not None, last
    assert last.startswith("interrupted KeyboardInterrupt"), last


@pytest.mark.parametrize("detached", [True, False])
def test_no_panic_crosses_into_python(detached):
    # cspr._cspr._panic_for_test is a hidden, test-only function that panics
    # inside the boundary guard.
    with pytest.raises(cspr.CsprError, match="internal error, please report") as e:
        cspr._cspr._panic_for_test(detached)
    assert type(e.value).__name__ == "InternalError"


# ---- singular poses and the frame box ----

HORIZONTAL = [[0.6, 0.6, 1.1, 0.0], [0.3, 0.9, 1.1, 0.2], [0.8, 0.25, 1.1 - 1e-12, -0.1]]


@pytest.mark.parametrize("q", HORIZONTAL)
def test_all_cables_horizontal_is_singular(robot, q):
    z = np.zeros(4)
    for call in (lambda: robot.holding_torques(q), lambda: robot.holding_torques(q, 0.3),
                 lambda: robot.inverse_dynamics(q, z, z)):
        with pytest.raises(cspr.SingularError, match="reciprocal condition number"):
            call()


def test_zero_length_cable_is_singular(robot):
    q = [0.05, 0.1, 1.1, 0.0]  # pair 0's upper attachment on its exit
    z = np.zeros(4)
    for call in (lambda: robot.structure_matrix_dot(q, [0.1, 0.0, 0.0, 0.0]),
                 lambda: robot.structure_matrix(q), lambda: robot.motor_rates(q, z),
                 lambda: robot.cable_tensions(q, z, z), lambda: robot.forward_dynamics(q, z, z),
                 lambda: robot.holding_torques(q)):
        with pytest.raises(cspr.SingularError, match="singular"):
            call()


OUTSIDE = [[-0.01, 0.6, 0.6, 0.0], [0.6, 1.3, 0.6, 0.0], [0.6, 0.6, 1.5, 0.0], [0.6, 0.6, -1e-9, 0.0]]


@pytest.mark.parametrize("q", OUTSIDE)
def test_poses_outside_the_frame_are_refused(robot, q):
    z = np.zeros(4)
    calls = {
        "cable_vectors": lambda: robot.cable_vectors(q),
        "cable_lengths": lambda: robot.cable_lengths(q),
        "motor_angles": lambda: robot.motor_angles(q),
        "structure_matrix": lambda: robot.structure_matrix(q),
        "structure_matrix_dot": lambda: robot.structure_matrix_dot(q, z),
        "motor_rates": lambda: robot.motor_rates(q, z),
        "forward_dynamics": lambda: robot.forward_dynamics(q, z, z),
        "cable_tensions": lambda: robot.cable_tensions(q, z, z),
        "inverse_dynamics": lambda: robot.inverse_dynamics(q, z, z),
        "holding_torques": lambda: robot.holding_torques(q),
        "energy": lambda: robot.energy(q, z),
        "rk4_step": lambda: robot.rk4_step(q, z, z, 1e-3),
    }
    for name, call in calls.items():
        with pytest.raises(cspr.InvalidInputError, match="outside the frame") as e:
            call()
        assert e.value.field == "q", name
    # In a batch, the row is named.
    with pytest.raises(cspr.InvalidInputError) as e:
        robot.motor_angles([[0.6, 0.6, 0.6, 0.0], q])
    assert e.value.row == 1


# ---- numbers only ----

BAD_NUMBERS = [
    "0.1", b"0.1", True, np.bool_(True), 1 + 0j, np.complex128(0.1),
    np.datetime64("2020-01-01"), np.timedelta64(1, "s"), datetime.datetime(2020, 1, 1),
    np.ma.masked_array([0.1], mask=[True])[0:1], np.array(["0.1"]), np.array([0.1], dtype=object),
    [0.1, "0.2"], [True, 0.2], object(),
]


def case_id(value) -> str:
    """A test id that is the same in every process (an object's repr holds
    its address), so that parallel workers collect the same tests."""
    text = repr(value)
    return re.sub(r" at 0x[0-9a-f]+", "", text)


@pytest.mark.parametrize("bad", BAD_NUMBERS, ids=case_id)
def test_payload_takes_only_numbers(robot, bad):
    with pytest.raises(TypeError, match="payload"):
        robot.holding_torques([0.6, 0.6, 0.6, 0.0], bad)


POSE_BAD = [
    ["0.6", "0.6", "0.6", "0"], np.array(["0.6"] * 4), [0.6, 0.6, 0.6, True], np.ones(4, dtype=bool),
    np.ones(4, dtype=complex), np.ma.masked_array([0.6, 0.6, 0.6, 0.0]),
    np.array(["2020-01-01"] * 4, dtype="datetime64[D]"), [[0.6, 0.6, 0.6, 1j]],
]


@pytest.mark.parametrize("bad", POSE_BAD, ids=case_id)
def test_poses_take_only_numbers(robot, bad):
    with pytest.raises(TypeError, match="^q must be a real number"):
        robot.motor_angles(bad)


@pytest.mark.parametrize("good", [
    [0.6, 0.6, 0.6, 0], (0.6, 0.6, 0.6, 0.0), np.array([0.6, 0.6, 0.6, 0.0], dtype=np.float32),
    np.array([1, 1, 1, 0]) * 0.5, [np.float64(0.6), 0.6, 0.6, np.int64(0)],
])
def test_real_numbers_are_taken(robot, good):
    assert robot.motor_angles(good).shape == (4,)


@pytest.mark.parametrize("bad", [True, "1e-3", 1e-3 + 0j, np.array([1e-3])])
def test_scalar_options_take_only_numbers(robot, bad):
    with pytest.raises(TypeError):
        robot.rk4_step([0.6, 0.6, 0.6, 0.0], np.zeros(4), np.zeros(4), bad)
    with pytest.raises(TypeError):
        robot.forward_kinematics(np.zeros(4), tol=bad)


def test_max_iter_is_an_integer(robot):
    for bad in (True, 50.0, "50"):
        with pytest.raises(TypeError):
            robot.forward_kinematics(np.zeros(4), max_iter=bad)


# ---- overflow ----

@pytest.mark.parametrize("crossover", [1e160, 1e200, 1e300, 1e-160])
def test_tuning_never_returns_a_non_finite_gain(robot, crossover):
    with pytest.raises(cspr.InvalidInputError, match="crossover"):
        cspr.tune_cascade_pd(robot, crossover=crossover)


@pytest.mark.parametrize("timestep", [1e300, 1.0, 1e-2 * 1.5, 1e-12, math.inf, math.nan])
def test_mujoco_timestep_is_bounded(robot, timestep):
    mj = pytest.importorskip("cspr.mujoco", reason="needs the mujoco package (pip install .[mujoco])")
    with pytest.raises(ValueError, match="timestep"):
        mj.MujocoPlant(robot, [0.6, 0.6, 0.6, 0.0], timestep=timestep)


def test_large_rates_are_errors_not_inf(robot):
    q, big = [0.6, 0.6, 0.6, 0.0], [1e300, -1e300, 1e300, 1e300]
    with pytest.raises(cspr.CsprError):
        robot.inverse_dynamics(q, big, np.zeros(4))
    with pytest.raises(cspr.CsprError):
        robot.forward_dynamics(q, big, np.zeros(4))


# ---- exact files ----

def test_json_round_trip_is_bit_exact(robot):
    # Random full-precision floats: each must come back bit for bit.
    rng = np.random.default_rng(12)
    for _ in range(50):
        d = robot.to_dict()
        d["end_effector"]["mass"] = float(rng.uniform(0.2, 5.0))
        d["end_effector"]["inertia_z"] = float(rng.uniform(1e-4, 1e-2))
        for drum in d["drums"]:
            drum.update(inertia=float(rng.uniform(1e-5, 1e-3)), friction=float(rng.uniform(0, 0.1)),
                        radius=float(rng.uniform(0.01, 0.2)))
        d["gravity"] = float(rng.uniform(5, 20))
        r = cspr.Robot.from_dict(d)
        assert cspr.Robot.from_json_str(r.to_json()) == r
        assert cspr.Robot.from_toml_str(r.to_toml()) == r
        assert json.loads(cspr.Robot.from_json_str(r.to_json()).to_json()) == d


def test_toml_rejects_extra_data(robot):
    good = robot.to_toml()
    pair = good.split("[[pairs]]")[1]
    cases = {
        "fifth pair": (good + "\n[[pairs]]" + pair, "pairs"),
        "4-element exit": (good.replace("exit_upper = [0.0, 0.0, 1.2]", "exit_upper = [0.0, 0.0, 1.2, 3.0]", 1),
                           "pairs[0].exit_upper"),
        "unknown key": (good.replace("[frame]\n", "[frame]\ndepth = 2.0\n", 1), "depth"),
    }
    for name, (text, key) in cases.items():
        with pytest.raises(cspr.ParseError) as e:
            cspr.Robot.from_toml_str(text)
        assert key in str(e.value) and "line" in str(e.value), (name, str(e.value))
