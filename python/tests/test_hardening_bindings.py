"""Hostile input, second round (docs/robustness.md, "Classes of hostile
input"): the elastic plant, the planning and workspace calls, the argument
converters and pickling. One test (or a few) per class; the inputs are not
those of the report that found the class. Calls that could hang run in a
child process with a time limit, calls that could allocate without bound
under a memory cap (test_hardening.run_capped)."""

import json
import os
import pickle
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import cspr
from conftest import SHORT
from test_hardening import MEMORY_CAP, assert_ok, run_capped

HOME = np.array([0.6, 0.6, 0.6, 0.0])


@pytest.fixture(scope="module")
def robot():
    return cspr.Robot.paper()


def robot_with_ea(ea):
    d = cspr.Robot.paper().to_dict()
    d["cables"] = {"ea": ea}
    return cspr.Robot.from_dict(d)


def run_child(body: str, timeout: float = 90) -> str:
    """`body` in a fresh interpreter (capped memory); a hang fails the test
    through the timeout instead of freezing the suite."""
    try:
        return assert_ok(run_capped(body, timeout=timeout))
    except subprocess.TimeoutExpired:
        pytest.fail(f"did not return within {timeout} s:\n{body}")


# ---- hangs: an equilibrium that is NaN or out of bounds is an error at once ----

def test_elastic_inputs_that_once_hung_raise_naming_the_input():
    out = run_child("""
        import numpy as np
        r = cspr.Robot.paper()
        d = r.to_dict(); d["cables"] = {"ea": 3e-250}
        soft = cspr.Robot.from_dict(d)
        cases = [
            ("q0", lambda: cspr.ElasticPlant(r, [0.55, 0.62, 0.5, -3e250])),
            ("payload", lambda: cspr.ElasticPlant(r, [0.55, 0.62, 0.5, 0.1], payload=1e250)),
            ("cables.ea", lambda: cspr.ElasticPlant(soft, [0.55, 0.62, 0.5, 0.1])),
            ("payload", lambda: r.natural_frequencies([0.5, 0.7, 0.4, 0.0], payload=1e40)),
            ("cables.ea", lambda: soft.elastic_equilibrium([0.5, 0.7, 0.4, 0.0])),
        ]
        for field, call in cases:
            try:
                call()
                print("returned", field)
            except cspr.InvalidInputError as e:
                assert e.field == field, (field, e.field, str(e))
                assert max(len(w) for w in str(e).split()) < 60, str(e)
                print("ok", field)
        s = cspr.Scenario.from_toml_str(SHORT)
        for call in (lambda: cspr.simulate(soft, s, plant="elastic"),
                     lambda: cspr.simulate(r, s, plant="elastic", dt=1e-3, substeps=10,
                                           controller={"kp": 1e300, "kd": 1.0})):
            try:
                call()
                print("ran")
            except cspr.CsprError as e:
                print("error", type(e).__name__)
        b = cspr.simulate_batch(soft, [{"scenario": s, "plant": "elastic"}], progress=False)
        print("batch", "cables.ea" in b["error"][0])
    """)
    lines = out.split("\n")
    assert [l for l in lines if l.startswith(("ok", "returned"))] == [
        "ok q0", "ok payload", "ok cables.ea", "ok payload", "ok cables.ea"], out
    assert "batch True" in out, out


def test_the_elastic_constructor_releases_the_gil(robot):
    # Another thread keeps running while plants are built (each holds the
    # GIL only to parse its arguments).
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0)

    t = threading.Thread(target=count)
    t.start()
    try:
        while not ticks:
            time.sleep(0.001)
        start = time.perf_counter()
        for z in np.linspace(0.3, 0.7, 200):
            cspr.ElasticPlant(robot, [0.5, 0.65, z, 0.05], payload=0.2)
        end = time.perf_counter()
    finally:
        stop.set()
        t.join()
    during = [x for x in ticks if start <= x <= end]
    gaps = np.diff([start, *during, end])
    assert during and gaps.max() < 0.5, (len(during), gaps.max())


