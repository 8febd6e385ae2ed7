"""``eigenfoil response``: the unsteady frequency response c_l(omega), c_m(omega) to plunge or pitch.

    eigenfoil response --airfoil NAME|FILE --mach M --alpha DEG --motion pitch|plunge [--axis 0.25] --omega SPEC
        [--method direct|eigen|arnoldi] [--shift RE,IM] [--states K] [--corrections NC] [--circle ..|--box ..]
        [--check K] [--save-model FILE.npz] [--grid 129x51] [--radius 10] [--max-iter N] [--json]

The steady flow is linearised (core.unsteady.linearise) and equation (7) solved at each reduced frequency
omega_bar = omega c / V >= 0 (SPEC ``start:stop:count``, inclusive like numpy.linspace, count >= 2, or a comma list): directly,
one sparse LU per frequency (``direct``), or through a reduced-order model (core.airfoil_rom): ``eigen`` (eigenmodes
in a region, default the circle 0,0.5,0.8 of the paper's ROM1, plus Nc = 5 static corrections) or ``arnoldi`` (block
Arnoldi-Ritz, default s = 0.5+0.5j, K = 121). The JSON of a model adds build_seconds, states and shift; ``--check K``
also solves (7) directly at K of the frequencies (evenly spread, both ends) and reports the model's errors there
(``check``: omega, cl_error, cm_error, max_error, floor, seconds); ``--save-model FILE.npz`` writes the model's
matrices with the case and the conventions (core.reductors.model_bytes; JSON ``saved_model``).
"""
from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path
from typing import TextIO

from eigenfoil.core.conventions import DEFAULT_STATES, MIN_STATES, ROM_ALIASES, rom_method

from .common import (
    MAX_CORRECTIONS,
    MAX_STATES,
    InputError,
    add_case_arguments,
    add_far_field_argument,
    add_region_arguments,
    add_shift_argument,
    check_motion,
    complex_pair,
    emit,
    flow_case,
    format_linearised_case,
    num,
    parse_omega,
    parse_region,
    parse_shift,
    plain,
    progress_line,
    solve_and_linearise,
    states_option,
    version,
    warnings_to,
)
from .euler import add_equations_argument, check_euler_options, response_result
from .guards import check_output_file, count_for_grid, far_field_for, warn_unresolved

NAME = "response"
HELP = "unsteady frequency response c_l(omega), c_m(omega) to plunge or pitch"
DESCRIPTION = """Solve the steady flow, linearise the unsteady full potential about it (equation 7 of the paper) and
solve it at each reduced frequency omega_bar = omega c / V. Coefficients are complex amplitudes per unit motion
(plunge h/c positive down, pitch per radian nose-up about --axis), time factor exp(+j omega t); c_l positive up, c_m
positive nose-up about the pitch axis."""
EPILOG = "Exit codes: 0 ok, 2 bad input, 3 Newton's method did not converge (steady flow)."


def add_parser(sub) -> None:
    """Register ``response`` on the subparsers ``sub``."""
    rs = sub.add_parser(NAME, help=HELP, description=DESCRIPTION, epilog=EPILOG)
    add_case_arguments(rs)
    add_far_field_argument(rs, None, "default layer, as every command; --method eigen: local, said in one note "
                           "line (the eigenmodes of a region cannot be found among the layer's own modes)")
    rs.add_argument("--motion", required=True, metavar="pitch|plunge",
                    help="pitch (per radian, nose-up about --axis) or plunge (per unit h/c, positive down)")
    rs.add_argument("--axis", type=float, default=0.25, metavar="X",
                    help="pitch axis and moment reference, chords from the leading edge (default 0.25)")
    rs.add_argument("--omega", required=True, metavar="SPEC",
                    help="reduced frequencies omega c / V >= 0: start:stop:count (inclusive, the count an "
                    "integer >= 2, e.g. 0:2:41) or a comma list (e.g. 0.1,0.5,1)")
    rs.add_argument("--json", action="store_true",
                    help="print one JSON object (the response, its timings and the case) on stdout")
    add_response_options(rs, RESPONSE_METHODS)
    add_equations_argument(rs, "--method direct")
    rs.set_defaults(func=cmd_response)


ROM_OPTIONS = ("shift", "states", "corrections", "circle", "box", "count", "check", "save_model")


OPTION_METHODS = {"shift": ("eigen", "arnoldi"), "states": ("arnoldi",), "corrections": ("eigen",),
                  "circle": ("eigen",), "box": ("eigen",), "count": ("eigen",), "check": ("eigen", "arnoldi"),
                  "save_model": ("eigen", "arnoldi")}


