"""Flutter boundary against Mach number: points of core.flutter_case.run_case, run serially, on local Dask worker
processes or on an existing dask.distributed cluster, with every finished point appended to a CSV file at once
(flushed and fsynced), so a crash loses nothing finished and a rerun skips the finished points.

Each point starts from a finished neighbour (core.flutter_case.NeighbourStart: Newton's method from its steady flow,
the first Arnoldi-Ritz model about its tuned shift), which saves the continuation and usually one or two tuning
passes of the shift; the rows agree with cold starts within the shift tuning's tolerance (measured: 2e-8 with 73
states on 129x51, NACA 64A010 alpha 1, 15 points, benchmarks/flutter.py boundary; 3e-5 with 37 states on 65x25). Serially the points run in ascending Mach number; on workers, chains grow from
evenly spaced seeds (two workers: from both ends towards the middle, see _chains). ``neighbours=False`` computes
every point independently from a cold start.

CSV columns: COLUMNS. ``status`` is one of

* ``flutter``         a branch crosses Re = 0 below u_max: reduced_velocity, speed_index, frequency_ratio, omega_bar;
                      rom_error: the largest relative error of the ROM's Qhat against direct solves at 0.8, 1 and
                      1.25 times omega_bar at flutter (core.aeroelastic.rom_accuracy: trust the point only if small);
* ``no-flutter``      none does: ``message`` says 'no flutter below u_bar = X' (X = u_max);
* ``no-convergence``  the steady flow did not converge (message: the solver's) -- reported, never dropped;
* ``error``           anything else that failed in the point (message: the exception); a rerun retries these.

The case columns (CASE_COLUMNS: airfoil, alpha, grid, ...) identify the boundary: a rerun into a file that holds rows
of another case is refused (so two boundaries never mix in one file).

Workers on an external cluster need eigenfoil importable (installed); the airfoil travels as coordinates.
"""
from __future__ import annotations

import asyncio
import csv
import io
import logging
import math
import os
import socket
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .aeroelastic import default_u_hi, rom_error_near_flutter, u_bar_grid
from .airfoil_rom import DEFAULT_STATES
from .conventions import FAR_FIELDS, SHOCK_MODELS, count_range, far_field_name
from .eigenmodes import blas_threads
from .entropy import check_shock_model
from .files import atomic_write, file_lock
from .flutter_case import NEIGHBOUR_MACH, NeighbourStart, check_shift_or_auto, resolve_section, run_case
from .full_potential import check_condition
from .geometry import Airfoil, load_airfoil
from .steady import ConvergenceError
from .typical_section import TypicalSection

__all__ = ["BoundarySpec", "COLUMNS", "CASE_COLUMNS", "compute_point", "read_rows", "run_boundary", "parse_mach",
           "SchedulerError", "dip", "SCHEDULER_TIMEOUT", "flutter_boundary", "connect"]

SCHEDULER_TIMEOUT = 5.0  # seconds to reach an existing scheduler (the whole error must come within 10 s)
MAX_POINTS = 1000
#: Changes to the environment Dask's nannies give the local workers (None removes a variable): see connect().
WORKER_ENVIRON = {"MALLOC_TRIM_THRESHOLD_": None}

CASE_COLUMNS = ("airfoil", "alpha", "grid", "radius", "far_field", "states", "shift", "structure", "u_max",
                "shock_model")
RESULT_COLUMNS = ("mach", "status", "reduced_velocity", "speed_index", "frequency_ratio", "omega_bar", "branch",
                  "structural_branch", "rom_error", "rom_shift", "steady_cl", "max_local_mach", "newton_steps", "steady_seconds",
                  "linearise_seconds", "rom_seconds", "locus_seconds", "total_seconds", "worker", "message")
COLUMNS = RESULT_COLUMNS + CASE_COLUMNS
RETRY_STATUSES = ("error",)
ROM_ERROR_WARN = 0.01  # a flutter point whose ROM is further than this from the direct solves says so in its row


class SchedulerError(RuntimeError):
    """The Dask scheduler could not be reached (or the cluster could not be started)."""


