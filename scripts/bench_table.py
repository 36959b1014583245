#!/usr/bin/env python3
"""Print the criterion medians of the last `cargo bench` run as a Markdown table.

Usage: scripts/bench_table.py [CRITERION_DIR] [BASELINE]
CRITERION_DIR defaults to target/criterion; BASELINE to "new" (the last run).
"""
import json
import pathlib
import sys


def fmt(ns: float) -> str:
    if ns >= 1e6:
        return f"{ns / 1e6:.3g} ms"
    if ns >= 1e3:
        return f"{ns / 1e3:.3g} us"
    return f"{ns:.3g} ns"


def main() -> None:
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/criterion")
    baseline = sys.argv[2] if len(sys.argv) > 2 else "new"
    rows = []
    for bench in sorted(root.glob(f"**/{baseline}/benchmark.json")):
        name = json.loads(bench.read_text())["full_id"]
        est = json.loads((bench.parent / "estimates.json").read_text())["median"]
        ci = est["confidence_interval"]
        rows.append((name, est["point_estimate"], ci["lower_bound"], ci["upper_bound"]))
    print("| bench | median | 95% CI of the median |")
    print("|---|---|---|")
    for name, med, lo, hi in rows:
        print(f"| `{name}` | {fmt(med)} | {fmt(lo)} .. {fmt(hi)} |")


if __name__ == "__main__":
    main()
