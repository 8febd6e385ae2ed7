"""Far-field condition on the outer circle of the O-grid, steady and unsteady (one formulation for both).

The outer circle is a Galerkin boundary: its nodes keep their weak-form rows, and the boundary integral of the weak
form, ``- int N_a F ds``, is closed by a model of the outward MASS flux ``F = rho dPhi/dn`` (the weak form's interior
integrals carry rho grad Phi, so the boundary term is the mass flux, not the normal velocity). Linearised about the
free stream (rho = 1, speed 1 along x_s, rho' = -M^2 (dphi/dt + dphi/dx_s)):

    F = dPhi_inf/dn + L[phi],     L[phi] = dphi/dn - M^2 n_xs (dphi/dt + dphi/dx_s),     phi = Phi - Phi_inf,

and with ``Phi = Phi_far + d``, ``Phi_far = Phi_inf + Gamma_o h (+ the wake sheet in unsteady flow)``:

    F = dPhi_inf/dn + L[Phi_far - Phi_inf] - kappa0 d - kappa1 dd/dt,
    Phi_inf = x cos(alpha) + y sin(alpha),   h = 1/2 - theta_c / (2 pi),

the free stream plus the compressible vortex (``theta_c`` the Prandtl-Glauert-stretched polar angle about the quarter
chord in the free-stream frame, :func:`vortex_angle`) whose strength ``Gamma_o`` is the potential jump
where the wake cut meets the circle (the steady circulation; in unsteady flow the trailing-edge jump, the shed wake
being the doublet sheet of :class:`WakeSheet`). ``L`` of the vortex and of the sheet is exact (their gradients are
analytic); its time-derivative part ``-M^2 n_xs d(Phi_far)/dt`` enters A1 through :attr:`FarField.massx`.

The branch of h is chosen with zero mean over the circle (h = +1/2 and -1/2 on the two sides of the cut, 0 upstream),
as the potential of the doublet sheet that the vortex and its wake are. With h = -theta_c / (2 pi) instead (the same
velocities), Phi_far carried the constant -Gamma_o / 2: harmless in steady and incompressible flow, but in unsteady
compressible flow a potential that oscillates uniformly is no solution, and the far field pumped a spurious
breathing field into the domain. Symmetric flows do not feel it (it is symmetric and carries no lift), lifting ones
do: for NACA 0012 at alpha = 2 deg, M = 0.5 the pitch c_l changed by up to 10.9 % between R = 10 and 20 (omega 0.9);
with the zero-mean branch by at most 3.3 %, as at alpha = 0.

The remaining disturbance d is closed with the outgoing solutions of the linearised equation in uniform flow, in the
Prandtl-Glauert coordinates (x_s / beta, y_s) centred on the circle, rho their radius: with
``d = psi exp(j K x_s)``, ``K = w M^2 / beta^2``, psi solves a Helmholtz equation of wavenumber ``k0 = w M / beta``.
For a radial profile psi(rho), ``L[d] = psi'(rho) (r . n) / rho exp(j K x_s)`` (the n_xs terms cancel exactly), so

* ``kappa0 = (r . n) / rho^2`` (Robin): exact for the steady doublet, psi ~ 1/rho; it makes the problem non-singular
  without pinning the potential;
* ``kappa1 = (M / beta) (r . n) / rho`` for the outgoing wave psi ~ exp(-j k0 rho) (= M upstream and downstream,
  M / beta abeam). It enters only A1 and lets acoustic waves leave the domain.

(A model of dPhi/dn alone, rho = 1 in F, misses the density perturbation of the waves, O(M^2): its one-way
coefficient would be M/(1-M) upstream instead of M, and the boundary reflects. With the mass flux the ripple of the
NACA 64A010 M = 0.79 response over 0.3 <= w <= 1.6 fell from 5.7 % to 2.1 %, and the acoustic modes near the
imaginary axis went from Re lambda = -0.06 to below -0.11 for Im lambda > 0.5.)

At steady state (d/dt = 0) the condition is the steady far field, so the steady Jacobian is exactly the A0 of the
linearised unsteady system. Free-stream flow is reproduced exactly (the normals are those of the polygonal boundary).
Edges are integrated with 2-point Gauss; ``d`` is interpolated linearly from the nodes (it is continuous across the
cut: both Phi and Phi_far jump by Gamma_o there).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .grid import OGrid

__all__ = ["FarField", "far_field", "edge_residual", "edge_triplets", "WakeSheet", "wake_sheet", "vortex_angle"]

_G = np.array([0.5 - 0.5 / np.sqrt(3.0), 0.5 + 0.5 / np.sqrt(3.0)])  # 2-point Gauss on [0, 1], weights 1/2


def _unwrap_angle(ang: np.ndarray) -> np.ndarray:
    """Continue an angle along axis 0 (the i direction) so that it rises by 2 pi from the upper to the lower cut."""
    a = np.unwrap(ang, axis=0)
    return a - 2 * np.pi * np.floor((a[:1] + np.pi) / (2 * np.pi))


def vortex_angle(x: np.ndarray, y: np.ndarray, alpha: float, beta: float = 1.0, centre: float = 0.25) -> np.ndarray:
    """theta_c: polar angle about (centre, 0) measured in the free-stream frame and stretched by beta, for points
    ordered along axis 0 as the grid's i lines (continued through 2 pi from the upper to the lower side of the cut)."""
    dx, dy = x - centre, y
    xs = dx * np.cos(alpha) + dy * np.sin(alpha)
    ys = -dx * np.sin(alpha) + dy * np.cos(alpha)
    return alpha + _unwrap_angle(np.arctan2(beta * ys, xs))


