#!/usr/bin/env python3
"""Measures batch throughput against Dask workers and runs the 100 000-run
example of docs/scale.md, then writes the page's generated blocks.

    python scripts/scale_doc.py             # measure, save docs/data/scale.json, rewrite docs/scale.md
    python scripts/scale_doc.py --render    # rewrite docs/scale.md from docs/data/scale.json
    python scripts/scale_doc.py --check     # exit 1 if docs/scale.md does not show docs/data/scale.json

Timings change from run to run, so the measurements are kept in
docs/data/scale.json and the page is rendered from them: ``--check`` tests
that the page shows what was measured, without measuring again. Needs
``pip install cspr[dask]``. ``--example-runs`` and ``--runs`` shrink the
measurements for a quick try (the page then says so).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from typing import Dict, List, Optional, Sequence

import numpy as np

import cspr
from cspr import machine

import docblocks

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOC = os.path.join(ROOT, "docs", "scale.md")
DATA = os.path.join(ROOT, "docs", "data", "scale.json")
NOMINAL = [0.150, 0.200, 0.100, 0.250, 0.050]  # Table 3 payloads, kg

#: The 100 000-run example: one object moved by about 0.1 m, 2 s of motion.
SHORT = open(os.path.join(ROOT, "scenarios", "short.toml")).read()


def paper_runs(n: int, seed: int = 2018) -> List[dict]:
    """n runs of the paper scenario with random payloads."""
    rng = np.random.default_rng(seed)
    payloads = rng.uniform(0.5, 1.5, size=(n, len(NOMINAL))) * np.array(NOMINAL)
    return [{"payloads": p.tolist()} for p in payloads]


def example_runs(n: int, seed: int = 100_000) -> List[dict]:
    """The example's runs: payload 0 to 1 kg, controller model errors."""
    scenario = cspr.Scenario.from_toml_str(SHORT)
    rng = np.random.default_rng(seed)
    m = rng.uniform(0.0, 1.0, n)
    e = rng.uniform(-0.2, 0.2, (n, 2))
    return [
        {"scenario": scenario, "payloads": [float(mi)],
         "model_error": {"mass": float(a), "inertia": float(b)}}
        for mi, (a, b) in zip(m, e)
    ]


def timed(f):
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    out = f()
    wall = time.perf_counter() - t0
    return {"wall": wall, "load": load, "failed": int((out["error"] != "").sum())}, out


def measure(runs_n: int, example_n: int) -> dict:
    from distributed import Client, LocalCluster

    robot = cspr.Robot.paper()
    runs = paper_runs(runs_n)
    rows = []
    for threads in (1, 2):
        cspr.simulate_batch(robot, runs[:4], threads=threads, progress=False)
        r, _ = timed(lambda: cspr.simulate_batch(robot, runs, threads=threads, progress=False))
        rows.append(dict(r, how="local", workers=threads))
    example = None
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            cspr.simulate_batch(robot, runs[:4], client=client, progress=False)  # warm the workers
            r, out = timed(lambda: cspr.simulate_batch(robot, runs, client=client, progress=False))
            local = cspr.simulate_batch(robot, runs, progress=False)
            r["identical"] = all(out[k].tobytes() == local[k].tobytes() for k in local)
            rows.append(dict(r, how="dask", workers=workers))
            if workers == 2:
                ex = example_runs(example_n)
                r, out = timed(lambda: cspr.simulate_batch(robot, ex, client=client,
                                                           progress=False))
                e3 = out["max_error_3d"][out["error"] == ""]
                m = np.array([x["payloads"][0] for x in ex])
                worst = int(np.nanargmax(out["max_error_3d"]))
                example = dict(
                    r, runs=example_n, steps=int(out["steps"].sum()),
                    quantiles_mm=(1e3 * np.quantile(e3, [0.0, 0.05, 0.5, 0.95, 1.0])).tolist(),
                    slack_runs=int((out["slack_intervals"] > 0).sum()),
                    min_tension=float(np.nanmin(out["min_tension"])),
                    worst=worst, worst_payload=float(m[worst]),
                    worst_error=ex[worst]["model_error"],
                    corr_payload=float(np.corrcoef(m, out["max_error_3d"])[0, 1]),
                )
    return {
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "cpu": machine.cpu_name(), "cpus": os.cpu_count(), "machine": platform.machine(),
        "runs": runs_n, "rows": rows, "example": example,
        "simd": getattr(cspr, "simd", lambda: "baseline")(),
    }


