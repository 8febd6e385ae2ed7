"""The unsteady Euler reference: the airfoil in harmonic pitch and plunge, by the Euler equations of
core.references.euler on a moving grid, in two independent ways:

* time-linearised in the frequency domain (:class:`LinearisedEuler`): the discrete residual R(W, x, x_dot, Gamma)
  of the JST scheme linearised exactly about the steady solution by complex steps (its Jacobian coloured, 4 x 56
  complex residuals on 129x51), the far field and its vortex included, and for each frequency one sparse LU of

      [ j w A + dR/dW      dR/dGamma ] [ W' ]       [ dR/dx x' + j w dR/dx_dot x' ]
      [ -M/2 dc_l/dW           1     ] [ G' ]  =  - [ -M/2 dc_l/dx x'              ]

  (A the cell areas, G the far field's vortex strength Gamma = c_l M / 2, x' the motion's node displacement);
* time-marching (:func:`march`): the same residual on the grid moved in time, dual time stepping with second-order
  backward differences in physical time and the steady solver's Runge-Kutta/JST iteration in pseudo-time
  (core.references.euler.Euler.step with ``bdf``), the first harmonics of c_l, c_m and Cp from the last period.

The motion is rigid: the grid turns and translates with the airfoil (:class:`RigidMotion`), so every cell keeps its
area and the faces' swept areas (core.references.euler.Mesh.face_speeds) sum to zero around each cell, the geometric
conservation law of a rigid motion; a uniform flow stays uniform (tests/test_euler_unsteady.py).

Normalisation: as the steady solver, free-stream density 1, pressure 1 / gamma, speed M in units of the free-stream
sound speed, chord 1, so its time unit is c / a_inf. The reduced frequency omega_bar = omega c / V of the project
(docs/conventions.md) is therefore omega = omega_bar M here. Motions and loads follow the project's conventions:
plunge h positive down per unit h/c, pitch alpha positive nose-up per radian about the pitch axis x_p, c_l normal to
the free stream positive up, c_m nose-up about the (moving) pitch axis, complex first-harmonic amplitudes with the
time factor exp(j omega t) per unit motion.

It shares no code with the full potential: it takes only the grid's node coordinates.
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import CubicSpline

from ..sparse_lu import factorise
from ..typical_section import qhat_from_coefficients, vg_flutter_refined
from .euler import Euler, Mesh

__all__ = ["RigidMotion", "SteadyEuler", "steady_euler", "LinearisedEuler", "EulerResponse", "MarchResult",
           "march", "bdf2_symbol", "first_harmonic", "vg_flutter", "wake_delay", "REFERENCE_RADIUS",
           "reference_shape"]

MOTIONS = ("plunge", "pitch")
STEP = 1e-30  # complex step
STENCIL = 3  # the JST residual of a cell depends on the cells up to 3 away along each grid line


@dataclass(frozen=True)
class RigidMotion:
    """Rigid pitch (nose-up, radians, about (x_p, 0) at rest) and plunge (down, chords) of the airfoil and its grid."""

    axis: float = 0.25

    def position(self, x, y, h: float, alpha: float):
        """Node coordinates after the finite motion (h, alpha): turned by alpha nose-up about the axis, then moved
        down by h."""
        ca, sa = np.cos(alpha), np.sin(alpha)
        return self.axis + (x - self.axis) * ca + y * sa, -(x - self.axis) * sa + y * ca - h

    def velocity(self, x, y, h: float, alpha: float, h_dot: float, alpha_dot: float):
        """Node velocities of the motion at (h, alpha) moving at (h_dot, alpha_dot); x, y the nodes at rest."""
        ca, sa = np.cos(alpha), np.sin(alpha)
        return (alpha_dot * (-(x - self.axis) * sa + y * ca),
                alpha_dot * (-(x - self.axis) * ca - y * sa) - h_dot)

    def shape(self, x, y, motion: str):
        """Node displacement per unit motion, linearised: plunge (0, -1), pitch (y, -(x - x_p))."""
        if motion == "plunge":
            return np.zeros_like(x), -np.ones_like(y)
        if motion == "pitch":
            return np.asarray(y, float).copy(), -(np.asarray(x, float) - self.axis)
        raise ValueError(f"unknown motion {motion!r}: expected one of {MOTIONS}")

    def points(self, h: float, alpha: float, x0: float, y0: float):
        """A point (x0, y0) of the airfoil after the motion (h, alpha)."""
        return self.position(np.asarray(x0), np.asarray(y0), h, alpha)


def residual(solver: Euler, W: np.ndarray) -> np.ndarray:
    """The steady JST residual (convective minus dissipative fluxes out of each cell) of ``solver`` at W."""
    st = solver.state(W)
    return solver.convective(W, st) - solver.dissipation(W, st)


def loads(solver: Euler, W: np.ndarray, axis_point) -> tuple:
    """Per wall face: the contributions to c_l (normal to the free stream) and c_m (nose-up about ``axis_point``)
    and the wall pressure, for the state W on the solver's mesh."""
    pw = solver.wall_pressure(solver.prim(W)[3])
    fx, fy = solver.face_forces(pw)
    ca, sa = np.cos(solver.alpha), np.sin(solver.alpha)
    m = solver.m
    cl = (-fx * sa + fy * ca) / solver.qinf
    cm = -((m.wx - axis_point[0]) * fy - (m.wy - axis_point[1]) * fx) / solver.qinf
    return cl, cm, pw


