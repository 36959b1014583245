#!/usr/bin/env python3
"""Writes the criterion medians of `cargo bench --bench lanes` (SIMD lanes in
simulate_batch) into docs/performance.md.

Usage: python3 scripts/lanes_doc.py [CRITERION_DIR] [--baseline NAME] [--check]

Run `CSPR_BENCH_CLOCK=cpu cargo bench --bench lanes` first. The blocks are
the medians (time per batch of 100 paper runs) and, from them, runs per
second and the speed-up of lanes=True over lanes=False per thread count.
``--check`` is skipped where no results of that bench exist (a fresh clone).
"""

from __future__ import annotations

import os
import pathlib
import re
import sys
from typing import Dict

import bench_table
import docblocks

PREFIX = "lanes/"


def speedups(rows) -> str:
    med = {name: m for name, m, _, _ in rows}
    lines = [
        "| threads | lanes=True, runs/s | lanes=False, runs/s | lanes / no lanes |",
        "|---|---|---|---|",
    ]
    for name, m in sorted(med.items()):
        hit = re.match(r"lanes/(\d+) paper runs/(\d+) threads/lanes=true$", name)
        if not hit:
            continue
        runs, threads = int(hit.group(1)), int(hit.group(2))
        other = med.get(name.replace("lanes=true", "lanes=false"))
        if other is None:
            continue
        per_s = lambda ns: runs / (ns * 1e-9)  # noqa: E731
        lines.append(
            f"| {threads} | {per_s(m):.0f} | {per_s(other):.0f} | {other / m:.2f}x |"
        )
    return "\n".join(lines)


def build(args) -> Dict[str, str]:
    root = pathlib.Path(args.criterion)
    if not root.is_absolute():
        root = pathlib.Path(docblocks.ROOT) / root
    rows = [r for r in bench_table.results(root, args.baseline) if r[0].startswith(PREFIX)]
    if not rows:
        raise docblocks.Skip(
            f"no criterion results for {PREFIX} in {os.path.relpath(root)} "
            "(run cargo bench --bench lanes first)"
        )
    return {"bench-lanes": bench_table.table(rows), "bench-lanes-speedup": speedups(rows)}


def options(ap) -> None:
    ap.add_argument("criterion", nargs="?", default="target/criterion", help="criterion folder")
    ap.add_argument("--baseline", default="new", help='criterion baseline (default "new")')


if __name__ == "__main__":
    sys.exit(
        docblocks.main(
            "docs/performance.md",
            build,
            __doc__,
            add_arguments=options,
            unchecked=("bench-lanes", "bench-lanes-speedup"),
        )
    )
