"""What every command of the ``eigenfoil`` command line shares: the options of a case, the checks that turn bad input
into one-line errors before any work, the progress line on a terminal, JSON output and the exit codes.

Exit codes: 0 success; 2 bad input or usage (one line ``eigenfoil: error: ...`` on stderr, nothing on stdout, nothing
written); 3 Newton's method did not converge (one line naming the last residual, its target and what to try);
130 interrupted.

Conventions (docs/conventions.md): lengths in chords, angles of attack in degrees on the command line, c_l positive up
(normal to the free stream), c_m positive nose-up about the quarter chord (``response``: about the pitch axis).
Unsteady coefficients are complex amplitudes per unit motion (plunge h/c positive down, pitch per radian nose-up) with
time factor exp(+j omega t).

This module, and every command module at module level, imports nothing but the standard library and
eigenfoil.core.conventions: ``eigenfoil --version`` and ``eigenfoil COMMAND --help`` build the whole parser without
numpy, scipy or the numerical core (benchmarks/cli_start.py). The functions that check input or run a command import
what they use where they use it (tests/test_architecture.py allows this in explorer/cli/ only).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import signal
import sys
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Callable, TextIO

from eigenfoil.core.conventions import (
    DEFAULT_STATES,
    EIGEN_FAR_FIELD,
    FAR_FIELDS,
    MIN_STATES,
    SECTION_PRESETS,
    SHOCK_MODEL_HELP,
    SHOCK_MODELS,
    check_states,
    count_range,
)

if TYPE_CHECKING:  # annotations only: the command line starts without the numerical core
    from eigenfoil.core.steady import ConvergenceError, SteadyFlow
    from eigenfoil.core.unsteady import LinearOperators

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


DEFAULT_WEB_PORT = 9090  # the Rerun web viewer (record --serve, view)
DEFAULT_GRPC_PORT = 9876  # its gRPC proxy


class InputError(Exception):
    """Bad user input; str(e) is the one-line message printed after ``eigenfoil: error:``."""


class NoConvergence(Exception):
    """The steady solve did not converge; str(e) is the one-line message printed after ``eigenfoil: error:``."""


#: Largest --states (each is a Krylov vector of length 2N) and --corrections (beyond ~6 round-off takes over).
MAX_STATES = 2000


MAX_CORRECTIONS = 10


MAX_COUNT = 2000


STRUCTURE_OPTIONS = (("a", "a", "elastic axis, semichords aft of mid-chord (x_ea = (1 + a)/2 chords)"),
                     ("x_alpha", "x-alpha", "centre of gravity aft of the elastic axis, semichords"),
                     ("r_alpha2", "r-alpha2", "squared radius of gyration about the elastic axis, semichords^2 (> 0)"),
                     ("mu", "mu", "mass ratio m / (pi rho b^2) (> 0)"),
                     ("omega_ratio", "omega-ratio", "omega_h / omega_alpha (> 0)"))
#: The structural damping of the section: only ``flutter`` takes it (with --method vg: hysteretic damping is defined
#: for harmonic motion only, not for the root locus that ``boundary`` and ``record`` compute).
DAMPING_OPTIONS = (("damping_h", "damping-h", "hysteretic structural damping g_h of plunge (>= 0; --method vg only)"),
                   ("damping_alpha", "damping-alpha", "hysteretic structural damping g_alpha of pitch (>= 0; "
                    "--method vg only)"))


class Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors become one-line InputErrors instead of usage text + sys.exit."""

    def error(self, message: str):  # noqa: D401 (argparse API)
        """Raise InputError with the message and a pointer to --help (argparse would print usage and exit)."""
        raise InputError(f"{message} (see '{self.prog} --help')")