# ----------------------------------------------------------------------------------------------------------------------
# the reference's grid
# ----------------------------------------------------------------------------------------------------------------------

#: The outer radius (chords) of the reference's grid. The characteristic far field reflects part of every wave
#: that reaches it, and on the project's 10 chords the reflections were of the unsteady loads' order: NACA 64A010,
#: M 0.5, Isogai case A, speed index 2.118 at 10 chords, 1.993 at 30 and 1.958 at 60 (the full potential 1.948;
#: docs/validation.md). Its Runge-Kutta iteration needs 129 nodes around at least to converge on such a grid.
REFERENCE_RADIUS = 60.0


def outward_ratio(nj: int, radius: float, wall_spacing: float) -> float:
    """The ratio q of geometric spacings h0 q^k, k < nj - 1, that reach ``radius`` (chords) from the wall."""
    lo, hi = 1.0 + 1e-9, 2.0
    for _ in range(100):
        q = 0.5 * (lo + hi)
        if wall_spacing * (q ** (nj - 1) - 1) / (q - 1) > radius:
            hi = q
        else:
            lo = q
    return 0.5 * (lo + hi)


def reference_shape(nj: int, radius: float = 10.0, reference_radius: float = REFERENCE_RADIUS) -> tuple[int, float]:
    """(node lines outward, wall spacing) of the reference's grid for a case on an O-grid of ``nj`` lines to
    ``radius``: the same wall spacing (core.grid's default 0.25 / (nj - 1)) and outward spacing ratio, continued to
    ``reference_radius``."""
    h0 = 0.25 / (nj - 1)
    q = outward_ratio(nj, radius, h0)
    n = int(np.ceil(np.log(1 + reference_radius * (q - 1) / h0) / np.log(q))) + 1
    return max(n, nj), h0


# ----------------------------------------------------------------------------------------------------------------------
# the steady state
# ----------------------------------------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class SteadyEuler:
    """A steady Euler solution with its solver: state W (4, NI, NJ), the vortex Gamma, c_l, c_d, the residual's
    drop and iterations, and the grid's node coordinates (x, y)."""

    solver: Euler
    W: np.ndarray = field(repr=False)
    gamma: float
    cl: float
    cd: float
    drop: float
    iterations: int
    newton_steps: int
    residual: float  # largest |R| / area after the Newton steps
    seconds: float
    x: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)


