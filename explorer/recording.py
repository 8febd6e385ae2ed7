"""Rerun recordings (.rrd) of eigenfoil results: the logging functions, the default blueprint, atomic files and
streaming to a local web viewer.

Entity tree of a single-case recording (``root`` = "case"; all lengths in chords, conventions of
docs/conventions.md):

    case/info                          TextDocument (markdown): case parameters, versions, timings, colour scales
    case/grid/lines                    LineStrips3D: the i and j lines of the O-grid (z = 0)
    case/grid/airfoil                  LineStrips3D: the airfoil outline (wall, j = 0)
    case/steady/mach                   Mesh3D (z = 0) coloured by the local Mach number; AnyValues ``mach`` (ni*nj,
                                       row-major (i, j), = SteadyFlow.node_mach)
    case/steady/mach_scale             Mesh3D colour bar with labelled ticks (case/steady/mach_scale/ticks)
    case/steady/cp/upper, .../lower    LineStrips2D (x/c, Cp); the 2D view has y down, so -Cp points up;
                                       AnyValues ``x``, ``cp`` (= SteadyFlow.x_surface, cp on that surface)
    case/steady/shocks                 Points2D (x, Cp) at the shocks of SteadyFlow.shocks
    case/steady/newton/log10_residual  Scalars on the timeline ``newton_step`` (streamed during the solve)
    case/steady/newton/mach            Scalars: the continuation Mach number of each Newton step
    case/spectrum/eigenvalues          Points2D at (Re lam, -Im lam) (so that Im points up in the y-down 2D view);
                                       AnyValues ``re``, ``im`` (float64, = Spectrum.eigenvalues)
    case/spectrum/region, .../shift    LineStrips2D of the region (circle or box), Points2D of the shift sigma
    case/spectrum/axes                 the real and imaginary axes
    case/spectrum/krylov               Points2D on the timeline ``krylov_event``: the converged eigenvalues after
                                       each Krylov round (streamed while eigenmodes() runs)
    case/spectrum/ritz                 Points2D: Ritz values of the Arnoldi-Ritz model (its poles); AnyValues re, im
    case/spectrum/selected             Points2D on the timeline ``mode``: the eigenvalue of the current mode
    case/modes/shape                   Mesh3D on the timeline ``mode``: Re of mode k on the grid
                                       (UnsteadySystem.grid_field of the right eigenvector x2), AnyValues
                                       ``mode_re``, ``mode_im``, ``eigenvalue_re``, ``eigenvalue_im``
    case/modes/mode_KK                 Mesh3D (static): Re of mode KK; AnyValues eigenvalue_re, eigenvalue_im
    case/modes/phase/mode_KK           Mesh3D on the timeline ``phase``: Re(x e^{2 pi j p / P}), p = 0..P-1
    case/plots/newton, case/plots/response/MOTION_Q   static x-y plots (2D primitives: frame, ticks, legend,
                                       series/NAME with AnyValues x, y), visible on any timeline
    case/response/METHOD/MOTION/Q      Scalars on the timeline ``omega_bar_x1000`` (sequence = round(1000 omega_bar)):
                                       METHOD direct | eigenmode | arnoldi, MOTION plunge | pitch,
                                       Q cl_re | cl_im | cm_re | cm_im; AnyValues ``omega`` on case/response/omega
    case/locus                         AnyValues ``u_bar`` (= RootLocus.u_bar), ``structural_branches``
    case/locus/branch_KK               LineStrips2D at (Re, -Im) of lam_tau (structural units: Im = omega/omega_alpha,
                                       Re = damping rate), one 2-point strip per u_bar interval coloured by u_bar;
                                       AnyValues ``re``, ``im`` (= RootLocus.eigenvalues[:, KK]), ``structural``
    case/locus/flutter                 Points2D at the flutter eigenvalue, labelled; AnyValues of the FlutterPoint
    case/locus/current                 Points2D on the timeline TL_UBAR (``reduced velocity (1000 u_bar)``): the
                                       eigenvalues at that u_bar
    case/locus/damping/branch_KK       Scalars (Re lam_tau) on TL_UBAR (structural branches)
    case/locus/frequency/branch_KK     Scalars (Im lam_tau = omega/omega_alpha) on TL_UBAR

    case/plots/cp                      static plot of -Cp against x/c (upper, lower, shocks)

A flutter-boundary recording logs the same steady, Cp, spectrum (eigenvalues in the region, Ritz values) and locus
entities (without the u_bar time series) for every Mach point on the timeline ``mach_x1000`` (not static), the
Newton steps on ``newton_step`` (numbered on across the points) and ``mach_x1000``, and

    boundary/status                    TextDocument per Mach point: flutter point, 'no flutter below ...' or the failure
    boundary/speed_index, .../frequency_ratio, .../omega_bar, .../reduced_velocity
                                       Scalars on ``mach_x1000`` (points that flutter), logged as each point finishes
    boundary/points                    AnyValues (static): mach, status and the four values (NaN without flutter)
    boundary/plots/speed_index, .../frequency_ratio   static plots against Mach number

Files are written atomically (:class:`Recording`): to a temporary file in the target folder, renamed to the final
name only when the recording is complete; an error or an interrupt removes the temporary file.
"""
from __future__ import annotations

