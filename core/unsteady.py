"""Time-linearised unsteady full potential on the moving (strained) grid, in the frequency domain: equation (7),

    (A0 + j w A1 + w^2 A2) v = b0 + j w b1 + w^2 b2,        w = omega_bar = omega c / V,

for plunge (h positive down, per unit h/c) and pitch (nose-up, per radian, about ``axis`` chords from the leading
edge), time factor exp(+j w t), lengths in chords, speeds in free-stream speed (docs/equations.md).

The discrete unsteady system (the ALE weak form of (1)-(2) on a grid X(t) that moves with the airfoil near it and is
fixed in the far field, :func:`core.grid.blending`) is written as  R = K(V, dV/dt, X, dX/dt) - d/dt M(V, dV/dt, X, dX/dt)
with, per node a (elements as in :mod:`core.steady`: bilinear quadrilaterals, density per element at its centroid,
upwinded as in (3)-(5) with the upwind directions of the mean flow),

    K_a = sum_e rho~_e int_e (grad Phi - x_g) . grad N_a dOmega  + far-field boundary integral (:mod:`core.far_field`)
    M_a = sum_e rho_e int_e N_a dOmega,
    rho = T^(1/(gamma-1)),  T = 1 + (gamma-1)/2 M^2 (1 - |grad Phi|^2 - 2 Phi_t),  Phi_t = dPhi/dt|_node - x_g . grad Phi

(x_g the grid velocity; the wall needs no boundary term: the relative normal flux vanishes on the moving wall). The
local Mach number of the switch uses the velocity relative to the grid. Linearising about the steady flow
(V = Vbar + v e^{j w t}, X = Xbar + dX e^{j w t}) and collecting powers of j w:

    A0 = K_V (the steady Jacobian),  A1 = K_Vdot - M_V,  A2 = M_Vdot (= -int rho/a^2 N_a N_b, lumped at centroids),
    b0 = -K_X dX,  b1 = -(K_Xdot - M_X) dX,  b2 = -M_Xdot dX.

Unknowns ``v = [phi at the n distinct nodes ; g_0 .. g_{nj-1}]``: the wake jump is an unknown at every cut node
(g_k at radial index j = k; g_0 at the trailing edge). Rows: the n node rows, the Kutta row (n) and the wake rows
(n + k, k >= 1). The Kutta row is equal pressure in the two trailing-edge wall elements by the unsteady Bernoulli
equation, ``(|grad Phi|^2 + 2 Phi_t)_upper - (...)_lower = 0`` (at steady state: the steady Kutta row). The wake rows
convect the jump with the mean flow, ``dg/dt + Ubar dg/ds = 0``, by the box scheme
``(g_k - g_{k-1}) + j w tau_k (g_k + g_{k-1}) / 2 = 0`` with ``tau_k = ds_k / Ubar_k`` (no amplitude error, phase error
O((w tau_k)^3); the exact solution is g(s) = g_0 exp(-j w int ds / Ubar)). At w = 0 every g_k equals g_0 and the system
reduces to the steady Jacobian with its single circulation column.

Far field (``far_field``, one of core.conventions.FAR_FIELDS; "layer" is the default). "local": the far field of
:mod:`core.far_field` closes the weak form on the outer circle, as in the steady problem (a compressible vortex plus the
wake's doublet sheet, a Robin condition on the rest and a one-way term); its reflections made the flutter point depend
on the outer radius (Isogai A on NACA 0002 at M 0.7: speed index 1.442 at R = 10, 1.637 at R = 40). "layer": the
perfectly matched layer of :mod:`core.absorbing_layer` beyond the outer circle, in which the disturbance and the wake
are damped, closed by that far field at its end; the layer adds nodes and auxiliary unknowns after the wake jumps
(``v = [phi ; g ; layer nodes ; auxiliary]``), its operators act on the perturbation (K adds
``P0 (V - Vbar) + P1 Vdot``, M adds ``-P2 Vdot``), and at w = 0 it is a real stretching of the grid (A0 is the steady
Jacobian on every row but the outer circle's). The direct solves (:meth:`LinearOperators.factor`) and the pencil's
factors eliminate its auxiliary unknowns before the LU; with it the flutter point is the same at R = 10 and 40 within
0.42 % (speed index 1.629 / 1.630 in that case).

Entropy shock model (``steady.flow.shock_model == "entropy"`` with a shock in the mean flow, :mod:`core.entropy`): the
total-pressure ratio P of every element is an unknown, after all the others (``v = [... ; P]``, :attr:`UnsteadySystem.p_index`).
Density and pressure carry it (rho P in K and M, p = P T^(gamma/(gamma-1)) in the Kutta row, equal pressure, and in
the loads), and its rows are the transport equations of the steady model, quasi-steady: P - (1 - LEAK) (wx fx Px
+ wy fy Py) - LEAK = 0 (core.entropy.factors: mixed, or per edge for the vorticity model) with the unsteady relative
Mach numbers and velocities (the upstream elements of the mean flow, the grid directions and centroid distances of
the moving grid, so that P moves with the airfoil: the pitch response at omega = 0 is then the steady lift slope to
0.02 %, 0.45 % when they were the mean grid's), so
that the entropy behind a moving shock follows it in phase (no convection lag: its error is of the order of omega_bar
times the convection time from the shock to the trailing edge). These rows have no A1 or A2 part. Without a shock
in the mean flow P = 1 and the operators are the isentropic ones. The vorticity model (``"vorticity"``) has the
same unknowns and rows, with the density P^((gamma-1)/gamma) rho f of core.entropy.vorticity_density (the unsteady
temperature ratio, f quasi-steady like P) in K and M, the isentropic (equal-speed) Kutta row and the isentropic
pressure in the loads.

The element matrices are exact derivatives of the element functions, taken by the complex step per local degree of
freedom (vectorised over elements; no truncation error), so every term of the strained-grid ALE form, the upwinding
and the switch is included without hand-derived formulas; the directional derivatives along the grid motion (the b
vectors) are complex steps of the global functions. tests/test_unsteady.py checks the assembled matrices against
complex-step derivatives of the global residual.

Loads (26): c_l (normal to the free stream, positive up) and c_m (nose-up about the pitch axis, which moves with the
airfoil) from the linearised surface pressure, Cp from the unsteady Bernoulli equation at the wall-face midpoints,
including the rotation and displacement of the faces: ``y = T0 v + j w T1 v + d0 + j w d1``.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from . import elements
from .absorbing_layer import DEFAULT_LAYER, LayerSpec
from .conventions import FAR_FIELDS, MOTIONS
from .eigenmodes import QuadraticPencil
from .far_field import edge_triplets
from .grid import blending
from .steady import SteadyFlow
from .unsteady_residual import _H, WAKE_GROWTH, Motion, UnsteadySystem, make_system, rigid_displacement

__all__ = [
    "MOTIONS", "Motion", "UnsteadySystem", "LinearOperators", "FrequencyResponse", "linearise",
    "frequency_response", "unsteady_solution", "rigid_displacement",
]

@dataclass(frozen=True)
class LinearOperators:
    """The full-order model of one linearised case, equation (7): A0, A1, A2 (real CSR, N x N), per motion the
    right-hand sides (b0, b1, b2), and the load operators ``y = T0 v + j w T1 v + d0 + j w d1`` (y = [c_l, c_m],
    c_m about the pitch axis ``axis``).

    What the reductors need is handed out in one form (inputs in the order MOTIONS, outputs in the order OUTPUTS of
    core.conventions): :attr:`pencil` Q(lam) = A0 + lam A1 - lam^2 A2 (lam = j w), :attr:`inputs` b (3, N, 2),
    :attr:`output_operators` (T0, T1) and :attr:`feedthrough` D (3, 2, 2)."""

    system: UnsteadySystem = field(repr=False)
    axis: float
    A0: sp.csr_matrix = field(repr=False)
    A1: sp.csr_matrix = field(repr=False)
    A2: sp.csr_matrix = field(repr=False)
    b: dict = field(repr=False)  # motion -> (3, N)
    T0: np.ndarray = field(repr=False)  # (2, N)
    T1: np.ndarray = field(repr=False)
    d: dict = field(repr=False)  # motion -> (2, 2): rows d0, d1
    grid_motion: dict = field(repr=False)  # motion -> (dx, dy) grid arrays per unit motion
    seconds: float

    @property
    def size(self) -> int:
        """Order N of the full-order model (7)."""
        return self.A0.shape[0]

    @property
    def far_field(self) -> str:
        """The far field of these operators (one of core.conventions.FAR_FIELDS)."""
        return "local" if self.system.layer is None else "layer"

    @property
    def steady(self) -> SteadyFlow:
        """The steady flow this case is linearised about."""
        return self.system.steady

    @cached_property
    def pencil(self) -> QuadraticPencil:
        """The quadratic pencil Q(lam) = A0 + lam A1 - lam^2 A2 of (7), lam = j omega_bar (built once)."""
        lay = self.system.layer
        return QuadraticPencil(self.A0, self.A1, self.A2, None if lay is None else lay.aux0)

    @cached_property
    def inputs(self) -> np.ndarray:
        """Right-hand sides b (3, N, 2): the coefficients of 1, j w and w^2 of (7), per motion in the order MOTIONS."""
        return np.stack([self.b[m] for m in MOTIONS], -1)

    @property
    def output_operators(self) -> tuple[np.ndarray, np.ndarray]:
        """(T0, T1), each (2, N): the loads [c_l, c_m] are T0 v + j w T1 v plus the feedthrough."""
        return self.T0, self.T1

    @cached_property
    def feedthrough(self) -> np.ndarray:
        """D (3, 2, 2): the loads' direct dependence on the motion, D0 + j w D1 + w^2 D2 (D2 = 0), [output, motion]."""
        D = np.zeros((3, 2, 2))
        for k, m in enumerate(MOTIONS):
            D[0, :, k], D[1, :, k] = self.d[m]
        return D

    def matrix(self, omega: float) -> sp.csc_matrix:
        """A0 + j omega A1 + omega^2 A2 = Q(j omega) at the reduced frequency omega, complex CSC."""
        return (self.A0 + (1j * omega) * self.A1 + omega**2 * self.A2).tocsc()

    def factor(self, omega: float):
        """The sparse LU of (7) at ``omega``, as the pencil's (:meth:`core.eigenmodes.QuadraticPencil.lu`: the
        absorbing layer's auxiliary unknowns eliminated first, else the cached ordering of the union pattern)."""
        return self.pencil.lu(self.matrix(omega))

    def rhs(self, motion: str, omega: float) -> np.ndarray:
        """Right-hand side b0 + j omega b1 + omega^2 b2 of (7) for a unit motion at the reduced frequency omega."""
        b0, b1, b2 = self.b[motion]
        return b0 + 1j * omega * b1 + omega**2 * b2

    def loads(self, motion: str, omega: float, v: np.ndarray) -> np.ndarray:
        """[c_l, c_m] per unit motion for the solution v at reduced frequency omega."""
        d0, d1 = self.d[motion]
        return self.T0 @ v + 1j * omega * (self.T1 @ v) + d0 + 1j * omega * d1