def version() -> str:
    """The installed distribution's version ('unknown (not installed)' when run from a source tree)."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as distribution_version

    try:
        return distribution_version("eigenfoil")
    except PackageNotFoundError:
        return "unknown (not installed)"


class VersionAction(argparse.Action):
    """``--version``: print '<prog> <version>' and exit, looking the version up only then (importlib.metadata is
    slow to import; argparse's own version action needs the text when the parser is built)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="show the program's version number and exit"):
        super().__init__(option_strings=option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        """Print the version line on stdout and exit 0 (as argparse's version action)."""
        sys.stdout.write(f"{parser.prog} {version()}\n")
        sys.stdout.flush()
        parser.exit()


def add_case_arguments(p: argparse.ArgumentParser) -> None:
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
    add_shock_model_argument(p)


def add_shock_model_argument(p: argparse.ArgumentParser) -> None:
    """--shock-model NAME (core.conventions.SHOCK_MODELS) of the steady flow and its linearisation."""
    p.add_argument("--shock-model", default=SHOCK_MODELS[0], choices=SHOCK_MODELS, metavar="|".join(SHOCK_MODELS),
                   help=SHOCK_MODEL_HELP)


FAR_FIELD_HELP = ("far field of the unsteady flow: layer (an absorbing layer beyond the outer circle lets every wave "
                  "out, so the answer does not depend on --radius) or local (the one-way condition on the outer "
                  "circle itself, the paper's)")


def add_far_field_argument(p: argparse.ArgumentParser, default: str | None = FAR_FIELDS[0], note: str = "") -> None:
    """--far-field NAME (core.conventions.FAR_FIELDS), for every command that linearises; ``default`` None: the
    command decides (``note`` says how)."""
    said = note or f"default {default}" + (" (this command computes eigenmodes of a region: the layer's own modes "
                                           "would crowd it)" if default == EIGEN_FAR_FIELD else "")
    p.add_argument("--far-field", default=default, choices=FAR_FIELDS, metavar="|".join(FAR_FIELDS),
                   help=f"{FAR_FIELD_HELP}; {said}")


def finite(name: str, value: float) -> float:
    """``value`` if it is a finite number, else the InputError of option ``name``."""
    if not math.isfinite(value):
        raise InputError(f"argument {name}: must be a finite number, got {value}")
    return value


def add_plot_argument(p: argparse.ArgumentParser, what: str) -> None:
    """``--plot FILE.html|FILE.svg``: a plot file of the result (explorer/plot_files.py)."""
    p.add_argument("--plot", default=None, metavar="FILE.html|FILE.svg",
                   help=f"also write a plot of {what}: .html (self-contained, plotly) or .svg; the folder must exist")


def plot_path(args: argparse.Namespace):
    """The checked path of --plot (None without it); InputError naming the problem, before any work."""
    if getattr(args, "plot", None) is None:
        return None
    from eigenfoil.explorer.plot_files import check_plot_path

    from .guards import check_output_file

    try:
        check_plot_path(args.plot)
    except ValueError as exc:
        raise InputError(f"argument --plot: {one_line(exc)}") from None
    return check_output_file(args.plot, "--plot")  # a folder that cannot be written: refused now, not after the work


def write_plot_file(path, plot) -> None:
    """Write a plot file (atomically); InputError if it cannot be written."""
    from eigenfoil.explorer.plot_files import write_plot

    try:
        write_plot(path, plot)
    except OSError as exc:  # (the temporary file's name is not the user's: say what went wrong with theirs)
        raise InputError(f"argument --plot: cannot write {path}: {exc.strerror or one_line(exc)}") from None


def one_line(exc: BaseException) -> str:
    """An exception's message on one line (its class name if it has none)."""
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


@dataclass(frozen=True)
class FlowCase:
    """A checked steady flow case: the airfoil, its grid and the flow condition."""

    foil: object  # core.geometry.Airfoil
    grid: object  # core.grid.OGrid
    mach: float
    alpha: float
    max_iter: int | None
    far_field: str = FAR_FIELDS[0]  # of the linearised flow
    shock_model: str = SHOCK_MODELS[0]

    def describe(self) -> str:
        """'NAME at M = .., alpha = .. deg on NIxNJ'."""
        ni, nj = self.grid.shape
        return f"{self.foil.name} at M = {self.mach:g}, alpha = {self.alpha:g} deg on {ni}x{nj}"


def flow_case(args: argparse.Namespace) -> FlowCase:
    """Check the options of :func:`add_case_arguments` and build the grid; InputError for any bad value."""
    shock_model = getattr(args, "shock_model", SHOCK_MODELS[0])
    mach = finite("--mach", args.mach)
    alpha = finite("--alpha", args.alpha)
    radius = finite("--radius", args.radius)
    if radius > MAX_RADIUS:
        raise InputError(f"argument --radius: at most {MAX_RADIUS:g} chords, got {radius:g}")
    if args.max_iter is not None and args.max_iter < 1:
        raise InputError(f"argument --max-iter: must be a positive integer, got {args.max_iter}")
    from eigenfoil.core.full_potential import check_condition
    from eigenfoil.core.geometry import AirfoilError
    from eigenfoil.core.grid import GridError, make_ogrid, parse_grid

    try:
        check_condition(mach, alpha)  # the solver's own checks of M and alpha, before any work is done
        ni, nj = parse_grid(args.grid)
        foil = airfoil(args.airfoil)
        grid = make_ogrid(foil, ni, nj, radius)
    except (AirfoilError, GridError, ValueError) as exc:
        raise InputError(one_line(exc)) from None
    return FlowCase(foil, grid, mach, alpha, args.max_iter, getattr(args, "far_field", None) or FAR_FIELDS[0],
                    shock_model)


def check_motion(args: argparse.Namespace) -> tuple[str, float]:
    """The checked --motion and --axis."""
    axis = finite("--axis", args.axis)
    if abs(axis) > MAX_AXIS:
        raise InputError(f"argument --axis: at most {MAX_AXIS:g} chords from the leading edge, got {axis:g}")
    from eigenfoil.core.unsteady import Motion

    try:
        mo = Motion(args.motion, axis)
    except ValueError as exc:
        raise InputError(f"argument --motion: {one_line(exc)}") from None
    return mo.kind, mo.axis


def parse_omega(spec: str):
    """Reduced frequencies from ``start:stop:count`` (inclusive, as numpy.linspace, count an integer >= 2:
    core.conventions.count_range, the reading of --mach too) or a comma list ``w1,w2,...``; InputError unless a
    well-formed spec of 1..MAX_FREQUENCIES finite values >= 0."""
    import numpy as np
    from eigenfoil.core.unsteady import check_frequencies

    parts = spec.split(":")
    try:
        if len(parts) == 3:
            start, stop, count = count_range(spec, MAX_FREQUENCIES, "frequencies")
            check_frequencies([start, stop])
            return check_frequencies(np.linspace(start, stop, count))
        if len(parts) == 1:
            try:
                values = [float(v) for v in spec.split(",")]
            except ValueError:
                values = None
            if values is not None:
                if len(values) > MAX_FREQUENCIES:
                    raise ValueError(f"at most {MAX_FREQUENCIES} frequencies, got {len(values)}")
                return check_frequencies(values)
    except ValueError as exc:
        raise InputError(f"argument --omega: {one_line(exc)}") from None
    raise InputError(f"argument --omega: expected start:stop:count (e.g. 0:2:41) or a comma list of numbers (e.g. "
                     f"0.1,0.5,1), got {spec!r}")


def plain(value):
    """Recursively turn numpy scalars/arrays and tuples into JSON-ready Python objects; non-finite floats -> None."""
    import numpy as np

    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def num(value: float, spec: str) -> str:
    """format(value, spec) without a '-0.000'."""
    text = format(value, spec)
    return format(0.0, spec) if float(text) == 0.0 else text


class Progress:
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
        """Overwrite the progress line with ``line`` (cut to the terminal's width)."""
        self.stream.write("\r" + line[: self.width - 1] + "\033[K")  # never wrap, or '\r' cannot overwrite it
        self.stream.flush()
        self.shown = True

    def __call__(self, step) -> None:
        """The Newton callback of solve_steady."""
        self.show(f"Newton step {step.iteration:3d}  M = {step.mach:.4f}  residual {step.residual:.2e}  "
                  f"step length {step.step_length:.3g}  supersonic elements {step.supersonic_elements}")

    def stage(self, stage: str, fraction: float) -> None:
        """A ``progress(stage, fraction)`` callback (core.flutter_case.run_case): the stage and a bar of its part
        done."""
        self.show(f"{stage:<10} {'#' * round(20 * fraction):<20} {100 * fraction:3.0f}%")

    def krylov(self, p) -> None:
        """An eigenmodes callback (core.eigenmodes): the Krylov round, its stage and the work so far."""
        self.show(f"Krylov round {p.round}: {p.stage}, {p.requested} requested, {p.matvecs} operator applications, "
                  f"{p.seconds:.1f} s")

    def frequencies(self, omega):
        """A progress(k, n) callback for a frequency sweep over ``omega``: called after frequency k of n."""

        def progress(k: int, n: int) -> None:
            done = round(self.BAR * k / n)
            self.show(f"frequency {k:{len(str(n))}d}/{n} [{'#' * done}{'.' * (self.BAR - done)}]  "
                      f"omega = {omega[k - 1]:.4g}")

        return progress

    def clear(self) -> None:
        """Erase the progress line, if one is shown."""
        if self.shown:
            self.stream.write("\r\033[K")
            self.stream.flush()
            self.shown = False


@contextmanager
def progress_line(args: argparse.Namespace, stderr: TextIO):
    """A Progress on stderr if it is a terminal (and the output is not --json), else None; cleared on exit."""
    progress = Progress(stderr) if not getattr(args, "json", False) and isatty(stderr) else None
    try:
        yield progress
    finally:  # leave the terminal line clean, whatever happened
        if progress:
            progress.clear()


def complex_pair(pair) -> complex:
    """complex from a JSON [re, im] pair (None, a non-finite value in JSON, as NaN)."""
    re, im = (math.nan if v is None else v for v in pair)
    return complex(re, im)


def solve(case: FlowCase, progress) -> SteadyFlow:
    """solve_steady for the case; NoConvergence (the one-line message of exit 3) if Newton's method fails."""
    from eigenfoil.core.steady import ConvergenceError, solve_steady

    options = {} if case.max_iter is None else {"max_iter": case.max_iter}
    try:
        return solve_steady(case.grid, case.mach, case.alpha, callback=progress, shock_model=case.shock_model,
                            **options)
    except ConvergenceError as exc:
        raise no_convergence(case, exc) from None


def solve_and_linearise(case: FlowCase, axis: float, progress) -> tuple[SteadyFlow, LinearOperators]:
    """The steady flow of ``case`` (NoConvergence if Newton's method fails) and the full-order model linearised about
    it, pitching about ``axis`` (chords from the leading edge), with the progress line kept up to date."""
    from eigenfoil.core.unsteady import linearise

    flow = solve(case, progress)
    if progress:
        progress.show(f"linearising about the steady flow ({flow.n_unknowns} steady unknowns), pitch axis x/c = "
                      f"{axis:g}")
    return flow, linearise(flow, axis, far_field=case.far_field)


def emit(args: argparse.Namespace, stdout: TextIO, result: dict, text: Callable[[dict], str]) -> int:
    """Print a command's result: one JSON object with --json (non-finite numbers as null), else ``text(result)``;
    returns EXIT_OK."""
    result = plain(result)
    try:
        stdout.write((json.dumps(result, allow_nan=False) if args.json else text(result)) + "\n")
        stdout.flush()
    except (OSError, ValueError, AttributeError) as exc:  # a closed pipe or file, a missing stdout
        raise InputError(f"cannot write the result to standard output ({one_line(exc)})") from None
    return EXIT_OK


def no_convergence(case: FlowCase, exc: ConvergenceError) -> NoConvergence:
    """The one-line error (exit 3) of a steady solve of ``case`` that did not converge: the last scaled residual and
    its target, the Newton steps and what to try. A solve that reached its target on an unphysical state (a
    ConvergenceError too) keeps the solver's own message, which says why."""
    tol = getattr(exc, "tolerance", None)
    if tol is not None and exc.residual <= tol:
        return NoConvergence(f"no physical steady flow for {case.describe()}: {one_line(exc)}")
    steps = len(exc.history)
    target = "" if tol is None else f", target {tol:g}"
    return NoConvergence(
        f"Newton's method did not converge for {case.describe()}: last scaled residual {exc.residual:.3g}{target}, "
        f"after {steps} Newton step{'' if steps == 1 else 's'}; {convergence_hint(exc, getattr(case, 'mach', None))}")


def convergence_hint(exc: ConvergenceError, mach: float | None = None) -> str:
    """What to try after a ConvergenceError, in command-line options: the coarser grid of the grid sequence if it
    converged (a grid of that size has a solution), the flow conditions (a lower Mach number only for a flow at
    ``mach`` above 0.1, or unknown), the cap on Newton steps."""
    g = getattr(exc, "converged_grid", None)
    coarser = f"--grid {g[0]}x{g[1]} (the grid of every other node converged), " if g is not None else ""
    lower = "a lower --mach, " if mach is None or mach > 0.1 else ""  # (below 0.1 the flow is incompressible)
    return f"try {coarser}{lower}a smaller --alpha or a larger --max-iter"


def airfoil(spec: str):
    """The airfoil of --airfoil (core.geometry.load_airfoil: a name or a coordinate file)."""
    from eigenfoil.core.geometry import load_airfoil

    return load_airfoil(spec)


def isatty(stream: TextIO) -> bool:
    """Whether ``stream`` is a terminal (False for streams without isatty)."""
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


def format_linearised_case(r: dict) -> list[str]:
    """The airfoil, grid and flow lines of a result about a linearised case (response, eigen)."""
    ni, nj = r["grid"]
    return [
        f"airfoil   {r['airfoil']}",
        f"grid      {ni}x{nj} O-grid, outer radius {r['radius']:g} chords, {r['n_unknowns']} unknowns "
        f"(linearised system, far field {r.get('far_field', 'layer')})",
        f"flow      M = {r['mach']:g}, alpha = {r['alpha']:g} deg (steady solve {r['steady_seconds']:.2f} s, "
        f"linearise {r['linearise_seconds']:.2f} s)",
    ]


def numbers(name: str, text: str, n: int) -> list[float]:
    """``n`` comma-separated finite numbers of option ``--name``; InputError otherwise."""
    err = InputError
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
    re, im = numbers("shift", text, 2)
    return complex(re, im)


def parse_region(args: argparse.Namespace):
    """The region of --circle, --box or --count (None if none given); InputError if malformed or empty."""
    from eigenfoil.core.airfoil_rom import parse_region as make_region

    for kind, n in (("circle", 3), ("box", 4), ("count", 1)):
        text = getattr(args, kind, None)
        if text is None:
            continue
        if kind == "count":
            try:
                vals = [int(text)]
            except ValueError:
                raise InputError(f"argument --count: expected a positive integer, got {text!r}") from None
            if vals[0] > MAX_COUNT:
                raise InputError(f"argument --count: at most {MAX_COUNT}, got {vals[0]}")
        else:
            vals = numbers(kind, text, n)
        try:
            return make_region(kind, vals)
        except ValueError as exc:
            raise InputError(f"argument --{kind}: {one_line(exc)}") from None
    return None


def add_region_arguments(p: argparse.ArgumentParser, required: bool, with_count: bool) -> None:
    """--circle | --box (| --count): a region of the complex plane of the eigenvalues."""
    grp = p.add_mutually_exclusive_group(required=required)
    grp.add_argument("--circle", metavar="CX,CY,R",
                     help="the eigenvalues with |lambda - (CX + j CY)| <= R (R > 0)")
    grp.add_argument("--box", metavar="X0,X1,Y0,Y1",
                     help="the eigenvalues with X0 <= Re lambda <= X1, Y0 <= Im lambda <= Y1 (write --box=-1,0,0,2 "
                     "when X0 is negative)")
    if with_count:
        grp.add_argument("--count", metavar="N", help="the N eigenvalues nearest the shift")


def add_shift_argument(p: argparse.ArgumentParser, default: str) -> None:
    """--shift RE,IM of a Krylov iteration; ``default`` says what it is when not given."""
    p.add_argument("--shift", metavar="RE,IM",
                   help=f"complex shift s = RE + j IM of the Krylov iteration ({default}; --shift=-0.2,1 when RE is "
                   "negative)")


@contextmanager
def warnings_to(stderr):
    """ROMWarnings (Krylov, validity) as one ``eigenfoil: warning: ...`` line each on stderr (others untouched)."""
    from eigenfoil.core.airfoil_rom import ROMWarning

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
                stderr.write(f"{PROG}: warning: {one_line(w.message)}\n")
            else:
                warnings.showwarning(w.message, w.category, w.filename, w.lineno)


def add_structure_arguments(p, damping: bool = False) -> None:
    """--structure PRESET and one option per parameter of the typical section (STRUCTURE_OPTIONS; with ``damping``,
    for a command with --method vg, DAMPING_OPTIONS too)."""
    p.add_argument("--structure", default="isogai-a", metavar="PRESET",
                   help=f"typical-section preset: {', '.join(SECTION_PRESETS)} (default isogai-a, the paper's case "
                   "A)")
    for attr, opt, text in STRUCTURE_OPTIONS + (DAMPING_OPTIONS if damping else ()):
        p.add_argument(f"--{opt}", dest=f"s_{attr}", type=float, default=None, metavar="V",
                       help=f"{text}; overrides the preset")


def add_rom_arguments(p) -> None:
    """--states, --shift RE,IM|auto and --u-max of the flutter model (the Arnoldi-Ritz root locus)."""
    p.add_argument("--states", type=int, default=None, metavar="K",
                   help=f"Arnoldi-Ritz model size, {MIN_STATES}..{MAX_STATES} (default {DEFAULT_STATES})")
    p.add_argument("--shift", default=None, metavar="RE,IM|auto",
                   help="complex shift of the Arnoldi-Ritz model (default auto: tuned to the flutter frequency, "
                        "0.1 + j omega_f, starting from 0.5,0.5; '--shift=-0.2,1' if RE < 0)")
    p.add_argument("--u-max", type=float, default=None, metavar="U",
                   help="search for flutter up to u_bar = U (default 4 sqrt(mu))")


def typical_section(args):
    """The TypicalSection of --structure with the overrides of its parameter options; InputError if invalid."""
    from eigenfoil.core.typical_section import PRESETS

    if args.structure not in PRESETS:
        raise InputError(f"argument --structure: unknown preset {args.structure!r} (choose from "
                             f"{', '.join(PRESETS)})")
    over = {}
    for attr, opt, _ in STRUCTURE_OPTIONS + DAMPING_OPTIONS:
        v = getattr(args, f"s_{attr}", None)  # (no damping options on every command)
        if v is not None:
            over[attr] = finite(f"--{opt}", v)
    try:
        return replace(PRESETS[args.structure], **over)
    except ValueError as exc:
        msg = str(exc).replace("TypicalSection: ", "")
        for attr, opt, _ in (STRUCTURE_OPTIONS + DAMPING_OPTIONS)[1:]:  # ('a' is only ever reported as non-finite)
            msg = re.sub(rf"\b{attr}\b", f"--{opt}", msg)
        raise InputError(f"structure: {msg}") from None


def rom_options(args, section):
    """(states, shift or 'auto', u_max) of add_rom_arguments, checked; InputError before any work."""
    if getattr(args, "method", "rom") == "rom" and (section.damping_h or section.damping_alpha):
        raise InputError("structural damping (--damping-h, --damping-alpha) needs --method vg: hysteretic "
                             "damping is defined for harmonic motion only, not for the root locus")
    states = states_option(DEFAULT_STATES if args.states is None else args.states)
    shift = "auto" if args.shift in (None, "auto") else parse_shift(args.shift)
    u_max = args.u_max
    if u_max is not None:
        finite("--u-max", u_max)
        if not 0.5 < u_max <= 1e4:
            raise InputError(f"argument --u-max: must lie in 0.5 < U <= 10000 (the search starts at u_bar = "
                                 f"0.5), got {u_max:g}")
    return states, shift, u_max


def states_option(states: int) -> int:
    """A checked --states: MIN_STATES (core.conventions.check_states, with its message) to MAX_STATES; InputError
    otherwise."""
    try:
        check_states(states)
    except ValueError as exc:
        raise InputError(f"argument --states: {one_line(exc)}") from None
    if states > MAX_STATES:
        raise InputError(f"argument --states: at most {MAX_STATES}, got {states}")
    return states


def structure_json(s) -> dict:
    """The parameters of a TypicalSection and its elastic axis, for the JSON of a result."""
    return {"a": s.a, "x_alpha": s.x_alpha, "r_alpha2": s.r_alpha2, "mu": s.mu, "omega_ratio": s.omega_ratio,
            "elastic_axis": s.elastic_axis}


def vg_json(vg, omega, with_branches: bool) -> dict:
    """The V-g keys of a flutter result (``flutter --method vg``, either equations): the flutter point of the
    core.typical_section.VgResult ``vg`` (None values and the message of 'no flutter' when it has none), the
    sampled frequencies ``omega`` and, with ``with_branches``, the tracked branches."""
    found = vg.found
    out = {"flutter": found,
           "message": (f"flutter at u_bar = {vg.reduced_velocity:.5g} (speed index {vg.speed_index:.5g}), "
                       f"omega/omega_alpha = {vg.frequency_ratio:.4g}, omega_bar = {vg.omega_bar:.4g}") if found else
           f"no flutter (g = 0 crossing) for omega_bar in [{min(omega):g}, {max(omega):g}]",
           "reduced_velocity": vg.reduced_velocity if found else None,
           "speed_index": vg.speed_index if found else None,
           "frequency_ratio": vg.frequency_ratio if found else None,
           "omega_bar": vg.omega_bar if found else None, "omega": omega}
    if with_branches:
        out["vg_branches"] = {"omega_bar": vg.branch_omega_bar, "u_bar": vg.branch_u_bar, "g": vg.branch_g,
                              "frequency_ratio": vg.branch_frequency_ratio}
    return out


@contextmanager
def sigterm_as_interrupt():
    """SIGTERM raises KeyboardInterrupt (in the main thread), so that a terminated run still stops its viewer and
    removes its temporary file."""
    def handler(signum, frame):
        raise KeyboardInterrupt

    try:
        old = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def say(stream: TextIO, text: str) -> None:
    """Write one line and flush (the progress of a long command on stdout)."""
    stream.write(text + "\n")
    stream.flush()


def add_port_arguments(p) -> None:
    """--port and --grpc-port of a local Rerun web viewer (127.0.0.1)."""
    p.add_argument("--port", type=int, default=DEFAULT_WEB_PORT, metavar="W",
                   help=f"web viewer port on 127.0.0.1 (default {DEFAULT_WEB_PORT})")
    p.add_argument("--grpc-port", type=int, default=DEFAULT_GRPC_PORT, metavar="G",
                   help=f"gRPC port of the viewer's data proxy on 127.0.0.1 (default {DEFAULT_GRPC_PORT})")

