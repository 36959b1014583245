"""The public functions written in Python (cspr.mujoco, cspr.replay,
cspr.replay_frames, cspr.replay_general, cspr.logfile, cspr.sim, cspr.outdir, cspr.dask) on hostile input, as test_api_coverage.py does for the bindings:
one valid call each, then each argument replaced by each bad input class;
finite output or a typed error with a message. Each module's entries are
skipped with a reason when its optional dependency is missing."""

import json

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import cspr  # noqa: E402
import cspr.logfile  # noqa: E402
import cspr.outdir  # noqa: E402
import cspr.replay_frames  # noqa: E402
import cspr.replay_general  # noqa: E402
import cspr.sim  # noqa: E402
from conftest import SHORT  # noqa: E402
from test_api_coverage import BAD, TYPED, hostile_call, valid_call  # noqa: E402

#: ... and the refusal to replace a file without overwrite=True.
TYPED = TYPED + (FileExistsError,)

ROBOT = cspr.Robot.paper()
Q = np.array([0.6, 0.6, 0.5, 0.0])
TAU = ROBOT.holding_torques(Q)


def mujoco():
    pytest.importorskip("mujoco", reason="the mujoco extra is not installed")
    import cspr.mujoco

    return cspr.mujoco


def plant():
    return mujoco().MujocoPlant(ROBOT, Q)


def hold(t, q, alpha):
    return TAU


def replay():
    pytest.importorskip("plotly", reason="the viz extra is not installed")
    return cspr.replay


def chunk_size():
    pytest.importorskip("distributed", reason="the dask extra is not installed")
    import cspr.dask

    return cspr.dask.default_chunk_size


RUN = cspr.simulate(ROBOT, cspr.Scenario.from_toml_str(SHORT))
RUN_ARRAYS = cspr.logfile.run_arrays(RUN)
SUMMARY = RUN.summary()

#: A short run of IPAnema 1 (any robot's replay): 11 rows over 0.2 s.
CABLE_ROBOT = cspr.CableRobot.builtin("ipanema1")
_T = np.linspace(0.0, 0.2, 11)
_Q = np.tile(CABLE_ROBOT.home, (len(_T), 1))
_Q[:, 0] += 0.05 * _T
GENERAL_RUN = {
    "t": _T, "q": _Q, "q_ref": _Q,
    "cable_tension": np.linspace(0.0, 50.0, 8)[None, :] + 10.0 * _T[:, None],
}  # fmt: skip

#: name -> (a factory of the callable, the keyword arguments of a valid call).
CALLS = {
    "mujoco.MujocoPlant": (lambda: mujoco().MujocoPlant,
                           {"robot": ROBOT, "q0": Q, "timestep": 1e-4, "payload": 0.1,
                            "qd0": np.zeros(4)}),
    "MujocoPlant.step": (lambda: plant().step, {"tau": TAU, "n": 3}),
    "MujocoPlant.reset": (lambda: plant().reset, {"q0": Q, "qd0": np.zeros(4)}),
    "MujocoPlant.set_payload": (lambda: plant().set_payload, {"kg": 0.1, "inertia_z": 1e-4}),
    "MujocoPlant.tensions": (lambda: plant().tensions, {"tau": TAU}),
    "MujocoPlant.pair_tensions": (lambda: plant().pair_tensions, {"tau": TAU}),
    "MujocoPlant.cable_tensions": (lambda: plant().cable_tensions, {"tau": TAU}),
    "MujocoPlant.run": (lambda: plant().run, {"controller": hold, "duration": 0.01, "dt": 1e-3}),
    "mujoco.default_solref": (lambda: mujoco().default_solref, {"timestep": 1e-4}),
    "mujoco.robot_params": (lambda: mujoco().robot_params, {"robot": ROBOT}),
    "mujoco.home_pose": (lambda: mujoco().home_pose, {"robot": ROBOT}),
    "mujoco.model_xml": (lambda: mujoco().model_xml,
                         {"robot": ROBOT, "timestep": 1e-4, "integrator": "RK4",
                          "tolerance": 1e-12, "iterations": 100}),
    "replay": (lambda: replay(), {"robot": ROBOT, "result": RUN, "path": "replay.html",
                                  "fps": 5.0, "overwrite": True}),
    "replay (CableRobot)": (lambda: replay(),
                            {"robot": CABLE_ROBOT, "result": GENERAL_RUN,
                             "path": "replay_general.html", "fps": 5.0, "overwrite": True,
                             "slack_threshold": 0.0}),
    "replay_general.frames": (lambda: cspr.replay_general.frames,
                              {"robot": CABLE_ROBOT, "run": GENERAL_RUN, "fps": 10.0,
                               "slack_threshold": 0.0}),
    "dask.default_chunk_size": (lambda: chunk_size(), {"runs": 100, "worker_threads": 2}),
    "replay_frames.frames": (lambda: cspr.replay_frames.frames,
                             {"robot": ROBOT, "run": RUN_ARRAYS, "fps": 10.0,
                              "slack_threshold": 0.0}),
    "replay_frames.frame_rate": (lambda: cspr.replay_frames.frame_rate,
                                 {"duration": 7200.0, "fps": 30.0}),
    "logfile.check_run": (lambda: cspr.logfile.check_run, {"run": RUN_ARRAYS, "where": "run"}),
    "logfile.read_npz": (lambda: cspr.logfile.read_npz, {"path": "log.npz"}),
    "logfile.read_summary": (lambda: cspr.logfile.read_summary, {"path": "summary.json"}),
    "logfile.slack_intervals": (lambda: cspr.logfile.slack_intervals,
                                {"summary": SUMMARY, "where": "summary"}),
    "logfile.slack_threshold": (lambda: cspr.logfile.slack_threshold,
                                {"summary": SUMMARY, "where": "summary"}),
    "sim.takes_counts": (lambda: cspr.sim.takes_counts, {"progress": lambda done, total: None}),
    "outdir.is_temporary_name": (lambda: cspr.outdir.is_temporary_name,
                                 {"name": ".log.csv.0123abcd.part"}),
}

CASES = [(name, arg) for name, (_, kw) in CALLS.items() for arg in kw]


@pytest.fixture(autouse=True, scope="module")
def in_a_scratch_folder(tmp_path_factory):
    """The replay writes its file in a folder of its own."""
    mp = pytest.MonkeyPatch()
    mp.chdir(tmp_path_factory.mktemp("api_python"))
    with open("log.npz", "wb") as f:
        cspr.logfile.write_npz(f, RUN_ARRAYS)
    with open("summary.json", "w") as f:
        json.dump(SUMMARY, f)
    yield
    mp.undo()


@pytest.mark.parametrize("name", list(CALLS))
def test_the_valid_call_works(name):
    valid_call(CALLS, name)


@pytest.mark.parametrize("name, arg", CASES)
@settings(max_examples=len(BAD), deadline=None, suppress_health_check=list(HealthCheck))
@given(bad=st.sampled_from(BAD))
def test_each_bad_class_gives_a_typed_error_or_finite_output(name, arg, bad):
    hostile_call(CALLS, name, arg, bad, TYPED)
