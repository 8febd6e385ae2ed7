"""Compressible flat plate (core.references.flat_plate, Possio's equation) and its Isogai case A flutter points.

Independent references: Theodorsen (core.references, M -> 0); the tabulated M = 0.5 Possio solution
(core/data/possio_flat_plate_m05.txt, read by core.references.possio_m05 in the project conventions); the steady
Prandtl-Glauert lift slope 2 pi / beta; a direct numerical integration of the doublet field behind the kernel; a
1/4-3/4 doublet-lattice solution of the same equation; the published Isogai case A flat-plate flutter speed indices
(M = 0 Theodorsen: 2.373 at omega/omega_alpha 2.535; M = 0.5 Possio: 2.083).
Conventions: omega_bar = omega c / V, h down per h/c, alpha nose-up per radian, c_m = M/(q c^2) about the axis.
"""
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import hankel2

from eigenfoil.core.references.flat_plate import COEFFICIENTS, flat_plate_coefficients, possio_kernel
from eigenfoil.core.references.flat_plate_flutter import flat_plate_flutter, flat_plate_qhat, isogai_flat_plate_boundary
from eigenfoil.core.references import possio_m05, theodorsen_coefficients
from eigenfoil.core.typical_section import PRESETS, theodorsen_qhat, transfer_pitch_axis, vg_flutter_refined

OMEGAS = np.array([0.02, 0.1, 0.3, 1.0, 2.0, 4.0])


def max_rel(c, ref, keys=COEFFICIENTS):
    return max(np.max(np.abs(np.asarray(c[k]) / np.asarray(ref[k]) - 1.0)) for k in keys)


# ---------------------------------------------------------------- limits

@pytest.mark.parametrize("mach", [0.01, 0.3, 0.5, 0.8, 0.9])
def test_steady_limit_is_prandtl_glauert(mach):
    beta = np.sqrt(1.0 - mach**2)
    for axis in (0.25, 0.0, 0.6, -0.5):
        c = flat_plate_coefficients(mach, 0.0, axis)
        assert c["cl_alpha"] == pytest.approx(2 * np.pi / beta, rel=1e-12)
        assert c["cm_alpha"] == pytest.approx(2 * np.pi * (axis - 0.25) / beta, rel=1e-12, abs=1e-12)
        assert c["cl_h"] == 0.0 and c["cm_h"] == 0.0
    # omega_bar -> 0 is continuous: at omega_bar = 1e-6 cl_alpha is off 2 pi / beta by 6.6e-6 (M = 0.01) ...
    # 3.6e-5 (M = 0.9) (the unsteady correction is O(k ln k)); plunge lift = j omega_bar cl_alpha to 5e-7
    # (h'/V is an angle of attack); test 1e-4 and 1e-5
    w = 1e-6
    c = flat_plate_coefficients(mach, w)
    assert abs(c["cl_alpha"] * beta / (2 * np.pi) - 1) < 1e-4
    assert abs(c["cl_h"] / (1j * w * c["cl_alpha"]) - 1) < 1e-5


@pytest.mark.parametrize("axis", [0.25, 0.4, -0.5])
def test_theodorsen_limit(axis):
    # M = 0.01, omega_bar 0.02 .. 4, all four coefficients: measured max 7.2e-4 relative over the three axes
    # (at omega_bar = 4; 0.5e-4 .. 1.5e-4 for omega_bar <= 1). The residual is compressibility, O(M^2): 9.4e-6 at
    # M = 0.001. Test 0.5% and 3e-5.
    t = theodorsen_coefficients(OMEGAS, axis)
    assert max_rel(flat_plate_coefficients(0.01, OMEGAS, axis), t) < 5e-3
    assert max_rel(flat_plate_coefficients(0.001, OMEGAS, axis), t) < 3e-5


def test_pitch_axis_and_layout_match_theodorsen_coefficients():
    # interchangeable with theodorsen_coefficients: same keys, shapes, and the same pitch-axis transfer
    w = np.array([[0.0, 0.5, 1.0], [2.0, 3.0, 4.0]])
    c, t = flat_plate_coefficients(0.6, w, 0.25), theodorsen_coefficients(w, 0.25)
    assert set(c) == set(t) == set(COEFFICIENTS)
    assert all(c[k].shape == w.shape and np.iscomplexobj(c[k]) for k in c)
    assert flat_plate_coefficients(0.6, 1.0)["cl_h"].shape == ()
    moved = transfer_pitch_axis(*(c[k] for k in COEFFICIENTS), 0.25, -0.5)
    direct = flat_plate_coefficients(0.6, w, -0.5)
    for k in COEFFICIENTS:
        np.testing.assert_allclose(direct[k], moved[k], rtol=1e-10, atol=1e-12, err_msg=k)


# ---------------------------------------------------------------- the published M = 0.5 table

