"""Plots of a closed-loop run in the layout of the paper's Figs 7-12.

Every function takes the run as a mapping of numpy arrays, one row per
control step (the columns of the log written by ``cspr simulate``):

- ``t`` (N,), s;
- ``q``, ``q_ref`` (N, 4): pose and reference pose, m and rad;
- ``qdd_ref`` (N, 4): reference pose acceleration, m/s^2 and rad/s^2;
- ``tau``, ``tau_ff`` (N, 4): drum torques and their feedforward part, N m
  (``tau_ff`` may be absent);
- ``tension`` (N, 4): pair tensions, N;
- ``payload`` (N,): mass carried, kg;

and the run's slack intervals as dicts with ``pair`` (0-based), ``start``
and ``end`` (s). :func:`save_figures` draws on Agg canvases of its own
(files only, no window, pyplot's state untouched); the ``fig*`` functions
draw on any matplotlib figure.
"""

from __future__ import annotations

import os
from typing import Callable, Dict, List, Mapping, Optional, Sequence

import numpy as np

#: File name of each figure, by the paper's figure number.
FIGURES: Dict[int, str] = {
    7: "fig07_path.png",
    8: "fig08_reference.png",
    9: "fig09_tracking.png",
    10: "fig10_errors.png",
    11: "fig11_torques.png",
    12: "fig12_tensions.png",
}

_AXES = ("x [m]", "y [m]", "z [m]", "delta [deg]")
_PAIR_COLORS = ("C0", "C1", "C2", "C3")
#: The paper's bounds on the tracking errors (section 5.2): 2 mm per axis, 0.5 deg.
PAPER_ERROR_BOUND_M = 2e-3
PAPER_ERROR_BOUND_DEG = 0.5


def _deg_last(q: np.ndarray) -> np.ndarray:
    """Pose rows with delta in degrees."""
    out = np.array(q, dtype=float, copy=True)
    out[:, 3] = np.degrees(out[:, 3])
    return out


def _shade_slack(ax, slack: Sequence[Mapping], pair: Optional[int] = None) -> None:
    for iv in slack:
        if pair is None or iv["pair"] == pair:
            ax.axvspan(
                iv["start"],
                max(iv["end"], iv["start"]),
                color=_PAIR_COLORS[iv["pair"] % 4],
                alpha=0.25,
                lw=0,
            )


def fig7_path(fig, run: Mapping[str, np.ndarray], waypoints: Optional[np.ndarray] = None) -> None:
    """Fig 7: the 3D path, reference against actual, with the waypoints."""
    ax = fig.add_subplot(projection="3d")
    r, q = run["q_ref"], run["q"]
    ax.plot(r[:, 0], r[:, 1], r[:, 2], "k--", lw=1.0, label="reference Q*")
    ax.plot(q[:, 0], q[:, 1], q[:, 2], "C3", lw=0.8, label="end-effector Q")
    if waypoints is not None and len(waypoints):
        ax.scatter(waypoints[:, 0], waypoints[:, 1], waypoints[:, 2], c="k", s=12)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title("Fig. 7: spatial path")
    ax.legend(loc="upper left")


def fig8_reference(fig, run: Mapping[str, np.ndarray]) -> None:
    """Fig 8: reference x, y, z, delta, reference Z acceleration and payload."""
    t, r = run["t"], _deg_last(run["q_ref"])
    axes = fig.subplots(3, 2, sharex=True).ravel()
    for k in range(4):
        axes[k].plot(t, r[:, k], "k")
        axes[k].set_ylabel(_AXES[k].replace(" [", "* ["))
    az = run["qdd_ref"][:, 2]
    axes[4].plot(t, az, "C0")
    axes[4].axhline(-0.8 * 9.81, color="C3", ls="--", lw=0.8, label="-0.8 g")
    axes[4].set_ylabel("z*'' [m/s^2]")
    axes[4].legend(loc="lower right", fontsize="small")
    axes[5].step(t, run["payload"], "C2", where="post")
    axes[5].set_ylabel("payload [kg]")
    for ax in axes[4:]:
        ax.set_xlabel("t [s]")
    fig.suptitle("Fig. 8: reference, Z acceleration and payload")


def fig9_tracking(fig, run: Mapping[str, np.ndarray]) -> None:
    """Fig 9: reference against actual, x, y, z, delta."""
    t, r, q = run["t"], _deg_last(run["q_ref"]), _deg_last(run["q"])
    axes = fig.subplots(4, 1, sharex=True)
    for k, ax in enumerate(axes):
        ax.plot(t, r[:, k], "k--", lw=1.0, label="reference")
        ax.plot(t, q[:, k], "C3", lw=0.8, label="actual")
        ax.set_ylabel(_AXES[k])
    axes[0].legend(loc="upper right", fontsize="small", ncol=2)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("Fig. 9: reference and end-effector pose")


