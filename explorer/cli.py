"""The ``eigenfoil`` command line.

Subcommands:

* ``eigenfoil steady --airfoil NAME|FILE --mach M --alpha DEG [--grid 129x51] [--radius 10] [--max-iter N] [--json]``
  solves the steady transonic full-potential flow (:func:`core.steady.solve_steady`) and prints its loads.
* ``eigenfoil response --airfoil NAME|FILE --mach M --alpha DEG --motion pitch|plunge [--axis 0.25] --omega SPEC
  [--grid 129x51] [--radius 10] [--max-iter N] [--json]`` linearises the unsteady flow about that steady flow
  (:func:`core.unsteady.linearise`) and prints the frequency response c_l(omega), c_m(omega) of the motion
  (:func:`core.unsteady.frequency_response`, one sparse LU per frequency). SPEC is ``start:stop:count`` (inclusive,
  like numpy.linspace) or a comma list ``0.1,0.5,1`` of reduced frequencies omega_bar = omega c / V >= 0.
  ``--method eigen|arnoldi [--shift RE,IM] [--states K] [--corrections NC] [--circle ..|--box ..]`` uses a
  reduced-order model instead (core.aero_rom; JSON adds build_seconds, states, shift; see explorer/rom_cli.py).
* ``eigenfoil eigen --airfoil A --mach M --alpha DEG [--shift RE,IM] (--circle CX,CY,R | --box X0,X1,Y0,Y1 |
  --count N) [--json]``: eigenvalues of the linearised unsteady flow in a region, with residuals (explorer/rom_cli.py).

Exit codes: 0 success; 2 bad input or usage (one line ``eigenfoil: error: ...`` on stderr, nothing on stdout);
3 Newton's method did not converge (one line naming the last residual and what to try); 130 interrupted.

Conventions (../shared/spec/equations.md, "Units and conventions"): lengths in chords, angles of attack in degrees
on the command line, c_l positive up (normal to the free stream), c_m positive nose-up about the quarter chord
(``response``: about the pitch axis). Unsteady coefficients are complex amplitudes per unit motion (plunge h/c positive
down, pitch per radian nose-up) with time factor exp(+j omega t).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence, TextIO

from explorer import rom_cli

PROG = "eigenfoil"

EXIT_OK = 0
EXIT_USAGE = 2  # bad input of any kind, including argparse's own usage errors
EXIT_NO_CONVERGENCE = 3
EXIT_INTERRUPTED = 130

#: Largest outer radius (chords) accepted: the far field is a compressible vortex, so 10 (the paper's) is enough;
#: far beyond this the radial stretching degrades the grid until Newton's method stalls (R = 1e9 does).
MAX_RADIUS = 1000.0
#: Largest |pitch axis| accepted (chords from the leading edge): 1e4 still gives finite loads, 1e300 overflows to NaN.
MAX_AXIS = 1000.0
#: Most reduced frequencies one ``response`` may ask for (each is a sparse LU of the whole linearised system).
MAX_FREQUENCIES = 10000


class InputError(Exception):
    """Bad user input; str(e) is the one-line message printed after ``eigenfoil: error:``."""


class NoConvergence(Exception):
    """The steady solve did not converge; str(e) is the one-line message printed after ``eigenfoil: error:``."""


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors become one-line InputErrors instead of usage text + sys.exit."""

    def error(self, message: str):  # noqa: D401 (argparse API)
        raise InputError(f"{message} (see '{self.prog} --help')")


