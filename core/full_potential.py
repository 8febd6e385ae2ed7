"""The discrete steady full potential on the O-grid: the residual and its exact Jacobian, per element (complex-step
safe: the switches compare real parts), for the Newton solver of :mod:`core.steady`.

Equations (1)-(5) of the paper (docs/equations.md), steady form. Normalisation: chords, free-stream speed,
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

The entropy shock model (``FlowCondition.shock_model``, :mod:`core.entropy`): the density is multiplied by the
total-pressure ratio P of each element, a function of U through its transport equations, and the Kutta row is
equal pressure P T^(gamma/(gamma-1)) written in the units of q^2, ``(ln T_l - ln T_u - (ln P_u - ln P_l)/k) / c``
(k = gamma/(gamma-1), c = (gamma-1)/2 M^2: the isentropic row to first order, and the same root when P = 1).
Newton's matrix is then the Jacobian at fixed P bordered by the transport equations (:func:`newton_matrix`). The
vorticity model (:mod:`core.entropy`) has the same unknowns and transport, the density P^((gamma-1)/gamma) rho_s f of
:func:`model_density` in place of P rho_s (its derivatives by complex steps of that element function), and the
isentropic (equal-speed) Kutta row.

The sparsity pattern (own element plus every candidate upstream element) is built once per grid; a Jacobian is a
scatter of element blocks into it.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from . import elements
from .conventions import MIN_MACH, SHOCK_MODELS
from .entropy import (
    F2_MIN,
    Transport,
    check_shock_model,
    inflow,
    kutta_row,
    neighbour_distances,
    vorticity_density,
    solve_transport,
    transport,
    upstream_pair,
)
from .far_field import FarField, edge_residual, far_field
from .gas import GAMMA, NU0, NU1, T_MIN, local_mach2, temperature_ratio
from .grid import OGrid

__all__ = ["MAX_ALPHA", "check_condition", "FlowCondition", "Discretisation", "discretise", "ElementState",
           "upstream_candidate", "switch", "clipped_temperature", "element_state", "model_density", "outer_boundary",
           "residual", "jacobian", "entropy_blocks", "newton_matrix"]

MAX_ALPHA = 15.0  # degrees: beyond this a potential-flow model of an airfoil is not meaningful


def check_condition(mach, alpha_deg=0.0) -> None:
    """ValueError unless 0 < mach < 1 and |alpha_deg| <= MAX_ALPHA (finite numbers): the checks of every solve, to be
    made before any work. Mach numbers may be an array (each is checked)."""
    for m in np.atleast_1d(np.asarray(mach, float)):
        if not np.isfinite(m):
            raise ValueError(f"mach must be a finite number, got {m}")
        if not 0.0 < m < 1.0:
            raise ValueError(f"free-stream Mach number must be between 0 and 1 (exclusive), got {m}")
        if m < MIN_MACH:
            raise ValueError(f"free-stream Mach number {m:g} is below {MIN_MACH:g}, where the flow is already "
                             f"incompressible (a^2 = 1/M^2 swamps the residual below it): use M = {MIN_MACH:g} for the "
                             "incompressible flow")
    if not np.isfinite(alpha_deg):
        raise ValueError(f"alpha_deg must be a finite number, got {alpha_deg}")
    if abs(alpha_deg) > MAX_ALPHA:
        raise ValueError(f"angle of attack must be within +-15 degrees for a potential-flow model, got {alpha_deg}")


@dataclass(frozen=True)
class FlowCondition:
    """Free-stream Mach number, angle of attack (degrees), the upwinding constants of equation (4) and the shock
    model: "isentropic" (the paper's), "entropy" (the total-pressure loss of the shocks, :mod:`core.entropy`) or
    "vorticity" (that loss with the isentropic pressure of the potential, :mod:`core.entropy`)."""

    mach: float
    alpha_deg: float
    nu0: float = NU0
    nu1: float = NU1
    gamma: float = GAMMA
    shock_model: str = SHOCK_MODELS[0]
    f2_floor: float = F2_MIN  # the vorticity model's least f^2 (larger only in a stage of core.steady's Newton method)

    def __post_init__(self):
        check_shock_model(self.shock_model)
        for name in ("nu0", "nu1"):
            v = getattr(self, name)
            if not np.isfinite(v):
                raise ValueError(f"{name} must be a finite number, got {v}")
        check_condition(self.mach, self.alpha_deg)

    @property
    def alpha(self) -> float:
        """Angle of attack in radians."""
        return np.radians(self.alpha_deg)

    @property
    def c(self) -> float:
        """(gamma - 1)/2 M^2."""
        return 0.5 * (self.gamma - 1.0) * self.mach**2

    @property
    def entropy(self) -> bool:
        """Whether the shocks' total-pressure loss is modelled (shock_model "entropy" or "vorticity": P is carried)."""
        return self.shock_model in ("entropy", "vorticity")

    @property
    def vorticity(self) -> bool:
        """Whether the streams behind the shocks keep the isentropic pressure of |grad Phi| at the speed f |grad Phi|
        (shock_model "vorticity", :func:`core.entropy.vorticity_density`)."""
        return self.shock_model == "vorticity"

    @property
    def pressure_kutta(self) -> bool:
        """Whether the Kutta row is equal pressure P T^(gamma/(gamma-1)) (shock_model "entropy"); else equal speed."""
        return self.shock_model == "entropy"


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
    h_nbr: np.ndarray  # (ne, 4) centroid distances to the candidate upstream elements (core.entropy's weights)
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
        """Size n + 1 of U (Phi at the distinct nodes, then Gamma)."""
        return self.n + 1

    ne = property(lambda self: self.dof.shape[0], doc="Number of elements.")
    nnz = property(lambda self: self.indices.size, doc="Number of stored entries of the Jacobian pattern.")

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
    txi, teta = elements.centroid_directions(xe, ye)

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
    h_nbr = neighbour_distances(xe.mean(axis=1), ye.mean(axis=1), nbr)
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
        h_nbr=h_nbr, outer=outer[:-1], kutta_elems=kutta, wall_elems=wall, b_wall=b_wall,
        scatter=scatter, row_scale=row_scale, indptr=indptr, indices=indices, pos_own=pos_own, pos_nbr=pos_nbr,
        pos_gam=pos_gam, pos_ring=pos_ring, pos_ring_gam=pos_ring_gam, pos_kutta=pos_kutta, pos_kutta_gg=pos_kutta_gg,
    )


