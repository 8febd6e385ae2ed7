"""Steady transonic full potential on the O-grid: discrete residual, exact Jacobian, Newton's method.

Equations (1)-(5) of the paper (../shared/spec/equations.md), steady form. Normalisation: chords, free-stream speed,
free-stream density; Phi is the full potential (free stream x cos(alpha) + y sin(alpha) plus disturbance).

Unknowns ``U = [Phi at the distinct nodes (grid.n_nodes) ; Gamma]``. Gamma is the jump of Phi across the wake cut
(upper minus lower side), the circulation taken clockwise, so that c_l = 2 Gamma (Kutta-Joukowski).

Residual rows:

* node rows (wall and interior): the Galerkin weak form ``R_a = sum_e rho~_e int_e grad Phi . grad N_a dOmega``
  with bilinear quadrilaterals (2x2 Gauss), the density per element taken at its centroid and upwinded,
  ``rho~_e = rho_e - nu_e (rho_e - rho_u(e))`` (3), ``nu = nu0 Mhat^nu1`` below ``Mhat = 1`` and
  ``nu0 + 1 - 1/Mhat^2`` above (4), ``Mhat = max(M_e, M_u(e))`` (5). The wall needs no boundary term (no flux is the
  natural condition). The upstream element u(e) is the neighbour across the element face that the centroid velocity
  points away from, among the two grid directions the one most aligned with the velocity.
* outer-circle rows: the same weak form plus the far-field boundary integral of :mod:`core.far_field` (free stream
  plus the compressible vortex of strength Gamma, with a Robin condition on the remaining disturbance; the same
  condition closes the linearised unsteady problem, so this Jacobian is exactly its A0).
* the Gamma row: Kutta condition, equal pressure (equal speed) in the two wall elements at the trailing edge,
  ``|grad Phi|^2_upper - |grad Phi|^2_lower = 0``.

The sparsity pattern (own element plus every candidate upstream element) is built once per grid; a Jacobian is a
scatter of element blocks into it.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import RectBivariateSpline

from . import elements, sparse_lu
from .conventions import GAMMA, MAX_LOCAL_MACH, NU0, NU1, T_MIN, temperature_ratio
from .far_field import FarField, edge_residual, far_field
from .grid import OGrid
from . import loads

__all__ = ["Discretisation", "FlowCondition", "SteadyFlow", "ConvergenceError", "solve_steady", "discretise"]

DIRECT_STEPS = 30  # Newton steps of the first, direct attempt above the continuation start


class ConvergenceError(RuntimeError):
    """Newton's method did not converge; carries the last residual and the history."""

    def __init__(self, message: str, residual: float, history: list[float], converged_grid=None):
        super().__init__(message)
        self.residual = residual
        self.history = history
        self.converged_grid = converged_grid  # (ni, nj) of the finest coarser grid that converged, or None


@dataclass(frozen=True)
class FlowCondition:
    """Free-stream Mach number, angle of attack (degrees) and the upwinding constants of equation (4)."""

    mach: float
    alpha_deg: float
    nu0: float = NU0
    nu1: float = NU1
    gamma: float = GAMMA

    def __post_init__(self):
        for name in ("mach", "alpha_deg", "nu0", "nu1"):
            v = getattr(self, name)
            if not np.isfinite(v):
                raise ValueError(f"{name} must be a finite number, got {v}")
        if not 0.0 < self.mach < 1.0:
            raise ValueError(f"free-stream Mach number must be between 0 and 1 (exclusive), got {self.mach}")
        if abs(self.alpha_deg) > 15.0:
            raise ValueError(f"angle of attack must be within +-15 degrees for a potential-flow model, got {self.alpha_deg}")

    @property
    def alpha(self) -> float:
        return np.radians(self.alpha_deg)

    @property
    def c(self) -> float:
        """(gamma - 1)/2 M^2."""
        return 0.5 * (self.gamma - 1.0) * self.mach**2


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
class Discretisation:
    """Everything about the discrete steady problem that depends on the grid only (built once per grid)."""

    grid: OGrid = field(repr=False)
    n: int  # number of distinct nodes; U has n + 1 entries
    dof: np.ndarray  # (ne, 4) distinct-node numbers of each element
    cut: np.ndarray  # (ne, 4) -1 on the lower side of the cut
    xe: np.ndarray
    ye: np.ndarray
    b_c: np.ndarray  # (ne, 2, 4) gradient at the centroid
    stiff: np.ndarray  # (ne, 4, 4)
    nbr: np.ndarray  # (ne, 4) candidate upstream elements: i-1, i+1, j-1, j+1 (self where there is none)
    t_xi: np.ndarray  # (ne, 2) unit vectors of the grid directions at the centroid
    t_eta: np.ndarray
    outer: np.ndarray  # node numbers of the outer circle
    kutta_elems: tuple[int, int]  # (upper, lower) trailing-edge wall elements
    wall_elems: np.ndarray  # (ni-1,) elements with a face on the wall, in i order
    b_wall: np.ndarray  # (ni-1, 2, 4) gradient at the wall-face midpoints
    scatter: sp.csr_matrix = field(repr=False)  # (n+1, 4 ne) sums element rows into node rows
    row_scale: np.ndarray = field(repr=False)  # 1 / diag of the Laplacian on node rows, 1 on the Kutta row
    # Jacobian pattern
    indptr: np.ndarray = field(repr=False)
    indices: np.ndarray = field(repr=False)
    pos_own: np.ndarray = field(repr=False)  # (ne, 4, 4)
    pos_nbr: np.ndarray = field(repr=False)  # (ne, 4 candidates, 4, 4)
    pos_gam: np.ndarray = field(repr=False)  # (ne, 4)
    pos_ring: np.ndarray = field(repr=False)  # (ni-1, 2, 2): far-field edge blocks
    pos_ring_gam: np.ndarray = field(repr=False)  # (ni-1, 2): far-field edge rows, Gamma column
    pos_kutta: np.ndarray = field(repr=False)  # (2, 4) and then (Gamma, Gamma) at pos_kutta_gg
    pos_kutta_gg: int = 0
    cache: dict = field(default_factory=dict, repr=False, compare=False)  # per-grid results (the LU ordering)

    @property
    def n_unknowns(self) -> int:
        return self.n + 1

    @property
    def ne(self) -> int:
        return self.dof.shape[0]

    @property
    def nnz(self) -> int:
        return self.indices.size

    def element_values(self, U: np.ndarray) -> np.ndarray:
        """Phi at the four nodes of every element, the cut jump included: (ne, 4)."""
        return U[self.dof] + self.cut * U[self.n]

    def full_field(self, U: np.ndarray) -> np.ndarray:
        """Phi on the (ni, nj) grid, with both sides of the cut."""
        g = self.grid
        return U[g.node_ids] + g.cut_sign * U[self.n]


