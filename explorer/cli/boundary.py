"""``eigenfoil boundary``: the flutter boundary against Mach number, the points in parallel.

    eigenfoil boundary --airfoil A --alpha DEG --mach SPEC -o FILE.csv [--scheduler ADDRESS] [--workers N] ...

The flutter point (``eigenfoil flutter --method rom``) at each Mach number (SPEC ``start:stop:count``, e.g.
0.5:0.85:15 for 0.5, 0.525, ..., 0.85, or a comma list), the points in parallel on N local worker processes (default 2; 0 = serially in
this process) or on an existing Dask cluster (--scheduler, or the EIGENFOIL_SCHEDULER environment variable). Each
CSV row is written as its point finishes; a rerun skips the finished points; a point whose steady flow does not
converge says so in its row (core/flutter_boundary.py). A progress bar on a terminal; a summary (and where the
transonic dip bottoms out) on stdout. Exit codes: 0 ok (rows may report no flutter or no convergence), 2 bad input
or an unreachable scheduler (one line on stderr, within 10 s; nothing written).
"""
from __future__ import annotations

import argparse
import os
import time
from typing import TextIO

from .common import (
    MAX_RADIUS,
    PROG,
    InputError,
    add_far_field_argument,
    add_plot_argument,
    add_rom_arguments,
    add_shock_model_argument,
    add_structure_arguments,
    airfoil,
    emit,
    finite,
    isatty,
    one_line,
    plain,
    plot_path,
    rom_options,
    typical_section,
    write_plot_file,
)
from .guards import MAX_RESUME_BYTES, check_output_file, states_for_grid

SCHEDULER_ENV = "EIGENFOIL_SCHEDULER"

NAME = "boundary"
HELP = "flutter boundary against Mach number, points in parallel (local processes or a Dask cluster)"
DESCRIPTION = """Compute the flutter point (the Arnoldi-Ritz root locus, the default method of 'eigenfoil flutter')
at each Mach number, in parallel on local worker processes or on an existing Dask distributed cluster (--scheduler or EIGENFOIL_SCHEDULER), appending
each CSV row as its point finishes; a rerun skips the finished points."""
EPILOG = """Exit codes: 0 ok (rows may report no flutter or no convergence), 2 bad input or unreachable scheduler."""


def add_parser(sub) -> None:
    """Register ``boundary`` on the subparsers ``sub``."""
    bd = sub.add_parser(NAME, help=HELP, description=DESCRIPTION, epilog=EPILOG)
    bd.add_argument("--airfoil", required=True, metavar="NAME|FILE",
                    help="naca0012 (any NACA 4-digit code), naca64a010, naca64a010-tr903, mbba3, or a coordinate file")
    bd.add_argument("--alpha", required=True, type=float, metavar="DEG", help="angle of attack, degrees")
    bd.add_argument("--mach", required=True, metavar="SPEC",
                    help="Mach numbers: start:stop:count (inclusive, the count an integer >= 2: 0.5:0.85:15 is 0.5, "
                    "0.525, ..., 0.85) or a comma list")
    bd.add_argument("-o", "--output", required=True, metavar="FILE.csv", help="the CSV file (appended; rerun resumes)")
    bd.add_argument("--grid", default="129x51", metavar="NIxNJ", help="O-grid (default 129x51)")
    bd.add_argument("--radius", type=float, default=10.0, metavar="R", help="outer radius in chords (default 10)")
    bd.add_argument("--max-iter", type=int, default=None, metavar="N", help="Newton steps per continuation stage")
    add_shock_model_argument(bd)
    add_far_field_argument(bd)
    add_structure_arguments(bd)
    add_rom_arguments(bd)
    bd.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help=f"an existing Dask scheduler, e.g. tcp://10.0.0.5:8786 (default: ${SCHEDULER_ENV}, else "
                    "local worker processes)")
    bd.add_argument("--workers", type=int, default=None, metavar="N",
                    help="local worker processes (default min(2, CPUs)); 0 runs the points serially in this process")
    add_plot_argument(bd, "the boundary: flutter speed index and frequency ratio against Mach number")
    bd.add_argument("--json", action="store_true", help="print the rows as one JSON object on stdout")
    bd.set_defaults(func=cmd_boundary)