# --------------------------------------------------------------------------------------------------------------
# Element-level state: velocity, density, Mach number, upwinding. Complex-step safe (switches use real parts).


@dataclass(frozen=True)
class ElementState:
    """Per element at the centroid: velocity, temperature, density, local Mach^2 and the upwinding (3)-(5)."""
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
    ptot: np.ndarray | float = 1.0  # total-pressure ratio P = p0 / p0_inf (entropy model; else 1)
    transport: Transport | None = None  # its transport equations (entropy model)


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


def clipped_temperature(q2, flow: FlowCondition):
    """(T, clipped): the temperature ratio of |grad Phi|^2, at least T_MIN (a vacuum guard for Newton's iterates),
    and where it was clipped. Complex-step safe."""
    t_raw = temperature_ratio(q2, flow.mach, flow.gamma)
    clipped = np.real(t_raw) < T_MIN
    return np.where(clipped, T_MIN, t_raw), clipped


def element_state(disc: Discretisation, U: np.ndarray, flow: FlowCondition, up_k: np.ndarray | None = None):
    """The ElementState of U (upstream candidates up_k, else chosen from the velocity); complex-step safe."""
    phi_e = disc.element_values(U)
    q = np.einsum("eka,ea->ek", disc.b_c, phi_e)
    q2 = q[:, 0] ** 2 + q[:, 1] ** 2
    temp, clipped = clipped_temperature(q2, flow)
    rho = temp ** (1.0 / (flow.gamma - 1.0))
    mach2 = q2 * flow.mach**2 / temp
    if up_k is None:
        up_k = upstream_candidate(disc, q)
    up = disc.nbr[np.arange(disc.ne), up_k]
    ptot, tr = 1.0, None
    if flow.entropy:
        tr = transport(q, mach2, disc.t_xi, disc.t_eta, disc.nbr, disc.h_nbr, flow.gamma, flow.vorticity)
        ptot = solve_transport(tr)
        rho = model_density(q2, temp, ptot, flow)
    sel_own = np.real(mach2) >= np.real(mach2[up])
    mhat2 = np.where(sel_own, mach2, mach2[up])
    nu, _ = switch(mhat2, flow.nu0, flow.nu1)
    rho_t = rho - nu * (rho - rho[up])
    return ElementState(phi_e, q, q2, temp, clipped, rho, mach2, up, up_k, sel_own, mhat2, nu, rho_t, ptot, tr)