import math
import os
import platform
import shutil
import subprocess
import tempfile
import time
from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as distribution_version
from pathlib import Path

import numpy as np
import scipy
from eigenfoil.core.conventions import MOTIONS
from eigenfoil.core.eigenmodes import Box, Circle
from eigenfoil.core.files import atomic_write

from .rerun_plots import log_plot, nice_ticks
from .scene import (
    diverging_colours,
    grid_triangles,
    grid_vertices,
    mach_colours,
    mach_range,
    sequential_colours,
)

APP_ID = "eigenfoil"

TL_NEWTON = "newton_step"
TL_KRYLOV = "krylov_event"
TL_MODE = "mode"
TL_PHASE = "phase"
TL_OMEGA = "omega_bar_x1000"
TL_UBAR = "reduced velocity (1000 u_bar)"  # a sequence timeline: round(1000 u_bar)
TL_MACH = "mach_x1000"
#: Sequence timelines of real parameters are the parameter times this scale, rounded.
TIMELINE_SCALE = 1000

OUTPUTS = ("cl_re", "cl_im", "cm_re", "cm_im")  # the parts of core.conventions.OUTPUTS recorded per motion
METHOD_COLOURS = {"direct": (20, 20, 20), "eigenmode": (31, 119, 180), "arnoldi": (230, 110, 20)}

class RecordingError(Exception):
    """A recording cannot be written (bad path, viewer failure); str(e) is one line."""


# ----------------------------------------------------------------------------------------------------------------------
# Colours
# ----------------------------------------------------------------------------------------------------------------------


def sequence_of(value: float) -> int:
    """The sequence number of a real parameter on its timeline: round(TIMELINE_SCALE value)."""
    return int(round(TIMELINE_SCALE * float(value)))


def plane(z) -> np.ndarray:
    """Complex values as 2D-view positions (Re, -Im): the 2D view's y axis points down, so Im points up."""
    z = np.asarray(z, complex).ravel()
    return np.stack([z.real, -z.imag], axis=1)


# ----------------------------------------------------------------------------------------------------------------------
# Logging functions: each takes the RecordingStream, the solver's result object and the entity root
# ----------------------------------------------------------------------------------------------------------------------


def log_grid(rec, grid, root: str = "case", static: bool = True) -> None:
    """The O-grid lines and the airfoil outline (3D, z = 0, seen from +z)."""
    import rerun as rr

    x, y = grid.x, grid.y
    z = np.zeros_like(x)
    pts = np.stack([x, y, z], axis=-1)
    strips = [pts[i] for i in range(grid.ni)] + [pts[:, j] for j in range(grid.nj)]
    rec.log(f"{root}/grid/lines", rr.LineStrips3D(strips, colors=[(120, 120, 120)], radii=rr.Radius.ui_points(0.5)),
            rr.AnyValues(ni=grid.ni, nj=grid.nj, radius=grid.radius), static=static)
    rec.log(f"{root}/grid/airfoil", rr.LineStrips3D([pts[:, 0]], colors=[(0, 0, 0)], radii=rr.Radius.ui_points(2.0)),
            static=static)


def log_mesh_topology(rec, path: str, grid) -> None:
    """Static vertex positions and triangles of a grid mesh whose colours change along a timeline."""
    import rerun as rr

    rec.log(path, rr.Mesh3D.from_fields(vertex_positions=grid_vertices(grid), triangle_indices=grid_triangles(grid)),
            static=True)