@dataclass(frozen=True)
class BoundarySpec:
    """Everything but the Mach number of one boundary point. airfoil: a core.geometry.Airfoil (pickled to the
    workers as coordinates); grid: (ni, nj); u_max: upper end of the flutter search (None: 4 sqrt(mu))."""

    airfoil: object
    alpha: float
    section: TypicalSection
    grid: tuple = (129, 51)
    radius: float = 10.0
    states: int = DEFAULT_STATES
    shift: complex | str = "auto"  # a complex shift or "auto" (tuned to the flutter point: core.flutter_case)
    u_max: float | None = None
    u_points: int = 200
    max_iter: int | None = None
    far_field: str = FAR_FIELDS[0]  # of the linearised flow (core.conventions)
    shock_model: str = SHOCK_MODELS[0]  # of the steady flow (core.conventions, core.entropy)

    @property
    def u_hi(self) -> float:
        """The upper end of the flutter search: u_max, or 4 sqrt(mu)."""
        return float(self.u_max) if self.u_max is not None else default_u_hi(self.section)

    def key(self) -> dict:
        """The CASE_COLUMNS values as they are written to (and compared in) the CSV."""
        s = self.section
        structure = (f"a={_g(s.a)};x_alpha={_g(s.x_alpha)};r_alpha2={_g(s.r_alpha2)};mu={_g(s.mu)};"
                     f"omega_ratio={_g(s.omega_ratio)}")
        return {"airfoil": self.airfoil.name, "alpha": _g(self.alpha), "grid": f"{self.grid[0]}x{self.grid[1]}",
                "radius": _g(self.radius), "far_field": self.far_field, "states": str(int(self.states)),
                "shift": shift_text(self.shift), "structure": structure,
                "u_max": _g(self.u_hi), "shock_model": self.shock_model}


def shift_text(shift) -> str:
    """A shift as written to the CSV: 'RE,IM', or 'auto'."""
    if isinstance(shift, str):
        return shift
    return f"{_g(complex(shift).real)},{_g(complex(shift).imag)}"


def _g(x) -> str:
    return repr(float(x))


def _fmt(x) -> str:
    if x is None:
        return ""
    if isinstance(x, (bool, np.bool_)):
        return "true" if x else "false"
    if isinstance(x, (float, np.floating)):
        return "" if not math.isfinite(x) else repr(float(x))
    return str(x)


def compute_point(case: BoundarySpec, mach: float, start: NeighbourStart | None = None) -> dict:
    """One boundary point: the CSV row (strings) of run_case at this Mach number. Never raises for a failed point
    (status no-convergence / error); single-threaded BLAS (many small dense products, one sparse LU). ``start``: a
    neighbouring point's NeighbourStart (core.flutter_case), or None for a cold start."""
    return _point(case, mach, start)[0]


def _chained_point(case: BoundarySpec, mach: float, start=None):
    """compute_point with its neighbour's start; returns (row, the NeighbourStart this point hands on or None)."""
    if isinstance(start, tuple):  # the (row, start) result of the neighbouring task
        start = start[1]
    return _point(case, mach, start)


def _point(case: BoundarySpec, mach: float, start: NeighbourStart | None):
    t0 = time.perf_counter()
    row = {c: "" for c in COLUMNS}
    row.update(case.key())
    row["mach"] = _g(mach)
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    opts = {"shock_model": case.shock_model}
    if case.max_iter is not None:
        opts["max_iter"] = int(case.max_iter)
    try:
        with blas_threads(1):
            u = u_bar_grid(case.section, case.u_hi, case.u_points)
            c = run_case(case.airfoil, mach, case.alpha, grid=tuple(case.grid), radius=case.radius,
                         section=case.section, states=case.states, shift=case.shift, u_bar=u,
                         steady_options=opts, far_field=case.far_field, start=start, full_locus=False)
    except ConvergenceError as exc:
        row.update(status="no-convergence", message=" ".join(str(exc).split()),
                   newton_steps=str(len(exc.history)), total_seconds=_fmt(time.perf_counter() - t0))
        return row, None
    except Exception as exc:  # noqa: BLE001 (a point's failure is its row, never the whole boundary's)
        msg = " ".join(f"{type(exc).__name__}: {exc}".split())
        row.update(status="error", message=msg, total_seconds=_fmt(time.perf_counter() - t0))
        return row, None
    t = c.timings
    row.update(steady_cl=_fmt(c.steady.cl), max_local_mach=_fmt(c.steady.max_mach),
               newton_steps=str(c.steady.iterations), steady_seconds=_fmt(t["steady"]),
               linearise_seconds=_fmt(t["linearise"]), rom_seconds=_fmt(t["rom"]), locus_seconds=_fmt(t["locus"]),
               rom_shift=shift_text(c.rom.shift),
               total_seconds=_fmt(time.perf_counter() - t0))
    f = c.flutter
    if f is None:
        row.update(status="no-flutter", message=c.locus.message)
    else:
        with blas_threads(1):
            err = float(np.max(rom_error_near_flutter(c.rom, c.ops, c.section, f.omega_bar)[1]))
        row.update(status="flutter", reduced_velocity=_fmt(f.reduced_velocity), speed_index=_fmt(f.speed_index),
                   frequency_ratio=_fmt(f.frequency_ratio), omega_bar=_fmt(f.omega_bar), branch=str(f.branch),
                   structural_branch=_fmt(f.structural), rom_error=_fmt(err),
                   message=c.locus.message + (f"; ROM error {err:.1%} near the flutter frequency (above "
                                              f"{ROM_ERROR_WARN:.0%}): use more states" if err > ROM_ERROR_WARN
                                              else ""),
                   total_seconds=_fmt(time.perf_counter() - t0))
    return row, NeighbourStart.of(c, start)


