"""Writing files so that a crash or an error never leaves one half-written: the one atomic write of the project."""
from __future__ import annotations

import os
from pathlib import Path

__all__ = ["atomic_write"]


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
