"""An interactive 3D replay of a run, as one self-contained HTML file.

:func:`replay` writes a plotly figure with plotly.js embedded (no server, no
network: it opens offline and can be sent as an e-mail attachment). The 3D
view shows the frame and the eight cable exits, the eight cables coloured
by tension (slack ones dashed in magenta), the end-effector box in its pose
(with roll and pitch when the run has them), the reference and travelled
paths and the named waypoints; a time slider with play/pause drives it, and
a tension-against-time panel beside it has a cursor at the frame's time.

Frames are taken every ``1/fps`` s of run time, so that the file's size
depends on the run's duration, not on its control rate; what each frame
shows is computed by :mod:`cspr.replay_frames` (:func:`frames`). The file
is bounded whatever the duration: at most ``MAX_FRAMES`` frames (a long run
is shown at a lower frame rate, with a note on the page and returned by
:func:`replay`), at most :data:`MAX_POINTS` points per drawn curve (the
tension panel keeps each bucket's lowest and highest value, so a dip
stays visible), and slack intervals of a pair closer than
1 / :data:`MAX_SLACK_SHAPES` of the run drawn as one.

With a ``cspr.CableRobot`` (any robot: spatial, point or planar, any
number of cables) :func:`replay` draws the run through
:mod:`cspr.replay_general`, with the helpers of this module.

plotly is a dependency of cspr; in an environment without it everything
but writing the HTML still works.
"""

from __future__ import annotations

import contextlib
import os
from typing import IO, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _cspr, logfile
from .replay_frames import (  # noqa: F401  (re-exported: the frame data)
    CABLE_NAMES,
    DEFAULT_FPS,
    MAX_FRAMES,
    Frames,
    box_corners,
    box_corners_at,
    exits_and_attachments,
    frame_rate,
    frames,
    log_slack,
    rotation,
)

#: How to get plotly, in one line.
PLOTLY_HINT = "the 3D replay needs plotly: pip install 'cspr[viz]' (or pip install plotly)"
#: Colour of a slack cable (and its dash style).
SLACK_COLOR = "#ff00ff"
SLACK_DASH = "longdash"
#: Colour scale of cable tension (plotly's name), from 0 N to the run's maximum.
TENSION_SCALE = "Viridis"
#: Line colours of the four pairs in the tension panel.
PAIR_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728")


def have_plotly() -> bool:
    """True if plotly can be imported."""
    try:
        import plotly  # noqa: F401
    except ImportError:
        return False
    return True


# ---------------------------------------------------------------- figure

_BOX_EDGES = [
    (0, 1),
    (2, 3),
    (4, 5),
    (6, 7),
    (0, 2),
    (1, 3),
    (4, 6),
    (5, 7),
    (0, 4),
    (1, 5),
    (2, 6),
    (3, 7),
]
# Two triangles per face of the box, corners as box_corners orders them.
_BOX_TRIANGLES = (
    (0, 1, 3), (0, 3, 2), (4, 5, 7), (4, 7, 6), (0, 1, 5), (0, 5, 4),
    (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 3, 7), (1, 7, 5),
)  # fmt: skip


#: Decimals of the coordinates in a figure, m.
DIGITS = 5
#: Sampling period of the reference and travelled paths drawn, s.
PATH_STEP = 0.005
#: Most points of one curve drawn (a path, a tension of the panel).
MAX_POINTS = 20_000
#: Slack intervals of one pair closer than the run's duration over this are
#: drawn as one (so at most this many shapes per pair).
MAX_SLACK_SHAPES = 1000


def _round(a: np.ndarray) -> np.ndarray:
    return np.round(np.asarray(a, dtype=float), DIGITS)


def _untyped(d: dict) -> dict:
    return {k: v for k, v in d.items() if k != "type"}


