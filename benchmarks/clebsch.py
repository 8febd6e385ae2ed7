"""An experiment for issue 16: what a Clebsch vorticity term does to the entropy shock model, steady, measured.

    python3 benchmarks/clebsch.py                          (NACA 0012, M 0.85, alpha 1, 129x51, s_c 0.5, 1; 30 s)
    python3 benchmarks/clebsch.py --mach 0.8 --alpha 1.25 --s 0.1,0.2 --grid 65x25
    python3 benchmarks/clebsch.py --s 0.25,0.5,0.7,0.85 --x-max 1      (the term left out of the wake, x > 1)
    python3 benchmarks/clebsch.py --s 0.2 --te-radius 0.05              (left out within 0.05 of the trailing edge)
    python3 benchmarks/clebsch.py --s 0.5,1 --radius 20                 (outer radius 20 chords)
    python3 benchmarks/clebsch.py --form deficit                        (the term's local form, without eta)
    python3 benchmarks/clebsch.py --form exact --mach 0.8 --alpha 1.25 --cp      (and beside Euler, same grid; 3 min)

The entropy model (core.entropy) keeps the flow irrotational: behind a shock of varying strength its streams carry
different total pressures P at the same speed, so the pressure jumps across the edges of the entropy layers and
across the wake. Crocco's theorem (uniform total enthalpy) gives the vorticity that removes those jumps. In Clebsch
form, with sigma = ln P (= -(s - s_inf)/R, convected unchanged behind the shocks),

    u = grad Phi + s_c sigma grad eta,        u . grad eta = T / (gamma M^2) H(1 - P),

since curl u = grad sigma x grad eta and u x curl u = grad sigma (u . grad eta) = R T grad sigma = -T grad s. (Units:
chords and free-stream speed; T / (gamma M^2) = c^2 / gamma = R T.) H(x) = x^2 / (x^2 + eps^2) starts eta at the shocks
(eta = 0 where no shock has been crossed; adding a function of the streamline to eta only changes Phi). s_c in [0, 1]
scales the term in steps, a continuation: s_c = 0 is the entropy model.

Discretisation (beside core.full_potential's, whose residual is reused with the corrected element velocity):
* eta per element, upwind along the two grid directions like P, with the residence time: (a_x + a_y) eta_e -
  a_x eta_ux - a_y eta_uy = S_e, a = |velocity component| / centroid distance (no inflow from the wall, eta = 0
  beyond the outer circle, a regularisation 1e-6);
* grad eta at the centroid from node values that average the adjacent elements, the two sides of the wake cut apart
  (eta jumps across the wake: the two streams come from different shocks);
* the velocity correction enters the density, the upwinding, the Kutta row (equal pressure), the P transport and the
  flux (its Galerkin term int rho~ w . grad N_a, 2x2 Gauss); the far field is core.far_field's, unchanged;
* one Newton method for X = [Phi, Gamma ; P ; eta]: the Jacobian by complex steps of the whole residual, one per
  colour of the structured grid (period 8 in i and j: every dependency lies within 3 cells), exact to round-off
  (checked against directional complex steps).

Printed first: the wake pressure jump of the entropy model's flow, and the same flow's with the whole term added and
nothing solved again (the term's sign and size: it should remove most of the jump), with the pressure difference it
leaves between the two trailing-edge elements (which the Kutta row, solved again, must remove by changing Gamma).
Then per s_c: Newton steps and
residual, c_l from the surface pressure (the velocity on the wall includes the
correction), 2 Gamma, the shocks, the largest |w|, and the pressure jump across the wake cut (largest |p_u - p_l| /
p_inf over the wake elements from x = 1.05 to 3 chords), which the term should remove.

The flux term's quadrature weights are |det J| (as in core.elements.stiffness). Until 2026-12-23 they were det J,
negative on the O-grid's elements, which turned the term's flux against the rest of the weak form: solved, it then
raised c_l (0.496 -> 0.595 at s_c 0.25). Measured since (s_c 1; Euler: core.references.euler on the same grid):

    NACA 0012, 129x51, R 10     entropy model           Clebsch term            Euler
    M 0.85, alpha 1             0.4960, 0.933 / 0.613    0.4117, 0.887 / 0.631    0.3875, 0.871 / 0.626
    M 0.8, alpha 1.25           0.3581, 0.649 / 0.395    0.3058, 0.621 / 0.404    0.3587, 0.646 / 0.368
    M 0.75, alpha 2             0.4370, 0.480            0.4038, 0.469            0.4377, 0.480
    M 0.8, alpha 0 (shocks)     0.513                    0.511                    0.506

(c_l, upper / lower shock.) At M 0.85 the term closes most of the gap (AR-211: 0.358, 0.86 / 0.64), and the lift
from the circulation agrees with the pressure's within 4 % (0.7 % at M 0.75, 2 % at M 0.8); but it takes the two
cases where the entropy model agreed with Euler 8 to 15 % below it, the upper shock at M 0.8 0.025 forward, and
both move further from Euler on refinement (65x25: M 0.8 0.3194 against Euler 0.3549, M 0.75 0.4193 against 0.4403).
R 20 lowers c_l by 2.2 % (M 0.85) and 3.4 % (M 0.8), against +0.7 % and -1 % for the entropy model. On 257x101,
M 0.85 (--s 0.2,0.4,0.6,0.8,1; 12 min): 0.3488, 0.874 / 0.664, 15 % below its 129x51 value. The local form
(--form deficit, class Deficit), 129x51: M 0.85 0.4380, 0.888 / 0.613; M 0.8 0.3337, 0.630 / 0.390; M 0.75 0.4176,
0.472; M 0.8 alpha 0 shocks 0.507; R 20 -0.5 % and -1.1 %; 257x101, M 0.85: 0.4161, 0.891 / 0.628 (7.5 min).
The deficit without its linearisation (--form exact, class Exact; bounded at the trailing edge; since 2026-12-24 in
the solver as the vorticity shock model, core.entropy, with its flux term as rho f grad Phi and the Mach number of
|grad Phi| in the transport and the switch): M 0.85 0.4406,
0.888 / 0.611; M 0.8 0.3352, 0.630 / 0.389; M 0.75 0.4182, 0.473; M 0.8 alpha 0 0.506; 257x101, M 0.85: 0.4200,
0.891 / 0.625 (-4.7 %; Euler -1.7 %). --form smooth: 0.4328, 0.3303, 0.4162; 257x101 0.4099 (-5.3 %). With --cp,
M 0.8: behind the upper shock (x 0.8-0.99) the exact form's Cp is within 0.004 of Euler's (the entropy model's
0.012-0.045 off), and its lift deficit (0.934 of Euler's) lies where its upper shock is 0.016 ahead of Euler's
(the bands 0.4-0.8: -0.026 of the -0.024).
"""
from __future__ import annotations

