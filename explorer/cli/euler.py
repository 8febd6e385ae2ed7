"""``--equations euler`` of ``eigenfoil response`` and ``eigenfoil flutter --method vg``: the same case solved with
the unsteady Euler reference (core.references.euler_unsteady) instead of the full potential, and its result in the
shape of the full potential's (the same JSON keys and text), with ``equations`` "euler", the far field
"characteristic" and no shock model (the Euler equations capture their shocks with their own entropy and
vorticity). The reference solves on its own grid (core.references.euler_unsteady.reference_shape): the case's
nodes around and wall spacing, its outward spacing continued to REFERENCE_RADIUS chords, since the characteristic
far field reflects; the result's ``grid`` and ``radius`` are that grid's."""
from __future__ import annotations

import argparse
import time

from eigenfoil.core.conventions import EQUATIONS, FAR_FIELDS, SHOCK_MODELS

from .common import InputError, NoConvergence, structure_json, vg_json

EULER_FAR_FIELD = "characteristic"
#: The Euler reference's steady solve: Runge-Kutta/JST to this many orders, then Newton's method to this residual.
STEADY_DROP = 5.0
STEADY_RESIDUAL = 1e-8
#: Fewer nodes around than this and the reference's Runge-Kutta iteration diverges on its grid (its far cells at
#: REFERENCE_RADIUS chords are then too coarse).
MIN_NI = 129


def add_equations_argument(p: argparse.ArgumentParser, only: str) -> None:
    """--equations full-potential|euler (core.conventions.EQUATIONS); ``only`` says which method Euler takes."""
    p.add_argument("--equations", default=EQUATIONS[0], choices=EQUATIONS, metavar="|".join(EQUATIONS),
                   help="full-potential (default, the project's model) or euler: the unsteady Euler reference "
                   f"(JST finite volumes on the same grid, time-linearised; {only}; several seconds per frequency "
                   "on 129x51)")


def check_euler_options(args: argparse.Namespace, method_option: str, method: str) -> None:
    """InputError, before any work, for an option that the Euler equations do not take."""
    if getattr(args, "equations", EQUATIONS[0]) != "euler":
        return
    if getattr(args, "method", method) != method:
        raise InputError(f"argument --equations euler: only with --{method_option} {method}")
    if getattr(args, "far_field", None) not in (None, FAR_FIELDS[0]):
        raise InputError("argument --far-field: not with --equations euler (its far field is the characteristic "
                         "condition on the outer circle)")
    grid = getattr(args, "grid", "")
    ni = grid.lower().split("x")[0].strip() if isinstance(grid, str) else ""
    if ni.isdigit() and int(ni) < MIN_NI:
        raise InputError(f"argument --grid: --equations euler needs at least {MIN_NI} nodes around, got {grid} (the "
                         "reference's far field lies at 60 chords, and on coarser grids its iteration diverges)")
    if getattr(args, "shock_model", SHOCK_MODELS[0]) != SHOCK_MODELS[0]:
        raise InputError("argument --shock-model: not with --equations euler (the Euler equations capture their "
                         "shocks themselves)")


def reference_grid(case):
    """The Euler reference's O-grid for ``case``: its nodes around and wall spacing, to REFERENCE_RADIUS chords."""
    from eigenfoil.core.grid import make_ogrid
    from eigenfoil.core.references.euler_unsteady import REFERENCE_RADIUS, reference_shape

    ni, nj = case.grid.shape
    nj_ref, h0 = reference_shape(nj, case.grid.radius)
    return make_ogrid(case.foil, ni, nj_ref, max(REFERENCE_RADIUS, case.grid.radius), wall_spacing=h0)