def _element_matrices(fun, inputs, slot, other=None, perturb_up=False):
    """Element matrices d fun / d (one input)[:, a], a = 0..3, by the complex step: (ne, 4 rows, 4 cols).

    ``fun(inputs)`` or, for the upwinded K, ``fun(own, up)``: ``inputs`` is the tuple whose ``slot`` is perturbed
    (the element's own values, or with ``perturb_up`` its upstream element's), ``other`` the tuple held fixed."""
    fixed = None if other is None else tuple(np.asarray(x, complex) for x in other)
    cols = []
    for a in range(4):
        args = [np.asarray(x, complex) for x in inputs]
        args[slot] = args[slot].copy()
        args[slot][:, a] += 1j * _H
        args = tuple(args)
        if fixed is None:
            val = fun(args)
        else:
            val = fun(fixed, args) if perturb_up else fun(args, fixed)
        cols.append(val.imag / _H)
    return np.stack(cols, axis=2)


def _assemble(sys: UnsteadySystem, blocks, elem_rows, elem_cols_elem):
    """COO triplets of element blocks (ne, 4, 4) with rows dof[elem_rows] and columns of the elements
    ``elem_cols_elem`` (their own values, the cut jump included)."""
    d = sys.disc
    r = np.broadcast_to(d.dof[:, :, None], blocks.shape)
    cdof = np.broadcast_to(d.dof[elem_cols_elem][:, None, :], blocks.shape)
    ccut = np.broadcast_to(d.cut[elem_cols_elem][:, None, :], blocks.shape)
    cj = np.broadcast_to(sys.n + sys.jloc[elem_cols_elem][:, None, :], blocks.shape)
    m = ccut != 0
    rows = np.concatenate([r.ravel(), r[m]])
    cols = np.concatenate([cdof.ravel(), cj[m]])
    vals = np.concatenate([blocks.ravel(), (blocks * ccut)[m]])
    return rows, cols, vals


