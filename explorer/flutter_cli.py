"""``eigenfoil flutter`` and ``eigenfoil boundary`` (typical section, equations (24)-(27) and (31)).

* ``eigenfoil flutter --airfoil A --mach M --alpha DEG [--structure isogai-a | --a A --x-alpha X --r-alpha2 R
  --mu MU --omega-ratio W] [--method rom|vg] [--states K] [--shift RE,IM] [--u-max U] [--omega SPEC] [--locus]
  [--json] [--grid 129x51] [--radius 10] [--max-iter N]``: the flutter point of the typical section (preset, with
  any parameter overridden by its option) with the full-potential aerodynamics linearised about the elastic axis.
  ``rom`` (default): the root locus of the Arnoldi-Ritz model coupled to the section (core.case.run_case), crossing
  bisected to 1e-4 in u_bar; ``vg``: the V-g method (31) from the direct frequency response at --omega (default 48
  log-spaced omega_bar from 0.02 to 2), the g = 0 crossing refined by Brent's method with further direct solves.
  JSON: reduced_velocity, speed_index, frequency_ratio, omega_bar (null and ``message`` 'no flutter below
  u_bar = X' when there is none: not an error), method, states, shift, the case and timings; --locus adds u_bar and
  the eigenvalues of every branch (rom) or the V-g branches (vg).
* ``eigenfoil boundary --airfoil A --alpha DEG --mach SPEC -o FILE.csv [--scheduler ADDRESS] [--workers N] ...``:
  the flutter point at each Mach number (SPEC ``start:stop:step``, e.g. 0.5:0.85:0.025, or a comma list), the points
  in parallel on N local worker processes (default 2; 0 = serially in this process) or on an existing Dask cluster
  (--scheduler, or the EIGENFOIL_SCHEDULER environment variable). Each CSV row is written as its point finishes; a
  rerun skips the finished points; a point whose steady flow does not converge says so in its row
  (core/boundary.py). A progress bar on a terminal; a summary (and where the transonic dip bottoms out) on stdout.

Exit codes: 0 ok (also: no flutter in the searched range, or points without convergence in a boundary), 2 bad input
or an unreachable scheduler (one line on stderr, within 10 s; nothing written), 3 the steady flow of ``flutter`` did
not converge.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import time
from pathlib import Path
from typing import TextIO

SCHEDULER_ENV = "EIGENFOIL_SCHEDULER"
DEFAULT_VG_OMEGA = (0.02, 2.0, 48)
STRUCTURE_OPTIONS = (("a", "a", "elastic axis, semichords aft of mid-chord (x_ea = (1 + a)/2 chords)"),
                     ("x_alpha", "x-alpha", "centre of gravity aft of the elastic axis, semichords"),
                     ("r_alpha2", "r-alpha2", "squared radius of gyration about the elastic axis, semichords^2 (> 0)"),
                     ("mu", "mu", "mass ratio m / (pi rho b^2) (> 0)"),
                     ("omega_ratio", "omega-ratio", "omega_h / omega_alpha (> 0)"),
                     ("damping_h", "damping-h", "hysteretic structural damping g_h of plunge (>= 0; --method vg only)"),
                     ("damping_alpha", "damping-alpha", "hysteretic structural damping g_alpha of pitch (>= 0; "
                      "--method vg only)"))
MAX_U_POINTS = 5000


def _cli():
    from explorer import cli

    return cli


def add_subcommands(sub, add_case_arguments) -> None:
    fl = sub.add_parser(
        "flutter",
        help="flutter point of a typical section (root locus of the Arnoldi-Ritz model, or V-g)",
        description="Solve the steady flow, linearise about the elastic axis, couple the aerodynamics to the "
        "typical section (24) and find the flutter point: the lowest reduced velocity u_bar = V/(b omega_alpha) at "
        "which an aeroelastic eigenvalue crosses into Re > 0 (--method rom, equations 25-27) or the structural "
        "damping g needed for neutral motion crosses zero (--method vg, equation 31, from the direct response). "
        "Structure: a preset (--structure), any parameter overridden by its option.",
        epilog="Exit codes: 0 ok (also when there is no flutter below --u-max), 2 bad input, 3 Newton's method "
        "did not converge.",
    )
    add_case_arguments(fl)
    _structure_arguments(fl)
    fl.add_argument("--method", default="rom", choices=("rom", "vg"),
                    help="rom: root locus of the Arnoldi-Ritz model (default); vg: V-g from the direct response")
    _rom_arguments(fl)
    fl.add_argument("--omega", default=None, metavar="SPEC",
                    help="--method vg: reduced frequencies omega_bar, start:stop:count or a list (default 48 "
                    "log-spaced from 0.02 to 2)")
    fl.add_argument("--locus", action="store_true",
                    help="also print/emit the root locus (u_bar and the eigenvalues of every branch) or the V-g "
                    "branches")
    fl.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    fl.set_defaults(func=cmd_flutter)

    bd = sub.add_parser(
        "boundary",
        help="flutter boundary against Mach number, points in parallel (local processes or a Dask cluster)",
        description="Compute the flutter point (--method rom of 'eigenfoil flutter') at each Mach number, in "
        "parallel on local worker processes or on an existing Dask distributed cluster (--scheduler or "
        f"{SCHEDULER_ENV}), appending each CSV row as its point finishes; a rerun skips the finished points.",
        epilog="Exit codes: 0 ok (rows may report no flutter or no convergence), 2 bad input or unreachable "
        "scheduler.",
    )
    bd.add_argument("--airfoil", required=True, metavar="NAME|FILE",
                    help="naca0012 (any NACA 4-digit code), naca64a010, naca64a010-tr903, mbba3, or a coordinate file")
    bd.add_argument("--alpha", required=True, type=float, metavar="DEG", help="angle of attack, degrees")
    bd.add_argument("--mach", required=True, metavar="SPEC",
                    help="Mach numbers: start:stop:step (inclusive, e.g. 0.5:0.85:0.025) or a comma list")
    bd.add_argument("-o", "--output", required=True, metavar="FILE.csv", help="the CSV file (appended; rerun resumes)")
    bd.add_argument("--grid", default="129x51", metavar="NIxNJ", help="O-grid (default 129x51)")
    bd.add_argument("--radius", type=float, default=10.0, metavar="R", help="outer radius in chords (default 10)")
    bd.add_argument("--max-iter", type=int, default=None, metavar="N", help="Newton steps per continuation stage")
    _structure_arguments(bd)
    _rom_arguments(bd)
    bd.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help=f"an existing Dask scheduler, e.g. tcp://10.0.0.5:8786 (default: ${SCHEDULER_ENV}, else "
                    "local worker processes)")
    bd.add_argument("--workers", type=int, default=None, metavar="N",
                    help="local worker processes (default min(2, CPUs)); 0 runs the points serially in this process")
    bd.add_argument("--json", action="store_true", help="print the rows as one JSON object on stdout")
    bd.set_defaults(func=cmd_boundary)


def _structure_arguments(p) -> None:
    from core.typical_section import PRESETS

    p.add_argument("--structure", default="isogai-a", metavar="PRESET",
                   help=f"typical-section preset: {', '.join(PRESETS)} (default isogai-a, the paper's case A)")
    for attr, opt, text in STRUCTURE_OPTIONS:
        p.add_argument(f"--{opt}", dest=f"s_{attr}", type=float, default=None, metavar="V",
                       help=f"{text}; overrides the preset")


def _rom_arguments(p) -> None:
    from core.case import DEFAULT_STATES

    p.add_argument("--states", type=int, default=None, metavar="K",
                   help=f"Arnoldi-Ritz model size (default {DEFAULT_STATES})")
    p.add_argument("--shift", default=None, metavar="RE,IM|auto",
                   help="complex shift of the Arnoldi-Ritz model (default auto: tuned to the flutter frequency, "
                        "0.1 + j omega_f, starting from 0.5,0.5; '--shift=-0.2,1' if RE < 0)")
    p.add_argument("--u-max", type=float, default=None, metavar="U",
                   help="search for flutter up to u_bar = U (default 4 sqrt(mu))")


# ----------------------------------------------------------------------------------------------------------------------
# Checks


def _section(args):
    from dataclasses import replace

    from core.typical_section import PRESETS

    cli = _cli()
    if args.structure not in PRESETS:
        raise cli.InputError(f"argument --structure: unknown preset {args.structure!r} (choose from "
                             f"{', '.join(PRESETS)})")
    over = {}
    for attr, opt, _ in STRUCTURE_OPTIONS:
        v = getattr(args, f"s_{attr}")
        if v is not None:
            over[attr] = cli._finite(f"--{opt}", v)
    try:
        return replace(PRESETS[args.structure], **over)
    except ValueError as exc:
        import re

        msg = str(exc).replace("TypicalSection: ", "")
        for attr, opt, _ in STRUCTURE_OPTIONS[1:]:  # ('a' is only ever reported as non-finite, checked above)
            msg = re.sub(rf"\b{attr}\b", f"--{opt}", msg)
        raise cli.InputError(f"structure: {msg}") from None


def _rom_options(args, section):
    from core.case import DEFAULT_STATES
    from explorer import rom_cli

    cli = _cli()
    if getattr(args, "method", "rom") == "rom" and (section.damping_h or section.damping_alpha):
        raise cli.InputError("structural damping (--damping-h, --damping-alpha) needs --method vg: hysteretic "
                             "damping is defined for harmonic motion only, not for the root locus")
    states = DEFAULT_STATES if args.states is None else args.states
    if not 6 <= states <= rom_cli.MAX_STATES:
        raise cli.InputError(f"argument --states: must be between 6 and {rom_cli.MAX_STATES}, got {states}")
    shift = "auto" if args.shift in (None, "auto") else rom_cli.parse_shift(args.shift)
    u_max = args.u_max
    if u_max is not None:
        cli._finite("--u-max", u_max)
        if not 0.5 < u_max <= 1e4:
            raise cli.InputError(f"argument --u-max: must lie in 0.5 < U <= 10000 (the search starts at u_bar = "
                                 f"0.5), got {u_max:g}")
    return states, shift, u_max


def _u_bar(section, u_max):
    import numpy as np

    from core.aeroelastic import default_u_hi
    from core.case import DEFAULT_U_LO, DEFAULT_U_POINTS

    hi = default_u_hi(section) if u_max is None else float(u_max)
    n = int(min(MAX_U_POINTS, max(DEFAULT_U_POINTS, math.ceil(DEFAULT_U_POINTS * hi / default_u_hi(section)))))
    return np.linspace(DEFAULT_U_LO, hi, n)


def _vg_omega(args):
    import numpy as np

    if args.omega is None:
        return np.geomspace(*DEFAULT_VG_OMEGA)
    w = _cli().parse_omega(args.omega)
    if w.size < 8 or np.any(w <= 0):
        raise _cli().InputError("argument --omega: V-g needs at least 8 reduced frequencies, all > 0")
    return np.unique(w)


# ----------------------------------------------------------------------------------------------------------------------
# flutter


def _structure_json(s) -> dict:
    return {"a": s.a, "x_alpha": s.x_alpha, "r_alpha2": s.r_alpha2, "mu": s.mu, "omega_ratio": s.omega_ratio,
            "elastic_axis": s.elastic_axis}


def cmd_flutter(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    cli = _cli()
    section = _section(args)
    states, shift, u_max = _rom_options(args, section)
    omega = _vg_omega(args) if args.method == "vg" else None
    if args.method == "rom" and args.omega is not None:
        raise cli.InputError("argument --omega: only with --method vg")
    case = cli._case(args)
    from core.eigenmodes import blas_threads

    with cli._progress(args, stderr) as progress, blas_threads(1):
        if args.method == "rom":
            result = _flutter_rom(cli, case, section, states, shift, u_max, args.locus, progress)
        else:
            result = _flutter_vg(cli, case, section, omega, args.locus, progress)
    result = cli._plain(result)
    if args.json:
        stdout.write(json.dumps(result, allow_nan=False) + "\n")
    else:
        stdout.write(format_flutter(result) + "\n")
    stdout.flush()
    return cli.EXIT_OK


def _case_json(case, flow, section):
    ni, nj = flow.grid.shape
    return {"airfoil": case.foil.name, "mach": flow.mach, "alpha": flow.alpha_deg, "grid": [ni, nj],
            "radius": flow.grid.radius, "structure": _structure_json(section), "steady_cl": flow.cl}


def _flutter_rom(cli, case, section, states, shift, u_max, with_locus, progress):
    import numpy as np

    from core.case import run_case
    from core.steady import ConvergenceError

    def report(stage, fraction):
        if progress:
            progress.show(f"{stage:<10} {'#' * round(20 * fraction):<20} {100 * fraction:3.0f}%")

    try:
        c = run_case(case.foil, case.mach, case.alpha, grid=case.grid.shape, radius=case.grid.radius,
                     section=section, states=states, shift=shift, u_bar=_u_bar(section, u_max), progress=report,
                     steady_options={} if case.max_iter is None else {"max_iter": case.max_iter})
    except ConvergenceError as exc:
        raise cli.NoConvergence(f"Newton's method did not converge for {case.describe()}: "
                                f"{cli._one_line(exc)}") from None
    loc, f = c.locus, c.flutter
    out = {"method": "rom", "states": c.rom.n_states, "shift": [c.rom.shift.real, c.rom.shift.imag],
           "shift_mode": "auto" if shift == "auto" else "fixed", "shifts": [[s.real, s.imag] for s in c.shifts],
           **_case_json(case, c.steady, section),
           "flutter": f is not None, "message": loc.message, "u_max": loc.searched[1],
           "reduced_velocity": None, "speed_index": None, "frequency_ratio": None, "omega_bar": None,
           "ignored_crossings": list(loc.ignored), "unstable_at_start": list(loc.unstable_at_start),
           "omega_bar_max": c.model.omega_bar_max, "timings": c.timings}
    if f is not None:
        from core.aeroelastic import CHECK_FACTORS, rom_accuracy

        if progress:
            progress.show("checking the ROM against direct solves near the flutter frequency")
        err = rom_accuracy(c.rom, c.ops, section, f.omega_bar * np.array(CHECK_FACTORS))
        out["rom_error_near_flutter"] = {"omega_bar": f.omega_bar * np.array(CHECK_FACTORS), "relative_error": err}
        out.update(reduced_velocity=f.reduced_velocity, speed_index=f.speed_index,
                   frequency_ratio=f.frequency_ratio, omega_bar=f.omega_bar, branch=f.branch,
                   structural_branch=f.structural, mode=[[v.real, v.imag] for v in f.mode])
    if with_locus:
        ev = loc.eigenvalues
        out["u_bar"] = loc.u_bar
        out["branches"] = [{"branch": b, "structural": bool(loc.branch_is_structural[b]),
                            "re": ev[:, b].real, "im": ev[:, b].imag} for b in range(ev.shape[1])]
    return out


def _flutter_vg(cli, case, section, omega, with_locus, progress):
    from core.aeroelastic import vg_from_direct
    from core.unsteady import linearise

    t0 = time.perf_counter()
    flow = cli._solve(case, progress)
    t1 = time.perf_counter()
    if progress:
        progress.show(f"linearising about the elastic axis x = {section.elastic_axis:g}")
    ops = linearise(flow, section.elastic_axis)
    t2 = time.perf_counter()
    if progress:
        progress.show(f"V-g: direct response at {omega.size} frequencies and the refinement of the g = 0 crossing")
    vg = vg_from_direct(ops, section, omega)
    t3 = time.perf_counter()
    found = vg.found
    out = {"method": "vg", "states": None, "shift": None, **_case_json(case, flow, section),
           "flutter": found,
           "message": (f"flutter at u_bar = {vg.reduced_velocity:.5g} (speed index {vg.speed_index:.5g}), "
                       f"omega/omega_alpha = {vg.frequency_ratio:.4g}, omega_bar = {vg.omega_bar:.4g}") if found else
           f"no flutter (g = 0 crossing) for omega_bar in [{omega.min():g}, {omega.max():g}]",
           "reduced_velocity": vg.reduced_velocity if found else None,
           "speed_index": vg.speed_index if found else None,
           "frequency_ratio": vg.frequency_ratio if found else None,
           "omega_bar": vg.omega_bar if found else None,
           "omega": omega,
           "timings": {"steady": t1 - t0, "linearise": t2 - t1, "vg": t3 - t2, "total": t3 - t0}}
    if with_locus:
        out["vg_branches"] = {"omega_bar": vg.branch_omega_bar, "u_bar": vg.branch_u_bar, "g": vg.branch_g,
                              "frequency_ratio": vg.branch_frequency_ratio}
    return out


def format_flutter(r: dict) -> str:
    s = r["structure"]
    ni, nj = r["grid"]
    how = (f"Arnoldi-Ritz root locus, {r['states']} states, shift {r['shift'][0]:g}{r['shift'][1]:+g}j"
           + (" (tuned to the flutter frequency)" if r.get("shift_mode") == "auto" and len(r["shifts"]) > 1 else "")
           if r["method"] == "rom" else f"V-g from the direct response ({len(r['omega'])} frequencies, refined)")
    lines = [
        f"airfoil    {r['airfoil']}  M = {r['mach']:g}, alpha = {r['alpha']:g} deg, {ni}x{nj} grid, steady c_l "
        f"{r['steady_cl']:.4f}",
        f"structure  a = {s['a']:g}, x_alpha = {s['x_alpha']:g}, r_alpha^2 = {s['r_alpha2']:g}, mu = {s['mu']:g}, "
        f"omega_h/omega_alpha = {s['omega_ratio']:g} (elastic axis x/c = {s['elastic_axis']:g})",
        f"method     {how}",
    ]
    if r["flutter"]:
        lines += [f"flutter    u_bar = V/(b omega_alpha) = {r['reduced_velocity']:.5f}",
                  f"           speed index u_bar/sqrt(mu) = {r['speed_index']:.5f}",
                  f"           omega/omega_alpha = {r['frequency_ratio']:.5f}, omega_bar = omega c/V = "
                  f"{r['omega_bar']:.5f}"]
        if r["method"] == "rom":
            m = r["mode"]
            lines.append(f"           mode [h/c, alpha] = [{m[0][0]:.4f}{m[0][1]:+.4f}j, {m[1][0]:.4f}{m[1][1]:+.4f}j]"
                         f" (branch {r['branch']}, {'structural' if r['structural_branch'] else 'aerodynamic'} "
                         "at the first u_bar)")
            e = r["rom_error_near_flutter"]
            lines.append(f"check      ROM vs direct |Qhat| error {max(e['relative_error']):.2e} at omega_bar "
                         f"{', '.join(f'{w:.3g}' for w in e['omega_bar'])}" +
                         ("  (above 1%: try more --states)" if max(e["relative_error"]) > 0.01 else ""))
    else:
        lines.append(f"flutter    {r['message']}")
    if r["method"] == "rom":
        for ig in r["ignored_crossings"]:
            lines.append(f"note       crossing at u_bar = {ig['u_bar']:.4g} on branch {ig['branch']} not taken: "
                         f"{ig['reason']}")
        if r["unstable_at_start"]:
            lines.append(f"note       {len(r['unstable_at_start'])} branch(es) of the reduced-order model already "
                         "unstable at u_bar = 0.5 (poles of the model far outside its range; not flutter)")
    t = r["timings"]
    lines.append("timings    " + ", ".join(f"{k} {v:.2f} s" for k, v in t.items()))
    if "u_bar" in r and r.get("branches"):
        lines.append("")
        lines.append("root locus (structural branches): u_bar, then lam_tau = Re + j Im per branch")
        sb = [b for b in r["branches"] if b["structural"]]
        for i, u in enumerate(r["u_bar"]):
            lines.append(f"{u:9.4f}  " + "  ".join(f"{b['re'][i]:+.4f}{b['im'][i]:+.4f}j" for b in sb))
    if "vg_branches" in r:
        v = r["vg_branches"]
        lines.append("")
        lines.append("V-g branches: omega_bar, then (u_bar, g, omega/omega_alpha) per branch")
        for i, w in enumerate(v["omega_bar"]):
            cells = [f"{v['u_bar'][b][i] if v['u_bar'][b][i] is not None else float('nan'):9.4f} "
                     f"{v['g'][b][i] if v['g'][b][i] is not None else float('nan'):+8.4f} "
                     f"{v['frequency_ratio'][b][i] if v['frequency_ratio'][b][i] is not None else float('nan'):7.4f}"
                     for b in range(2)]
            lines.append(f"{w:8.4f}  " + "   ".join(cells))
    return "\n".join(lines)


# ----------------------------------------------------------------------------------------------------------------------
# boundary


def cmd_boundary(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    from core.boundary import BoundaryCase, SchedulerError, dip, parse_mach, run_boundary
    from core.steady import FlowCondition

    cli = _cli()
    section = _section(args)
    states, shift, u_max = _rom_options(args, section)
    alpha = cli._finite("--alpha", args.alpha)
    try:
        machs = parse_mach(args.mach)
        for m in machs:
            FlowCondition(float(m), alpha)
    except ValueError as exc:
        raise cli.InputError(f"argument --mach: {cli._one_line(exc)}") from None
    if args.workers is not None and not 0 <= args.workers <= 256:
        raise cli.InputError(f"argument --workers: must be between 0 and 256, got {args.workers}")
    if args.max_iter is not None and args.max_iter < 1:
        raise cli.InputError(f"argument --max-iter: must be a positive integer, got {args.max_iter}")
    radius = cli._finite("--radius", args.radius)
    if radius > cli.MAX_RADIUS:
        raise cli.InputError(f"argument --radius: at most {cli.MAX_RADIUS:g} chords, got {radius:g}")
    from core.geometry import AirfoilError
    from core.grid import GridError, make_ogrid, parse_grid

    try:
        ni, nj = parse_grid(args.grid)
        foil = cli._airfoil(args.airfoil)
        make_ogrid(foil, ni, nj, radius)  # grid checks before any work is sent out
    except (AirfoilError, GridError, ValueError) as exc:
        raise cli.InputError(cli._one_line(exc)) from None
    out = Path(args.output).expanduser()
    if out.is_dir():
        raise cli.InputError(f"argument -o: {out} is a directory")
    if not out.parent.is_dir():
        raise cli.InputError(f"argument -o: the folder {out.parent} does not exist")
    scheduler = args.scheduler or os.environ.get(SCHEDULER_ENV) or None
    case = BoundaryCase(foil, alpha, section, (ni, nj), radius, states, shift, u_max, max_iter=args.max_iter)
    bar = _Bar(stderr) if cli._isatty(stderr) else None

    def progress(done, total, row):
        if row is not None:
            line = _row_line(row)
            if bar:
                bar.clear()
            stderr.write(line + "\n")
            stderr.flush()
        if bar:
            bar.show(done, total)

    try:
        rows = run_boundary(case, machs, out, scheduler=scheduler, workers=args.workers, progress=progress)
    except SchedulerError as exc:
        raise cli.InputError(cli._one_line(exc)) from None
    except ValueError as exc:
        raise cli.InputError(f"argument -o: {cli._one_line(exc)}") from None
    finally:
        if bar:
            bar.clear()
    d = dip(rows)
    if args.json:
        stdout.write(json.dumps(cli._plain({"file": str(out), "rows": rows,
                                            "dip": None if d is None else {"mach": d[0], "speed_index": d[1]}}),
                                allow_nan=False) + "\n")
    else:
        stdout.write(format_boundary(rows, d, out) + "\n")
    stdout.flush()
    return cli.EXIT_OK


def _row_line(r) -> str:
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