def _path(t: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """`rows` every :data:`PATH_STEP` s (and the last one), at most about
    :data:`MAX_POINTS` of them, float32, for drawing."""
    step = max(1, int(round(PATH_STEP / (t[1] - t[0])))) if len(t) > 1 and t[1] > t[0] else 1
    step = max(step, -(-len(t) // MAX_POINTS))
    keep = (
        np.r_[np.arange(0, len(t), step), len(t) - 1]
        if (len(t) - 1) % step
        else np.arange(0, len(t), step)
    )
    return rows[keep].astype(np.float32)


def _envelope(t: np.ndarray, y: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """At most :data:`MAX_POINTS` points (t, y) of the curve, float32: all of
    them if there are few enough, else the lowest and the highest row of
    each of ``MAX_POINTS / 2`` buckets of consecutive rows, in time order."""
    n = len(t)
    if n <= MAX_POINTS:
        return t.astype(np.float32), y.astype(np.float32)
    size = -(-n // (MAX_POINTS // 2))
    rows = -(-n // size)
    padded = np.concatenate([y, np.full(rows * size - n, y[-1])]).reshape(rows, size)
    base = np.arange(rows) * size
    keep = np.unique(np.minimum(np.concatenate([
        base + np.argmin(padded, axis=1), base + np.argmax(padded, axis=1)]), n - 1))
    return t[keep].astype(np.float32), y[keep].astype(np.float32)


def _merged(intervals: Sequence[Mapping], gap: float) -> list:
    """The slack intervals with those of one pair less than `gap` s apart
    joined."""
    out: list = []
    last: dict = {}
    for iv in sorted(intervals, key=lambda iv: (iv["pair"], iv["start"])):
        prev = last.get(iv["pair"])
        if prev is not None and iv["start"] - prev["end"] < gap:
            prev["end"] = max(prev["end"], iv["end"])
            continue
        last[iv["pair"]] = dict(pair=iv["pair"], start=iv["start"], end=iv["end"])
        out.append(last[iv["pair"]])
    return out


def _edges(points: np.ndarray, edges) -> Tuple[list, list, list]:
    """x, y, z of line segments between `points`, None-separated."""
    xs, ys, zs = [], [], []
    for a, b in edges:
        for c, out in zip(range(3), (xs, ys, zs)):
            out += [float(points[a, c]), float(points[b, c]), None]
    return xs, ys, zs


def _frame_box(robot) -> np.ndarray:
    size = np.array([robot.frame_width, robot.frame_length, robot.frame_height])
    return box_corners_at(size / 2, size)


def cable_colors(fr: Frames, tmax: float) -> list:
    """Colour of each cable in each frame (F lists of 8 hex strings): slack
    ones :data:`SLACK_COLOR`, the others on :data:`TENSION_SCALE` from 0 to
    `tmax` N."""
    return tension_colors(fr.tension, fr.slack, tmax)


def tension_colors(tension: np.ndarray, slack: np.ndarray, tmax: float) -> list:
    """Colour of each cable in each frame (nested lists of hex or rgb
    strings, the shape of `tension` (F, m), N): :data:`SLACK_COLOR` where
    `slack` (F, m) bool, else on :data:`TENSION_SCALE` from 0 to `tmax` N."""
    from plotly.colors import sample_colorscale

    tension = np.asarray(tension, dtype=float)
    u = np.clip(tension / tmax, 0.0, 1.0) if tmax > 0 else np.zeros_like(tension)
    # One sampling call for every value; rgb(...) strings.
    flat = sample_colorscale(TENSION_SCALE, [float(v) for v in u.ravel()])
    out = np.array(flat, dtype=object).reshape(u.shape)
    out[np.asarray(slack, dtype=bool)] = SLACK_COLOR
    return out.tolist()


def cable_segment(a, b, color: str, slack: bool, text: str) -> dict:
    """The frame data of one cable: a line from `a` to `b` (3,), m, rounded
    to :data:`DIGITS`, of `color`, dashed :data:`SLACK_DASH` if `slack`,
    with the hover text `text` (" (slack)" added if slack)."""
    a, b = _round(a), _round(b)
    return dict(
        type="scatter3d",
        x=[a[0], b[0]],
        y=[a[1], b[1]],
        z=[a[2], b[2]],
        line=dict(color=color, width=6, dash=SLACK_DASH if slack else "solid"),
        hovertext=text + (" (slack)" if slack else ""),
    )


def tension_colorbar(tmax: float, title: str, x: float = 0.56):
    """A marker-less ``Scatter3d`` that shows the colour bar of the tension
    scale, 0 to `tmax` N."""
    import plotly.graph_objects as go

    return go.Scatter3d(
        x=[None], y=[None], z=[None], mode="markers", showlegend=False, hoverinfo="skip",
        marker=dict(
            color=[0.0, tmax], cmin=0.0, cmax=tmax, colorscale=TENSION_SCALE, size=0.1,
            colorbar=dict(title=dict(text=title), x=x, y=0.55, len=0.6, thickness=12),
        ),
    )  # fmt: skip


def animation_controls(names: Sequence[str], fps: float) -> Tuple[list, list]:
    """``(updatemenus, sliders)`` of a figure layout: Play/Pause buttons
    playing `fps` frames per second and a time slider with one step per
    frame name (the frame's time, s)."""
    period_ms = 1000.0 / fps
    updatemenus = [
        dict(
            type="buttons", direction="left", x=0.02, y=0.02, xanchor="left", yanchor="bottom",
            showactive=False,
            buttons=[
                dict(label="Play", method="animate",
                     args=[None, {"frame": {"duration": period_ms, "redraw": True},
                                  "transition": {"duration": 0}, "fromcurrent": True,
                                  "mode": "immediate"}]),
                dict(label="Pause", method="animate",
                     args=[[None], {"frame": {"duration": 0, "redraw": False},
                                    "transition": {"duration": 0}, "mode": "immediate"}]),
            ],
        )
    ]  # fmt: skip
    sliders = [
        dict(
            active=0, x=0.12, y=0.0, len=0.5, yanchor="bottom",
            currentvalue=dict(prefix="t = ", suffix=" s"),
            transition={"duration": 0},
            steps=[
                dict(method="animate", label=name,
                     args=[[name], {"frame": {"duration": 0, "redraw": True},
                                    "transition": {"duration": 0}, "mode": "immediate"}])
                for name in names
            ],
        )
    ]  # fmt: skip
    return updatemenus, sliders


def figure_dict(
    robot,
    run: Mapping[str, np.ndarray],
    fps: float = DEFAULT_FPS,
    *,
    waypoints: Optional[Tuple[Sequence[str], np.ndarray]] = None,
    slack_intervals: Sequence[Mapping] = (),
    slack_threshold: float = 0.0,
    title: Optional[str] = None,
):
    """The replay as a plotly figure dict, frames included (see
    :func:`replay`); :func:`figure` makes a ``plotly.graph_objects.Figure``
    of it. Coordinates in the figure are rounded to :data:`DIGITS`
    decimals (10 um), the 3D paths drawn every :data:`PATH_STEP` s."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    fr = frames(robot, run, fps, slack_threshold)
    t = np.asarray(run["t"], dtype=float)
    pair_tension = np.asarray(run["tension"], dtype=float)
    shown = np.asarray(run["cable_tension"], float).reshape(-1, 8) if fr.per_cable else pair_tension
    tmax = float(np.max(shown)) if np.max(shown) > 0 else 1.0
    colors = cable_colors(fr, tmax)

    fig = make_subplots(
        rows=1,
        cols=2,
        column_widths=[0.62, 0.38],
        specs=[[{"type": "scene"}, {"type": "xy"}]],
        horizontal_spacing=0.06,
    )
    scene = dict(row=1, col=1)
    corners = _frame_box(robot)
    xs, ys, zs = _edges(corners, _BOX_EDGES)
    fig.add_trace(
        go.Scatter3d(x=xs, y=ys, z=zs, mode="lines", line=dict(color="#888888", width=2),
                     name="frame", hoverinfo="skip"),
        **scene,
    )  # fmt: skip
    fig.add_trace(
        go.Scatter3d(
            x=fr.exits[:, 0], y=fr.exits[:, 1], z=fr.exits[:, 2], mode="markers",
            marker=dict(size=3, color="#333333"), name="cable exits", text=list(CABLE_NAMES),
            hovertemplate="%{text} exit<extra></extra>",
        ),
        **scene,
    )  # fmt: skip
    if "q_ref" in run:
        r = _path(t, np.asarray(run["q_ref"], dtype=float))
        fig.add_trace(
            go.Scatter3d(x=r[:, 0], y=r[:, 1], z=r[:, 2], mode="lines", name="reference path",
                         line=dict(color="#000000", width=2, dash="dash"), hoverinfo="skip"),
            **scene,
        )  # fmt: skip
    q = _path(t, np.asarray(run["q"], dtype=float))
    fig.add_trace(
        go.Scatter3d(x=q[:, 0], y=q[:, 1], z=q[:, 2], mode="lines", name="travelled path",
                     line=dict(color="#c0392b", width=2), hoverinfo="skip"),
        **scene,
    )  # fmt: skip
    if waypoints is not None:
        names, poses = waypoints
        poses = np.asarray(poses, dtype=float)
        fig.add_trace(
            go.Scatter3d(
                x=poses[:, 0], y=poses[:, 1], z=poses[:, 2], mode="markers+text",
                text=list(names), textposition="top center", name="waypoints",
                marker=dict(size=3, color="#000000"), textfont=dict(size=10),
            ),
            **scene,
        )  # fmt: skip

    def cable(j: int, c: int) -> dict:
        return cable_segment(fr.exits[c], fr.attachments[j, c], colors[j][c], bool(fr.slack[j, c]),
                             f"{CABLE_NAMES[c]}: {fr.tension[j, c]:.3f} N")

    def box_mesh(j: int) -> dict:
        b = _round(fr.box[j])
        return dict(type="mesh3d", x=b[:, 0].tolist(), y=b[:, 1].tolist(), z=b[:, 2].tolist())

    def box_lines(j: int) -> dict:
        xs, ys, zs = _edges(_round(fr.box[j]), _BOX_EDGES)
        return dict(type="scatter3d", x=xs, y=ys, z=zs)

    first_dynamic = len(fig.data)
    for c in range(8):
        fig.add_trace(
            go.Scatter3d(mode="lines", name=CABLE_NAMES[c], hoverinfo="text", showlegend=False,
                         **_untyped(cable(0, c))),
            **scene,
        )  # fmt: skip
    i, j, k = (list(v) for v in zip(*_BOX_TRIANGLES))
    fig.add_trace(
        go.Mesh3d(i=i, j=j, k=k, color="#5d6d7e", opacity=0.55, name="end-effector",
                  hoverinfo="skip", flatshading=True, **_untyped(box_mesh(0))),
        **scene,
    )  # fmt: skip
    fig.add_trace(
        go.Scatter3d(mode="lines", line=dict(color="#1b2631", width=3), showlegend=False,
                     hoverinfo="skip", name="end-effector edges", **_untyped(box_lines(0))),
        **scene,
    )  # fmt: skip
    # The colour bar of the tension scale (a marker-less trace).
    fig.add_trace(tension_colorbar(tmax, "cable T [N]" if fr.per_cable else "pair T [N]"), **scene)

    panel = dict(row=1, col=2)
    if fr.per_cable:
        series = [(f"T{CABLE_NAMES[c][6:]}", shown[:, c], PAIR_COLORS[c // 2]) for c in range(8)]
    else:
        series = [(f"T{i + 1}", pair_tension[:, i], PAIR_COLORS[i]) for i in range(4)]
    for name, y, color in series:
        xs, ys = _envelope(t, y)
        fig.add_trace(
            go.Scatter(x=xs, y=ys, mode="lines", name=name, line=dict(color=color, width=1)),
            **panel,
        )  # fmt: skip
    lo, hi = float(np.min(shown)), float(np.max(shown))
    pad = 0.05 * (hi - lo) if hi > lo else 1.0
    y_range = [lo - pad, hi + pad]
    duration = float(t[-1] - t[0])
    for iv in _merged(slack_intervals, duration / MAX_SLACK_SHAPES):
        fig.add_vrect(
            x0=iv["start"], x1=max(iv["end"], iv["start"]), fillcolor=PAIR_COLORS[iv["pair"] % 4],
            opacity=0.18, line_width=0, **panel,
        )  # fmt: skip
    fig.add_hline(y=0.0, line=dict(color="#000000", width=1), **panel)

    def cursor(j: int) -> dict:
        return dict(type="scatter", x=[float(fr.t[j])] * 2, y=y_range)

    fig.add_trace(
        go.Scatter(mode="lines", line=dict(color="#000000", width=2), name="now",
                   showlegend=False, hoverinfo="skip", **_untyped(cursor(0))),
        **panel,
    )  # fmt: skip
    cursor_index = len(fig.data) - 1
    dynamic = list(range(first_dynamic, first_dynamic + 10)) + [cursor_index]

    def frame_data(j: int) -> list:
        return [cable(j, c) for c in range(8)] + [box_mesh(j), box_lines(j), cursor(j)]

    names = [f"{ft:.3f}" for ft in fr.t]
    updatemenus, sliders = animation_controls(names, fr.fps)
    caption = "cables coloured by tension; magenta dashed: slack" + (
        f"<br>{fr.note}" if fr.note else ""
    )
    fig.update_layout(
        title=dict(text=title or "cspr replay", x=0.02),
        annotations=[
            dict(text=caption, showarrow=False,
                 xref="paper", yref="paper", x=0.3, y=1.0, xanchor="center", yanchor="bottom",
                 font=dict(size=12, color="#333333"))
        ] + list(fig.layout.annotations or ()),
        height=720,
        margin=dict(l=10, r=10, t=50, b=10),
        legend=dict(x=0.02, y=0.98, bgcolor="rgba(255,255,255,0.6)"),
        scene=dict(
            xaxis=dict(title="x [m]", range=[-0.05, robot.frame_width + 0.05]),
            yaxis=dict(title="y [m]", range=[-0.05, robot.frame_length + 0.05]),
            zaxis=dict(title="z [m]", range=[0.0, robot.frame_height + 0.05]),
            aspectmode="manual",
            aspectratio=dict(x=1.0, y=robot.frame_length / robot.frame_width,
                             z=robot.frame_height / robot.frame_width),
            camera=dict(eye=dict(x=1.6, y=-1.5, z=0.9)),
        ),
        xaxis=dict(title="t [s]", range=[float(t[0]), float(t[-1])]),
        yaxis=dict(title="cable tension [N]" if fr.per_cable else "pair tension [N]",
                   range=y_range),
        updatemenus=updatemenus,
        sliders=sliders,
    )  # fmt: skip
    out = fig.to_dict()
    out["frames"] = [
        dict(name=names[j], data=frame_data(j), traces=dynamic) for j in range(len(fr))
    ]
    return out


def figure(robot, run: Mapping[str, np.ndarray], fps: float = DEFAULT_FPS, **kwargs):
    """The replay as a ``plotly.graph_objects.Figure`` (keywords of
    :func:`figure_dict`)."""
    import plotly.graph_objects as go

    return go.Figure(figure_dict(robot, run, fps, **kwargs))


# ---------------------------------------------------------------- file

Dest = Union[str, "os.PathLike[str]", IO[str]]


def _waypoints_of(plan) -> Optional[Tuple[Sequence[str], np.ndarray]]:
    """``(names, poses)`` of `plan` (a Plan, a Scenario or the pair itself),
    poses (n, 4) finite and one name each; ``cspr.InvalidInputError``
    naming `plan` otherwise."""
    if plan is None:
        return None
    if isinstance(plan, tuple):
        if len(plan) != 2:
            raise _cspr.InvalidInputError(f"plan: expected (names, poses), got {len(plan)} items")
        names, poses = plan
    else:
        names, poses = getattr(plan, "names", None), getattr(plan, "waypoints", None)
        names = names() if callable(names) else names
        poses = poses() if callable(poses) else poses
        if names is None or poses is None:
            return None
    try:
        poses = np.asarray(poses, dtype=float)
        names = [str(n) for n in names]
    except (TypeError, ValueError) as e:
        raise _cspr.InvalidInputError(f"plan: waypoints must be (names, (n, 4) poses): {e}") from None
    if poses.ndim != 2 or poses.shape[1] != 4 or len(names) != len(poses):
        raise _cspr.InvalidInputError(
            f"plan: expected n names and (n, 4) poses, got {len(names)} names and poses of "
            f"shape {poses.shape}"
        )
    if not np.all(np.isfinite(poses)):
        raise _cspr.InvalidInputError("plan: non-finite waypoint pose")
    return names, poses


def html(robot, result, fps: float = DEFAULT_FPS, *, plan=None, summary: Optional[Mapping] = None) -> str:
    """The replay HTML of `result` (see :func:`replay`), as a string."""
    run = result if isinstance(result, Mapping) else logfile.run_arrays(result)
    logfile.check_run(run, "result")
    if summary is None and hasattr(result, "summary"):
        summary = result.summary()
    summary = {} if summary is None else summary
    intervals = logfile.slack_intervals(summary)
    slack_threshold = logfile.slack_threshold(summary)
    n = len(intervals)
    title = f"cspr replay: {float(run['t'][-1] - run['t'][0]):.2f} s, {n} slack interval" + (
        "" if n == 1 else "s"
    )
    fig = figure_dict(
        robot,
        run,
        fps,
        waypoints=_waypoints_of(plan),
        slack_intervals=intervals,
        slack_threshold=slack_threshold,
        title=title,
    )
    return page(fig)


def page(fig: dict) -> str:
    """The self-contained HTML page of the figure dict `fig` (plotly.js
    embedded, :data:`JUMP_SCRIPT` for ``#t=`` links)."""
    import plotly.io as pio

    return pio.to_html(
        fig,
        validate=False,
        include_plotlyjs=True,
        full_html=True,
        auto_play=False,
        config={"displaylogo": False, "responsive": True},
        post_script=JUMP_SCRIPT,
    )


#: Script of the page: ``replay.html#t=1.5`` opens at the frame nearest
#: t = 1.5 s (a link to a moment of the run).
JUMP_SCRIPT = """
(function () {
  var gd = document.getElementById('{plot_id}');
  function jump() {
    var m = /[#&]t=([-+0-9.eE]+)/.exec(window.location.hash);
    if (!m) { return; }
    var t = parseFloat(m[1]), best = null, gap = Infinity;
    (gd._transitionData._frames || []).forEach(function (f) {
      var d = Math.abs(parseFloat(f.name) - t);
      if (d < gap) { gap = d; best = f.name; }
    });
    if (best !== null) {
      Plotly.animate(gd, [best], {mode: 'immediate', frame: {duration: 0, redraw: true},
                                  transition: {duration: 0}});
    }
  }
  jump();
  window.addEventListener('hashchange', jump);
})();
"""


def replay(
    robot,
    result,
    path: Dest,
    fps: float = DEFAULT_FPS,
    *,
    plan=None,
    summary: Optional[Mapping] = None,
    overwrite: bool = False,
    slack_threshold: Optional[float] = None,
    title: Optional[str] = None,
) -> str:
    """Writes the 3D replay of `result` to `path`: one self-contained HTML
    file (plotly.js embedded; opens offline).

    `result` is a ``cspr.SimResult`` or a mapping of its arrays (a log read
    back by ``cspr.logfile.read_npz``: ``t``, ``q``, ``tension``, ``q_ref``,
    optionally ``roll_pitch`` (N, 2) and ``cable_tension`` (N, 4, 2)).
    `plan` (a Plan or Scenario, or ``(names, poses)``) gives the named
    waypoints; `summary` (default ``result.summary()``) the slack
    intervals and threshold. One frame per ``1/fps`` s of the run, at most
    ``MAX_FRAMES`` frames: for a longer run the frame rate is lowered, and
    the note saying so (shown on the page too) is returned; it is empty
    when the replay has `fps` frames per second.

    `path` is a file name or an open text file. An existing file is not
    replaced unless `overwrite` (``FileExistsError``); the file is written
    to a temporary name in the same folder, then renamed.

    With a ``cspr.CableRobot`` (any robot) the replay is
    :func:`cspr.replay_general.replay`'s: `result` is a mapping or an
    object (a tracking result) with ``t`` (N,) s, ``q`` (N, P) poses,
    ``cable_tension`` (N, m) N and optionally ``q_ref`` (N, P); `plan` and
    `summary` are not used with it (TypeError if given), and a cable is
    slack where its tension is <= `slack_threshold` N (default 0).

    Needs plotly (a dependency of cspr); raises ImportError with
    :data:`PLOTLY_HINT` without it.
    """
    if not have_plotly():
        raise ImportError(PLOTLY_HINT)
    if isinstance(robot, _cspr.CableRobot):
        from . import replay_general

        for name, value in (("plan", plan), ("summary", summary)):
            if value is not None:
                raise TypeError(f"{name}: not used with a cspr.CableRobot (only with a cspr.Robot)")
        return replay_general.replay(
            robot, result, path, fps,
            slack_threshold=0.0 if slack_threshold is None else slack_threshold,
            title=title, overwrite=overwrite, where="result",
        )  # fmt: skip
    if slack_threshold is not None or title is not None:
        raise TypeError("slack_threshold, title: only with a cspr.CableRobot (a cspr.Robot's "
                        "come from the summary)")
    if not isinstance(robot, _cspr.Robot):
        raise TypeError(f"robot: expected a cspr.Robot or a cspr.CableRobot, got {type(robot).__name__}")
    if not isinstance(result, (_cspr.SimResult, Mapping)):
        raise TypeError(f"result: expected a cspr.SimResult or a mapping of its arrays, "
                        f"got {type(result).__name__}")
    if isinstance(result, Mapping):
        missing = [k for k in ("t", "q") if k not in result]
        if missing:
            raise ValueError(f"result: the mapping has no {', '.join(missing)} (a SimResult's log arrays)")
    if not isinstance(overwrite, (bool, np.bool_)):
        raise TypeError(f"overwrite: expected True or False, got {overwrite!r}")
    text = html(robot, result, fps, plan=plan, summary=summary)
    note = frame_note(result, fps)
    write_page(text, path, overwrite)
    return note


def write_page(text: str, path: Dest, overwrite: bool = False) -> None:
    """Writes `text` to `path`, a file name or an open text file. An
    existing file is not replaced unless `overwrite` (``FileExistsError``);
    the text goes to a temporary name in the same folder, then is renamed,
    so that `path` is never a partial file."""
    if hasattr(path, "write"):
        path.write(text)
        return
    path = os.fspath(path)
    if os.path.lexists(path) and not overwrite:
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    tmp = f"{path}.{os.getpid()}.part"
    try:
        with open(tmp, "x", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def frame_note(result, fps: float = DEFAULT_FPS) -> str:
    """The note of a replay of `result` (a SimResult or its arrays) at
    `fps`: why it has fewer frames per second (see
    :func:`cspr.replay_frames.frame_rate`), or "" if it has `fps`."""
    t = np.asarray(result["t"] if isinstance(result, Mapping) else result.t, dtype=float)
    return frame_rate(float(t[-1] - t[0]), fps)[1] if len(t) else ""


__all__ = [
    "replay",
    "frames",
    "frame_rate",
    "frame_note",
    "figure",
    "figure_dict",
    "html",
    "Frames",
    "PLOTLY_HINT",
    "have_plotly",
]