# ----------------------------------------------------------------------------------------------------------------------
# The CSV file
# ----------------------------------------------------------------------------------------------------------------------

def _header(text: str) -> list[str]:
    """The column names of a boundary CSV's text (COLUMNS for an empty file)."""
    return next(csv.reader(io.StringIO(text))) if text.strip() else list(COLUMNS)


def _older(text: str) -> bool:
    """Whether the text is a boundary file written before the shock model was a column (its rows: isentropic)."""
    return bool(text.strip()) and _header(text) == list(COLUMNS[:-1])


def read_rows(path) -> list[dict]:
    """Complete rows of a boundary CSV (a partial last line, from a crash during a write, is ignored)."""
    p = Path(path)
    if not p.exists() or p.stat().st_size == 0:
        return []
    text = p.read_text()
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    rows = list(csv.DictReader(io.StringIO(text)))
    if _older(text):
        for r in rows:
            r["shock_model"] = "isentropic"  # the only model before the column existed
    elif _header(text) != list(COLUMNS):
        raise ValueError(f"{p} is not an eigenfoil boundary file (its columns differ)")
    return rows


def _check_existing(path, case: BoundarySpec) -> list[dict]:
    rows = read_rows(path)
    key = case.key()
    for r in rows:
        diff = [c for c in CASE_COLUMNS if r[c] != key[c]]
        if diff:
            raise ValueError(f"{path} holds another boundary ({', '.join(f'{c} = {r[c]}' for c in diff)}); "
                             "write to another file")
    return rows


class _Writer:
    """Appends rows to the CSV as they finish (header first if the file is new), each flushed and fsynced."""

    def __init__(self, path):
        self.path = Path(path)
        text = self.path.read_text() if self.path.exists() else ""
        if text and not text.endswith("\n"):  # drop a partial row left by a crash
            with open(self.path, "r+") as fh:
                fh.truncate(len(text[: text.rfind("\n") + 1].encode()))
            text = text[: text.rfind("\n") + 1]
        if _older(text):  # add the shock model column
            rows = read_rows(self.path)
            buf = io.StringIO()
            w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
            w.writeheader()
            w.writerows(rows)
            atomic_write(self.path, buf.getvalue())
        self.fh = open(self.path, "a", newline="")
        self.w = csv.DictWriter(self.fh, fieldnames=COLUMNS, lineterminator="\n")
        if not text:
            self.w.writeheader()
            self._sync()

    def _sync(self):
        self.fh.flush()
        os.fsync(self.fh.fileno())

    def write(self, row: dict):
        self.w.writerow(row)
        self._sync()

    def close(self):
        self.fh.close()


