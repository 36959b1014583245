#!/usr/bin/env python3
"""Where the time of the test command goes: writes the block test-timings of docs/performance.md.

Usage:
    scripts/test.sh --full 2>&1 | tee test.log
    python3 scripts/test_timings.py --log test.log [--note "..."]   # record it
    python3 scripts/test_timings.py [--check]                     # page from the record

``scripts/test.sh`` echoes each command with the seconds since its start
(``+ [N s] command``). ``--log`` reads those lines from a log of one run,
keeps each command with its start (docs/data/test_timings.tsv, with the
note, e.g. the machine and its load) and rewrites the table (and the
README's line on the costs): each step's
time is the start of the next command minus its own start, and the steps
are summed into the stages of the command (setup and build, Rust tests,
Python tests, and what ``--full`` adds). Without ``--log`` the table comes
from the record, so ``--check`` compares it.
"""

from __future__ import annotations

import os
import re
import sys
from typing import Dict, List, Tuple

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import docblocks  # noqa: E402

PAGE = "docs/performance.md"
RECORD = os.path.join(docblocks.ROOT, "docs", "data", "test_timings.tsv")
LINE = re.compile(r"^\++ \[(\d+) s\] (.*)$")

#: The stages, each the commands whose text starts with one of its
#: prefixes (first match wins); the rest is "other". The steps after the
#: script's test of ``--full`` (``FULL_MARK``) are the stages of ``--full``,
#: named with its prefix.
STAGES: List[Tuple[str, Tuple[str, ...]]] = [
    ("install: venv, PyPI, the extension's build (the Rust tests' build beside it)",
     ("python3 -m venv", ".venv/bin/python -m pip", "MATURIN_PEP517_ARGS", "PY=")),
    ("Rust tests' build, beyond the install (it starts first, in the background)", ("wait ",)),
    ("Chromium (apt)", ("command -v chromium", "apt-get", "DEBIAN_FRONTEND")),
    ("cargo fmt", ("cargo fmt",)),
    ("lints: clippy and rustdoc", ("cargo clippy", "RUSTDOCFLAGS", "cargo doc")),
    ("Rust tests (nextest; their build before it, in the background)", ("cargo nextest",)),
    ("doctests", ("cargo test",)),
    ("benches and examples built", ("cargo bench", "cargo build")),
    ("Python tests (pytest)", (".venv/bin/python -m pytest",)),
    ("stub check (stubtest)", (".venv/bin/python -m mypy.stubtest",)),
    ("10 000-run Monte Carlo", (".venv/bin/python examples/monte_carlo.py",)),
    ("fuzzing (build and a run per target)", ("scripts/fuzz.sh",)),
    ("docs checks", (".venv/bin/python scripts/",)),
]

#: The echoed test after which the script goes on only with ``--full``.
FULL_MARK = "'[' 1 = 0 ']'"


def parse_log(path: str) -> List[Tuple[int, str]]:
    """The (start s, command) of each echoed command of a test.sh log, in
    order, the command's end at the log's last line."""
    out = []
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            m = LINE.match(line.rstrip("\n"))
            if m:
                out.append((int(m.group(1)), m.group(2)))
    if not out:
        raise SystemExit(f"{path}: no '+ [N s] command' lines (a log of scripts/test.sh?)")
    return out


def read_record() -> Tuple[str, int, List[Tuple[int, str]]]:
    with open(RECORD, encoding="utf-8") as f:
        lines = f.read().splitlines()
    note = lines[0].removeprefix("# ")
    total = int(lines[1].removeprefix("# total "))
    steps = [(int(a), b) for a, b in (line.split("\t", 1) for line in lines[2:])]
    return note, total, steps


def write_record(note: str, total: int, steps: List[Tuple[int, str]]) -> None:
    os.makedirs(os.path.dirname(RECORD), exist_ok=True)
    with open(RECORD, "w", encoding="utf-8") as f:
        f.write(f"# {note}\n# total {total}\n")
        for start, cmd in steps:
            f.write(f"{start}\t{cmd}\n")


def stage_of(cmd: str, full: bool) -> str:
    for name, prefixes in STAGES:
        if cmd.startswith(prefixes):
            return f"--full: {name}" if full else name
    return "other"


def stage_times(total: int, steps: List[Tuple[int, str]]) -> Dict[str, int]:
    """Seconds per stage: the stages of ``scripts/test.sh`` in the order of
    STAGES, then those of ``--full``, then "other"."""
    times: Dict[str, int] = {}
    ends = [s for s, _ in steps[1:]] + [total]
    full = False
    for (start, cmd), end in zip(steps, ends):
        full = full or cmd == FULL_MARK
        name = stage_of(cmd, full)
        times[name] = times.get(name, 0) + end - start
    order = [name for name, _ in STAGES]
    order = order + [f"--full: {name}" for name in order] + ["other"]
    return {name: times[name] for name in order if name in times}


def fast_seconds(times: Dict[str, int]) -> int:
    """The seconds of the stages that scripts/test.sh runs without --full."""
    return sum(t for name, t in times.items() if not name.startswith("--full"))


def table(note: str, total: int, steps: List[Tuple[int, str]]) -> str:
    times = stage_times(total, steps)
    rows = ["| stage | time |", "|---|---|"]
    for name, t in times.items():
        if t:
            rows.append(f"| {name} | {t / 60:.1f} min |")
    rows.append(f"| **`scripts/test.sh`** (all but `--full`'s stages) "
                f"| **{fast_seconds(times) / 60:.1f} min** |")
    rows.append(f"| **`scripts/test.sh --full`** | **{total / 60:.1f} min** |")
    return "\n".join(rows) + f"\n\nOne run from a fresh clone: {note}"


def readme_line(total: int, steps: List[Tuple[int, str]]) -> str:
    fast = fast_seconds(stage_times(total, steps))
    return (f"On the 2-core machine of `docs/performance.md` (\"The test command\"), from a "
            f"fresh clone, `./scripts/test.sh` took {fast / 60:.0f} min and "
            f"`./scripts/test.sh --full` {total / 60:.0f} min.")


def options(ap) -> None:
    ap.add_argument("--log", help="a log of scripts/test.sh to record")
    ap.add_argument("--total", type=int, help="the run's total seconds (default: last start + 1)")
    ap.add_argument("--note", default="", help="the machine and its load during the run")


def build(args) -> dict:
    if args.log:
        steps = parse_log(args.log)
        total = args.total if args.total else steps[-1][0] + 1
        write_record(args.note, total, steps)
    note, total, steps = read_record()
    return {"test-timings": table(note, total, steps)}


def build_readme(args) -> dict:
    _, total, steps = read_record()
    return {"test-cost": readme_line(total, steps)}


if __name__ == "__main__":
    code = docblocks.main(PAGE, build, __doc__, add_arguments=options)
    # The README's line on the costs, from the record just written.
    argv = ["--check"] if "--check" in sys.argv[1:] else []
    sys.exit(code or docblocks.main("README.md", build_readme, __doc__, argv=argv,
                                    add_arguments=options))