_H = 1e-30  # complex step of the element functions


def model_density(q2, temp, ptot, flow: FlowCondition):
    """The density of the flux rho~ grad Phi before upwinding, per element, from |grad Phi|^2, the temperature ratio
    (clipped; None: computed from q2 with the clip) and the total-pressure ratio: P rho_s (entropy model) or
    P^((gamma-1)/gamma) rho_s f (vorticity model, :func:`core.entropy.vorticity_density`), rho_s = T^(1/(gamma-1)).
    Complex-step safe."""
    if temp is None:
        temp, _ = clipped_temperature(q2, flow)
    rho_s = temp ** (1.0 / (flow.gamma - 1.0))
    if flow.vorticity:
        return vorticity_density(rho_s, q2, temp, ptot, flow.gamma, flow.c, flow.f2_floor)
    return rho_s * ptot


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
    if flow.pressure_kutta:  # equal pressure P T^k, in the units of q^2 (the isentropic row at P = 1)
        R[disc.n] = kutta_row(st.temp[eu], st.temp[el], st.ptot[eu], st.ptot[el], flow.gamma, flow.c)
    else:
        R[disc.n] = st.q2[eu] - st.q2[el]
    return R


def jacobian(disc: Discretisation, U: np.ndarray, flow: FlowCondition, state=None) -> sp.csr_matrix:
    """The exact Jacobian dR/dU for the upwind directions and switch branches of the current state."""
    st = element_state(disc, U, flow) if state is None else state
    gm1 = flow.gamma - 1.0
    up = st.up
    g = 2.0 * np.einsum("ek,eka->ea", st.q, disc.b_c)  # d q2 / d phi_e
    live = ~st.clipped
    if flow.vorticity:  # d (rho f) / d q2 at fixed P, by the complex step of the element function
        drho = np.imag(model_density(st.q2 + 1j * _H, None, st.ptot, flow)) / _H
    else:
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
    if flow.pressure_kutta:  # d/dPhi of (ln T_l - ln T_u) / c: dT/dq^2 = -c
        gu, gl = gu / st.temp[eu], gl / st.temp[el]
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


