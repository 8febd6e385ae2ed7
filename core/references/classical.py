"""Classical unsteady flat-plate references: Theodorsen (M = 0) and a tabulated Possio solution (M = 0.5).

Conventions (the project's, docs/conventions.md):

- lengths in chords (c = 1), speeds in V, reduced frequency omega_bar = omega c / V, classical k = omega_bar / 2;
- time factor exp(+j omega t); coefficients are complex first-harmonic amplitudes per unit motion;
- plunge h positive DOWN, per unit h/c; pitch alpha nose-up, per radian, about the pitch axis x_p
  (chords from the leading edge; the plunge is the displacement of the point x_p);
- c_l positive up, c_l = L / (q c); c_m nose-up about x_p, c_m = M / (q c^2).

Every function here returns the four coefficients cl_h, cl_alpha, cm_h, cm_alpha in these conventions.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.special import hankel2

COEFFICIENTS = ("cl_h", "cl_alpha", "cm_h", "cm_alpha")
POSSIO_FILE = "possio_flat_plate_m05.txt"
POSSIO_MACH = 0.5
POSSIO_X_P = 0.25  # the table's moments and pitch are about the quarter chord


def theodorsen(k):
    """Theodorsen's function C(k) = H1(2)(k) / (H1(2)(k) + j H0(2)(k)), k = omega b / V = omega_bar / 2.

    (equations.md, "Classical checks": C(0.1) = 0.832 - 0.172j, C(0.5) = 0.598 - 0.151j, C(1.0) = 0.539 - 0.100j.)

    Vectorised over k >= 0 (real); C(0) = 1 (the limit k -> 0). Time factor exp(+j omega t), so Im C < 0.
    """
    k = np.asarray(k, dtype=float)
    if np.any(k < 0.0):
        raise ValueError("theodorsen: k must be >= 0")
    kk = np.where(k > 0.0, k, 1.0)  # placeholder where k == 0, replaced below
    h1 = hankel2(1, kk)
    h0 = hankel2(0, kk)
    return np.where(k > 0.0, h1 / (h1 + 1j * h0), 1.0 + 0.0j)


def theodorsen_coefficients(omega_bar, x_p=0.25):
    """Theodorsen flat-plate coefficients in the project conventions (apparent-mass terms included).

    Theodorsen (semichord b = c/2, axis at a = 2 x_p - 1 semichords aft of mid-chord, h down, alpha nose-up,
    L up, M nose-up about the axis, C = C(k), k = omega b / V):

        L = pi rho b^2 (h'' + V alpha' - b a alpha'')
            + 2 pi rho V b C [h' + V alpha + b (1/2 - a) alpha']
        M = pi rho b^2 [b a h'' - V b (1/2 - a) alpha' - b^2 (1/8 + a^2) alpha'']
            + 2 pi rho V b^2 (a + 1/2) C [h' + V alpha + b (1/2 - a) alpha']

    Harmonic motion h = c xi e^{j omega t} = 2 b xi e^{j omega t}, alpha e^{j omega t}; divide L by q c = rho V^2 b
    and M by q c^2 = 2 rho V^2 b^2:

        cl_h     = -2 pi k^2 + 4 pi j k C                      = -pi omega_bar^2 / 2 + 2 pi j omega_bar C
        cl_alpha = pi (j k + a k^2) + 2 pi C [1 + j k (1/2 - a)]
        cm_h     = -pi a k^2 + 2 pi j k (a + 1/2) C
        cm_alpha = (pi/2) [k^2 (1/8 + a^2) - j k (1/2 - a)] + pi (a + 1/2) C [1 + j k (1/2 - a)]

    Limits omega_bar -> 0: cl_alpha -> 2 pi, cm_alpha -> 2 pi (x_p - 1/4) (0 about the quarter chord),
    cl_h -> j omega_bar 2 pi (a downward plunge velocity h' is an angle of attack h'/V).

    omega_bar: chord-based reduced frequency (array); x_p: pitch axis in chords from the leading edge.
    Returns a dict of complex arrays cl_h, cl_alpha, cm_h, cm_alpha (same shape as omega_bar).
    """
    wb = np.asarray(omega_bar, dtype=float)
    k = 0.5 * wb
    a = 2.0 * x_p - 1.0
    c = theodorsen(k)
    w = 1.0 + 1j * k * (0.5 - a)  # circulatory downwash at the 3/4 chord per unit alpha (over V)
    pi = np.pi
    return {
        "cl_h": -2.0 * pi * k**2 + 4.0 * pi * 1j * k * c,
        "cl_alpha": pi * (1j * k + a * k**2) + 2.0 * pi * c * w,
        "cm_h": -pi * a * k**2 + 2.0 * pi * 1j * k * (a + 0.5) * c,
        "cm_alpha": 0.5 * pi * (k**2 * (0.125 + a**2) - 1j * k * (0.5 - a)) + pi * (a + 0.5) * c * w,
    }


def _possio_path(path=None):
    """The Possio table: ``path`` (a file, or a folder holding it) or the copy shipped in core/data."""
    if path is not None:
        p = Path(path)
        if p.is_dir():
            p = p / POSSIO_FILE
    else:
        p = Path(__file__).resolve().parents[1] / "data" / POSSIO_FILE
    if not p.is_file():
        raise FileNotFoundError(f"Possio table not found: {p}")
    return p


def possio_m05(path=None):
    """Read the M = 0.5 Possio flat-plate table and convert it to the project conventions.

    The file's conventions (its header): k = omega b / V; CL = L / (q 2b) (already per chord); CM = M / (q (2b)^2)
    about the quarter chord, nose-up (already per c^2); plunge h positive down per unit h/b; pitch per radian;
    time factor exp(+j omega t). Conversion: omega_bar = 2 k; per unit h/c = 2 x per unit h/b (cl_h, cm_h);
    the pitch columns are unchanged. The pitch axis stays the quarter chord (x_p = 0.25); transfer with
    core.typical_section.transfer_pitch_axis.

    Returns a dict: omega_bar (float array), cl_h, cl_alpha, cm_h, cm_alpha (complex arrays), mach, x_p.
    """
    rows = []
    for line in _possio_path(path).read_text().splitlines():
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        f = s.split()
        rows.append([float(f[0])] + [complex(v) for v in f[1:5]])
    if not rows:
        raise ValueError("possio_m05: the table has no data rows")
    t = np.array(rows, dtype=complex)
    return {
        "omega_bar": 2.0 * t[:, 0].real,
        "cl_h": 2.0 * t[:, 1],
        "cl_alpha": t[:, 2],
        "cm_h": 2.0 * t[:, 3],
        "cm_alpha": t[:, 4],
        "mach": POSSIO_MACH,
        "x_p": POSSIO_X_P,
    }


def interpolate_coefficients(table, omega_bar):
    """Coefficients of a tabulated set (e.g. possio_m05()) at omega_bar, inside the table's range only.

    Interpolates the ratio to Theodorsen's coefficients about the same axis (table["x_p"]) with a not-a-knot cubic
    spline in omega_bar and multiplies back: the ratio (a compressibility correction) is smoother than the
    coefficients themselves, whose apparent-mass and lag terms Theodorsen carries exactly. On the 5-point Possio
    table, the Isogai flutter speed index from this interpolation and from plain cubic splines of the coefficients
    (in omega_bar or log omega_bar) spread by 0.5%. Raises ValueError outside [min, max] of table["omega_bar"].
    """
    wt = np.asarray(table["omega_bar"], dtype=float)
    wb = np.asarray(omega_bar, dtype=float)
    if np.any(wb < wt.min() * (1 - 1e-12)) or np.any(wb > wt.max() * (1 + 1e-12)):
        raise ValueError(f"interpolate_coefficients: omega_bar outside the table range [{wt.min()}, {wt.max()}]")
    x_p = table.get("x_p", 0.25)
    t_tab = theodorsen_coefficients(wt, x_p)
    t_new = theodorsen_coefficients(wb, x_p)
    return {k: CubicSpline(wt, np.asarray(table[k]) / t_tab[k])(wb) * t_new[k] for k in COEFFICIENTS}