def discretise(grid: OGrid) -> Discretisation:
    """Element arrays, neighbour tables and the Jacobian sparsity pattern of a grid."""
    ni, nj = grid.shape
    nei, nej = ni - 1, nj - 1
    ids, cut = grid.node_ids.ravel(), grid.cut_sign.ravel()
    egrid = grid.elements
    dof, ecut = ids[egrid], cut[egrid]
    xe, ye = grid.x.ravel()[egrid], grid.y.ravel()[egrid]
    n = grid.n_nodes
    ne = dof.shape[0]

    b_c, _ = elements.gradient_operator(xe, ye, 0.0, 0.0)
    stiff = elements.stiffness(xe, ye)
    d = elements.shape_derivatives(0.0, 0.0)
    txi = np.stack([xe @ d[0], ye @ d[0]], axis=1)
    teta = np.stack([xe @ d[1], ye @ d[1]], axis=1)
    txi /= np.linalg.norm(txi, axis=1, keepdims=True)
    teta /= np.linalg.norm(teta, axis=1, keepdims=True)

    ei, ej = np.divmod(np.arange(ne), nej)
    self_ = np.arange(ne)
    nbr = np.stack(
        [
            ((ei - 1) % nei) * nej + ej,
            ((ei + 1) % nei) * nej + ej,
            np.where(ej > 0, self_ - 1, self_),
            np.where(ej < nej - 1, self_ + 1, self_),
        ],
        axis=1,
    )
    wall = ei[ej == 0] * nej
    b_wall, _ = elements.gradient_operator(xe[wall], ye[wall], 0.0, -1.0)

    outer = grid.node_ids[:, -1]  # ring nodes i = 0 .. ni-1 (the last repeats the first)
    ring = np.stack([outer[:-1], outer[1:]], axis=1)  # far-field edges

    # Row scaling: the Laplacian diagonal.
    diag = np.bincount(dof.ravel(), weights=np.einsum("eaa->ea", stiff).ravel(), minlength=n + 1)
    row_scale = np.where(np.arange(n + 1) == n, 1.0, 1.0 / np.where(diag > 0, diag, 1.0))

    # Scatter of element rows into node rows.
    rows = dof.ravel()
    scatter = sp.csr_matrix((np.ones(rows.size), (rows, np.arange(4 * ne))), shape=(n + 1, 4 * ne))

    # Sparsity pattern: rows of the element's own nodes, columns of the nodes of the element and of its four
    # candidate upstream elements. Every such entry couples nodes at most two grid lines apart, so the node-node part
    # is built as a table by row and grid offset (di, dj) (i periodic), 25 offsets per row, without sorting the
    # 80 ne (row, column) pairs (most of them duplicates).
    G = n
    kutta = (0 * nej + 0, (nei - 1) * nej + 0)
    li, lj = np.array([0, 1, 1, 0]), np.array([0, 0, 1, 1])  # grid offsets of the element's local nodes
    di_e = (nbr // nej - ei[:, None] + 1) % nei - 1  # (ne, 4) grid offsets of the candidate upstream elements
    dj_e = nbr % nej - ej[:, None]
    off_own = (li[None, :] - li[:, None] + 2) * 5 + (lj[None, :] - lj[:, None] + 2)  # (a, b)
    off_nbr = ((di_e[:, :, None, None] + li[None, None, None, :] - li[None, None, :, None] + 2) * 5
               + dj_e[:, :, None, None] + lj[None, None, None, :] - lj[None, None, :, None] + 2)  # (ne, 4, a, b)
    present = np.zeros((n, 25), dtype=bool)
    present[dof[:, :, None], off_own[None]] = True
    present[dof[:, None, :, None], off_nbr] = True
    # The Gamma column only has entries in the rows of elements that touch the cut, or whose candidate upstream
    # elements do (a dense column here would ruin the fill-in of the LU).
    near_cut = np.any(ecut != 0, axis=1) | np.any(np.any(ecut[nbr] != 0, axis=2), axis=1)
    has_gam = np.zeros(n, dtype=bool)
    has_gam[dof[near_cut].ravel()] = True
    has_gam[outer] = True
    node_i, node_j = np.divmod(np.arange(n), nj)
    odi, odj = np.divmod(np.arange(25), 5)
    cols = ((node_i[:, None] + odi[None, :] - 2) % nei) * nj + node_j[:, None] + odj[None, :] - 2
    cols = np.concatenate([np.where(present, cols, n + 1), np.where(has_gam, G, n + 1)[:, None]], axis=1)
    order = np.argsort(cols, axis=1, kind="stable")  # columns of each row ascending; absent (n + 1) last
    cols_sorted = np.take_along_axis(cols, order, axis=1)
    kutta_cols = np.unique(np.concatenate([dof[e] for e in kutta] + [[G]]))  # row G: the Kutta elements' nodes, G
    count = np.concatenate([present.sum(axis=1) + has_gam, [kutta_cols.size]])
    idx_dtype = np.int32 if 2 * count.sum() < np.iinfo(np.int32).max else np.int64
    indptr = np.concatenate([[0], np.cumsum(count)]).astype(idx_dtype)
    indices = np.concatenate([cols_sorted[cols_sorted <= n], kutta_cols]).astype(idx_dtype)
    nnz = indices.size
    # position of (row, offset) in the CSR data: rank within the row plus the row start
    table = np.empty((n, 26), dtype=np.intp)
    np.put_along_axis(table, order, indptr[:n, None] + np.arange(26)[None, :], axis=1)

    pos_own = table[dof[:, :, None], off_own[None]]
    pos_nbr = table[dof[:, None, :, None], off_nbr]
    gam_pos = np.where(has_gam, indptr[1:n + 1] - 1, nnz).astype(np.intp)  # Gamma: the last column of a row
    pos_gam = np.where(~near_cut[:, None], nnz, gam_pos[dof])
    ring_off = (np.array([[0, 1], [-1, 0]]) + 2) * 5 + 2  # edge nodes: same j, consecutive i
    pos_ring = table[ring[:, :, None], ring_off[None]]
    pos_ring_gam = gam_pos[ring]
    pos_kutta = np.stack([indptr[n] + np.searchsorted(kutta_cols, dof[e]) for e in kutta]).astype(np.intp)
    pos_kutta_gg = int(nnz - 1)

    return Discretisation(
        grid=grid, n=n, dof=dof, cut=ecut, xe=xe, ye=ye, b_c=b_c, stiff=stiff, nbr=nbr, t_xi=txi, t_eta=teta,
        outer=outer[:-1], kutta_elems=kutta, wall_elems=wall, b_wall=b_wall,
        scatter=scatter, row_scale=row_scale, indptr=indptr, indices=indices, pos_own=pos_own, pos_nbr=pos_nbr,
        pos_gam=pos_gam, pos_ring=pos_ring, pos_ring_gam=pos_ring_gam, pos_kutta=pos_kutta, pos_kutta_gg=pos_kutta_gg,
    )


# --------------------------------------------------------------------------------------------------------------
# Element-level state: velocity, density, Mach number, upwinding. Complex-step safe (switches use real parts).


@dataclass(frozen=True)
class ElementState:
    phi_e: np.ndarray  # (ne, 4)
    q: np.ndarray  # (ne, 2) velocity at the centroid
    q2: np.ndarray
    temp: np.ndarray  # T = rho^(gamma-1), clipped
    clipped: np.ndarray  # bool, T was clipped
    rho: np.ndarray
    mach2: np.ndarray  # local Mach^2
    up: np.ndarray  # upstream element
    up_k: np.ndarray  # which candidate (0..3)
    sel_own: np.ndarray  # Mhat taken from the element itself
    mhat2: np.ndarray
    nu: np.ndarray
    rho_t: np.ndarray  # upwinded density rho~


def upstream_candidate(disc: Discretisation, q: np.ndarray) -> np.ndarray:
    """Index 0..3 into disc.nbr of the upstream element, from the real part of the centroid velocity."""
    qr = np.real(q)
    cxi = np.einsum("ek,ek->e", qr, disc.t_xi)
    ceta = np.einsum("ek,ek->e", qr, disc.t_eta)
    along_xi = np.abs(cxi) >= np.abs(ceta)
    return np.where(along_xi, np.where(cxi > 0, 0, 1), np.where(ceta > 0, 2, 3))


def switch(mhat2, nu0, nu1):
    """nu(Mhat) of equation (4) as a function of Mhat^2, and d nu / d Mhat^2."""
    sub = np.real(mhat2) < 1.0
    m2s = np.where(sub, mhat2, 1.0)
    m2p = np.where(sub, 1.0, mhat2)
    nu = np.where(sub, nu0 * m2s ** (0.5 * nu1), nu0 + 1.0 - 1.0 / m2p)
    dnu = np.where(sub, nu0 * 0.5 * nu1 * m2s ** (0.5 * nu1 - 1.0), 1.0 / m2p**2)
    return nu, dnu


def element_state(disc: Discretisation, U: np.ndarray, flow: FlowCondition, up_k: np.ndarray | None = None):
    phi_e = disc.element_values(U)
    q = np.einsum("eka,ea->ek", disc.b_c, phi_e)
    q2 = q[:, 0] ** 2 + q[:, 1] ** 2
    t_raw = temperature_ratio(q2, flow.mach, flow.gamma)
    clipped = np.real(t_raw) < T_MIN
    temp = np.where(clipped, T_MIN, t_raw)
    rho = temp ** (1.0 / (flow.gamma - 1.0))
    mach2 = q2 * flow.mach**2 / temp
    if up_k is None:
        up_k = upstream_candidate(disc, q)
    up = disc.nbr[np.arange(disc.ne), up_k]
    sel_own = np.real(mach2) >= np.real(mach2[up])
    mhat2 = np.where(sel_own, mach2, mach2[up])
    nu, _ = switch(mhat2, flow.nu0, flow.nu1)
    rho_t = rho - nu * (rho - rho[up])
    return ElementState(phi_e, q, q2, temp, clipped, rho, mach2, up, up_k, sel_own, mhat2, nu, rho_t)


FAR_FIELD_CACHE = 8  # far-field operators kept per grid (one per free stream: Mach continuation, Mach tangent)


def outer_boundary(disc: Discretisation, flow: FlowCondition) -> FarField:
    """The far-field operators of this grid and free stream (:mod:`core.far_field`), kept in ``disc.cache`` for the
    last FAR_FIELD_CACHE free streams (every residual and Jacobian needs them)."""
    cache = disc.cache.setdefault("far_field", {})
    key = (float(flow.mach), float(flow.alpha))
    ff = cache.get(key)
    if ff is None:
        ff = far_field(disc.grid, flow.mach, flow.alpha)
        if len(cache) >= FAR_FIELD_CACHE:
            cache.pop(next(iter(cache)))
        cache[key] = ff
    return ff


def _ring_values(disc: Discretisation, ff: FarField, U: np.ndarray) -> np.ndarray:
    return U[ff.ids] + ff.sign * U[disc.n]


def residual(disc: Discretisation, U: np.ndarray, flow: FlowCondition, up_k=None, state=None) -> np.ndarray:
    """The discrete steady residual R(U) (see the module docstring). Accepts complex U (complex step)."""
    st = element_state(disc, U, flow, up_k) if state is None else state
    r_e = np.einsum("eab,eb->ea", disc.stiff, st.phi_e)
    R = disc.scatter @ (st.rho_t[:, None] * r_e).ravel()
    ff = outer_boundary(disc, flow)
    r_ff = edge_residual(ff, _ring_values(disc, ff, U), U[disc.n])
    R = R + np.bincount(ff.ids[ff.edges].ravel(), weights=r_ff.real.ravel(), minlength=disc.n + 1)
    if np.iscomplexobj(r_ff):
        R = R + 1j * np.bincount(ff.ids[ff.edges].ravel(), weights=r_ff.imag.ravel(), minlength=disc.n + 1)
    eu, el = disc.kutta_elems
    R[disc.n] = st.q2[eu] - st.q2[el]
    return R


def jacobian(disc: Discretisation, U: np.ndarray, flow: FlowCondition, state=None) -> sp.csr_matrix:
    """The exact Jacobian dR/dU for the upwind directions and switch branches of the current state."""
    st = element_state(disc, U, flow) if state is None else state
    gm1 = flow.gamma - 1.0
    up = st.up
    g = 2.0 * np.einsum("ek,eka->ea", st.q, disc.b_c)  # d q2 / d phi_e
    live = ~st.clipped
    drho = np.where(live, -flow.c / gm1 * st.rho / st.temp, 0.0)  # d rho / d q2
    dm2 = np.where(live, flow.mach**2 * (1.0 + flow.c) / st.temp**2, 0.0)  # d M^2 / d q2
    _, dnu = switch(st.mhat2, flow.nu0, flow.nu1)
    dnu_own = np.where(st.sel_own, dnu * dm2, 0.0)[:, None] * g
    dnu_up = np.where(st.sel_own, 0.0, dnu * dm2[up])[:, None] * g[up]
    jump = (st.rho - st.rho[up])[:, None]
    drt_own = (1.0 - st.nu)[:, None] * drho[:, None] * g - jump * dnu_own
    drt_up = st.nu[:, None] * drho[up][:, None] * g[up] - jump * dnu_up
    r_e = np.einsum("eab,eb->ea", disc.stiff, st.phi_e)
    j_own = st.rho_t[:, None, None] * disc.stiff + r_e[:, :, None] * drt_own[:, None, :]
    j_up = r_e[:, :, None] * drt_up[:, None, :]
    j_gam = np.einsum("eab,eb->ea", j_own, disc.cut) + np.einsum("eab,eb->ea", j_up, disc.cut[up])

    ne = disc.ne
    nnz = disc.nnz
    pos_up = disc.pos_nbr[np.arange(ne), st.up_k]
    ff = outer_boundary(disc, flow)
    e = ff.edges
    ring_gam = -ff.flux_h + np.einsum("kab,kb->ka", ff.mass0, (ff.sign - ff.h)[e])
    eu, el = disc.kutta_elems
    gu = 2.0 * st.q[eu] @ disc.b_c[eu]
    gl = 2.0 * st.q[el] @ disc.b_c[el]
    pos = np.concatenate(
        [disc.pos_own.ravel(), pos_up.ravel(), disc.pos_gam.ravel(), disc.pos_ring.ravel(), disc.pos_ring_gam.ravel(),
         disc.pos_kutta[0], disc.pos_kutta[1], [disc.pos_kutta_gg]]
    )
    val = np.concatenate(
        [j_own.ravel(), j_up.ravel(), j_gam.ravel(), ff.mass0.ravel(), ring_gam.ravel(), gu, -gl,
         [gu @ disc.cut[eu] - gl @ disc.cut[el]]]
    )
    if np.iscomplexobj(val):
        data = np.bincount(pos, val.real, nnz + 1) + 1j * np.bincount(pos, val.imag, nnz + 1)
    else:
        data = np.bincount(pos, val, nnz + 1)
    return sp.csr_matrix((data[:nnz], disc.indices, disc.indptr), shape=(disc.n + 1, disc.n + 1))


# --------------------------------------------------------------------------------------------------------------
# Newton's method with line search and continuation in Mach number.


@dataclass(frozen=True)
class NewtonStep:
    iteration: int
    mach: float
    residual: float  # scaled residual ||D R||_inf after the step
    step_length: float
    supersonic_elements: int
    grid: tuple[int, int] = (0, 0)  # (ni, nj) of the grid of this step (coarser grids first in a grid sequence)


def scaled_norm(disc: Discretisation, R: np.ndarray) -> float:
    """||D R||_inf, D = 1 / diag of the Laplacian on node rows: a residual in units of potential."""
    return float(np.max(np.abs(disc.row_scale * R)))


def initial_guess(disc: Discretisation, flow: FlowCondition) -> np.ndarray:
    """Free stream plus the incompressible vortex of the thin-airfoil circulation Gamma = pi alpha (c_l = 2 pi alpha)."""
    g = disc.grid
    gam = np.pi * flow.alpha
    phi = g.x * np.cos(flow.alpha) + g.y * np.sin(flow.alpha) - gam * vortex_angle(g.x, g.y, flow.alpha) / (2 * np.pi)
    U = np.empty(disc.n + 1)
    U[g.node_ids[:-1].ravel()] = phi[:-1].ravel()
    U[disc.n] = gam
    return U


def jacobian_ordering(disc: Discretisation) -> sparse_lu.Ordering:
    """The LU ordering of the Jacobians of a grid (computed once per grid, kept in ``disc.cache``): nested dissection
    of the Jacobian pattern with the upstream elements of a uniform stream along x. A Jacobian's own pattern differs
    from it only where the upwind direction differs (stagnation regions, shocks); any ordering is exact, this one
    keeps the work of the LU low (NACA 0012, converged Jacobians, 129x51, Mflop of the LU: M 0.8, alpha 0: 53, against
    51 with the ordering of the Jacobian's own pattern, 64 with that of the full candidate pattern and 76 with
    MMD_AT_PLUS_A; M 0.75, alpha 2: 58, own pattern 47, MMD_AT_PLUS_A 81)."""
    order = disc.cache.get("ordering")
    if order is None:
        up_k = upstream_candidate(disc, np.tile([1.0, 0.0], (disc.ne, 1)))
        keep = np.zeros(disc.nnz + 1, bool)
        for pos in (disc.pos_own, disc.pos_nbr[np.arange(disc.ne), up_k], disc.pos_gam, disc.pos_ring,
                    disc.pos_ring_gam, disc.pos_kutta, disc.pos_kutta_gg):
            keep[np.ravel(pos)] = True
        keep = keep[:-1]
        rows = np.repeat(np.arange(disc.n + 1), np.diff(disc.indptr))[keep]
        P = sp.csr_matrix((np.ones(rows.size), (rows, disc.indices[keep])), shape=(disc.n + 1, disc.n + 1))
        order = sparse_lu.ordering(P)
        disc.cache["ordering"] = order
    return order


def factorise(J: sp.csr_matrix, order: sparse_lu.Ordering | None = None) -> sparse_lu.Factor:
    """Sparse LU of a Jacobian (:func:`core.sparse_lu.factorise`), the structural zeros of the fixed pattern dropped
    first (the candidate upstream elements that are not upstream). ``order``: the ordering to use (the solver passes
    :func:`jacobian_ordering`); default the cached nested dissection of J's pattern with the zeros dropped."""
    J = J.tocsc(copy=True)
    J.eliminate_zeros()
    return sparse_lu.factorise(J, order)


def newton(disc, U, flow, tol, max_iter, history, callback=None, max_halvings=10, stall=12):
    """Damped Newton on R(U) = 0 from U: exact Jacobian, sparse LU, backtracking on ||D R||_2.

    Gives up (returns converged=False) after ``max_iter`` steps, when a line search cannot reduce the residual, or
    when the residual has not halved in ``stall`` steps. Returns (U, converged, last scaled residual).
    """
    R = residual(disc, U, flow)
    res = scaled_norm(disc, R)
    best = [res]
    st = element_state(disc, U, flow)
    for _ in range(max_iter):
        if res <= tol:
            return U, True, res
        try:
            dU = factorise(jacobian(disc, U, flow, state=st), jacobian_ordering(disc)).solve(-R)
        except RuntimeError:  # singular Jacobian
            return U, False, res
        norm0 = np.linalg.norm(disc.row_scale * R)
        lam = 1.0
        for _ in range(max_halvings):
            Ut = U + lam * dU
            Rt = residual(disc, Ut, flow)
            if np.all(np.isfinite(Rt)) and np.linalg.norm(disc.row_scale * Rt) < (1 - 1e-4 * lam) * norm0:
                break
            lam *= 0.5
        else:
            return U, False, res
        U, R = Ut, Rt
        res = scaled_norm(disc, R)
        best.append(min(best[-1], res))
        st = element_state(disc, U, flow)  # also the state of the next Jacobian
        n_sup = int(np.sum(np.real(st.mach2) > 1.0))
        step = NewtonStep(len(history) + 1, flow.mach, res, lam, n_sup, disc.grid.shape)
        history.append(step)
        if callback is not None:
            callback(step)
        if len(best) > stall and best[-1] > 0.5 * best[-1 - stall]:
            return U, res <= tol, res
    return U, res <= tol, res


def mach_tangent(disc: Discretisation, U: np.ndarray, flow: FlowCondition, h: float = 1e-6) -> np.ndarray:
    """dU/dM along the solution path, -J^{-1} dR/dM (central difference in M): the continuation predictor."""
    fp = FlowCondition(flow.mach + h, flow.alpha_deg, flow.nu0, flow.nu1)
    fm = FlowCondition(flow.mach - h, flow.alpha_deg, flow.nu0, flow.nu1)
    st = element_state(disc, U, flow)
    dR = (residual(disc, U, fp, up_k=st.up_k) - residual(disc, U, fm, up_k=st.up_k)) / (2 * h)
    return factorise(jacobian(disc, U, flow, state=st), jacobian_ordering(disc)).solve(-dR)


def _unphysical_mach(disc, U, flow) -> float | None:
    """The largest local Mach number of a converged state that is no solution of the model, else None: one that needs
    the vacuum guard of the density, or with local Mach numbers above MAX_LOCAL_MACH, far beyond the weak shocks an
    isentropic potential model can represent (reported as a failure, never as a result)."""
    st = element_state(disc, U, flow)
    m_max = float(np.sqrt(np.max(st.mach2)))
    return m_max if np.any(st.clipped) or m_max > MAX_LOCAL_MACH else None


# --------------------------------------------------------------------------------------------------------------
# Grid sequencing: solve on every other node first.

SEQUENCE_MIN_GRID = (33, 9)  # the coarsest grid of a sequence has at least this many nodes (around, outward)
SEQUENCE_TOL = 1e-5  # scaled residual to which the coarser grids of a sequence are solved (1e-6: one step more per
# coarser grid, the same steps on the finest; 1e-4: one step more on the finest; NACA 0012, M 0.8, alpha 0, 257x101)


@dataclass(frozen=True)
class CoarseLevel:
    """The next coarser grid of a grid sequence: every other node of the fine grid in i and in j (the outer circle
    always kept), so its nodes are fine-grid nodes. ``i``, ``j``: fine-grid indices of its grid lines."""

    disc: Discretisation
    i: np.ndarray
    j: np.ndarray


def coarse_level(disc: Discretisation) -> CoarseLevel | None:
    """The coarser grid of ``disc``'s grid for grid sequencing (kept in ``disc.cache``), or None when it would have
    fewer nodes than SEQUENCE_MIN_GRID or an odd number of intervals around (ni - 1 not a multiple of 4).

    The coarse grid is a subset of the fine grid's nodes rather than ``make_ogrid`` of the coarser size: make_ogrid's
    grids are not nested (the wall points are, but the wall normals and the radial stretching differ; 257x101 against
    129x51: nodes up to 1.5 radial spacings apart)."""
    if "coarse" in disc.cache:
        return disc.cache["coarse"]
    g = disc.grid
    ni, nj = g.shape
    level = None
    i = np.arange(0, ni, 2)
    j = np.unique(np.r_[np.arange(0, nj, 2), nj - 1])
    if (ni - 1) % 4 == 0 and i.size >= SEQUENCE_MIN_GRID[0] and j.size >= SEQUENCE_MIN_GRID[1]:
        cg = OGrid(x=g.x[np.ix_(i, j)], y=g.y[np.ix_(i, j)], t=g.t[i], radius=g.radius, airfoil=g.airfoil)
        level = CoarseLevel(discretise(cg), i, j)
    disc.cache["coarse"] = level
    return level


def prolong(level: CoarseLevel, U_coarse: np.ndarray, disc: Discretisation, flow: FlowCondition) -> np.ndarray:
    """The initial guess on the fine grid from a coarse-grid solution: the disturbance potential (Phi minus the free
    stream, on both sides of the cut, so that it is continuous in i) interpolated by a bicubic spline in the grid
    indices (i, j), the free stream added back, and the same circulation. (Bicubic against bilinear: one Newton step
    fewer on the fine grid, NACA 0012 at M 0.8, alpha 0, 129x51 and 257x101, and M 0.75, alpha 2, 129x51.)"""
    cg, g = level.disc.grid, disc.grid
    ca, sa = np.cos(flow.alpha), np.sin(flow.alpha)
    phi_c = level.disc.full_field(U_coarse) - (cg.x * ca + cg.y * sa)
    spline = RectBivariateSpline(level.i.astype(float), level.j.astype(float), phi_c, kx=3, ky=3)
    phi = spline(np.arange(g.ni, dtype=float), np.arange(g.nj, dtype=float)) + g.x * ca + g.y * sa
    U = np.empty(disc.n + 1)
    U[g.node_ids[:-1].ravel()] = phi[:-1].ravel()
    U[disc.n] = U_coarse[level.disc.n]
    return U


def _sequenced(disc, flow, tol, max_iter, continuation_start, history, callback):
    """Solve on the coarser grid (itself sequenced), interpolate, Newton on this grid. Returns (U, ok, res,
    converged): converged is the shape of the finest grid of the sequence that converged, or None."""
    level = coarse_level(disc)
    if level is None:
        return None, False, np.inf, None
    Uc, ok, res, converged = _solve(level.disc, flow, SEQUENCE_TOL, max_iter, continuation_start, history, callback)
    if not ok:
        return None, False, np.inf, converged
    converged = level.disc.grid.shape
    U, ok, res = newton(disc, prolong(level, Uc, disc, flow), flow, tol, max_iter, history, callback)
    ok = ok and _unphysical_mach(disc, U, flow) is None
    return U, ok, res, disc.grid.shape if ok else converged


def _solve(disc, flow, tol, max_iter, continuation_start, history, callback, sequencing=True):
    """Above continuation_start the grid sequence first (if there is a coarser grid), else or if it fails the cold
    start on this grid. Returns (U, ok, res, converged) with ok only for a physical state; converged as in
    _sequenced."""
    converged = None
    if sequencing and flow.mach > continuation_start:
        U, ok, res, converged = _sequenced(disc, flow, tol, max_iter, continuation_start, history, callback)
        if ok:
            return U, ok, res, converged
    U, ok, res = _cold_start(disc, flow, tol, max_iter, continuation_start, history, callback)
    ok = ok and _unphysical_mach(disc, U, flow) is None
    return U, ok, res, disc.grid.shape if ok else converged


def _cold_start(disc, flow, tol, max_iter, continuation_start, history, callback):
    """From the free stream: Newton's method straight away (at most DIRECT_STEPS steps above continuation_start)
    and, if that fails or lands on an unphysical state, continuation in Mach number. Returns (U, ok, res)."""
    mach, alpha_deg, nu0, nu1 = flow.mach, flow.alpha_deg, flow.nu0, flow.nu1
    if mach <= continuation_start:
        return newton(disc, initial_guess(disc, flow), flow, tol, max_iter, history, callback)
    # first Newton's method straight from the free stream (enough for most transonic cases, 2-3 times faster
    # than the Mach continuation); if it fails, or lands on an unphysical state, continue in Mach number
    U, ok, res = newton(disc, initial_guess(disc, flow), flow, tol, min(max_iter, DIRECT_STEPS), history, callback)
    ok = ok and _unphysical_mach(disc, U, flow) is None
    if ok:
        return U, ok, res
    U_done = initial_guess(disc, FlowCondition(continuation_start, alpha_deg, nu0, nu1))
    m_done, dm, m_next = None, 0.025, continuation_start
    U_start = U_done
    while True:
        last = m_next >= mach
        f = FlowCondition(min(m_next, mach), alpha_deg, nu0, nu1)
        n0 = len(history)
        Ut, ok, res = newton(disc, U_start, f, tol if last else 1e-6, max_iter, history, callback)
        if ok and last:
            return Ut, ok, res
        if ok:
            U_done, m_done = Ut, m_next
            tangent = mach_tangent(disc, U_done, f)
            if len(history) - n0 <= 5:
                dm = min(2 * dm, 0.025)
        else:
            if m_done is None or dm < 0.002:
                return Ut, ok, res
            dm *= 0.5
        m_next = min(mach, (m_done if m_done is not None else continuation_start) + dm)
        if m_done is not None:  # Euler predictor along the solution path
            U_done_pred = U_done + (m_next - m_done) * tangent
            Rp = residual(disc, U_done_pred, FlowCondition(m_next, alpha_deg, nu0, nu1))
            if np.all(np.isfinite(Rp)):
                U_start = U_done_pred
            else:
                U_start = U_done
        else:
            U_start = U_done


def solve_steady(
    grid: OGrid,
    mach: float,
    alpha_deg: float,
    tol: float = 1e-10,
    max_iter: int = 40,
    continuation_start: float = 0.6,
    disc: Discretisation | None = None,
    nu0: float = NU0,
    nu1: float = NU1,
    callback=None,
    initial: np.ndarray | None = None,
    sequencing: bool = True,
) -> "SteadyFlow":
    """Solve the steady problem from a cold start (or from ``initial``, a U vector of the same grid).

    Grid sequencing (``sequencing``, above ``continuation_start`` when the grid has a coarser level,
    :func:`coarse_level`): the problem is first solved on every other node in i and j (recursively, down to
    SEQUENCE_MIN_GRID; the coarser grids to SEQUENCE_TOL) and the solution interpolated (:func:`prolong`) as the
    initial guess on this grid, so that the Newton steps on the fine grid hardly depend on its size (a cold start
    needs more steps on finer grids in transonic flow, and did not converge on 513x201 at M 0.8). If a level fails,
    it is solved from a cold start instead. Below continuation_start the cold start takes the same few steps on
    every grid and is used directly.

    Cold start: damped Newton; above ``continuation_start`` Newton's method is tried first straight from the free
    stream (at most DIRECT_STEPS steps) and, if that fails, the Mach number is raised from that value in steps
    (each intermediate solve to 1e-6), a step that fails is halved and a step that converges fast is doubled
    (at most 0.025), with an Euler predictor (the Mach tangent of the solution path). ``max_iter`` caps the Newton
    steps of each stage (grid level, continuation step). The history holds every Newton step taken, on every grid
    (``NewtonStep.grid``). Raises ConvergenceError when it does not converge: never returns an unconverged flow.
    """
    flow = FlowCondition(mach, alpha_deg, nu0, nu1)
    t0 = time.perf_counter()
    disc = discretise(grid) if disc is None else disc
    history: list[NewtonStep] = []
    converged = None
    if initial is not None:
        U, ok, res = newton(disc, np.array(initial, float), flow, tol, max_iter, history, callback)
    else:
        U, ok, res, converged = _solve(disc, flow, tol, max_iter, continuation_start, history, callback, sequencing)
        if not ok:  # a converged state here is an unphysical one: reported as such below
            ok = scaled_norm(disc, residual(disc, U, flow)) <= tol
    seconds = time.perf_counter() - t0
    m_max = _unphysical_mach(disc, U, flow) if ok else None
    if m_max is not None:
        raise ConvergenceError(
            f"the steady solution for M = {mach}, alpha = {alpha_deg} deg is unphysical (local Mach number "
            f"{m_max:.2f}, above {MAX_LOCAL_MACH} where the isentropic full-potential model is invalid); try a "
            "finer grid, a lower Mach number or a smaller angle of attack",
            res,
            [h.residual for h in history],
        )
    if not ok:
        raise ConvergenceError(non_convergence_message(mach, alpha_deg, res, len(history), grid.shape, converged),
                               res, [h.residual for h in history], converged)
    return SteadyFlow.from_solution(disc, flow, U, history, seconds)


def non_convergence_message(mach, alpha_deg, res, steps, shape, converged) -> str:
    """What to say when Newton's method fails on a grid of ``shape``: if a coarser grid of the sequence converged
    (``converged``, its shape), that a grid of that size has a solution; in any case the flow conditions and the cap
    on Newton steps per stage."""
    coarser = (f"the {converged[0]}x{converged[1]} grid of the grid sequence (every other node) did converge, so a "
               f"grid of that size may be used; else " if converged is not None and tuple(converged) != tuple(shape)
               else "")
    return (f"Newton's method did not converge for M = {mach}, alpha = {alpha_deg} deg on {shape[0]}x{shape[1]} "
            f"(scaled residual {res:.3e} after {steps} steps); {coarser}try a lower Mach number, a smaller angle of "
            "attack or a larger max_iter")


@dataclass(frozen=True)
class SteadyFlow:
    """A converged steady flow and the quantities computed from it.

    Fields on the grid: ``phi`` (ni, nj) with both sides of the cut; per element ``rho``, ``mach_local``;
    ``node_mach`` (ni, nj) the area-weighted average of the adjacent elements (for plotting). On the wall, per wall
    face in i order: ``x_surface``, ``y_surface`` (face midpoints), ``cp``, ``mach_surface``. Loads: ``cl`` from the
    surface pressure, ``cl_circulation = 2 Gamma``, ``cd`` (pressure drag; wave drag in transonic flow),
    ``cm(x_ref)`` about any point on the chord line (``cm_quarter`` about x = 0.25).
    """

    disc: Discretisation = field(repr=False)
    flow: FlowCondition
    U: np.ndarray = field(repr=False)
    history: tuple = field(repr=False)
    seconds: float
    surface: "loads.SurfaceLoads" = field(repr=False)

    @classmethod
    def from_solution(cls, disc, flow, U, history, seconds):
        surf = loads.surface_loads(disc.grid, disc.b_wall, disc.element_values(U)[disc.wall_elems], flow)
        return cls(disc, flow, U, tuple(history), seconds, surf)

    @property
    def grid(self) -> OGrid:
        return self.disc.grid

    @property
    def mach(self) -> float:
        return self.flow.mach

    @property
    def alpha_deg(self) -> float:
        return self.flow.alpha_deg

    @property
    def circulation(self) -> float:
        return float(self.U[self.disc.n])

    @property
    def phi(self) -> np.ndarray:
        return self.disc.full_field(self.U)

    @property
    def state(self) -> ElementState:
        return element_state(self.disc, self.U, self.flow)

    @property
    def rho(self) -> np.ndarray:
        return self.state.rho

    @property
    def mach_local(self) -> np.ndarray:
        return np.sqrt(self.state.mach2)

    @property
    def node_mach(self) -> np.ndarray:
        return loads.element_to_nodes(self.grid, self.mach_local)

    @property
    def node_rho(self) -> np.ndarray:
        return loads.element_to_nodes(self.grid, self.rho)

    @property
    def cp(self) -> np.ndarray:
        return self.surface.cp

    @property
    def x_surface(self) -> np.ndarray:
        return self.surface.x

    @property
    def cl(self) -> float:
        return self.surface.cl

    @property
    def cd(self) -> float:
        return self.surface.cd

    @property
    def cl_circulation(self) -> float:
        return 2.0 * self.circulation

    def cm(self, x_ref: float = 0.25) -> float:
        return self.surface.cm(x_ref)

    @property
    def max_mach(self) -> float:
        return float(np.max(self.mach_local))

    @property
    def shocks(self) -> list[dict]:
        return self.surface.shocks()

    @property
    def iterations(self) -> int:
        return len(self.history)

    @property
    def residual(self) -> float:
        return self.history[-1].residual if self.history else scaled_norm(self.disc, residual(self.disc, self.U, self.flow))

    @property
    def converged(self) -> bool:
        return True  # solve_steady raises otherwise

    @property
    def n_unknowns(self) -> int:
        return self.disc.n_unknowns

    def summary(self) -> dict:
        return {
            "mach": self.mach,
            "alpha": self.alpha_deg,
            "cl": self.cl,
            "cl_circulation": self.cl_circulation,
            "cd": self.cd,
            "cm": self.cm(0.25),
            "circulation": self.circulation,
            "converged": self.converged,
            "iterations": self.iterations,
            "residual": self.residual,
            "max_mach": self.max_mach,
            "shocks": self.shocks,
            "n_unknowns": self.n_unknowns,
            "grid": list(self.grid.shape),
            "radius": self.grid.radius,
            "seconds": self.seconds,
        }