def entropy_blocks(disc: Discretisation, st: ElementState, flow: FlowCondition):
    """The entropy model's border of the Newton matrix, for the state ``st``: (R_P, T_U, T_P) with R_P = dR/dP
    ((n+1) x ne: the density's and the Kutta row's dependence on the total-pressure ratio), T_U and T_P = I - L the
    derivatives of the transport equations ``t = P - (1 - LEAK) (wx fx P_ux + wy fy P_uy) - LEAK`` (:mod:`core.entropy`)
    with respect to U and P. Entries are stored for every element (zeros included), so the pattern changes only with
    the upwind directions."""
    tr = st.transport
    ne, n1 = disc.ne, disc.n + 1
    gm1 = flow.gamma - 1.0
    up = st.up
    if flow.vorticity:  # d (rho f) / d P at fixed q, by the complex step of the element function
        drho_dp = np.imag(model_density(st.q2, st.temp, st.ptot + 1j * _H, flow)) / _H
    else:
        drho_dp = st.rho / st.ptot  # the isentropic density
    r_e = np.einsum("eab,eb->ea", disc.stiff, st.phi_e)
    e = np.arange(ne)
    rows = np.concatenate([disc.dof.ravel(), disc.dof.ravel()])
    cols = np.concatenate([np.repeat(e, 4), np.repeat(up, 4)])
    vals = np.concatenate([(r_e * ((1.0 - st.nu) * drho_dp)[:, None]).ravel(),
                           (r_e * (st.nu * drho_dp[up])[:, None]).ravel()])
    eu, el = disc.kutta_elems
    k = flow.gamma / gm1
    rows = np.concatenate([rows, [disc.n, disc.n]])
    cols = np.concatenate([cols, [eu, el]])
    kutta_p = [-1.0 / (k * flow.c * st.ptot[eu]), 1.0 / (k * flow.c * st.ptot[el])]
    vals = np.concatenate([vals, kutta_p if flow.pressure_kutta else [0.0, 0.0]])
    R_P = sp.csr_matrix((vals, (rows, cols)), shape=(n1, ne))
    # transport rows t_e = P_e - (1 - LEAK) (wx fx Pt_ux + wy fy Pt_uy) - LEAK: their dependence on the potential of
    # the element and of its two upstream elements, by the complex step of each of the 12 local values
    slots = np.stack([e, tr.ux, tr.uy], axis=1)  # (ne, 3)
    base = st.phi_e[slots]  # (ne, 3, 4)
    Pt = tr.upstream(st.ptot)
    h = 1e-30
    d = np.empty((ne, 3, 4))
    for s_ in range(3):
        for a in range(4):
            ph = base.astype(complex)
            ph[:, s_, a] += 1j * h
            d[:, s_, a] = np.imag(_transport_local(disc, flow, ph, tr, Pt)) / h
    rows = np.repeat(e, 13)
    cols = np.concatenate([disc.dof[slots].reshape(ne, 12), np.full((ne, 1), disc.n)], axis=1).ravel()
    vals = np.concatenate([d.reshape(ne, 12), np.einsum("esa,esa->e", d, disc.cut[slots])[:, None]], axis=1).ravel()
    T_U = sp.csr_matrix((vals, (rows, cols)), shape=(ne, n1))
    T_P = tr.matrix()[0]
    return R_P, T_U, T_P


def _transport_local(disc: Discretisation, flow: FlowCondition, phi3: np.ndarray, tr: Transport, Pt):
    """-(1 - LEAK) (wx fx Pt_x + wy fy Pt_y) of every element from the potential of the element and of its two upstream
    elements ``phi3`` (ne, 3, 4), the upstream selection of ``tr`` kept and the upstream total pressures ``Pt``
    (Px, Py) fixed: the part of the transport equations that depends on the potential."""
    idx = np.stack([np.arange(disc.ne), tr.ux, tr.uy], axis=1)
    q = np.einsum("eska,esa->esk", disc.b_c[idx], phi3)
    q2 = q[..., 0] ** 2 + q[..., 1] ** 2
    m2 = local_mach2(q2, flow.mach, flow.gamma)
    _, _, wx, wy = upstream_pair(q[:, 0], disc.t_xi, disc.t_eta, disc.nbr, disc.h_nbr)
    return -inflow(m2[:, 0], m2[:, 1], m2[:, 2], wx, wy, tr.missing, *Pt, flow.gamma, tr.per_edge)


def newton_matrix(disc: Discretisation, U: np.ndarray, flow: FlowCondition, state=None) -> sp.csr_matrix:
    """The matrix of Newton's method: the Jacobian (isentropic model) or, for the entropy model, the Jacobian at
    fixed P bordered by the transport equations, [[dR/dU, dR/dP], [dt/dU, dt/dP]], whose first n + 1 unknowns of a
    solve are the Newton step of R(U, P(U)) = 0 (the total derivative, P eliminated exactly)."""
    st = element_state(disc, U, flow) if state is None else state
    J = jacobian(disc, U, flow, state=st)
    if not flow.entropy:
        return J
    R_P, T_U, T_P = entropy_blocks(disc, st, flow)
    return sp.bmat([[J, R_P], [T_U, T_P]], format="csr")