def cmd_boundary(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    """Run ``eigenfoil boundary``; returns the exit code."""
    from eigenfoil.core.flutter_boundary import BoundarySpec, SchedulerError, dip, parse_mach, run_boundary
    from eigenfoil.core.full_potential import check_condition
    from eigenfoil.core.geometry import AirfoilError
    from eigenfoil.core.grid import GridError, make_ogrid, parse_grid

    section = typical_section(args)
    states, shift, u_max = rom_options(args, section)
    alpha = finite("--alpha", args.alpha)
    try:
        machs = parse_mach(args.mach)
        check_condition(machs, alpha)
    except ValueError as exc:
        raise InputError(f"argument --mach: {one_line(exc)}") from None
    if args.workers is not None and not 0 <= args.workers <= 256:
        raise InputError(f"argument --workers: must be between 0 and 256, got {args.workers}")
    if args.max_iter is not None and args.max_iter < 1:
        raise InputError(f"argument --max-iter: must be a positive integer, got {args.max_iter}")
    radius = finite("--radius", args.radius)
    if radius > MAX_RADIUS:
        raise InputError(f"argument --radius: at most {MAX_RADIUS:g} chords, got {radius:g}")

    try:
        ni, nj = parse_grid(args.grid)
        foil = airfoil(args.airfoil)
        make_ogrid(foil, ni, nj, radius)  # grid checks before any work is sent out
    except (AirfoilError, GridError, ValueError) as exc:
        raise InputError(one_line(exc)) from None
    states_for_grid(states, ni, nj)
    out = check_output_file(args.output, "-o", max_existing=MAX_RESUME_BYTES)  # a read-only folder: refused now
    plot = plot_path(args)
    scheduler = args.scheduler or os.environ.get(SCHEDULER_ENV) or None
    case = BoundarySpec(foil, alpha, section, (ni, nj), radius, states, shift, u_max, max_iter=args.max_iter,
                        far_field=args.far_field, shock_model=args.shock_model)
    bar = _Bar(stderr) if isatty(stderr) else None

    def progress(done, total, row):
        if row is not None:
            line = _row_line(row)
            if bar:
                bar.clear()
            stderr.write(line + "\n")
            stderr.flush()
        if bar:
            bar.show(done, total)

    def waiting():
        stderr.write(f"{PROG}: note: another run is writing {out}: waiting for it to finish (then only the points "
                     "still missing are computed)\n")
        stderr.flush()

    try:
        rows = run_boundary(case, machs, out, scheduler=scheduler, workers=args.workers, progress=progress,
                            on_wait=waiting)
    except SchedulerError as exc:
        raise InputError(one_line(exc)) from None
    except ValueError as exc:
        raise InputError(f"argument -o: {one_line(exc)}") from None
    except OSError as exc:  # the folder or the file became unwritable during the run
        raise InputError(f"argument -o: cannot write {out}: {exc.strerror or one_line(exc)}") from None
    finally:
        if bar:
            bar.clear()
    d = dip(rows)
    if plot is not None:
        from eigenfoil.explorer.plot_files import boundary_plot

        ni, nj = case.grid
        write_plot_file(plot, boundary_plot(plain(rows), f"Flutter boundary: {foil.name}, alpha = {alpha:g} deg, "
                                            f"{ni}x{nj}, far field {case.far_field}, structure {args.structure}, "
                                            f"mu = {section.mu:g}"))
    return emit(args, stdout, {"file": str(out), "rows": rows,
                               "dip": None if d is None else {"mach": d[0], "speed_index": d[1]}},
                lambda r: format_boundary(rows, d, out))


def _row_line(r) -> str:
    """One finished point, as printed on stderr while the boundary runs."""
    m = float(r["mach"])
    if r["status"] == "flutter":
        what = (f"flutter speed index {float(r['speed_index']):.4f} (u_bar {float(r['reduced_velocity']):.4f}, "
                f"omega/omega_alpha {float(r['frequency_ratio']):.4f})")
    else:
        what = f"{r['status']}: {r['message'][:120]}"
    if r["status"] == "flutter" and r.get("rom_error") and float(r["rom_error"]) > 0.01:
        what += f"; ROM error {float(r['rom_error']):.1%} near the flutter frequency: use more --states"
    secs = f" [{float(r['total_seconds']):.1f} s]" if r.get("total_seconds") else ""
    return f"M = {m:.4f}  {what}{secs}"


def format_boundary(rows, d, out) -> str:
    """The table of a finished boundary, its dip and the file written."""
    lines = [f"{'M':>7} {'status':<15} {'u_bar':>9} {'speed idx':>9} {'w/w_a':>7} {'omega_bar':>9}"]
    for r in rows:
        if r["status"] == "flutter":
            lines.append(f"{float(r['mach']):7.4f} {r['status']:<15} {float(r['reduced_velocity']):9.4f} "
                         f"{float(r['speed_index']):9.4f} {float(r['frequency_ratio']):7.4f} "
                         f"{float(r['omega_bar']):9.4f}")
        else:
            lines.append(f"{float(r['mach']):7.4f} {r['status']:<15} {r['message'][:60]}")
    if d is not None:
        lines.append(f"lowest flutter speed index {d[1]:.4f} at M = {d[0]:g} (bottom of the sampled dip)")
    lines.append(f"written: {out}")
    return "\n".join(lines)


class _Bar:
    """A progress bar of the points on a terminal."""

    WIDTH = 30

    def __init__(self, stream):
        self.stream = stream
        self.t0 = time.perf_counter()
        self.shown = False

    def show(self, done, total):
        n = round(self.WIDTH * done / max(total, 1))
        el = time.perf_counter() - self.t0
        self.stream.write(f"\r[{'#' * n}{'.' * (self.WIDTH - n)}] {done}/{total} points, {el:.0f} s\033[K")
        self.stream.flush()
        self.shown = True

    def clear(self):
        if self.shown:
            self.stream.write("\r\033[K")
            self.stream.flush()
            self.shown = False