def add_response_options(rs: argparse.ArgumentParser, methods) -> None:
    """--method and the options of the reduced-order methods, on the ``response`` parser (the aliases of
    core.conventions.ROM_ALIASES accepted)."""
    rs.add_argument("--method", default="direct", choices=tuple(methods) + tuple(ROM_ALIASES),
                    metavar="|".join(methods),
                    help="direct (one sparse LU per frequency, the default), eigen (eigenmodes in a region plus "
                    "static corrections) or arnoldi (block Arnoldi-Ritz)")
    add_shift_argument(rs, "eigen: the region's centre; arnoldi: 0.5,0.5")
    rs.add_argument("--states", type=int, metavar="K",
                    help=f"arnoldi: number of states, {MIN_STATES}..{MAX_STATES} (default {DEFAULT_STATES})")
    rs.add_argument("--corrections", type=int, metavar="NC",
                    help=f"eigen: number of static corrections, 0..{MAX_CORRECTIONS} (default 5)")
    add_region_arguments(rs, required=False, with_count=True)  # --count N: the N nearest the shift (as explore)
    rs.add_argument("--check", type=int, metavar="K",
                    help="eigen, arnoldi: also solve directly at K of the frequencies (evenly spread, both ends "
                    "included) and print the model's errors there")
    rs.add_argument("--save-model", metavar="FILE.npz",
                    help="eigen, arnoldi: write the reduced matrices (A, E, B, C, D, shift, the case and the "
                    "conventions) to an .npz file; core.reductors.load_model reads it back")


def response_options(args: argparse.Namespace) -> dict:
    """The checked options of ``--method`` for core.airfoil_rom.build ({} for direct); InputError before any work."""
    from eigenfoil.core import airfoil_rom

    err = InputError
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
        states = states_option(DEFAULT_STATES if args.states is None else args.states)
        return {"states": states, "shift": airfoil_rom.DEFAULT_SHIFT if shift is None else shift, "check": check,
                "save_model": save}
    nc = airfoil_rom.DEFAULT_CORRECTIONS if args.corrections is None else args.corrections
    if not 0 <= nc <= MAX_CORRECTIONS:
        raise err(f"argument --corrections: must be between 0 and {MAX_CORRECTIONS}, got {nc}")
    region = parse_region(args) or airfoil_rom.DEFAULT_REGION
    return {"region": region, "shift": shift, "corrections": nc, "check": check, "save_model": save}


def _model_path(spec: str):
    """The --save-model path, checked before any work: a .npz file name in an existing folder."""

    err = InputError
    path = Path(spec)
    if path.suffix != ".npz":
        raise err(f"argument --save-model: the file name must end in .npz, got {spec!r}")
    if path.is_dir():
        raise err(f"argument --save-model: {spec!r} is a directory")
    if not path.parent.is_dir():
        raise err(f"argument --save-model: folder {str(path.parent)!r} does not exist")
    return check_output_file(spec, "--save-model")  # a read-only folder: refused before the work


MODEL_CONVENTIONS = (
    "inputs h: plunge h/c positive down, pitch alpha in radians nose-up about the axis; outputs y: c_l positive up, "
    "c_m positive nose-up about the axis (reference length c); per unit motion; lam = j w the Laplace variable of "
    "chord-based time t V / c")


def save_model(path, response, result: dict, version: str):
    """Write the model behind ``response`` (a RomResponse) with the case of ``result`` (the response's JSON) to
    ``path`` atomically (core.reductors.model_bytes)."""
    from eigenfoil.core.files import atomic_write
    from eigenfoil.core.reductors import model_bytes

    meta = {key: result[key] for key in ("airfoil", "mach", "alpha", "axis", "grid", "radius", "n_unknowns",
                                         "method", "states", "shift", "build_seconds")}
    meta.update(conventions=MODEL_CONVENTIONS, eigenfoil=version)
    return atomic_write(path, model_bytes(response.model, meta))


def rom_response(ops, omega, motion: str, progress, method: str, check: int | None = None, save_model=None,
                 **options):
    """RESPONSE_METHODS entry: build the model of ``method`` (core.airfoil_rom.build) and evaluate it at omega; with
    ``check`` (a number of frequencies), compare it with direct solutions at that many of them (the response's
    ``check``)."""
    from eigenfoil.core import airfoil_rom

    rom = airfoil_rom.build(ops, method, **options)  # ROMWarnings: the caller shows them (warnings_to)
    r = rom.response(omega, motions=(motion,))[motion]
    if check:
        r = dataclasses.replace(r, check=airfoil_rom.check(rom, ops, airfoil_rom.check_points(omega, check), motion))
    if progress is not None:
        progress(len(r.omega), len(r.omega))
    return r


def _direct_response(ops, omega, motion: str, progress):
    """One sparse LU of (7) per frequency (core.unsteady.frequency_response)."""
    from eigenfoil.core.unsteady import frequency_response

    return frequency_response(ops, omega, motions=(motion,), progress=progress)[motion]


