"""The 3D replay of a run of any robot (a ``cspr.CableRobot``): one
self-contained HTML file, as :func:`cspr.replay` writes for the paper's
robot.

The 3D view shows the frame (the bounding box of the cable exits), the
exits, each cable from its exit to its attachment point ``p + R a_i`` in
the world frame, coloured by tension on one scale from 0 N to the largest
finite ``f_max`` of the robot (else the run's largest tension), a slack
cable (tension <= `slack_threshold`, 0 N unless asked) magenta and dashed;
the platform in its pose: for a spatial robot the edges of the convex hull
of its attachment points (with scipy; without it the segments between
every two attachment points), for a point or planar one a marker at its
position (a planar robot is drawn in the x-z plane, y = 0); the travelled
path and the reference path. A time slider and Play/Pause drive it; a
panel beside it has each cable's tension against time, the slack
intervals shaded and a cursor at the frame's time.

A run is a mapping or an object with ``t`` (N,) s, ``q`` (N, P) poses,
``cable_tension`` (N, m) N and optionally ``q_ref`` (N, P) reference poses
(P = 7, 3, 2 for a spatial, point, planar robot; a spatial pose is x, y, z,
qw, qx, qy, qz, a planar one x, z); other keys or attributes (a tracking
result's ``winch_angle``) are not used. Frames are sampled as in the paper
replay (:func:`cspr.replay_frames.frame_times`: one every ``1/fps`` s, at
most ``MAX_FRAMES``), and a cable is drawn slack in a frame if it was slack
at any log row within half a frame period of the frame's time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, List, Mapping, Optional, Tuple

import numpy as np

from . import _cspr
from ._check import invalid, real, show
from .replay import (
    DIGITS,
    MAX_SLACK_SHAPES,
    PLOTLY_HINT,
    SLACK_COLOR,
    Dest,
    _BOX_EDGES,
    _edges,
    _envelope,
    _merged,
    _path,
    _round,
    _untyped,
    animation_controls,
    cable_segment,
    have_plotly,
    page,
    tension_colorbar,
    tension_colors,
    write_page,
)
from .replay_frames import DEFAULT_FPS, any_within_frame, frame_rate, frame_times

#: Pose size of each kind of robot.
POSE_SIZE = {"spatial": 7, "point": 3, "planar": 2}
#: Line colours of the cables in the tension panel (cycled for more cables).
CABLE_COLORS = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
    "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf",
)  # fmt: skip
#: Quaternions whose norm is within this of 1 are normalised, others refused
#: (the rule of ``cspr.CableRobot``).
QUATERNION_TOL = 1e-6
#: Attachment points closer than this, m, are one vertex of the platform.
POINT_TOL = 1e-9


# ---------------------------------------------------------------- input


def _get(run: Any, key: str):
    if isinstance(run, Mapping):
        return run.get(key)
    value = getattr(run, key, None)
    return value() if callable(value) else value


def _name(run: Any, where: str, key: str) -> str:
    return f"{where}[{key!r}]" if isinstance(run, Mapping) else f"{where}.{key}"


def check_robot(robot: Any, where: str = "robot") -> None:
    """TypeError naming `where` unless `robot` is a ``cspr.CableRobot``."""
    if not isinstance(robot, _cspr.CableRobot):
        raise TypeError(f"{where}: expected a cspr.CableRobot, got {type(robot).__name__}")


def run_arrays(robot, run: Any, where: str = "run") -> dict:
    """The arrays of `run` (a mapping, or an object with these attributes)
    as float arrays, checked against `robot`: ``t`` (N,) s, non-empty,
    finite, not decreasing; ``q`` (N, P) poses, P the pose size of the
    robot's kind (:data:`POSE_SIZE`), spatial quaternions of unit length
    within :data:`QUATERNION_TOL` (returned normalised); ``cable_tension``
    (N, m) N; ``q_ref`` (N, P) if the run has it (not None). Raises
    ``cspr.InvalidInputError`` (a ValueError) naming `where`, the key and
    the shapes."""
    check_robot(robot)
    size, m = POSE_SIZE[robot.kind], robot.cable_count
    out = {}
    n = None
    for key in ("t", "q", "cable_tension", "q_ref"):
        value = _get(run, key)
        field = _name(run, where, key)
        if value is None:
            if key == "q_ref":
                continue
            raise invalid(field, "missing (a run has t (N,), q (N, P) and cable_tension (N, m))")
        try:
            a = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as e:
            raise invalid(field, f"expected real numbers: {e}") from None
        if key == "t":
            if a.ndim != 1 or len(a) == 0:
                raise invalid(field, f"expected a non-empty (N,) array of times, s, got shape {a.shape}")
            n = len(a)
        else:
            cols = m if key == "cable_tension" else size
            if a.shape != (n, cols):
                what = (
                    f"{m} cable tensions, N"
                    if key == "cable_tension"
                    else f"poses of size {size} (a {robot.kind} robot's)"
                )
                raise invalid(
                    field, f"expected shape {(n, cols)}: N = {n} rows of t by {what}; got {a.shape}"
                )
        if not np.all(np.isfinite(a)):
            row = int(np.nonzero(~np.isfinite(a.reshape(len(a), -1)).all(axis=1))[0][0])
            raise invalid(field, f"non-finite value (row {row})")
        if key == "t" and np.any(np.diff(a) < 0):
            raise invalid(field, "times must not decrease")
        if key in ("q", "q_ref") and robot.kind == "spatial":
            norm = np.linalg.norm(a[:, 3:7], axis=1)
            bad = np.nonzero(np.abs(norm - 1.0) > QUATERNION_TOL)[0]
            if len(bad):
                raise invalid(
                    field,
                    f"row {int(bad[0])}: quaternion (qw, qx, qy, qz) of norm {show(float(norm[bad[0]]))}, "
                    f"expected 1 within {QUATERNION_TOL:g}",
                )
            a = a.copy()
            a[:, 3:7] /= norm[:, None]
        out[key] = a
    return out


# ---------------------------------------------------------------- geometry


def positions(robot, q: np.ndarray) -> np.ndarray:
    """(N, 3) world positions of the platform's reference point, m, of the
    poses q (N, P): x, y, z of a spatial or point pose, (x, 0, z) of a
    planar one."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    if robot.kind == "planar":
        return np.column_stack([q[:, 0], np.zeros(len(q)), q[:, 1]])
    return q[:, :3].copy()


