"""``eigenfoil record``: one aeroelastic case recorded to a Rerun recording (.rrd).

    eigenfoil record --airfoil A --mach M --alpha DEG [--grid 129x51] [--radius 10] [--max-iter N]
        [--structure isogai-a] [--a V --x-alpha V --r-alpha2 V --mu V --omega-ratio V] [--states 121]
        [--shift RE,IM|auto] [--u-max U] [--circle 0,0.5,0.8 | --box X0,X1,Y0,Y1 | --count N] [--eigen-shift RE,IM]
        [--corrections 5] [--omega 0:2:41] [--modes 6] [--phases 16] -o recordings/NAME.rrd
        [--serve [--port 9090] [--grpc-port 9876]]

runs one aeroelastic case (core.flutter_case.run_case: steady flow, operators about the elastic axis, Arnoldi-Ritz
ROM, root locus, flutter), the eigenmodes in the region (core.eigenmodes.eigenmodes), an eigenmode ROM from them
(core.airfoil_rom.eigen) and the direct frequency response (core.unsteady.frequency_response), and records
everything to NAME.rrd (written atomically; the entity tree is in explorer/recording.py). The structure and ROM
options are those of ``eigenfoil flutter``, the region options those of ``eigenfoil eigen``; ``--eigen-shift`` (once
``--sigma``, still accepted) is the shift of the eigenvalue search. With ``--serve`` every result is also streamed
as it is computed to a Rerun web viewer on 127.0.0.1, whose address is printed first; it serves until Ctrl-C.
On a terminal a progress line on stderr follows every stage (Newton steps, linearisation, Arnoldi-Ritz model, root
locus, eigenmodes, responses, writing; for ``record boundary`` the point too); stdout has the results only (the
summary line, and one line per Mach point of a sweep).

Exit codes as the rest of the CLI: 0 ok, 2 bad input (one line on stderr, nothing written: no file under the final
name and no temporary file), 3 no convergence, 130 interrupted (nothing written).
"""
from __future__ import annotations

import argparse
import time
from dataclasses import replace
from typing import TextIO

from eigenfoil.core.conventions import EIGEN_FAR_FIELD, FAR_FIELDS

from .common import (
    EXIT_OK,
    InputError,
    add_far_field_argument,
    add_port_arguments,
    add_region_arguments,
    add_rom_arguments,
    add_shock_model_argument,
    add_structure_arguments,
    flow_case,
    no_convergence,
    one_line,
    parse_omega,
    parse_region,
    parse_shift,
    progress_line,
    rom_options,
    say,
    sigterm_as_interrupt,
    typical_section,
)
from .guards import check_output_file, count_for_grid, far_field_for, states_for_grid, warn_unresolved

DEFAULT_CIRCLE = (0.0, 0.5, 0.8)  # ROM1 of the paper: the eigenvalues within 0.8 of 0.5j


DEFAULT_OMEGA = "0:2:41"
MAX_MODES = 64
MAX_PHASES = 360


NAME = "record"
HELP = "record a case (flow, eigenmodes, responses, root locus) to a Rerun .rrd file"
DESCRIPTION = """Run one aeroelastic case and record its results to a Rerun recording (.rrd): grid, local Mach
number, surface Cp, Newton history, eigenvalues (with region and shift), eigenmode shapes, frequency responses
(direct against the eigenmode and Arnoldi-Ritz models), root locus and flutter point, and a text panel with
parameters, versions and timings. Open it with 'eigenfoil view FILE.rrd'."""
EPILOG = "Exit codes: 0 ok, 2 bad input, 3 Newton's method did not converge."


def add_parser(sub) -> None:
    """Register ``record`` and ``record boundary`` on the subparsers ``sub``."""
    rec = sub.add_parser(NAME, help=HELP, description=DESCRIPTION, epilog=EPILOG)
    _add_record_arguments(rec, required=False)
    rec.set_defaults(func=cmd_record)
    _add_boundary_parser(rec.add_subparsers(dest="record_kind", metavar="[boundary]", required=False))