import argparse
import time
from types import SimpleNamespace

import numpy as np
import scipy.sparse as sp
from eigenfoil.core import elements, sparse_lu
from eigenfoil.core import full_potential as fp
from eigenfoil.core.entropy import LEAK, inflow, transport
from eigenfoil.core.gas import T_MIN, local_mach2, pressure_coefficient, temperature_ratio
from eigenfoil.core.geometry import load_airfoil
from eigenfoil.core.grid import make_ogrid, parse_grid
from eigenfoil.core.loads import SurfaceLoads, wall_velocity
from eigenfoil.core.steady import solve_steady
from timing import add_case_arguments, euler_shocks  # benchmarks/timing.py, beside this script

H = 1e-30  # complex step
PERIOD = 8  # colouring period in i and j (divides the 128 or 64 elements around)
KAPPA = 1e-6  # regularisation of the eta transport (stagnation points)


class Clebsch:
    """The coupled residual of [Phi, Gamma ; P ; eta] and its coloured complex-step Jacobian (module docstring)."""

    def __init__(self, disc, flow, eps: float, te_radius: float = 0.0, x_max: float = np.inf):
        self.disc, self.flow, self.eps, self.s = disc, flow, eps, 0.0
        self.n1, self.ne = disc.n + 1, disc.ne
        self.cen = np.stack([disc.xe.mean(axis=1), disc.ye.mean(axis=1)], axis=1)
        # --te-radius: the term left out of the elements within this distance of the trailing edge
        # --x-max: and downstream of this x (the wake)
        self.keep = ((np.hypot(self.cen[:, 0] - 1.0, self.cen[:, 1]) > te_radius)
                     & (self.cen[:, 0] <= x_max)).astype(float)
        self.G = sum(w * B * np.abs(det)[:, None, None] for xi, et, w in elements.quadrature_points()
                     for B, det in [elements.gradient_operator(disc.xe, disc.ye, xi, et)])
        self.key = disc.dof + disc.n * (disc.cut < 0)  # node value per side of the wake cut
        self.count = np.maximum(np.bincount(self.key.ravel(), minlength=2 * disc.n), 1)
        ni, nj = disc.grid.shape
        self.nei = ni - 1
        ei, ej = np.divmod(np.arange(disc.ne), nj - 1)
        self.outer = ej == nj - 2
        ni_, nj_ = np.divmod(np.arange(disc.n), nj)
        self.loc_i = np.concatenate([ni_, [0], ei, ei])  # grid location of every unknown (Gamma: the trailing edge)
        self.loc_j = np.concatenate([nj_, [0], ej, ej])
        self.field = np.concatenate([np.zeros(disc.n, int), [-1], np.ones(disc.ne, int), np.full(disc.ne, 2)])

    def phi_elements(self, X):
        """Phi at the four nodes of every element (ne, 4), the wake cut's jump included."""
        return self.disc.element_values(X[:self.n1])

    def split(self, X):
        """(U, P, eta) of X."""
        return X[:self.n1], X[self.n1:self.n1 + self.ne], X[self.n1 + self.ne:]

    def correction(self, P, eta):
        """w = s_c ln P grad eta (ne, 2)."""
        k, v = self.key.ravel(), np.repeat(eta, 4)
        nodes = np.bincount(k, v.real, 2 * self.disc.n) + 1j * np.bincount(k, np.imag(v), 2 * self.disc.n)
        nodes = (nodes if np.iscomplexobj(v) else nodes.real) / self.count
        return (self.s * self.keep * np.log(P))[:, None] * np.einsum("eka,ea->ek", self.disc.b_c, nodes[self.key])

    def element_state(self, phi_e, q, P):
        """core.full_potential's ElementState for the element values phi_e, the velocity q (with the correction)
        and the total pressures P, and the residual of P's transport equations (complex safe)."""
        d, flow = self.disc, self.flow
        q2 = q[:, 0] ** 2 + q[:, 1] ** 2
        t_raw = temperature_ratio(q2, flow.mach, flow.gamma)
        clipped = np.real(t_raw) < T_MIN
        temp = np.where(clipped, T_MIN, t_raw)
        rho = temp ** (1.0 / (flow.gamma - 1.0)) * P
        mach2 = q2 * flow.mach**2 / temp
        up_k = fp.upstream_candidate(d, q)
        up = d.nbr[np.arange(d.ne), up_k]
        sel_own = np.real(mach2) >= np.real(mach2[up])
        mhat2 = np.where(sel_own, mach2, mach2[up])
        nu, _ = fp.switch(mhat2, flow.nu0, flow.nu1)
        rho_t = rho - nu * (rho - rho[up])
        st = fp.ElementState(phi_e, q, q2, temp, clipped, rho, mach2, up, up_k, sel_own, mhat2, nu, rho_t, P, None)
        tr = transport(q, mach2, d.t_xi, d.t_eta, d.nbr, d.h_nbr, flow.gamma)
        r_p = P - inflow(mach2, mach2[tr.ux], mach2[tr.uy], tr.wx, tr.wy, tr.missing, *tr.upstream(P),
                         flow.gamma) - LEAK
        return st, r_p

    def residual(self, X):
        """[R_Phi,Gamma ; R_P ; R_eta] (complex safe); keeps the element state and w in ``self.last``."""
        d, flow = self.disc, self.flow
        U, P, eta = self.split(X)
        phi_e = self.phi_elements(X)
        w = self.correction(P, eta)
        q = np.einsum("eka,ea->ek", d.b_c, phi_e) + w
        st, r_p = self.element_state(phi_e, q, P)
        flux = (np.einsum("eka,ek->ea", self.G, w) * st.rho_t[:, None]).ravel()
        r_u = fp.residual(d, U, flow, state=st) + d.scatter @ flux.real
        if np.iscomplexobj(flux):
            r_u = r_u + 1j * (d.scatter @ flux.imag)
        e = np.arange(d.ne)
        cx, cy = np.einsum("ek,ek->e", q, d.t_xi), np.einsum("ek,ek->e", q, d.t_eta)
        ux = np.where(np.real(cx) > 0, d.nbr[:, 0], d.nbr[:, 1])
        uy = np.where(np.real(cy) > 0, d.nbr[:, 2], d.nbr[:, 3])
        missing = uy == e
        ax = np.where(np.real(cx) < 0, -cx, cx) / np.linalg.norm(self.cen - self.cen[ux], axis=1)
        ay_all = np.where(np.real(cy) < 0, -cy, cy) / np.where(
            missing, 1.0, np.linalg.norm(self.cen - self.cen[uy], axis=1))
        ay = np.where(missing, 0.0, ay_all)
        a_out = np.where(missing & self.outer, ay_all, 0.0)
        x = 1.0 - P
        source = st.temp / (flow.gamma * flow.mach**2) * x * x / (x * x + self.eps**2)
        r_eta = (ax + ay + a_out + KAPPA) * eta - ax * eta[ux] - ay * eta[uy] - source
        self.last = {"state": st, "w": w, "eta_scale": np.real(ax + ay + a_out + KAPPA)}
        return np.concatenate([r_u, r_p, r_eta])

    def jacobian(self, X):
        """dR/dX, one complex step per colour and field, and one for each column of field -1 (Gamma: its column is
        dense on the outer circle) (module docstring)."""
        li, lj, N = self.loc_i, self.loc_j, X.size
        half = PERIOD // 2
        rows, cols, vals = [], [], []
        for f in range(int(self.field.max()) + 1):
            for ci in range(PERIOD):
                for cj in range(PERIOD):
                    cs = np.nonzero((self.field == f) & (li % PERIOD == ci) & (lj % PERIOD == cj))[0]
                    if cs.size == 0:
                        continue
                    Xc = X.astype(complex)
                    Xc[cs] += 1j * H
                    D = self.residual(Xc).imag / H
                    r = np.nonzero(D)[0]
                    # the one column of this colour within 3 cells of each row
                    ti = (li[r] - ((li[r] - ci + half) % PERIOD - half)) % self.nei
                    tj = lj[r] - ((lj[r] - cj + half) % PERIOD - half)
                    table = np.full((self.nei, int(lj.max()) + PERIOD + 1), -1)
                    table[li[cs] % self.nei, lj[cs]] = cs
                    c = np.where((tj >= 0) & (tj < table.shape[1]), table[ti, np.clip(tj, 0, table.shape[1] - 1)], -1)
                    ok = c >= 0
                    rows.append(r[ok]), cols.append(c[ok]), vals.append(D[r[ok]])
        for col in np.nonzero(self.field < 0)[0]:
            Xc = X.astype(complex)
            Xc[col] += 1j * H
            D = self.residual(Xc).imag / H
            r = np.nonzero(D)[0]
            rows.append(r), cols.append(np.full(r.size, col)), vals.append(D[r])
        return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(N, N))

    def row_scale(self):
        """Row scaling of the residual norm: the Laplacian diagonal, 1 for P, the eta transport's diagonal."""
        return np.concatenate([self.disc.row_scale, np.ones(self.ne), 1.0 / self.last["eta_scale"]])

    def newton(self, X, tol=1e-9, steps=30):
        """Damped Newton from X: (X, scaled residual, steps)."""
        for k in range(steps):
            R = self.residual(X)
            D = self.row_scale()
            res = float(np.linalg.norm(D * R, np.inf))
            if res < tol:
                return X, res, k
            dX = sparse_lu.factorise(self.jacobian(X).tocsc()).solve(-R)
            n0, lam = np.linalg.norm(D * R), 1.0
            for _ in range(14):
                Rt = self.residual(X + lam * dX)
                if np.all(np.isfinite(Rt)) and np.linalg.norm(D * Rt) < (1 - 1e-4 * lam) * n0:
                    break
                lam *= 0.5
            X = X + lam * dX
        return X, res, steps

    def loads(self, X) -> SurfaceLoads:
        """Surface Cp and Mach with the wall velocity including the correction."""
        d, flow = self.disc, self.flow
        P = self.split(X)[1]
        self.residual(X)
        xw, yw = d.grid.x[:, 0], d.grid.y[:, 0]
        dx, dy = np.diff(xw), np.diff(yw)
        qf = np.einsum("eka,ea->ek", d.b_wall, self.phi_elements(X)[d.wall_elems]) + self.last["w"][d.wall_elems]
        q2 = np.sum(wall_velocity(qf, dx, dy) ** 2, axis=1)
        return SurfaceLoads(x=0.5 * (xw[1:] + xw[:-1]), y=0.5 * (yw[1:] + yw[:-1]), dx=dx, dy=dy,
                            cp=pressure_coefficient(q2, flow.mach, flow.gamma, P[d.wall_elems]),
                            mach=np.sqrt(local_mach2(q2, flow.mach, flow.gamma)), alpha=flow.alpha)

    def pressure(self, X) -> np.ndarray:
        """p / p_inf = P T^(gamma/(gamma-1)) of every element (ne,), from the state of X."""
        self.residual(X)
        st, g = self.last["state"], self.flow.gamma
        return np.real(st.ptot * st.temp ** (g / (g - 1.0)))

    def kutta_mismatch(self, X) -> float:
        """p_upper - p_lower (over p_inf) of the two trailing-edge elements (zero where the Kutta row holds)."""
        p = self.pressure(X)
        eu, el = self.disc.kutta_elems
        return float(p[eu] - p[el])

    def wake_jump(self, X) -> float:
        """Largest |p_upper - p_lower| / p_inf between the elements either side of the wake cut, 1.05 <= x <= 3."""
        p = self.pressure(X)
        nej = self.disc.grid.shape[1] - 1
        j = np.arange(nej)
        upper, lower = j, (self.nei - 1) * nej + j  # i = 0 and i = nei - 1 touch the cut
        x = self.cen[upper, 0]
        keep = (x >= 1.05) & (x <= 3.0)
        return float(np.max(np.abs(p[upper] - p[lower])[keep]))


