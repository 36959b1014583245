"""Heat maps of the static workspace (``cspr.workspace``) with waypoints."""

from __future__ import annotations

from typing import Mapping, Optional, Sequence

import numpy as np

#: Fewest grid points on each axis of a map (a heat map needs two).
MIN_GRID = 2


def workspace_map(
    w: Mapping[str, np.ndarray],
    waypoints: Optional[np.ndarray] = None,
    names: Optional[Sequence[str]] = None,
    title: str = "",
):
    """A matplotlib figure (on an Agg canvas) of the feasible yaw-range
    width (deg) on the x-y slice of `w` (its first z), with the limit of
    the region where yaw 0 is feasible (white) and each waypoint (a red
    cross, labelled). Each axis needs at least :data:`MIN_GRID` points
    (``cspr.InvalidInputError`` naming it otherwise)."""
    from . import _cspr

    for axis in ("x", "y"):
        n = np.size(w[axis])
        if n < MIN_GRID:
            raise _cspr.InvalidInputError(
                f"w['{axis}']: a map needs at least {MIN_GRID} grid points on each axis, got {n}"
            )
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.0, 5.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    width = np.degrees(np.asarray(w["yaw_width"])[:, :, 0]).T
    x, y = np.asarray(w["x"]), np.asarray(w["y"])
    im = ax.pcolormesh(x, y, width, shading="auto", cmap="viridis")
    fig.colorbar(im, ax=ax, label="feasible yaw-range width [deg]")
    zero = np.asarray(w["feasible_at_zero"])[:, :, 0].T
    ax.contour(x, y, zero.astype(float), levels=[0.5], colors="white", linewidths=1.0)
    if waypoints is not None:
        wp = np.asarray(waypoints)
        ax.plot(wp[:, 0], wp[:, 1], "r+", markersize=10, mew=2)
        for k, q in enumerate(wp):
            label = names[k] if names is not None else str(k)
            ax.annotate(label, (q[0], q[1]), textcoords="offset points", xytext=(4, 4),
                        color="red", fontsize=8)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.set_title(title + " (white line: limit of yaw 0)")
    fig.tight_layout()
    return fig


def level_map(
    w: Mapping[str, np.ndarray],
    tension_min: float,
    waypoints: Optional[np.ndarray] = None,
    names: Optional[Sequence[str]] = None,
    title: str = "",
):
    """A matplotlib figure (on an Agg canvas) of three regions on the x-y
    slice of `w` (``cspr.workspace(..., level=True)``, its first z), each
    where its tension is >= `tension_min` (N): the 4-DOF pair model at yaw
    ``level_delta`` (``feasible_at_zero``), the drum-given level split
    (``level_margin``, the heat map, N) and the best split of eight
    independent winches (``level_capacity``); waypoints as red crosses."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 5.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    x, y = np.asarray(w["x"]), np.asarray(w["y"])
    margin = np.asarray(w["level_margin"])[:, :, 0].T
    lim = max(float(np.abs(margin).max()), 1e-9)
    im = ax.pcolormesh(x, y, margin, shading="auto", cmap="RdBu", vmin=-lim, vmax=lim)
    fig.colorbar(im, ax=ax, label="weakest cable held level [N]")
    pair = np.asarray(w["feasible_at_zero"])[:, :, 0].T.astype(float)
    capacity = np.asarray(w["level_capacity"])[:, :, 0].T
    for field, colour, style in (
        (pair - 0.5, "black", "dotted"),
        (margin - tension_min, "black", "solid"),
        (capacity - tension_min, "black", "dashed"),
    ):
        if field.min() < 0 < field.max():
            ax.contour(x, y, field, levels=[0.0], colors=colour, linestyles=style,
                       linewidths=1.2)
    if waypoints is not None:
        wp = np.asarray(waypoints)
        ax.plot(wp[:, 0], wp[:, 1], "r+", markersize=10, mew=2)
        for k, q in enumerate(wp):
            label = names[k] if names is not None else str(k)
            ax.annotate(label, (q[0], q[1]), textcoords="offset points", xytext=(4, 4),
                        color="red", fontsize=8)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.set_title(
        f"{title}\n>= {tension_min} N: level (solid), best split (dashed), pairs (dotted)",
        fontsize=9,
    )
    fig.tight_layout()
    return fig