@dataclass(frozen=True)
class FarField:
    """Boundary-integral operators of the outer circle for one grid and free stream (see the module docstring).

    Ring nodes are the grid nodes ``(i, nj-1)``, ``i = 0 .. ni-1`` (the last repeats the first, on the lower side of
    the cut); edge ``k`` joins ring nodes ``k`` and ``k+1``.
    """

    ids: np.ndarray  # (ni,) distinct node numbers of the ring nodes
    sign: np.ndarray  # (ni,) cut sign: the value at ring node i is U[ids[i]] + sign[i] * Gamma_o
    phi_inf: np.ndarray  # (ni,) free-stream potential at the ring nodes
    h: np.ndarray  # (ni,) vortex potential per unit Gamma_o at the ring nodes (h[-1] = h[0] - 1)
    mass0: np.ndarray  # (ni-1, 2, 2) int kappa0 N_a N_b ds per edge
    mass1: np.ndarray  # (ni-1, 2, 2) int kappa1 N_a N_b ds per edge
    massx: np.ndarray  # (ni-1, 2, 2) int M^2 n_xs N_a N_b ds per edge (the density perturbation of dPhi_far/dt)
    flux_inf: np.ndarray  # (ni-1, 2) int N_a dPhi_inf/dn ds
    flux_h: np.ndarray  # (ni-1, 2) int N_a L[h] ds (the linearised mass flux of the vortex, steady part)

    @property
    def edges(self) -> np.ndarray:
        """(ni-1, 2) ring-node indices of each edge."""
        k = np.arange(self.ids.size - 1)
        return np.stack([k, k + 1], axis=1)


