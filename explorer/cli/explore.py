"""``eigenfoil explore``: serve the browser explorer (explorer/app.py) for one case.

    eigenfoil explore [--airfoil A] [--mach M] [--alpha DEG] [--structure isogai-a] [--grid 129x51] [--radius 10]
                      [--far-field layer|local] [--shock-model entropy|isentropic|vorticity] [--method arnoldi|eigen]
                      [--states K] [--shift RE,IM] [--host 127.0.0.1] [--port 8080]

The server starts at once and prints its address on stdout; the case is computed in the background (progress on
stderr and in the page). It serves until Ctrl-C (or SIGTERM). It listens on 127.0.0.1 unless --host says otherwise,
and then prints a warning: the explorer has no authentication. If the port is taken, viser takes the next free one;
the address printed is the real one.
"""
from __future__ import annotations

import argparse
import math
import signal
import threading
from typing import TextIO

from eigenfoil.core.conventions import DEFAULT_STATES, FAR_FIELDS, MIN_STATES, ROM_ALIASES, ROM_METHODS

from .common import InputError, add_far_field_argument, add_shock_model_argument, airfoil, one_line, states_option
from .guards import check_host, flush_notes

MAX_EXPLORER_STATES = 160  # the top of the explorer's states slider (explorer/analysis.py PREFETCH_STATES)

NAME = "explore"
HELP = "serve the browser explorer of a case (viser): live ROM, root locus and flutter"
DESCRIPTION = """Compute a case (steady flow, linearised operators about the elastic axis, direct reference
response) and serve an interactive viewer: Mach field, eigenmodes, reduced-order model with live sliders for the
method, shift, states and corrections, frequency response against the direct solution, root locus and flutter point
of the typical section, the airfoil moving with the aeroelastic eigenvector."""
EPILOG = "Exit codes: 0 ok (stopped with Ctrl-C), 2 bad input."


def add_parser(sub) -> None:
    """Register ``explore`` on the subparsers ``sub``."""
    p = sub.add_parser(NAME, help=HELP, description=DESCRIPTION, epilog=EPILOG)
    p.add_argument("--airfoil", default="naca64a010", metavar="NAME|FILE",
                   help="NACA 4-digit code, naca64a010 (default), naca64a010-tr903, mbba3, or a coordinate file")
    p.add_argument("--mach", type=float, default=0.75, metavar="M", help="free-stream Mach number (default 0.75)")
    p.add_argument("--alpha", type=float, default=1.0, metavar="DEG", help="angle of attack, degrees (default 1)")
    p.add_argument("--structure", default="isogai-a", metavar="PRESET",
                   help="typical-section preset (default isogai-a: a = -2, x_alpha = 1.8, r_alpha^2 = 3.48, mu = 60)")
    p.add_argument("--grid", default="129x51", metavar="NIxNJ", help="O-grid nodes (default 129x51)")
    p.add_argument("--radius", type=float, default=10.0, metavar="R", help="outer radius in chords (default 10)")
    add_far_field_argument(p, FAR_FIELDS[0])
    add_shock_model_argument(p)
    p.add_argument("--method", default="arnoldi", choices=ROM_METHODS + tuple(ROM_ALIASES), metavar="arnoldi|eigen",
                   help="initial ROM method (eigenmode: the older spelling of eigen)")
    p.add_argument("--states", type=int, default=DEFAULT_STATES, metavar="K",
                   help=f"initial Arnoldi-Ritz states, {MIN_STATES}..{MAX_EXPLORER_STATES} (default {DEFAULT_STATES}, "
                   "as eigenfoil flutter)")
    p.add_argument("--shift", default="auto", metavar="RE,IM|auto",
                   help="initial complex shift, or auto (default: tuned to the flutter frequency, as eigenfoil "
                   "flutter)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to listen on (default 127.0.0.1; any other address is reachable by others: a "
                   "warning is printed)")
    p.add_argument("--port", type=int, default=8080, help="port (default 8080; the next free one if taken)")
    p.set_defaults(func=cmd_explore)