def _fifo(tmp_path, name):
    path = tmp_path / name
    os.mkfifo(path)
    return path


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
@pytest.mark.parametrize("loader", ["Robot.from_toml", "Scenario.from_toml", "Robot.from_json"])
def test_reading_a_fifo_releases_the_gil(tmp_path, robot, loader):
    cls, method = loader.split(".")
    fifo = _fifo(tmp_path, "input" + (".json" if "json" in method else ".toml"))
    text = {"Robot.from_toml": robot.to_toml(), "Robot.from_json": robot.to_json(),
            "Scenario.from_toml": SHORT}[loader]
    got = []
    reader = threading.Thread(target=lambda: got.append(getattr(getattr(cspr, cls), method)(fifo)))
    reader.start()
    time.sleep(0.2)
    # This thread can run while the other one is blocked reading: it writes.
    with open(fifo, "w") as f:
        f.write(text)
    reader.join(timeout=30)
    assert not reader.is_alive() and len(got) == 1


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
@pytest.mark.parametrize("call", [
    "cspr.Robot.from_toml(FIFO)",
    "cspr.Scenario.from_toml(FIFO)",
])
def test_ctrl_c_stops_a_blocked_read(tmp_path, call):
    fifo = _fifo(tmp_path, "never_written.toml")
    script = textwrap.dedent(f"""
        import time, cspr
        FIFO = {str(fifo)!r}
        print("ready", flush=True)
        try:
            {call}
        except KeyboardInterrupt:
            print("interrupted", time.monotonic(), flush=True)
    """)
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    time.sleep(0.5)
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    try:
        out, _ = p.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        p.kill()
        pytest.fail("Ctrl-C did not stop the read")
    word, at = out.split()
    assert word == "interrupted" and float(at) - sent < 0.5, out


def test_a_large_document_string_is_refused_before_parsing(robot):
    big = robot.to_toml() + "\n" + "# padding\n" * (2 << 20)
    for call in (cspr.Robot.from_toml_str, cspr.Scenario.from_toml_str):
        with pytest.raises(cspr.InvalidInputError, match="bytes") as e:
            call(big)
        assert e.value.field == "text"
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.Robot.from_json_str(" " * (17 << 20) + robot.to_json())
    assert e.value.field == "text"


# ---- aborts and memory: sizes from the shapes, allocation that can fail ----

@pytest.mark.parametrize("expr", [
    "r.cable_lengths(np.broadcast_to(Q, (1 << 27, 4)))",
    "r.motor_angles(np.broadcast_to(Q, (1 << 28, 4)))",
    "r.structure_matrix(np.broadcast_to(Q, (1 << 25, 4)))",
    "r.holding_torques(np.broadcast_to(Q, (1 << 27, 4)))",
    "r.yaw_range(np.broadcast_to(Q[:3], (1 << 26, 3)))",
    "seg.at(np.broadcast_to(0.05, 1 << 28))",
    "seg.path(np.broadcast_to(0.01, 1 << 27))",
    "cspr.workspace(r, np.broadcast_to(0.5, 1 << 32), [0.6], [0.4])",
    "cspr.track(r, np.broadcast_to(Q, (1 << 26, 4)), np.zeros((1 << 26, 4)), np.zeros(4), 0.0)",
])
def test_huge_arrays_raise_instead_of_aborting(expr):
    out = run_child(f"""
        import numpy as np
        r = cspr.Robot.paper()
        Q = np.array([0.6, 0.6, 0.5, 0.0])
        seg = cspr.plan_pick_place(r, [0.55, 0.6, 0.45, 0.05], [0.65, 0.62, 0.47, -0.05])
        try:
            {expr}
            print("returned")
        except MemoryError as e:
            print("MemoryError", e)
        except cspr.InvalidInputError as e:
            print("InvalidInputError", e.field, e)
    """, timeout=300)
    assert out.startswith(("MemoryError", "InvalidInputError")), out


def test_segment_at_streams_into_its_output():
    # Peak memory of Segment.at over its output (3 arrays of (N, 4) floats).
    out = run_child("""
        import resource, numpy as np
        r = cspr.Robot.paper()
        seg = cspr.plan_pick_place(r, [0.55, 0.6, 0.45, 0.05], [0.65, 0.62, 0.47, -0.05])
        n = 1 << 22
        t = np.broadcast_to(0.1, n)
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        s = seg.at(t)
        after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        print((after - before) * 1024 / (3 * n * 4 * 8))
        np.testing.assert_array_equal(s.q[-1], seg.at(0.1).q)
    """, timeout=300)
    ratio = float(out.split()[0])
    assert ratio < 1.6, ratio  # was 3.3 (the input copy is a third of the output)


# ---- silent wrong answers ----