def far_field(grid: OGrid, mach: float, alpha: float, centre: float = 0.25) -> FarField:
    """Build the far-field operators of ``grid`` for free-stream Mach ``mach`` and angle ``alpha`` (radians)."""

    ni, nj = grid.shape
    xr, yr = grid.x[:, -1], grid.y[:, -1]
    ids = grid.node_ids[:, -1]
    sign = grid.cut_sign[:, -1].astype(float)
    beta = np.sqrt(1.0 - mach**2)
    ca, sa = np.cos(alpha), np.sin(alpha)
    phi_inf = xr * ca + yr * sa
    # zero mean over the circle (1/2 at the upper side of the cut, -1/2 at the lower): the vortex potential must not
    # carry a constant times Gamma, which in unsteady compressible flow would pump the whole domain (see above)
    h = 0.5 - vortex_angle(xr, yr, alpha, beta, centre) / (2 * np.pi)

    dx, dy = np.diff(xr), np.diff(yr)
    length = np.hypot(dx, dy)
    nx, ny = dy / length, -dx / length  # outward (counterclockwise ring)
    n_shape = np.stack([1.0 - _G, _G], axis=1)  # (gauss, a)
    mass0 = np.zeros((ni - 1, 2, 2))
    mass1 = np.zeros((ni - 1, 2, 2))
    massx = np.zeros((ni - 1, 2, 2))
    flux_inf = np.zeros((ni - 1, 2))
    flux_h = np.zeros((ni - 1, 2))
    # one-way (outgoing-wave) condition of the convected Helmholtz equation (see the module docstring)
    xs0 = (0.5 * (xr[:-1] + xr[1:]) - 0.5) * ca + 0.5 * (yr[:-1] + yr[1:]) * sa
    ys0 = -(0.5 * (xr[:-1] + xr[1:]) - 0.5) * sa + 0.5 * (yr[:-1] + yr[1:]) * ca
    nxs, nys = nx * ca + ny * sa, -nx * sa + ny * ca
    rho_pg = np.sqrt((xs0 / beta) ** 2 + ys0**2)
    m2 = mach**2
    rn = (xs0 * nxs + ys0 * nys) / rho_pg  # (r . n) / rho, r from the centre of the circle
    kappa0 = rn / rho_pg
    kappa1 = (mach / beta) * rn
    for g, s in enumerate(_G):
        xg = xr[:-1] + s * dx
        yg = yr[:-1] + s * dy
        w = 0.5 * length
        xs = (xg - centre) * ca + yg * sa
        ys = -(xg - centre) * sa + yg * ca
        den = xs**2 + (beta * ys) ** 2
        # grad theta_c = beta (xs grad ys - ys grad xs) / (xs^2 + beta^2 ys^2)
        tx = beta * (xs * (-sa) - ys * ca) / den
        ty = beta * (xs * ca - ys * sa) / den
        dh_dn = -(tx * nx + ty * ny - m2 * nxs * (tx * ca + ty * sa)) / (2 * np.pi)
        na = n_shape[g]
        nn = np.outer(na, na)
        mass0 += (w * kappa0)[:, None, None] * nn
        mass1 += (w * kappa1)[:, None, None] * nn
        massx += (w * m2 * nxs)[:, None, None] * nn
        flux_inf += (w * (ca * nx + sa * ny))[:, None] * na
        flux_h += (w * dh_dn)[:, None] * na
    return FarField(ids, sign, phi_inf, h, mass0, mass1, massx, flux_inf, flux_h)


def edge_residual(ff: FarField, phi_ring, gamma_b, wake_pot=None, wake_flux=None, phid_ring=None, gammad_b=None,
                  waked_pot=None) -> np.ndarray:
    """Boundary-integral contribution of every edge to the rows of its two nodes, (ni-1, 2).

    ``phi_ring`` (ni,): the potential at the ring nodes (both sides of the cut, the jump included); ``gamma_b`` the
    circulation of the bound vortex (the steady Gamma; the trailing-edge jump g_0 in unsteady flow). Unsteady flow
    adds the potential ``wake_pot`` (ni,) and normal-flux integrals ``wake_flux`` (ni-1, 2) of the wake sheet
    (:class:`WakeSheet`) and the time derivatives (``*d``) for the absorbing term. Complex-step safe.
    """
    e = ff.edges
    d = phi_ring - ff.phi_inf - gamma_b * ff.h
    flux = ff.flux_inf + gamma_b * ff.flux_h
    if wake_pot is not None:
        d = d - wake_pot
        flux = flux + wake_flux
    r = -flux + np.einsum("kab,kb->ka", ff.mass0, d[e])
    if phid_ring is not None:
        fard = gammad_b * ff.h if waked_pot is None else gammad_b * ff.h + waked_pot  # d(Phi_far - Phi_inf)/dt
        r = r + np.einsum("kab,kb->ka", ff.mass1, (phid_ring - fard)[e]) + np.einsum("kab,kb->ka", ff.massx, fard[e])
    return r