LOCAL_HOSTS = ("127.0.0.1", "localhost", "::1")


def _specs(args):
    """The CaseSpec and RomSpec of the options, checked (InputError before anything starts)."""
    from eigenfoil.core.full_potential import check_condition
    from eigenfoil.core.geometry import AirfoilError
    from eigenfoil.core.grid import GridError, parse_grid

    from ..analysis import RANGES, CaseSpec, RomSpec, section_for

    for name in ("mach", "alpha", "radius"):
        if not math.isfinite(getattr(args, name)):
            raise InputError(f"argument --{name}: must be a finite number, got {getattr(args, name)}")
    for name, unit in (("mach", ""), ("alpha", " deg")):  # the page's sliders cannot show a value outside them
        lo, hi = RANGES[name]
        if not lo <= getattr(args, name) <= hi:
            raise InputError(f"argument --{name}: the explorer's slider runs from {lo:g} to {hi:g}{unit}, got "
                             f"{getattr(args, name):g}{unit} (other commands, e.g. eigenfoil flutter, take any value "
                             "they can solve)")
    try:
        check_condition(args.mach, args.alpha)
        grid = parse_grid(args.grid)
        section_for(args.structure)
        airfoil(args.airfoil)
    except (AirfoilError, GridError, ValueError) as exc:
        raise InputError(one_line(exc)) from None
    if not 2 <= args.radius <= 1000:
        raise InputError(f"argument --radius: 2 <= R <= 1000 chords, got {args.radius:g}")
    auto = args.shift == "auto"
    try:
        re_s, im_s = (0.5, 0.5) if auto else (float(v) for v in args.shift.split(","))
    except ValueError:
        raise InputError(f"argument --shift: expected RE,IM (two numbers) or auto, got {args.shift!r}") from None
    if not (0 < args.port < 65536):
        raise InputError(f"argument --port: 1..65535, got {args.port}")
    check_host(args.host, args.port)  # before the server starts: a bad address fails at once
    states = states_option(args.states)
    if states > MAX_EXPLORER_STATES:
        raise InputError(f"argument --states: at most {MAX_EXPLORER_STATES} (the explorer's slider range), got "
                         f"{states}")
    try:
        rom = RomSpec(args.method, complex(re_s, im_s), states, auto=auto)
    except ValueError as exc:
        raise InputError(f"{exc}") from None
    return CaseSpec(args.airfoil, float(args.mach), float(args.alpha), grid, float(args.radius), args.structure,
                    far_field=args.far_field, shock_model=args.shock_model), rom


def cmd_explore(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    """Run ``eigenfoil explore`` until Ctrl-C or SIGTERM; returns the exit code."""
    from ..app import Explorer

    case, rom = _specs(args)
    if args.host not in LOCAL_HOSTS:
        stderr.write(f"eigenfoil: warning: serving on {args.host}: anyone who can reach this address can use the "
                     "explorer (it has no authentication); use --host 127.0.0.1 to keep it local\n")
        stderr.flush()

    last = {"stage": None}

    def progress(stage: str, fraction: float) -> None:
        key = stage.split(":")[0].split(" ")[0:2]
        if key != last["stage"] or fraction >= 1.0:
            last["stage"] = key
            stderr.write(f"[{100 * fraction:3.0f}%] {stage}\n")
            stderr.flush()

    done = threading.Event()

    def on_signal(signum, frame):
        done.set()

    old = signal.signal(signal.SIGTERM, on_signal)
    ex = Explorer(case, rom, host=args.host, port=args.port, progress=progress)
    try:
        stdout.write(f"eigenfoil explorer: {ex.url}  ({case.describe()}; Ctrl-C to stop)\n")
        stdout.flush()
        flush_notes(stderr)  # (it serves until stopped: its notes now, not at the end)
        while not done.wait(0.5):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        ex.stop()
        signal.signal(signal.SIGTERM, old)
    return 0