def _sort_file(path):
    """Rewrite the CSV sorted by Mach number (atomically: a crash leaves the old file)."""
    rows = read_rows(path)
    rows.sort(key=lambda r: float(r["mach"]))
    text = io.StringIO()
    w = csv.DictWriter(text, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    atomic_write(path, text.getvalue())


# ----------------------------------------------------------------------------------------------------------------------
# Running the points
# ----------------------------------------------------------------------------------------------------------------------

def parse_mach(spec: str) -> np.ndarray:
    """Mach numbers from ``start:stop:count`` (inclusive, as numpy.linspace: 0.5:0.85:15 is 0.5, 0.525, ..., 0.85;
    core.conventions.count_range, the reading of --omega too) or a comma list; ValueError for anything else (a
    third field that is not an integer >= 2, e.g. the step 0.025, included), or values outside 0 < M < 1."""
    malformed = f"expected start:stop:count (e.g. 0.5:0.85:15) or a comma list of Mach numbers, got {spec!r}"
    parts = spec.split(":")
    if len(parts) == 3:
        start, stop, count = count_range(spec, MAX_POINTS, "Mach numbers")
        vals = np.round(np.linspace(start, stop, count), 12)
    elif len(parts) == 1:
        try:
            vals = np.array([float(v) for v in spec.split(",")])
        except ValueError:
            raise ValueError(malformed) from None
    else:
        raise ValueError(malformed)
    if vals.size == 0 or vals.size > MAX_POINTS:
        raise ValueError(f"give 1 to {MAX_POINTS} Mach numbers")
    if not np.all(np.isfinite(vals)) or np.any(vals <= 0) or np.any(vals >= 1):
        raise ValueError(f"Mach numbers must lie in 0 < M < 1, got {spec!r}")
    if len(np.unique(vals)) != vals.size:
        raise ValueError(f"repeated Mach numbers in {spec!r}")
    return vals


def _probe(address: str, timeout: float = SCHEDULER_TIMEOUT) -> None:
    """Ask the process at ``address`` who it is (one RPC in a private event loop, bounded by ``timeout``);
    SchedulerError unless a Dask scheduler answers. A failed Client would instead leave an object whose clean-up
    blocks the exit for another 16 s."""
    from distributed.core import rpc

    async def ask():
        r = rpc(address, timeout=timeout)
        try:
            return await r.identity()
        finally:
            await r.close_rpc()

    try:
        from distributed.comm import parse_address
        from distributed.comm.addressing import parse_host_port

        scheme, loc = parse_address(address)
    except Exception as exc:  # noqa: BLE001
        raise SchedulerError(f"invalid scheduler address {address!r}: {' '.join(str(exc).split())}") from None
    if scheme == "tcp":  # a refused or unroutable TCP address fails here at once, not after the RPC's retries
        try:
            host, port = parse_host_port(loc)
            socket.create_connection((host, port), timeout=timeout).close()
        except Exception as exc:  # noqa: BLE001
            raise SchedulerError(f"cannot reach the Dask scheduler at {address!r}: "
                                 f"{' '.join(str(exc).split()) or type(exc).__name__}") from None
    try:
        info = asyncio.run(asyncio.wait_for(ask(), timeout))
    except (asyncio.TimeoutError, TimeoutError):
        raise SchedulerError(f"cannot reach the Dask scheduler at {address!r}: no answer within {timeout:g} s") \
            from None
    except OSError as exc:
        raise SchedulerError(f"cannot reach the Dask scheduler at {address!r}: "
                             f"{' '.join(str(exc).split())[:200]}") from None
    except Exception as exc:  # noqa: BLE001 (something answered, but not in the Dask protocol)
        raise SchedulerError(f"{address!r} does not answer as a Dask scheduler (handshake failed: "
                             f"{type(exc).__name__})") from None
    if not isinstance(info, dict) or info.get("type") != "Scheduler":
        raise SchedulerError(f"{address!r} answered but is not a Dask scheduler")


def connect(scheduler: str | None, workers: int, n_tasks: int):
    """A dask.distributed Client: to the scheduler at ``scheduler`` (SchedulerError within SCHEDULER_TIMEOUT if it
    cannot be reached), else to a new LocalCluster of ``workers`` single-threaded worker processes. Returns
    (client, cluster or None)."""
    try:
        from distributed import Client, LocalCluster
    except ImportError as exc:
        raise SchedulerError(f"dask.distributed is not installed ({exc}); install 'dask[distributed]' or use "
                             "--workers 0 (serial)") from None

    if scheduler:
        _probe(scheduler)  # SchedulerError within SCHEDULER_TIMEOUT, before any Client exists
        try:
            client = Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT}s", set_as_default=False)
        except Exception as exc:  # noqa: BLE001
            raise SchedulerError(f"cannot connect to the Dask scheduler at {scheduler!r}: "
                                 f"{' '.join(str(exc).split()) or type(exc).__name__}") from None
        return client, None
    import dask

    n = max(1, min(int(workers), n_tasks))
    try:
        # Dask's nannies set MALLOC_TRIM_THRESHOLD_=65536 in their workers, which returns every freed block of more
        # than 64 KiB to the system at once: the numpy temporaries of the linearisation and the Arnoldi build are
        # then page-faulted in afresh each time, and a boundary point took 2-3 times as long as in this process
        # (measured, 2026-12-17). glibc's own adaptive thresholds are kept instead.
        with dask.config.set({f"distributed.nanny.pre-spawn-environ.{k}": v for k, v in WORKER_ENVIRON.items()}):
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                   silence_logs=logging.ERROR)
        client = Client(cluster, set_as_default=False)
    except Exception as exc:  # noqa: BLE001
        raise SchedulerError(f"cannot start local Dask workers: {' '.join(str(exc).split())}") from None
    return client, cluster