def linearise(steady: SteadyFlow, axis: float = 0.25, blend_inner: float = 1.0, blend_outer: float | None = None,
              wake_length: float = 1000.0, wake_growth: float = None, far_field: str = FAR_FIELDS[0],
              layer: LayerSpec = DEFAULT_LAYER):
    """The operators of equation (7) about ``steady`` for plunge and for pitch about ``axis`` (chords);
    ``far_field`` and ``layer`` as in :func:`make_system`."""
    t0 = time.perf_counter()
    if not np.isfinite(axis):
        raise ValueError(f"pitch axis must be a finite number of chords, got {axis}")
    sys = make_system(steady, wake_length, WAKE_GROWTH if wake_growth is None else wake_growth, far_field, layer)
    d, n, N = sys.disc, sys.n, sys.size
    g = d.grid
    X = (g.x, g.y)
    Z = (np.zeros(g.shape), np.zeros(g.shape))
    Vb = sys.mean_state()
    Vz = np.zeros(N)
    own, up = sys._gather(Vb, Vz, X, Z)
    ne = d.ne
    self_e = np.arange(ne)

    triplets = {0: [], 1: [], 2: []}
    # K: own and upstream values, of V (A0) and Vdot (A1). The element functions of sys._k_elements, with what the
    # perturbed values do not change computed once: the coordinates' geometry, the unperturbed side's density and,
    # unless phi is perturbed, the element integral (the same arithmetic on the same values)
    c_own, c_up = (tuple(np.asarray(x, complex) for x in e) for e in (own, up))
    geo = sys._geometry(c_own[2], c_own[3])
    dens, dens_up = sys._density(c_own), sys._density(c_up)
    k_int = sys._k_integral(c_own[0], c_own[4], c_own[5], geo)
    for slot, which in ((0, 0), (1, 1)):
        def k_own(o, _u, slot=slot):
            return sys._k_upwinded(sys._density(o), dens_up,
                                   sys._k_integral(o[0], o[4], o[5], geo) if slot == 0 else k_int)

        blk = _element_matrices(k_own, own, slot, up)
        triplets[which].append(_assemble(sys, blk, self_e, self_e))
        blk = _element_matrices(lambda _o, u_: sys._k_upwinded(dens, sys._density(u_), k_int), up, slot, own,
                                perturb_up=True)
        triplets[which].append(_assemble(sys, blk, self_e, sys.up))
    # M: own values of V (-> -A1) and Vdot (-> A2)
    def mfun(o):
        return sys._m_elements(o, geo)

    blk = _element_matrices(mfun, own, 0)
    r, c, v = _assemble(sys, blk, self_e, self_e)
    triplets[1].append((r, c, -v))
    blk = _element_matrices(mfun, own, 1)
    triplets[2].append(_assemble(sys, blk, self_e, self_e))

    # Far field (linear in the ring values, g_0, the outer jump g_o and the wake jumps)
    ff, wk = sys.ff, sys.wake
    if sys.layer is None:
        for which, trip in edge_triplets(ff, wk, ff.ids, n + sys.nj - 1, n, n).items():
            triplets[which].extend(trip)
    else:  # the absorbing layer (its elements, auxiliary rows, wake segments and far field): P0 + lam P1 + lam^2 P2
        for which, P, sgn in ((0, sys.layer.P0, 1.0), (1, sys.layer.P1, 1.0), (2, sys.layer.P2, -1.0)):
            C = P.tocoo()
            triplets[which].append((C.row, C.col, sgn * C.data))

    # Kutta row: complex step on the two trailing-edge elements' values
    eu, el = d.kutta_elems
    for slot, which in ((0, 0), (1, 1)):
        for k, ek in enumerate((eu, el)):
            for a in range(4):
                args = [np.asarray(x, complex).copy() for x in own]
                args[slot][ek, a] += 1j * _H
                val = sys._kutta(tuple(args)).imag / _H
                cols, coefs, _ = _local_columns(sys, np.array([ek]), a)
                triplets[which].append((np.full(cols.size, n), cols, val * coefs))

    # Wake rows (box scheme; the layer's segments are in its operators)
    seg = sys.box_segments
    k = seg + 1
    triplets[0].append((n + k, n + k, np.ones(k.size)))
    triplets[0].append((n + k, n + k - 1, -np.ones(k.size)))
    triplets[1].append((n + k, n + k, 0.5 * sys.tau[seg]))
    triplets[1].append((n + k, n + k - 1, 0.5 * sys.tau[seg]))

    if sys.transport is not None:
        _entropy_triplets(sys, c_own, c_up, geo, dens, dens_up, k_int, triplets)

    mats = [elements.assemble(triplets[which], N) for which in (0, 1, 2)]

    # Load operators T0, T1 (per wall face, complex step on local values)
    w = d.wall_elems
    wall_in = sys._wall_inputs(Vb, Vz, X, Z)
    pivot0 = np.array([axis, 0.0])
    T = []
    for slot in (0, 1):
        Ts = np.zeros((2, N))
        for a in range(4):
            args = [np.asarray(x, complex).copy() for x in wall_in]
            args[slot][:, a] += 1j * _H
            val = sys._face_loads(tuple(args), pivot0).imag / _H  # (2, nf)
            cols, coefs, m = _local_columns(sys, w, a)
            np.add.at(Ts, (slice(None), cols), np.concatenate([val, val[:, m]], axis=1) * coefs)
        T.append(Ts)
    if sys.transport is not None:  # the loads' dependence on the wall elements' total pressure
        args = [np.asarray(x, complex).copy() for x in wall_in]
        args[6] = args[6] + 1j * _H
        T[0][:, sys.p_index + w] += sys._face_loads(tuple(args), pivot0).imag / _H

    # Right-hand sides and the motion terms of the loads: complex steps of the global functions along dX
    bl = blending(g, blend_inner, blend_outer)
    ring_b = bl[:, -1]
    if np.any(ring_b != 0):
        raise ValueError("the blending function must vanish on the outer circle (the far field does not move)")
    b, dterm, motion_grid = {}, {}, {}
    for kind in MOTIONS:
        mo = Motion(kind, axis)
        dxr, dyr = rigid_displacement(mo, g.x, g.y)
        dX = (bl * dxr, bl * dyr)
        motion_grid[kind] = dX
        dpx, dpy = rigid_displacement(mo, np.array([axis]), np.array([0.0]))
        b[kind], dterm[kind] = motion_terms(sys, dX, pivot0, np.array([dpx[0], dpy[0]]))
    return LinearOperators(
        system=sys, axis=float(axis), A0=mats[0], A1=mats[1], A2=mats[2], b=b, T0=T[0], T1=T[1], d=dterm,
        grid_motion=motion_grid, seconds=time.perf_counter() - t0,
    )