def rotations(robot, q: np.ndarray) -> np.ndarray:
    """(N, 3, 3) platform rotations of the poses q (N, P): from the unit
    quaternion (qw, qx, qy, qz) of a spatial pose, the identity for a point
    or planar one."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    n = len(q)
    if robot.kind != "spatial":
        return np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    quat = q[:, 3:7] / np.linalg.norm(q[:, 3:7], axis=1, keepdims=True)
    w, x, y, z = quat.T
    r = np.empty((n, 3, 3))
    r[:, 0, 0] = 1 - 2 * (y * y + z * z)
    r[:, 0, 1] = 2 * (x * y - w * z)
    r[:, 0, 2] = 2 * (x * z + w * y)
    r[:, 1, 0] = 2 * (x * y + w * z)
    r[:, 1, 1] = 1 - 2 * (x * x + z * z)
    r[:, 1, 2] = 2 * (y * z - w * x)
    r[:, 2, 0] = 2 * (x * z - w * y)
    r[:, 2, 1] = 2 * (y * z + w * x)
    r[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return r


def attachment_points(robot, q: np.ndarray) -> np.ndarray:
    """(N, m, 3) attachment points in the world frame, ``p + R a_i``, m, of
    the poses q (N, P)."""
    p, r = positions(robot, q), rotations(robot, q)
    return p[:, None, :] + np.einsum("nij,cj->nci", r, np.asarray(robot.attachments, dtype=float))


def have_scipy() -> bool:
    """True if scipy can be imported (for the platform's convex hull)."""
    try:
        import scipy.spatial  # noqa: F401
    except ImportError:
        return False
    return True


def platform_edges(robot, use_scipy: Optional[bool] = None) -> Tuple[np.ndarray, List[Tuple[int, int]]]:
    """The platform of a spatial robot as line segments: ``(vertices, edges)``,
    the distinct attachment points (k, 3) in the platform frame, m, and
    index pairs into them. With scipy (`use_scipy` None: if it imports) the
    edges of their convex hull (of the polygon when they lie in one plane, a
    segment when on one line; coplanar facets of a solid hull merged, so no
    diagonals); without it, the segments between every two points. One
    point gives no edges."""
    pts = np.asarray(robot.attachments, dtype=float)
    keep: List[int] = []
    for i, p in enumerate(pts):
        if all(np.linalg.norm(p - pts[j]) > POINT_TOL for j in keep):
            keep.append(i)
    v = pts[keep]
    k = len(v)
    if k < 2:
        return v, []
    if use_scipy is None:
        use_scipy = have_scipy()
    if not use_scipy:
        return v, [(i, j) for i in range(k) for j in range(i + 1, k)]
    from scipy.spatial import ConvexHull

    centred = v - v.mean(axis=0)
    _, s, vt = np.linalg.svd(centred)
    scale = max(float(s[0]), POINT_TOL)
    rank = int(np.sum(s > 1e-9 * scale))
    if rank == 1:
        u = centred @ vt[0]
        return v, [(int(np.argmin(u)), int(np.argmax(u)))]
    if rank == 2:
        hull = ConvexHull(centred @ vt[:2].T)
        ring = [int(i) for i in hull.vertices]  # counter-clockwise
        return v, [(ring[i], ring[(i + 1) % len(ring)]) for i in range(len(ring))]
    hull = ConvexHull(v)
    faces: dict = {}
    for simplex, eq in zip(hull.simplices, hull.equations):
        for a, b in ((0, 1), (1, 2), (2, 0)):
            edge = tuple(sorted((int(simplex[a]), int(simplex[b]))))
            faces.setdefault(edge, []).append(eq[:3])
    edges = [e for e, normals in faces.items()
             if len(normals) != 2 or float(np.dot(normals[0], normals[1])) < 1 - 1e-9]  # fmt: skip
    return v, sorted(edges)


# ---------------------------------------------------------------- frames


@dataclass
class GeneralFrames:
    """The frames of the replay of a ``cspr.CableRobot`` run, one per
    ``1/fps`` s.

    ``t`` (F,) frame times, s; ``index`` (F,) log row shown; ``q`` (F, P)
    poses; ``position`` (F, 3) the platform's reference point in the world,
    m; ``exits`` (m, 3) and ``attachments`` (F, m, 3), the two ends of each
    cable in the world frame, m; ``tension`` (F, m), N; ``slack`` (F, m)
    bool; ``fps`` the frame rate used and ``note`` why it is lower than the
    one asked for (empty if it is not)."""

    fps: float
    t: np.ndarray
    index: np.ndarray
    q: np.ndarray
    position: np.ndarray
    exits: np.ndarray
    attachments: np.ndarray
    tension: np.ndarray
    slack: np.ndarray
    note: str = ""

    def __len__(self) -> int:
        return len(self.t)


def _threshold(slack_threshold: float) -> float:
    value = real("slack_threshold", slack_threshold)
    if not (math.isfinite(value) and value >= 0):
        raise invalid("slack_threshold", f"expected a finite number of N >= 0, got {show(value)}")
    return value


def frames(
    robot, run: Any, fps: float = DEFAULT_FPS, slack_threshold: float = 0.0, *, where: str = "run"
) -> GeneralFrames:
    """The replay's frames of `run` (see :func:`run_arrays`) at `fps` frames
    per second of run time. A cable is slack at a log row where its tension
    is <= `slack_threshold` N (>= 0; a tension between that and ``f_min``
    is drawn by its colour, not as slack), and drawn slack in a frame if it
    is at any row within half a frame period of the frame's time."""
    return _frames(robot, run_arrays(robot, run, where), fps, _threshold(slack_threshold))


def _frames(robot, arrays: dict, fps: float, slack_threshold: float) -> GeneralFrames:
    t = arrays["t"]
    fps, note, ft, k = frame_times(t, fps)
    q = arrays["q"][k]
    tension = arrays["cable_tension"]
    slack = any_within_frame(t, ft, fps, tension <= slack_threshold)
    return GeneralFrames(
        fps, ft, k, q, positions(robot, q), np.asarray(robot.exits, dtype=float),
        attachment_points(robot, q), tension[k], slack, note,
    )  # fmt: skip


def tension_scale_max(robot, tension: np.ndarray) -> float:
    """Top of the colour scale, N: the largest finite ``f_max`` of the
    robot, else the largest tension of the run (1 N if none is > 0)."""
    f_max = np.asarray(robot.f_max, dtype=float)
    finite = f_max[np.isfinite(f_max)]
    if len(finite) and float(finite.max()) > 0:
        return float(finite.max())
    top = float(np.max(tension)) if np.size(tension) else 0.0
    return top if top > 0 else 1.0


def slack_intervals(t: np.ndarray, slack_rows: np.ndarray) -> list:
    """The slack intervals of each cable: dicts with ``pair`` (the cable's
    index; the key of the paper replay's intervals), ``start`` and ``end``
    s, the times of the first and the last slack row of each run of
    slack rows of `slack_rows` (N, m)."""
    out = []
    for c in range(slack_rows.shape[1]):
        edges = np.diff(np.r_[0, slack_rows[:, c].astype(int), 0])
        for a, b in zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1):
            out.append(dict(pair=c, start=float(t[a]), end=float(t[b])))
    return out


