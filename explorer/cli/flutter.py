"""``eigenfoil flutter``: the flutter point of a pitch-plunge typical section (equations (24)-(27) and (31)).

    eigenfoil flutter --airfoil A --mach M --alpha DEG [--structure isogai-a | --a A --x-alpha X --r-alpha2 R
        --mu MU --omega-ratio W] [--method rom|vg] [--states K] [--shift RE,IM|auto] [--u-max U] [--omega SPEC]
        [--locus] [--json] [--grid 129x51] [--radius 10] [--max-iter N]

The full-potential aerodynamics are linearised about the elastic axis. ``rom`` (default): the root locus of the
Arnoldi-Ritz model coupled to the section (core.flutter_case.run_case), the crossing bisected to 1e-4 in u_bar;
``vg``: the V-g method (31) from the direct frequency response at --omega (default 48 log-spaced omega_bar from 0.02
to 2), the g = 0 crossing refined by Brent's method with further direct solves. JSON: reduced_velocity, speed_index,
frequency_ratio, omega_bar (null, and ``message`` 'no flutter below u_bar = X' when there is none: not an error),
method, states, shift, the case and timings; --locus adds u_bar and the eigenvalues of every branch (rom) or the V-g
branches (vg).
"""
from __future__ import annotations

import argparse
import time
from typing import TextIO

from .common import (
    InputError,
    add_case_arguments,
    add_far_field_argument,
    add_rom_arguments,
    add_plot_argument,
    add_structure_arguments,
    emit,
    flow_case,
    no_convergence,
    parse_omega,
    plain,
    plot_path,
    progress_line,
    rom_options,
    solve,
    structure_json,
    typical_section,
    vg_json,
    write_plot_file,
)
from .euler import add_equations_argument, check_euler_options, flutter_result
from .guards import states_for_grid, warn_unresolved

NAME = "flutter"
HELP = "flutter point of a typical section (root locus of the Arnoldi-Ritz model, or V-g)"
DESCRIPTION = """Solve the steady flow, linearise about the elastic axis, couple the aerodynamics to the typical
section (24) and find the flutter point: the lowest reduced velocity u_bar = V/(b omega_alpha) at which an
aeroelastic eigenvalue crosses into Re > 0 (--method rom, equations 25-27) or the structural damping g needed for
neutral motion crosses zero (--method vg, equation 31, from the direct response). Structure: a preset (--structure),
any parameter overridden by its option."""
EPILOG = """Exit codes: 0 ok (also when there is no flutter below --u-max), 2 bad input, 3 Newton's method did not
converge."""


def add_parser(sub) -> None:
    """Register ``flutter`` on the subparsers ``sub``."""
    fl = sub.add_parser(NAME, help=HELP, description=DESCRIPTION, epilog=EPILOG)
    add_case_arguments(fl)
    add_far_field_argument(fl)
    add_structure_arguments(fl, damping=True)
    fl.add_argument("--method", default="rom", choices=("rom", "vg"),
                    help="rom: root locus of the Arnoldi-Ritz model (default); vg: V-g from the direct response")
    add_rom_arguments(fl)
    fl.add_argument("--omega", default=None, metavar="SPEC",
                    help="--method vg: reduced frequencies omega_bar, start:stop:count or a list (default 48 "
                    "log-spaced from 0.02 to 2)")
    fl.add_argument("--locus", action="store_true",
                    help="also print the root locus (the branches' eigenvalues against u_bar) or the V-g branches")
    add_plot_argument(fl, "the root locus (--method rom): Re and Im of lam_tau of the structural branches against "
                      "u_bar, the flutter point marked")
    fl.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_equations_argument(fl, "--method vg")
    fl.set_defaults(func=cmd_flutter)


DEFAULT_VG_OMEGA = (0.02, 2.0, 48)


def _vg_omega(args):
    import numpy as np

    if args.omega is None:
        return np.geomspace(*DEFAULT_VG_OMEGA)
    w = parse_omega(args.omega)
    if w.size < 8 or np.any(w <= 0):
        raise InputError("argument --omega: V-g needs at least 8 reduced frequencies, all > 0")
    return np.unique(w)


