"""Regenerates the generated blocks of docs/elastic.md: the paper scenario
on the rigid plant and on the elastic-cable plant side by side, what happens
at each of the rigid run's slack intervals on the elastic plant, the slack
per segment, and the statics of the eight cables at the waypoints and at
off-centre poses.

    python scripts/elastic_page.py          # rewrite the blocks and the figures
    python scripts/elastic_page.py --check  # fail if the page is out of date

Everything comes from cspr's public Python API. The figures
(docs/img/elastic_paper_*.png) are written only without --check, with
matplotlib's Agg backend and no time stamp in the PNG (the same bytes on a
rerun with the same matplotlib); --check compares the text blocks only, so
that another matplotlib or font version does not fail it.
"""

from __future__ import annotations

import math
import os
import sys
from typing import Dict, List, Sequence

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import docblocks  # noqa: E402
import elastic_statics  # noqa: E402

import cspr  # noqa: E402

IMG = os.path.join(docblocks.ROOT, "docs", "img")
#: RK4 substeps per 1 ms control period of the elastic run (timestep 0.1 ms).
ELASTIC_SUBSTEPS = 10
#: The off-centre grid: (x, y) m at each height z m, yaw 0.
GRID_XY = ((0.6, 0.6), (0.45, 0.45), (0.3, 0.3), (0.2, 0.2), (0.3, 0.6), (0.6, 0.3))
GRID_Z = (0.3, 0.6, 0.9)
#: Margin of the zoom figure around the longest rigid slack interval, s.
ZOOM_MARGIN = 0.4
#: Time after a re-tension in which its tension peak is looked for, s.
SNAP_WINDOW = 0.05