class Deficit(Clebsch):
    """The local form of the term (``--form deficit``): w = s_c ln P (c^2 / gamma) grad Phi / |grad Phi|^2, the
    velocity deficit that Clebsch's term has along the streamlines (grad eta ~ (c^2 / gamma) u / q^2), without eta.
    curl w is Crocco's vorticity (c^2 / gamma q) d ln P / dn plus terms of order ln P times the velocity gradients;
    w is carried with P along the streamlines and does not grow downstream, and its vorticity integrates to zero
    across the whole wake (ln P = 0 on both sides). eta is kept as an unknown (its rows eta = 0) so that X and the
    Jacobian are Clebsch's."""

    def deficit(self, qp, P):
        """w (ne, 2) of the potential's element velocities qp and the total pressures P."""
        flow = self.flow
        q2 = qp[:, 0] ** 2 + qp[:, 1] ** 2
        c2 = temperature_ratio(q2, flow.mach, flow.gamma) / (flow.gamma * flow.mach**2)
        return (self.s * self.keep * np.log(P) * c2 / q2)[:, None] * qp

    def residual(self, X):
        """[R_Phi,Gamma ; R_P ; eta] (complex safe)."""
        d, flow = self.disc, self.flow
        U, P, eta = self.split(X)
        phi_e = self.phi_elements(X)
        qp = np.einsum("eka,ea->ek", d.b_c, phi_e)
        w = self.deficit(qp, P)
        st, r_p = self.element_state(phi_e, qp + w, P)
        flux = (np.einsum("eka,ek->ea", self.G, w) * st.rho_t[:, None]).ravel()
        r_u = fp.residual(d, U, flow, state=st) + d.scatter @ flux.real
        if np.iscomplexobj(flux):
            r_u = r_u + 1j * (d.scatter @ flux.imag)
        self.last = {"state": st, "w": w, "eta_scale": np.ones(d.ne)}
        return np.concatenate([r_u, r_p, eta])


