#!/usr/bin/env python3
"""Writes the criterion medians of `cargo bench` into the blocks of docs/performance.md.

Usage: python3 scripts/bench_table.py [CRITERION_DIR] [--baseline NAME] [--print] [--check]

CRITERION_DIR defaults to target/criterion, the baseline to "new" (the last
run). Each block of :data:`BLOCKS` lists the benches whose name starts with
one of its prefixes. ``--print`` prints every bench found instead.
``--check`` compares the blocks with the criterion results on this machine;
a block whose benches have no results here is left as it is (its benches
were not run), and where no block has results (no ``cargo bench`` run
here, as on a fresh clone) the check is skipped with that reason.
"""

from __future__ import annotations

import json
import os
import pathlib
import statistics
import sys
from typing import Dict, List, Optional, Tuple

import docblocks

HOT = ("ik/", "dynamics/", "rk4/", "control/", "tick/")

#: Generated block of docs/performance.md -> (bench name prefixes it shows,
#: the criterion baseline it reads: None for --baseline). The two "hot"
#: blocks are the dynamics and control benches at each instruction-set
#: level, saved as named baselines (see the Reproduce part of the page).
BLOCKS: Dict[str, Tuple[Tuple[str, ...], Optional[str]]] = {
    "bench-closed-loop": (("batch/", "scenario/"), None),
    "bench-elastic": (("elastic/",), None),
    "bench-hot-baseline": (HOT, "simd-baseline"),
    "bench-hot-v3": (HOT, "simd-v3"),
    "bench-hot-before-baseline": (HOT, "before-baseline"),
    "bench-hot-before-v3": (HOT, "before-x86-64-v3"),
    "bench-hot-fma": (HOT, "fma-contract"),
}

#: The speed targets of issue 11 (bench, target in ns) and the columns of
#: the generated ``bench-targets`` block of docs/performance.md: (heading,
#: the criterion baselines of its rounds). The first column is the one
#: judged against the target (its best round).
TARGETS: Tuple[Tuple[str, float], ...] = (
    ("tick/10 substeps", 2300.0),
    ("tick/1 substeps", 320.0),
    ("control/step", 90.0),
)
TARGET_COLUMNS: Tuple[Tuple[str, Tuple[str, ...]], ...] = (
    ("now, x86-64-v3", ("simd-v3", "simd-v3-r2")),
    ("before, x86-64-v3", ("before-x86-64-v3", "before-x86-64-v3-r2")),
    ("now, baseline", ("simd-baseline", "simd-baseline-r2")),
    ("before, baseline", ("before-baseline", "before-baseline-r2")),
    ("FMA-contraction build", ("fma-contract", "fma-contract-r2")),
)


#: The hot path of the reduced model before the general model of any cable
#: robot (commit 8660fc6) and now, four alternating rounds each: the columns
#: of the ``bench-general-model`` block (heading, the criterion baselines of
#: its rounds).
GENERAL_MODEL_COLUMNS: Tuple[Tuple[str, Tuple[str, ...]], ...] = (
    ("before (8660fc6), rounds 1-4", tuple(f"gen-before-r{r}" for r in range(1, 5))),
    ("now, rounds 1-4", tuple(f"gen-now-r{r}" for r in range(1, 5))),
)


def fmt(ns: float) -> str:
    if ns >= 1e6:
        return f"{ns / 1e6:.3g} ms"
    if ns >= 1e3:
        return f"{ns / 1e3:.3g} us"
    return f"{ns:.3g} ns"


def results(root: pathlib.Path, baseline: str) -> List[Tuple[str, float, float, float]]:
    """(name, median, CI low, CI high) of each bench under `root`, ns."""
    rows = []
    for bench in sorted(root.glob(f"**/{baseline}/benchmark.json")):
        name = json.loads(bench.read_text())["full_id"]
        est = json.loads((bench.parent / "estimates.json").read_text())["median"]
        ci = est["confidence_interval"]
        rows.append((name, est["point_estimate"], ci["lower_bound"], ci["upper_bound"]))
    return sorted(rows)


def table(rows) -> str:
    lines = ["| bench | median | 95% CI of the median |", "|---|---|---|"]
    lines += [f"| `{name}` | {fmt(med)} | {fmt(lo)} .. {fmt(hi)} |" for name, med, lo, hi in rows]
    return "\n".join(lines)