def table(head: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def busy(load: float, cpus: int) -> str:
    """A warning when other work shared the cores during the measurement."""
    if load <= cpus:
        return ""
    return (
        f"\n\nThe load average ({load:.1f}) exceeded the {cpus} CPUs: other work shared "
        "the cores, so these rates are lower bounds and the rows do not compare the "
        "configurations; rerun the script on a quiet machine."
    )


def busy_note(load: float, cpus: int) -> str:
    return ", other work sharing the cores: a lower bound" if load > cpus else ""


def render(d: dict) -> Dict[str, str]:
    rows = d["rows"]
    base = next(r for r in rows if r["how"] == "local" and r["workers"] == 1)
    body = []
    for r in rows:
        rate = d["runs"] / r["wall"]
        how = (f"local, `threads={r['workers']}`" if r["how"] == "local"
               else f"Dask, {r['workers']} worker process{'es' if r['workers'] > 1 else ''}")
        same = "" if r["how"] == "local" else ("yes" if r["identical"] else "**no**")
        body.append([how, f"{r['wall']:.2f} s", f"{rate:.0f}", f"{base['wall'] / r['wall']:.2f}x",
                     f"{r['load']:.1f}", same])
    blocks = {
        "machine": (
            f"Measured {d['date']} on {d['machine']}, {d['cpus']} logical CPUs "
            f"({d['cpu']}), SIMD level `{d['simd']}`; `python scripts/scale_doc.py`."
        ),
        "throughput": (
            f"{d['runs']} runs of the paper scenario (Table 3 with random payloads, "
            "default substeps), wall time of one `cspr.simulate_batch` call after a "
            "warm-up; Dask: `LocalCluster(n_workers=W, threads_per_worker=1, "
            "processes=True)`, default chunks.\n\n"
            + table(["how", "wall time", "runs/s", "vs 1 thread", "load average before",
                     "same bits as local"], body)
            + busy(max(r["load"] for r in rows), d["cpus"])
        ),
    }
    ex = d["example"]
    q = " | ".join(f"{v:.3f}" for v in ex["quantiles_mm"])
    blocks["example"] = (
        f"- {ex['runs']} runs, {ex['steps'] / 1e6:.1f} M control steps, on the two-worker "
        f"cluster above: {ex['wall']:.1f} s wall time, {ex['runs'] / ex['wall']:.0f} runs/s "
        f"(load average {ex['load']:.1f} before the run{busy_note(ex['load'], d['cpus'])}); "
        f"failed runs: {ex['failed']}.\n"
        f"- max 3D tracking error, mm (min | 5 % | median | 95 % | max): {q}.\n"
        f"- runs with a slack interval: {ex['slack_runs']}; lowest pair tension "
        f"{ex['min_tension']:.2f} N.\n"
        f"- correlation of the max 3D error with the payload: {ex['corr_payload']:.3f}; the "
        f"worst run (#{ex['worst']}) carries {ex['worst_payload']:.3f} kg with model errors "
        f"mass {ex['worst_error']['mass']:+.3f}, inertia {ex['worst_error']['inertia']:+.3f}."
    )
    return blocks



def arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--render", action="store_true", help="render from docs/data/scale.json")
    ap.add_argument("--runs", type=int, default=200, help="runs of the throughput table")
    ap.add_argument("--example-runs", type=int, default=100_000, help="runs of the example")


def build(args: argparse.Namespace) -> dict:
    """The page's blocks: from docs/data/scale.json with --check or --render,
    else measured now (and the file rewritten)."""
    if args.check or args.render:
        with open(DATA, encoding="utf-8") as f:
            data = json.load(f)
    else:
        data = measure(args.runs, args.example_runs)
        with open(DATA, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=1)
            f.write("\n")
    return render(data)


def main(argv: Optional[Sequence[str]] = None) -> int:
    return docblocks.main("docs/scale.md", build, __doc__, argv, add_arguments=arguments)


if __name__ == "__main__":
    sys.exit(main())