def _local_columns(sys: UnsteadySystem, elems, a):
    """(columns, coefficients) of local value a of the elements ``elems`` in the unknowns: the node, and the wake
    jump of its radial index with the cut sign where the node is on the cut's lower side."""
    d = sys.disc
    cut = d.cut[elems, a]
    m = cut != 0
    return (np.concatenate([d.dof[elems, a], sys.n + sys.jloc[elems, a][m]]),
            np.concatenate([np.ones(elems.size), cut[m].astype(float)]), m)


def _entropy_triplets(sys: UnsteadySystem, c_own, c_up, geo, dens, dens_up, k_int, triplets) -> None:
    """The entropy model's part of (7), appended to ``triplets``: K's and M's dependence on the total-pressure
    unknowns P (the density rho P of the element and of its upstream element), the Kutta row's, and the transport
    rows (their dependence on the potential and its time derivative of the element and its two upstream elements,
    and on P: I - L of the mean flow). ``c_own``, ``c_up``: linearise's complex element values of the mean state;
    complex steps of the element functions, as the rest of linearise."""
    d, n, p = sys.disc, sys.n, sys.p_index
    ne = d.ne
    e = np.arange(ne)
    tr = sys.transport

    def bumped(t):
        return t[:6] + (t[6] + 1j * _H,)

    rows = d.dof.ravel()
    val = sys._k_upwinded(sys._density(bumped(c_own)), dens_up, k_int).imag / _H
    triplets[0].append((rows, np.repeat(p + e, 4), val.ravel()))
    val = sys._k_upwinded(dens, sys._density(bumped(c_up)), k_int).imag / _H
    triplets[0].append((rows, np.repeat(p + sys.up, 4), val.ravel()))
    val = sys._m_elements(bumped(c_own), geo).imag / _H
    triplets[1].append((rows, np.repeat(p + e, 4), -val.ravel()))
    eu, el = d.kutta_elems
    for ek in (eu, el):
        args = [x.copy() for x in c_own]
        args[6][ek] += 1j * _H
        triplets[0].append((np.array([n]), np.array([p + ek]), np.array([sys._kutta(tuple(args)).imag / _H])))
    # transport rows: potential (A0) and its time derivative (A1) of the element and its two upstream elements
    groups = (e, tr.ux, tr.uy)
    base = [tuple(a[g] for a in c_own) for g in groups]
    Px, Py = tr.upstream(c_own[6])
    for slot, which in ((0, 0), (1, 1)):
        for s_, g in enumerate(groups):
            for a in range(4):
                args = [list(t) for t in base]
                args[s_][slot] = args[s_][slot].copy()
                args[s_][slot][:, a] += 1j * _H
                val = sys._transport_local(*(tuple(t) for t in args), Px, Py).imag / _H
                cols, coef, m = _local_columns(sys, g, a)
                triplets[which].append((np.concatenate([p + e, p + e[m]]), cols,
                                        np.concatenate([val, val[m]]) * coef))
    T_P = tr.matrix()[0].tocoo()
    triplets[0].append((p + T_P.row, p + T_P.col, T_P.data))


