"""Pitch-plunge typical section (equation (24) of docs/equations.md) and the V-g flutter method (31).

Conventions (the project's): lengths in chords, xi = h/c plunge of the elastic axis positive DOWN, alpha nose-up
(radians) about the elastic axis x_ea = (1 + a)/2 chords from the leading edge; structural time tau = omega_alpha t;
reduced velocity u_bar = V / (b omega_alpha) (b = c/2); aerodynamic reduced frequency omega_bar = omega c / V, so
omega/omega_alpha = omega_bar u_bar / 2. Aerodynamic coefficients: c_l = L/(q c) up, c_m = M/(q c^2) nose-up,
per unit h/c and per radian, time factor exp(+j omega t).

Equation (24):   M_s xi'' + K_s xi = (u_bar^2 / (2 pi mu)) [-c_l ; c_m],   xi = [h/c, alpha]
    M_s = [[1, x_alpha/2], [x_alpha/2, r_alpha^2/4]],   K_s = [[(omega_h/omega_alpha)^2, 0], [0, r_alpha^2/4]]

Harmonic motion at Omega = omega/omega_alpha, with u_bar = 2 Omega / omega_bar, turns (24) into the V-g problem (31)

    [M_s + (2 / (pi mu omega_bar^2)) Qhat(omega_bar)] x = Z K_s x,   Z = (1 + j g) / Omega^2,

Qhat mapping [xi, alpha] to [-c_l, c_m] (c_m about the elastic axis): -Omega^2 M_s x + (1 + j g) K_s x =
Omega^2 (2/(pi mu omega_bar^2)) Qhat x. g is the structural damping needed for neutral harmonic motion; flutter
is where g crosses from negative to positive along a branch as omega_bar decreases (speed increasing); the
lowest such u_bar is the flutter speed.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import eigh
from scipy.optimize import brentq

from .references import theodorsen_coefficients


@dataclass(frozen=True)
class TypicalSection:
    """Two-degree-of-freedom section of equation (24).

    a: elastic axis in semichords aft of mid-chord (x_ea = (1 + a)/2 chords); x_alpha: centre of gravity aft of the
    elastic axis, in semichords; r_alpha2: squared radius of gyration about the elastic axis, in semichords^2;
    mu = m / (pi rho b^2); omega_ratio = omega_h / omega_alpha; damping_h, damping_alpha: hysteretic structural
    damping g_h, g_alpha (the stiffness terms become K (1 + j g)); used by the V-g method only.
    """

    a: float
    x_alpha: float
    r_alpha2: float
    mu: float
    omega_ratio: float
    damping_h: float = 0.0
    damping_alpha: float = 0.0

    def __post_init__(self):
        for name in ("a", "x_alpha", "r_alpha2", "mu", "omega_ratio", "damping_h", "damping_alpha"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"TypicalSection: {name} must be finite")
        if self.r_alpha2 <= 0.0:
            raise ValueError("TypicalSection: r_alpha2 must be > 0")
        if self.mu <= 0.0:
            raise ValueError("TypicalSection: mu must be > 0")
        if self.omega_ratio <= 0.0:
            raise ValueError("TypicalSection: omega_ratio must be > 0")
        if self.damping_h < 0.0 or self.damping_alpha < 0.0:
            raise ValueError("TypicalSection: structural damping must be >= 0")
        if self.r_alpha2 <= self.x_alpha**2:
            raise ValueError("TypicalSection: r_alpha2 must exceed x_alpha^2 (mass matrix positive definite)")

    @property
    def elastic_axis(self):
        """x_ea = (1 + a)/2, chords from the leading edge (the pitch axis of the flutter coefficients)."""
        return 0.5 * (1.0 + self.a)

    @property
    def mass_matrix(self):
        """M_s of equation (24), for xi = [h/c, alpha] in structural time tau = omega_alpha t."""
        return np.array([[1.0, 0.5 * self.x_alpha], [0.5 * self.x_alpha, 0.25 * self.r_alpha2]])

    @property
    def stiffness_matrix(self):
        """K_s of equation (24) (real, undamped)."""
        return np.diag([self.omega_ratio**2, 0.25 * self.r_alpha2])

    @property
    def damped_stiffness_matrix(self):
        """K_s diag(1 + j g_h, 1 + j g_alpha): the complex stiffness used by the V-g method."""
        return self.stiffness_matrix * np.array([1.0 + 1j * self.damping_h, 1.0 + 1j * self.damping_alpha])

    def wind_off_frequencies(self):
        """Coupled natural frequencies omega/omega_alpha of (24) without aerodynamics: det(K_s - Omega^2 M_s) = 0.

        Ascending. (Not the uncoupled pair (omega_h/omega_alpha, 1): x_alpha couples plunge and pitch.)
        """
        return np.sqrt(eigh(self.stiffness_matrix, self.mass_matrix, eigvals_only=True))


#: The typical sections by name (core.conventions.SECTION_PRESETS, in that order).
PRESETS = {
    # Isogai's case A, as in the paper (equations.md, "Typical section")
    "isogai-a": TypicalSection(a=-2.0, x_alpha=1.8, r_alpha2=3.48, mu=60.0, omega_ratio=1.0),
    # Theodorsen validation section (equations.md, "Classical checks"; validation.md)
    "theodorsen-check": TypicalSection(a=-0.2, x_alpha=0.1, r_alpha2=0.24, mu=20.0, omega_ratio=0.4),
}


def qhat_from_coefficients(cl_h, cl_alpha, cm_h, cm_alpha):
    """Qhat of equation (31): [[-cl_h, -cl_alpha], [cm_h, cm_alpha]], shape (..., 2, 2).

    The coefficients must already be per unit h/c and per radian with motion and c_m about the elastic axis.
    """
    cl_h, cl_alpha, cm_h, cm_alpha = np.broadcast_arrays(*(np.asarray(v, dtype=complex)
                                                            for v in (cl_h, cl_alpha, cm_h, cm_alpha)))
    row0 = np.stack([-cl_h, -cl_alpha], axis=-1)
    row1 = np.stack([cm_h, cm_alpha], axis=-1)
    return np.stack([row0, row1], axis=-2)


def transfer_moment(cm, cl, x_from, x_to):
    """c_m of a given motion about x_to from c_m about x_from: cm_to = cm_from + (x_to - x_from) c_l.

    Lift (up) acting aft of a point is nose-down about it; lengths in chords, c_m = M/(q c^2).
    """
    return np.asarray(cm) + (x_to - x_from) * np.asarray(cl)


def transfer_pitch_axis(cl_h, cl_alpha, cm_h, cm_alpha, x_from, x_to):
    """Coefficients for motion and moment about x_to from those about x_from (chords from the leading edge).

    A point x moves down by h + alpha (x - x_p) (h down at the axis x_p, alpha nose-up). Hence pitch alpha about
    x_to equals pitch alpha about x_from plus a plunge h/c = alpha (x_from - x_to) of the point x_from. With
    d = x_from - x_to:
        cl_h'     = cl_h                                 cm_h'     = cm_h - d cl_h
        cl_alpha' = cl_alpha + d cl_h                    cm_alpha' = cm_alpha + d cm_h - d (cl_alpha + d cl_h)
    (the moments transferred by transfer_moment). Returns a dict cl_h, cl_alpha, cm_h, cm_alpha.
    """
    d = x_from - x_to
    cl_h, cl_alpha, cm_h, cm_alpha = (np.asarray(v, dtype=complex) for v in (cl_h, cl_alpha, cm_h, cm_alpha))
    cl_alpha_to = cl_alpha + d * cl_h
    return {
        "cl_h": cl_h.copy(),
        "cl_alpha": cl_alpha_to,
        "cm_h": transfer_moment(cm_h, cl_h, x_from, x_to),
        "cm_alpha": transfer_moment(cm_alpha + d * cm_h, cl_alpha_to, x_from, x_to),
    }


def theodorsen_qhat(section, omega_bar):
    """Qhat (31) of Theodorsen's flat plate about the section's elastic axis, shape (len(omega_bar), 2, 2)."""
    c = theodorsen_coefficients(np.atleast_1d(np.asarray(omega_bar, dtype=float)), x_p=section.elastic_axis)
    return qhat_from_coefficients(c["cl_h"], c["cl_alpha"], c["cm_h"], c["cm_alpha"])


@dataclass(frozen=True, eq=False)
class VgResult:
    """V-g flutter point and the tracked branches.

    reduced_velocity u_bar = V/(b omega_alpha); speed_index = u_bar / sqrt(mu); frequency_ratio = omega/omega_alpha;
    omega_bar: chord-based reduced frequency at flutter; flutter_branch: index of the fluttering branch (-1 and NaN
    values when g never crosses from negative to positive). Branch arrays, shape (2, n), share branch_omega_bar (n,),
    sorted by decreasing omega_bar (increasing speed); branch 0 starts as the lower-frequency mode; branch_z holds
    the tracked eigenvalues Z of (31).
    """

    reduced_velocity: float
    speed_index: float
    frequency_ratio: float
    omega_bar: float
    flutter_branch: int
    branch_omega_bar: np.ndarray
    branch_u_bar: np.ndarray
    branch_g: np.ndarray
    branch_frequency_ratio: np.ndarray
    branch_z: np.ndarray

    @property
    def found(self):
        """Whether g crosses from negative to positive on some branch (a flutter point was found)."""
        return self.flutter_branch >= 0


def vg_eigenvalues(section, omega_bar, qhat):
    """Eigenvalues Z of (31) at each omega_bar, shape (n, 2), unordered. qhat: (n, 2, 2) as in (31)."""
    wb = np.atleast_1d(np.asarray(omega_bar, dtype=float))
    q = np.asarray(qhat, dtype=complex).reshape(len(wb), 2, 2)
    a = section.mass_matrix[None] + (2.0 / (np.pi * section.mu * wb**2))[:, None, None] * q
    return np.linalg.eigvals(np.linalg.solve(section.damped_stiffness_matrix[None], a))


def _z_to_vg(z, omega_bar):
    """Omega = 1/sqrt(Re Z), g = Im Z / Re Z, u_bar = 2 Omega / omega_bar (NaN where Re Z <= 0)."""
    re = np.where(z.real > 0.0, z.real, np.nan)
    freq = 1.0 / np.sqrt(re)
    return 2.0 * freq / omega_bar, z.imag / re, freq


def _track(z):
    """Order the eigenvalue pairs z (n, 2) into two continuous branches (match each point to a linear prediction)."""
    out = np.empty_like(z)
    first = z[0]
    out[0] = first[np.argsort(-first.real)]  # larger Re Z = lower frequency first
    for i in range(1, len(z)):
        pred = out[i - 1] if i == 1 else 2.0 * out[i - 1] - out[i - 2]
        keep = abs(z[i, 0] - pred[0]) + abs(z[i, 1] - pred[1])
        swap = abs(z[i, 1] - pred[0]) + abs(z[i, 0] - pred[1])
        out[i] = z[i] if keep <= swap else z[i, ::-1]
    return out


def _local_interp(x, ys, i, x_star=None):
    """Cubic (or lower) Lagrange interpolation on up to 4 finite samples around the bracket [i, i+1].

    With x_star None: the root of ys[0] in the bracket; returns (x_star, [y(x_star) for y in ys[1:]]).
    """
    lo, hi = max(i - 1, 0), min(i + 3, len(x))
    idx = [j for j in range(lo, hi) if all(np.isfinite(y[j]) for y in ys)]
    deg = min(len(idx) - 1, 3)
    xs = x[idx]
    polys = [np.polynomial.Polynomial.fit(xs, y[idx], deg) for y in ys]
    if x_star is None:
        a, b = sorted((x[i], x[i + 1]))
        fa, fb = polys[0](a), polys[0](b)
        if fa * fb > 0.0:  # cubic inconsistent with the sign change: fall back to linear
            t = ys[0][i] / (ys[0][i] - ys[0][i + 1])
            x_star = x[i] + t * (x[i + 1] - x[i])
        else:
            x_star = brentq(polys[0], a, b, xtol=1e-14 * max(abs(a), 1.0))
    return x_star, [float(p(x_star)) for p in polys[1:]]


def _find_crossings(wb, u, g):
    """All (u_star, branch, i) where g crosses from < 0 to >= 0 between samples i and i+1 (wb decreasing).

    The direction is taken along the branch as omega_bar decreases (1/k increasing, the classical V-g sweep from
    the wind-off modes), not along u_bar: u_bar(omega_bar) need not be monotonic. Isogai's case A folds back
    (u_bar has a maximum just above the crossing, so g rises while u_bar falls); a criterion in u_bar would miss
    its flutter point, which a root locus (Jones' approximation of C(k)) confirms as the onset of instability.
    """
    found = []
    for b in range(2):
        for i in range(len(wb) - 1):
            u0, u1, g0, g1 = u[b, i], u[b, i + 1], g[b, i], g[b, i + 1]
            if not np.all(np.isfinite([u0, u1, g0, g1])):
                continue
            if g0 < 0.0 <= g1:
                t = g0 / (g0 - g1)
                found.append((u0 + t * (u1 - u0), b, i))
    return sorted(found)


def _vg_sampled(section, omega_bar, qhat):
    """vg_flutter, also returning the bracket index i (samples i, i+1 of the sorted grid; -1 if none)."""
    wb = np.asarray(omega_bar, dtype=float).ravel()
    q = np.asarray(qhat, dtype=complex)
    if q.shape != (len(wb), 2, 2):
        raise ValueError(f"vg_flutter: qhat must have shape ({len(wb)}, 2, 2), got {q.shape}")
    if len(wb) < 2 or np.any(wb <= 0.0) or not np.all(np.isfinite(wb)):
        raise ValueError("vg_flutter: omega_bar needs >= 2 finite positive values")
    order = np.argsort(-wb, kind="stable")
    wb, q = wb[order], q[order]
    z = _track(vg_eigenvalues(section, wb, q)).T  # (2, n)
    u, g, freq = _z_to_vg(z, wb[None])
    crossings = _find_crossings(wb, u, g)
    nan = float("nan")
    if not crossings:
        return VgResult(nan, nan, nan, nan, -1, wb, u, g, freq, z), -1
    _, b, i = crossings[0]
    w_star, (u_star, f_star) = _local_interp(wb, [g[b], u[b], freq[b]], i)
    return VgResult(u_star, u_star / np.sqrt(section.mu), f_star, w_star, b, wb, u, g, freq, z), i


def vg_flutter(section, omega_bar, qhat):
    """V-g flutter (31) from sampled aerodynamics.

    omega_bar: (n,) chord-based reduced frequencies (> 0, any order, sampled densely enough to track the branches);
    qhat: (n, 2, 2) complex, mapping [xi = h/c, alpha] to [-c_l, c_m], c_m about the elastic axis (e.g.
    qhat_from_coefficients). The branches are tracked over decreasing omega_bar; the flutter point is the lowest-u_bar
    crossing of g from negative to positive (along decreasing omega_bar, see _find_crossings), refined by cubic
    interpolation on the neighbouring samples.
    Returns a VgResult (NaN values and flutter_branch = -1 if there is no crossing).
    """
    return _vg_sampled(section, omega_bar, qhat)[0]


def vg_flutter_fn(section, qhat_fn, omega_lo, omega_hi, n=200, rtol=1e-6):
    """V-g flutter (31) with aerodynamics as a function; the crossing frequency is refined by Brent's method.

    qhat_fn(omega_bar array (m,)) -> (m, 2, 2) as in vg_flutter. The branches are first tracked on n log-spaced
    omega_bar in [omega_lo, omega_hi]; the bracketing interval of the lowest-speed g crossing is then solved for
    g(omega_bar) = 0 to a relative tolerance rtol in omega_bar, the branch being the eigenvalue nearest the
    interpolation of its neighbours. Returns a VgResult (branch arrays from the sampling).
    """
    if not 0.0 < omega_lo < omega_hi:
        raise ValueError("vg_flutter_fn: need 0 < omega_lo < omega_hi")
    return vg_flutter_refined(section, qhat_fn, np.geomspace(omega_lo, omega_hi, n), rtol)


def vg_flutter_refined(section, qhat_fn, omega_bar, rtol=1e-6):
    """vg_flutter on the samples ``omega_bar``, then the crossing frequency refined by Brent's method on
    qhat_fn (see vg_flutter_fn). Returns a VgResult (branch arrays from the sampling)."""
    wb = np.asarray(omega_bar, float).ravel()
    coarse, i = _vg_sampled(section, wb, qhat_fn(wb))
    if not coarse.found:
        return coarse
    b = coarse.flutter_branch
    w = coarse.branch_omega_bar  # decreasing
    w0, w1 = w[i], w[i + 1]
    z0, z1 = coarse.branch_z[b, i], coarse.branch_z[b, i + 1]

    def z_branch(x):
        zz = vg_eigenvalues(section, [x], qhat_fn(np.array([x])))[0]
        pred = z0 + (x - w0) / (w1 - w0) * (z1 - z0)
        return zz[np.argmin(abs(zz - pred))]

    def g_of(x):
        zb = z_branch(x)
        return zb.imag / zb.real

    if g_of(w0) * g_of(w1) > 0.0:  # no sign change on the re-evaluated branch: keep the interpolated value
        return coarse
    w_star = brentq(g_of, w1, w0, xtol=rtol * w1 * 1e-3, rtol=rtol)
    u_star, _, f_star = _z_to_vg(np.array([z_branch(w_star)]), w_star)
    u_star, f_star = float(u_star[0]), float(f_star[0])
    return VgResult(u_star, u_star / np.sqrt(section.mu), f_star, float(w_star), b, w, coarse.branch_u_bar,
                    coarse.branch_g, coarse.branch_frequency_ratio, coarse.branch_z)
