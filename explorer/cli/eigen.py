"""``eigenfoil eigen``: the eigenvalues of the linearised unsteady flow in a region of the complex plane.

    eigenfoil eigen --airfoil A --mach M --alpha DEG [--shift RE,IM] (--circle CX,CY,R | --box X0,X1,Y0,Y1 |
        --count N) [--grid 129x51] [--radius 10] [--max-iter N] [--json]

The eigenvalues lambda of the pencil A0 + lambda A1 - lambda^2 A2 of equation (7) (lambda = j omega_bar a chord-based
complex frequency; a mode behaves like exp(lambda t), stable for Re lambda < 0) inside the region, by shift-invert
Krylov about the shift (default: the region's centre, 0 for --count), with right and left eigenvectors and their
residuals (core.airfoil_rom.spectrum). JSON: eigenvalues ([re, im] each, sorted by distance to the shift), residuals
(relative, right), left_residuals, residuals_abs, biorthogonality, complete, reason, count, count_abs_lt_1,
count_abs_lt_2 (of the eigenvalues found), seconds (the Krylov iteration, LU included), and the case.

Negative numbers after an option need '=': ``--box=-1,0,-0.5,2.5``, ``--shift=-0.2,1``. A Krylov iteration that does
not complete its region prints one ``eigenfoil: warning: ...`` line on stderr naming the eigenvalues concerned, and
the JSON says ``complete: false``.
"""
from __future__ import annotations

import argparse
import math
from dataclasses import replace

from eigenfoil.core.conventions import EIGEN_FAR_FIELD

from .common import (
    add_case_arguments,
    add_far_field_argument,
    add_region_arguments,
    add_shift_argument,
    emit,
    flow_case,
    format_linearised_case,
    num,
    parse_region,
    parse_shift,
    plain,
    progress_line,
    solve_and_linearise,
    warnings_to,
)
from .guards import count_for_grid, far_field_for

NAME = "eigen"
HELP = "eigenvalues of the linearised unsteady flow in a region of the complex plane"
DESCRIPTION = """Solve the steady flow, linearise the unsteady full potential about it and compute the eigenvalues
lambda of its quadratic pencil A0 + lambda A1 - lambda^2 A2 inside a region, with right and left eigenvectors, by
shift-invert Krylov iteration (one sparse LU at the shift). lambda is a chord-based reduced complex frequency: a
mode behaves like exp(lambda t), t in c/V; excitation at lambda = j omega_bar; stable modes have Re lambda < 0."""
EPILOG = """Exit codes: 0 ok (a warning on stderr if the region is not complete), 2 bad input, 3 Newton's method did
not converge (steady flow)."""


def add_parser(sub) -> None:
    """Register ``eigenfoil eigen`` on the subparsers ``sub``."""
    ep = sub.add_parser(NAME, help=HELP, description=DESCRIPTION, epilog=EPILOG)
    add_case_arguments(ep)
    add_far_field_argument(ep, None, f"default {EIGEN_FAR_FIELD} here, said in one note line: the eigenmodes of a "
                           "region cannot be found among the absorbing layer's own modes (layer, the default of every "
                           "other command, only with a warning)")
    add_shift_argument(ep, "default: the centre of the circle or box, 0 for --count")
    add_region_arguments(ep, required=True, with_count=True)
    ep.add_argument("--json", action="store_true",
                    help="print one JSON object (eigenvalues, residuals, counts, timings and the case) on stdout")
    ep.set_defaults(func=cmd_eigen)


def _region_json(region) -> dict:
    from eigenfoil.core.eigenmodes import Box, Circle

    if isinstance(region, Circle):
        c = complex(region.center)
        return {"kind": "circle", "values": [c.real, c.imag, region.radius]}
    if isinstance(region, Box):
        return {"kind": "box", "values": [region.x0, region.x1, region.y0, region.y1]}
    return {"kind": "count", "values": [region.n]}


def format_eigen(r: dict) -> str:
    """The text report of ``eigenfoil eigen``: the case, region, counts and a table of eigenvalues and residuals."""
    lines = [
        *format_linearised_case(r),
        f"region    {r['region_text']}, shift {r['shift'][0]:g}{r['shift'][1]:+g}j",
        f"found     {r['count']} eigenvalues in {r['seconds']:.2f} s; complete: {'yes' if r['complete'] else 'NO'} "
        f"({r['reason']})",
        f"counts    |lambda| < 1: {r['count_abs_lt_1']}, |lambda| < 2: {r['count_abs_lt_2']} (of those found)",
        f"vectors   biorthogonality {r['biorthogonality']:.1e} (max |y_i^T B x_k|, i != k)"
        if r["biorthogonality"] is not None else "vectors   right only",
        "lambda = a chord-based complex frequency: a mode behaves like exp(lambda t), t in c/V",
        "",
        f"{'k':>5} {'Re lambda':>12} {'Im lambda':>12} {'|lambda|':>10} {'residual':>10} {'left res.':>10}",
        " ".join("-" * w for w in (5, 12, 12, 10, 10, 10)),
    ]
    left = r["left_residuals"] or [None] * r["count"]
    for k, ((re, im), res, lres) in enumerate(zip(r["eigenvalues"], r["residuals"], left), 1):
        lr = "-" if lres is None else f"{lres:.1e}"
        lines.append(f"{k:>5} {num(re, '>12.6f')} {num(im, '>12.6f')} {math.hypot(re, im):>10.6f} "
                     f"{res:>10.1e} {lr:>10}")
    return "\n".join(lines)


def cmd_eigen(args: argparse.Namespace, stdout, stderr) -> int:
    """Run ``eigenfoil eigen``: the eigenvalues in the region, as text or JSON on stdout; returns the exit code."""
    from eigenfoil.core import airfoil_rom
    from eigenfoil.core.eigenmodes import blas_threads

    shift = parse_shift(args.shift)
    region = parse_region(args)
    case = flow_case(args)
    count_for_grid(args, *case.grid.shape)
    case = replace(case, far_field=far_field_for(args, stderr, eigen_search=True))

    with progress_line(args, stderr) as progress, blas_threads(1):
        flow, ops = solve_and_linearise(case, 0.25, progress)
        with warnings_to(stderr):
            spec = airfoil_rom.spectrum(ops, region, shift, callback=progress.krylov if progress else None)
    lam = spec.eigenvalues
    result = plain({
        "airfoil": case.foil.name, "mach": flow.mach, "alpha": flow.alpha_deg, "grid": list(flow.grid.shape),
        "radius": flow.grid.radius, "far_field": ops.far_field, "shock_model": flow.flow.shock_model,
        "n_unknowns": ops.size, "shift": [spec.sigma.real, spec.sigma.imag],
        "region": _region_json(region), "region_text": region.describe(),
        "eigenvalues": [[float(z.real), float(z.imag)] for z in lam],
        "residuals": spec.residuals, "residuals_abs": spec.residuals_abs,
        "left_residuals": spec.left_residuals, "biorthogonality": spec.biorthogonality,
        "complete": spec.complete, "reason": spec.reason, "count": len(spec),
        "count_abs_lt_1": spec.count_abs_lt(1.0), "count_abs_lt_2": spec.count_abs_lt(2.0),
        "seconds": spec.seconds, "steady_seconds": flow.seconds, "linearise_seconds": ops.seconds,
    })
    return emit(args, stdout, result, format_eigen)

