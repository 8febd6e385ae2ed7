"""``eigenfoil eigen`` and the reduced-order methods of ``eigenfoil response`` (``--method eigen|arnoldi``).

* ``eigenfoil eigen --airfoil A --mach M --alpha DEG [--shift RE,IM] (--circle CX,CY,R | --box X0,X1,Y0,Y1 |
  --count N) [--grid 129x51] [--radius 10] [--max-iter N] [--json]``: the eigenvalues lambda of the linearised
  unsteady flow (pencil A0 + lambda A1 - lambda^2 A2, lambda = j omega_bar a chord-based complex frequency; a mode
  behaves like exp(lambda t), stable for Re lambda < 0) inside the region, by shift-invert Krylov about the shift
  (default: the region's centre, 0 for --count), with right and left eigenvectors and their residuals
  (core.aero_rom.spectrum). JSON: eigenvalues ([re, im] each, sorted by distance to the shift), residuals (relative,
  right), left_residuals, residuals_abs, biorthogonality, complete, reason, count, count_abs_lt_1, count_abs_lt_2
  (of the eigenvalues found), seconds (the Krylov iteration, LU included), and the case.
* ``eigenfoil response ... --method eigen [--shift RE,IM] [--corrections NC] [--circle ..|--box ..]`` (default
  region: the circle 0,0.5,0.8 of the paper's ROM1, Nc = 5) and ``--method arnoldi [--shift RE,IM] [--states K]``
  (default s = 0.5+0.5j, K = 121): the response from a reduced-order model (core.aero_rom), in the JSON of the
  direct method plus build_seconds, states and shift. ``--check K`` also solves (7) directly at K of the requested
  frequencies (evenly spread, both ends) and reports the model's errors there (JSON ``check``: omega, cl_error,
  cm_error, max_error, floor, seconds; core.aero_rom.check). ``--save-model FILE.npz`` writes the model's matrices
  with the case and the conventions (core.rom.model_bytes; JSON ``saved_model``).

Negative numbers after an option need '=': ``--box=-1,0,-0.5,2.5``, ``--shift=-0.2,1``.
A Krylov iteration that does not complete its region prints one ``eigenfoil: warning: ...`` line on stderr naming
the eigenvalues concerned, and the JSON says ``complete: false``.
"""
from __future__ import annotations

import argparse
import json
import math
import warnings
from contextlib import contextmanager

#: Largest --states (each is a Krylov vector of length 2N) and --corrections (beyond ~6 round-off takes over).
MAX_STATES = 2000
MAX_CORRECTIONS = 10
MAX_COUNT = 2000

ROM_OPTIONS = ("shift", "states", "corrections", "circle", "box", "check", "save_model")
OPTION_METHODS = {"shift": ("eigen", "arnoldi"), "states": ("arnoldi",), "corrections": ("eigen",),
                  "circle": ("eigen",), "box": ("eigen",), "check": ("eigen", "arnoldi"),
                  "save_model": ("eigen", "arnoldi")}


def _cli():
    from explorer import cli  # lazily: explorer.cli imports this module

    return cli


def _numbers(name: str, text: str, n: int) -> list[float]:
    err = _cli().InputError
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise err(f"argument --{name}: expected {n} comma-separated numbers, got {text!r}") from None
    if len(vals) != n:
        raise err(f"argument --{name}: expected {n} comma-separated numbers, got {text!r}")
    if not all(math.isfinite(v) for v in vals):
        raise err(f"argument --{name}: must be finite numbers, got {text!r}")
    return vals


def parse_shift(text: str | None) -> complex | None:
    """``RE,IM`` -> complex (InputError unless two finite numbers); None stays None."""
    if text is None:
        return None
    re, im = _numbers("shift", text, 2)
    return complex(re, im)