def cmd_flutter(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    """Run ``eigenfoil flutter``; returns the exit code."""
    from eigenfoil.core.eigenmodes import blas_threads

    section = typical_section(args)
    if args.method == "vg":  # V-g solves the direct response: no model, no shift, no u_bar search
        for opt in ("states", "shift", "u_max"):
            if getattr(args, opt) is not None:
                raise InputError(f"argument --{opt.replace('_', '-')}: only with --method rom (V-g uses the direct "
                                 "response, no reduced-order model)")
    states, shift, u_max = rom_options(args, section)
    omega = _vg_omega(args) if args.method == "vg" else None
    if args.method == "rom" and args.omega is not None:
        raise InputError("argument --omega: only with --method vg")
    plot = plot_path(args)
    if plot is not None and args.method != "rom":
        raise InputError("argument --plot: the root locus plot needs --method rom")
    check_euler_options(args, "method", "vg")
    case = flow_case(args)
    if args.method == "rom":
        states_for_grid(states, *case.grid.shape)
    elif args.omega is not None:
        warn_unresolved(omega, case.grid, stderr)

    with progress_line(args, stderr) as progress, blas_threads(1):
        if args.equations == "euler":
            result = flutter_result(case, section, None if args.omega is None else omega, args.locus, progress)
        elif args.method == "rom":
            result = _flutter_rom(case, section, states, shift, u_max, args.locus or plot is not None, progress)
        else:
            result = _flutter_vg(case, section, omega, args.locus, progress)
    if args.method == "rom" and result["states"] < states:
        stderr.write(f"eigenfoil: note: the Arnoldi-Ritz model kept {result['states']} of the {states} states asked "
                     "for: the Krylov space of this grid's system ended there\n")
    if plot is not None:
        from eigenfoil.explorer.plot_files import locus_plot

        result = plain(result)
        write_plot_file(plot, locus_plot(result, locus_title(result)))
        if not args.locus:
            result.pop("u_bar"), result.pop("branches")
    return emit(args, stdout, result, format_flutter)


def locus_title(r: dict) -> str:
    """The title of the root-locus plot: the case, the model and the flutter point."""
    ni, nj = r["grid"]
    what = (f"flutter at u_bar {r['reduced_velocity']:.4f}, speed index {r['speed_index']:.4f}, "
            f"omega/omega_alpha {r['frequency_ratio']:.4f}" if r["flutter"] else r["message"])
    return (f"Root locus: {r['airfoil']} M = {r['mach']:g}, alpha = {r['alpha']:g} deg, {ni}x{nj}, far field "
            f"{r['far_field']}; {r['states']} states, shift {r['shift'][0]:.3g}{r['shift'][1]:+.3g}j\n{what}")


def _case_json(case, flow, section):
    ni, nj = flow.grid.shape
    return {"airfoil": case.foil.name, "mach": flow.mach, "alpha": flow.alpha_deg, "grid": [ni, nj],
            "radius": flow.grid.radius, "far_field": case.far_field, "shock_model": case.shock_model,
            "structure": structure_json(section),
            "steady_cl": flow.cl}


def _flutter_rom(case, section, states, shift, u_max, with_locus, progress):
    from eigenfoil.core.aeroelastic import rom_error_near_flutter, u_bar_grid
    from eigenfoil.core.flutter_case import run_case
    from eigenfoil.core.steady import ConvergenceError

    try:
        c = run_case(case.foil, case.mach, case.alpha, grid_object=case.grid,
                     section=section, states=states, shift=shift, u_bar=u_bar_grid(section, u_max),
                     progress=progress.stage if progress else None,
                     steady_options={"shock_model": case.shock_model,
                                     **({} if case.max_iter is None else {"max_iter": case.max_iter})},
                     far_field=case.far_field)
    except ConvergenceError as exc:
        raise no_convergence(case, exc) from None
    loc, f = c.locus, c.flutter
    out = {"method": "rom", "states": c.rom.n_states, "shift": [c.rom.shift.real, c.rom.shift.imag],
           "shift_mode": "auto" if shift == "auto" else "fixed", "shifts": [[s.real, s.imag] for s in c.shifts],
           **_case_json(case, c.steady, section),
           "flutter": f is not None, "message": loc.message, "u_max": loc.searched[1],
           "reduced_velocity": None, "speed_index": None, "frequency_ratio": None, "omega_bar": None,
           "ignored_crossings": list(loc.ignored), "unstable_at_start": list(loc.unstable_at_start),
           "omega_bar_max": c.model.omega_bar_max, "timings": c.timings}
    if f is not None:
        if progress:
            progress.show("checking the ROM against direct solves near the flutter frequency")
        w, err = rom_error_near_flutter(c.rom, c.ops, section, f.omega_bar)
        out["rom_error_near_flutter"] = {"omega_bar": w, "relative_error": err}
        out.update(reduced_velocity=f.reduced_velocity, speed_index=f.speed_index,
                   frequency_ratio=f.frequency_ratio, omega_bar=f.omega_bar, branch=f.branch,
                   structural_branch=f.structural, mode=[[v.real, v.imag] for v in f.mode])
    if with_locus:
        ev = loc.eigenvalues
        out["u_bar"] = loc.u_bar
        out["branches"] = [{"branch": b, "structural": bool(loc.branch_is_structural[b]),
                            "re": ev[:, b].real, "im": ev[:, b].imag} for b in range(ev.shape[1])]
    return out


def _flutter_vg(case, section, omega, with_locus, progress):
    from eigenfoil.core.aeroelastic import vg_from_direct
    from eigenfoil.core.unsteady import linearise

    t0 = time.perf_counter()
    flow = solve(case, progress)
    t1 = time.perf_counter()
    if progress:
        progress.show(f"linearising about the elastic axis x = {section.elastic_axis:g}")
    ops = linearise(flow, section.elastic_axis, far_field=case.far_field)
    t2 = time.perf_counter()
    if progress:
        progress.show(f"V-g: direct response at {omega.size} frequencies and the refinement of the g = 0 crossing")
    vg = vg_from_direct(ops, section, omega)
    t3 = time.perf_counter()
    return {"method": "vg", "states": None, "shift": None, **_case_json(case, flow, section),
            **vg_json(vg, omega, with_locus),
            "timings": {"steady": t1 - t0, "linearise": t2 - t1, "vg": t3 - t2, "total": t3 - t0}}


def format_flutter(r: dict) -> str:
    """The human-readable form of a flutter result (its --json object)."""
    s = r["structure"]
    ni, nj = r["grid"]
    how = (f"Arnoldi-Ritz root locus, {r['states']} states, shift {r['shift'][0]:g}{r['shift'][1]:+g}j"
           + (" (tuned to the flutter frequency)" if r.get("shift_mode") == "auto" and len(r["shifts"]) > 1 else "")
           if r["method"] == "rom" else f"V-g from the direct response ({len(r['omega'])} frequencies, refined)")
    lines = [
        f"airfoil    {r['airfoil']}  M = {r['mach']:g}, alpha = {r['alpha']:g} deg, {ni}x{nj} grid, steady c_l "
        f"{r['steady_cl']:.4f} ("
        + ("the Euler equations" if r.get("equations") == "euler" else f"{r['shock_model']} shocks") + ")",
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