#: How ``response`` solves (7): name (the ``--method`` choice) -> function(ops, omega, motion, progress, **options)
#: returning a core.unsteady.FrequencyResponse; progress(k, n) is None or is called after each frequency; options
#: from response_options (none for direct).
RESPONSE_METHODS = {"direct": _direct_response,
                    "eigen": lambda *a, **o: rom_response(*a, method="eigen", **o),
                    "arnoldi": lambda *a, **o: rom_response(*a, method="arnoldi", **o)}


def cmd_response(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    """Run ``eigenfoil response``; returns the exit code."""
    from eigenfoil.core.eigenmodes import blas_threads

    if args.method != "direct":
        args.method = rom_method(args.method)  # an alias (eigenmode) as its one spelling
    motion, axis = check_motion(args)
    omega = parse_omega(args.omega)
    solve_response = RESPONSE_METHODS[args.method]
    options = response_options(args)
    check_euler_options(args, "method", "direct")
    case = flow_case(args)
    if args.equations == "euler":
        warn_unresolved(omega, case.grid, stderr)
        with progress_line(args, stderr) as progress, blas_threads(1):
            return emit(args, stdout, plain(response_result(case, axis, omega, motion, progress)), format_response)
    count_for_grid(args, *case.grid.shape)
    case = dataclasses.replace(case, far_field=far_field_for(args, stderr, eigen_search=args.method == "eigen"))
    warn_unresolved(omega, case.grid, stderr)
    # Single-threaded BLAS: the work is sparse LUs and many small dense products, which threaded OpenBLAS makes no
    # faster on an idle machine and 10-100 times slower on a busy one (see core.eigenmodes.blas_threads).
    with progress_line(args, stderr) as progress, blas_threads(1):
        flow, ops = solve_and_linearise(case, axis, progress)
        with warnings_to(stderr):
            response = solve_response(ops, omega, motion, progress.frequencies(omega) if progress else None,
                                      **options)
    result = plain({
        "airfoil": case.foil.name, "mach": flow.mach, "alpha": flow.alpha_deg, **response.to_json(),
        "steady_seconds": flow.seconds, "linearise_seconds": ops.seconds, "n_unknowns": ops.size,
        "grid": list(flow.grid.shape), "radius": flow.grid.radius, "far_field": ops.far_field,
        "shock_model": flow.flow.shock_model,
    })
    if options.get("save_model") is not None:
        result["saved_model"] = str(save_model(options["save_model"], response, result, version()))
    return emit(args, stdout, result, format_response)


RESPONSE_COLUMNS = ("omega", "Re cl", "Im cl", "|cl|", "phase deg", "Re cm", "Im cm")


def format_response(r: dict) -> str:
    """The header (case and conventions) and the table of a response result (the --json object)."""
    if r["motion"] == "pitch":
        unit = f"pitch about x/c = {r['axis']:g}, per radian nose-up"
    else:
        unit = "plunge, per unit h/c positive down"
    n = len(r["omega"])
    lines = [
        *format_linearised_case(r),
        f"motion    {unit}",
        "loads     complex amplitudes per unit motion, time factor exp(+j w t), w = omega_bar = omega c / V;",
        f"          c_l positive up, c_m positive nose-up about x/c = {r['axis']:g}; phase of c_l "
        "relative to the motion",
        f"method    {r['method']}: {n} frequenc{'y' if n == 1 else 'ies'} in {r['seconds']:.2f} s "
        f"({r['seconds_per_frequency']:.3f} s each)",
        "",
        " ".join(f"{c:>10}" for c in RESPONSE_COLUMNS),
        " ".join("-" * 10 for _ in RESPONSE_COLUMNS),
    ]
    for w, cl, cm in zip(r["omega"], r["cl"], r["cm"]):
        cl, cm = complex_pair(cl), complex_pair(cm)
        row = (w, cl.real, cl.imag, abs(cl), math.degrees(math.atan2(cl.imag, cl.real)), cm.real, cm.imag)
        lines.append(" ".join(num(v, ">10.2f" if k == 4 else ">10.4f") for k, v in enumerate(row)))
    if r.get("saved_model"):
        lines += ["", f"model     saved to {r['saved_model']} ({r['states']} states; "
                  "core.reductors.load_model reads it)"]
    c = r.get("check")
    if c:
        k = len(c["omega"])
        lines += ["", f"check     the model against direct solutions at {k} frequenc{'y' if k == 1 else 'ies'} "
                  f"({c['seconds']:.2f} s): max error {100 * c['max_error']:.3g}%",
                  f"          |y_rom - y| / max(|y|, {c['floor']:g} max |y|), per frequency:",
                  f"{'omega':>10} {'c_l error':>10} {'c_m error':>10}", " ".join("-" * 10 for _ in range(3))]
        for w, el, em in zip(c["omega"], c["cl_error"], c["cm_error"]):
            lines.append(f"{num(w, '>10.4f')} {100 * el:>9.3g}% {100 * em:>9.3g}%")
    return "\n".join(lines)

