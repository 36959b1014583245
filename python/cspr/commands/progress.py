"""A progress line for long runs on a terminal."""

from __future__ import annotations

import time
from typing import Optional, TextIO

#: A run shows its progress line once it has taken this long, s.
PROGRESS_AFTER = 0.5


class Progress:
    """A progress line on a terminal's stderr, shown once the run has taken
    `after` s (default :data:`PROGRESS_AFTER`)."""

    def __init__(self, stream: TextIO, label: str, after: Optional[float] = None):
        self.stream, self.label = stream, label
        self.after = PROGRESS_AFTER if after is None else after
        self.start = time.monotonic()
        self.shown = False
        self.enabled = bool(getattr(stream, "isatty", lambda: False)())

    def __call__(self, fraction: float) -> None:
        if not self.enabled or time.monotonic() - self.start < self.after:
            return
        self.shown = True
        self.stream.write(f"\r{self.label} {100.0 * fraction:5.1f} %")
        self.stream.flush()

    def done(self) -> None:
        if self.shown:
            self.stream.write("\r" + " " * (len(self.label) + 8) + "\r")
            self.stream.flush()
