"""Far-field condition on the outer circle of the O-grid, steady and unsteady (one formulation for both).

The outer circle is a Galerkin boundary: its nodes keep their weak-form rows, and the boundary integral of the weak
form, ``- int N_a rho dPhi/dn ds`` (rho = 1 there, the free-stream density), is closed by a model of the outward
normal velocity:

    dPhi/dn = dPhi_far/dn - kappa0 d - kappa1 dd/dt,     d = Phi - Phi_far,
    Phi_far = x cos(alpha) + y sin(alpha) + Gamma_o h,   h = -theta_c / (2 pi),

the free stream plus the compressible vortex (``theta_c`` the Prandtl-Glauert-stretched polar angle about the quarter
chord in the free-stream frame, :func:`core.steady.vortex_angle`) whose strength ``Gamma_o`` is the potential jump
where the wake cut meets the circle (the steady circulation; in unsteady flow the convected wake jump there).

* ``kappa0 = 1/r`` (Robin): exact for the doublet, the leading steady disturbance beyond the vortex; it makes the
  problem non-singular without pinning the potential.
* ``kappa1 = M / (1 + M cos(theta_n))``, ``cos(theta_n) = e_inf . n``: the first-order absorbing (Sommerfeld)
  condition for the convected wave equation, ``dphi/dn = -(1/c_n) dphi/dt`` with ``c_n = a + V . n`` the speed at
  which an outgoing wave leaves through the boundary (a = 1/M in free-stream units). It enters only the unsteady
  operator A1 and lets acoustic waves and the shed wake leave the domain instead of reflecting off a fixed wall.

At steady state (d/dt = 0) the condition is the steady far field, so the steady Jacobian is exactly the A0 of the
linearised unsteady system. Free-stream flow is reproduced exactly (the normals are those of the polygonal boundary).
Edges are integrated with 2-point Gauss; ``d`` is interpolated linearly from the nodes (it is continuous across the
cut: both Phi and Phi_far jump by Gamma_o there).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .grid import OGrid

__all__ = ["FarField", "far_field", "edge_residual"]

_G = np.array([0.5 - 0.5 / np.sqrt(3.0), 0.5 + 0.5 / np.sqrt(3.0)])  # 2-point Gauss on [0, 1], weights 1/2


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
    flux_inf: np.ndarray  # (ni-1, 2) int N_a dPhi_inf/dn ds
    flux_h: np.ndarray  # (ni-1, 2) int N_a dh/dn ds

    @property
    def edges(self) -> np.ndarray:
        """(ni-1, 2) ring-node indices of each edge."""
        k = np.arange(self.ids.size - 1)
        return np.stack([k, k + 1], axis=1)


def far_field(grid: OGrid, mach: float, alpha: float, centre: float = 0.25) -> FarField:
    """Build the far-field operators of ``grid`` for free-stream Mach ``mach`` and angle ``alpha`` (radians)."""
    from .steady import vortex_angle  # one definition of theta_c

    ni, nj = grid.shape
    xr, yr = grid.x[:, -1], grid.y[:, -1]
    ids = grid.node_ids[:, -1]
    sign = grid.cut_sign[:, -1].astype(float)
    beta = np.sqrt(1.0 - mach**2)
    ca, sa = np.cos(alpha), np.sin(alpha)
    phi_inf = xr * ca + yr * sa
    h = -vortex_angle(xr, yr, alpha, beta, centre) / (2 * np.pi)

    dx, dy = np.diff(xr), np.diff(yr)
    length = np.hypot(dx, dy)
    nx, ny = dy / length, -dx / length  # outward (counterclockwise ring)
    n_shape = np.stack([1.0 - _G, _G], axis=1)  # (gauss, a)
    mass0 = np.zeros((ni - 1, 2, 2))
    mass1 = np.zeros((ni - 1, 2, 2))
    flux_inf = np.zeros((ni - 1, 2))
    flux_h = np.zeros((ni - 1, 2))
    kappa1 = mach / (1.0 + mach * (ca * nx + sa * ny))
    for g, s in enumerate(_G):
        xg = xr[:-1] + s * dx
        yg = yr[:-1] + s * dy
        w = 0.5 * length
        r = np.hypot(xg - centre, yg)
        xs = (xg - centre) * ca + yg * sa
        ys = -(xg - centre) * sa + yg * ca
        den = xs**2 + (beta * ys) ** 2
        # grad theta_c = beta (xs grad ys - ys grad xs) / (xs^2 + beta^2 ys^2)
        tx = beta * (xs * (-sa) - ys * ca) / den
        ty = beta * (xs * ca - ys * sa) / den
        dh_dn = -(tx * nx + ty * ny) / (2 * np.pi)
        na = n_shape[g]
        nn = np.outer(na, na)
        mass0 += (w / r)[:, None, None] * nn
        mass1 += (w * kappa1)[:, None, None] * nn
        flux_inf += (w * (ca * nx + sa * ny))[:, None] * na
        flux_h += (w * dh_dn)[:, None] * na
    return FarField(ids, sign, phi_inf, h, mass0, mass1, flux_inf, flux_h)


def edge_residual(ff: FarField, phi_ring, gamma_o, phid_ring=None, gammad_o=None) -> np.ndarray:
    """Boundary-integral contribution of every edge to the rows of its two nodes, (ni-1, 2).

    ``phi_ring`` (ni,): the potential at the ring nodes (both sides of the cut, i.e. including the jump);
    ``gamma_o`` the jump at the outer end of the cut; the ``*d`` arguments their time derivatives (unsteady only).
    Works with complex arrays (complex-step derivatives).
    """
    e = ff.edges
    d = phi_ring - ff.phi_inf - gamma_o * ff.h
    r = -(ff.flux_inf + gamma_o * ff.flux_h) + np.einsum("kab,kb->ka", ff.mass0, d[e])
    if phid_ring is not None:
        dd = phid_ring - gammad_o * ff.h
        r = r + np.einsum("kab,kb->ka", ff.mass1, dd[e])
    return r