def run_boundary(case: BoundarySpec, machs, path, scheduler: str | None = None, workers: int | None = None,
                 progress=None, neighbours: bool = True, on_wait=None) -> list[dict]:
    """Compute the flutter boundary at the Mach numbers ``machs`` into the CSV ``path``.

    Finished points already in the file (status other than 'error') are skipped; the others are computed serially
    in this process (workers = 0), on a LocalCluster of ``workers`` processes (default: min(2, cpu count)), or on
    the scheduler at ``scheduler``; each row is appended as its point finishes. progress(done, total, row) after each
    point (row None for the skipped ones at the start). At the end the file is rewritten sorted by Mach number.
    ``neighbours``: each point starts from a finished neighbour (its steady flow and tuned shift,
    core.flutter_case.NeighbourStart; the chains of _chains on workers); False computes every point from a cold
    start, independently (the rows agree to about 1e-5 relative: the tolerance of the shift tuning).
    Returns all rows of the boundary (sorted). ValueError for a file of another boundary; SchedulerError when the
    cluster cannot be reached. The file is locked for the whole run (core.files.file_lock, the sidecar NAME.lock):
    a second run on the same file waits for the first (``on_wait()`` is called when it starts waiting), then reads
    its rows and computes only what is still missing, so every point is in the file once."""
    if path is None:
        return _run_boundary(case, machs, path, scheduler, workers, progress, neighbours)
    with file_lock(path, on_wait):
        return _run_boundary(case, machs, path, scheduler, workers, progress, neighbours)


def _run_boundary(case: BoundarySpec, machs, path, scheduler, workers, progress, neighbours) -> list[dict]:
    """run_boundary, the file (if any) locked by the caller."""
    machs = [float(m) for m in machs]
    existing = _check_existing(path, case) if path is not None else []
    done = {round(float(r["mach"]), 12): r for r in existing if r["status"] not in RETRY_STATUSES}
    todo = [m for m in machs if round(m, 12) not in done]
    total = len(machs)
    count = total - len(todo)
    if progress is not None:
        progress(count, total, None)
    if todo:
        got = []
        if workers is None:
            workers = min(2, os.cpu_count() or 1)
        client = cluster = None
        if workers > 0 or scheduler:
            client, cluster = connect(scheduler, workers, len(todo))
        writer = _Writer(path) if path is not None else None
        try:
            todo.sort()
            if not neighbours:
                if client is None:
                    results = (compute_point(case, m) for m in todo)
                else:
                    from distributed import as_completed

                    futures = [client.submit(compute_point, case, m, pure=False, key=f"eigenfoil-boundary-{m!r}-{k}-"
                                             f"{os.getpid()}-{time.time_ns()}") for k, m in enumerate(todo)]
                    results = (f.result() for f in as_completed(futures, loop=client.loop))
            elif client is None:
                results = _serial(case, todo)
            else:
                slots = max(1, sum(client.nthreads().values())) if scheduler else max(1, min(int(workers), len(todo)))
                results = _chains(client, case, todo, slots)
            for row in results:
                got.append(row)
                if writer is not None:
                    writer.write(row)
                count += 1
                if progress is not None:
                    progress(count, total, row)
        finally:
            if writer is not None:
                writer.close()
            if client is not None:
                client.close()
            if cluster is not None:
                cluster.close()
    if path is None:
        return sorted(got if todo else [], key=lambda r: float(r["mach"]))
    if Path(path).exists():
        _sort_file(path)
    want = {round(m, 12) for m in machs}
    return [r for r in read_rows(path) if round(float(r["mach"]), 12) in want]