def table(head: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def deg(rad: float) -> str:
    return f"{math.degrees(rad):.2f}"


def pose(q: Sequence[float]) -> str:
    return f"({q[0]:.2f}, {q[1]:.2f}, {q[2]:.2f}, {math.degrees(q[3]):.1f} deg)"


# ---------------------------------------------------------------- runs


class Runs:
    """The paper scenario on both plants and what the page reads of them."""

    def __init__(self, robot):
        scen = cspr.Scenario.paper()
        self.names = scen.names
        self.rigid = cspr.simulate(robot, scen, plant="cspr")
        self.elastic = cspr.simulate(robot, scen, plant="elastic", substeps=ELASTIC_SUBSTEPS)
        self.rs = self.rigid.summary()
        self.es = self.elastic.summary()
        self.cables = self.es["elastic"]["cable_slack"]
        self.t = np.asarray(self.elastic.t)
        assert np.array_equal(self.t, self.rigid.t), "both runs log the same control instants"
        self.z_rigid = self.rigid.q[:, 2] - self.rigid.q_ref[:, 2]
        self.z_elastic = self.elastic.q[:, 2] - self.elastic.q_ref[:, 2]
        self.roll_pitch = np.asarray(self.elastic.roll_pitch)

    def segment_name(self, k: int) -> str:
        return f"{self.names[k]} -> {self.names[k + 1]}"

    def window(self, a: float, b: float) -> np.ndarray:
        return (self.t >= a - 1e-9) & (self.t <= b + 1e-9)

    def cable_union(self) -> List[List[float]]:
        """The periods with at least one cable slack: [start, end] each."""
        out: List[List[float]] = []
        for a, b in sorted((c["start"], c["end"]) for c in self.cables):
            if out and a <= out[-1][1]:
                out[-1][1] = max(out[-1][1], b)
            else:
                out.append([a, b])
        return out


def summary_block(robot, runs: Runs) -> str:
    ro, eo, el = runs.rs["overall"], runs.es["overall"], runs.es["elastic"]
    union = runs.cable_union()
    lowest = el["lowest_frequency"]
    cable_seconds = sum(c["end"] - c["start"] for c in runs.cables)
    rows = [
        [
            "max 3D tracking error [mm]",
            f"{ro['max_error_3d'] * 1e3:.2f}",
            f"{eo['max_error_3d'] * 1e3:.2f}",
        ],
        [
            "lowest / highest z - z* [mm]",
            f"{runs.z_rigid.min() * 1e3:.2f} / {runs.z_rigid.max() * 1e3:.2f}",
            f"{runs.z_elastic.min() * 1e3:.2f} / {runs.z_elastic.max() * 1e3:.2f}",
        ],
        [
            "lowest pair tension [N]",
            f"{ro['min_tension']:.3f}",
            f"{eo['min_tension']:.3f} (tension-only cables)",
        ],
        ["highest pair tension [N]", f"{ro['max_tension']:.2f}", f"{eo['max_tension']:.2f}"],
        ["highest cable tension [N]", "-", f"{np.max(runs.elastic.cable_tension):.2f}"],
        ["pair slack intervals (elastic: both cables slack)", str(len(ro["slack_intervals"])),
         str(len(eo["slack_intervals"]))],
        ["time with a pair slack [s]", f"{ro['slack_time']:.3f}", f"{eo['slack_time']:.3f}"],
        ["cable slack intervals", "-", str(len(runs.cables))],
        ["periods with at least one cable slack", "-", str(len(union))],
        ["time with at least one cable slack [s]", "-", f"{sum(b - a for a, b in union):.3f}"],
        ["slack time summed over the eight cables [s]", "-", f"{cable_seconds:.3f}"],
        ["max \\|roll\\| / max \\|pitch\\| [deg]", "0 / 0 (not a coordinate)",
         f"{deg(el['max_roll'])} / {deg(el['max_pitch'])}"],
        [
            "lowest natural frequency at the waypoints [Hz]",
            "-",
            f"{lowest['frequency']:.3f} (at {pose(lowest['q'])}, payload {lowest['payload']} kg)",
        ],
        ["highest natural frequency at the start [Hz]; RK4 timestep [ms]", "-",
         f"{el['highest_frequency']:.1f}; {el['timestep'] * 1e3:.1f}"],
    ]
    head = ["paper scenario", 'rigid (`plant="cspr"`)', 'elastic (`plant="elastic"`)']
    return table(head, rows)


def interval_rows(runs: Runs) -> List[Dict[str, object]]:
    """Per slack interval of the rigid run: the same pair's cables on the
    elastic plant and the motion over the window of both."""
    out = []
    for iv in runs.rs["overall"]["slack_intervals"]:
        p, a, b = iv["pair"], iv["start"], iv["end"]
        own = [c for c in runs.cables if c["pair"] == p and c["end"] >= a and c["start"] <= b]
        es = min((c["start"] for c in own), default=None)
        ee = max((c["end"] for c in own), default=None)
        lo, hi = min(a, es if es is not None else a), max(b, ee if ee is not None else b)
        others = sorted(
            {(c["pair"], c["side"]) for c in runs.cables
             if c["pair"] != p and c["end"] >= lo and c["start"] <= hi}
        )
        w = runs.window(lo, hi)
        snap = runs.window(lo, hi + SNAP_WINDOW)
        out.append({
            "iv": iv, "own_start": es, "own_end": ee, "others": others,
            "z_rigid": float(runs.z_rigid[w].min()), "z_elastic": float(runs.z_elastic[w].min()),
            "dz": float((runs.elastic.q[w, 2] - runs.rigid.q[w, 2]).min()),
            "roll": float(np.abs(runs.roll_pitch[w, 0]).max()),
            "pitch": float(np.abs(runs.roll_pitch[w, 1]).max()),
            "peak_rigid": float(runs.rigid.tension[snap, p].max()),
            "peak_elastic": float(runs.elastic.cable_tension[snap, p].sum(axis=1).max()),
        })
    return out


def intervals_block(runs: Runs, rows: List[Dict[str, object]]) -> str:
    lines = []
    for k, r in enumerate(rows):
        iv = r["iv"]
        if r["own_start"] is None:
            own, late = "taut throughout", "-"
        else:
            own = f"{r['own_start']:.4f} - {r['own_end']:.4f}"
            late = f"{r['own_end'] - iv['end']:+.3f}"
        lines.append([
            str(k + 1), str(iv["pair"] + 1), runs.segment_name(iv["segment"]),
            f"{iv['start']:.3f} - {iv['end']:.3f}", f"{iv['end'] - iv['start']:.3f}",
            f"{iv['min_tension']:.3f}", own, late, str(len(r["others"])),
            f"{r['z_rigid'] * 1e3:.2f} / {r['z_elastic'] * 1e3:.2f}", f"{r['dz'] * 1e3:.2f}",
            f"{deg(r['roll'])} / {deg(r['pitch'])}",
            f"{r['peak_rigid']:.2f} / {r['peak_elastic']:.2f}",
        ])
    return table(
        ["#", "pair", "segment", "rigid: slack [s]", "duration [s]", "rigid: lowest T [N]",
         "elastic: the pair's cables slack [s]", "re-taut after the rigid pair [s]",
         "other cables slack", "lowest z - z*, rigid / elastic [mm]",
         "lowest z_elastic - z_rigid [mm]", "max \\|roll\\| / \\|pitch\\| [deg]",
         "peak pair tension, rigid / elastic [N]"],
        lines,
    )


def segments_block(runs: Runs) -> str:
    seg = np.asarray(runs.elastic.segment)
    dt = float(runs.es["dt"])
    cable_slack = (np.asarray(runs.elastic.cable_tension) <= 0.0).reshape(len(runs.t), 8)
    lines = []
    for k, (rseg, eseg) in enumerate(zip(runs.rs["segments"], runs.es["segments"])):
        w = seg == k
        n_cable = sum(1 for c in runs.cables if seg[min(round(c["start"] / dt), len(seg) - 1)] == k)
        lines.append([
            f"{k}: {runs.segment_name(k)}",
            f"{len(rseg['slack_intervals'])} / {rseg['slack_time']:.3f}",
            f"{len(eseg['slack_intervals'])} / {eseg['slack_time']:.3f}",
            f"{n_cable} / {np.count_nonzero(cable_slack[w].any(axis=1)) * dt:.3f}",
            " / ".join(deg(np.abs(runs.roll_pitch[w, k]).max()) for k in (0, 1)),
            f"{rseg['max_error_3d'] * 1e3:.2f} / {eseg['max_error_3d'] * 1e3:.2f}",
        ])
    return table(
        ["segment", "rigid: pair slack intervals / time [s]",
         "elastic: pair slack (both cables) intervals / time [s]",
         "elastic: cable slack intervals / time with a cable slack [s]",
         "max \\|roll\\| / \\|pitch\\| [deg]", "max 3D error, rigid / elastic [mm]"],
        lines,
    )


def findings_block(runs: Runs, rows: List[Dict[str, object]]) -> str:
    matched = [r for r in rows if r["own_start"] is not None]
    late = np.array([r["own_end"] - r["iv"]["end"] for r in matched])
    early = np.array([r["iv"]["start"] - r["own_start"] for r in matched])
    longest = max(rows, key=lambda r: r["iv"]["end"] - r["iv"]["start"])
    deepest = min(rows, key=lambda r: r["dz"])
    snap = max(rows, key=lambda r: r["peak_elastic"])
    iv, dv, sv = longest["iv"], deepest["iv"], snap["iv"]
    tilted = [r for r in rows if max(r["roll"], r["pitch"]) > math.radians(1.0)]
    rigid = runs.rs["overall"]["slack_intervals"]
    unseen = [
        c for c in runs.cables
        if not any(r["pair"] == c["pair"] and c["end"] >= r["start"] and c["start"] <= r["end"]
                   for r in rigid)
    ]
    mins = sorted({c["min_tension"] for c in runs.cables})
    return "\n".join([
        f"- {len(matched)} of the {len(rows)} rigid slack intervals fall inside slack of the same "
        f"pair's cables on the elastic plant. Those cables go slack {np.median(early) * 1e3:.0f} ms "
        f"before the rigid pair tension crosses zero and are taut again {np.median(late) * 1e3:.0f} ms "
        f"after it does (medians; the latest {late.max():.3f} s after): the slack starts earlier and "
        "lasts longer than the rigid model says.",
        f"- The lowest tension of every elastic cable slack interval is "
        f"{' or '.join(f'{m:g}' for m in mins)} N (the cables only pull); the rigid model integrates "
        f"through pair tensions down to {runs.rs['overall']['min_tension']:.3f} N instead.",
        f"- The longest rigid interval (pair {iv['pair'] + 1}, {iv['start']:.3f} - {iv['end']:.3f} s, "
        f"{runs.segment_name(iv['segment'])}): on the elastic plant the end-effector drops "
        f"{-longest['dz'] * 1e3:.2f} mm "
        f"below the rigid run, rolls {deg(longest['roll'])} deg and pitches {deg(longest['pitch'])} "
        f"deg, and {len(longest['others'])} cables of the other pairs go slack in that window.",
        f"- The deepest drop below the rigid run is {-deepest['dz'] * 1e3:.2f} mm (interval "
        f"{rows.index(deepest) + 1}, pair {dv['pair'] + 1} at {dv['start']:.3f} s, "
        f"{runs.segment_name(dv['segment'])}). In "
        f"{len(tilted)} of the {len(rows)} windows roll or pitch exceeds 1 deg, a motion the 4-DOF "
        "model has no coordinate for.",
        f"- The re-tension is a snap: the pair's two cables together peak at "
        f"{snap['peak_elastic']:.2f} N (interval {rows.index(snap) + 1}, pair {sv['pair'] + 1}, "
        f"within {SNAP_WINDOW * 1e3:.0f} ms of their re-tension) where the rigid pair carries at most "
        f"{snap['peak_rigid']:.2f} N; the rigid run's highest pair tension over the whole scenario is "
        f"{runs.rs['overall']['max_tension']:.2f} N.",
        f"- {len(unseen)} of the {len(runs.cables)} elastic cable slack intervals overlap no rigid "
        "slack interval of their pair: a cable goes slack while the rigid model's pair tension is "
        "positive, which one tension per pair cannot show.",
    ])


# ---------------------------------------------------------------- statics


def statics_row(robot, q, payload: float) -> List[str]:
    s = elastic_statics.statics(robot, q, payload)
    return [
        f"{s['split'].lowest:.3f}",
        f"{math.degrees(s['tilt']):.3f}",
        f"{s['offset'] * 1e3:.2f}",
        " ".join(s["slack"]) or "none",
        f"{s['lowest_frequency']:.3f}",
    ]


STATICS_HEAD = ["best level split: lowest cable [N]", "elastic: tilt [deg]",
                "position offset [mm]", "slack cables", "lowest natural frequency [Hz]"]


def waypoints_block(robot, runs: Runs) -> str:
    lines = []
    names = runs.names
    for k, w in enumerate(runs.es["elastic"]["waypoint_frequencies"]):
        q = np.asarray(w["q"])
        row = statics_row(robot, q, w["payload"])
        assert abs(float(row[-1]) - w["frequency"]) < 1e-3, "summary = natural_frequencies"
        lines.append([names[k], f"{w['time']:.3f}", pose(q), f"{w['payload']:.2f}"] + row)
    return table(["waypoint", "t [s]", "reference pose", "payload [kg]"] + STATICS_HEAD, lines)


def grid_poses():
    return [(x, y, z, 0.0) for z in GRID_Z for x, y in GRID_XY]


def grid_block(robot) -> str:
    lines = [[pose(q)] + statics_row(robot, q, 0.0) for q in grid_poses()]
    return table(["pose, payload 0"] + STATICS_HEAD, lines)


def statics_findings_block(robot, runs: Runs) -> str:
    """The statics tables in sentences: the centre, the off-centre pose
    (0.3, 0.3, 0.3, 0), and the poses of both tables grouped by whether a
    taut level split exists."""
    cases = [(runs.names[k], np.asarray(w["q"]), w["payload"])
             for k, w in enumerate(runs.es["elastic"]["waypoint_frequencies"][:-1])]
    cases += [(pose(q), np.asarray(q), 0.0) for q in grid_poses()]
    st = [(name, elastic_statics.statics(robot, q, m)) for name, q, m in cases]
    centre = elastic_statics.statics(robot, (0.6, 0.6, 0.6, 0.0))
    off = elastic_statics.statics(robot, (0.3, 0.3, 0.3, 0.0))
    level = [s for _, s in st if s["split"].lowest > 0.0]
    tilted = [s for _, s in st if s["split"].lowest <= 0.0]
    loose = [n for n, s in st if s["split"].lowest > 0.0 and s["slack"]]
    dead = [(n, s) for n, s in st if s["lowest_frequency"] == 0.0]
    span = lambda xs, f: f"{f(min(xs))} - {f(max(xs))}"  # noqa: E731
    degf = lambda v: f"{math.degrees(v):.2f}"  # noqa: E731
    lines = [
        f"- At the centre (0.60, 0.60, 0.60) the lowest cable of the best level split carries "
        f"{centre['split'].lowest:.3f} N, the elastic equilibrium tilts {degf(centre['tilt'])} deg with "
        f"{len(centre['slack'])} cables slack, lowest natural frequency "
        f"{centre['lowest_frequency']:.2f} Hz.",
        f"- At (0.30, 0.30, 0.30, 0) the best level split needs a cable at {off['split'].lowest:.3f} N: "
        f"no taut split exists. The elastic equilibrium tilts {degf(off['tilt'])} deg with cables "
        f"{', '.join(off['slack'])} slack, its centre {off['offset'] * 1e3:.1f} mm from the commanded "
        f"position, lowest natural frequency {off['lowest_frequency']:.2f} Hz.",
        f"- Of the {len(st)} poses of the two tables, {len(level)} have a taut level split; their "
        f"elastic tilt is {span([s['tilt'] for s in level], degf)} deg and their lowest frequency "
        f"{span([s['lowest_frequency'] for s in level], lambda v: f'{v:.2f}')} Hz. The {len(tilted)} "
        f"without one tilt {span([s['tilt'] for s in tilted], degf)} deg, move "
        f"{span([s['offset'] for s in tilted], lambda v: f'{v * 1e3:.1f}')} mm, and have lowest "
        f"frequencies {span([s['lowest_frequency'] for s in tilted], lambda v: f'{v:.2f}')} Hz.",
        f"- A taut level split exists but the elastic equilibrium still has a slack cable at: "
        f"{', '.join(loose) or 'none'}.",
    ]
    for n, s in dead:
        lines.append(
            f"- At {n} the lowest natural frequency is 0 with {len(s['slack'])} of the 8 cables slack: "
            "the stiffness matrix there has a zero or negative eigenvalue (reported as 0), a neutral "
            "or unstable direction."
        )
    return "\n".join(lines)


# ---------------------------------------------------------------- figures


def save(fig, name: str) -> str:
    fig.tight_layout()
    fig.savefig(os.path.join(IMG, name), dpi=100, metadata={"Software": None})
    return name


def shade_rigid(ax, runs: Runs, pair=None) -> None:
    for iv in runs.rs["overall"]["slack_intervals"]:
        if pair is None or iv["pair"] == pair:
            ax.axvspan(iv["start"], iv["end"], color="0.5", alpha=0.25, lw=0)


def new_figure(height: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.0, height))
    FigureCanvasAgg(fig)
    return fig