# ---------------------------------------------------------------- figure


def _bounds(points: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    lo, hi = points.min(axis=0), points.max(axis=0)
    span = hi - lo
    pad = np.maximum(0.05 * span, 0.05 * max(float(span.max()), 0.1))
    return lo - pad, hi + pad


def figure_dict(
    robot,
    run: Any,
    fps: float = DEFAULT_FPS,
    *,
    slack_threshold: float = 0.0,
    title: Optional[str] = None,
    where: str = "run",
) -> dict:
    """The replay of a ``cspr.CableRobot`` run as a plotly figure dict,
    frames included (see the module's description; `run` as
    :func:`run_arrays` takes it, `slack_threshold` as :func:`frames`).

    Traces: ``frame``, ``cable exits``, ``reference path`` (if the run has
    ``q_ref``), ``travelled path``, then the m cables ``cable 1`` ..
    ``cable m`` and ``platform``, which each frame replaces, the colour
    bar, the tension panel's ``T1`` .. ``Tm`` and the cursor ``now``.
    Coordinates are rounded to :data:`cspr.replay.DIGITS` decimals (10 um),
    the paths drawn every :data:`cspr.replay.PATH_STEP` s."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    arrays = run_arrays(robot, run, where)
    slack_threshold = _threshold(slack_threshold)
    fr = _frames(robot, arrays, fps, slack_threshold)
    t, tension = arrays["t"], arrays["cable_tension"]
    m = robot.cable_count
    tmax = tension_scale_max(robot, tension)
    colors = tension_colors(fr.tension, fr.slack, tmax)
    names = [f"cable {c + 1}" for c in range(m)]

    fig = make_subplots(
        rows=1,
        cols=2,
        column_widths=[0.62, 0.38],
        specs=[[{"type": "scene"}, {"type": "xy"}]],
        horizontal_spacing=0.06,
    )
    scene = dict(row=1, col=1)
    ex = fr.exits
    box_lo, box_hi = ex.min(axis=0), ex.max(axis=0)
    corners = np.array([[(box_lo, box_hi)[sx][0], (box_lo, box_hi)[sy][1], (box_lo, box_hi)[sz][2]]
                        for sz in (0, 1) for sy in (0, 1) for sx in (0, 1)])  # fmt: skip
    xs, ys, zs = _edges(corners, _BOX_EDGES)
    fig.add_trace(
        go.Scatter3d(x=xs, y=ys, z=zs, mode="lines", line=dict(color="#888888", width=2),
                     name="frame", hoverinfo="skip"),
        **scene,
    )  # fmt: skip
    fig.add_trace(
        go.Scatter3d(
            x=ex[:, 0], y=ex[:, 1], z=ex[:, 2], mode="markers",
            marker=dict(size=3, color="#333333"), name="cable exits", text=names,
            hovertemplate="%{text} exit<extra></extra>",
        ),
        **scene,
    )  # fmt: skip
    drawn = [ex, positions(robot, arrays["q"])]
    if "q_ref" in arrays:
        ref = positions(robot, arrays["q_ref"])
        drawn.append(ref)
        r = _path(t, ref)
        fig.add_trace(
            go.Scatter3d(x=r[:, 0], y=r[:, 1], z=r[:, 2], mode="lines", name="reference path",
                         line=dict(color="#000000", width=2, dash="dash"), hoverinfo="skip"),
            **scene,
        )  # fmt: skip
    p = _path(t, drawn[1])
    fig.add_trace(
        go.Scatter3d(x=p[:, 0], y=p[:, 1], z=p[:, 2], mode="lines", name="travelled path",
                     line=dict(color="#c0392b", width=2), hoverinfo="skip"),
        **scene,
    )  # fmt: skip

    def cable(j: int, c: int) -> dict:
        return cable_segment(fr.exits[c], fr.attachments[j, c], colors[j][c], bool(fr.slack[j, c]),
                             f"{names[c]}: {fr.tension[j, c]:.3f} N")

    if robot.kind == "spatial":
        vertices, hull_edges = platform_edges(robot)
        rot = rotations(robot, fr.q)
        verts = fr.position[:, None, :] + np.einsum("fij,cj->fci", rot, vertices)

        def platform(j: int) -> dict:
            if not hull_edges:
                b = _round(verts[j])
                return dict(type="scatter3d", x=b[:, 0].tolist(), y=b[:, 1].tolist(), z=b[:, 2].tolist())
            xs, ys, zs = _edges(_round(verts[j]), hull_edges)
            return dict(type="scatter3d", x=xs, y=ys, z=zs)

        style = dict(mode="lines+markers" if hull_edges else "markers",
                     line=dict(color="#1b2631", width=4), marker=dict(size=2, color="#1b2631"))  # fmt: skip
    else:

        def platform(j: int) -> dict:
            b = _round(fr.position[j])
            return dict(type="scatter3d", x=[b[0]], y=[b[1]], z=[b[2]])

        style = dict(mode="markers", marker=dict(size=5, color="#1b2631"))

    first_dynamic = len(fig.data)
    for c in range(m):
        fig.add_trace(
            go.Scatter3d(mode="lines", name=names[c], hoverinfo="text", showlegend=False,
                         **_untyped(cable(0, c))),
            **scene,
        )  # fmt: skip
    fig.add_trace(
        go.Scatter3d(name="platform", hoverinfo="skip", **style, **_untyped(platform(0))), **scene
    )
    fig.add_trace(tension_colorbar(tmax, "cable T [N]"), **scene)

    panel = dict(row=1, col=2)
    for c in range(m):
        tx, ty = _envelope(t, tension[:, c])
        fig.add_trace(
            go.Scatter(x=tx, y=ty, mode="lines", name=f"T{c + 1}",
                       line=dict(color=CABLE_COLORS[c % len(CABLE_COLORS)], width=1)),
            **panel,
        )  # fmt: skip
    lo, hi = float(np.min(tension)), float(np.max(tension))
    lo, hi = min(lo, 0.0), max(hi, 0.0)
    pad = 0.05 * (hi - lo) if hi > lo else 1.0
    y_range = [lo - pad, hi + pad]
    duration = float(t[-1] - t[0])
    intervals = slack_intervals(t, tension <= slack_threshold)
    for iv in _merged(intervals, duration / MAX_SLACK_SHAPES):
        fig.add_vrect(
            x0=iv["start"], x1=max(iv["end"], iv["start"]),
            fillcolor=CABLE_COLORS[iv["pair"] % len(CABLE_COLORS)], opacity=0.18, line_width=0,
            **panel,
        )  # fmt: skip
    fig.add_hline(y=0.0, line=dict(color="#000000", width=1), **panel)

    def cursor(j: int) -> dict:
        return dict(type="scatter", x=[float(fr.t[j])] * 2, y=y_range)

    fig.add_trace(
        go.Scatter(mode="lines", line=dict(color="#000000", width=2), name="now",
                   showlegend=False, hoverinfo="skip", **_untyped(cursor(0))),
        **panel,
    )  # fmt: skip
    dynamic = list(range(first_dynamic, first_dynamic + m + 1)) + [len(fig.data) - 1]

    def frame_data(j: int) -> list:
        return [cable(j, c) for c in range(m)] + [platform(j), cursor(j)]

    frame_names = [f"{ft:.3f}" for ft in fr.t]
    updatemenus, sliders = animation_controls(frame_names, fr.fps)
    caption = (
        f"cables coloured by tension, 0 to {tmax:.4g} N; magenta dashed: slack "
        f"(T <= {float(slack_threshold):g} N)" + (f"<br>{fr.note}" if fr.note else "")
    )
    lo3, hi3 = _bounds(np.vstack(drawn + [fr.attachments.reshape(-1, 3)]))
    span = hi3 - lo3
    ratio = span / span.max()
    label = robot.name or robot.kind
    fig.update_layout(
        title=dict(text=title or f"cspr replay: {label} ({robot.kind}, {m} cables), "
                                 f"{duration:.2f} s", x=0.02),
        annotations=[
            dict(text=caption, showarrow=False,
                 xref="paper", yref="paper", x=0.3, y=1.0, xanchor="center", yanchor="bottom",
                 font=dict(size=12, color="#333333"))
        ] + list(fig.layout.annotations or ()),
        height=720,
        margin=dict(l=10, r=10, t=50, b=10),
        legend=dict(x=0.02, y=0.98, bgcolor="rgba(255,255,255,0.6)"),
        scene=dict(
            xaxis=dict(title="x [m]", range=[float(lo3[0]), float(hi3[0])]),
            yaxis=dict(title="y [m]", range=[float(lo3[1]), float(hi3[1])]),
            zaxis=dict(title="z [m]", range=[float(lo3[2]), float(hi3[2])]),
            aspectmode="manual",
            aspectratio=dict(x=float(ratio[0]), y=float(ratio[1]), z=float(ratio[2])),
            # A planar robot seen from -y, facing its x-z plane.
            camera=dict(eye=dict(x=0.0, y=-2.2, z=0.2) if robot.kind == "planar"
                        else dict(x=1.6, y=-1.5, z=0.9)),
        ),
        xaxis=dict(title="t [s]", range=[float(t[0]), float(t[-1])]),
        yaxis=dict(title="cable tension [N]", range=y_range),
        updatemenus=updatemenus,
        sliders=sliders,
    )  # fmt: skip
    out = fig.to_dict()
    out["frames"] = [
        dict(name=frame_names[j], data=frame_data(j), traces=dynamic) for j in range(len(fr))
    ]
    return out


def figure(robot, run: Any, fps: float = DEFAULT_FPS, **kwargs):
    """The replay as a ``plotly.graph_objects.Figure`` (keywords of
    :func:`figure_dict`)."""
    import plotly.graph_objects as go

    return go.Figure(figure_dict(robot, run, fps, **kwargs))


def html(robot, run: Any, fps: float = DEFAULT_FPS, **kwargs) -> str:
    """The replay page of `run` (see :func:`replay`), as a string."""
    return page(figure_dict(robot, run, fps, **kwargs))


def replay(
    robot,
    run: Any,
    path: Dest,
    fps: float = DEFAULT_FPS,
    *,
    slack_threshold: float = 0.0,
    title: Optional[str] = None,
    overwrite: bool = False,
    where: str = "run",
) -> str:
    """Writes the 3D replay of `run` of the ``cspr.CableRobot`` `robot` to
    `path` (a file name or an open text file): one self-contained HTML file,
    plotly.js embedded. `run` is a mapping or an object (a tracking result)
    with ``t`` (N,) s, ``q`` (N, P), ``cable_tension`` (N, m) N and optionally
    ``q_ref`` (N, P). An existing file is not replaced unless `overwrite`
    (``FileExistsError``); the file is written to a temporary name in the
    same folder, then renamed. Returns the frame-rate note (empty when the
    replay has `fps` frames per second; see
    :func:`cspr.replay_frames.frame_rate`).

    Raises ImportError with :data:`cspr.replay.PLOTLY_HINT` without plotly,
    TypeError for a robot that is not a ``cspr.CableRobot``,
    ``cspr.InvalidInputError`` (a ValueError) naming the argument for bad
    arrays or options."""
    if not have_plotly():
        raise ImportError(PLOTLY_HINT)
    check_robot(robot)
    if not isinstance(overwrite, (bool, np.bool_)):
        raise TypeError(f"overwrite: expected True or False, got {overwrite!r}")
    fig = figure_dict(robot, run, fps, slack_threshold=slack_threshold, title=title, where=where)
    write_page(page(fig), path, bool(overwrite))
    t = np.asarray(_get(run, "t"), dtype=float)  # checked by figure_dict
    return frame_rate(float(t[-1] - t[0]), fps)[1]


__all__ = [
    "replay",
    "figure",
    "figure_dict",
    "html",
    "frames",
    "run_arrays",
    "positions",
    "rotations",
    "attachment_points",
    "platform_edges",
    "tension_scale_max",
    "slack_intervals",
    "GeneralFrames",
    "POSE_SIZE",
    "SLACK_COLOR",
    "DIGITS",
]