def log_steady(rec, flow, root: str = "case", static: bool = True, topology: bool = True) -> None:
    """Local Mach number on the grid (coloured mesh and colour bar), surface Cp, shocks. topology False: only the
    vertex colours of the mesh (its positions and triangles were logged once with :func:`log_mesh_topology`)."""
    import rerun as rr

    grid = flow.grid
    mach = np.asarray(flow.node_mach, float)
    lo, hi = mach_range(flow.max_mach)
    colours = mach_colours(mach.ravel(), hi)
    mesh = (rr.Mesh3D(vertex_positions=grid_vertices(grid), triangle_indices=grid_triangles(grid), vertex_colors=colours)
            if topology else rr.Mesh3D.from_fields(vertex_colors=colours))
    rec.log(f"{root}/steady/mach", mesh,
            rr.AnyValues(mach=mach.ravel(), colour_range=[lo, hi], max_mach=flow.max_mach), static=static)
    _log_mach_scale(rec, f"{root}/steady/mach_scale", hi, static)
    surf = flow.surface
    x_min = float(np.min(surf.x))
    for side in ("upper", "lower"):
        xs, cps, _ = surf.side(side)
        rec.log(f"{root}/steady/cp/{side}",
                rr.LineStrips2D([np.stack([xs, cps], axis=1)],
                                colors=[(200, 30, 30) if side == "upper" else (30, 60, 200)],
                                radii=rr.Radius.ui_points(1.5), labels=[f"Cp {side}"], show_labels=False),
                rr.AnyValues(x=xs, cp=cps), static=static)
    shocks = flow.shocks
    if shocks:
        px = np.array([s["x"] for s in shocks], float)
        py = np.array([np.interp(s["x"], *surf.side(s["surface"])[:2]) for s in shocks])
        rec.log(f"{root}/steady/shocks",
                rr.Points2D(np.stack([px, py], 1), radii=rr.Radius.ui_points(6.0), colors=[(0, 0, 0)],
                            labels=[f"shock {s['surface']} x/c = {s['x']:.3f}, M ahead {s['mach_ahead']:.3f}"
                                    for s in shocks]),
                static=static)
    else:
        rec.log(f"{root}/steady/shocks", rr.Clear(recursive=False), static=static)
    series = []
    for side, col in (("upper", (200, 30, 30)), ("lower", (30, 60, 200))):
        xs, cps, _ = surf.side(side)
        series.append({"name": f"-Cp {side}", "x": xs, "y": -cps, "colour": col, "style": "line"})
    for s_ in shocks:
        xs, cps, _ = surf.side(s_["surface"])
        series.append({"name": f"shock {s_['surface']} x/c {s_['x']:.3f}", "x": [s_["x"]],
                       "y": [-np.interp(s_["x"], xs, cps)], "colour": (0, 0, 0), "style": "points", "width": 5.0})
    log_plot(rec, f"{root}/plots/cp", series, "x/c", "-Cp", static=static)
    rec.log(f"{root}/steady/cp/chord", rr.LineStrips2D([[[x_min, 0.0], [1.0, 0.0]]], colors=[(160, 160, 160)],
                                                       radii=rr.Radius.ui_points(0.5)), static=static)


def _log_mach_scale(rec, path: str, hi: float, static: bool) -> None:
    """A colour bar below the airfoil, from x = -0.5 to 1.5 chords at y = -0.9..-0.8, with ticks every 0.2."""
    import rerun as rr

    n = 61
    values = np.linspace(0.0, hi, n)
    xs = -0.5 + 2.0 * values / hi
    y0, y1 = -0.9, -0.8
    verts = np.concatenate([np.stack([xs, np.full(n, y0), np.zeros(n)], 1), np.stack([xs, np.full(n, y1), np.zeros(n)], 1)])
    tri = []
    for k in range(n - 1):
        tri += [(k, k + 1, n + k + 1), (k, n + k + 1, n + k)]
    cols = mach_colours(np.concatenate([values, values]), hi)
    rec.log(path, rr.Mesh3D(vertex_positions=verts, triangle_indices=np.array(tri, np.uint32), vertex_colors=cols),
            static=static)
    ticks = np.array(sorted({0.0, 0.5, 1.0, round(hi, 10)}))
    rec.log(f"{path}/ticks",
            rr.Points3D(np.stack([-0.5 + 2.0 * ticks / hi, np.full(ticks.size, y0 - 0.03), np.zeros(ticks.size)], 1),
                        radii=rr.Radius.ui_points(2.0), colors=[(0, 0, 0)],
                        labels=[("M " if t == 0 else "") + f"{t:g}" + (" sonic" if abs(t - 1.0) < 1e-9 else "") for t in ticks],
                        show_labels=True),
            static=static)


def log_newton_plot(rec, history, root: str = "case", static: bool = True) -> None:
    """The Newton history (log10 scaled residual per step) as a static plot (the streamed series is on the
    newton_step timeline)."""
    it = np.array([h.iteration for h in history], float)
    res = np.array([math.log10(max(h.residual, 1e-300)) for h in history])
    log_plot(rec, f"{root}/plots/newton", [{"name": "log10 residual", "x": it, "y": res, "colour": (20, 20, 20),
                                            "style": "line"}], "Newton step", "log10 scaled residual", static=static)


class NewtonLogger:
    """solve_steady(callback=...) that logs every Newton step as it is taken (streams when the recording does).

    The step number on the newton_step timeline is NewtonStep.iteration, continued across the points of a sweep
    (:meth:`next_point` also puts the steps of a point on the mach_x1000 timeline)."""

    def __init__(self, rec, root: str = "case", chain=None):
        self.rec, self.root, self.chain = rec, root, chain
        self.steps = []
        self.base = 0
        self.last = 0
        self.mach_seq = None

    def next_point(self, mach: float) -> None:
        """Start the next point of a sweep at this Mach number: its steps continue the step count."""
        self.base = self.last
        self.mach_seq = sequence_of(mach)

    def __call__(self, step) -> None:
        import rerun as rr

        self.steps.append(step)
        self.last = self.base + int(step.iteration)
        self.rec.reset_time()
        if self.mach_seq is not None:
            self.rec.set_time(TL_MACH, sequence=self.mach_seq)
        self.rec.set_time(TL_NEWTON, sequence=self.last)
        self.rec.log(f"{self.root}/steady/newton/log10_residual", rr.Scalars(math.log10(max(step.residual, 1e-300))))
        self.rec.log(f"{self.root}/steady/newton/mach", rr.Scalars(float(step.mach)))
        self.rec.reset_time()
        if self.chain is not None:
            self.chain(step)


