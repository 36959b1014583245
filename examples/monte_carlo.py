"""Monte Carlo robustness study of the paper's pick-and-place scenario.

Draws N payload sets and controller model errors, runs them all with
cspr.simulate_batch, and writes PNG histograms of the max 3D tracking error
and of the min pair tension, plus docs/monte_carlo.md with the statistics,
the slack figures and the batch's wall time.

    python examples/monte_carlo.py            # N = 10 000, as in docs/monte_carlo.md
    python examples/monte_carlo.py --n 500    # a quick run (rewrites the page: do not commit it)
    python examples/monte_carlo.py --check    # exit 1 if docs/monte_carlo.md is not up to date

docs/monte_carlo.md is made of generated blocks (scripts/docblocks.py); the
block of this machine's timings is rewritten but not compared by --check.

Draws (seeded, so the study is repeatable):
- each object's payload: uniform in [0.5, 1.5] x its Table 3 mass;
- the controller's end-effector mass: relative error uniform in [-10 %, +10 %];
- its drum inertia J: uniform in [-20 %, +20 %]; its drum friction nu:
  uniform in [-30 %, +30 %] (the same error on all four drums).
The controller is the scenario's default (eq 26 gains tuned on its own,
erroneous model; paper feedforward; measured damping; mass model "known",
so it knows the drawn payload).
"""

from __future__ import annotations

import os
import platform
import sys
import tempfile
import time

import numpy as np

import cspr
from cspr import machine

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
import docblocks  # noqa: E402

NOMINAL = [0.150, 0.200, 0.100, 0.250, 0.050]  # Table 3, kg
RANGES = {"mass": 0.10, "inertia": 0.20, "friction": 0.30}


def draw(n: int, seed: int) -> tuple[list[dict], np.ndarray, np.ndarray]:
    """n run dicts, with the payloads (n, 5) and model errors (n, 3) drawn."""
    rng = np.random.default_rng(seed)
    payloads = rng.uniform(0.5, 1.5, size=(n, len(NOMINAL))) * np.array(NOMINAL)
    errors = np.column_stack(
        [rng.uniform(-r, r, size=n) for r in RANGES.values()]
    )
    runs = [
        {
            "payloads": p.tolist(),
            "model_error": dict(zip(RANGES, e.tolist())),
        }
        for p, e in zip(payloads, errors)
    ]
    return runs, payloads, errors


def histogram(values, nominal, xlabel, title, path, zero_line=False):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.hist(values, bins=60, color="tab:blue", alpha=0.8)
    ax.axvline(nominal, color="tab:red", lw=1.5, label="nominal run")
    if zero_line:
        ax.axvline(0.0, color="k", lw=1, ls="--", label="zero tension")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("runs")
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def segment_rows(robot) -> list[str]:
    """Markdown rows of the nominal run's slack, per segment."""
    names = cspr.Scenario.paper().plan(robot).names
    summary = cspr.simulate(robot, cspr.Scenario.paper()).summary()
    rows = []
    for k, g in enumerate(summary["segments"]):
        iv = ", ".join(
            f"{i['pair'] + 1}: {i['start']:.3f}-{i['end']:.3f}" for i in g["slack_intervals"]
        )
        rows.append(
            f"| {k} {names[k]} -> {names[k + 1]} | {g['slack_time']:.3f} | {g['min_tension']:.3f} | {iv or '-'} |"
        )
    return rows


def quantiles(v) -> str:
    q = np.quantile(v, [0.0, 0.05, 0.5, 0.95, 1.0])
    return " | ".join(f"{x:.4g}" for x in q)


def options(ap) -> None:
    ap.add_argument("--n", type=int, default=10_000, help="number of draws (default 10000)")
    ap.add_argument("--threads", type=int, default=None, help="worker threads (default: one per core)")
    ap.add_argument("--seed", type=int, default=2018)


def main() -> int:
    def build(a) -> dict:
        if a.check and (a.n, a.seed) != (10_000, 2018):
            raise SystemExit("--check compares the page's study: N = 10000, seed 2018")
        with tempfile.TemporaryDirectory() as tmp:
            docs = tmp if a.check else os.path.join(ROOT, "docs")
            return study(a, docs)

    return docblocks.main(
        "docs/monte_carlo.md", build, __doc__, add_arguments=options, unchecked=("mc-timing",)
    )