def steady_euler(x, y, mach: float, alpha_deg: float, *, drop: float = 5.0, iters: int = 20000,
                 max_seconds: float = 600.0, newton: int = 4, **scheme) -> SteadyEuler:
    """The steady Euler flow on the grid (x, y) (core.references.euler.solve_euler's scheme and far field), iterated
    to ``drop`` orders by the Runge-Kutta/JST scheme and then converged by up to ``newton`` Newton steps with the
    exact (complex-step) Jacobian, the vortex's Gamma included, so that the linearisation is about the discrete
    steady solution itself."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    t0 = time.perf_counter()
    solver = Euler(Mesh(x, y), mach, alpha_deg, **scheme)
    info = solver.solve(iters, drop, max_seconds)

    def state_residual(W, gamma):
        """(the solver with the vortex gamma, its residual at W, the largest |R| / area)."""
        at = solver.moved(solver.m, gamma_circ=gamma)
        R = residual(at, W)
        return at, R, float(np.max(np.abs(R) / at.m.area))

    W, gamma = solver.W, solver.gamma_circ
    s, R, res = state_residual(W, gamma)
    steps = 0
    while steps < newton and res >= 1e-11:
        cl = float(np.sum(loads(s, W, (0.25, 0.0))[0]))
        g_res = gamma - 0.5 * mach * cl if solver.vortex else 0.0
        try:
            dW, dG = _Jacobians(s, W, axis=0.25).solve(0.0, -R.ravel()[:, None], [-g_res])
        except RuntimeError:  # a singular steady Jacobian (SuperLU): keep the Runge-Kutta state
            break
        W1, gamma1 = W + dW[:, 0].real.reshape(W.shape), gamma + dG[0].real
        s1, R1, res1 = state_residual(W1, gamma1)
        if not res1 < res:  # Newton's method does not converge from here: keep the better state
            break
        W, gamma, s, R, res = W1, gamma1, s1, R1, res1
        steps += 1
    s.W = W
    cl, cd = s.forces(s.wall_pressure(s.prim(W)[3]))
    return SteadyEuler(solver=s, W=W, gamma=float(gamma), cl=float(cl), cd=float(cd), drop=info["drop"],
                       iterations=info["iterations"], newton_steps=steps, residual=res,
                       seconds=time.perf_counter() - t0, x=x, y=y)


# ----------------------------------------------------------------------------------------------------------------------
# the linearisation
# ----------------------------------------------------------------------------------------------------------------------

def wake_delay(flow: SteadyEuler) -> float:
    """The time (c / a_inf) in which vorticity shed at the trailing edge reaches the outer boundary, at the free
    stream's speed: the circulation inside the boundary at time t is the airfoil's at t minus this delay (Kelvin's
    theorem), and the far field's vortex carries it."""
    m = flow.solver.m
    x_out = float(np.max(m.fx.real))
    return (x_out - 1.0) / flow.solver.mach


def _colour_period(n: int) -> int:
    """The smallest period >= 2 STENCIL + 1 that divides n (the periodic i direction), or 0 if none up to 2 x."""
    for m in range(2 * STENCIL + 1, 4 * STENCIL + 2):
        if n % m == 0:
            return m
    return 0