class KrylovLogger:
    """eigenmodes(callback=...) that logs the converged eigenvalues after each Krylov round, and the work done."""

    def __init__(self, rec, root: str = "case", chain=None):
        self.rec, self.root, self.chain = rec, root, chain
        self.events = 0

    def __call__(self, progress) -> None:
        import rerun as rr

        self.events += 1
        self.rec.set_time(TL_KRYLOV, sequence=self.events)
        self.rec.log(f"{self.root}/spectrum/krylov/matvecs", rr.Scalars(float(progress.matvecs)))
        if progress.stage != "iterate":
            lam = np.asarray(progress.eigenvalues, complex)
            self.rec.log(f"{self.root}/spectrum/krylov",
                         rr.Points2D(plane(lam), radii=rr.Radius.ui_points(3.0), colors=[(120, 120, 120)]),
                         rr.AnyValues(stage=progress.stage, round=int(progress.round), re=lam.real, im=lam.imag))
        self.rec.reset_time()
        if self.chain is not None:
            self.chain(progress)


def _axis_ticks(rec, path: str, span: float, static: bool) -> None:
    """Labelled tick marks on the real and imaginary axes of a complex plane drawn at (Re, -Im)."""
    import rerun as rr

    t = nice_ticks(-span, span, 6)
    t = t[(np.abs(t) > 1e-12) & (np.abs(t) <= span)]
    pos = np.concatenate([np.stack([t, np.zeros(t.size)], 1), np.stack([np.zeros(t.size), -t], 1)])
    labels = [f"{v:g}" for v in t] + [f"{v:g}j" for v in t]
    rec.log(path, rr.Points2D(pos, radii=rr.Radius.ui_points(2.0), colors=[(150, 150, 150)], labels=labels,
                              show_labels=True), static=static)


def region_outline(region) -> np.ndarray | None:
    """The outline of a Circle or Box region as 2D-view points (None for a Count region)."""
    if isinstance(region, Circle):
        t = np.linspace(0.0, 2 * np.pi, 181)
        return plane(region.center + region.radius * np.exp(1j * t))
    if isinstance(region, Box):
        return plane([complex(region.x0, region.y0), complex(region.x1, region.y0), complex(region.x1, region.y1),
                       complex(region.x0, region.y1), complex(region.x0, region.y0)])
    return None


def log_spectrum(rec, spectrum, root: str = "case", static: bool = True, ritz=None) -> None:
    """Eigenvalues in the complex plane, with the region, the shift and (optionally) the ROM's Ritz values."""
    import rerun as rr

    lam = np.asarray(spectrum.eigenvalues, complex)
    region = spectrum.region
    rec.log(f"{root}/spectrum/eigenvalues",
            rr.Points2D(plane(lam), radii=rr.Radius.ui_points(4.0), colors=[(31, 119, 180)]),
            rr.AnyValues(re=lam.real, im=lam.imag, residual=np.asarray(spectrum.residuals, float),
                         complete=bool(spectrum.complete), reason=str(spectrum.reason)),
            static=static)
    outline = region_outline(region)
    if outline is not None:
        rec.log(f"{root}/spectrum/region",
                rr.LineStrips2D([outline], colors=[(60, 160, 60)], radii=rr.Radius.ui_points(1.0),
                                labels=[region.describe()], show_labels=False),
                static=static)
    s = complex(spectrum.sigma)
    rec.log(f"{root}/spectrum/shift",
            rr.Points2D(plane([s]), radii=rr.Radius.ui_points(6.0), colors=[(60, 160, 60)],
                        labels=[f"shift {s.real:g}{s.imag:+g}j"], show_labels=True),
            rr.AnyValues(re=s.real, im=s.imag), static=static)
    span = max(1.0, float(np.max(np.abs(lam))) if lam.size else 1.0)
    rec.log(f"{root}/spectrum/axes",
            rr.LineStrips2D([[[-span, 0.0], [span, 0.0]], [[0.0, span], [0.0, -span]]], colors=[(150, 150, 150)],
                            radii=rr.Radius.ui_points(0.5)),
            static=static)
    _axis_ticks(rec, f"{root}/spectrum/axes/ticks", span, static)
    if ritz is not None:
        r = np.asarray(ritz, complex)
        rec.log(f"{root}/spectrum/ritz",
                rr.Points2D(plane(r), radii=rr.Radius.ui_points(3.0), colors=[(230, 110, 20)]),
                rr.AnyValues(re=r.real, im=r.imag), static=static)