def edge_triplets(ff: FarField, wk: "WakeSheet", ids, go: int, g0: int, wake0: int):
    """The linear part of :func:`edge_residual` (rows and columns of the unknown vector) as COO triplets
    ``{0: [(rows, cols, vals), ...], 1: [...]}`` of A0 and A1: ``ids`` (ni,) the unknown of each ring node (the last
    repeats the first), ``go`` the unknown of the potential jump at the ring's cut node, ``g0`` that of the strength
    of the vortex (the bound circulation, the trailing-edge jump, with the sheet of the whole wake; the jump at the
    ring's cut node, the enclosed circulation, with a sheet of the wake beyond it) and ``wake0`` that of the first
    wake node (the sheet's nodes are consecutive unknowns)."""
    e = ff.edges
    rows_e = np.asarray(ids)[e]
    wake_cols = wake0 + np.arange(wk.m)
    out = {0: [], 1: []}
    for which, mass in ((0, ff.mass0), (1, ff.mass1)):
        out[which].append((np.repeat(rows_e[:, :, None], 2, axis=2).ravel(),
                           np.repeat(rows_e[:, None, :], 2, axis=1).ravel(), mass.ravel()))
        out[which].append((rows_e.ravel(), np.full(e.size, go), np.einsum("kab,kb->ka", mass, ff.sign[e]).ravel()))
        # Phi_far's own terms: its flux (A0) and, in A1, the absorbing term on -Phi_far plus the density
        # perturbation -M^2 n_xs dPhi_far/dt of its mass flux (massx)
        mfar = mass if which == 0 else mass - ff.massx
        c0 = -np.einsum("kab,kb->ka", mfar, ff.h[e]) - (ff.flux_h if which == 0 else 0.0)
        out[which].append((rows_e.ravel(), np.full(e.size, g0), c0.ravel()))
        cw = -np.einsum("kab,kbm->kam", mfar, wk.W[e]) - (wk.flux if which == 0 else 0.0)
        out[which].append((np.repeat(rows_e.ravel(), wk.m), np.tile(wake_cols, e.size), cw.ravel()))
    return out


@dataclass(frozen=True)
class WakeSheet:
    """The wake as a doublet sheet, inside the grid along the cut and continued beyond the outer circle.

    Nodes ``k = 0 .. m-1`` along the wake: the cut nodes ``j = 0 .. nj-1`` of the grid (``k = j``, ``k = 0`` the
    trailing edge), then virtual nodes beyond the outer circle along the direction of the last cut segment with
    geometrically growing spacing, to ``length`` chords past the circle, and a last semi-infinite segment.
    With ``g_k`` the potential jump at node k (upper minus lower), segment strengths the mean of their end values,
    the potential of the shed vorticity (bound vortex of strength g_0 at the quarter chord, :attr:`FarField.h`,
    plus the sheet of strength g - g_0, which is what the wake adds to it) at the ring nodes is ``W @ g`` and the
    integrals of its steady mass flux ``L`` (module docstring) over the ring edges ``flux @ g``. Both vanish in
    steady flow (all g_k equal). The sheet uses the Prandtl-Glauert stretching of the normal coordinate (as the
    compressible vortex of the far field).
    """

    x: np.ndarray  # (m,) wake node coordinates
    y: np.ndarray
    n_inside: int  # nodes on the cut (nj)
    W: np.ndarray = field(repr=False)  # (ni, m)
    flux: np.ndarray = field(repr=False)  # (ni-1, 2, m)

    @property
    def m(self) -> int:
        """Number m of wake nodes (cut nodes plus the virtual ones beyond the outer circle)."""
        return self.x.size

    @property
    def segment_lengths(self) -> np.ndarray:
        """Lengths (chords) of the m - 1 finite segments between consecutive wake nodes."""
        return np.hypot(np.diff(self.x), np.diff(self.y))


def _doublet_segments(px, py, ax, ay, bx, by, beta, semi_infinite=None):
    """Potential and gradient at points P (np,) of unit doublet segments A -> B (ns,), jump +1 on the left side:
    D = (1/2 pi)(atan2(eta, xi - L) - atan2(eta, xi)). ``semi_infinite``: mask of segments that continue to
    infinity beyond A along A -> B. Returns D (np, ns), dD/dx, dD/dy."""
    tx, ty = bx - ax, by - ay
    L = np.hypot(tx, ty)
    tx, ty = tx / L, ty / L
    nx, ny = -ty, tx
    rx, ry = px[:, None] - ax[None, :], py[:, None] - ay[None, :]
    xi = rx * tx + ry * ty
    eta = beta * (rx * nx + ry * ny)
    ang_a = np.arctan2(eta, xi)
    ra2 = xi**2 + eta**2
    ga_xi, ga_eta = -eta / ra2, xi / ra2
    xb = xi - L
    ang_b = np.arctan2(eta, xb)
    rb2 = xb**2 + eta**2
    gb_xi, gb_eta = -eta / rb2, xb / rb2
    if semi_infinite is not None:
        inf = np.broadcast_to(semi_infinite[None, :], xi.shape)
        ang_b = np.where(inf, np.pi * np.sign(eta), ang_b)
        gb_xi = np.where(inf, 0.0, gb_xi)
        gb_eta = np.where(inf, 0.0, gb_eta)
    D = (ang_b - ang_a) / (2 * np.pi)
    d_xi = (gb_xi - ga_xi) / (2 * np.pi)
    d_eta = beta * (gb_eta - ga_eta) / (2 * np.pi)
    return D, d_xi * tx + d_eta * nx, d_xi * ty + d_eta * ny


