"""Writing files so that a crash or an error never leaves one half-written: the one atomic write of the project, and
the one lock of a file that several processes may write (a boundary CSV)."""
from __future__ import annotations

import fcntl
import os
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_write", "file_lock", "lock_path"]


def atomic_write(path, data: bytes | str) -> Path:
    """Write ``data`` (bytes, or text as UTF-8) to ``path`` through a temporary file in the same folder, flushed,
    fsynced and renamed over it: readers see the old file or the new one, never a part. Returns the path."""
    path = Path(path)
    tmp = path.with_name(path.name + ".part")
    payload = data.encode() if isinstance(data, str) else data
    try:
        with open(tmp, "wb") as fh:
            fh.write(payload)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def lock_path(path) -> Path:
    """The sidecar lock file of ``path``: ``NAME.lock`` beside it."""
    path = Path(path)
    return path.with_name(path.name + ".lock")


@contextmanager
def file_lock(path, on_wait=None):
    """Hold an exclusive lock on ``path`` (fcntl.flock on its sidecar lock_path(path)) for the body: a second process
    asking for the same file waits until the first leaves (``on_wait()`` is called once, before it waits). The
    sidecar is removed on release; a lock taken on a sidecar that was removed meanwhile is taken again on the new
    one, so two holders never overlap. A process that dies releases its lock (the kernel drops it); a sidecar left
    by a killed process is harmless and is reused."""
    lock = lock_path(path)
    warned = False
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                if on_wait is not None and not warned:
                    on_wait()
                    warned = True
                fcntl.flock(fd, fcntl.LOCK_EX)
            try:
                same = os.stat(lock).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
        except BaseException:
            os.close(fd)
            raise
        if same:
            break
        os.close(fd)  # the holder before removed this sidecar: lock the one now under the name
    try:
        yield lock
    finally:
        try:
            os.unlink(lock)
        except FileNotFoundError:
            pass
        os.close(fd)  # (closing releases the lock, after the unlink: a waiter on the old file then retries)
