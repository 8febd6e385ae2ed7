"""The number of OpenBLAS threads of numpy and scipy, limited for a block of code (no-op without OpenBLAS)."""
from __future__ import annotations

import ctypes
from contextlib import contextmanager

__all__ = ["blas_threads"]


_BLAS_HANDLES = None


def _openblas_handles():
    """(get, set) pairs of the OpenBLAS copies loaded in this process (numpy's and scipy's wheels bundle one each)."""
    global _BLAS_HANDLES
    if _BLAS_HANDLES is not None:
        return _BLAS_HANDLES
    handles, seen = [], set()
    try:
        paths = {line.split()[-1] for line in open("/proc/self/maps") if "openblas" in line.lower()}
    except OSError:  # not Linux: nothing to do
        paths = set()
    for path in sorted(paths):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for get, set_ in (("scipy_openblas_get_num_threads64_", "scipy_openblas_set_num_threads64_"),
                          ("scipy_openblas_get_num_threads", "scipy_openblas_set_num_threads"),
                          ("openblas_get_num_threads64_", "openblas_set_num_threads64_"),
                          ("openblas_get_num_threads", "openblas_set_num_threads")):
            g, s_ = getattr(lib, get, None), getattr(lib, set_, None)
            if g is not None and s_ is not None and (path, get) not in seen:
                seen.add((path, get))
                g.restype = ctypes.c_int
                s_.argtypes = [ctypes.c_int]
                handles.append((g, s_))
                break
    _BLAS_HANDLES = handles
    return handles


@contextmanager
def blas_threads(n: int = 1):
    """Temporarily limit the OpenBLAS threads of numpy and scipy (no-op where OpenBLAS is not found).

    Why: ARPACK and the Gram-Schmidt steps make many small, memory-bound BLAS calls. On the shared 2-core machines
    of this project, with other processes busy, threaded OpenBLAS made them 10-100 times slower (eigs on n = 416:
    0.13 s single-threaded, 4-16 s threaded, measured 2026-12-13). Setting OPENBLAS_NUM_THREADS=1 before numpy is
    imported has the same effect process-wide. This changes process-global state: do not use it while other threads
    rely on BLAS threading.
    """
    handles = _openblas_handles()
    old = [g() for g, _ in handles]
    for _, s_ in handles:
        s_(int(n))
    try:
        yield
    finally:
        for (_, s_), o in zip(handles, old):
            s_(int(o))