def steady_euler(case, progress):
    """(the reference grid, the steady Euler flow) of ``case`` (a common.FlowCase); NoConvergence (exit 3) if the
    flow is not converged."""
    from eigenfoil.core.references.euler_unsteady import steady_euler as solve

    grid = reference_grid(case)
    if progress:
        ni, nj = grid.shape
        progress.show(f"Euler: steady flow on {ni}x{nj} to {grid.radius:g} chords (Runge-Kutta/JST, then Newton)")
    try:
        flow = solve(grid.x, grid.y, case.mach, case.alpha, drop=STEADY_DROP)
    except FloatingPointError as exc:
        raise NoConvergence(f"the steady Euler solution diverged for {case.describe()}: {exc}") from None
    if not flow.residual <= STEADY_RESIDUAL:
        raise NoConvergence(f"the steady Euler solution did not converge for {case.describe()}: residual "
                            f"{flow.residual:.3g} after {flow.iterations} Runge-Kutta and {flow.newton_steps} Newton "
                            f"steps, target {STEADY_RESIDUAL:g}; try a lower --mach or --alpha")
    return grid, flow


def _case_keys(case, grid, flow, lin) -> dict:
    ni, nj = grid.shape
    return {"airfoil": case.foil.name, "mach": case.mach, "alpha": case.alpha, "grid": [ni, nj],
            "radius": grid.radius, "far_field": EULER_FAR_FIELD, "shock_model": None, "equations": "euler",
            "n_unknowns": lin.n, "steady_seconds": flow.seconds, "linearise_seconds": lin.seconds}


def response_result(case, axis: float, omega, motion: str, progress) -> dict:
    """The JSON of ``eigenfoil response --equations euler`` (the keys of the full potential's direct response)."""
    from eigenfoil.core.references.euler_unsteady import LinearisedEuler

    grid, flow = steady_euler(case, progress)
    if progress:
        progress.show(f"Euler: linearising about the steady flow (complex-step Jacobian), pitch axis x/c = {axis:g}")
    lin = LinearisedEuler(flow, axis)
    t0 = time.perf_counter()
    r = lin.response(omega, progress.frequencies(omega) if progress else None)[motion]
    seconds = time.perf_counter() - t0
    return {**_case_keys(case, grid, flow, lin), "motion": motion, "axis": axis, "omega": [float(w) for w in omega],
            "cl": [[c.real, c.imag] for c in r.cl], "cm": [[c.real, c.imag] for c in r.cm], "method": "direct",
            "seconds": seconds, "seconds_per_frequency": seconds / max(1, len(omega))}


def flutter_result(case, section, omega, with_branches: bool, progress) -> dict:
    """The JSON of ``eigenfoil flutter --method vg --equations euler`` (the keys of the full potential's V-g);
    ``omega``: the direct samples (None: the reference's default, VG_SAMPLES)."""
    import numpy as np

    from eigenfoil.core.references.euler_unsteady import VG_SAMPLES, LinearisedEuler, vg_flutter

    t0 = time.perf_counter()
    grid, flow = steady_euler(case, progress)
    t1 = time.perf_counter()
    if progress:
        progress.show(f"Euler: linearising about the elastic axis x = {section.elastic_axis:g}")
    lin = LinearisedEuler(flow, section.elastic_axis)
    t2 = time.perf_counter()
    w = np.geomspace(*VG_SAMPLES) if omega is None else np.asarray(omega, float)
    if progress:
        progress.show(f"Euler V-g: direct response at {w.size} frequencies, then the g = 0 crossing refined")
    vg = vg_flutter(lin, section, w, progress.frequencies(w) if progress else None)
    t3 = time.perf_counter()
    keys = _case_keys(case, grid, flow, lin)
    return {"method": "vg", "states": None, "shift": None,
            **{k: keys[k] for k in ("airfoil", "mach", "alpha", "grid", "radius", "far_field", "shock_model",
                                    "equations")},
            "structure": structure_json(section), "steady_cl": flow.cl, **vg_json(vg, w, with_branches),
            "timings": {"steady": t1 - t0, "linearise": t2 - t1, "vg": t3 - t2, "total": t3 - t0}}
