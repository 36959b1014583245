#!/usr/bin/env python3
"""Regenerates docs/replay.md's blocks and docs/img/replay.png (the paper scenario's replay).

    python scripts/replay_screenshot.py            # rewrite the blocks and the screenshot
    python scripts/replay_screenshot.py --check    # exit 1 if docs/replay.md is not up to date

The replay of ``cspr.simulate(Robot.paper(), Scenario.paper())`` at 30 fps
is written to a temporary folder and measured (file size, frames, the slack
intervals and the frames that show them). The screenshot is taken by
headless Chromium with the network off, at the middle of the run's longest
slack interval (``replay.html#t=...``); ``--check`` does not take it. The
file size depends on the plotly version (plotly.js is embedded): where the
installed plotly is not the page's, the check is skipped with that reason.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from typing import Dict

import docblocks

import cspr
from cspr import logfile
from cspr.replay import figure_dict, frames

PAGE = "docs/replay.md"
IMG = os.path.join(docblocks.ROOT, "docs", "img", "replay.png")
FPS = 30


def chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    raise SystemExit("no Chromium on PATH: apt-get install chromium (Debian), then run again")


def screenshot(html: str, t: float, png: str) -> None:
    """`html` at time `t` in headless Chromium with the network off, as `png`."""
    cmd = [
        chromium(),
        "--headless",
        "--no-sandbox",
        "--enable-unsafe-swiftshader",
        "--hide-scrollbars",
        "--proxy-server=127.0.0.1:9",
        "--host-resolver-rules=MAP * ~NOTFOUND",
        "--window-size=1400,760",
        "--virtual-time-budget=10000",
        f"--screenshot={png}",
        f"file://{os.path.abspath(html)}#t={t:.3f}",
    ]
    unshare = shutil.which("unshare")
    if unshare and subprocess.run([unshare, "-n", "true"], capture_output=True).returncode == 0:
        cmd = [unshare, "-n"] + cmd
    subprocess.run(cmd, check=True, capture_output=True, timeout=300)


def page_plotly_version() -> str:
    with open(os.path.join(docblocks.ROOT, PAGE), encoding="utf-8") as f:
        m = re.search(r"plotly ([0-9][\w.]*)", docblocks.block(f.read(), "replay-size") or "")
    return m.group(1) if m else ""


def build(args) -> Dict[str, str]:
    import plotly

    if args.check and page_plotly_version() != plotly.__version__:
        raise docblocks.Skip(
            f"{PAGE} was made with plotly {page_plotly_version() or '?'}, "
            f"this is plotly {plotly.__version__}"
        )
    from plotly.io.json import to_json_plotly
    from plotly.offline import get_plotlyjs

    robot, scenario = cspr.Robot.paper(), cspr.Scenario.paper()
    result = cspr.simulate(robot, scenario)
    summary = result.summary()
    run = logfile.run_arrays(result)
    fr = frames(robot, run, FPS)
    intervals = summary["overall"]["slack_intervals"]
    with tempfile.TemporaryDirectory() as tmp:
        html = os.path.join(tmp, "replay.html")
        cspr.replay(robot, result, html, fps=FPS, plan=scenario)
        size = os.path.getsize(html)
        if not args.check:
            longest = max(intervals, key=lambda v: v["end"] - v["start"])
            t_shot = 0.5 * (longest["start"] + longest["end"])
            j = int(abs(fr.t - t_shot).argmin())
            screenshot(html, float(fr.t[j]), IMG)
    js = len(get_plotlyjs().encode("utf-8"))
    fig = figure_dict(
        robot,
        run,
        FPS,
        waypoints=(scenario.names, scenario.waypoints),
        slack_intervals=intervals,
        slack_threshold=logfile.slack_threshold(summary),
    )
    frames_json = len(to_json_plotly(fig["frames"]))
    rest_json = len(to_json_plotly({k: v for k, v in fig.items() if k != "frames"}))
    duration = float(run["t"][-1] - run["t"][0])
    blocks = {
        "replay-size": "\n".join(
            [
                "| quantity | paper scenario, `fps=30` |",
                "|---|---|",
                f"| run | {duration:.3f} s, {len(run['t'])} control steps |",
                f"| frames | {len(fr)} (one per {1 / FPS:.4f} s) |",
                f"| file size | {size / 1e6:.2f} MB ({size} bytes) |",
                f"| of which plotly.js (plotly {plotly.__version__}) | {js / 1e6:.2f} MB |",
                f"| of which the frames | {frames_json / 1e6:.2f} MB |",
                f"| of which the rest of the figure (paths, tension panel, slider) | "
                f"{rest_json / 1e6:.2f} MB |",
                f"| limit | 10 MB: {'met' if size <= 10e6 else 'NOT met'} |",
            ]
        )
    }
    rows = []
    for k, iv in enumerate(intervals):
        i = iv["pair"]
        shown = fr.slack[:, 2 * i] & (fr.t >= iv["start"] - 0.5 / FPS) & (
            fr.t < iv["end"] + 0.5 / FPS
        )
        idx = shown.nonzero()[0]
        rows.append(
            f"| {k + 1} | {i + 1} | {iv['start']:.3f} | {iv['end']:.3f} | "
            + (f"{fr.t[idx[0]]:.3f} .. {fr.t[idx[-1]]:.3f} ({len(idx)})" if len(idx) else "none")
            + " |"
        )
    blocks["replay-slack"] = "\n".join(
        [
            f"{len(intervals)} slack intervals in the run; each is shown by the frames below "
            "(pair cables drawn slack):",
            "",
            "| interval | pair | start [s] | end [s] | frames with the pair slack: times (count) |",
            "|---|---|---|---|---|",
            *rows,
        ]
    )
    return blocks


if __name__ == "__main__":
    sys.exit(docblocks.main(PAGE, build, __doc__))
