"""A perfectly matched layer beyond the outer circle of the O-grid, for the linearised unsteady flow (equation (7)).

The layer is a ring of ``cells`` radial cells of equal width between the outer circle r = R (r measured from the
circle's centre, the mid-chord) and r = R + D, on the continuations of the grid's radial lines (which meet the
circle radially), with the grid's 128 cells around. In it the disturbance obeys the linearised potential equation
of the free stream (speed 1 along x_s, Mach M), written in the Lorentz / Prandtl-Glauert frame and analytically
continued to complex coordinates. The steady problem does not see it (core.steady keeps the far field of
core.far_field on the outer circle).

Lorentz frame. With ``phi = psi exp(j K x_s)``, ``K = w M^2 / beta^2`` (time factor exp(+j w t): the time
t + M^2 x_s / beta^2), psi solves the Helmholtz equation ``psi_XX + psi_YY + k0^2 psi = 0``, ``X = x_s / beta``,
``k0 = w M / beta``, in which every outgoing disturbance -- the upstream acoustic waves and the convected wake
included -- has its phase moving outward, so that one complex stretching damps all of them (in the physical frame
the upstream waves have phase and group velocities of opposite signs, and a stretching of x itself amplifies them).
With the test function ``N exp(+j K x_s)`` the exponentials cancel, and the weak form times beta is

    int (D- phi)^T Pi (D+ N) + (M^2/beta^2) lam^2 phi N dx,    D-+ = grad -+ lam (M^2/beta^2) e_s,
    Pi = I - M^2 e_s e_s^T,    lam = j w,

which is exactly the linearised weak form of the grid's elements about the free stream, K' - lam M' (the mass flux
``grad phi - M^2 (lam phi + d_s phi) e_s`` tested with grad N, minus lam times the density perturbation
``-M^2 (lam phi + d_s phi)`` tested with N). The unstretched part of the layer's elements is that form with the
grid elements' quadrature (:func:`free_stream_elements`: 2x2 Gauss for grad phi . grad N, the density perturbation
at the centroid), so that the outer circle is no boundary but an interface: with sigma = 0 the layer is the grid
continued.

Stretching. Points move along the rays from the centre, ``x~ = c + (x - c) r~(r) / r``, with

    r~ = r + S(r) / (lam + alpha),   S(r) = int_R^r sigma,   sigma = sigma_max ((r - R) / D)^p,

a complex-frequency-shifted (CFS) stretching. For w >> alpha it damps an outgoing wave of wavenumber k along the
ray by exp(-k S(R + D) / w), independently of the frequency: the acoustic waves by exp(-(M/beta) f S) (f >= 1, the
Prandtl-Glauert length per unit r), the wake jump by exp(-S / beta^2). For w << alpha it is the real stretching
r~ = r + S / alpha, so that at low frequency, where the waves are long and no layer of a few chords can damp them,
it carries the far field out to R~ = R + D + S(R + D) / alpha (98 chords for R = 10 with the defaults). Its
Jacobian is diagonal in the polar frame (e_r, e_t), s_r = 1 + sigma / a and t = r~ / r = 1 + sbar / a
(a = lam + alpha, sbar = S / r), and the weak form becomes

    int (D- phi)^T H (D+ N) + (M^2/beta^2) lam^2 s_r t phi N dx,    H = det J J^-1 Pi J^-T
      = Pi + (t/s_r - 1) Pi_rr e_r e_r^T + (s_r/t - 1) Pi_tt e_t e_t^T,
    t/s_r - 1 = (sbar - sigma) / (a + sigma),   s_r/t - 1 = (sigma - sbar) / (a + sbar),
    lam^2 (s_r t - 1) = (sigma + sbar)(lam - alpha) + sigma sbar + ((sigma + sbar) alpha^2 - 2 alpha sigma sbar) / a
                        + sigma sbar alpha^2 / a^2,

(Pi_rr = e_r^T Pi e_r, Pi_tt likewise). The rational terms are carried by auxiliary unknowns with first-order
rows, so that the system stays the quadratic pencil A0 + lam A1 - lam^2 A2 with real matrices (a real, causal
time-domain system): per layer element, at its centroid, ``z_k = (u_k . D- phi) / (a + p_k)``, i.e.
``(lam + p_k) z_k = u_k . D- phi`` (u_r = e_r, p_r = alpha + sigma; u_t = e_t, p_t = alpha + sbar), with the
stiffness terms ``|e| c_k z_k (u_k . D+ N)`` (c_r = (sbar - sigma) Pi_rr, c_t = (sigma - sbar) Pi_tt), and
``y1 = phi_c / a``, ``y2 = y1 / a`` for the mass term (the grid elements' density perturbation is a centroid value
too). The stretching terms are corrections at the centroid to the fully integrated unstretched form (their
coefficients vanish with sigma), as the grid elements' density terms are. Every auxiliary unknown belongs to one
element, so core.sparse_lu.SchurFactor eliminates them before the LU without fill beyond the element blocks.

Wake. The cut continues through the layer along the ray theta = 0 with a jump unknown at every layer node. The jump
of the continued field obeys ``d_x g = -lam (s_r - M^2) / beta^2 g`` (the jump g0 exp(-lam x) of the physical
frame, g0 exp(-lam x / beta^2) in the Lorentz frame, continued), discretised by the box scheme of core.unsteady with
an auxiliary eta = mean(g) / a per segment; at w = 0 the jump is constant: the circulation reaches the end.

End of the layer. The far field of core.far_field closes the layer at r = R + D, evaluated on the layer's image
under the real stretching (the ``virtual`` grid: the grid plus the layer rings at r~(lam = 0)): the potential jump
at the end's cut node is the circulation enclosed by the end circle, its compressible vortex, the doublet sheet of
the wake beyond the end (strength g - g_end), the Robin condition on the rest and the one-way term. At w = 0 this
is exact: the layer is then a real stretching, and the steady perturbation field is that of the grid extended to R~
with the far field there. At w > alpha what reaches the end of the layer has been damped.

Measured (benchmarks/far_field.py; 129 x 51, R = 10, against the same grid continued to R = 40 with the layer
there): the frequency response of NACA 0006 at M 0.5 and 0.7 and NACA 64A010 at M 0.79 (alpha 0 and 1) within
0.50 % in |c_l| and |c_m| and 0.45 degree over 0.05 <= omega_bar <= 2 (the local far field on the outer circle:
7.5 % and 5.2 degrees), Isogai A flutter points within 0.42 % (local: 14.5 %). The layer's own discretisation error,
against the same layer refined to 32 cells over 10 chords: 0.04 % in the pitch c_l of NACA 0002 at M 0.8, omega_bar
0.257 (8 cells over 5 chords: 0.17 %). The defaults add (ni - 1) cells layer nodes, 4 auxiliary unknowns per layer
element and one per layer wake segment (N = 16862 instead of 6601; 8654 after their elimination, which
core.sparse_lu does before each LU).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from . import elements
from .far_field import FarField, WakeSheet, edge_triplets, far_field, wake_sheet
from .grid import OGrid

__all__ = ["LayerSpec", "AbsorbingLayer", "absorbing_layer", "free_stream_elements", "DEFAULT_LAYER"]

CENTRE = 0.5  # x of the outer circle's centre (core.grid)


@dataclass(frozen=True)
class LayerSpec:
    """The layer: ``cells`` radial cells of equal width over ``thickness`` chords, peak damping ``sigma`` (in V/c)
    with the profile power ``power``, and the CFS shift ``alpha`` (V/c)."""

    cells: int = 16
    thickness: float = 8.0
    sigma: float = 4.0
    power: float = 2.0
    alpha: float = 0.1

    def __post_init__(self):
        if not (self.cells >= 1 and self.thickness > 0 and self.sigma >= 0 and self.power >= 0 and self.alpha > 0):
            raise ValueError(f"bad absorbing layer {self}: need cells >= 1, thickness > 0, sigma >= 0, power >= 0, "
                             "alpha > 0")

    def profile(self, R: float, r):
        """(sigma, S) at radii r >= R: the damping and its integral from R."""
        u = np.clip((np.asarray(r, float) - R) / self.thickness, 0.0, None)
        return self.sigma * u**self.power, self.sigma * self.thickness / (self.power + 1.0) * u ** (self.power + 1.0)

    def radii(self, R: float) -> np.ndarray:
        """The ring radii R, R + D / cells, ..., R + D (cells + 1 values)."""
        return R + self.thickness * np.arange(self.cells + 1) / self.cells


DEFAULT_LAYER = LayerSpec()


@dataclass(frozen=True)
class AbsorbingLayer:
    """The layer's geometry and its rows of (7) in the unknowns of the whole system, ``P0 + lam P1 + lam^2 P2``
    (A0 += P0, A1 += P1, A2 -= P2), acting on the perturbation of the state. Unknowns: the grid's nodes (n), the wake
    jumps (the cut inside the grid, the layer's cut, the sheet beyond; ``wake.m``), the layer's nodes from ``node0``,
    the auxiliary unknowns from ``aux0`` to ``size``."""

    spec: LayerSpec
    radii: np.ndarray  # (cells + 1,) ring radii, radii[0] = R
    x: np.ndarray = field(repr=False)  # (ni, cells + 1) node coordinates, column 0 the outer circle of the grid
    y: np.ndarray = field(repr=False)
    virtual: OGrid = field(repr=False)  # the grid plus the layer rings moved to r~(lam = 0)
    ff: FarField = field(repr=False)  # far field of the virtual grid's outer circle (the end of the layer)
    wake: WakeSheet = field(repr=False)  # wake nodes of the virtual grid; the sheet from the end of the layer on
    node0: int
    aux0: int
    size: int
    P0: sp.csr_matrix = field(repr=False)
    P1: sp.csr_matrix = field(repr=False)
    P2: sp.csr_matrix = field(repr=False)

    @property
    def cells(self) -> int:
        """Radial cells of the layer."""
        return self.spec.cells

    @property
    def n_extra(self) -> int:
        """Unknowns the layer adds beyond the grid's nodes and the wake jumps."""
        return self.size - self.node0


def _integrals(xe, ye, es):
    """int grad N_a . grad N_b, int N_a and int d_s N_a over each element (2x2 Gauss): (ne, 4, 4), (ne, 4), (ne, 4)."""
    ne = xe.shape[0]
    stiff, int_n, int_ds = np.zeros((ne, 4, 4)), np.zeros((ne, 4)), np.zeros((ne, 4))
    for xi, eta, w in elements.quadrature_points():
        b, det = elements.gradient_operator(xe, ye, xi, eta)
        wd = w * np.abs(det)
        stiff += wd[:, None, None] * np.einsum("eka,ekb->eab", b, b)
        int_n += wd[:, None] * elements.shape(xi, eta)[None, :]
        int_ds += wd[:, None] * np.einsum("k,eka->ea", es, b)
    return stiff, int_n, int_ds


def free_stream_elements(xe, ye, mach: float, alpha: float):
    """The grid elements' linearisation about the free stream (rho = 1, speed 1 along alpha), (P0, P1, P2) blocks
    (ne, 4, 4) of K' - lam M' = P0 + lam P1 + lam^2 P2 (rows: test functions; columns: nodal values)::

        P0 = int grad N_a . grad N_b - M^2 (int d_s N_a) (d_s N_b)_c,
        P1 = M^2 ((int N_a) (d_s N_b)_c - (int d_s N_a) N_b(c)),    P2 = M^2 (int N_a) N_b(c),

    the integrals by 2x2 Gauss, (.)_c at the centroid (the density perturbation of the grid elements)."""
    es = np.array([np.cos(alpha), np.sin(alpha)])
    m2 = mach**2
    b_c, _ = elements.gradient_operator(xe, ye, 0.0, 0.0)
    ds_c = np.einsum("k,eka->ea", es, b_c)
    n_c = elements.shape(0.0, 0.0)
    stiff, int_n, int_ds = _integrals(xe, ye, es)
    P0 = stiff - m2 * int_ds[:, :, None] * ds_c[:, None, :]
    P1 = m2 * (int_n[:, :, None] * ds_c[:, None, :] - int_ds[:, :, None] * n_c[None, None, :])
    P2 = m2 * int_n[:, :, None] * n_c[None, None, :]
    return P0, P1, P2


def absorbing_layer(grid: OGrid, mach: float, alpha: float, spec: LayerSpec, n: int, wake_length: float,
                    wake_growth: float) -> AbsorbingLayer:
    """Build the layer beyond ``grid`` for the free stream (Mach ``mach``, incidence ``alpha`` radians); ``n`` is the
    number of distinct grid nodes (the wake jumps follow them in the unknowns, then the layer's nodes, then the
    auxiliary unknowns)."""
    ni, nj = grid.shape
    L, R, al = spec.cells, grid.radius, spec.alpha
    radii = spec.radii(R)
    ang = np.arctan2(grid.y[:, -1], grid.x[:, -1] - CENTRE)
    x = CENTRE + radii[None, :] * np.cos(ang)[:, None]
    y = radii[None, :] * np.sin(ang)[:, None]
    x[:, 0], y[:, 0] = grid.x[:, -1], grid.y[:, -1]
    x[-1], y[-1] = x[0], y[0]
    _, S = spec.profile(R, radii)
    scale = (radii + S / al) / radii  # the real stretching at lam = 0
    virtual = OGrid(x=np.concatenate([grid.x, CENTRE + (x[:, 1:] - CENTRE) * scale[None, 1:]], axis=1),
                    y=np.concatenate([grid.y, y[:, 1:] * scale[None, 1:]], axis=1), t=grid.t,
                    radius=float(radii[-1] * scale[-1]), airfoil=grid.airfoil)
    ff = far_field(virtual, mach, alpha)
    g_end = nj - 1 + L  # wake node at the end of the layer
    wk = wake_sheet(virtual, mach, wake_length, wake_growth, alpha=alpha, first=g_end)
    node0 = n + wk.m
    ne = (ni - 1) * L
    aux0 = node0 + (ni - 1) * L
    size = aux0 + 4 * ne + L

    # unknowns of the layer's nodes (i, l), l = 0 the grid's outer circle; the lower side of the cut (i = ni - 1)
    # shares the unknown of i = 0 and subtracts the jump of wake node nj - 1 + l
    ii, ll = np.meshgrid(np.arange(ni), np.arange(L + 1), indexing="ij")
    i0 = np.where(ii == ni - 1, 0, ii)
    col = np.where(ll == 0, grid.node_ids[i0, nj - 1], node0 + i0 * L + (ll - 1))
    cut = np.where(ii == ni - 1, -1.0, 0.0)
    wcol = n + nj - 1 + ll
    ei, el = (a.ravel() for a in np.meshgrid(np.arange(ni - 1), np.arange(L), indexing="ij"))
    loc_i = np.stack([ei, ei + 1, ei + 1, ei], axis=1)  # local node order of core.grid.OGrid.elements
    loc_l = np.stack([el, el, el + 1, el + 1], axis=1)
    xe, ye = x[loc_i, loc_l], y[loc_i, loc_l]
    ecol, ecut, ewcol = col[loc_i, loc_l], cut[loc_i, loc_l], wcol[loc_i, loc_l]
    msk = ecut != 0

    trip = {0: [], 1: [], 2: []}

    def node_block(which, blk):
        """Element blocks (ne, 4 test functions, 4 nodal values) (the cut jump included)."""
        r = np.broadcast_to(ecol[:, :, None], blk.shape)
        c = np.broadcast_to(ecol[:, None, :], blk.shape)
        m = np.broadcast_to(msk[:, None, :], blk.shape)
        wc = np.broadcast_to(ewcol[:, None, :], blk.shape)
        cc = np.broadcast_to(ecut[:, None, :], blk.shape)
        trip[which].append((np.concatenate([r.ravel(), r[m]]), np.concatenate([c.ravel(), wc[m]]),
                            np.concatenate([blk.ravel(), (blk * cc)[m]])))

    def aux_column(which, aux, vals):
        """The element's auxiliary unknown ``aux`` (ne,) in its nodes' rows, coefficients (ne, 4)."""
        trip[which].append((ecol.ravel(), np.repeat(aux, 4), vals.ravel()))

    def aux_row(which, aux, vals):
        """The element's nodal values (the cut jump included) in the auxiliary rows ``aux``, coefficients (ne, 4)."""
        r = np.repeat(aux, 4)
        m = msk.ravel()
        trip[which].append((np.concatenate([r, r[m]]), np.concatenate([ecol.ravel(), ewcol.ravel()[m]]),
                            np.concatenate([vals.ravel(), (vals * ecut).ravel()[m]])))

    def diag(which, idx, vals):
        trip[which].append((idx, idx, np.broadcast_to(np.asarray(vals, float), idx.shape)))

    # the unstretched elements
    for which, blk in enumerate(free_stream_elements(xe, ye, mach, alpha)):
        node_block(which, blk)

    # the stretching, at the centroids
    k2 = mach**2 / (1.0 - mach**2)
    es = np.array([np.cos(alpha), np.sin(alpha)])
    b_c, _ = elements.gradient_operator(xe, ye, 0.0, 0.0)
    n_c = np.broadcast_to(elements.shape(0.0, 0.0), (ne, 4))
    _, int_n, _ = _integrals(xe, ye, es)
    area = int_n.sum(axis=1)
    rx, ry = xe.mean(axis=1) - CENTRE, ye.mean(axis=1)
    r = np.hypot(rx, ry)
    er = np.stack([rx / r, ry / r], axis=1)
    et = np.stack([-er[:, 1], er[:, 0]], axis=1)
    sg, Sg = spec.profile(R, r)
    sb = Sg / r
    aux = aux0
    for u, c, p in ((er, (sb - sg) * (1 - mach**2 * (er @ es) ** 2), al + sg),
                    (et, (sg - sb) * (1 - mach**2 * (et @ es) ** 2), al + sb)):
        z = aux + np.arange(ne)
        aux += ne
        ub = np.einsum("ek,eka->ea", u, b_c)  # u . grad N at the centroid
        us = (u @ es)[:, None]
        aux_column(0, z, (area * c)[:, None] * ub)  # |e| c z (u . D+ N)
        aux_column(1, z, (area * c)[:, None] * k2 * us * n_c)
        diag(0, z, p)  # (lam + p) z - u . D- phi = 0
        diag(1, z, 1.0)
        aux_row(0, z, -ub)
        aux_row(1, z, k2 * us * n_c)
    # the mass term: y1 = phi_c / a, y2 = y1 / a
    y1 = aux + np.arange(ne)
    y2 = y1 + ne
    aux += 2 * ne
    node_block(1, (k2 * (sg + sb))[:, None, None] * int_n[:, :, None] * n_c[:, None, :])
    node_block(0, (k2 * (sg * sb - al * (sg + sb)))[:, None, None] * int_n[:, :, None] * n_c[:, None, :])
    aux_column(0, y1, (k2 * ((sg + sb) * al**2 - 2 * al * sg * sb))[:, None] * int_n)
    aux_column(0, y2, (k2 * sg * sb * al**2)[:, None] * int_n)
    for yk in (y1, y2):
        diag(0, yk, al)
        diag(1, yk, 1.0)
    aux_row(0, y1, -n_c)
    trip[0].append((y2, y1, -np.ones(ne)))

    # the wake jumps through the layer: segment l from wake node nj-2+l to nj-1+l, l = 1..L
    g = n + nj - 1 + np.arange(1, L + 1)
    eta = aux + np.arange(L)
    aux += L
    assert aux == size
    dS, dr, beta2 = np.diff(S), np.diff(radii), 1.0 - mach**2
    trip[0] += [(g, g, 1.0 + dS / (2 * beta2)), (g, g - 1, -1.0 + dS / (2 * beta2)), (g, eta, -al * dS / beta2),
                (eta, eta, np.full(L, al)), (eta, g, np.full(L, -0.5)), (eta, g - 1, np.full(L, -0.5))]
    trip[1] += [(g, g, dr / 2), (g, g - 1, dr / 2), (eta, eta, np.ones(L))]

    # the end of the layer: the far field on the virtual grid's outer circle, the vortex of the enclosed circulation
    for which, t in edge_triplets(ff, wk, col[:, L], n + g_end, n + g_end, n).items():
        trip[which].extend(t)

    mats = [elements.assemble(trip[which], size) for which in (0, 1, 2)]
    return AbsorbingLayer(spec, radii, x, y, virtual, ff, wk, node0, aux0, size, *mats)
