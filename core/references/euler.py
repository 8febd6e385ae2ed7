"""A steady 2-D Euler finite-volume solver (Jameson, Schmidt & Turkel 1981): the reference the entropy shock model
of the full potential is measured against where no published value exists (tests/test_entropy.py,
benchmarks/euler.py, docs/validation.md).

It shares no code with the solver: it takes the node coordinates of an O-grid (any, e.g. core.grid's) and solves the
compressible Euler equations (rho, rho u, rho v, rho E) on the cells between its node lines, so the shocks carry
their entropy jump and the flow behind them its vorticity, as in the Euler columns of AGARD AR-211.

Scheme, numpy, vectorised over the cells, one process:

* cells between the grid's node lines, (ni - 1) x (nj - 1), periodic in i across the wake cut; face normals from the
  node coordinates, their orientation checked (they point to increasing i and j, the wall's into the fluid);
* central fluxes (the average of the two cells' fluxes), blended 2nd / 4th-difference scalar dissipation with the
  pressure switch, eps2 = k2 max(nu) over the four cells around a face, eps4 = max(0, k4 - eps2), scaled by the
  face's spectral radius; the energy row is dissipated in rho H (keeps H uniform in the steady state);
* 5-stage hybrid Runge-Kutta (alpha 1/4, 1/6, 3/8, 1/2, 1; dissipation at stages 1, 3, 5 with weights 1, 0.56,
  0.44), local time steps, implicit residual smoothing with constant coefficients in i (periodic) and j;
* wall: slip, flux = pressure only, the pressure extrapolated linearly to the face from the first two cells
  (along the wall normal); dissipation flux zero through the wall, ghost cells by linear extrapolation;
* far field: Riemann invariants normal to the outer circle, entropy and tangential velocity from outside at inflow,
  inside at outflow; the outside state is the free stream plus the compressible point vortex at the quarter chord,
  u' = Gamma beta / (2 pi r) / (1 - M^2 sin^2(theta - alpha)), Gamma = c_l V / 2 updated every step, the sound speed
  from the free-stream total enthalpy (``vortex=False``: plain free stream).

Normalisation: free stream rho = 1, p = 1 / gamma, speed M (units of the free-stream sound speed), angle alpha;
chord 1, leading edge at x = 0. c_l and c_d from the wall pressure, lift normal to the free stream. Shocks: the
aftmost x/c on each surface where Cp crosses Cp* from below to above going downstream, interpolated.
"""
from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field

import numpy as np

__all__ = ["EulerSolution", "solve_euler", "Mesh", "Euler", "cp_star", "surface_faces", "shocks"]

GAMMA = 1.4
RK_ALPHA = (1 / 4, 1 / 6, 3 / 8, 1 / 2, 1.0)
RK_BETA = (1.0, 0.0, 0.56, 0.0, 0.44)


# The residual is also evaluated on complex states and coordinates, for the complex-step derivatives of the
# time-linearised reference (core.references.euler_unsteady): |a|, max and the length of a vector then follow the
# real part's branch, so that the imaginary part carries the exact derivative.
def _abs(a):
    """|a|, complex-step safe (the sign of the real part)."""
    return a * np.sign(a.real) if np.iscomplexobj(a) else np.abs(a)


def _max(a, b):
    """max(a, b), complex-step safe (the branch of the larger real part)."""
    if np.iscomplexobj(a) or np.iscomplexobj(b):
        return np.where(np.real(a) >= np.real(b), a, b)
    return np.maximum(a, b)


def _hypot(a, b):
    """sqrt(a^2 + b^2), complex-step safe."""
    return np.sqrt(a * a + b * b) if (np.iscomplexobj(a) or np.iscomplexobj(b)) else np.hypot(a, b)