def fig10_errors(fig, run: Mapping[str, np.ndarray]) -> None:
    """Fig 10: |e_x|, |e_y|, |e_z| (mm), |e_delta| (deg) and e_Q (mm)."""
    t = run["t"]
    e = run["q"] - run["q_ref"]
    axes = fig.subplots(5, 1, sharex=True)
    series = [
        (1e3 * np.abs(e[:, 0]), "|e_x| [mm]", 1e3 * PAPER_ERROR_BOUND_M),
        (1e3 * np.abs(e[:, 1]), "|e_y| [mm]", 1e3 * PAPER_ERROR_BOUND_M),
        (1e3 * np.abs(e[:, 2]), "|e_z| [mm]", 1e3 * PAPER_ERROR_BOUND_M),
        (np.degrees(np.abs(e[:, 3])), "|e_delta| [deg]", PAPER_ERROR_BOUND_DEG),
        (1e3 * np.linalg.norm(e[:, :3], axis=1), "e_Q [mm]", None),
    ]
    for ax, (y, label, bound) in zip(axes, series):
        ax.plot(t, y, "C0", lw=0.8)
        if bound is not None:
            ax.axhline(bound, color="C3", ls="--", lw=0.8, label="paper's bound")
        ax.set_ylabel(label)
    axes[0].legend(loc="upper right", fontsize="small")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("Fig. 10: tracking errors")


def fig11_torques(fig, run: Mapping[str, np.ndarray]) -> None:
    """Fig 11: drum torques, with the feedforward part dashed."""
    t, tau = run["t"], run["tau"]
    ff = run.get("tau_ff")
    axes = fig.subplots(4, 1, sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(t, tau[:, i], _PAIR_COLORS[i], lw=0.8, label="tau")
        if ff is not None:
            ax.plot(t, ff[:, i], "k--", lw=0.8, label="feedforward")
        ax.set_ylabel(f"tau{i + 1} [N m]")
    axes[0].legend(loc="upper right", fontsize="small", ncol=2)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("Fig. 11: motor torques and feedforward")


def fig12_tensions(fig, run: Mapping[str, np.ndarray], slack: Sequence[Mapping] = ()) -> None:
    """Fig 12: pair tensions with the zero line; slack intervals shaded."""
    t, tension = run["t"], run["tension"]
    axes = fig.subplots(4, 1, sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(t, tension[:, i], _PAIR_COLORS[i], lw=0.8)
        ax.axhline(0.0, color="k", lw=0.8)
        _shade_slack(ax, slack, pair=i)
        ax.set_ylabel(f"T{i + 1} [N]")
    axes[-1].set_xlabel("t [s]")
    title = "Fig. 12: pair tensions"
    if slack:
        title += f" (slack shaded: {len(slack)} intervals)"
    fig.suptitle(title)


def save_figures(
    run: Mapping[str, np.ndarray],
    out: "os.PathLike[str] | str | Callable[..., None]",
    slack: Sequence[Mapping] = (),
    waypoints: Optional[np.ndarray] = None,
    figures: Sequence[int] = tuple(FIGURES),
    dpi: int = 110,
) -> List[str]:
    """Draws the paper's Figs 7-12 of `run` as PNG files (names in
    :data:`FIGURES`) and returns their paths. `out` is a folder, or a
    function ``out(name, figure, dpi=...)`` that saves each figure itself
    (``cspr simulate`` writes through its output folder this way); the
    names are then returned."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    draw = {
        7: lambda f: fig7_path(f, run, waypoints),
        8: lambda f: fig8_reference(f, run),
        9: lambda f: fig9_tracking(f, run),
        10: lambda f: fig10_errors(f, run),
        11: lambda f: fig11_torques(f, run),
        12: lambda f: fig12_tensions(f, run, slack),
    }
    sizes = {7: (7.0, 6.0), 8: (10.0, 7.0)}
    paths = []
    for n in figures:
        fig = Figure(figsize=sizes.get(n, (10.0, 8.0)))
        FigureCanvasAgg(fig)
        draw[n](fig)
        fig.tight_layout()
        if callable(out):
            out(FIGURES[n], fig, dpi=dpi)
            paths.append(FIGURES[n])
        else:
            path = os.path.join(os.fspath(out), FIGURES[n])
            fig.savefig(path, dpi=dpi)
            paths.append(path)
    return paths