def parse_region(args: argparse.Namespace):
    """The region of --circle, --box or --count (None if none given); InputError if malformed or empty."""
    from core.aero_rom import parse_region as region

    for kind, n in (("circle", 3), ("box", 4), ("count", 1)):
        text = getattr(args, kind, None)
        if text is None:
            continue
        if kind == "count":
            try:
                vals = [int(text)]
            except ValueError:
                raise _cli().InputError(f"argument --count: expected a positive integer, got {text!r}") from None
            if vals[0] > MAX_COUNT:
                raise _cli().InputError(f"argument --count: at most {MAX_COUNT}, got {vals[0]}")
        else:
            vals = _numbers(kind, text, n)
        try:
            return region(kind, vals)
        except ValueError as exc:
            raise _cli().InputError(f"argument --{kind}: {_cli()._one_line(exc)}") from None
    return None


def _add_region_arguments(p: argparse.ArgumentParser, required: bool, with_count: bool) -> None:
    grp = p.add_mutually_exclusive_group(required=required)
    grp.add_argument("--circle", metavar="CX,CY,R",
                     help="the eigenvalues with |lambda - (CX + j CY)| <= R (R > 0)")
    grp.add_argument("--box", metavar="X0,X1,Y0,Y1",
                     help="the eigenvalues with X0 <= Re lambda <= X1, Y0 <= Im lambda <= Y1 (write --box=-1,0,0,2 "
                     "when X0 is negative)")
    if with_count:
        grp.add_argument("--count", metavar="N", help="the N eigenvalues nearest the shift")