def colours(NI: int, NJ: int) -> np.ndarray:
    """A colouring of the cells (NI, NJ) such that no two cells of one colour reach the same residual (both
    within STENCIL cells of it along a grid line): i mod m (periodic, m dividing NI, or a tail of its own colours)
    times j mod (2 STENCIL + 1)."""
    m = _colour_period(NI) or 2 * STENCIL + 1
    ci = np.arange(NI) % m
    full = (NI // m) * m
    ci[full:] = m + np.arange(NI - full)
    mj = 2 * STENCIL + 1
    cj = np.arange(NJ) % mj
    return ci[:, None] * mj + cj[None, :]


class _Jacobians:
    """The complex-step derivatives of the residual and the loads about (W, the solver's mesh at rest)."""

    def __init__(self, solver: Euler, W: np.ndarray, axis: float):
        self.solver, self.W, self.axis = solver, W, axis
        m = solver.m
        NI = m.NI
        self.shape = W.shape
        self.n = W.size
        self.area = np.tile(m.area.ravel(), 4)
        self.J = self._state_jacobian(solver, W)
        # the vortex: dR / dGamma
        if solver.vortex:
            s = solver.moved(m, gamma_circ=solver.gamma_circ + 1j * STEP)
            self.JG = (residual(s, W.astype(complex)).imag / STEP).ravel()
        else:
            self.JG = np.zeros(self.n)
        # the loads: per-face derivatives of (c_l, c_m, p_w) with respect to the first two cells' states
        ax = (axis, 0.0)
        self.L = np.zeros((2, self.n))
        P = []
        for j in (0, 1):
            for v in range(4):
                Wc = W.astype(complex)
                Wc[v, :, j] += 1j * STEP
                cl, cm, pw = (q.imag / STEP for q in loads(solver, Wc, ax))
                idx = np.ravel_multi_index((np.full(NI, v), np.arange(NI), np.full(NI, j)), W.shape)
                self.L[0, idx] += cl
                self.L[1, idx] += cm
                P.append((idx, pw))
        ri = np.concatenate([np.arange(NI)] * len(P))
        ci = np.concatenate([p[0] for p in P])
        self.P = sp.csr_matrix((np.concatenate([p[1] for p in P]), (ri, ci)), shape=(NI, self.n))

    def _state_jacobian(self, solver, W):
        """dR/dW (n x n, CSR) by coloured complex steps."""
        NI, NJ = solver.m.NI, solver.m.NJ
        col = colours(NI, NJ)
        ii, jj = np.meshgrid(np.arange(NI), np.arange(NJ), indexing="ij")
        offsets = [(0, 0)] + [(k, 0) for k in range(-STENCIL, STENCIL + 1) if k] + \
                  [(0, k) for k in range(-STENCIL, STENCIL + 1) if k]
        rows, cols, vals = [], [], []
        for c in range(int(col.max()) + 1):
            mask = col == c
            if not mask.any():
                continue
            # for each residual cell, the cell of colour c within its stencil (at most one), or none
            src_i = np.full((NI, NJ), -1)
            src_j = np.full((NI, NJ), -1)
            for di, dj in offsets:
                ni_, nj_ = (ii + di) % NI, jj + dj
                ok = (nj_ >= 0) & (nj_ < NJ)
                hit = ok.copy()
                hit[ok] = mask[ni_[ok], nj_[ok]]
                src_i[hit], src_j[hit] = ni_[hit], nj_[hit]
            has = src_i >= 0
            for v in range(4):
                Wc = W.astype(complex)
                Wc[v][mask] += 1j * STEP
                dR = residual(solver, Wc).imag / STEP
                for w in range(4):
                    r = np.ravel_multi_index((np.full(has.sum(), w), ii[has], jj[has]), W.shape)
                    s = np.ravel_multi_index((np.full(has.sum(), v), src_i[has], src_j[has]), W.shape)
                    rows.append(r)
                    cols.append(s)
                    vals.append(dR[w][has])
        n = W.size
        return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))

    def solve(self, s: complex, B: np.ndarray, Bg: np.ndarray, lag: complex = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """Solve the bordered system [[s A + J, dR/dGamma], [-M/2 dc_l/dW, 1]] [X; G] = [B; Bg] (s = j omega; 0:
        the steady Newton matrix) for the columns of B (n, k) and Bg (k,): one sparse LU of s A + J, the border by
        the Sherman-Morrison formula (it keeps the LU's pattern local). Returns (X, G)."""
        K = (self.J + sp.diags(s * self.area) if s != 0 else self.J).tocsc()
        lu = factorise(K)
        B = np.asarray(B).reshape(self.n, -1)
        Bg = np.atleast_1d(np.asarray(Bg, complex))
        if not self.solver.vortex:
            return lu.solve(B), np.zeros(B.shape[1], complex)
        r = -0.5 * self.solver.mach * lag * self.L[0]
        Y = lu.solve(np.column_stack([B, self.JG]))
        y1, y2 = Y[:, :-1], Y[:, -1]
        G = (Bg - r @ y1) / (1.0 - r @ y2)
        return y1 - np.outer(y2, G), G


@dataclass(frozen=True, eq=False)
class EulerResponse:
    """The first-harmonic response to one motion at the reduced frequencies ``omega_bar``: c_l, c_m (F,) and the
    wall pressure coefficient cp (F, NI wall faces, in the order of the steady solver's wall faces) per unit
    motion, and the wall faces' x/c at rest."""

    motion: str
    omega_bar: np.ndarray
    cl: np.ndarray
    cm: np.ndarray
    cp: np.ndarray = field(repr=False)
    x_wall: np.ndarray = field(repr=False)


class LinearisedEuler:
    """The time-linearised Euler equations about a :class:`SteadyEuler` flow for the rigid motions about the pitch
    axis ``axis`` (module docstring); :meth:`response` solves them per frequency, one sparse LU each."""

    def __init__(self, flow: SteadyEuler, axis: float = 0.25, vortex: str = "delayed"):
        t0 = time.perf_counter()
        self.flow, self.axis, self.vortex = flow, float(axis), vortex
        self.motion = RigidMotion(self.axis)
        s = flow.solver
        self.ops = _Jacobians(s, flow.W, self.axis)
        # the motions' right-hand sides: geometric (dR/dx x', dc/dx x') and grid-velocity (dR/dx_dot x') parts
        self.rhs = {}
        W = flow.W.astype(complex)
        for motion in MOTIONS:
            dx, dy = self.motion.shape(flow.x, flow.y, motion)
            c = self.motion.shape(np.array(0.25), np.array(0.0), motion)
            a = self.motion.shape(np.array(self.axis), np.array(0.0), motion)
            mesh = Mesh(flow.x + 1j * STEP * dx, flow.y + 1j * STEP * dy,
                        centre=(0.25 + 1j * STEP * c[0], 1j * STEP * c[1]))
            moved = s.moved(mesh)
            Rx = residual(moved, W).imag / STEP
            cl, cm, pw = loads(moved, W, (self.axis + 1j * STEP * a[0], 1j * STEP * a[1]))
            vgi, vgj = s.m.face_speeds(1j * STEP * dx, 1j * STEP * dy)
            Rv = residual(s.moved(s.m, vgi, vgj), W).imag / STEP
            self.rhs[motion] = {"Rx": Rx.ravel(), "Rv": Rv.ravel(), "cl": float(np.sum(cl.imag)) / STEP,
                                "cm": float(np.sum(cm.imag)) / STEP, "pw": pw.imag / STEP}
        self.seconds = time.perf_counter() - t0

    @property
    def n(self) -> int:
        """Unknowns of the linear system (4 per cell and the vortex)."""
        return self.ops.n + 1

    def solve(self, omega_bar: float, s_state: complex | None = None) -> dict:
        """The response to each motion at one reduced frequency: {motion: (c_l, c_m, cp per wall face)}.
        ``s_state`` replaces j omega in the state's time derivative (j omega A W'; for instance the symbol of a
        time-marching scheme's time differences, :func:`bdf2_symbol`); the grid's velocity keeps j omega."""
        flow, ops = self.flow, self.ops
        w = float(omega_bar) * flow.solver.mach
        s = 1j * w if s_state is None else s_state
        lag = {"instant": 1.0, "delayed": np.exp(-1j * w * wake_delay(flow)), "steady": 0.0}[self.vortex]
        half_m = 0.5 * flow.solver.mach * lag if flow.solver.vortex else 0.0
        B = np.column_stack([-(self.rhs[m]["Rx"] + 1j * w * self.rhs[m]["Rv"]) for m in MOTIONS])
        X, _ = ops.solve(s, B, [half_m * self.rhs[m]["cl"] for m in MOTIONS], lag)
        q = flow.solver.qinf
        out = {}
        for k, motion in enumerate(MOTIONS):
            u, r = X[:, k], self.rhs[motion]
            cl = ops.L[0] @ u + r["cl"]
            cm = ops.L[1] @ u + r["cm"]
            cp = (ops.P @ u + r["pw"]) / q
            out[motion] = (complex(cl), complex(cm), cp)
        return out

    def response(self, omega_bar, progress=None) -> dict[str, EulerResponse]:
        """:class:`EulerResponse` of both motions at the reduced frequencies ``omega_bar`` (one LU each);
        ``progress(k, n)`` after each."""
        w = np.atleast_1d(np.asarray(omega_bar, float))
        res = {m: ([], [], []) for m in MOTIONS}
        for k, wk in enumerate(w):
            sol = self.solve(wk)
            for m in MOTIONS:
                for lst, val in zip(res[m], sol[m]):
                    lst.append(val)
            if progress is not None:
                progress(k + 1, w.size)
        xw = self.flow.solver.m.wx.real
        return {m: EulerResponse(m, w, np.array(res[m][0]), np.array(res[m][1]), np.array(res[m][2]), xw)
                for m in MOTIONS}

    def qhat(self, section, omega_bar) -> np.ndarray:
        """Qhat (F, 2, 2) of the typical section (core.typical_section.qhat_from_coefficients) at ``omega_bar``;
        the pitch axis must be the section's elastic axis."""
        if abs(section.elastic_axis - self.axis) > 1e-12:
            raise ValueError(f"linearise about the elastic axis x = {section.elastic_axis} for V-g, "
                             f"not {self.axis}")
        r = self.response(omega_bar)
        return qhat_from_coefficients(r["plunge"].cl, r["pitch"].cl, r["plunge"].cm, r["pitch"].cm)


VG_SAMPLES = (0.02, 2.0, 16)  # default omega_bar samples of vg_flutter: log-spaced from, to, count
VG_RTOL = 1e-5  # relative tolerance of the crossing frequency refined with direct solves


def vg_flutter(lin: LinearisedEuler, section, omega_bar=None, progress=None):
    """V-g flutter (31) of the typical section with the linearised Euler aerodynamics (pitch axis: the section's
    elastic axis): Qhat solved directly at the samples ``omega_bar`` (default VG_SAMPLES, one LU each), the branches
    tracked on 200 frequencies of a cubic spline of Qhat in log omega between them, and the g = 0 crossing then
    refined with direct solves (Brent's method to VG_RTOL, core.typical_section.vg_flutter_refined on a bracket of
    +-3 % about the spline's crossing). Returns a core.typical_section.VgResult (its branches from the spline)."""
    w = np.geomspace(*VG_SAMPLES) if omega_bar is None else np.unique(np.asarray(omega_bar, float))
    q = []
    for k, wk in enumerate(w):
        q.append(lin.qhat(section, [wk])[0])
        if progress is not None:
            progress(k + 1, w.size)
    spline = CubicSpline(np.log(w), np.array(q), axis=0)
    dense = np.geomspace(w[0], w[-1], 200)
    coarse = vg_flutter_refined(section, lambda x: spline(np.log(np.atleast_1d(x))), dense, 1e-9)
    if not coarse.found:
        return coarse
    bracket = coarse.omega_bar * np.array([0.97, 1.0, 1.03])
    fine = vg_flutter_refined(section, lambda x: lin.qhat(section, np.atleast_1d(x)), bracket, VG_RTOL)
    if not fine.found:  # the crossing left the bracket with the direct solves: keep the spline's
        return coarse
    return dataclasses.replace(fine, branch_omega_bar=coarse.branch_omega_bar, branch_u_bar=coarse.branch_u_bar,
                               branch_g=coarse.branch_g, branch_frequency_ratio=coarse.branch_frequency_ratio,
                               branch_z=coarse.branch_z, flutter_branch=coarse.flutter_branch)


# ----------------------------------------------------------------------------------------------------------------------
# time marching
# ----------------------------------------------------------------------------------------------------------------------

def bdf2_symbol(omega: float, dt: float) -> complex:
    """What second-order backward differences make of d/dt on exp(j omega t) sampled every dt:
    (3 - 4 z^-1 + z^-2) / (2 dt), z = exp(j omega dt); j omega as dt -> 0."""
    z = np.exp(1j * omega * dt)
    return complex((3 - 4 / z + 1 / z ** 2) / (2 * dt))


def first_harmonic(values: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """The complex amplitude c of c exp(j theta) in samples ``values`` (N, ...) at the phases ``phase`` (N,)
    spread evenly over one period: (2 / N) sum values exp(-j theta)."""
    e = np.exp(-1j * np.asarray(phase))
    return 2.0 / e.size * np.tensordot(e, np.asarray(values), axes=(0, 0))


@dataclass(frozen=True, eq=False)
class MarchResult:
    """A time-marching run: per unit motion, the first harmonics of c_l, c_m and the wall Cp over the last period,
    those of the period before (the periodicity check), the ratio of the second to the first harmonic of c_l,
    the histories, the pseudo-time iterations and the seconds."""

    motion: str
    omega_bar: float
    amplitude: float
    steps_per_period: int
    periods: int
    cl: complex
    cm: complex
    cp: np.ndarray = field(repr=False)
    cl_previous: complex
    cm_previous: complex
    second_harmonic: float
    t: np.ndarray = field(repr=False)
    cl_history: np.ndarray = field(repr=False)
    cm_history: np.ndarray = field(repr=False)
    inner_iterations: int
    seconds: float

    @property
    def periodicity(self) -> float:
        """max over c_l and c_m of |c(last period) - c(period before)| / |c(last period)|."""
        return max(abs(self.cl - self.cl_previous) / abs(self.cl), abs(self.cm - self.cm_previous) / abs(self.cm))

    @property
    def dt(self) -> float:
        """The physical time step in the solver's time unit c / a_inf."""
        return float(self.t[1] - self.t[0])


def march(flow: SteadyEuler, motion: str, omega_bar: float, amplitude: float, axis: float = 0.25, *,
          steps_per_period: int = 48, periods: int = 6, inner_drop: float = 3.0, max_inner: int = 400,
          progress=None) -> MarchResult:
    """Forced harmonic motion from the steady flow, h = amplitude sin(omega t) (plunge, h/c) or
    alpha = amplitude sin(omega t) (pitch, radians about ``axis``), by dual time stepping on the rigidly moving grid
    (module docstring): each physical step iterated in pseudo-time until its rms density residual has fallen by
    ``inner_drop`` orders (or ``max_inner`` steps). Returns the first harmonics per unit motion (a sin motion is
    the complex amplitude -j amplitude)."""
    base = flow.solver
    rm = RigidMotion(float(axis))
    mach = base.mach
    omega = float(omega_bar) * mach
    dt = 2 * np.pi / omega / steps_per_period
    nsteps = steps_per_period * periods
    x0, y0 = flow.x, flow.y
    Wm, Wn = flow.W.copy(), flow.W.copy()
    delay = wake_delay(flow)
    t_hist = np.arange(1, nsteps + 1) * dt
    cl_h, cm_h, cp_h = [], [], []
    inner_total = 0
    t0 = time.perf_counter()
    for n, t in enumerate(t_hist):
        q, qd = amplitude * np.sin(omega * t), amplitude * omega * np.cos(omega * t)
        h, a, hd, ad = (q, 0.0, qd, 0.0) if motion == "plunge" else (0.0, q, 0.0, qd)
        x, y = rm.position(x0, y0, h, a)
        xd, yd = rm.velocity(x0, y0, h, a, hd, ad)
        cx, cy = rm.points(h, a, 0.25, 0.0)
        mesh = Mesh(x, y, centre=(float(cx), float(cy)))
        mesh.area = base.m.area  # the rigid motion keeps every cell's area (exactly, not to round-off)
        vgi, vgj = mesh.face_speeds(xd, yd)
        # the far field's vortex: the circulation shed up to the wake delay ago (the steady one before the start)
        cl_delayed = np.interp(t - delay, np.concatenate([[0.0], t_hist[:n]]), np.concatenate([[flow.cl], cl_h]))
        s = base.moved(mesh, vgi, vgj, gamma_circ=0.5 * mach * cl_delayed if base.vortex else 0.0)
        s.vortex_held = True
        s.W = 2 * Wn - Wm if n > 0 else Wn.copy()
        S = 2 * Wn - 0.5 * Wm
        ref = None
        for k in range(max_inner):
            res, _, _ = s.step((dt, 1.5, S))
            inner_total += 1
            if not np.isfinite(res):
                raise FloatingPointError(f"time marching diverged at step {n + 1}")
            ref = res if ref is None else ref
            if res <= ref * 10.0 ** (-inner_drop):
                break
        Wm, Wn = Wn, s.W
        ax = rm.points(h, a, rm.axis, 0.0)
        cl, cm, pw = loads(s, Wn, (float(ax[0]), float(ax[1])))
        cl_h.append(float(np.sum(cl)))
        cm_h.append(float(np.sum(cm)))
        cp_h.append((pw - base.pinf) / base.qinf)
        if progress is not None:
            progress(n + 1, nsteps)
    cl_h, cm_h, cp_h = np.array(cl_h), np.array(cm_h), np.array(cp_h)
    phase = omega * t_hist
    unit = -1j * amplitude
    last, prev = slice(nsteps - steps_per_period, nsteps), slice(nsteps - 2 * steps_per_period,
                                                                 nsteps - steps_per_period)
    h1 = first_harmonic(cl_h[last] - flow.cl, phase[last])
    h2 = 2.0 / steps_per_period * abs(np.sum((cl_h[last] - flow.cl) * np.exp(-2j * phase[last])))
    cp0 = (flow.solver.wall_pressure(flow.solver.prim(flow.W)[3]) - base.pinf) / base.qinf
    return MarchResult(
        motion=motion, omega_bar=float(omega_bar), amplitude=float(amplitude), steps_per_period=steps_per_period,
        periods=periods, cl=complex(h1 / unit), cm=complex(first_harmonic(cm_h[last], phase[last]) / unit),
        cp=first_harmonic(cp_h[last] - cp0, phase[last]) / unit,
        cl_previous=complex(first_harmonic(cl_h[prev], phase[prev]) / unit),
        cm_previous=complex(first_harmonic(cm_h[prev], phase[prev]) / unit),
        second_harmonic=float(h2 / abs(h1)), t=t_hist, cl_history=cl_h, cm_history=cm_h,
        inner_iterations=inner_total, seconds=time.perf_counter() - t0)