class Exact(Deficit):
    """The deficit without its linearisation (``--form exact``, ``--form smooth``): w = (f - 1) grad Phi, with f q
    the speed at which the stream of total pressure P has the pressure of the potential's isentropic flow,
    P T(f q)^(gamma/(gamma-1)) = T(q)^(gamma/(gamma-1)), q = |grad Phi|:

        f^2 = 1 - Delta / q^2,     Delta = 2 T(q) (P^(-(gamma-1)/gamma) - 1) / ((gamma-1) M^2)

    (to first order in ln P, f - 1 = ln P (c^2/gamma) / q^2: the deficit form). f is at most 1, so |w| <= q stays
    bounded where q vanishes (the trailing edge), unlike the deficit form's 1/q. Where the stream cannot reach the
    pressure at all (Delta > q^2: it would stop), ``exact`` keeps f^2 at ``floor``; ``smooth`` (class Smooth) uses
    f^2 = q^2 / (q^2 + Delta) everywhere (equal to first order in Delta / q^2, and positive). The continuation scales
    ln P (P^s_c)."""

    floor = 1e-4  # the least f^2 (a stream that would stop)

    def speed_ratio2(self, q2, delta):
        """f^2 of q^2 and Delta."""
        f2 = 1.0 - delta / q2
        return np.where(np.real(f2) > self.floor, f2, self.floor)

    def deficit(self, qp, P):
        """w (ne, 2) of the potential's element velocities qp and the total pressures P."""
        g, M = self.flow.gamma, self.flow.mach
        q2 = qp[:, 0] ** 2 + qp[:, 1] ** 2
        ps = np.where(self.keep > 0, P ** self.s, 1.0)
        delta = 2.0 * temperature_ratio(q2, M, g) * (ps ** (-(g - 1.0) / g) - 1.0) / ((g - 1.0) * M**2)
        return (np.sqrt(self.speed_ratio2(q2, delta)) - 1.0)[:, None] * qp


