"""Compressible flat plate in harmonic motion: Possio's integral equation solved by Glauert-series collocation.

An independent thin-airfoil reference (numpy and scipy only; no code shared with the full-potential solver).

Conventions (the project's, as core.references.theodorsen_coefficients): lengths in chords; omega_bar = omega c / V,
k = omega_bar / 2 = omega b / V (b = c/2); time factor exp(+j omega t); plunge h positive DOWN per unit h/c; pitch
alpha nose-up per radian about the axis x_p (chords from the leading edge; the plunge is that of x_p);
c_l = L / (q c) positive up; c_m = M / (q c^2) nose-up about x_p.
"""
from __future__ import annotations

import numpy as np
from scipy.special import hankel2

COEFFICIENTS = ("cl_h", "cl_alpha", "cm_h", "cm_alpha")
MAX_MACH = 0.95
_GL4_T, _GL4_W = np.polynomial.legendre.leggauss(4)
_GL4_T, _GL4_W = 0.5 * (_GL4_T + 1.0), 0.5 * _GL4_W  # on (0, 1)
_GL16_T, _GL16_W = np.polynomial.legendre.leggauss(16)
_GL16_T, _GL16_W = 0.5 * (_GL16_T + 1.0), 0.5 * _GL16_W


def _cumulative_hankel_fourier(y, sign, mach, y_c=0.5):
    """F(y) = int_0^y exp(sign j u) H0^(2)(M u) du for y >= 0 (any shape).

    For y <= y_c directly, with u = y t^5 and 16-point Gauss-Legendre in t (the substitution absorbs the logarithmic
    singularity of H0 at u = 0). Above y_c the values are sorted and F(y_c) is continued by 4-point Gauss-Legendre
    over the segments between consecutive values, summed cumulatively.
    """
    y = np.asarray(y, dtype=float)
    flat = y.ravel()

    def f(u):
        return np.exp(sign * 1j * u) * hankel2(0, mach * u)

    def from_zero(v):
        return v * ((f(v[:, None] * _GL16_T**5) * (5.0 * _GL16_T**4)) @ _GL16_W)

    out = np.empty(flat.shape, dtype=complex)
    low = flat <= y_c
    out[low] = from_zero(flat[low])
    high = np.flatnonzero(~low)
    if high.size:
        order = high[np.argsort(flat[high])]
        ys = np.concatenate([[y_c], flat[order]])
        dy = np.diff(ys)
        seg = dy * (f(ys[:-1, None] + dy[:, None] * _GL4_T) @ _GL4_W)
        out[order] = from_zero(np.array([y_c]))[0] + np.cumsum(seg)
    return out.reshape(y.shape)


def possio_kernel(x0, k, mach):
    """Possio's kernel K(x0) in semichords: w(x)/V = 1/(2 beta) int_{-1}^{1} dcp(xi) K(x - xi) dxi.

    dcp = (p_lower - p_upper)/q (lift positive), w the upward normal velocity, x0 = x - xi in semichords,
    k = omega b / V, beta^2 = 1 - M^2, time factor exp(+j omega t). With G(s) = -(j/4) H0^(2)(k M |s| / beta^2)
    (the 2-D Green's function of the convected Helmholtz operator on the axis):

        K(x0) = beta^2 exp(j k M^2 x0 / beta^2) [G'(x0) - j (k / beta^2) G(x0)]
                - k^2 exp(-j k x0) int_{-inf}^{x0} exp(j k s / beta^2) G(s) ds,

    the last integral being -(j/4)(beta^2/k) P(k x0 / beta^2), P(U) = int_{-inf}^{U} exp(j u) H0^(2)(M |u|) du,
    P(0) = 2 ln((1 + beta)/M) / (pi beta). Near x0 = 0: K = -beta^2 / (2 pi x0) + (j k / (2 pi)) ln|x0| + O(1).
    Steady (k = 0): K = -beta^2 / (2 pi x0). x0 must be nonzero; k > 0, 0 < M < 1.
    """
    x0 = np.asarray(x0, dtype=float)
    b2 = 1.0 - mach**2
    beta = np.sqrt(b2)
    z = k * mach * np.abs(x0) / b2
    g = -0.25j * hankel2(0, z)
    dg = 0.25j * k * mach / b2 * np.sign(x0) * hankel2(1, z)
    u = k * x0 / b2
    p = np.full(x0.shape, 2.0 * np.log((1.0 + beta) / mach) / (np.pi * beta), dtype=complex)
    pos = u >= 0.0
    p[pos] += _cumulative_hankel_fourier(u[pos], 1.0, mach)
    p[~pos] -= _cumulative_hankel_fourier(-u[~pos], -1.0, mach)
    return (b2 * np.exp(1j * k * mach**2 * x0 / b2) * (dg - 1j * k / b2 * g)
            + 0.25j * k * b2 * np.exp(-1j * k * x0) * p)