def test_stiff_cables_are_refused_or_carry_the_weight(robot):
    for ea in [2e10, 1e15, 1e200]:
        with pytest.raises(cspr.InvalidInputError) as e:
            robot_with_ea(ea)
        assert e.value.field == "cables.ea", str(e.value)
    stiff = robot_with_ea(3e9)
    q = [0.45, 0.7, 0.4, -0.1]
    eq = stiff.elastic_equilibrium(q, payload=0.15)
    weight = (stiff.mass + 0.15) * stiff.gravity
    assert eq.tensions.sum() > weight
    np.testing.assert_allclose(eq.torques, stiff.holding_torques(q, payload=0.15), rtol=1e-4)
    assert stiff.natural_frequencies(q, payload=0.15)[0] > 100.0


def test_equilibria_out_of_the_frame_are_refused(robot):
    soft = robot_with_ea(2.0)
    for call in (lambda: soft.elastic_equilibrium([0.5, 0.7, 0.3, 0.0]),
                 lambda: soft.natural_frequencies([0.5, 0.7, 0.3, 0.0])):
        with pytest.raises(cspr.InvalidInputError) as e:
            call()
        assert e.value.field == "cables.ea"
    with pytest.raises(cspr.InvalidInputError) as e:
        robot.natural_frequencies([0.4, 0.5, 0.3, 0.0], payload=5e4)
    assert e.value.field == "payload"
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.ElasticPlant(robot, [0.5, 0.7, 2e-6, 0.0], payload=0.3)
    assert e.value.field == "q0"


def _static_ok(robot, xyz, yaw, payload, tension_min):
    q = np.array([*xyz, yaw])
    try:
        t = robot.pair_tensions(q, np.zeros(4), robot.holding_torques(q, payload), payload)
    except cspr.SingularError:
        return False
    return bool(np.all(t >= tension_min))


@pytest.mark.parametrize("search", [(-3.0, 3.0), (-0.5, 5.5), (1.2, 2.0)])
def test_wide_yaw_searches_report_only_feasible_yaws(robot, search):
    xyz, payload, tmin = [0.4, 0.75, 0.35], 0.1, 0.3
    ranges = robot.yaw_range(xyz, payload=payload, tension_min=tmin, search=search)
    for lo, hi in ranges:
        for yaw in np.linspace(lo, hi, 41)[1:-1]:
            assert _static_ok(robot, xyz, yaw, payload, tmin), (lo, hi, yaw)
    w = cspr.workspace(robot, [0.4], [0.75], [0.35], payload=payload, tension_min=tmin, search=search)
    np.testing.assert_allclose(w["yaw_width"][0, 0, 0], sum(b - a for a, b in ranges))


def test_a_search_wider_than_a_period_is_refused(robot):
    for search in [(-2000.0, 2000.0), (0.0, 6.3)]:
        with pytest.raises(cspr.InvalidInputError) as e:
            robot.yaw_range([0.6, 0.6, 0.4], search=search)
        assert e.value.field == "search"


def test_repair_does_not_climb_into_the_singular_plane(robot):
    for tension_min in [250.0, 1e9]:
        with pytest.raises(cspr.InvalidInputError, match="horizontal") as e:
            cspr.Scenario.from_toml_str(SHORT).repaired(robot, tension_min=tension_min)
        assert e.value.field == "tension_min"


class _PlantWithTimestep:
    """The elastic plant behind an object whose time step is `timestep`."""

    def __init__(self, robot, q0, timestep, attr="timestep"):
        self._p = cspr.ElasticPlant(robot, q0, timestep=1e-4)
        self._attr = attr
        if attr == "timestep":
            self.timestep = timestep
        else:
            self.model = type("M", (), {"opt": type("O", (), {"timestep": timestep})()})()

    def __getattr__(self, name):
        if name == "timestep":  # only model.opt.timestep, as a MuJoCo plant
            raise AttributeError(name)
        return getattr(self._p, name)


@pytest.mark.parametrize("attr", ["timestep", "model.opt.timestep"])
def test_a_plant_object_with_another_timestep_is_refused(robot, attr):
    s = cspr.Scenario.from_toml_str(SHORT)
    q0 = s.plan(robot).sample_every(1e-3)["q"][0]
    plant = _PlantWithTimestep(robot, q0, 2.5e-4, attr)
    with pytest.raises(cspr.InvalidInputError, match="dt / substeps") as e:
        cspr.simulate(robot, s, dt=1e-3, substeps=10, plant=plant)
    assert e.value.field == "plant." + attr


