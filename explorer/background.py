"""Background work of the explorer: one worker thread where the latest submission of each kind wins, so that a
slow computation (a new case, an eigenmode spectrum) never blocks the page and an outdated one is never started."""
from __future__ import annotations

import logging
import threading
from typing import Callable

log = logging.getLogger("eigenfoil.explorer")

__all__ = ["PRIORITY", "LatestWins"]


PRIORITY = ("case", "model", "locus", "direct", "prefetch")  # order in which pending kinds of background jobs are taken


class LatestWins:
    """One worker thread. submit(kind, fn) replaces any pending job of that kind; pending kinds are taken in the
    order of PRIORITY. Exceptions are logged, never raised."""

    def __init__(self, name: str = "explorer-worker"):
        self._cv = threading.Condition()
        self._pending: dict[str, Callable[[], None]] = {}
        self._busy = False
        self._stopped = False
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def submit(self, kind: str, fn: Callable[[], None]) -> None:
        """Queue fn as the pending job of this kind, replacing any pending one (a running job is not stopped)."""
        with self._cv:
            self._pending[kind] = fn
            self._cv.notify_all()

    def _run(self):
        while True:
            with self._cv:
                while not self._pending and not self._stopped:
                    self._cv.wait()
                if self._stopped:
                    return
                kind = min(self._pending, key=lambda k: PRIORITY.index(k) if k in PRIORITY else len(PRIORITY))
                fn = self._pending.pop(kind)
                self._busy = True
            try:
                fn()
            except Exception:
                log.exception("background %s job failed", kind)
            finally:
                with self._cv:
                    self._busy = False
                    self._cv.notify_all()

    def busy(self) -> bool:
        """Whether a job is running or pending."""
        with self._cv:
            return self._busy or bool(self._pending)

    def wait_idle(self, timeout: float | None = None) -> bool:
        """Wait until no job is running or pending (at most timeout seconds); whether that happened."""
        with self._cv:
            return self._cv.wait_for(lambda: not self._pending and not self._busy, timeout)

    def stop(self):
        """Drop the pending jobs and end the worker thread (waits up to 5 s for a running job)."""
        with self._cv:
            self._stopped = True
            self._pending.clear()
            self._cv.notify_all()
        self._thread.join(timeout=5)