def atomic_write(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder, renamed over it: a crash or an error
    leaves no half-written file."""
    path = Path(path)
    tmp = path.with_name(path.name + ".part")
    try:
        tmp.write_bytes(data)
        tmp.replace(path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("eigenfoil")
    except Exception:  # not installed (run from a source tree)
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog=PROG,
        description="Transonic full-potential aerodynamics of airfoils "
        "(Florea, Hall & Dowell, J. Aircraft 37(3), 2000).",
        epilog="Exit codes: 0 ok, 2 bad input, 3 no convergence.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    st = sub.add_parser(
        "steady",
        help="steady transonic full-potential flow: c_l, c_d, c_m, shocks",
        description="Solve the steady full-potential flow around an airfoil (Newton's method with continuation "
        "in Mach number above M = 0.6) and print its loads. Lengths in chords; c_l positive up, c_m positive "
        "nose-up about the quarter chord.",
        epilog="Exit codes: 0 ok, 2 bad input, 3 Newton's method did not converge.",
    )
    _add_case_arguments(st)
    st.add_argument("--json", action="store_true",
                    help="print one JSON object (the solution summary plus the airfoil name) on stdout")
    st.set_defaults(func=cmd_steady)

    rs = sub.add_parser(
        "response",
        help="unsteady frequency response c_l(omega), c_m(omega) to plunge or pitch",
        description="Solve the steady flow, linearise the unsteady full potential about it (equation 7 of the "
        "paper) and solve it at each reduced frequency omega_bar = omega c / V. Coefficients are complex "
        "amplitudes per unit motion (plunge h/c positive down, pitch per radian nose-up about --axis), time "
        "factor exp(+j omega t); c_l positive up, c_m positive nose-up about the pitch axis.",
        epilog="Exit codes: 0 ok, 2 bad input, 3 Newton's method did not converge (steady flow).",
    )
    _add_case_arguments(rs)
    rs.add_argument("--motion", required=True, metavar="pitch|plunge",
                    help="pitch (per radian, nose-up about --axis) or plunge (per unit h/c, positive down)")
    rs.add_argument("--axis", type=float, default=0.25, metavar="X",
                    help="pitch axis and moment reference, chords from the leading edge (default 0.25)")
    rs.add_argument("--omega", required=True, metavar="SPEC",
                    help="reduced frequencies omega c / V >= 0: start:stop:count (inclusive, e.g. 0:2:41) or a "
                    "comma list (e.g. 0.1,0.5,1)")
    rs.add_argument("--json", action="store_true",
                    help="print one JSON object (the response, its timings and the case) on stdout")
    rom_cli.add_response_options(rs, RESPONSE_METHODS)
    rs.set_defaults(func=cmd_response)
    rom_cli.add_eigen_parser(sub, _add_case_arguments)
    from explorer import flutter_cli  # eigenfoil flutter / boundary (core/aeroelastic.py, core/boundary.py)

    flutter_cli.add_subcommands(sub, _add_case_arguments)
    from explorer import record_cli  # eigenfoil record / view: Rerun recordings (explorer/recording.py)

    record_cli.add_subcommands(sub)
    from explorer import explore_cli  # eigenfoil explore: the browser explorer (explorer/app.py)

    explore_cli.add_subcommand(sub, InputError)
    return parser


def _add_case_arguments(p: argparse.ArgumentParser) -> None:
    """The options of a steady flow case, shared by every subcommand that solves one."""
    p.add_argument(
        "--airfoil", required=True, metavar="NAME|FILE",
        help="naca0012 (any NACA 4-digit code, '-closed' for a closed trailing edge), naca64a010, "
        "naca64a010-tr903, mbba3, or a Selig/Lednicer coordinate file",
    )
    p.add_argument("--mach", required=True, type=float, metavar="M", help="free-stream Mach number, 0 < M < 1")
    p.add_argument("--alpha", required=True, type=float, metavar="DEG",
                   help="angle of attack in degrees (positive nose-up), |alpha| <= 15")
    p.add_argument("--grid", default="129x51", metavar="NIxNJ",
                   help="O-grid nodes around x nodes outward (default 129x51, as in the paper)")
    p.add_argument("--radius", type=float, default=10.0, metavar="R",
                   help=f"outer-boundary radius in chords, 2 <= R <= {MAX_RADIUS:g} (default 10)")
    p.add_argument("--max-iter", type=int, default=None, metavar="N",
                   help="at most N Newton steps per Mach-continuation stage (default: the solver's, 40)")


# --------------------------------------------------------------------------------------------------------------
# Input checks


def _finite(name: str, value: float) -> float:
    if not math.isfinite(value):
        raise InputError(f"argument {name}: must be a finite number, got {value}")
    return value


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


@dataclass(frozen=True)
class _Case:
    """A checked steady flow case: the airfoil, its grid and the flow condition."""

    foil: object  # core.geometry.Airfoil
    grid: object  # core.grid.OGrid
    mach: float
    alpha: float
    max_iter: int | None

    def describe(self) -> str:
        ni, nj = self.grid.shape
        return f"{self.foil.name} at M = {self.mach:g}, alpha = {self.alpha:g} deg on {ni}x{nj}"


def _case(args: argparse.Namespace) -> _Case:
    """Check the options of :func:`_add_case_arguments` and build the grid; InputError for any bad value."""
    from core.geometry import AirfoilError
    from core.grid import GridError, make_ogrid, parse_grid
    from core.steady import FlowCondition

    mach = _finite("--mach", args.mach)
    alpha = _finite("--alpha", args.alpha)
    radius = _finite("--radius", args.radius)
    if radius > MAX_RADIUS:
        raise InputError(f"argument --radius: at most {MAX_RADIUS:g} chords, got {radius:g}")
    if args.max_iter is not None and args.max_iter < 1:
        raise InputError(f"argument --max-iter: must be a positive integer, got {args.max_iter}")
    try:
        FlowCondition(mach, alpha)  # the solver's own checks of M and alpha, before any work is done
        ni, nj = parse_grid(args.grid)
        foil = _airfoil(args.airfoil)
        grid = make_ogrid(foil, ni, nj, radius)
    except (AirfoilError, GridError, ValueError) as exc:
        raise InputError(_one_line(exc)) from None
    return _Case(foil, grid, mach, alpha, args.max_iter)


def _motion(args: argparse.Namespace) -> tuple[str, float]:
    """The checked --motion and --axis."""
    from core.unsteady import Motion

    axis = _finite("--axis", args.axis)
    if abs(axis) > MAX_AXIS:
        raise InputError(f"argument --axis: at most {MAX_AXIS:g} chords from the leading edge, got {axis:g}")
    try:
        mo = Motion(args.motion, axis)
    except ValueError as exc:
        raise InputError(f"argument --motion: {_one_line(exc)}") from None
    return mo.kind, mo.axis


def parse_omega(spec: str):
    """Reduced frequencies from ``start:stop:count`` (inclusive, as numpy.linspace: count 1 gives start) or a comma
    list ``w1,w2,...``; InputError unless a well-formed spec of 1..MAX_FREQUENCIES finite values >= 0."""
    import numpy as np
    from core.unsteady import check_frequencies

    malformed = InputError(f"argument --omega: expected start:stop:count (e.g. 0:2:41) or a comma list of "
                           f"numbers (e.g. 0.1,0.5,1), got {spec!r}")
    parts = spec.split(":")
    try:
        if len(parts) == 3:
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
        elif len(parts) == 1:
            values = [float(v) for v in spec.split(",")]
            count = len(values)
        else:
            raise malformed
    except ValueError:
        raise malformed from None
    if count < 1:
        raise InputError(f"argument --omega: the count of start:stop:count must be at least 1, got {count}")
    if count > MAX_FREQUENCIES:
        raise InputError(f"argument --omega: at most {MAX_FREQUENCIES} frequencies, got {count}")
    try:
        if len(parts) == 3:
            check_frequencies([start, stop])  # both ends, also where count = 1 drops stop
            values = np.linspace(start, stop, count)
        return check_frequencies(values)
    except ValueError as exc:
        raise InputError(f"argument --omega: {_one_line(exc)}") from None


# --------------------------------------------------------------------------------------------------------------
# Output


def _plain(value):
    """Recursively turn numpy scalars/arrays and tuples into JSON-ready Python objects; non-finite floats -> None."""
    import numpy as np  # here, not at the top: --help and usage errors need no numpy
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _num(value: float, spec: str) -> str:
    """format(value, spec) without a '-0.000'."""
    text = format(value, spec)
    return format(0.0, spec) if float(text) == 0.0 else text


class _Progress:
    """One-line, self-overwriting progress display on a terminal (Newton steps, then any later stages)."""

    BAR = 24  # characters of the frequency bar

    def __init__(self, stream: TextIO):
        self.stream = stream
        self.shown = False
        try:
            self.width = os.get_terminal_size(stream.fileno()).columns or 80  # 0: size unknown
        except (AttributeError, ValueError, OSError):
            self.width = 80
        self.width = max(self.width, 20)

    def show(self, line: str) -> None:
        self.stream.write("\r" + line[: self.width - 1] + "\033[K")  # never wrap, or '\r' cannot overwrite it
        self.stream.flush()
        self.shown = True

    def __call__(self, step) -> None:
        """The Newton callback of solve_steady."""
        self.show(f"Newton step {step.iteration:3d}  M = {step.mach:.4f}  residual {step.residual:.2e}  "
                  f"step length {step.step_length:.3g}  supersonic elements {step.supersonic_elements}")

    def frequencies(self, omega):
        """A progress(k, n) callback for a frequency sweep over ``omega``: called after frequency k of n."""

        def progress(k: int, n: int) -> None:
            done = round(self.BAR * k / n)
            self.show(f"frequency {k:{len(str(n))}d}/{n} [{'#' * done}{'.' * (self.BAR - done)}]  "
                      f"omega = {omega[k - 1]:.4g}")

        return progress

    def clear(self) -> None:
        if self.shown:
            self.stream.write("\r\033[K")
            self.stream.flush()
            self.shown = False


@contextmanager
def _progress(args: argparse.Namespace, stderr: TextIO):
    """A _Progress on stderr if it is a terminal (and the output is not --json), else None; cleared on exit."""
    progress = _Progress(stderr) if not args.json and _isatty(stderr) else None
    try:
        yield progress
    finally:  # leave the terminal line clean, whatever happened
        if progress:
            progress.clear()


def format_steady(airfoil: str, s: dict) -> str:
    ni, nj = s["grid"]
    lines = [
        f"airfoil   {airfoil}",
        f"grid      {ni}x{nj} O-grid, outer radius {s['radius']:g} chords, {s['n_unknowns']} unknowns",
        f"flow      M = {s['mach']:g}, alpha = {s['alpha']:g} deg",
        f"c_l       {_num(s['cl'], '.4f')} (surface pressure)   {_num(s['cl_circulation'], '.4f')} "
        "(circulation, 2 Gamma)",
        f"c_d       {_num(s['cd'], '.5f')} (pressure drag)",
        f"c_m c/4   {_num(s['cm'], '.4f')} (nose-up positive)",
        f"max Mach  {s['max_mach']:.4f}",
    ]
    shocks = s["shocks"]
    if not shocks:
        lines.append("shocks    none")
    for k, sh in enumerate(shocks):
        lines.append(("shocks    " if k == 0 else "          ") + f"{sh['surface']:<5} x/c = {sh['x']:.3f}   "
                     f"(M ahead {sh['mach_ahead']:.3f}, {sh['cells']} cells)")
    lines.append(f"Newton    {s['iterations']} steps, residual {s['residual']:.2e}, {s['seconds']:.2f} s")
    return "\n".join(lines)


RESPONSE_COLUMNS = ("omega", "Re cl", "Im cl", "|cl|", "phase deg", "Re cm", "Im cm")


def format_linearised_case(r: dict) -> list[str]:
    """The airfoil, grid and flow lines of a result about a linearised case (response, eigen)."""
    ni, nj = r["grid"]
    return [
        f"airfoil   {r['airfoil']}",
        f"grid      {ni}x{nj} O-grid, outer radius {r['radius']:g} chords, {r['n_unknowns']} unknowns "
        "(linearised system)",
        f"flow      M = {r['mach']:g}, alpha = {r['alpha']:g} deg (steady solve {r['steady_seconds']:.2f} s, "
        f"linearise {r['linearise_seconds']:.2f} s)",
    ]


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
        cl, cm = _complex(cl), _complex(cm)
        row = (w, cl.real, cl.imag, abs(cl), math.degrees(math.atan2(cl.imag, cl.real)), cm.real, cm.imag)
        lines.append(" ".join(_num(v, ">10.2f" if k == 4 else ">10.4f") for k, v in enumerate(row)))
    if r.get("saved_model"):
        lines += ["", f"model     saved to {r['saved_model']} ({r['states']} states; "
                  "core.rom.load_model reads it)"]
    c = r.get("check")
    if c:
        k = len(c["omega"])
        lines += ["", f"check     the model against direct solutions at {k} frequenc{'y' if k == 1 else 'ies'} "
                  f"({c['seconds']:.2f} s): max error {100 * c['max_error']:.3g}%",
                  f"          |y_rom - y| / max(|y|, {c['floor']:g} max |y|), per frequency:",
                  f"{'omega':>10} {'c_l error':>10} {'c_m error':>10}", " ".join("-" * 10 for _ in range(3))]
        for w, el, em in zip(c["omega"], c["cl_error"], c["cm_error"]):
            lines.append(f"{_num(w, '>10.4f')} {100 * el:>9.3g}% {100 * em:>9.3g}%")
    return "\n".join(lines)


def _complex(pair) -> complex:
    """complex from a JSON [re, im] pair (None, a non-finite value in JSON, as NaN)."""
    re, im = (math.nan if v is None else v for v in pair)
    return complex(re, im)


# --------------------------------------------------------------------------------------------------------------
# Commands


def _solve(case: _Case, progress) -> "core.steady.SteadyFlow":
    """solve_steady for the case; NoConvergence (the one-line message of exit 3) if Newton's method fails."""
    from core.steady import ConvergenceError, solve_steady

    options = {} if case.max_iter is None else {"max_iter": case.max_iter}
    try:
        return solve_steady(case.grid, case.mach, case.alpha, callback=progress, **options)
    except ConvergenceError as exc:
        steps = len(exc.history)
        raise NoConvergence(
            f"Newton's method did not converge for {case.describe()}: last scaled residual {exc.residual:.3e} "
            f"after {steps} Newton step{'' if steps == 1 else 's'}; {convergence_hint(exc)}"
        ) from None


def convergence_hint(exc) -> str:
    """What to try after a core.steady.ConvergenceError, in command-line options: the coarser grid of the grid
    sequence if it converged (a grid of that size has a solution), the flow conditions, the cap on Newton steps."""
    g = getattr(exc, "converged_grid", None)
    coarser = f"--grid {g[0]}x{g[1]} (the grid of every other node converged), " if g is not None else ""
    return f"try {coarser}a lower --mach, a smaller --alpha or a larger --max-iter"


def cmd_steady(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    case = _case(args)
    with _progress(args, stderr) as progress:
        flow = _solve(case, progress)
    summary = _plain(flow.summary())
    if args.json:
        stdout.write(json.dumps({"airfoil": case.foil.name, **summary}, allow_nan=False) + "\n")
    else:
        stdout.write(format_steady(case.foil.name, summary) + "\n")
    stdout.flush()
    return EXIT_OK


def _direct_response(ops, omega, motion: str, progress):
    """One sparse LU of (7) per frequency (core.unsteady.frequency_response)."""
    from core.unsteady import frequency_response

    return frequency_response(ops, omega, motions=(motion,), progress=progress)[motion]


#: How ``response`` solves (7): name (the ``--method`` choice) -> function(ops, omega, motion, progress, **options)
#: returning a core.unsteady.FrequencyResponse; progress(k, n) is None or is called after each frequency; options
#: from rom_cli.response_options (none for direct).
RESPONSE_METHODS = {"direct": _direct_response,
                    "eigen": lambda *a, **o: rom_cli.rom_response(*a, method="eigen", **o),
                    "arnoldi": lambda *a, **o: rom_cli.rom_response(*a, method="arnoldi", **o)}


def cmd_response(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    from core.eigenmodes import blas_threads
    from core.unsteady import linearise

    motion, axis = _motion(args)
    omega = parse_omega(args.omega)
    solve_response = RESPONSE_METHODS[args.method]
    options = rom_cli.response_options(args)
    case = _case(args)
    # Single-threaded BLAS: the work is sparse LUs and many small dense products, which threaded OpenBLAS makes no
    # faster on an idle machine and 10-100 times slower on a busy one (see core.eigenmodes.blas_threads).
    with _progress(args, stderr) as progress, blas_threads(1):
        flow = _solve(case, progress)
        if progress:
            progress.show(f"linearising about the steady flow ({flow.n_unknowns} steady unknowns)")
        ops = linearise(flow, axis)
        with rom_cli.warnings_to(stderr):
            response = solve_response(ops, omega, motion, progress.frequencies(omega) if progress else None,
                                      **options)
    result = _plain({
        "airfoil": case.foil.name, "mach": flow.mach, "alpha": flow.alpha_deg, **response.to_json(),
        "steady_seconds": flow.seconds, "linearise_seconds": ops.seconds, "n_unknowns": ops.size,
        "grid": list(flow.grid.shape), "radius": flow.grid.radius,
    })
    if options.get("save_model") is not None:
        result["saved_model"] = str(rom_cli.save_model(options["save_model"], response, result, _version()))
    if args.json:
        stdout.write(json.dumps(result, allow_nan=False) + "\n")
    else:
        stdout.write(format_response(result) + "\n")
    stdout.flush()
    return EXIT_OK


def _airfoil(spec: str):
    """load_airfoil, except that a spec that looks like a path is read as a file (so a missing file says so)."""
    from core.geometry import load_airfoil, read_coordinates

    path = Path(spec).expanduser()
    if ("/" in spec or "\\" in spec or path.suffix) and not path.is_file():
        return read_coordinates(path)  # raises AirfoilError: not found / is a directory
    return load_airfoil(spec)


def _isatty(stream: TextIO) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


def main(argv: Sequence[str] | None = None, stdout: TextIO | None = None, stderr: TextIO | None = None) -> int:
    """Run the command line; returns the exit code (see the module docstring)."""
    stdout = sys.stdout if stdout is None else stdout
    stderr = sys.stderr if stderr is None else stderr
    parser = build_parser()
    try:
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # --help / --version
            return exc.code if isinstance(exc.code, int) else EXIT_OK
        return args.func(args, stdout, stderr)
    except InputError as exc:
        stderr.write(f"{PROG}: error: {_one_line(exc)}\n")
        return EXIT_USAGE
    except NoConvergence as exc:
        stderr.write(f"{PROG}: error: {_one_line(exc)}\n")
        return EXIT_NO_CONVERGENCE
    except KeyboardInterrupt:
        stderr.write(f"\n{PROG}: interrupted\n")
        return EXIT_INTERRUPTED
