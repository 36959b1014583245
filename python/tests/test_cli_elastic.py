"""``cspr simulate --plant elastic`` prints the slack intervals of each
cable, the largest tilt and the lowest natural frequency met, and the
numbers are those of the run's result."""

import os
import re

import numpy as np
import pytest

import cspr
from cspr import cli
from cspr.commands import elastic

SHORT = os.path.join(os.path.dirname(__file__), "..", "..", "scenarios", "short.toml")
ARGS = ["--no-plots", "--no-replay", "--format", "npz"]


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """The CLI's printout of the 2 s scenario on the elastic plant, and the
    same run through the Python API."""
    out = tmp_path_factory.mktemp("elastic") / "out"
    capture = __import__("io").StringIO()
    code = cli.main(
        ["simulate", "--plant", "elastic", "--scenario", SHORT, "--out", str(out), *ARGS],
        stdout=capture,
    )
    robot = cspr.Robot.paper()
    plan = cspr.Scenario.from_toml(SHORT).plan(robot)
    result = cspr.simulate(robot, plan, plant="elastic")
    return code, capture.getvalue(), robot, result


def test_the_elastic_lines_are_printed(short_run):
    code, text, robot, result = short_run
    assert code == 0
    assert elastic.report(robot, result) in text
    for head in ("Cable slack intervals:", "Largest tilt:", "Lowest natural frequency met:"):
        assert head in text


def test_slack_intervals_per_cable_are_the_results(short_run):
    _, text, _, result = short_run
    slack = result.summary()["elastic"]["cable_slack"]
    n = int(re.search(r"Cable slack intervals: (\d+)", text).group(1))
    assert n == len(slack)
    # One line per cable that went slack, with its count and lowest tension.
    cables = {(iv["pair"], iv["side"]) for iv in slack}
    for pair, side in cables:
        ivs = [iv for iv in slack if (iv["pair"], iv["side"]) == (pair, side)]
        m = re.search(rf"  pair {pair + 1} {side}: (\d+) \(([\d.]+) s slack, lowest ([-\d.]+) N\)", text)
        assert m is not None, text
        assert int(m.group(1)) == len(ivs)
        assert float(m.group(2)) == pytest.approx(sum(iv["end"] - iv["start"] for iv in ivs), abs=1e-4)
        assert float(m.group(3)) == pytest.approx(min(iv["min_tension"] for iv in ivs), abs=1e-4)
    assert len(re.findall(r"^  pair \d (upper|lower): ", text, re.M)) == len(cables)
    # A slack cable shows as a low tension in the log too.
    if slack:
        assert np.asarray(result.cable_tension).min() <= 1e-12


def test_tilt_is_the_largest_of_the_run(short_run):
    _, text, _, result = short_run
    rp = np.asarray(result.roll_pitch)
    m = re.search(r"Largest tilt: ([\d.]+) deg at t = ([\d.]+) s", text)
    tilt = float(m.group(1))
    want = np.degrees(np.arccos(np.cos(rp[:, 0]) * np.cos(rp[:, 1]))).max()
    assert tilt == pytest.approx(want, abs=1e-3)
    assert tilt > 0.0
    # The tilt is at least the largest roll and the largest pitch.
    el = result.summary()["elastic"]
    assert tilt >= np.degrees(max(el["max_roll"], el["max_pitch"])) - 1e-3
    i = int(np.argmin(np.abs(result.t - float(m.group(2)))))
    assert np.degrees(elastic.tilt(rp[i : i + 1]))[0] == pytest.approx(want, abs=1e-3)


def test_lowest_frequency_is_met_along_the_run(short_run):
    _, text, robot, result = short_run
    m = re.search(r"Lowest natural frequency met: ([\d.]+) Hz at t = ([\d.]+) s", text)
    f, t = float(m.group(1)), float(m.group(2))
    # No higher than the core's lowest over the waypoints, which it includes.
    waypoints = result.summary()["elastic"]["lowest_frequency"]["frequency"]
    assert f <= waypoints + 1e-9
    # The lowest of the sampled reference poses of the run.
    rows = elastic.frequency_rows(result)
    assert rows[0] == 0 and rows[-1] == len(result.t) - 1
    assert np.all(np.diff(rows[:-1]) == round(elastic.FREQUENCY_EVERY / 1e-3))
    sampled = [
        robot.natural_frequencies(result.q_ref[r], payload=float(result.payload[r]))[0]
        for r in rows
    ]
    assert f == pytest.approx(min(min(sampled), waypoints), abs=1e-3)
    assert 0.0 <= t <= result.final_time + 1e-9