def motion_terms(sys: UnsteadySystem, dX, pivot, dpivot):
    """Right-hand sides (b0, b1, b2) and load terms (d0, d1) of a grid motion dX = (dx, dy) (ni, nj) per unit
    amplitude, with the moment reference ``pivot`` moving by ``dpivot``: complex steps of the global functions."""
    g = sys.disc.grid
    Xc = (g.x.astype(complex), g.y.astype(complex))
    Zc = (np.zeros(g.shape, complex), np.zeros(g.shape, complex))
    Vbc = sys.mean_state().astype(complex)
    Vzc = np.zeros(sys.size, complex)
    Xp = (Xc[0] + 1j * _H * dX[0], Xc[1] + 1j * _H * dX[1])
    Xdp = (Zc[0] + 1j * _H * dX[0], Zc[1] + 1j * _H * dX[1])
    K_X = sys.K(Vbc, Vzc, Xp, Zc).imag / _H
    K_Xd = sys.K(Vbc, Vzc, Xc, Xdp).imag / _H
    M_X = sys.M(Vbc, Vzc, Xp, Zc).imag / _H
    M_Xd = sys.M(Vbc, Vzc, Xc, Xdp).imag / _H
    b = np.stack([-K_X, -(K_Xd - M_X), -M_Xd])
    piv = np.asarray(pivot, float) + 1j * _H * np.asarray(dpivot, float)
    d0 = sys.loads(Vbc, Vzc, Xp, Zc, piv).imag / _H
    d1 = sys.loads(Vbc, Vzc, Xc, Xdp, np.asarray(pivot, complex)).imag / _H
    return b, np.stack([d0, d1])


