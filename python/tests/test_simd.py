"""cspr.simd(): the level in use, CSPR_SIMD, and whole runs at both levels
(in child processes, since the level is chosen once per process)."""

import io
import os
import subprocess
import sys

import numpy as np
import pytest

import cspr

# Runs the paper scenario with 2 substeps and prints the level, then the
# logged arrays as .npy bytes on stdout.
CHILD = """
import io, sys
import numpy as np
import cspr
r = cspr.simulate(cspr.Robot.paper(), cspr.Scenario.paper(), substeps=2)
buf = io.BytesIO()
np.savez(buf, q=r.q, qd=r.qd, tau=r.tau, tension=r.tension, alpha=r.alpha)
sys.stdout.write(cspr.simd() + "\\n")
sys.stdout.flush()
sys.stdout.buffer.write(buf.getvalue())
"""


def child(level):
    env = dict(os.environ, CSPR_SIMD=level)
    out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, check=True)
    head, _, body = out.stdout.partition(b"\n")
    return head.decode(), dict(np.load(io.BytesIO(body)))


def test_level_in_use():
    assert cspr.simd() in ("baseline", "x86-64-v3")


def test_baseline_is_forced_and_levels_agree():
    level, base = child("baseline")
    assert level == "baseline"
    level, v3 = child("auto")
    if level != "x86-64-v3":
        pytest.skip("this CPU has no x86-64-v3: only the baseline level runs")
    for name, b in base.items():
        np.testing.assert_allclose(v3[name], b, rtol=1e-12, atol=1e-12 * np.abs(b).max(),
                                   err_msg=name)


@pytest.mark.parametrize("value", ["avx9", "BASELINE"])
def test_bad_value_raises_naming_the_variable(value):
    env = dict(os.environ, CSPR_SIMD=value)
    code = "import cspr\ntry:\n    cspr.simd()\nexcept cspr.InvalidInputError as e:\n    print(e)\n"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True).stdout
    assert "CSPR_SIMD" in out and value in out