def _add_record_arguments(p, required: bool, boundary: bool = False) -> None:
    p.add_argument("--airfoil", metavar="NAME|FILE",
                   help="naca0012 (any NACA 4-digit code), naca64a010, naca64a010-tr903, mbba3, or a coordinate file")
    if not boundary:
        p.add_argument("--mach", type=float, metavar="M", help="free-stream Mach number, 0 < M < 1")
    p.add_argument("--alpha", type=float, metavar="DEG", help="angle of attack in degrees (positive nose-up)")
    p.add_argument("--grid", default="129x51", metavar="NIxNJ", help="O-grid nodes around x outward (default 129x51)")
    p.add_argument("--radius", type=float, default=10.0, metavar="R", help="outer radius in chords (default 10)")
    p.add_argument("--max-iter", type=int, default=None, metavar="N", help="Newton steps per continuation stage")
    add_shock_model_argument(p)
    add_far_field_argument(p, None, f"default {FAR_FIELDS[0]}, as every command; the eigenmodes of a region cannot be "
                           f"found among the layer's own modes, so without --far-field they are computed on the "
                           f"{EIGEN_FAR_FIELD} far field, said in one note line"
                           + ("; --no-eigenmodes keeps the layer" if boundary else ""))
    add_structure_arguments(p)
    add_rom_arguments(p)
    add_region_arguments(p, required=False, with_count=True)
    p.add_argument("--eigen-shift", "--sigma", dest="sigma", default=None, metavar="RE,IM",
                   help="shift of the eigenvalue search (and of the eigenmode ROM) (default: the centre of the circle "
                   "or box, 0 for --count); without a region: --circle 0,0.5,0.8 (the paper's ROM1). --sigma is the "
                   "older spelling")
    if boundary:
        p.add_argument("--mach", metavar="SPEC",
                       help="Mach numbers: start:stop:count (inclusive, the count an integer >= 2: 0.5:0.85:15 is 0.5, "
                       "0.525, ..., 0.85) or a comma list")
        p.add_argument("--no-eigenmodes", action="store_true",
                       help="skip the eigenvalues of the full linearised system at each point (the Ritz values of "
                       "the reduced-order model are recorded anyway)")
    else:
        p.add_argument("--corrections", type=int, default=5, metavar="NC",
                       help="static corrections of the eigenmode ROM (default 5)")
        p.add_argument("--omega", default=DEFAULT_OMEGA, metavar="SPEC",
                       help="reduced frequencies of the responses, start:stop:count or a list (default "
                       f"{DEFAULT_OMEGA})")
        p.add_argument("--modes", type=int, default=6, metavar="N",
                       help="eigenmodes recorded, nearest the shift first (default 6)")
        p.add_argument("--phases", type=int, default=16, metavar="P",
                       help="phase steps of each animated mode over one period (default 16)")
    p.add_argument("-o", "--output", metavar="FILE.rrd", help="the recording to write (its folder must exist)")
    p.add_argument("--force", action="store_true", help="replace the recording if the file exists (without it an "
                   "existing file is refused)")
    p.add_argument("--serve", action="store_true",
                   help="also stream to a Rerun web viewer on 127.0.0.1 while computing; serve until Ctrl-C")
    add_port_arguments(p)


def _region(args):
    """--circle/--box/--count, default the paper's ROM1 circle."""
    from eigenfoil.core.eigenmodes import circle

    region = parse_region(args)
    return circle(*DEFAULT_CIRCLE) if region is None else region


def _sigma(text: str) -> complex:
    """The --eigen-shift RE,IM."""
    try:
        return parse_shift(text)
    except InputError as exc:
        raise InputError(str(exc).replace("--shift", "--eigen-shift")) from None


def _required(args, names) -> None:
    missing = [f"--{n.replace('_', '-')}" for n in names if getattr(args, n, None) is None]
    if missing:
        raise InputError(f"the following arguments are required: {', '.join(missing)} (see 'eigenfoil record --help')")