@dataclass(frozen=True)
class FrequencyResponse:
    """c_l and c_m per unit motion at each reduced frequency (complex, time factor exp(+j w t))."""

    motion: str
    axis: float
    omega: np.ndarray
    cl: np.ndarray
    cm: np.ndarray
    method: str
    seconds: float
    states: np.ndarray | None = field(default=None, repr=False)  # (n_omega, N) unsteady solutions

    @property
    def seconds_per_frequency(self) -> float:
        """Wall time per reduced frequency (seconds over the number of frequencies)."""
        return self.seconds / max(1, self.omega.size)

    def to_json(self) -> dict:
        """Motion, axis, omega, c_l and c_m as [re, im] pairs, method and timings, as a JSON-able dict (no states)."""
        return {
            "motion": self.motion, "axis": self.axis, "omega": self.omega.tolist(),
            "cl": [[float(c.real), float(c.imag)] for c in self.cl],
            "cm": [[float(c.real), float(c.imag)] for c in self.cm],
            "method": self.method, "seconds": self.seconds, "seconds_per_frequency": self.seconds_per_frequency,
        }


def check_frequencies(omega) -> np.ndarray:
    """omega as a 1-d float array; ValueError unless it is non-empty, finite and >= 0."""
    w = np.atleast_1d(np.asarray(omega, float))
    if w.size == 0:
        raise ValueError("no reduced frequencies given")
    if not np.all(np.isfinite(w)):
        raise ValueError("reduced frequencies must be finite numbers")
    if np.any(w < 0):
        raise ValueError(f"reduced frequencies must be >= 0, got {w[w < 0][0]}")
    return w