def error_figure(runs: Runs, sl=slice(None), name="elastic_paper_error.png") -> str:
    fig = new_figure(6.0)
    t = runs.t[sl]
    ax = fig.add_subplot(2, 1, 1)
    for res, label, c in ((runs.rigid, "rigid", "k"), (runs.elastic, "elastic", "C3")):
        e = np.linalg.norm(res.q[sl, :3] - res.q_ref[sl, :3], axis=1)
        ax.plot(t, e * 1e3, c, lw=0.8, label=label)
    ax.set_ylabel("3D error [mm]")
    ax.set_title("Paper scenario: path error (rigid slack intervals shaded)")
    ax.legend(loc="upper right")
    ax2 = fig.add_subplot(2, 1, 2, sharex=ax)
    ax2.plot(t, runs.z_rigid[sl] * 1e3, "k", lw=0.8, label="rigid")
    ax2.plot(t, runs.z_elastic[sl] * 1e3, "C3", lw=0.8, label="elastic")
    ax2.set_ylabel("z - z* [mm]")
    ax2.set_xlabel("t [s]")
    for a in (ax, ax2):
        shade_rigid(a, runs)
        a.grid(True, alpha=0.3)
        a.set_xlim(t[0], t[-1])
    return save(fig, name)


def tension_figure(runs: Runs, sl=slice(None), name="elastic_paper_tensions.png") -> str:
    from cspr.plots_elastic import _slack_spans

    fig = new_figure(9.0)
    t = runs.t[sl]
    ct = np.asarray(runs.elastic.cable_tension)[sl]
    for i in range(4):
        ax = fig.add_subplot(4, 1, i + 1)
        ax.plot(t, runs.rigid.tension[sl, i], "k", lw=0.8, label="rigid: pair")
        for c, (side, colour) in enumerate((("upper", "C0"), ("lower", "C1"))):
            ax.plot(t, ct[:, i, c], colour, lw=0.7, label=f"elastic: {side}")
            for a, b in _slack_spans(t, ct[:, i, c] <= 0.0):
                ax.axvspan(a, b, color=colour, alpha=0.2, lw=0)
        shade_rigid(ax, runs, pair=i)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel(f"pair {i + 1} [N]")
        ax.set_xlim(t[0], t[-1])
        ax.grid(True, alpha=0.3)
        if i == 0:
            ax.set_title("Rigid pair tension (grey: slack) and elastic cable tensions (slack in the "
                         "cable's colour)")
            ax.legend(loc="upper right", ncol=3, fontsize=8)
    ax.set_xlabel("t [s]")
    return save(fig, name)