def mode_field(ops, vector) -> np.ndarray:
    """A right eigenvector x2 of the pencil on the (ni, nj) grid (both sides of the wake cut)."""
    return ops.system.grid_field(np.asarray(vector))


def log_modes(rec, ops, spectrum, n_modes: int, phases: int = 16, root: str = "case") -> list[int]:
    """The first n_modes eigenmodes (in the spectrum's order: nearest the shift first). For each: its real part
    (static, case/modes/mode_KK), the same on the mode timeline (case/modes/shape, one mode per step, with the exact
    complex values) and the real part of x e^{2 pi j p / P} over one period on the phase timeline
    (case/modes/phase/mode_KK). Returns the indices of the modes recorded."""
    import rerun as rr

    grid = ops.steady.grid
    verts, tris = grid_vertices(grid), grid_triangles(grid)
    lam = np.asarray(spectrum.eigenvalues, complex)
    picked = list(range(min(int(n_modes), lam.size)))
    if not picked:
        return picked
    rec.log(f"{root}/modes/shape", rr.Mesh3D.from_fields(vertex_positions=verts, triangle_indices=tris), static=True)
    for k in picked:
        f = mode_field(ops, spectrum.right[:, k]).ravel()
        scale = float(np.max(np.abs(f))) or 1.0
        label = f"mode {k}: lam = {lam[k].real:.4f}{lam[k].imag:+.4f}j"
        rec.log(f"{root}/modes/mode_{k:02d}",
                rr.Mesh3D(vertex_positions=verts, triangle_indices=tris,
                          vertex_colors=diverging_colours(f.real, scale)),
                rr.AnyValues(eigenvalue_re=lam[k].real, eigenvalue_im=lam[k].imag, label=label), static=True)
        rec.set_time(TL_MODE, sequence=k)
        rec.log(f"{root}/modes/shape", rr.Mesh3D.from_fields(vertex_colors=diverging_colours(f.real, scale)),
                rr.AnyValues(mode_re=f.real, mode_im=f.imag, eigenvalue_re=lam[k].real, eigenvalue_im=lam[k].imag))
        rec.log(f"{root}/spectrum/selected",
                rr.Points2D(plane([lam[k]]), radii=rr.Radius.ui_points(8.0), colors=[(220, 20, 20)],
                            labels=[label], show_labels=True))
        rec.reset_time()
        path = f"{root}/modes/phase/mode_{k:02d}"
        rec.log(path, rr.Mesh3D.from_fields(vertex_positions=verts, triangle_indices=tris), static=True)
        for p in range(int(phases)):
            rec.set_time(TL_PHASE, sequence=p)
            rot = (f * np.exp(2j * np.pi * p / phases)).real
            rec.log(path, rr.Mesh3D.from_fields(vertex_colors=diverging_colours(rot, scale)))
        rec.reset_time()
    return picked


def log_response(rec, omega, responses: dict, root: str = "case") -> None:
    """Frequency responses on the omega_bar timeline. responses: {method: {motion: (cl (F,), cm (F,))}}, complex."""
    import rerun as rr

    w = np.asarray(omega, float)
    seq = np.array([sequence_of(v) for v in w])
    if np.unique(seq).size != seq.size:
        raise RecordingError(f"reduced frequencies closer than 1/{TIMELINE_SCALE} cannot share the "
                             f"{TL_OMEGA} timeline")
    rec.log(f"{root}/response/omega", rr.AnyValues(omega=w), static=True)
    for method, per_motion in responses.items():
        colour = METHOD_COLOURS.get(method, (100, 100, 100))
        light = tuple(int(c + 0.55 * (255 - c)) for c in colour)
        for motion, (cl, cm) in per_motion.items():
            values = {"cl_re": np.real(cl), "cl_im": np.imag(cl), "cm_re": np.real(cm), "cm_im": np.imag(cm)}
            for q, v in values.items():
                path = f"{root}/response/{method}/{motion}/{q}"
                col = colour if q.endswith("_re") else light
                name = f"{method} {'Re' if q.endswith('_re') else 'Im'} {q[:2]}"
                if method == "direct":
                    style = rr.SeriesLines(colors=[col], names=[name], widths=[2.0])
                else:
                    style = rr.SeriesPoints(colors=[col], names=[name], markers=["circle" if method == "eigenmode"
                                                                                  else "cross"], marker_sizes=[3.0])
                rec.log(path, style, static=True)
                rec.send_columns(path, indexes=[rr.TimeColumn(TL_OMEGA, sequence=seq)],
                                 columns=rr.Scalars.columns(scalars=np.asarray(v, float)))
    for motion in MOTIONS:
        for q, label in (("cl", "c_l"), ("cm", "c_m")):
            series = []
            for method, per_motion in responses.items():
                if motion not in per_motion:
                    continue
                v = per_motion[motion][0 if q == "cl" else 1]
                colour = METHOD_COLOURS.get(method, (100, 100, 100))
                light = tuple(int(c + 0.55 * (255 - c)) for c in colour)
                style = "line" if method == "direct" else "points"
                series.append({"name": f"{method} Re", "x": w, "y": np.real(v), "colour": colour, "style": style})
                series.append({"name": f"{method} Im", "x": w, "y": np.imag(v), "colour": light, "style": style})
            if series:
                log_plot(rec, f"{root}/plots/response/{motion}_{q}", series, "omega_bar = omega c / V",
                         f"{label} per unit {'h/c' if motion == 'plunge' else 'radian'} ({motion})")


