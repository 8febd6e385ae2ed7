"""``eigenfoil steady``: the steady transonic full-potential flow (equations (1)-(5) of the paper) and its loads.

    eigenfoil steady --airfoil NAME|FILE --mach M --alpha DEG [--grid 129x51] [--radius 10] [--max-iter N]
                     [--shock-model entropy|isentropic|vorticity] [--json]
"""
from __future__ import annotations

import argparse
from typing import TextIO

from eigenfoil.core.conventions import SHARP_TE
from .common import (
    add_case_arguments,
    emit,
    flow_case,
    num,
    plain,
    progress_line,
    solve,
)

NAME = "steady"
HELP = "steady transonic full-potential flow: c_l, c_d, c_m, shocks"
DESCRIPTION = """Solve the steady full-potential flow around an airfoil (Newton's method with continuation in Mach
number above M = 0.6) and print its loads. Lengths in chords; c_l positive up, c_m positive nose-up about the
quarter chord."""
EPILOG = "Exit codes: 0 ok, 2 bad input, 3 Newton's method did not converge."


def add_parser(sub) -> None:
    """Register ``steady`` on the subparsers ``sub``."""
    st = sub.add_parser(NAME, help=HELP, description=DESCRIPTION, epilog=EPILOG)
    add_case_arguments(st)
    st.add_argument("--json", action="store_true",
                    help="print one JSON object (the solution summary plus the airfoil name) on stdout")
    st.set_defaults(func=cmd_steady)


def format_steady(airfoil: str, s: dict) -> str:
    """The text report of ``eigenfoil steady`` from SteadyFlow.summary: grid, flow, loads, shocks, Newton steps."""
    ni, nj = s["grid"]
    lines = [
        f"airfoil   {airfoil}",
        f"grid      {ni}x{nj} O-grid, outer radius {s['radius']:g} chords, {s['n_unknowns']} unknowns",
        f"flow      M = {s['mach']:g}, alpha = {s['alpha']:g} deg, {s['shock_model']} shocks",
        f"c_l       {num(s['cl'], '.4f')} (surface pressure)   {num(s['cl_circulation'], '.4f')} "
        "(circulation, 2 Gamma)",
        f"c_d       {num(s['cd'], '.5f')} (pressure drag)",
        f"c_m c/4   {num(s['cm'], '.4f')} (nose-up positive)",
        f"max Mach  {s['max_mach']:.4f}",
    ]
    shocks = s["shocks"]
    if not shocks:
        lines.append("shocks    none")
    for k, sh in enumerate(shocks):
        lines.append(("shocks    " if k == 0 else "          ") + f"{sh['surface']:<5} x/c = {sh['x']:.3f}   "
                     f"(M ahead {sh['mach_ahead']:.3f}, {sh['cells']} cells)")
    lines.append(f"Newton    {s['iterations']} steps, residual {s['residual']:.2e}, {s['seconds']:.2f} s")
    for note in (blunt_edge_note(s), negative_drag_note(s)):
        if note:
            lines.append(f"note      {note}")
    return "\n".join(lines)


def negative_drag_note(s: dict) -> str | None:
    """The warning for a negative pressure drag around a blunt trailing edge (from SteadyFlow.summary), else None: a
    potential flow has no separated wake to hold the base pressure, the grid closes the base at its midpoint, and the
    flow turning round that closure pulls the section forward (a 10 % base gives c_d about -0.05 at M 0.5)."""
    if s["cd"] >= 0.0 or s["te_base"] <= SHARP_TE:
        return None
    return (f"negative pressure drag (c_d {s['cd']:.5f}) around a blunt trailing edge (base {s['te_base']:.4f} "
            "chords): a potential flow has no base pressure behind it and the grid closes the base at its midpoint, "
            "so this c_d is the closure's, not a drag; a sharp edge (e.g. naca0012-closed) gives the drag")


def blunt_edge_note(s: dict) -> str | None:
    """The warning for a non-isentropic flow with a total-pressure loss around a blunt trailing edge (from
    SteadyFlow.summary), else None: the grid closes the base at its midpoint with panels whose angle changes with ni,
    and the streams of different total pressure meet there, so the lift changes with grid refinement
    (docs/validation.md); around a sharp edge it converges."""
    if s["shock_model"] == "isentropic" or s["te_base"] <= SHARP_TE or s["total_pressure_min"] >= 1.0 - 1e-9:
        return None
    return (f"blunt trailing edge (base {s['te_base']:.5f} chords, closed at its midpoint by the grid) with a "
            f"total-pressure loss (P down to {s['total_pressure_min']:.3f}): the {s['shock_model']} model's lift "
            "changes with grid refinement there; a sharp edge (e.g. naca0012-closed) does not (docs/validation.md)")


def cmd_steady(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    """Run ``eigenfoil steady``: solve the flow, print its loads as text or JSON on stdout; returns the exit code."""
    case = flow_case(args)
    with progress_line(args, stderr) as progress:
        flow = solve(case, progress)
    summary = plain(flow.summary())
    return emit(args, stdout, {"airfoil": case.foil.name, **summary}, lambda r: format_steady(case.foil.name, summary))