def _check_common(args):
    """Checks shared by record and record boundary; returns (section, states, shift, u_max, output path)."""
    from .. import recording as R

    section = typical_section(args)
    if section.damping_h or section.damping_alpha:
        raise InputError("the root locus needs an undamped section")
    states, shift, u_max = rom_options(args, section)
    try:
        out = R.check_output_path(args.output)
    except R.RecordingError as exc:
        raise InputError(f"argument -o/--output: {exc}") from None
    check_output_file(args.output, "-o/--output")
    if out.exists() and not args.force:
        raise InputError(f"argument -o/--output: {args.output} exists; --force replaces it, or write to another file")
    if args.serve:
        for name, port in (("--port", args.port), ("--grpc-port", args.grpc_port)):
            if not 1 <= port <= 65535:
                raise InputError(f"argument {name}: must be 1..65535, got {port}")
        if args.port == args.grpc_port:
            raise InputError("arguments --port and --grpc-port must differ")
    return section, states, shift, u_max, out


def _structure_text(args, section) -> str:
    return (f"{args.structure} (a {section.a:g}, x_alpha {section.x_alpha:g}, r_alpha^2 {section.r_alpha2:g}, "
            f"mu {section.mu:g}, omega_h/omega_alpha {section.omega_ratio:g}); elastic axis x/c "
            f"{section.elastic_axis:g} (pitch axis of the responses and of c_m)")


def _mb(path) -> float:
    return path.stat().st_size / 1e6