def log_locus(rec, locus, root: str = "case", static: bool = True, timelines: bool = True) -> None:
    """Root locus (structural units) branch by branch, coloured by reduced velocity; the flutter point; damping and
    frequency against u_bar on the u_bar timeline (structural branches)."""
    import rerun as rr

    u = np.asarray(locus.u_bar, float)
    ev = np.asarray(locus.eigenvalues, complex)
    lo, hi = float(u[0]), float(u[-1])
    cols = sequential_colours(0.5 * (u[:-1] + u[1:]), lo, hi)
    structural = np.asarray(locus.branch_is_structural, bool)
    rec.log(f"{root}/locus", rr.AnyValues(u_bar=u, structural_branches=np.flatnonzero(structural)), static=static)
    for b in range(ev.shape[1]):
        pos = plane(ev[:, b])
        segs = np.stack([pos[:-1], pos[1:]], axis=1)
        rec.log(f"{root}/locus/branch_{b:02d}",
                rr.LineStrips2D(segs, colors=cols, radii=rr.Radius.ui_points(2.0 if structural[b] else 1.0)),
                rr.AnyValues(re=ev[:, b].real, im=ev[:, b].imag, structural=bool(structural[b])),
                static=static)
    f = locus.flutter
    if f is not None:
        lam = complex(f.eigenvalue) if f.eigenvalue != 0 else complex(0.0, f.frequency_ratio)
        rec.log(f"{root}/locus/flutter",
                rr.Points2D(plane([lam]), radii=rr.Radius.ui_points(9.0), colors=[(220, 20, 20)],
                            labels=[f"flutter u_bar = {f.reduced_velocity:.4g}, omega/omega_alpha = "
                                    f"{f.frequency_ratio:.4g}"], show_labels=True),
                rr.AnyValues(reduced_velocity=f.reduced_velocity, speed_index=f.speed_index,
                             frequency_ratio=f.frequency_ratio, omega_bar=f.omega_bar, branch=int(f.branch)),
                static=static)
    else:
        rec.log(f"{root}/locus/flutter", rr.Clear(recursive=False), static=static)
    span = max(1.5, 1.2 * float(np.max(np.abs(ev[:, structural].imag))) if structural.any() else 1.5)
    rec.log(f"{root}/locus/axes",
            rr.LineStrips2D([[[-span, 0.0], [span, 0.0]], [[0.0, span], [0.0, -span]]], colors=[(150, 150, 150)],
                            radii=rr.Radius.ui_points(0.5)), static=static)
    _axis_ticks(rec, f"{root}/locus/axes/ticks", span, static)
    if not timelines:
        return
    seq = np.array([sequence_of(v) for v in u])
    if np.unique(seq).size != seq.size:
        raise RecordingError(f"reduced velocities closer than 1/{TIMELINE_SCALE} cannot share the {TL_UBAR} timeline")
    shown = [b for b in range(ev.shape[1]) if structural[b]]
    if f is not None and f.branch not in shown:
        shown.append(int(f.branch))
    for b in shown:
        for kind, v in (("damping", ev[:, b].real), ("frequency", ev[:, b].imag)):
            path = f"{root}/locus/{kind}/branch_{b:02d}"
            rec.log(path, rr.SeriesLines(names=[f"branch {b}"]), static=True)
            rec.send_columns(path, indexes=[rr.TimeColumn(TL_UBAR, sequence=seq)],
                             columns=rr.Scalars.columns(scalars=np.asarray(v, float)))
    rec.send_columns(f"{root}/locus/current", indexes=[rr.TimeColumn(TL_UBAR, sequence=seq)],
                     columns=rr.Points2D.columns(positions=plane(ev[:, shown]).reshape(-1, 2)).partition(
                         [len(shown)] * u.size))


