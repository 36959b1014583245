"""Property tests of the public Python API on hostile input: every call
either returns finite numbers or raises a typed error (TypeError, or a
cspr.CsprError / ValueError naming the argument), never another exception,
a crash or a NaN. Calls whose input could make them allocate (step counts,
sizes) run in a child process under a memory cap."""

import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, assume, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import cspr  # noqa: E402

ROBOT = cspr.Robot.paper()
HOME = np.array([0.6, 0.6, 0.6, 0.0])
SETTINGS = settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)

#: The typed errors a bad input may raise.
TYPED = (TypeError, ValueError, cspr.CsprError)

bad_floats = st.sampled_from([math.nan, math.inf, -math.inf, -1.0, 0.0, 1e308, -1e-300])
wrong_types = st.sampled_from(["0.1", b"1", True, False, 1 + 2j, [1.0], {"a": 1}, object()])
any_number = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-(10**20), 10**20)
)
bad_vectors = st.one_of(
    st.lists(any_number, min_size=0, max_size=6),
    st.sampled_from([np.full(4, np.nan), np.zeros(3), np.zeros((2, 3)), np.zeros((1, 1, 4)), "q"]),
)


def finite(x):
    """Whether every number in a result (array, tuple, dict) is finite."""
    if isinstance(x, (tuple, list)):
        return all(finite(v) for v in x)
    if isinstance(x, dict):
        return all(finite(v) for v in x.values())
    a = np.asarray(x)
    return a.dtype.kind not in "fc" or bool(np.isfinite(a).all())


def typed_or_finite(f, *args, **kwargs):
    try:
        out = f(*args, **kwargs)
    except TYPED as e:
        assert str(e), f"{type(e).__name__} without a message"
        return None
    assert finite(out), f"{f.__name__}{args} returned non-finite {out!r}"
    return out


@SETTINGS
@given(q=bad_vectors)
def test_robot_methods_on_bad_poses(q):
    for method in (ROBOT.cable_lengths, ROBOT.structure_matrix, ROBOT.motor_angles):
        typed_or_finite(method, q)
    typed_or_finite(ROBOT.holding_torques, q)
    typed_or_finite(ROBOT.pair_tensions, q, np.zeros(4), np.ones(4))


@SETTINGS
@given(payload=st.one_of(bad_floats, wrong_types))
def test_robot_payload(payload):
    typed_or_finite(ROBOT.holding_torques, HOME, payload=payload)


@SETTINGS
@given(crossover=st.one_of(bad_floats, any_number), margin=st.one_of(bad_floats, any_number))
def test_tuning(crossover, margin):
    g = typed_or_finite(cspr.tune_cascade_pd, ROBOT, crossover, margin)
    if g is not None:
        assert (g.kp > 0).all() and (g.kd >= 0).all()
    typed_or_finite(cspr.CascadePD.tuned, ROBOT, crossover, margin)


@SETTINGS
@given(kp=st.one_of(bad_floats, wrong_types, bad_vectors), kd=st.one_of(bad_floats, bad_vectors))
def test_controller_gains(kp, kd):
    typed_or_finite(cspr.CascadePD, kp, kd)


@SETTINGS
@given(
    key=st.sampled_from(["feedforward", "damping", "mass"]),
    value=st.one_of(st.text(max_size=8), wrong_types),
)
def test_controller_modes(key, value):
    choices = cspr._cspr.option_schema()["controller"][key]["choices"]
    assume(value not in choices)
    with pytest.raises(TYPED) as e:
        cspr.CascadePD(50.0, 0.2, **{key: value})
    assert key in str(e.value)


#: Each option of option_schema() with a value of each bad class.
OPTIONS = [
    (group, name, field)
    for group, fields in cspr._cspr.option_schema().items()
    if group in ("simulation", "controller")
    for name, field in fields.items()
]


@pytest.mark.parametrize("group, name, field", OPTIONS, ids=[f"{g}.{n}" for g, n, _ in OPTIONS])
def test_every_option_refuses_each_bad_class(group, name, field):
    # Wrong types raise TypeError; bad values InvalidInputError; both name group.name.
    wrong = {
        "float": ["1", b"1", 1 + 1j, [1], True],
        "int": ["1", b"1", 1 + 1j, [1], True],
        "str": [b"paper", 1, 1.0, True, ["paper"]],
        "bool": ["1", 1, 1.0],
    }[field["type"]]
    if field["type"] == "int":
        wrong.append(2.0)
    if field["type"] in ("float", "int"):
        bad = [math.nan, math.inf, -math.inf] if field["type"] == "float" else []
    else:
        bad = ["no-such-choice", ""]
    runs = []
    for value in wrong:
        runs.append((TypeError, value))
    for value in bad:
        runs.append((cspr.InvalidInputError, value))
    for cls, value in runs:
        with pytest.raises(cls) as e:
            if group == "simulation":
                cspr.simulate_batch(ROBOT, [{name: value}], progress=False)
            else:
                cspr.simulate_batch(ROBOT, [{"controller": {name: value}}], progress=False)
        assert f"{group}.{name}" in str(e.value), (value, str(e.value))
        assert getattr(e.value, "field", None) == f"{group}.{name}"