def frequency_response(ops: LinearOperators, omega, motions=MOTIONS, keep_states: bool = False, progress=None):
    """Direct solution of (7) at every reduced frequency (one complex sparse LU per frequency, shared by the
    motions). Returns {motion: FrequencyResponse}."""
    w = check_frequencies(omega)
    for m in motions:
        Motion(m)
    t0 = time.perf_counter()
    out = {m: np.zeros((w.size, 2), complex) for m in motions}
    states = {m: np.zeros((w.size, ops.size), complex) for m in motions} if keep_states else None
    for k, om in enumerate(w):
        lu = ops.factor(om)
        for m in motions:
            v = lu.solve(ops.rhs(m, om))
            out[m][k] = ops.loads(m, om, v)
            if keep_states:
                states[m][k] = v
        if progress is not None:
            progress(k + 1, w.size)
    sec = time.perf_counter() - t0
    return {
        m: FrequencyResponse(m, ops.axis, w, out[m][:, 0], out[m][:, 1], "direct", sec,
                             states[m] if keep_states else None)
        for m in motions
    }


@dataclass(frozen=True)
class UnsteadySolution:
    """The unsteady flow of one motion at one frequency: potential on the grid and complex surface Cp (per unit
    motion), for plotting."""

    motion: str
    omega: float
    phi: np.ndarray  # (ni, nj) complex, both sides of the cut
    x_surface: np.ndarray
    cp: np.ndarray  # complex first-harmonic Cp per wall face
    cl: complex
    cm: complex


def unsteady_solution(ops: LinearOperators, motion: str, omega: float) -> UnsteadySolution:
    """Direct solution of (7) for one unit motion at one reduced frequency: potential, surface Cp, c_l and c_m."""
    Motion(motion)
    om = float(check_frequencies(omega)[0])
    v = ops.factor(om).solve(ops.rhs(motion, om))
    sys = ops.system
    g = sys.disc.grid
    X = (g.x.astype(complex), g.y.astype(complex))
    dX = ops.grid_motion[motion]
    Vb = sys.mean_state().astype(complex)

    def face_cp(dv_re, dvd_re, dx_re, dxd_re):
        V = Vb + 1j * _H * dv_re
        Vd = 1j * _H * dvd_re
        Xp = (X[0] + 1j * _H * dx_re[0], X[1] + 1j * _H * dx_re[1])
        Xd = (1j * _H * dxd_re[0], 1j * _H * dxd_re[1])
        return sys._face_cp(sys._wall_inputs(V, Vd, Xp, Xd)).imag / _H

    zero = (np.zeros(g.shape), np.zeros(g.shape))
    vd = 1j * om * v
    # the linear response to a complex perturbation: real-direction part + j imaginary-direction part
    cp_re = face_cp(v.real, vd.real, dX, zero)
    cp_im = face_cp(v.imag, vd.imag, zero, (om * dX[0], om * dX[1]))
    y = ops.loads(motion, om, v)
    return UnsteadySolution(motion, om, sys.grid_field(v), ops.steady.x_surface, cp_re + 1j * cp_im, y[0], y[1])