def log_boundary_point(rec, mach: float, case=None, spectrum=None, message: str = "", root: str = "case",
                       boundary_root: str = "boundary") -> None:
    """One Mach point of a flutter-boundary sweep on the timeline mach_x1000: its steady field, Cp, eigenvalues
    (the Ritz values of its reduced-order model and, if given, the spectrum), root locus and flutter point, and the
    boundary scalars (speed index, frequency ratio, omega_bar, reduced velocity) when it flutters. case None: the
    point failed (message says why)."""
    import rerun as rr

    rec.set_time(TL_MACH, sequence=sequence_of(mach))
    rec.log(f"{boundary_root}/status", rr.TextDocument(f"M = {mach:g}: {message}"))
    if case is None:  # nothing of an earlier point may show at this Mach number
        for sub in ("steady", "plots", "spectrum", "locus"):
            rec.log(f"{root}/{sub}", rr.Clear(recursive=True))
    else:
        log_steady(rec, case.steady, root=root, static=False, topology=False)
        ritz = case.rom.info.get("ritz")
        if spectrum is not None:
            log_spectrum(rec, spectrum, root=root, static=False, ritz=ritz)
        elif ritz is not None:
            r = np.asarray(ritz, complex)
            rec.log(f"{root}/spectrum/ritz", rr.Points2D(plane(r), radii=rr.Radius.ui_points(3.0),
                                                        colors=[(230, 110, 20)]), rr.AnyValues(re=r.real, im=r.imag))
        log_locus(rec, case.locus, root=root, static=False, timelines=False)
        f = case.flutter
        if f is not None:
            for name in ("speed_index", "frequency_ratio", "omega_bar", "reduced_velocity"):
                rec.log(f"{boundary_root}/{name}", rr.Scalars(float(getattr(f, name))))
    rec.reset_time()


def log_boundary(rec, points: list[dict], boundary_root: str = "boundary") -> None:
    """The boundary itself (static): AnyValues of every point (mach, status, speed_index, frequency_ratio,
    omega_bar, reduced_velocity; NaN where there is no flutter) and the plots of speed index and frequency ratio
    against Mach number. points: dicts with those keys (floats, status a string)."""
    import rerun as rr

    keys = ("speed_index", "frequency_ratio", "omega_bar", "reduced_velocity")
    mach = np.array([p["mach"] for p in points], float)
    cols = {k: np.array([p.get(k, math.nan) for p in points], float) for k in keys}
    rec.log(f"{boundary_root}/points", rr.AnyValues(mach=mach, status=[p["status"] for p in points], **cols),
            static=True)
    for k, label in (("speed_index", "flutter speed index u_bar / sqrt(mu)"),
                     ("frequency_ratio", "omega / omega_alpha at flutter")):
        log_plot(rec, f"{boundary_root}/plots/{k}",
                 [{"name": label.split(" at")[0], "x": mach, "y": cols[k], "colour": (200, 30, 30), "style": "line"},
                  {"name": "points", "x": mach, "y": cols[k], "colour": (20, 20, 20), "style": "points",
                   "width": 4.0}], "free-stream Mach number", label)