class Smooth(Exact):
    """``--form smooth``: :class:`Exact` with f^2 = q^2 / (q^2 + Delta)."""

    def speed_ratio2(self, q2, delta):
        """f^2 = q^2 / (q^2 + Delta)."""
        return q2 / (q2 + delta)


FORMS = {"clebsch": Clebsch, "deficit": Deficit, "exact": Exact, "smooth": Smooth}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_case_arguments(ap)
    ap.add_argument("--radius", type=float, default=10.0, help="outer radius of the O-grid, chords (default 10)")
    ap.add_argument("--s", default="0.5,1", help="the continuation values of s_c after 0 (default 0.5,1)")
    ap.add_argument("--eps", type=float, default=3e-3, help="width of the switch H that starts eta at the shocks")
    ap.add_argument("--te-radius", type=float, default=0.0,
                    help="leave the term out within this distance (chords) of the trailing edge (default 0: nowhere)")
    ap.add_argument("--form", choices=tuple(FORMS), default="clebsch",
                    help="clebsch: s_c ln P grad eta (default); deficit: its local streamwise form (class Deficit); "
                         "exact, smooth: the deficit without its linearisation (class Exact)")
    ap.add_argument("--cp", action="store_true",
                    help="then the Euler solution on the same grid (core.references.euler): the surface Cp of all "
                         "three at chord stations and the lift by chord bands")
    ap.add_argument("--x-max", type=float, default=np.inf,
                    help="leave the term out downstream of this x (chords), e.g. 1: not in the wake (default: nowhere)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    ni, nj = parse_grid(args.grid)
    base = solve_steady(make_ogrid(load_airfoil(args.airfoil), ni, nj, args.radius), args.mach, args.alpha,
                        shock_model="entropy")
    model = FORMS[args.form](base.disc, base.flow, args.eps, args.te_radius, args.x_max)
    P = np.real(fp.element_state(base.disc, np.array(base.U), base.flow).ptot)
    X = np.concatenate([np.array(base.U), P, np.zeros(base.disc.ne)])
    print(f"{args.airfoil}, M {args.mach:g}, alpha {args.alpha:g}, {args.grid}; entropy model: c_l {base.cl:.4f}, "
          f"shocks {[round(s['x'], 3) for s in base.surface.shocks()]}", flush=True)
    for s in [0.0] + [float(v) for v in args.s.split(",")]:
        model.s = s
        X, res, k = model.newton(X)
        if s == 0.0:  # the whole term on the entropy model's flow, not solved again: does it remove the jumps?
            model.s = 1.0
            frozen, kutta = model.wake_jump(X), model.kutta_mismatch(X)
            model.s = 0.0
            print(f"  the full term (s_c 1) on the entropy model's flow, not solved again: wake pressure jump "
                  f"{model.wake_jump(X):.2e} -> {frozen:.2e}; trailing-edge pressure difference 0 -> {kutta:+.2e}",
                  flush=True)
        sl = model.loads(X)
        print(f"  s_c {s:<4g}: {k:2d} Newton steps to {res:.1e}; c_l {sl.cl:.4f}, 2 Gamma {2 * X[base.disc.n]:.4f}, "
              f"shocks {[round(v['x'], 3) for v in sl.shocks()]}, max |w| {np.abs(model.last['w']).max():.3f}, "
              f"wake pressure jump {model.wake_jump(X):.2e}; {time.perf_counter() - t0:.0f} s", flush=True)
    if args.cp:
        compare_euler(base, sl, args.form)
    return 0


BANDS = (0.0, 0.2, 0.4, 0.6, 0.8, 0.9, 1.0)


def compare_euler(base, sl: SurfaceLoads, form: str) -> None:
    """The Euler solution on base's grid beside the entropy model (base) and the form's last flow (sl): c_l, the
    surface Cp at euler.py's chord stations, and c_l by chord bands (int (Cp_lower - Cp_upper) dx over each band,
    from the Cp interpolated linearly on 2001 stations; their sum is the normal force, about c_l)."""
    from euler import print_cp  # noqa: PLC0415 (a sibling benchmark, needed only here)
    from eigenfoil.core.references.euler import solve_euler  # noqa: PLC0415

    g, flow = base.disc.grid, base.flow
    e = solve_euler(g.x, g.y, flow.mach, flow.alpha_deg)
    sh = euler_shocks(e)
    print(f"  Euler, same grid: c_l {e.cl:.4f}, shocks {sh} "
          f"({e.iterations} iterations, {e.drop:.1f} orders); entropy model {base.cl / e.cl:.3f} of it, "
          f"{form} {sl.cl / e.cl:.3f}" if abs(e.cl) > 1e-6 else f"  Euler, same grid: c_l {e.cl:.4f}", flush=True)
    print_cp(e, {"entropy": base, form: SimpleNamespace(surface=sl)})
    x = np.linspace(0.0, 1.0, 2001)
    cps = {"Euler": e.cp, "entropy": lambda side, xs: np.interp(xs, *base.surface.side(side)[:2]),
           form: lambda side, xs: np.interp(xs, *sl.side(side)[:2])}
    print(f"  c_l by chord band {' '.join(f'{a:g}-{b:g}' for a, b in zip(BANDS[:-1], BANDS[1:]))}:")
    for name, cp in cps.items():
        d = cp("lower", x) - cp("upper", x)
        bands = [np.trapezoid(d[(x >= a) & (x <= b)], x[(x >= a) & (x <= b)]) for a, b in zip(BANDS[:-1], BANDS[1:])]
        print(f"    {name:<8} " + " ".join(f"{v:+.4f}" for v in bands))


if __name__ == "__main__":
    raise SystemExit(main())