def test_possio_table_m05():
    """Per coefficient relative difference to the table (k = omega b / V; per h/b and CM about c/4 in the file,
    converted by possio_m05), measured:

        k      cl_h     cl_alpha  cm_h     cm_alpha
        0.05   0.009%   0.008%    0.34%    0.15%
        0.10   0.015%   0.015%    0.24%    0.14%
        0.20   0.019%   0.017%    0.24%    0.14%
        0.50   0.40%     0.37%    1.22%    0.71%     (moment differences: 0.15% of |cl_h|, 0.14% of |cl_alpha|)
        1.00   4.7%      4.0%     7.4%     4.3%

    (The table's 5 significant digits: at k <= 0.2 the moments are small, and 0.34% of cm_h at k = 0.05 is two
    units of its last digit.) The k = 1.0 row is not used: there the table is off, not this solution, which is
    converged (n vs 2n), agrees with a doublet-lattice solution of the same equation at that point (extrapolated
    1.5e-5, and 200 panels alone within 0.45%: test_doublet_lattice_cross_check), and whose kernel agrees with a
    direct integration of the doublet field (test_kernel_against_direct_integration). Tests: k <= 0.2 all 0.5%;
    k = 0.5 lift 0.5%, moments 1.5%.
    """
    p = possio_m05()
    c = flat_plate_coefficients(p["mach"], p["omega_bar"], p["x_p"])
    k = p["omega_bar"] / 2
    rel = {key: np.abs(c[key] / p[key] - 1) for key in COEFFICIENTS}
    low, mid = k <= 0.2 + 1e-12, np.isclose(k, 0.5)
    for key in COEFFICIENTS:
        assert np.all(rel[key][low] < 5e-3), (key, rel[key])
    assert rel["cl_h"][mid] < 5e-3 and rel["cl_alpha"][mid] < 5e-3
    assert rel["cm_h"][mid] < 1.5e-2 and rel["cm_alpha"][mid] < 1.5e-2


# ---------------------------------------------------------------- numerical checks

@pytest.mark.parametrize("mach", [0.5, 0.85])
def test_convergence_n_vs_2n(mach):
    # default n (12 + 2 ceil(k / beta^2)) against twice that: measured <= 2.6e-7 (M 0.5), 6.9e-8 (M 0.85)
    w = np.array([0.1, 1.0, 4.0])
    c = flat_plate_coefficients(mach, w)
    fine = {key: np.empty(3, complex) for key in COEFFICIENTS}
    for i, wi in enumerate(w):
        n = 2 * (12 + 2 * int(np.ceil(0.5 * wi / (1 - mach**2))))
        for key, v in flat_plate_coefficients(mach, wi, n=n).items():
            fine[key][i] = v
    assert max_rel(c, fine) < 2e-5
    # n and the quadrature separately: n = 12 vs 24 at M = 0.5 (measured 8.9e-7), m = 16 n vs 32 n (3.7e-7)
    if mach == 0.5:
        assert max_rel(flat_plate_coefficients(mach, w, n=12), flat_plate_coefficients(mach, w, n=24)) < 1e-5
        assert max_rel(flat_plate_coefficients(mach, w, n=16),
                       flat_plate_coefficients(mach, w, n=16, m=512)) < 1e-5


def test_kernel_against_direct_integration():
    """possio_kernel from the field of a pressure doublet, integrated numerically (no closed form of the wake term).

    A unit jump of psi = p/rho at xi = 0 (semichords, V = b = 1): psi = exp(j lambda x) D(x, z) / beta with
    D = -(j kappa/4) H1^(2)(kappa r) z / r, r^2 = x^2/beta^2 + z^2, kappa = k M / beta, lambda = k M^2 / beta^2; the
    z-momentum equation (j k + d/dx) w = -psi_z gives w(x, z) = -int_{-inf}^{x} exp(-j k (x - s)) psi_z(s, z) ds,
    and the kernel is w = -K / beta as z -> 0 (error O(z): linear extrapolation from z = 1e-3 and 5e-4).
    Measured at M = 0.5, k = 1, x0 = -0.5, 0.5, 1.5: 2.3e-6, 5.7e-7, 1.1e-5 relative; test 5e-5.
    """
    mach, k = 0.5, 1.0
    b2 = 1 - mach**2
    beta, kap, lam = np.sqrt(b2), k * mach / np.sqrt(b2), k * mach**2 / b2

    def psi_z(s, z):
        r = np.sqrt(s * s / b2 + z * z)
        h0, h1 = hankel2(0, kap * r), hankel2(1, kap * r)
        f = -0.25j * kap * h1 / r
        fp = -0.25j * kap * (kap * (h0 - h1 / (kap * r)) / r - h1 / r**2)
        return np.exp(1j * lam * s) * (f + fp * z * z / r) / beta

    def cquad(f, a, b, weight=None, **kw):  # complex f; weight "cos"/"sin" on [a, inf) (QAWF)
        opts = dict(weight=weight, limlst=200, **kw) if weight else dict(limit=800, **kw)
        return quad(lambda s: f(s).real, a, b, **opts)[0] + 1j * quad(lambda s: f(s).imag, a, b, **opts)[0]

    def w_over_minus(x, z, t=5.0):
        pts = [p for p in (-10 * z, 0.0, 10 * z) if -t < p < x] or None
        near = cquad(lambda s: np.exp(-1j * k * (x - s)) * psi_z(s, z), -t, x, points=pts)
        # s = -u < -t: integrand amplitude(u) exp(-j om u), the amplitude slowly varying
        om = k + lam + kap / beta

        def amp(u):
            return np.exp(-1j * k * (x + u)) * psi_z(-u, z) * np.exp(1j * om * u)

        cos, sin = cquad(amp, t, np.inf, "cos", wvar=om), cquad(amp, t, np.inf, "sin", wvar=om)
        return near + cos - 1j * sin

    for x0 in (-0.5, 0.5, 1.5):
        direct = 2 * w_over_minus(x0, 5e-4) - w_over_minus(x0, 1e-3)
        kern = possio_kernel(np.array([x0]), k, mach)[0] / beta
        assert abs(direct / kern - 1) < 5e-5, x0