def _influence(k, mach, n, m):
    """Collocation matrix A (n x n): (2 beta w/V)(x_i) = sum_j A_ij a_j for dcp = a_0 cot(phi/2) + sum a_j sin(j phi).

    x = -cos(theta) (leading edge theta = 0), collocation at theta_i = (i - 1/2) pi / n. The Cauchy and logarithmic
    parts of the kernel are integrated analytically (Glauert integrals, ln|cos phi - cos theta| as a cosine series);
    the continuous remainder by the midpoint rule in phi on m points (m/n even, so no node meets a collocation point).
    """
    th = (np.arange(n) + 0.5) * np.pi / n
    ph = (np.arange(m) + 0.5) * np.pi / m
    j = np.arange(1, n)
    cauchy = np.empty((n, n))
    cauchy[:, 0] = 1.0
    cauchy[:, 1:] = -np.cos(np.outer(th, j))
    a = -0.5 * (1.0 - mach**2) * cauchy
    if k == 0.0:
        return a, th
    log = np.empty((n, n))
    log[:, 0] = -np.pi * np.log(2.0) - np.pi * np.cos(th)
    jm = np.maximum(j - 1, 1)
    low = np.where(j > 1, np.cos(np.outer(th, j - 1)) / jm, np.log(2.0))
    log[:, 1:] = 0.5 * np.pi * (np.cos(np.outer(th, j + 1)) / (j + 1) - low)
    x0 = np.cos(ph)[None, :] - np.cos(th)[:, None]
    rem = possio_kernel(x0, k, mach) + (1.0 - mach**2) / (2.0 * np.pi * x0) - 0.5j * k / np.pi * np.log(np.abs(x0))
    basis = np.empty((m, n))
    basis[:, 0] = 1.0 + np.cos(ph)
    basis[:, 1:] = np.sin(np.outer(ph, j)) * np.sin(ph)[:, None]
    return a + 0.5j * k / np.pi * log + (np.pi / m) * rem @ basis, th


def default_terms(k, mach):
    """Default number of Glauert terms: n = 12 + 2 ceil(k / beta^2) (k = omega b / V).

    The pressure jump oscillates along the chord with wavenumbers up to about k / (1 - M) per semichord; with this n
    (and m = 16 n) every coefficient is within 1e-5 (relative) of an n = 64 solution for omega_bar <= 4 and
    M <= 0.95 (measured on a grid of M = 0.3 ... 0.95, omega_bar = 0.5 ... 4).
    """
    return 12 + 2 * int(np.ceil(k / (1.0 - mach**2)))