def _serial(case: BoundarySpec, machs):
    """The points in ascending order, each starting from the one before (core.flutter_case.NeighbourStart)."""
    start = None
    for m in machs:
        row, start = _point(case, m, start)
        yield row


def _chains(client, case: BoundarySpec, machs, slots: int):
    """The points (ascending Mach numbers) on ``slots`` Dask workers, each point starting from a neighbour that has
    finished: the slots start at evenly spaced points (two slots: the lowest and the highest Mach number) and grow
    their chains towards each other, so the work balances itself and every point but the first of each chain has
    a neighbour's start. Yields the rows as the points finish."""
    from distributed import as_completed

    n = len(machs)
    claimed, finished = [False] * n, {}
    tag = f"{os.getpid()}-{time.time_ns()}"

    def submit(j, hint, direction):
        claimed[j] = True
        fut = client.submit(_chained_point, case, machs[j], hint, pure=False,
                            key=f"eigenfoil-boundary-{machs[j]!r}-{j}-{tag}")
        info[fut.key] = (j, direction)
        return fut

    def next_point(i, d):
        """The next point of the chain that finished point i going in direction d: (j, neighbour index, d)."""
        for j, dj in ((i + d, d), (i - d, -d)):
            if 0 <= j < n and not claimed[j]:
                return j, i, dj
        free = [j for j in range(n) if not claimed[j]]
        for j in free:  # a new chain beside a finished point
            for nb in (j - 1, j + 1):
                if nb in finished and abs(machs[nb] - machs[j]) <= NEIGHBOUR_MACH:
                    return j, nb, (1 if nb < j else -1)
        return (free[0], None, 1) if free else None

    info: dict = {}
    seeds = sorted({round(x) for x in np.linspace(0, n - 1, min(slots, n))})
    futures = [submit(j, None, -1 if (j == n - 1 and n > 1) else 1) for j in seeds]
    pending = as_completed(futures, loop=client.loop)
    for fut in pending:
        i, d = info.pop(fut.key)
        row, _ = fut.result()
        finished[i] = fut
        nxt = next_point(i, d)
        if nxt is not None:
            j, nb, dj = nxt
            pending.add(submit(j, finished[nb] if nb is not None else None, dj))
        yield row


def dip(rows) -> tuple[float, float] | None:
    """(Mach, speed index) of the lowest flutter speed index among the rows (the bottom of the transonic dip)."""
    pts = [(float(r["speed_index"]), float(r["mach"])) for r in rows if r["status"] == "flutter"]
    if not pts:
        return None
    s, m = min(pts)
    return m, s


def flutter_boundary(airfoil, alpha: float, machs, section="isogai-a", grid=(129, 51), radius: float = 10.0,
                     states: int = DEFAULT_STATES, shift="auto", u_max: float | None = None, path=None,
                     scheduler: str | None = None, workers: int | None = None, progress=None,
                     max_iter: int | None = None, far_field: str = FAR_FIELDS[0], neighbours: bool = True,
                     shock_model: str = SHOCK_MODELS[0]) -> list[dict]:
    """Convenience wrapper of run_boundary: airfoil a name, file or Airfoil; section a preset name or TypicalSection;
    machs an array or a 'start:stop:count' string (parse_mach); path None keeps the rows in memory only (no CSV)."""
    sec = resolve_section(section)
    m = parse_mach(machs) if isinstance(machs, str) else np.asarray(machs, float).ravel()
    check_condition(m, alpha)
    foil = airfoil if isinstance(airfoil, Airfoil) else load_airfoil(str(airfoil))
    case = BoundarySpec(foil, float(alpha), sec, tuple(int(v) for v in grid), float(radius), int(states),
                        check_shift_or_auto(shift), u_max, max_iter=max_iter, far_field=far_field_name(far_field),
                        shock_model=check_shock_model(shock_model))
    return run_boundary(case, m, path, scheduler=scheduler, workers=workers, progress=progress,
                        neighbours=neighbours)