def study(args, docs: str) -> dict:
    """Runs the study, draws its histograms into `docs`/img and returns the page's blocks."""
    robot = cspr.Robot.paper()
    runs, payloads, errors = draw(args.n, args.seed)
    nominal = cspr.simulate_batch(robot, [{}], progress=False)
    threads = args.threads or os.cpu_count()

    cpu0 = time.process_time()
    start = time.perf_counter()
    out = cspr.simulate_batch(robot, runs, threads=args.threads, progress=not args.check)
    wall = time.perf_counter() - start
    cpu = time.process_time() - cpu0

    failed = np.flatnonzero(out["error"] != "")
    ok = out["error"] == ""
    e3 = out["max_error_3d"][ok] * 1e3  # mm
    tmin = out["min_tension"][ok]
    slack = out["slack_time"][ok]
    intervals = out["slack_intervals"][ok]
    steps = int(out["steps"][ok].sum())
    e3_nom = nominal["max_error_3d"][0] * 1e3
    tmin_nom = nominal["min_tension"][0]

    img = os.path.join(docs, "img")
    os.makedirs(img, exist_ok=True)
    histogram(
        e3, e3_nom, "max 3D tracking error over the run (mm)",
        f"Paper scenario, {len(e3)} draws: max tracking error",
        os.path.join(img, "monte_carlo_error.png"),
    )
    histogram(
        tmin, tmin_nom, "min pair tension over the run (N)",
        f"Paper scenario, {len(tmin)} draws: min pair tension",
        os.path.join(img, "monte_carlo_tension.png"), zero_line=True,
    )

    # Which error drives the max tracking error: correlation with each draw.
    labels = [f"payload {k + 1}" for k in range(payloads.shape[1])] + [f"{k} error" for k in RANGES]
    draws = np.column_stack([payloads, errors])[ok]
    corr = [float(np.corrcoef(draws[:, j], e3)[0, 1]) for j in range(draws.shape[1])]

    blocks = {}
    lines = [
        "Generated by `python examples/monte_carlo.py` (N = 10 000 draws; `--n 500` gives a quick run;",
        "`--check` fails if this page is out of date). Do not edit the generated blocks by hand:",
        "rerun the script.",
        "",
        "The paper's pick-and-place scenario (Table 3, 11 segments, 18.4 s) in closed loop at 1 kHz,",
        "planned with the default options (cubic time law, rule `az`: reference Z acceleration >= -0.8 g),",
        "over draws of the payloads and of the errors of the controller's model:",
        "",
        "- each object's payload uniform in [0.5, 1.5] x its Table 3 mass;",
        "- the controller's end-effector mass error uniform in [-10 %, +10 %], drum inertia J in",
        "  [-20 %, +20 %], drum friction nu in [-30 %, +30 %] (one error for all four drums);",
        f"- the controller is the scenario's default: eq (26) gains ({cspr.paper.CROSSOVER:g} rad/s, "
        f"{cspr.paper.PHASE_MARGIN_DEG:g} deg) tuned on its",
        "  own erroneous model, paper feedforward, damping on the measured drum rate, mass model",
        "  `known` (it knows the drawn payload, not the true end-effector mass or drums);",
        "- the plant is the rigid-cable model with the true values, RK4 with the default substeps.",
        "",
        f"Seed {args.seed}. Runs: {args.n}; failed: {len(failed)}"
        + (f" (first: run {failed[0]}: {out['error'][failed[0]]})" if len(failed) else "") + ".",
        "",
        "The runs are one `cspr.simulate_batch` call (Rust: `cspr_core::batch::simulate_batch`):",
        "",
        "```python",
        "runs = [{\"payloads\": [0.16, 0.21, 0.09, 0.3, 0.04],",
        "         \"model_error\": {\"mass\": 0.05, \"inertia\": -0.1, \"friction\": 0.2}}, ...]",
        "out = cspr.simulate_batch(robot, runs)   # dict of arrays, one row per run",
        "out[\"max_error_3d\"], out[\"min_tension\"], out[\"slack_time\"], out[\"error\"]",
        "```",
        "",
        "The plan of the paper scenario is computed once and shared (rule `az` does not depend on",
        "the payloads); each run builds its controller on its own model and simulates without the",
        "log. The results are the same, bit for bit, whatever the number of threads (tested).",
        "",
        "## How long it took",
    ]
    blocks["mc-intro"] = "\n".join(lines)
    lines = [
        f"- batch wall time: {wall:.1f} s for {args.n} runs ({steps / 1e6:.1f} M control steps),",
        f"  {args.n / wall:.0f} runs/s, {steps / wall / 1e6:.2f} M steps/s;",
        f"- threads: {threads} (`cspr.simulate_batch(..., threads={args.threads})`), on "
        f"{platform.machine()} with {os.cpu_count()} logical CPUs ({machine.cpu_name()}),",
        f"  a machine shared with other work while it ran: the process used {cpu:.1f} s of CPU time,",
        f"  {cpu / wall:.2f} cores on average, so the wall time is an upper bound.",
    ]
    blocks["mc-timing"] = "\n".join(lines)
    lines = [
        "## Max tracking error",
        "",
        "![max 3D error](img/monte_carlo_error.png)",
        "",
        "max over the run of |(e_x, e_y, e_z)|, mm (quantiles min | 5 % | median | 95 % | max):",
        "",
        f"- {quantiles(e3)}",
        f"- nominal run (Table 3 payloads, exact model): {e3_nom:.4g} mm",
        "",
        "Correlation of the max 3D error with each draw:",
        "",
        "| draw | correlation |",
        "|---|---|",
        *[f"| {lab} | {c:+.2f} |" for lab, c in zip(labels, corr)],
        "",
        "## Min tension and slack",
        "",
        "![min tension](img/monte_carlo_tension.png)",
        "",
        "min over the run of the four pair tensions, N (quantiles min | 5 % | median | 95 % | max):",
        "",
        f"- {quantiles(tmin)}",
        f"- nominal run: {tmin_nom:.4g} N",
        "",
        "Slack (a pair tension <= 0; the run is flagged and goes on):",
        "",
        f"- runs with slack: {int((slack > 0).sum())} of {len(slack)} ({100 * np.mean(slack > 0):.1f} %);",
        f"- slack time per run, s: {quantiles(slack)} (nominal run {nominal['slack_time'][0]:.3f} s);",
        f"- slack intervals per run: {quantiles(intervals)} (nominal run {nominal['slack_intervals'][0]}).",
        "",
        ("Every run has slack, the nominal one too." if bool(np.all(slack > 0)) else
         f"{100 * np.mean(slack > 0):.1f} % of the runs have slack.")
        + " Two causes, seen in the nominal run below:",
        "",
        "- waypoint 1a of Table 3, (0.16, 0.86, 0.25, -9 deg), is statically infeasible with the",
        "  geometry of docs/model.md: pair 2 holds a negative tension at rest there (-0.94 N with its",
        "  0.15 kg; static tensions scale with the total mass, so no payload fixes it), and a pair",
        "  stays slack through the approach to it;",
        "- away from 1a, the moves planned by the duration rule `az`, which bounds only the",
        "  reference Z acceleration (>= -0.8 g), still unload one or two pairs for 0.1 to 0.4 s in",
        "  every segment but the last.",
        "",
        "The rigid-cable model assumes taut cables, so it is outside its validity during these",
        "intervals; the tracking errors above include them. The planner's rule `tension`",
        "(`rule=\"tension\"`) plans durations that keep the reference tensions >= a bound, but it",
        "cannot plan the move to 1a, which is infeasible at rest.",
        "",
        "Slack in the nominal run, per segment (pairs 1-4):",
        "",
        "| segment | slack time (s) | min tension (N) | intervals (pair: start-end s) |",
        "|---|---|---|---|",
        *segment_rows(robot),
        "",
    ]
    blocks["mc-results"] = "\n".join(lines)
    print(f"{args.n} runs in {wall:.1f} s ({args.n / wall:.0f} runs/s, {threads} threads)")
    return blocks


if __name__ == "__main__":
    sys.exit(main())