def flat_plate_coefficients(mach, omega_bar, axis=0.25, n=None, m=None):
    """Unsteady compressible flat-plate coefficients (Possio), same conventions and layout as theodorsen_coefficients.

    Method: the pressure jump dcp = (p_lower - p_upper)/q of a flat plate in subsonic flow, harmonic motion
    exp(+j omega t), satisfies Possio's integral equation (see possio_kernel: the acceleration-potential doublet of
    the convected Helmholtz equation, Hankel functions H0^(2), H1^(2) of k M |x - xi| / beta^2). It is expanded in
    the Glauert series dcp = a_0 cot(phi/2) + sum_{j=1}^{n-1} a_j sin(j phi), x = -cos(phi) semichords (square-root
    leading-edge singularity, Kutta condition at the trailing edge), and collocated at n Chebyshev points. The
    Cauchy and logarithmic parts of the kernel are integrated analytically, the continuous remainder numerically
    (midpoint rule on m points in phi, default m = 16 n). Downwash per unit motion (x semichords from mid-chord,
    a = 2 axis - 1):
    plunge h/c: w/V = -2 j k; pitch: w/V = -(1 + j k (x - a)). Loads: c_l = (pi/2)(a_0 + a_1/2),
    c_m = -(1/4) int dcp (x - a) dx (nose-up about the axis, per c^2).

    mach: 0 < M <= 0.95 (scalar); omega_bar >= 0 (scalar or array; omega_bar = 0 is the steady solution, exactly
    cl_alpha = 2 pi / beta, cm_alpha = 2 pi (axis - 1/4) / beta, cl_h = cm_h = 0); axis: pitch axis in chords from
    the leading edge (any finite value); n >= 3 Glauert terms (default: default_terms(k, M) per frequency).
    Returns a dict of complex arrays cl_h, cl_alpha, cm_h, cm_alpha with the shape of omega_bar.

    Accuracy (measured in tests/test_flat_plate.py): omega_bar = 0 exact; at M = 0.01 within 7.2e-4 (relative, all
    coefficients, omega_bar <= 4) of Theodorsen, the difference being compressibility (9.4e-6 at M = 0.001); default n
    against 2 n within 2.6e-7 (M = 0.5) and 6.9e-8 (M = 0.85); against a 1/4-3/4 doublet-lattice solution of the same
    equation (Richardson, 100 and 200 panels) 1.5e-5 at M = 0.5, omega_bar = 2. The M = 0.5 table of
    core.references.possio_m05: lift within 0.02% for k <= 0.2 and 0.4% at k = 0.5; its k = 1 row is 4-7% off.
    Cost: about 10-60 ms per frequency on one core (more for large k / beta^2).
    """
    mach = float(mach)
    if not 0.0 < mach <= MAX_MACH:
        raise ValueError(f"flat_plate_coefficients: mach must be in (0, {MAX_MACH}], got {mach}")
    if not np.isfinite(axis):
        raise ValueError("flat_plate_coefficients: axis must be finite")
    if n is not None and (int(n) != n or n < 3):
        raise ValueError("flat_plate_coefficients: n must be an integer >= 3 (or None)")
    if m is not None and (n is None or int(m) != m or m < 2 * n or m % (2 * n)):
        raise ValueError("flat_plate_coefficients: m needs n and must be a positive multiple of 2 n")
    wb = np.asarray(omega_bar, dtype=float)
    if not np.all(np.isfinite(wb)) or np.any(wb < 0.0):
        raise ValueError("flat_plate_coefficients: omega_bar must be finite and >= 0")
    beta = np.sqrt(1.0 - mach**2)
    a_ax = 2.0 * axis - 1.0
    out = {key: np.empty(wb.shape, dtype=complex) for key in COEFFICIENTS}
    for idx, w in np.ndenumerate(wb):
        k = 0.5 * w
        nk = default_terms(k, mach) if n is None else int(n)
        a, th = _influence(k, mach, nk, 16 * nk if m is None else int(m))
        x = -np.cos(th)
        rhs = 2.0 * beta * np.stack([np.full(nk, -2j * k), -(1.0 + 1j * k * (x - a_ax))], axis=1)
        c = np.linalg.solve(a, rhs)  # (n, 2): plunge, pitch
        cl = 0.5 * np.pi * (c[0] + 0.5 * c[1])
        first = -0.5 * np.pi * c[0] - 0.25 * np.pi * c[2]  # int dcp x dx
        cm = -0.25 * (first - a_ax * 2.0 * cl)
        out["cl_h"][idx], out["cl_alpha"][idx] = cl
        out["cm_h"][idx], out["cm_alpha"][idx] = cm
    return out