def targets(root: pathlib.Path) -> Optional[str]:
    """The ``bench-targets`` table: each target bench's median in each
    round of each column of :data:`TARGET_COLUMNS`, and whether the best
    round of the first column meets the target; None when a round has no
    results here."""
    medians: Dict[Tuple[str, str], float] = {}
    for _, rounds in TARGET_COLUMNS:
        for b in rounds:
            for name, med, _, _ in results(root, b):
                medians[(name, b)] = med
    head = "| target | " + " | ".join(h for h, _ in TARGET_COLUMNS) + " | met? |"
    lines = [head, "|---" * (len(TARGET_COLUMNS) + 2) + "|"]
    for name, goal in TARGETS:
        cells = []
        for _, rounds in TARGET_COLUMNS:
            if any((name, b) not in medians for b in rounds):
                return None
            cells.append(" / ".join(fmt(medians[(name, b)]) for b in rounds))
        best = min(medians[(name, b)] for b in TARGET_COLUMNS[0][1])
        met = "yes" if best <= goal else "no"
        lines.append(f"| `{name}` <= {fmt(goal)} | " + " | ".join(cells) + f" | {met} |")
    return "\n".join(lines)


def rounds(root: pathlib.Path, prefixes: Tuple[str, ...],
           columns: Tuple[Tuple[str, Tuple[str, ...]], ...]) -> Optional[str]:
    """Each bench under `prefixes` with its median in every round of every
    column, and the ratio of the last column's median round to the
    first's; None when a round has no results here."""
    medians: Dict[Tuple[str, str], float] = {}
    for _, names in columns:
        for b in names:
            for name, med, _, _ in results(root, b):
                if name.startswith(prefixes):
                    medians[(name, b)] = med
    benches = sorted({name for name, _ in medians})
    if not benches:
        return None
    head = "| bench | " + " | ".join(h for h, _ in columns) + " | median / median |"
    lines = [head, "|---" * (len(columns) + 2) + "|"]
    for name in benches:
        if any((name, b) not in medians for _, names in columns for b in names):
            return None
        cells = [" / ".join(fmt(medians[(name, b)]) for b in names) for _, names in columns]
        mid = [statistics.median(medians[(name, b)] for b in names) for _, names in columns]
        lines.append(f"| `{name}` | " + " | ".join(cells) + f" | {mid[-1] / mid[0]:.2f} |")
    return "\n".join(lines)


def options(ap) -> None:
    ap.add_argument("criterion", nargs="?", default="target/criterion", help="criterion folder")
    ap.add_argument("--baseline", default="new", help='criterion baseline (default "new")')
    ap.add_argument("--print", action="store_true", help="print every bench, change nothing")


def build(args) -> Dict[str, str]:
    root = pathlib.Path(args.criterion)
    if not root.is_absolute():
        root = pathlib.Path(docblocks.ROOT) / root
    rows = results(root, args.baseline)
    if args.print:
        print(table(rows))
        raise SystemExit(0)
    blocks, missing = {}, []
    for name, (prefixes, baseline) in BLOCKS.items():
        mine = [r for r in (rows if baseline is None else results(root, baseline))
                if r[0].startswith(prefixes)]
        if mine:
            blocks[name] = table(mine)
        else:
            missing.append(", ".join(prefixes))
    general = rounds(root, HOT, GENERAL_MODEL_COLUMNS)
    if general is not None:
        blocks["bench-general-model"] = general
    else:
        missing.append("the rounds of the general-model table")
    goal = targets(root)
    if goal is not None:
        blocks["bench-targets"] = goal
    else:
        missing.append("the rounds of the target table")
    where = f"in {os.path.relpath(root)} (run cargo bench first)"
    if not blocks:
        raise docblocks.Skip(f"no criterion results for {'; '.join(missing)} {where}")
    for prefixes in missing:
        print(f"left as it is: no criterion results for {prefixes} {where}", file=sys.stderr)
    return blocks


if __name__ == "__main__":
    sys.exit(docblocks.main("docs/performance.md", build, __doc__, add_arguments=options))
