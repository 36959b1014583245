"""One headless Chromium driven over the DevTools protocol (the
``--remote-debugging-pipe`` of Chromium: JSON messages ended by a NUL on
file descriptors 3 and 4), so that a page is loaded once and its DOM and
several screenshots are taken from that one load. Loading the replay page
(plotly.js and the WebGL scene in software) is most of the cost of a
browser test.

Only the commands the tests need: open a URL, run a script, wait for the
page to be idle (virtual time, as ``--virtual-time-budget`` does) and take
a PNG screenshot.
"""

from __future__ import annotations

import base64
import json
import os
import select
import subprocess
import tempfile
import time
from typing import Any, Dict, List, Optional


class BrowserError(RuntimeError):
    """Chromium exited, answered with an error or did not answer in time."""


class Page:
    """A page of a headless Chromium started with `argv` (the browser and
    its flags; ``--remote-debugging-pipe`` is added), `width` x `height`
    pixels."""

    def __init__(self, argv: List[str], width: int = 1400, height: int = 800, timeout: float = 240):
        self.timeout = timeout
        to_child, self._write = os.pipe()
        self._read, from_child = os.pipe()

        def fds():  # the protocol's descriptors in the child: 3 in, 4 out
            a, b = os.dup(to_child), os.dup(from_child)  # neither is 3 or 4 now
            os.dup2(a, 3)
            os.dup2(b, 4)

        # A file, not a pipe: Chromium's log could fill a pipe and stall it.
        self._stderr = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(
            [*argv, "--remote-debugging-pipe", "about:blank"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=self._stderr,
            pass_fds=(3, 4),
            preexec_fn=fds,
        )
        os.close(to_child)
        os.close(from_child)
        self._buffer = b""
        self._id = 0
        self._events: List[Dict[str, Any]] = []
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        self.session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})[
            "sessionId"
        ]
        self.call("Page.enable", session=True)
        self.call(
            "Emulation.setDeviceMetricsOverride",
            {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
            session=True,
        )

    # ---- the protocol

    def _message(self, deadline: float) -> Dict[str, Any]:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                raise BrowserError(f"no answer within {self.timeout} s")
            ready, _, _ = select.select([self._read], [], [], left)
            if ready:
                chunk = os.read(self._read, 1 << 20)
                if not chunk:
                    raise BrowserError(f"Chromium exited: {self.stderr_tail()}")
                self._buffer += chunk
        line, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(line)

    def call(self, method: str, params: Optional[dict] = None, session: bool = False) -> dict:
        """Sends `method` and returns its result (an error raises)."""
        self._id += 1
        msg: Dict[str, Any] = {"id": self._id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = self.session
        os.write(self._write, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + self.timeout
        while True:
            reply = self._message(deadline)
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise BrowserError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self._events.append(reply)

    def wait_event(self, method: str) -> dict:
        """Waits for the event `method` of the page (one seen already counts)."""
        deadline = time.monotonic() + self.timeout
        while True:
            for k, e in enumerate(self._events):
                if e.get("method") == method:
                    del self._events[k]
                    return e.get("params", {})
            self._events.append(self._message(deadline))

    # ---- what the tests use

    def settle(self, budget_ms: float = 10000) -> None:
        """Lets the page run until it is idle or `budget_ms` of virtual time
        have passed (what ``--virtual-time-budget`` does at load)."""
        self._events = [e for e in self._events if e.get("method") != "Emulation.virtualTimeBudgetExpired"]
        self.call(
            "Emulation.setVirtualTimePolicy",
            {"policy": "pauseIfNetworkFetchesPending", "budget": budget_ms},
            session=True,
        )
        self.wait_event("Emulation.virtualTimeBudgetExpired")

    def open(self, url: str, budget_ms: float = 10000) -> None:
        """Loads `url` and lets it settle."""
        self._events.clear()
        self.call("Page.navigate", {"url": url}, session=True)
        self.wait_event("Page.loadEventFired")
        self.settle(budget_ms)

    def run(self, script: str) -> Any:
        """The value of the JavaScript expression `script`."""
        result = self.call(
            "Runtime.evaluate", {"expression": script, "returnByValue": True}, session=True
        )
        if "exceptionDetails" in result:
            raise BrowserError(f"{script}: {result['exceptionDetails']}")
        return result["result"].get("value")

    def dom(self) -> str:
        """The page's HTML as it is now (what ``--dump-dom`` prints)."""
        return self.run("document.documentElement.outerHTML")

    def screenshot(self, path: str) -> None:
        """A PNG of the viewport, written to `path`."""
        data = self.call("Page.captureScreenshot", {"format": "png"}, session=True)["data"]
        with open(path, "wb") as f:
            f.write(base64.b64decode(data))

    def stderr_tail(self) -> str:
        """The end of Chromium's log."""
        self._stderr.seek(0)
        return self._stderr.read().decode(errors="replace")[-2000:]

    def close(self) -> None:
        try:
            self.call("Browser.close")
        except (BrowserError, OSError):
            pass
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        for fd in (self._read, self._write):
            try:
                os.close(fd)
            except OSError:
                pass
        self._stderr.close()