def test_doublet_lattice_cross_check():
    # the same kernel solved by the 1/4-3/4 doublet lattice (N uniform panels, O(1/N)): Richardson from N = 100 and
    # 200 against the Glauert collocation at M = 0.5, omega_bar = 2 (the table's k = 1 row): measured 1.2e-5 ..
    # 1.5e-5 (N = 200 alone: 0.32% .. 0.45%); test 1e-4
    mach, k, a = 0.5, 1.0, -0.5
    beta = np.sqrt(1 - mach**2)
    res = []
    for n in (100, 200):
        e = np.linspace(-1, 1, n + 1)
        dx = 2 / n
        xi, xc = e[:-1] + dx / 4, e[:-1] + 3 * dx / 4
        mat = possio_kernel(xc[:, None] - xi[None, :], k, mach) * dx / (2 * beta)
        d = np.linalg.solve(mat, np.stack([np.full(n, -2j * k), -(1 + 1j * k * (xc - a))], 1))
        res.append(np.concatenate([0.5 * dx * d.sum(0), -0.25 * dx * ((xi - a)[:, None] * d).sum(0)]))
    dlm = 2 * res[1] - res[0]
    c = flat_plate_coefficients(mach, 2 * k, 0.25)
    ours = np.array([c["cl_h"], c["cl_alpha"], c["cm_h"], c["cm_alpha"]])
    np.testing.assert_allclose(dlm, ours, rtol=1e-4)


def test_input_validation():
    for mach in (0.0, -0.1, 1.0, 0.99, np.nan):
        with pytest.raises(ValueError, match="mach"):
            flat_plate_coefficients(mach, 0.5)
    for w in (-0.1, np.nan, [0.5, np.inf]):
        with pytest.raises(ValueError, match="omega_bar"):
            flat_plate_coefficients(0.5, w)
    with pytest.raises(ValueError, match="axis"):
        flat_plate_coefficients(0.5, 0.5, axis=np.nan)
    with pytest.raises(ValueError, match="n must"):
        flat_plate_coefficients(0.5, 0.5, n=2)
    with pytest.raises(ValueError, match="m needs"):
        flat_plate_coefficients(0.5, 0.5, n=10, m=30)


# ---------------------------------------------------------------- Isogai case A

def test_isogai_flutter_low_mach_and_m05():
    # published: M = 0 (Theodorsen) 2.373 at omega/omega_alpha 2.535; M = 0.5 (Possio) 2.083.
    # Measured: M = 0.01: 2.3726 at 2.5345 (Theodorsen V-g on the same samples: 2.3727, 2.5348); M = 0.5: 2.0812
    # (-0.09%) at 2.0509. Test 1% against the published values, 1e-3 against Theodorsen's V-g at M = 0.01.
    s = PRESETS["isogai-a"]
    low, m05 = flat_plate_flutter(0.01), flat_plate_flutter(0.5)
    th = vg_flutter_refined(s, lambda w: theodorsen_qhat(s, w), np.geomspace(0.05, 3.0, 40))
    assert low.found and m05.found
    assert abs(low.speed_index / 2.373 - 1) < 0.01
    assert abs(low.frequency_ratio / 2.535 - 1) < 0.01
    assert abs(low.speed_index / th.speed_index - 1) < 1e-3
    assert abs(low.frequency_ratio / th.frequency_ratio - 1) < 1e-3
    assert abs(m05.speed_index / 2.083 - 1) < 0.01
    # the qhat is the theodorsen_qhat layout
    w = np.array([0.2, 1.0])
    np.testing.assert_allclose(flat_plate_qhat(s, 0.001, w), theodorsen_qhat(s, w), rtol=1e-4)


def test_isogai_boundary_decreases_with_mach():
    # compressibility lowers the flat-plate flutter speed and frequency monotonically over M = 0.3 .. 0.85
    b = isogai_flat_plate_boundary()
    assert np.all(np.isfinite(b["speed_index"]))
    assert np.all(np.diff(b["speed_index"]) < 0) and np.all(np.diff(b["frequency_ratio"]) < 0)
    np.testing.assert_allclose(b["reduced_velocity"], b["speed_index"] * np.sqrt(PRESETS["isogai-a"].mu))
    np.testing.assert_allclose(b["omega_bar"], 2 * b["frequency_ratio"] / b["reduced_velocity"], rtol=1e-6)