def versions() -> dict:
    """Versions of eigenfoil (and its git commit), Python, numpy, scipy and rerun-sdk, for the info panel."""
    import rerun

    try:
        ef = distribution_version("eigenfoil")
    except PackageNotFoundError:
        ef = "unknown"
    commit = "unknown"
    try:
        out = subprocess.run(["git", "-C", str(Path(__file__).resolve().parents[1]), "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True, timeout=5)
        if out.returncode == 0:
            commit = out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return {"eigenfoil": ef, "git": commit, "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "rerun-sdk": rerun.__version__}


def info_markdown(title: str, parameters: dict, timings: dict, notes: list[str] = ()) -> str:
    """A Markdown page: title, tables of the parameters, timings (s) and versions, and the notes if any."""
    lines = [f"# {title}", "", "## Case", "", "| parameter | value |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in parameters.items()]
    lines += ["", "## Timings (s)", "", "| stage | seconds |", "|---|---|"]
    lines += [f"| {k} | {v:.3f} |" for k, v in timings.items()]
    lines += ["", "## Versions", "", "| package | version |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in versions().items()]
    if notes:
        lines += ["", "## Reading the views", ""] + [f"- {n}" for n in notes]
    return "\n".join(lines) + "\n"


def log_info(rec, text: str, root: str = "case") -> None:
    """Log the Markdown text as a static TextDocument at root/info."""
    import rerun as rr

    rec.log(f"{root}/info", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)


VIEW_NOTES = [
    "Lengths in chords, leading edge at (0, 0), trailing edge at (1, 0); reduced frequency omega_bar = omega c / V.",
    "Local Mach number: blue (M = 0) to white (M = 1, sonic) to red (M = top of the colour bar); the bar under "
    "the airfoil states the scale.",
    "Surface Cp: upper surface red, lower blue; the view's y axis points down, so negative Cp is drawn upward.",
    "Complex planes (eigenvalues, root locus) are drawn with Im pointing up; eigenvalues lam are chord-based "
    "reduced complex frequencies (a mode ~ e^{lam t}, t in c/V); stable modes have Re lam < 0.",
    "Eigenmodes: the real part of the potential of the mode (largest entry real positive), blue negative, white "
    "zero, red positive, scaled to the mode's largest modulus; tabs 'mode K' (static), 'modes (timeline mode)' "
    "(one mode per step) and 'mode K (timeline phase)' (Re(x e^{2 pi j p/P}) over one period).",
    "Frequency response: complex coefficients per unit motion (plunge h/c positive down, pitch per radian nose-up "
    "about the pitch axis), time factor e^{j omega t}; direct = lines, eigenmode and Arnoldi-Ritz ROMs = points; "
    "darker Re, lighter Im; the second tab plots the same on the timeline omega_bar_x1000 (1000 omega_bar).",
    "Root locus: lam_tau in structural units (Im = omega/omega_alpha, Re = damping rate), coloured by reduced "
    "velocity u_bar = V/(b omega_alpha) from dark violet (low) to yellow (high); the red dot is the flutter point; "
    f"damping and frequency against u_bar on the timeline '{TL_UBAR}'.",
]


# ----------------------------------------------------------------------------------------------------------------------
# Files and viewers
# ----------------------------------------------------------------------------------------------------------------------

def check_output_path(path) -> Path:
    """The output .rrd path, or a one-line RecordingError (suffix, missing or unwritable folder, a directory)."""
    p = Path(path).expanduser()
    if p.suffix != ".rrd":
        raise RecordingError(f"output file must end in .rrd, got {str(path)!r}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.exists():
        raise RecordingError(f"output folder {str(parent)!r} does not exist")
    if not parent.is_dir():
        raise RecordingError(f"output folder {str(parent)!r} is not a folder")
    if p.is_dir():
        raise RecordingError(f"output path {str(p)!r} is a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise RecordingError(f"output folder {str(parent)!r} is not writable")
    return p


class Recording:
    """A RecordingStream writing to a temporary file next to ``path`` (and optionally streaming to a gRPC viewer),
    renamed to ``path`` by :meth:`commit`. Used as a context manager: leaving it without a commit (an error, an
    interrupt) disconnects and deletes the temporary file, so nothing is left under the final name."""

    def __init__(self, path, *, grpc_url: str | None = None, blueprint=None, recording_id: str | None = None):
        self.path = check_output_path(path)
        self.grpc_url = grpc_url
        self.blueprint = blueprint
        self.recording_id = recording_id
        self.rec = None
        self.work: Path | None = None  # private temporary folder of the file sink
        self.tmp: Path | None = None
        self.committed = False
        self.seconds = 0.0

    def __enter__(self):
        if self.rec is None:
            self.open()
        return self

    def open(self) -> "Recording":
        """Create the stream, writing to a file in a private temporary folder (RecordingError if the output folder
        is not writable). The output folder sees nothing until :meth:`commit`: the file sink's writer runs in
        its own thread and may still (re)create its file while an interrupted run closes."""
        import rerun as rr

        self.t0 = time.perf_counter()
        os.unlink(self._part_file())  # the folder must take a file (os.access says yes to root even for /proc)
        self.work = Path(tempfile.mkdtemp(prefix="eigenfoil-recording-"))
        self.tmp = self.work / (self.path.name + ".part")
        self.rec = rr.RecordingStream(APP_ID, recording_id=self.recording_id)
        sinks = [rr.FileSink(str(self.tmp))]
        if self.grpc_url:
            sinks.append(rr.GrpcSink(self.grpc_url))
        self.rec.set_sinks(*sinks, default_blueprint=self.blueprint)
        return self

    def _part_file(self) -> Path:
        """A new empty temporary file next to ``path`` (RecordingError if the output folder is not writable)."""
        try:
            fd, part = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".part", dir=self.path.parent)
        except OSError as exc:
            raise RecordingError(f"output folder {str(self.path.parent)!r} is not writable "
                                 f"({exc.strerror or exc})") from None
        os.close(fd)
        return Path(part)

    def send_blueprint(self, blueprint) -> None:
        """Replace the default blueprint (once the layout depends on results, e.g. the number of modes)."""
        self.rec.send_blueprint(blueprint, make_active=True, make_default=True)

    def commit(self) -> Path:
        """Flush, copy the file next to ``path`` under a temporary name and rename it to ``path`` (atomic)."""
        self.rec.flush(timeout_sec=60.0)
        self.rec.disconnect()
        atomic_write(self.path, self.tmp.read_bytes())
        self.committed = True
        shutil.rmtree(self.work, ignore_errors=True)
        self.seconds = time.perf_counter() - self.t0
        return self.path

    def __exit__(self, exc_type, exc, tb):
        if not self.committed:
            try:
                if self.rec is not None:
                    self.rec.disconnect()
            finally:
                if self.work is not None:
                    shutil.rmtree(self.work, ignore_errors=True)
        return False


class Clock:
    """Accumulates the time spent in the calls made through it: clock(fn, *args, **kwargs)."""

    def __init__(self):
        self.seconds = 0.0

    def __call__(self, fn, *args, **kwargs):
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            self.seconds += time.perf_counter() - t0