def test_the_elastic_plant_is_a_plant_object(robot):
    s = cspr.Scenario.from_toml_str(SHORT)
    ref = s.plan(robot).sample_every(1e-3)
    n = 150
    plant = cspr.ElasticPlant(robot, ref["q"][0], timestep=1e-4)
    assert plant.tensions().shape == (4,) and plant.cable_tensions().shape == (4, 2)
    np.testing.assert_array_equal(plant.pair_tensions(), plant.cable_tensions().sum(axis=1))
    assert plant.pose_rate().shape == (4,)
    r = cspr.track(robot, ref["q"][:n], ref["qd"][:n], ref["qdd"][:n], ref["payload"][:n],
                   dt=1e-3, substeps=10, plant=plant)
    assert len(r) == n and np.isfinite(r.q).all()
    assert abs(plant.time - n * 1e-3) < 1e-9
    np.testing.assert_allclose(r.q[-1], plant.pose()[0], atol=5e-3)


@pytest.mark.parametrize("call", [
    lambda r: r.yaw_range([0.6, 0.6, 0.4], payload=True),
    lambda r: r.yaw_range([0.6, 0.6, 0.4], tension_min=True),
    lambda r: r.yaw_range([0.6, 0.6, 0.4], search=(False, True)),
    lambda r: cspr.workspace(r, [0.5], [0.6], [0.4], tension_max=True),
    lambda r: cspr.ElasticPlant(r, HOME, payload=True),
    lambda r: cspr.ElasticPlant(r, HOME, timestep=True),
    lambda r: cspr.ElasticPlant(r, HOME).set_payload(False),
    lambda r: r.elastic_equilibrium(HOME, payload=True),
    lambda r: cspr.plan_pick_place(r, HOME, HOME + 0.01, payload=True),
    lambda r: cspr.Scenario.from_toml_str(SHORT).repaired(r, tension_min=True),
    lambda r: cspr.simulate_batch(r, [{}], threads=True, progress=False),
    lambda r: cspr.simulate_batch(r, [{"payloads": [True] * 5}], progress=False),
])
def test_bools_are_refused_as_numbers(robot, call):
    with pytest.raises(TypeError):
        call(robot)


def test_energy_is_finite_for_every_accepted_state(robot):
    plant = cspr.ElasticPlant(robot, HOME)
    x = plant.state()
    for i, v in [(10, 3e160), (8, 2e155), (17, 1e158)]:
        y = x.copy()
        y[i] = v
        try:
            plant.set_state(y)
        except cspr.InvalidInputError:
            continue
        assert np.isfinite(plant.energy())
    assert np.isfinite(plant.energy())


@pytest.mark.parametrize("runs", [{}, {"scenario": None}, "runs"])
def test_a_batch_needs_a_list_of_runs(robot, runs):
    with pytest.raises(TypeError, match="list"):
        cspr.simulate_batch(robot, runs, progress=False)


def test_unpickling_validates_a_scenario():
    s = cspr.Scenario.from_toml_str(SHORT)
    _, (text,) = s.__reduce__()
    good = json.loads(text)
    cases = []
    d = json.loads(text); d["moves"][0]["payload"]["mass"] = -0.2; cases.append(d)
    d = json.loads(text); d["planner"]["samples"] = 10**9; cases.append(d)
    d = json.loads(text); d["extra"] = 1; cases.append(d)
    d = json.loads(text); d["moves"][1]["to"]["q"][2] = None; cases.append(d)
    for d in cases:
        with pytest.raises(cspr.InvalidInputError):
            cspr.Scenario._from_pickle(json.dumps(d))
    assert cspr.Scenario._from_pickle(json.dumps(good)).names == s.names
    assert pickle.loads(pickle.dumps(s)).names == s.names


def test_unpickling_validates_a_sim_result(robot):
    r = cspr.simulate(robot, cspr.Scenario.from_toml_str(SHORT))
    rebuild, (arrays, final_time, q, qd, summary, elastic) = r.__reduce__()
    bad_rows = list(arrays)
    bad_rows[3] = np.asarray(arrays[3])[:-2]
    bad_time = list(arrays)
    t = np.array(arrays[0]); t[7] = np.nan
    bad_time[0] = t
    for args in [(bad_rows, final_time), (bad_time, final_time), (list(arrays), float("nan"))]:
        with pytest.raises(cspr.InvalidInputError):
            rebuild(args[0], args[1], q, qd, summary, elastic)
    assert len(pickle.loads(pickle.dumps(r))) == len(r)