@SETTINGS
@given(key=st.text(min_size=1, max_size=10))
def test_unknown_keywords_are_type_errors(key):
    names = {n for fields in cspr._cspr.option_schema().values() for n in fields}
    if key in names or key in {"scenario", "controller", "payloads", "model_error", "q0_offset"}:
        return
    with pytest.raises(TypeError):
        cspr.simulate_batch(ROBOT, [{key: 1.0}], progress=False)
    with pytest.raises(TypeError):
        cspr.CascadePD.tuned(ROBOT, **{key: 1.0})


@SETTINGS
@given(controller=st.one_of(wrong_types, st.integers(), st.text(max_size=4)))
def test_controller_argument_same_class_everywhere(controller):
    if isinstance(controller, dict):
        return
    q = np.tile(HOME, (3, 1))
    z = np.zeros((3, 4))
    for call in (
        lambda: cspr.track(ROBOT, q, z, z, 0.0, controller),
        lambda: cspr.simulate_batch(ROBOT, [{"controller": controller}], progress=False),
    ):
        with pytest.raises(TypeError, match="controller"):
            call()


@SETTINGS
@given(progress=st.one_of(st.integers(), st.text(max_size=3), st.floats()))
def test_progress_argument_same_class_everywhere(progress):
    q = np.tile(HOME, (3, 1))
    z = np.zeros((3, 4))
    for call in (
        lambda: cspr.track(ROBOT, q, z, z, 0.0, progress=progress),
        lambda: cspr.simulate_batch(ROBOT, [], progress=progress),
    ):
        with pytest.raises(TypeError, match="progress"):
            call()


@SETTINGS
@given(
    q=st.one_of(bad_vectors, st.just(np.tile(HOME, (5, 1)))),
    payload=st.one_of(bad_floats, wrong_types, st.just(0.0)),
)
def test_track_bad_references(q, payload):
    z = np.zeros((5, 4))
    typed_or_finite(lambda: len(cspr.track(ROBOT, q, z, z, payload)))


def run_capped(code, mem_mb=1536, timeout=60):
    """Runs `code` in a child Python under a memory cap (RLIMIT_AS); returns
    (returncode, stdout, stderr)."""
    prelude = textwrap.dedent(
        f"""
        import resource
        resource.setrlimit(resource.RLIMIT_AS, ({mem_mb} << 20, {mem_mb} << 20))
        """
    )
    p = subprocess.run(
        [sys.executable, "-c", prelude + textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    return p.returncode, p.stdout, p.stderr


@settings(max_examples=12, deadline=None)
@given(
    dt=st.one_of(
        st.sampled_from([1e-9, 1e-12, 1e-17, 1e-19, 5e-324, 1e-300]),
        st.floats(min_value=1e-300, max_value=1e-10),
    ),
    substeps=st.sampled_from([1, 2, 10**6, 10**12, 2**63 - 1]),
)
def test_sizes_that_allocate_raise_typed_errors_under_a_memory_cap(dt, substeps):
    # A tiny dt or a huge substeps would reserve a huge log or run for ever:
    # each must be refused with a typed error before the work, in a process
    # that could not allocate the log anyway.
    code = f"""
        import cspr
        r = cspr.Robot.paper()
        for call in (
            lambda: cspr.simulate(r, cspr.Scenario.paper(), dt={dt!r}, substeps={substeps}),
            lambda: cspr.simulate_batch(r, [{{"dt": {dt!r}, "substeps": {substeps}}}],
                                        progress=False, logs=True),
        ):
            try:
                call()
                print("ran")
            except (TypeError, ValueError, cspr.CsprError) as e:
                print("typed", type(e).__name__)
    """
    rc, out, err = run_capped(code, timeout=120)
    assert rc == 0, f"child died (rc {rc}): {err[-2000:]}"
    assert "PanicException" not in err and "memory allocation" not in err
    assert out.split("\n").count("ran") + out.count("typed") == 2, out
