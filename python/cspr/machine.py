"""The machine a measurement ran on, for the reports and docs scripts that
print timings: so that a figure always comes with the CPU it was measured on.

>>> from cspr import machine
>>> m = machine.describe()
>>> sorted(m) == ["arch", "cpu", "cpus", "load", "simd"]
True
"""

from __future__ import annotations

import os
import platform
from typing import Any, Dict

from . import _cspr

__all__ = ["cpu_name", "describe", "sentence"]


def cpu_name() -> str:
    """The CPU model from /proc/cpuinfo where there is one, else what
    :func:`platform.processor` says."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def describe() -> Dict[str, Any]:
    """arch (``x86_64``), cpu (model name), cpus (logical CPUs), simd (the
    level cspr's hot paths run at, :func:`cspr.simd`) and load (the 1-minute
    load average, or None where the OS has none)."""
    try:
        load = round(os.getloadavg()[0], 2)
    except (AttributeError, OSError):
        load = None
    return {
        "arch": platform.machine(),
        "cpu": cpu_name(),
        "cpus": os.cpu_count(),
        "simd": _cspr.simd(),
        "load": load,
    }


def sentence(m: Dict[str, Any]) -> str:
    """`m` (from :func:`describe`) as a phrase: "x86_64, 2 logical CPUs
    (Intel(R) Xeon(R) Processor), SIMD level `x86-64-v3`"."""
    return f"{m['arch']}, {m['cpus']} logical CPUs ({m['cpu']}), SIMD level `{m['simd']}`"