# ---- errors a user can act on ----

def test_a_plant_used_from_two_threads_is_busy(robot):
    plant = cspr.ElasticPlant(robot, HOME)
    tau = plant.holding_torques()
    started = threading.Event()
    errors = []

    def long_step():
        started.set()
        try:
            plant.step(tau, 200_000)
        except Exception as e:  # noqa: BLE001
            errors.append(e)

    t = threading.Thread(target=long_step)
    t.start()
    started.wait()
    time.sleep(0.1)
    busy = None
    for _ in range(200):
        try:
            plant.pose()
        except cspr.BusyError as e:
            busy = e
            break
        time.sleep(0.005)
    t.join()
    assert not errors, errors
    assert busy is not None and isinstance(busy, RuntimeError) and "busy" in str(busy)


@pytest.mark.parametrize("call, field", [
    (lambda r: cspr.ElasticPlant(r, HOME, payload=10**400), "payload"),
    (lambda r: r.yaw_range([0.6, 0.6, 0.4], tension_max=-(10**500)), "tension_max"),
    (lambda r: r.natural_frequencies(HOME, payload=7 * 10**333), "payload"),
    (lambda r: cspr.simulate_batch(r, [{}], threads=10**30, progress=False), "threads"),
])
def test_huge_ints_name_the_argument(robot, call, field):
    with pytest.raises(cspr.InvalidInputError) as e:
        call(robot)
    assert e.value.field == field and field in str(e.value)
    assert len(str(e.value)) < 400


def test_numpy_scalars_lists_and_other_dtypes_are_taken(robot):
    plant = cspr.ElasticPlant(robot, HOME, payload=np.float32(0.1), timestep=np.float64(1e-4))
    x = plant.state()
    plant.set_state(list(x))
    plant.set_state(tuple(x))
    plant.set_state(x.astype(np.float32))  # the identity quaternion is exact in float32
    np.testing.assert_array_equal(plant.state(), x.astype(np.float32).astype(np.float64))
    with pytest.raises(TypeError, match="x"):
        plant.set_state([True] * 21)
    plant.step(plant.holding_torques(), np.int64(3))
    cspr.simulate_batch(robot, [{}], threads=np.int64(1), progress=False)
    assert robot.yaw_range([0.6, 0.6, 0.4], payload=np.float16(0.1))


def test_a_float_segment_array_names_segment(robot):
    ref = cspr.Scenario.from_toml_str(SHORT).plan(robot).sample_every(1e-3)
    n = 50
    args = (robot, ref["q"][:n], ref["qd"][:n], ref["qdd"][:n], 0.0)
    with pytest.raises(TypeError, match="segment"):
        cspr.track(*args, segment=np.zeros(n))
    with pytest.raises(TypeError, match="segment"):
        cspr.track(*args, segment=[True] * n)
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.track(*args, segment=np.zeros(n + 1, dtype=np.int32))
    assert e.value.field == "segment"
    assert len(cspr.track(*args, segment=[0] * n)) == n


def test_messages_show_at_most_six_significant_digits(robot):
    cases = [
        lambda: cspr.ElasticPlant(robot, [0.6, 0.6, 0.6, 1.234567890123e200]),
        lambda: robot.cable_lengths([0.6, 1e300 / 3, 0.6, 0.0]),
        lambda: robot.natural_frequencies(HOME, payload=123456789.123456789e250),
    ]
    for call in cases:
        try:
            call()
        except (cspr.CsprError, ValueError) as e:
            digits = max((len(w.strip("[](),.-e+`'=")) for w in str(e).split()), default=0)
            assert "1.23457e200" in str(e) or "3.33333e299" in str(e) or "1.23457e258" in str(e), str(e)
            assert digits < 40, str(e)


def test_a_divergence_is_not_called_a_singular_matrix(robot):
    s = cspr.Scenario.from_toml_str(SHORT)
    with pytest.raises(cspr.CsprError) as e:
        cspr.simulate(robot, s, controller={"kp": 1e12, "kd": 1e9}, dt=1e-3)
    assert "effective mass" not in str(e.value) or "NaN" not in str(e.value), str(e.value)