def _add_shift_argument(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument("--shift", metavar="RE,IM",
                   help=f"complex shift s = RE + j IM of the Krylov iteration ({default}; --shift=-0.2,1 when RE is "
                   "negative)")


def add_eigen_parser(sub, add_case_arguments) -> None:
    """Register ``eigenfoil eigen`` on the subparsers ``sub``."""
    ep = sub.add_parser(
        "eigen",
        help="eigenvalues of the linearised unsteady flow in a region of the complex plane",
        description="Solve the steady flow, linearise the unsteady full potential about it and compute the "
        "eigenvalues lambda of its quadratic pencil A0 + lambda A1 - lambda^2 A2 inside a region, with right and "
        "left eigenvectors, by shift-invert Krylov iteration (one sparse LU at the shift). lambda is a "
        "chord-based reduced complex frequency: a mode behaves like exp(lambda t), t in c/V; excitation at "
        "lambda = j omega_bar; stable modes have Re lambda < 0.",
        epilog="Exit codes: 0 ok (a warning on stderr if the region is not complete), 2 bad input, 3 Newton's "
        "method did not converge (steady flow).",
    )
    add_case_arguments(ep)
    _add_shift_argument(ep, "default: the centre of the circle or box, 0 for --count")
    _add_region_arguments(ep, required=True, with_count=True)
    ep.add_argument("--json", action="store_true",
                    help="print one JSON object (eigenvalues, residuals, counts, timings and the case) on stdout")
    ep.set_defaults(func=cmd_eigen)


def add_response_options(rs: argparse.ArgumentParser, methods) -> None:
    """--method and the options of the reduced-order methods, on the ``response`` parser."""
    rs.add_argument("--method", default="direct", choices=tuple(methods), metavar="|".join(methods),
                    help="direct (one sparse LU per frequency, the default), eigen (eigenmodes in a region plus "
                    "static corrections) or arnoldi (block Arnoldi-Ritz)")
    _add_shift_argument(rs, "eigen: the region's centre; arnoldi: 0.5,0.5")
    rs.add_argument("--states", type=int, metavar="K", help="arnoldi: number of states, >= 1 (default 121)")
    rs.add_argument("--corrections", type=int, metavar="NC",
                    help=f"eigen: number of static corrections, 0..{MAX_CORRECTIONS} (default 5)")
    _add_region_arguments(rs, required=False, with_count=False)
    rs.add_argument("--check", type=int, metavar="K",
                    help="eigen, arnoldi: also solve directly at K of the frequencies (evenly spread, both ends "
                    "included) and print the model's errors there")
    rs.add_argument("--save-model", metavar="FILE.npz",
                    help="eigen, arnoldi: write the reduced matrices (A, E, B, C, D, shift, the case and the "
                    "conventions) to an .npz file; core.rom.load_model reads it back")


def response_options(args: argparse.Namespace) -> dict:
    """The checked options of ``--method`` for core.aero_rom.build ({} for direct); InputError before any work."""
    from core import aero_rom

    err = _cli().InputError
    method = args.method
    for name in ROM_OPTIONS:
        if getattr(args, name, None) is not None and method not in OPTION_METHODS[name]:
            raise err(f"argument --{name.replace('_', '-')}: only with --method {' or '.join(OPTION_METHODS[name])}")
    if method == "direct":
        return {}
    check = getattr(args, "check", None)
    if check is not None and check < 1:
        raise err(f"argument --check: must be >= 1 (a number of frequencies), got {check}")
    save = None if getattr(args, "save_model", None) is None else _model_path(args.save_model)
    shift = parse_shift(args.shift)
    if method == "arnoldi":
        states = aero_rom.DEFAULT_STATES if args.states is None else args.states
        if not 1 <= states <= MAX_STATES:
            raise err(f"argument --states: must be between 1 and {MAX_STATES}, got {states}")
        return {"states": states, "shift": aero_rom.DEFAULT_SHIFT if shift is None else shift, "check": check,
                "save_model": save}
    nc = aero_rom.DEFAULT_CORRECTIONS if args.corrections is None else args.corrections
    if not 0 <= nc <= MAX_CORRECTIONS:
        raise err(f"argument --corrections: must be between 0 and {MAX_CORRECTIONS}, got {nc}")
    region = parse_region(args) or aero_rom.DEFAULT_REGION
    return {"region": region, "shift": shift, "corrections": nc, "check": check, "save_model": save}


@contextmanager
def warnings_to(stderr):
    """ROMWarnings (Krylov, validity) as one ``eigenfoil: warning: ...`` line each on stderr (others untouched)."""
    from core.aero_rom import ROMWarning

    cli = _cli()
    caught = []
    try:
        with warnings.catch_warnings(record=True) as recorded:
            warnings.simplefilter("always", ROMWarning)
            try:
                yield
            finally:
                caught = list(recorded)
    finally:
        # re-emitted only after the recording context is closed (inside it, showwarning would record again)
        for w in caught:
            if issubclass(w.category, ROMWarning):
                stderr.write(f"{cli.PROG}: warning: {cli._one_line(w.message)}\n")
            else:
                warnings.showwarning(w.message, w.category, w.filename, w.lineno)


def _model_path(spec: str):
    """The --save-model path, checked before any work: a .npz file name in an existing folder."""
    from pathlib import Path

    err = _cli().InputError
    path = Path(spec)
    if path.suffix != ".npz":
        raise err(f"argument --save-model: the file name must end in .npz, got {spec!r}")
    if path.is_dir():
        raise err(f"argument --save-model: {spec!r} is a directory")
    if not path.parent.is_dir():
        raise err(f"argument --save-model: folder {str(path.parent)!r} does not exist")
    return path


MODEL_CONVENTIONS = (
    "inputs h: plunge h/c positive down, pitch alpha in radians nose-up about the axis; outputs y: c_l positive up, "
    "c_m positive nose-up about the axis (reference length c); per unit motion; lam = j w the Laplace variable of "
    "chord-based time t V / c")


def save_model(path, response, result: dict, version: str):
    """Write the model behind ``response`` (a RomResponse) with the case of ``result`` (the response's JSON) to
    ``path`` atomically (core.rom.model_bytes)."""
    from core.rom import model_bytes

    meta = {key: result[key] for key in ("airfoil", "mach", "alpha", "axis", "grid", "radius", "n_unknowns",
                                         "method", "states", "shift", "build_seconds")}
    meta.update(conventions=MODEL_CONVENTIONS, eigenfoil=version)
    return _cli().atomic_write(path, model_bytes(response.model, meta))


def rom_response(ops, omega, motion: str, progress, method: str, check: int | None = None, save_model=None,
                 **options):
    """RESPONSE_METHODS entry: build the model of ``method`` (core.aero_rom.build) and evaluate it at omega; with
    ``check`` (a number of frequencies), compare it with direct solutions at that many of them (the response's
    ``check``)."""
    import dataclasses

    from core import aero_rom

    rom = aero_rom.build(ops, method, **options)  # ROMWarnings: the caller shows them (warnings_to)
    r = rom.response(omega, motions=(motion,))[motion]
    if check:
        r = dataclasses.replace(r, check=aero_rom.check(rom, ops, aero_rom.check_points(omega, check), motion))
    if progress is not None:
        progress(len(r.omega), len(r.omega))
    return r


def _region_json(region) -> dict:
    from core.eigenmodes import Box, Circle

    if isinstance(region, Circle):
        c = complex(region.center)
        return {"kind": "circle", "values": [c.real, c.imag, region.radius]}
    if isinstance(region, Box):
        return {"kind": "box", "values": [region.x0, region.x1, region.y0, region.y1]}
    return {"kind": "count", "values": [region.n]}


def format_eigen(r: dict) -> str:
    cli = _cli()
    lines = [
        *cli.format_linearised_case(r),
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
        lines.append(f"{k:>5} {cli._num(re, '>12.6f')} {cli._num(im, '>12.6f')} {math.hypot(re, im):>10.6f} "
                     f"{res:>10.1e} {lr:>10}")
    return "\n".join(lines)


def cmd_eigen(args: argparse.Namespace, stdout, stderr) -> int:
    cli = _cli()
    shift = parse_shift(args.shift)
    region = parse_region(args)
    case = cli._case(args)
    from core import aero_rom
    from core.eigenmodes import blas_threads
    from core.unsteady import linearise

    with cli._progress(args, stderr) as progress, blas_threads(1):
        flow = cli._solve(case, progress)
        if progress:
            progress.show(f"linearising about the steady flow ({flow.n_unknowns} steady unknowns)")
        ops = linearise(flow, 0.25)

        def krylov(p):
            if progress:
                progress.show(f"Krylov round {p.round}: {p.stage}, {p.requested} requested, {p.matvecs} operator "
                              f"applications, {p.seconds:.1f} s")

        with warnings_to(stderr):
            spec = aero_rom.spectrum(ops, region, shift, callback=krylov)
    lam = spec.eigenvalues
    result = cli._plain({
        "airfoil": case.foil.name, "mach": flow.mach, "alpha": flow.alpha_deg, "grid": list(flow.grid.shape),
        "radius": flow.grid.radius, "n_unknowns": ops.size, "shift": [spec.sigma.real, spec.sigma.imag],
        "region": _region_json(region), "region_text": region.describe(),
        "eigenvalues": [[float(z.real), float(z.imag)] for z in lam],
        "residuals": spec.residuals, "residuals_abs": spec.residuals_abs,
        "left_residuals": spec.left_residuals, "biorthogonality": spec.biorthogonality,
        "complete": spec.complete, "reason": spec.reason, "count": len(spec),
        "count_abs_lt_1": spec.count_abs_lt(1.0), "count_abs_lt_2": spec.count_abs_lt(2.0),
        "seconds": spec.seconds, "steady_seconds": flow.seconds, "linearise_seconds": ops.seconds,
    })
    if args.json:
        stdout.write(json.dumps(result, allow_nan=False) + "\n")
    else:
        stdout.write(format_eigen(result) + "\n")
    stdout.flush()
    return cli.EXIT_OK