def wake_sheet(grid: OGrid, mach: float, length: float = 1000.0, growth: float = 1.04,
               alpha: float = 0.0, first: int = 0) -> WakeSheet:
    """Build the wake sheet of ``grid`` (see :class:`WakeSheet`) for free-stream Mach ``mach``. With ``first`` > 0
    only the segments from wake node ``first`` on, of strength g - g_first (the vorticity beyond that node)."""
    beta = np.sqrt(1.0 - mach**2)
    ca, sa = np.cos(alpha), np.sin(alpha)
    xc, yc = grid.x[0], grid.y[0]
    ds0 = np.hypot(xc[-1] - xc[-2], yc[-1] - yc[-2])
    tx, ty = (xc[-1] - xc[-2]) / ds0, (yc[-1] - yc[-2]) / ds0
    s, ds = [0.0], ds0
    while s[-1] < length:
        s.append(s[-1] + ds)
        ds *= growth
    s = np.array(s[1:])
    wx = np.concatenate([xc, xc[-1] + s * tx])
    wy = np.concatenate([yc, yc[-1] + s * ty])
    m = wx.size
    # segments: m-1 finite ones and a semi-infinite one from the last node
    ax, ay = wx, wy
    bx = np.concatenate([wx[1:], [wx[-1] + tx]])
    by = np.concatenate([wy[1:], [wy[-1] + ty]])
    semi = np.zeros(m, bool)
    semi[-1] = True
    # node weights of the segment strengths (mean of the end values; the last one carries g_{m-1}), minus g_0
    P = np.zeros((m, m))  # segment -> node weights
    k = np.arange(m - 1)
    P[k, k] = 0.5
    P[k, k + 1] = 0.5
    P[m - 1, m - 1] = 1.0

    def on_nodes(D):
        D = D.copy()
        D[:, :first] = 0.0
        Wn = D @ P
        Wn[:, first] -= D.sum(axis=1)
        return Wn

    # ring nodes; the two on the cut sit on the sheet: evaluate just above / below it
    xr, yr = grid.x[:, -1].copy(), grid.y[:, -1].copy()
    eps = 1e-9
    xr[0], yr[0] = xr[0] - eps * ty, yr[0] + eps * tx
    xr[-1], yr[-1] = xr[-1] + eps * ty, yr[-1] - eps * tx
    D, _, _ = _doublet_segments(xr, yr, ax, ay, bx, by, beta, semi)
    W = on_nodes(D)
    xo, yo = grid.x[:, -1], grid.y[:, -1]
    dx, dy = np.diff(xo), np.diff(yo)
    el = np.hypot(dx, dy)
    nxo, nyo = dy / el, -dx / el
    flux = np.zeros((xo.size - 1, 2, m))
    for g, sg in enumerate(_G):
        _, Dx, Dy = _doublet_segments(xo[:-1] + sg * dx, yo[:-1] + sg * dy, ax, ay, bx, by, beta, semi)
        # the mass flux of the linearised equation, dW/dn - M^2 n_xs dW/dx_s (module docstring)
        dn = on_nodes(Dx * nxo[:, None] + Dy * nyo[:, None]
                      - mach**2 * (nxo * ca + nyo * sa)[:, None] * (Dx * ca + Dy * sa))
        na = np.array([1.0 - sg, sg])
        flux += 0.5 * el[:, None, None] * na[None, :, None] * dn[:, None, :]
    return WakeSheet(wx, wy, grid.nj, W, flux)