class Mesh:
    """Cell-centred finite-volume metrics of an O-grid: cells (NI, NJ), i-faces (NI, NJ), j-faces (NI, NJ + 1).

    ``centre`` is the point of the far field's vortex (the quarter chord at rest; it moves with a moving airfoil).
    Real or complex coordinates (complex steps): orientations are taken from the real parts."""

    def __init__(self, x: np.ndarray, y: np.ndarray, centre: tuple = (0.25, 0.0)):
        self.centre = centre
        X, Y = x[:-1], y[:-1]                      # node lines 0..NI-1; line NI is line 0 (the wake cut)
        Xp, Yp = np.roll(X, -1, axis=0), np.roll(Y, -1, axis=0)
        self.NI, self.NJ = X.shape[0], X.shape[1] - 1
        # i-face i: node line i from node j to j + 1, between cells i - 1 and i
        si = np.array([Y[:, 1:] - Y[:, :-1], -(X[:, 1:] - X[:, :-1])])
        # j-face j: node line j from node i to i + 1, between cells j - 1 and j
        sj = np.array([-(Yp - Y), Xp - X])
        self.xc = 0.25 * (X[:, :-1] + X[:, 1:] + Xp[:, :-1] + Xp[:, 1:])
        self.yc = 0.25 * (Y[:, :-1] + Y[:, 1:] + Yp[:, :-1] + Yp[:, 1:])
        d1x, d1y = Xp[:, 1:] - X[:, :-1], Yp[:, 1:] - Y[:, :-1]
        d2x, d2y = X[:, 1:] - Xp[:, :-1], Y[:, 1:] - Yp[:, :-1]
        signed = 0.5 * (d1x * d2y - d1y * d2x)
        if not (np.all(signed.real > 0) or np.all(signed.real < 0)):
            raise ValueError("cells of mixed orientation")
        self.area = _abs(signed)
        # orientation: i-faces toward increasing i, j-faces toward increasing j
        di = np.array([self.xc - np.roll(self.xc, 1, axis=0), self.yc - np.roll(self.yc, 1, axis=0)])
        oi = np.sign(np.sum(si * di, axis=0).real)
        if not (np.all(oi > 0) or np.all(oi < 0)):
            raise ValueError("i-face normals of mixed orientation")
        si *= oi[0, 0]
        mx, my = 0.5 * (X + Xp), 0.5 * (Y + Yp)        # j-face midpoints (NI, NJ + 1)
        dj = np.array([self.xc[:, 1:] - self.xc[:, :-1], self.yc[:, 1:] - self.yc[:, :-1]])
        oj = np.sign(np.sum(sj[:, :, 1:-1] * dj, axis=0).real)
        wall_in = np.sum(sj[:, :, 0] * np.array([self.xc[:, 0] - mx[:, 0], self.yc[:, 0] - my[:, 0]]), axis=0).real
        if not ((np.all(oj > 0) and np.all(wall_in > 0)) or (np.all(oj < 0) and np.all(wall_in < 0))):
            raise ValueError("j-face normals of mixed orientation")
        sj *= oj[0, 0]
        self.si, self.sj = si, sj
        self.si_len = _hypot(si[0], si[1])
        self.sj_len = _hypot(sj[0], sj[1])
        # cell-averaged face vectors for the time step
        self.si_c = 0.5 * (si + np.roll(si, -1, axis=1))
        self.sj_c = 0.5 * (sj[:, :, :-1] + sj[:, :, 1:])
        # wall: face midpoints, unit normal into the fluid, normal distances of the first two cell centres
        self.wx, self.wy = mx[:, 0], my[:, 0]
        nx, ny = sj[0, :, 0] / self.sj_len[:, 0], sj[1, :, 0] / self.sj_len[:, 0]
        d0 = (self.xc[:, 0] - self.wx) * nx + (self.yc[:, 0] - self.wy) * ny
        d1 = (self.xc[:, 1] - self.wx) * nx + (self.yc[:, 1] - self.wy) * ny
        self.wall_w = d0 / (d1 - d0)                 # p_w = p0 + (p0 - p1) d0 / (d1 - d0)
        # far field: face midpoints, outward unit normal
        self.fx, self.fy = mx[:, -1], my[:, -1]
        self.fnx, self.fny = sj[0, :, -1] / self.sj_len[:, -1], sj[1, :, -1] / self.sj_len[:, -1]

    def face_speeds(self, xd: np.ndarray, yd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The rate at which each face sweeps area, (i-faces (NI, NJ), j-faces (NI, NJ + 1)): the mean velocity of
        its two nodes (node velocities ``xd``, ``yd`` shaped as the coordinates) dotted with its face vector. With
        straight faces it is exact for the area swept by a linear motion of the nodes, so the cells keep the
        geometric conservation law: d(area)/dt = sum of the outgoing face speeds."""
        X, Y = xd[:-1], yd[:-1]
        Xp, Yp = np.roll(X, -1, axis=0), np.roll(Y, -1, axis=0)
        vgi = 0.5 * ((X[:, 1:] + X[:, :-1]) * self.si[0] + (Y[:, 1:] + Y[:, :-1]) * self.si[1])
        vgj = 0.5 * ((X + Xp) * self.sj[0] + (Y + Yp) * self.sj[1])
        return vgi, vgj


def smoothing_inverse(n: int, eps: float, periodic: bool) -> np.ndarray:
    """Inverse of the tridiagonal (1 - eps delta^2) operator (periodic, or zero-gradient ends)."""
    A = np.diag(np.full(n, 1 + 2 * eps)) - eps * (np.eye(n, k=1) + np.eye(n, k=-1))
    if periodic:
        A[0, -1] = A[-1, 0] = -eps
    else:
        A[0, 0] = A[-1, -1] = 1 + eps
    return np.linalg.inv(A)


class Euler:
    """The JST scheme's state and iteration on a :class:`Mesh` (module docstring)."""

    def __init__(self, mesh: Mesh, mach: float, alpha_deg: float, k2: float = 0.5, k4: float = 1 / 32,
                 cfl: float = 6.0, eps_irs: float = 0.6, vortex: bool = True):
        self.m, self.mach, self.k2, self.k4, self.cfl = mesh, mach, k2, k4, cfl
        self.alpha = np.radians(alpha_deg)
        self.uinf, self.vinf = mach * np.cos(self.alpha), mach * np.sin(self.alpha)
        self.pinf = 1 / GAMMA
        self.qinf = 0.5 * mach ** 2
        self.vortex = vortex
        self.vortex_held = False  # True: the far field's Gamma is set from outside (unsteady flow), not by step()
        self.gamma_circ = 0.0
        self.irs_i = smoothing_inverse(mesh.NI, eps_irs, True) if eps_irs > 0 else None
        self.irs_j = smoothing_inverse(mesh.NJ, eps_irs, False).T if eps_irs > 0 else None
        self._set_mesh(mesh, 0.0, 0.0)
        W = np.empty((4, mesh.NI, mesh.NJ))
        W[0] = 1.0
        W[1] = self.uinf
        W[2] = self.vinf
        W[3] = self.pinf / (GAMMA - 1) + 0.5 * mach ** 2
        self.W = W

    def _set_mesh(self, mesh: Mesh, vgi, vgj):
        """The mesh, its faces' speeds (0 at rest) and the far field's geometry relative to the vortex."""
        self.m, self.vgi, self.vgj = mesh, vgi, vgj
        rx, ry = mesh.fx - mesh.centre[0], mesh.fy - mesh.centre[1]
        self.fr = _hypot(rx, ry)
        self.fsin, self.fcos = ry / self.fr, rx / self.fr

    def moved(self, mesh: Mesh, vgi=0.0, vgj=0.0, gamma_circ: float | None = None) -> "Euler":
        """A copy of this solver (same scheme, free stream and state) on another mesh whose faces sweep area at
        ``vgi``, ``vgj`` (Mesh.face_speeds; 0: at rest), with the far field's vortex ``gamma_circ`` (None: this
        solver's)."""
        other = copy.copy(self)
        other._set_mesh(mesh, vgi, vgj)
        if gamma_circ is not None:
            other.gamma_circ = gamma_circ
        return other

    # -- state -------------------------------------------------------------------------------------------------
    @staticmethod
    def prim(W):
        """Primitive variables rho, u, v, p of the conservative state W (4, NI, NJ)."""
        rho = W[0]
        u, v = W[1] / rho, W[2] / rho
        p = (GAMMA - 1) * (W[3] - 0.5 * rho * (u * u + v * v))
        return rho, u, v, p

    @staticmethod
    def fluxes(W, rho, u, v, p):
        """The Euler fluxes in x and y, (4, ...) each."""
        H = (W[3] + p) / rho
        Fx = np.array([W[1], W[1] * u + p, W[2] * u, rho * H * u])
        Fy = np.array([W[2], W[1] * v, W[2] * v + p, rho * H * v])
        return Fx, Fy

    def wall_pressure(self, p):
        """Wall pressure per wall face, extrapolated linearly from the first two cells (floored at 0.2 p)."""
        pw = p[:, 0] + (p[:, 0] - p[:, 1]) * self.m.wall_w
        return _max(pw, 0.2 * p[:, 0])

    def face_forces(self, pw):
        """The pressure force on the airfoil of each wall face, (fx, fy) per face, from the wall pressure ``pw``
        (the free stream's subtracted)."""
        return -(pw - self.pinf) * self.m.sj[0, :, 0], -(pw - self.pinf) * self.m.sj[1, :, 0]

    def forces(self, pw):
        """(c_l, c_d) from the wall pressure ``pw``, lift normal to the free stream."""
        fx, fy = (np.sum(f) for f in self.face_forces(pw))
        ca, sa = np.cos(self.alpha), np.sin(self.alpha)
        return (-fx * sa + fy * ca) / self.qinf, (fx * ca + fy * sa) / self.qinf

    def far_state(self, rho, u, v, p):
        """Boundary state at the far-field faces from the Riemann invariants (outward normal); inflow and outflow
        relative to the moving boundary."""
        m = self.m
        g = GAMMA
        ui, vi = np.full(m.NI, self.uinf), np.full(m.NI, self.vinf)
        ci2 = np.full(m.NI, 1.0)
        if self.vortex and self.gamma_circ != 0.0:
            beta = np.sqrt(1 - self.mach ** 2)
            s_rel = self.fsin * np.cos(self.alpha) - self.fcos * np.sin(self.alpha)  # sin(theta - alpha)
            f = self.gamma_circ * beta / (2 * np.pi * self.fr) / (1 - self.mach ** 2 * s_rel ** 2)
            ui = ui + f * self.fsin
            vi = vi - f * self.fcos
            ci2 = 1.0 + 0.5 * (g - 1) * (self.mach ** 2 - ui ** 2 - vi ** 2)
        c_out = np.sqrt(ci2)
        r0, u0, v0, p0 = rho[:, -1], u[:, -1], v[:, -1], p[:, -1]
        c0 = np.sqrt(g * p0 / r0)
        vn0 = u0 * m.fnx + v0 * m.fny
        vno = ui * m.fnx + vi * m.fny
        rp = vn0 + 2 * c0 / (g - 1)
        rm = vno - 2 * c_out / (g - 1)
        vnb = 0.5 * (rp + rm)
        cb = 0.25 * (g - 1) * (rp - rm)
        vgn = self.vgj[:, -1] / m.sj_len[:, -1] if np.ndim(self.vgj) else 0.0   # the boundary's normal speed
        out = np.real(vnb - vgn) > 0
        # entropy p / rho^gamma: inside at outflow, the free stream's (1 / gamma) at inflow
        s = np.where(out, p0 / r0 ** g, 1 / g)
        ut = np.where(out, u0 - vn0 * m.fnx, ui - vno * m.fnx)
        vt = np.where(out, v0 - vn0 * m.fny, vi - vno * m.fny)
        rb = (cb ** 2 / (g * s)) ** (1 / (g - 1))
        pb = rb * cb ** 2 / g
        ub, vb = ut + vnb * m.fnx, vt + vnb * m.fny
        Wb = np.array([rb, rb * ub, rb * vb, pb / (g - 1) + 0.5 * rb * (ub * ub + vb * vb)])
        return Wb, rb, ub, vb, pb

    # -- residuals ---------------------------------------------------------------------------------------------
    def convective(self, W, st):
        """Sum over each cell's faces of the outgoing central flux (wall: pressure only; far field: boundary state)."""
        m = self.m
        rho, u, v, p = st["prim"]
        Fx, Fy = self.fluxes(W, rho, u, v, p)
        vgi, vgj = self.vgi, self.vgj
        moving = np.ndim(vgj) > 0
        Fi = 0.5 * ((Fx + np.roll(Fx, 1, axis=1)) * m.si[0] + (Fy + np.roll(Fy, 1, axis=1)) * m.si[1])
        if moving:                                          # the flux relative to the moving face
            Fi = Fi - 0.5 * (W + np.roll(W, 1, axis=1)) * vgi
        R = np.roll(Fi, -1, axis=1) - Fi
        Fj = np.empty((4, m.NI, m.NJ + 1), dtype=np.result_type(W, m.sj, vgj))
        Fj[:, :, 1:-1] = 0.5 * ((Fx[:, :, :-1] + Fx[:, :, 1:]) * m.sj[0, :, 1:-1]
                                + (Fy[:, :, :-1] + Fy[:, :, 1:]) * m.sj[1, :, 1:-1])
        pw = st["pw"]
        Fj[0, :, 0] = 0.0
        Fj[1, :, 0] = pw * m.sj[0, :, 0]
        Fj[2, :, 0] = pw * m.sj[1, :, 0]
        Fj[3, :, 0] = pw * vgj[:, 0] if moving else 0.0    # the pressure's work on a moving wall
        Wb, rb, ub, vb, pb = st["far"]
        fbx, fby = self.fluxes(Wb[:, :, None], rb[:, None], ub[:, None], vb[:, None], pb[:, None])
        Fj[:, :, -1] = fbx[:, :, 0] * m.sj[0, :, -1] + fby[:, :, 0] * m.sj[1, :, -1]
        if moving:
            Fj[:, :, 1:-1] -= 0.5 * (W[:, :, :-1] + W[:, :, 1:]) * vgj[:, 1:-1]
            Fj[:, :, -1] -= Wb * vgj[:, -1]
        R += Fj[:, :, 1:] - Fj[:, :, :-1]
        return R

    def dissipation(self, W, st):
        """Sum over each cell's faces of the outgoing JST dissipation flux d (numerical flux = F - d)."""
        m = self.m
        rho, u, v, p = st["prim"]
        c = np.sqrt(GAMMA * p / rho)
        Q = W.copy()
        Q[3] = W[3] + p                                     # rho H in the energy row
        # i direction (periodic)
        vgi, vgj = self.vgi, self.vgj
        nu = _abs(np.roll(p, -1, 0) - 2 * p + np.roll(p, 1, 0)) / (np.roll(p, -1, 0) + 2 * p + np.roll(p, 1, 0))
        e2 = self.k2 * _max(_max(np.roll(nu, 2, 0), np.roll(nu, 1, 0)), _max(nu, np.roll(nu, -1, 0)))
        e4 = _max(self.k4 - e2, 0.0)
        r = _abs(u * m.si[0] + v * m.si[1] - vgi) + c * m.si_len   # spectral radius on face i with cell i's state
        ul, vl, cl = np.roll(u, 1, 0), np.roll(v, 1, 0), np.roll(c, 1, 0)
        lam = 0.5 * (r + _abs(ul * m.si[0] + vl * m.si[1] - vgi) + cl * m.si_len)
        A, B, D = np.roll(Q, 2, 1), np.roll(Q, 1, 1), np.roll(Q, -1, 1)
        d = lam * (e2 * (Q - B) - e4 * (D - 3 * Q + 3 * B - A))
        Dres = np.roll(d, -1, axis=1) - d
        # j direction with ghost cells: wall (linear extrapolation) and far field (boundary state)
        Wb = st["far"][0]
        pb = st["far"][4]
        Qb = Wb.copy()
        Qb[3] = Wb[3] + pb
        Qp = np.concatenate([(2 * Q[:, :, 0] - Q[:, :, 1])[:, :, None], Q, Qb[:, :, None]], axis=2)
        pp = np.concatenate([(2 * p[:, 0] - p[:, 1])[:, None], p, pb[:, None]], axis=1)
        nu = _abs(pp[:, 2:] - 2 * pp[:, 1:-1] + pp[:, :-2]) / (pp[:, 2:] + 2 * pp[:, 1:-1] + pp[:, :-2])
        nup = np.concatenate([nu[:, :1], nu, nu[:, -1:]], axis=1)
        NJ = m.NJ
        e2 = self.k2 * _max(_max(nup[:, 0:NJ - 1], nup[:, 1:NJ]), _max(nup[:, 2:NJ + 1], nup[:, 3:]))
        e4 = _max(self.k4 - e2, 0.0)
        sx, sy, sl = m.sj[0, :, 1:-1], m.sj[1, :, 1:-1], m.sj_len[:, 1:-1]
        vg = vgj[:, 1:-1] if np.ndim(vgj) else 0.0
        lam = 0.5 * (_abs(u[:, :-1] * sx + v[:, :-1] * sy - vg) + c[:, :-1] * sl
                     + _abs(u[:, 1:] * sx + v[:, 1:] * sy - vg) + c[:, 1:] * sl)
        A, B, C, D = Qp[:, :, 0:NJ - 1], Qp[:, :, 1:NJ], Qp[:, :, 2:NJ + 1], Qp[:, :, 3:]
        dj = np.zeros((4, m.NI, NJ + 1), dtype=np.result_type(W, m.sj, vgj))
        dj[:, :, 1:-1] = lam * (e2 * (C - B) - e4 * (D - 3 * C + 3 * B - A))
        Dres += dj[:, :, 1:] - dj[:, :, :-1]
        return Dres

    def state(self, W):
        """Primitive variables, wall pressure and far-field boundary state of W, shared by the residual's parts."""
        prim = self.prim(W)
        pw = self.wall_pressure(prim[3])
        return {"prim": prim, "pw": pw, "far": self.far_state(*prim)}

    def time_step(self, st):
        """Local time step per cell: CFL x area over the sum of the two directions' spectral radii (with the
        velocity relative to the moving faces)."""
        m = self.m
        rho, u, v, p = st["prim"]
        c = np.sqrt(GAMMA * p / rho)
        gi = gj = 0.0
        if np.ndim(self.vgj):
            gi = 0.5 * (self.vgi + np.roll(self.vgi, -1, axis=1))
            gj = 0.5 * (self.vgj[:, :-1] + self.vgj[:, 1:])
        li = np.abs(u * m.si_c[0] + v * m.si_c[1] - gi) + c * np.hypot(m.si_c[0], m.si_c[1])
        lj = np.abs(u * m.sj_c[0] + v * m.sj_c[1] - gj) + c * np.hypot(m.sj_c[0], m.sj_c[1])
        return self.cfl * m.area / (li + lj)

    def smooth(self, R):
        """Implicit residual smoothing, (1 - eps delta_i^2)^-1 (1 - eps delta_j^2)^-1 R (identity if eps = 0)."""
        if self.irs_i is None:
            return R
        R = np.matmul(self.irs_i, R)
        return R @ self.irs_j

    # -- iteration ---------------------------------------------------------------------------------------------
    def step(self, bdf: tuple | None = None):
        """One 5-stage Runge-Kutta step; returns (rms density residual, c_l, c_d) and updates the vortex's Gamma.

        ``bdf = (dt, a0, S)``: a pseudo-time step of dual time stepping, the residual with the physical time
        derivative area (a0 W - S) / dt added (second-order backward differences: a0 = 3/2, S = 2 W^n - W^(n-1) / 2),
        its a0 / dt part taken point-implicitly in the local pseudo-time step."""
        W0 = self.W
        st = self.state(W0)
        dt_loc = self.time_step(st)
        if bdf is not None:
            dt, a0, S = bdf
            dt_loc = dt_loc / (1 + a0 * dt_loc / dt)
        dt_a = dt_loc / self.m.area
        W = W0
        Dis = None
        res0 = None
        for k, (a, b) in enumerate(zip(RK_ALPHA, RK_BETA)):
            if k > 0:
                st = self.state(W)
            if b > 0:
                Dn = self.dissipation(W, st)
                Dis = Dn if Dis is None else b * Dn + (1 - b) * Dis
            R = self.convective(W, st) - Dis
            if bdf is not None:
                R = R + self.m.area * (a0 * W - S) / dt
            if k == 0:
                res0 = R[0] / self.m.area
            W = W0 - a * self.smooth(dt_a * R)
        self.W = W
        pw = self.wall_pressure(self.prim(W)[3])
        cl, cd = self.forces(pw)
        if self.vortex and not self.vortex_held:
            self.gamma_circ = 0.5 * cl * self.mach
        return float(np.sqrt(np.mean(res0 ** 2))), cl, cd

    def solve(self, iters: int, drop: float, tmax: float, log_every: int = 0):
        """Steps until ``drop`` orders, ``iters`` iterations or ``tmax`` seconds; returns the iteration record."""
        t0 = time.perf_counter()
        hist, cls = [], []
        ref = None
        it = 0
        for it in range(1, iters + 1):
            res, cl, cd = self.step()
            if not np.isfinite(res):
                raise FloatingPointError(f"diverged at iteration {it}")
            hist.append(res)
            cls.append(cl)
            if it <= 20:
                ref = max(ref or 0.0, res)
            orders = np.log10(ref / res)
            if log_every and it % log_every == 0:
                print(f"    it {it:6d}  res {res:.3e}  drop {orders:5.2f}  c_l {cl:.5f}  c_d {cd:.5f}  "
                      f"{time.perf_counter() - t0:6.1f} s", flush=True)
            if it > 50 and orders >= drop:
                break
            if time.perf_counter() - t0 > tmax:
                break
        seconds = time.perf_counter() - t0
        n = max(1, it // 10)
        dcl = max(cls[-n:]) - min(cls[-n:])
        return {"iterations": it, "seconds": seconds, "drop": float(np.log10(ref / min(hist[-n:]))), "dcl": dcl}


def cp_star(mach: float) -> float:
    """The sonic pressure coefficient Cp* at free-stream Mach number ``mach`` (isentropic relation)."""
    g = GAMMA
    return 2 / (g * mach ** 2) * (((2 + (g - 1) * mach ** 2) / (g + 1)) ** (g / (g - 1)) - 1)


def surface_faces(n: int) -> dict[str, np.ndarray]:
    """The wall faces of each surface in the downstream order, leading to trailing edge, of ``n`` wall faces
    (faces 0..n/2-1 run over the upper surface from the trailing edge, n/2..n-1 over the lower one from the
    leading edge)."""
    half = n // 2
    return {"upper": np.arange(half - 1, -1, -1), "lower": np.arange(half, n)}


def shocks(x, cp, mach):
    """Aftmost x/c per surface where Cp crosses Cp* from below (supersonic) to above going downstream."""
    cs = cp_star(mach)
    out = {}
    for name, idx in surface_faces(len(x)).items():
        xs, c = x[idx], cp[idx]
        found = None
        for k in range(len(xs) - 1):
            if c[k] < cs <= c[k + 1]:
                s = (cs - c[k]) / (c[k + 1] - c[k])
                xk = xs[k] + s * (xs[k + 1] - xs[k])
                found = xk if found is None else max(found, xk)
        out[name] = found
    return out


@dataclass(frozen=True)
class EulerSolution:
    """A converged (or stopped) Euler solution's integral results."""

    cl: float
    cd: float
    upper_shock: float | None  # x/c, None if the surface has none
    lower_shock: float | None
    max_mach: float
    iterations: int
    drop: float  # orders of the density residual over the last tenth of the iterations
    dcl: float  # range of c_l over the last tenth of the iterations
    seconds: float
    x_wall: np.ndarray = field(repr=False)  # wall face midpoints, x / c (in the order of surface_faces)
    cp_wall: np.ndarray = field(repr=False)  # their pressure coefficient

    def cp(self, surface: str, x: np.ndarray) -> np.ndarray:
        """Cp of the ``surface`` ('upper' or 'lower') interpolated linearly at the chord stations ``x``."""
        on = surface_faces(self.x_wall.size)[surface]
        order = np.argsort(self.x_wall[on])
        return np.interp(x, self.x_wall[on][order], self.cp_wall[on][order])


def solve_euler(x: np.ndarray, y: np.ndarray, mach: float, alpha_deg: float, *, iters: int = 20000,
                drop: float = 6.0, max_seconds: float = 340.0, k2: float = 0.5, k4: float = 1 / 32,
                cfl: float = 6.0, eps_irs: float = 0.6, vortex: bool = True, log_every: int = 0) -> EulerSolution:
    """Steady Euler flow on the O-grid with node coordinates ``x``, ``y`` (ni, nj; node line ni - 1 is line 0, the
    wake cut; j = 0 the wall), free-stream Mach number ``mach``, angle of attack ``alpha_deg``. Stops at ``drop``
    orders of the density residual, ``iters`` iterations or ``max_seconds``, whichever comes first; raises
    FloatingPointError if it diverges."""
    solver = Euler(Mesh(np.asarray(x, float), np.asarray(y, float)), mach, alpha_deg, k2=k2, k4=k4, cfl=cfl,
                   eps_irs=eps_irs, vortex=vortex)
    info = solver.solve(iters, drop, max_seconds, log_every)
    rho, u, v, p = solver.prim(solver.W)
    pw = solver.wall_pressure(p)
    cl, cd = solver.forces(pw)
    xw, cp = solver.m.wx, (pw - solver.pinf) / solver.qinf
    sh = shocks(xw, cp, mach)
    mmax = float(np.max(np.hypot(u, v) / np.sqrt(GAMMA * p / rho)))
    return EulerSolution(cl=float(cl), cd=float(cd), upper_shock=sh["upper"], lower_shock=sh["lower"],
                         max_mach=mmax, iterations=info["iterations"], drop=info["drop"], dcl=float(info["dcl"]),
                         seconds=info["seconds"], x_wall=xw, cp_wall=cp)
