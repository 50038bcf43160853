"""A progress display on stderr for work that takes over a second.

Silent when stderr is not a terminal or with ``quiet=True``. Shows the current
stage and the elapsed time, redrawn on one line.
"""
from __future__ import annotations

import sys
import threading
import time

__all__ = ["Progress"]


class Progress:
    """Context manager: ``with Progress() as p: p.stage("deriving"); ...``."""

    def __init__(self, *, quiet: bool = False, stream=None, delay: float = 1.0):
        self.stream = stream or sys.stderr
        self.enabled = not quiet and getattr(self.stream, "isatty", lambda: False)()
        self.delay = delay
        self._stage = ""
        self._start = time.monotonic()
        self._stop = threading.Event()
        self._thread = None
        self._shown = False

    def stage(self, name: str, fraction: float | None = None) -> None:
        self._stage = name if fraction is None else f"{name} {100 * fraction:3.0f}%"

    def __enter__(self):
        if self.enabled:
            self._thread = threading.Thread(target=self._loop, daemon=True)
            self._thread.start()
        return self

    def _loop(self):
        while not self._stop.wait(0.2):
            elapsed = time.monotonic() - self._start
            if elapsed >= self.delay:
                self._shown = True
                self.stream.write(f"\rkrondyn: {self._stage} … {elapsed:5.1f} s\033[K")
                self.stream.flush()

    def __exit__(self, *exc):
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        if self._shown:
            elapsed = time.monotonic() - self._start
            self.stream.write(f"\rkrondyn: done in {elapsed:.1f} s\033[K\n")
            self.stream.flush()
        return False
