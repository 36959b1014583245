"""Figures of a run on the elastic-cable plant (``cspr simulate --plant
elastic``): roll and pitch against time, the eight cable tensions with
their slack shaded, and the spectrum of the end-effector's motion with the
computed natural frequencies marked (docs/elastic.md)."""

from __future__ import annotations

from typing import Callable, Dict, List, Optional

import numpy as np

#: File names of the elastic figures.
FIGURES: Dict[str, str] = {
    "roll_pitch": "elastic_roll_pitch.png",
    "cables": "elastic_cable_tensions.png",
    "spectrum": "elastic_spectrum.png",
}


def roll_pitch(fig, run) -> None:
    """Roll and pitch (deg) against time (s)."""
    t = run["t"]
    ax = fig.add_subplot(1, 1, 1)
    for k, name in enumerate(("roll", "pitch")):
        ax.plot(t, np.degrees(run["roll_pitch"][:, k]), label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("angle [deg]")
    ax.set_title("Roll and pitch of the end-effector (elastic plant)")
    ax.legend()
    ax.grid(True, alpha=0.3)


def _slack_spans(t: np.ndarray, slack: np.ndarray):
    """(start, end) times of the runs of True in `slack`."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], slack.astype(int), [0]])))
    for a, b in zip(edges[::2], edges[1::2]):
        yield t[a], t[min(b, len(t) - 1)]


def cable_tensions(fig, run) -> None:
    """The eight cable tensions (N), one panel a pair, slack shaded."""
    t = run["t"]
    tension = run["cable_tension"]
    for i in range(4):
        ax = fig.add_subplot(4, 1, i + 1)
        for c, (side, colour) in enumerate((("upper", "C0"), ("lower", "C1"))):
            ax.plot(t, tension[:, i, c], colour, lw=0.8, label=side)
            for a, b in _slack_spans(t, tension[:, i, c] <= 0.0):
                ax.axvspan(a, b, color=colour, alpha=0.25, lw=0)
        ax.set_ylabel(f"pair {i + 1} [N]")
        ax.grid(True, alpha=0.3)
        if i == 0:
            ax.set_title("Cable tensions (slack shaded, in the cable's colour)")
            ax.legend(loc="upper right")
    ax.set_xlabel("t [s]")


def spectrum(fig, run, frequencies: Optional[np.ndarray] = None) -> None:
    """Amplitude spectrum of the tracking error (x, y, z, yaw) and of roll
    and pitch, with `frequencies` (Hz) marked."""
    t = run["t"]
    dt = float(t[1] - t[0])
    signals = {
        "x": run["q"][:, 0] - run["q_ref"][:, 0],
        "y": run["q"][:, 1] - run["q_ref"][:, 1],
        "z": run["q"][:, 2] - run["q_ref"][:, 2],
        "roll": run["roll_pitch"][:, 0],
        "pitch": run["roll_pitch"][:, 1],
    }
    ax = fig.add_subplot(1, 1, 1)
    f = np.fft.rfftfreq(len(t), dt)
    window = np.hanning(len(t))
    for name, x in signals.items():
        a = np.abs(np.fft.rfft((x - x.mean()) * window)) * 2.0 / window.sum()
        ax.semilogy(f[1:], a[1:], lw=0.8, label=name)
    if frequencies is not None:
        for k, fk in enumerate(frequencies):
            ax.axvline(fk, color="k", ls="--", lw=0.7, label="natural frequencies" if k == 0 else None)
    ax.set_xlim(0.0, min(f[-1], 100.0))
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("amplitude [m or rad]")
    ax.set_title("Spectrum of the end-effector motion; natural frequencies at the start pose")
    ax.legend()
    ax.grid(True, alpha=0.3)


def save_figures(
    run, out: Callable[..., None], frequencies: Optional[np.ndarray] = None, dpi: int = 110
) -> List[str]:
    """Draws the elastic figures of `run` (which has ``roll_pitch`` and
    ``cable_tension``) and saves each through ``out(name, figure,
    dpi=...)``; returns the names."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    draw = {
        "roll_pitch": lambda fig: roll_pitch(fig, run),
        "cables": lambda fig: cable_tensions(fig, run),
        "spectrum": lambda fig: spectrum(fig, run, frequencies),
    }
    names = []
    for key, name in FIGURES.items():
        fig = Figure(figsize=(10.0, 8.0 if key == "cables" else 5.0))
        FigureCanvasAgg(fig)
        draw[key](fig)
        fig.tight_layout()
        out(name, fig, dpi=dpi)
        names.append(name)
    return names