def cmd_record(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    """Run ``eigenfoil record``: check the options, then record one aeroelastic case; returns the exit code."""
    import numpy as np
    from eigenfoil.core.aeroelastic import u_bar_grid

    from .. import recording as R

    _required(args, ("airfoil", "mach", "alpha", "output"))
    section, states, shift, u_max, out = _check_common(args)
    u_bar = u_bar_grid(section, u_max)
    region = _region(args)
    sigma = None if args.sigma is None else _sigma(args.sigma)
    if args.corrections < 0:
        raise InputError(f"argument --corrections: must be >= 0, got {args.corrections}")
    if not 0 <= args.modes <= MAX_MODES:
        raise InputError(f"argument --modes: must be 0..{MAX_MODES}, got {args.modes}")
    if not 1 <= args.phases <= MAX_PHASES:
        raise InputError(f"argument --phases: must be 1..{MAX_PHASES}, got {args.phases}")
    omega = parse_omega(args.omega)
    if np.unique(np.round(R.TIMELINE_SCALE * omega)).size != omega.size:
        raise InputError(f"argument --omega: frequencies must differ by at least 1/{R.TIMELINE_SCALE}")
    case_in = flow_case(args)  # checks M, alpha, grid, radius, airfoil; builds the grid once (a cheap check)
    states_for_grid(states, *case_in.grid.shape)
    count_for_grid(args, *case_in.grid.shape)
    case_in = replace(case_in, far_field=far_field_for(args, stderr, eigen_search=True))
    warn_unresolved(omega, case_in.grid, stderr)

    t_start = time.perf_counter()
    with sigterm_as_interrupt():
        return _record(args, stdout, stderr, out, section, states, shift, u_bar, region, sigma, omega, case_in,
                       t_start)


def _record(args, stdout, stderr, out, section, states, shift, u_bar, region, sigma, omega, case_in, t_start) -> int:
    """Compute and record one case, with a progress line on stderr if it is a terminal (every stage: Newton steps,
    linearisation, Arnoldi-Ritz model, root locus, eigenmodes, responses, writing); then the one summary line."""
    import numpy as np
    from eigenfoil.core import airfoil_rom
    from eigenfoil.core.eigenmodes import blas_threads, eigenmodes
    from eigenfoil.core.flutter_case import run_case
    from eigenfoil.core.steady import ConvergenceError
    from eigenfoil.core.unsteady import frequency_response

    from .. import recording as R
    from ..blueprint import bounds_of, case_blueprint

    viewer = None
    clock = R.Clock()
    try:
        viewer = _start_viewer(args, stdout)
        modes_planned = list(range(args.modes))
        bp = case_blueprint(modes=modes_planned)
        try:
            recording = R.Recording(out, grpc_url=viewer.grpc_url if viewer else None, blueprint=bp)
        except R.RecordingError as exc:
            raise InputError(f"argument -o/--output: {exc}") from None
        try:
            rf = recording.open()
        except R.RecordingError as exc:
            raise InputError(f"argument -o/--output: {exc}") from None
        with progress_line(args, stderr) as progress, recording, blas_threads(1):
            rec = rf.rec
            note = progress.show if progress else _quiet
            newton = R.NewtonLogger(rec, chain=progress)
            steady_options = {"callback": newton, "shock_model": case_in.shock_model}
            if args.max_iter is not None:
                steady_options["max_iter"] = args.max_iter
            ni, nj = case_in.grid.shape
            try:
                case = run_case(case_in.foil, case_in.mach, case_in.alpha, grid_object=case_in.grid,
                                section=section, states=states, shift=shift, u_bar=u_bar,
                                progress=progress.stage if progress else None, steady_options=steady_options,
                                far_field=case_in.far_field)
            except ConvergenceError as exc:
                raise no_convergence(case_in, exc) from None
            except ValueError as exc:
                raise InputError(one_line(exc)) from None
            flow, ops = case.steady, case.ops
            note("recording the grid and the steady flow")
            clock(R.log_grid, rec, flow.grid)
            clock(R.log_steady, rec, flow)
            clock(R.log_newton_plot, rec, flow.history)

            timings = {f"run_case: {k}": v for k, v in case.timings.items()}
            t0 = time.perf_counter()
            note(f"eigenmodes in {region.describe()}")
            spectrum = eigenmodes(ops.pencil, region=region, sigma=sigma, left=True,
                                  callback=R.KrylovLogger(rec, chain=progress.krylov if progress else None))
            timings["eigenmodes"] = time.perf_counter() - t0
            ritz = case.rom.info.get("ritz")
            note(f"recording {len(spectrum)} eigenvalues and {min(args.modes, len(spectrum))} mode shapes")
            clock(R.log_spectrum, rec, spectrum, ritz=ritz)
            picked = clock(R.log_modes, rec, ops, spectrum, args.modes, args.phases)

            t0 = time.perf_counter()
            responses = {"direct": {}, "eigenmode": {}, "arnoldi": {}}
            direct = frequency_response(ops, omega, progress=progress.frequencies(omega) if progress else None)
            timings["direct response"] = time.perf_counter() - t0
            for m in R.MOTIONS:
                responses["direct"][m] = (direct[m].cl, direct[m].cm)
            emodel, emodel_note = None, "none (no eigenvalues in the region)"
            if len(spectrum):
                t0 = time.perf_counter()
                note(f"eigenmode model: {len(spectrum)} modes and {args.corrections} static corrections")
                try:
                    emodel = airfoil_rom.eigen(ops, spec=spectrum, corrections=args.corrections).model
                except ValueError as exc:  # e.g. left vectors missing for some eigenvalues
                    emodel_note = f"not built: {one_line(exc)}"
                else:
                    ye = emodel.outputs(omega)
                    timings["eigenmode ROM"] = time.perf_counter() - t0
                    for k, m in enumerate(R.MOTIONS):
                        responses["eigenmode"][m] = (ye[:, 0, k], ye[:, 1, k])
            if emodel is None:
                del responses["eigenmode"]
            ya = case.rom.outputs(omega)
            for k, m in enumerate(R.MOTIONS):
                responses["arnoldi"][m] = (ya[:, 0, k], ya[:, 1, k])
            note("recording the responses and the root locus")
            clock(R.log_response, rec, omega, responses)
            clock(R.log_locus, rec, case.locus)

            timings["recording (logging so far)"] = clock.seconds
            params = {
                "airfoil": case.airfoil, "Mach": f"{flow.mach:g}", "alpha (deg)": f"{flow.alpha_deg:g}",
                "grid": f"{ni}x{nj}, outer radius {flow.grid.radius:g} chords, {ops.size} unknowns, far field "
                        f"{ops.far_field}",
                "shock model": flow.flow.shock_model,
                "steady": f"c_l {flow.cl:.4f}, c_d {flow.cd:.5f}, c_m(c/4) {flow.cm(0.25):.4f}, max Mach "
                          f"{flow.max_mach:.3f}, {flow.iterations} Newton steps, shocks "
                          + (", ".join(f"{s['surface']} x/c {s['x']:.3f}" for s in flow.shocks) or "none"),
                "Mach colour scale": f"0 (blue) - 1 (white, sonic) - {R.mach_range(flow.max_mach)[1]:g} (red)",
                "structure": _structure_text(args, section),
                "eigenvalues": f"{len(spectrum)} in {region.describe()}, sigma {spectrum.sigma:.4g}, complete "
                               f"{spectrum.complete}",
                "modes recorded": f"{len(picked)} (nearest sigma first), {args.phases} phase steps",
                "eigenmode ROM": (f"{emodel.n_states} states ({len(spectrum)} modes + {args.corrections} static "
                                  f"corrections)" if emodel is not None else emodel_note),
                "Arnoldi-Ritz ROM": f"{case.rom.n_states} states, shift {case.rom.shift:.4g}",
                "frequencies": f"{omega.size} from {omega[0]:g} to {omega[-1]:g}",
                "root locus": f"{case.locus.u_bar.size} u_bar from {case.locus.u_bar[0]:g} to "
                              f"{case.locus.u_bar[-1]:g}, {case.locus.eigenvalues.shape[1]} branches",
                "flutter": case.locus.message,
            }
            clock(R.log_info, rec, R.info_markdown(f"eigenfoil case: {case.airfoil}, M = {flow.mach:g}, alpha = "
                                            f"{flow.alpha_deg:g} deg", params, timings, R.VIEW_NOTES))
            lam_pts = np.concatenate([R.plane(spectrum.eigenvalues), R.plane([spectrum.sigma])])
            ev = case.locus.eigenvalues[:, case.locus.branch_is_structural]
            rf.send_blueprint(case_blueprint(
                modes=picked,
                spectrum_bounds=bounds_of(np.concatenate([lam_pts, R.region_outline(region)])
                                            if R.region_outline(region) is not None else lam_pts),
                locus_bounds=bounds_of(R.plane(ev)) if ev.size else None,
                u_range=(R.sequence_of(case.locus.u_bar[0]), R.sequence_of(case.locus.u_bar[-1])),
                omega_range=(R.sequence_of(omega[0]), R.sequence_of(omega[-1]))))
            note(f"writing {out}")
            path = clock(rf.commit)
        _say_saved(stdout, path, t_start, clock, f"flutter: {case.locus.message}")
        return _serve_until_interrupt(stdout, viewer)
    finally:
        if viewer is not None:
            viewer.stop()


def _quiet(text: str) -> None:
    """The progress notes when stderr is not a terminal: none."""


def _say_saved(stdout, path, t_start, clock, what: str) -> None:
    say(stdout, f"saved {path} ({_mb(path):.2f} MB; {time.perf_counter() - t_start:.1f} s, of which "
                 f"{clock.seconds:.2f} s logging and writing; {what})")


def _serve_until_interrupt(stdout, viewer) -> int:
    """After a saved recording: keep serving the live viewer (if any) until Ctrl-C; the caller stops it."""
    if viewer is not None:
        say(stdout, f"serving {viewer.url} until Ctrl-C")
        try:
            viewer.wait()
        except KeyboardInterrupt:
            pass
    return EXIT_OK


def _start_viewer(args, stdout):
    """The live web viewer of ``--serve`` (None without it); a port problem is bad input."""
    if not args.serve:
        return None
    from ..viewer import ViewerError, WebViewer

    try:
        viewer = WebViewer(args.port, args.grpc_port).start()
    except ViewerError as exc:
        raise InputError(str(exc)) from None
    say(stdout, f"viewer: {viewer.url}")
    return viewer


# ---------------------------------------------------------------------------------------------------------------------
# record boundary


def _add_boundary_parser(kinds) -> None:
    """Register ``record boundary`` on the subparsers of ``record``."""
    bd = kinds.add_parser("boundary", help="record a flutter-boundary sweep over Mach numbers",
                          description="Record a flutter-boundary sweep on a Mach timeline.")
    _add_record_arguments(bd, required=False, boundary=True)
    bd.set_defaults(func=cmd_record_boundary)


def cmd_record_boundary(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    """Run ``eigenfoil record boundary``: check the options, then record the sweep over Mach numbers; exit code."""
    from eigenfoil.core.aeroelastic import u_bar_grid
    from eigenfoil.core.flutter_boundary import BoundarySpec, parse_mach
    from eigenfoil.core.full_potential import check_condition

    _required(args, ("airfoil", "alpha", "mach", "output"))
    section, states, shift, u_max, out = _check_common(args)
    try:
        machs = parse_mach(args.mach)
    except ValueError as exc:
        raise InputError(f"argument --mach: {one_line(exc)}") from None
    region = None if args.no_eigenmodes else _region(args)
    sigma = None if args.sigma is None else _sigma(args.sigma)
    first = argparse.Namespace(**{**vars(args), "mach": float(machs[0])})
    case_in = flow_case(first)  # airfoil, alpha, grid, radius, max-iter
    try:
        check_condition(machs, case_in.alpha)
    except ValueError as exc:
        raise InputError(f"argument --mach: {one_line(exc)}") from None
    states_for_grid(states, *case_in.grid.shape)
    count_for_grid(args, *case_in.grid.shape)
    case_in = replace(case_in, far_field=far_field_for(
        args, stderr, eigen_search=not args.no_eigenmodes,
        keep_layer="--no-eigenmodes keeps the layer, the far field of eigenfoil boundary"))
    bcase = BoundarySpec(case_in.foil, case_in.alpha, section, tuple(case_in.grid.shape), case_in.grid.radius, states,
                         shift, u_max, max_iter=args.max_iter, far_field=case_in.far_field,
                         shock_model=case_in.shock_model)
    u_bar = u_bar_grid(bcase.section, bcase.u_hi, bcase.u_points)  # as core.flutter_boundary.compute_point
    with sigterm_as_interrupt():
        return _record_boundary(args, stdout, stderr, out, bcase, machs, u_bar, region, sigma, time.perf_counter())


def _record_boundary(args, stdout, stderr, out, bcase, machs, u_bar, region, sigma, t_start) -> int:
    """Compute and record the sweep, a progress line on stderr if it is a terminal (the point, its stages, Newton
    steps, eigenmodes), one line per finished point and the summary on stdout."""
    import numpy as np
    from eigenfoil.core.eigenmodes import blas_threads, eigenmodes
    from eigenfoil.core.flutter_boundary import shift_text
    from eigenfoil.core.flutter_case import DEFAULT_SHIFT, NeighbourStart, run_case
    from eigenfoil.core.steady import ConvergenceError

    from .. import recording as R
    from ..blueprint import boundary_blueprint, bounds_of

    mach_range = (R.sequence_of(machs[0]), R.sequence_of(machs[-1]))
    viewer = None
    clock = R.Clock()
    try:
        viewer = _start_viewer(args, stdout)
        recording = R.Recording(out, grpc_url=viewer.grpc_url if viewer else None,
                                blueprint=boundary_blueprint(mach_range=mach_range))
        try:
            rf = recording.open()
        except R.RecordingError as exc:
            raise InputError(f"argument -o/--output: {exc}") from None
        ni, nj = bcase.grid
        title = (f"eigenfoil flutter boundary: {bcase.airfoil.name}, alpha = {bcase.alpha:g} deg, M = "
                 f"{machs[0]:g} to {machs[-1]:g} ({machs.size} points)")
        params = {
            "airfoil": bcase.airfoil.name, "alpha (deg)": f"{bcase.alpha:g}",
            "Mach numbers": ", ".join(f"{m:g}" for m in machs),
            "grid": f"{ni}x{nj}, outer radius {bcase.radius:g} chords",
            "shock model": bcase.shock_model,
            "structure": _structure_text(args, bcase.section),
            "Arnoldi-Ritz ROM": f"{bcase.states} states, shift {shift_text(bcase.shift)}",
            "root locus": f"{u_bar.size} u_bar from {u_bar[0]:g} to {u_bar[-1]:g}",
            "eigenvalues": "Ritz values only" if region is None else f"{region.describe()} and Ritz values",
        }
        timings = {}
        points, locus_pts = [], []
        with progress_line(args, stderr) as progress, recording, blas_threads(1):
            rec = rf.rec
            clock(R.log_info, rec, R.info_markdown(title, params, timings, BOUNDARY_NOTES))
            grid_logged = False
            newton = R.NewtonLogger(rec, chain=progress)
            opts = {"callback": newton, "shock_model": bcase.shock_model}
            if bcase.max_iter is not None:
                opts["max_iter"] = int(bcase.max_iter)
            start = None  # each point starts from the one before, as core.flutter_boundary's serial sweep
            for i, m in enumerate(machs, 1):
                m = float(m)
                newton.next_point(m)
                stage = ((lambda name, f, at=f"M = {m:g} ({i}/{machs.size}) ": progress.stage(at + name, f))
                         if progress else None)
                t0 = time.perf_counter()
                point = {"mach": m}
                try:
                    case = run_case(bcase.airfoil, m, bcase.alpha, grid=tuple(bcase.grid), radius=bcase.radius,
                                    section=bcase.section, states=bcase.states, shift=bcase.shift, u_bar=u_bar,
                                    progress=stage, steady_options=opts, far_field=bcase.far_field, start=start)
                    start = NeighbourStart.of(case, start)
                except ConvergenceError as exc:
                    start = None
                    case, point["status"], message = None, "no-convergence", one_line(exc)
                except (ValueError, ArithmeticError, np.linalg.LinAlgError, RuntimeError) as exc:
                    start = None
                    case, point["status"], message = None, "error", f"{type(exc).__name__}: {one_line(exc)}"
                spectrum = None
                if case is not None:
                    if not grid_logged:
                        clock(R.log_grid, rec, case.steady.grid)
                        clock(R.log_mesh_topology, rec, "case/steady/mach", case.steady.grid)
                        grid_logged = True
                    message = case.locus.message
                    f = case.flutter
                    point["status"] = "flutter" if f is not None else "no-flutter"
                    if f is not None:
                        point.update(speed_index=f.speed_index, frequency_ratio=f.frequency_ratio,
                                     omega_bar=f.omega_bar, reduced_velocity=f.reduced_velocity)
                    if region is not None:
                        ops = case.ops
                        if progress:
                            progress.show(f"M = {m:g} ({i}/{machs.size}) eigenmodes in {region.describe()}")
                        spectrum = eigenmodes(ops.pencil, region=region, sigma=sigma, left=False,
                                              callback=progress.krylov if progress else None)
                clock(R.log_boundary_point, rec, m, case, spectrum, message)
                if case is not None:
                    ev = case.locus.eigenvalues[:, case.locus.branch_is_structural]
                    locus_pts.append(R.plane(ev))
                points.append(point)
                timings[f"M = {m:g}"] = time.perf_counter() - t0
                if progress:
                    progress.clear()  # the point's line on stdout, below it the next point's progress
                say(stdout, f"M = {m:g}: {message}")
            clock(R.log_boundary, rec, points)
            timings["recording (logging so far)"] = clock.seconds
            timings["total"] = time.perf_counter() - t_start
            clock(R.log_info, rec, R.info_markdown(title, params, timings, BOUNDARY_NOTES))
            spec_pts = (R.region_outline(region) if region is not None and R.region_outline(region) is not None
                        else R.plane((DEFAULT_SHIFT if bcase.shift == "auto" else bcase.shift)
                                      + 1.2 * np.exp(2j * np.pi * np.arange(8) / 8)))
            rf.send_blueprint(boundary_blueprint(
                mach_range=mach_range, spectrum_bounds=bounds_of(spec_pts),
                locus_bounds=bounds_of(np.concatenate(locus_pts)) if locus_pts else None))
            if progress:
                progress.show(f"writing {out}")
            path = clock(rf.commit)
        n_fl = sum(p["status"] == "flutter" for p in points)
        _say_saved(stdout, path, t_start, clock, f"{len(points)} Mach points, {n_fl} with flutter")
        return _serve_until_interrupt(stdout, viewer)
    finally:
        if viewer is not None:
            viewer.stop()


BOUNDARY_NOTES = [
    "Scrub the timeline mach_x1000 (1000 M) to step through the Mach points: the Mach field, -Cp, the eigenvalues "
    "(blue: the full linearised system in the region; orange: the Ritz values of the reduced-order model) and the "
    "root locus of the point at the cursor; 'Point status' says whether it flutters.",
    "The boundary plots show the flutter speed index u_bar/sqrt(mu) and omega/omega_alpha against Mach number; "
    "points without flutter (or whose steady flow did not converge) are gaps.",
    "Root locus in structural units: Im = omega/omega_alpha up, Re = damping rate, coloured by u_bar (violet low, "
    "yellow high); the red dot is the flutter point.",
]