def roll_pitch_figure(runs: Runs, sl=slice(None), name="elastic_paper_roll_pitch.png") -> str:
    fig = new_figure(4.0)
    ax = fig.add_subplot(1, 1, 1)
    t = runs.t[sl]
    for k, label in enumerate(("roll", "pitch")):
        ax.plot(t, np.degrees(runs.roll_pitch[sl, k]), lw=0.8, label=f"elastic: {label}")
    shade_rigid(ax, runs)
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("angle [deg]")
    ax.set_title("Roll and pitch on the elastic plant (zero by construction on the rigid one); "
                 "rigid slack shaded")
    ax.legend(loc="upper right")
    ax.grid(True, alpha=0.3)
    return save(fig, name)


def figures(runs: Runs, rows) -> Dict[str, str]:
    longest = max(rows, key=lambda r: r["iv"]["end"] - r["iv"]["start"])["iv"]
    zoom = runs.window(longest["start"] - ZOOM_MARGIN, longest["end"] + ZOOM_MARGIN)
    return {
        "error": error_figure(runs),
        "tensions": tension_figure(runs),
        "roll_pitch": roll_pitch_figure(runs),
        "zoom_tensions": tension_figure(runs, zoom, "elastic_paper_zoom_tensions.png"),
        "zoom_error": error_figure(runs, zoom, "elastic_paper_zoom_error.png"),
    }


# ---------------------------------------------------------------- page


def build(args) -> dict:
    robot = cspr.Robot.paper()
    runs = Runs(robot)
    rows = interval_rows(runs)
    if not args.check:
        figures(runs, rows)
    return {
        "summary": summary_block(robot, runs),
        "findings": findings_block(runs, rows),
        "intervals": intervals_block(runs, rows),
        "segments": segments_block(runs),
        "waypoints": waypoints_block(robot, runs),
        "grid": grid_block(robot),
        "statics": statics_findings_block(robot, runs),
    }


if __name__ == "__main__":
    sys.exit(docblocks.main("docs/elastic.md", build, __doc__))
