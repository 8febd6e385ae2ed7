"""Classical references (Theodorsen, Possio M = 0.5) and the typical-section V-g flutter solver.

Independent values: docs/validation.md and docs/validation.md.
Conventions: omega_bar = omega c / V, h down per h/c, alpha nose-up per radian, c_m = M/(q c^2) about the axis.
"""
import dataclasses
import shutil

import numpy as np
import pytest
from numpy.polynomial import Polynomial

from eigenfoil.core.references import classical as ref
from eigenfoil.core.references import interpolate_coefficients, possio_m05, theodorsen, theodorsen_coefficients
from eigenfoil.core.typical_section import (PRESETS, TypicalSection, qhat_from_coefficients, theodorsen_qhat,
                                  transfer_moment, transfer_pitch_axis, vg_flutter, vg_flutter_fn)

KEYS = ref.COEFFICIENTS
BETA_05 = np.sqrt(1.0 - 0.5**2)


def rel(a, b):
    return abs(a - b) / abs(b)


# ---------------------------------------------------------------- Theodorsen

@pytest.mark.parametrize("k, expected", [(0.1, 0.8319 - 0.1723j), (0.5, 0.5979 - 0.1507j), (1.0, 0.5394 - 0.1003j)])
def test_theodorsen_function_values(k, expected):
    # validation.md gives 4 digits: tolerance half a unit of the last digit (+ rounding)
    assert abs(theodorsen(k) - expected) < 6e-5


def test_theodorsen_function_limits_and_vectorisation():
    k = np.array([0.0, 1e-9, 0.1, 50.0])
    c = theodorsen(k)
    assert c.shape == (4,)
    assert c[0] == 1.0
    assert abs(c[1] - 1.0) < 1e-6  # C -> 1 as k -> 0
    assert abs(c[3] - 0.5) < 5e-3  # C -> 1/2 as k -> infinity
    assert np.all(c[1:].imag < 0.0)  # exp(+j omega t): the lift lags
    with pytest.raises(ValueError):
        theodorsen(-0.1)


def test_theodorsen_coefficients_steady_limits():
    wb = 1e-6
    c = theodorsen_coefficients(wb, x_p=0.25)
    assert rel(c["cl_alpha"], 2 * np.pi) < 1e-4
    assert abs(c["cm_alpha"]) < 1e-4  # quarter chord: no steady moment
    assert rel(c["cl_h"] / (1j * wb), 2 * np.pi) < 1e-4  # downward plunge velocity = angle of attack
    assert c["cl_h"].imag > 0.0
    for x_p in (0.0, 0.4, 1.0, -0.5):  # steady moment about x_p: -(1/4 - x_p) 2 pi
        assert abs(theodorsen_coefficients(wb, x_p)["cm_alpha"] - 2 * np.pi * (x_p - 0.25)) < 1e-4


def test_theodorsen_coefficients_closed_form_at_quarter_chord():
    # independent special case a = -1/2: the circulatory moment vanishes, only apparent mass remains
    k = np.array([0.05, 0.3, 1.0])
    c = theodorsen_coefficients(2 * k, 0.25)
    C = theodorsen(k)
    np.testing.assert_allclose(c["cm_h"], np.pi / 2 * k**2, rtol=1e-12)
    np.testing.assert_allclose(c["cm_alpha"], np.pi / 2 * (3 / 8 * k**2 - 1j * k), rtol=1e-12)
    np.testing.assert_allclose(c["cl_h"], -2 * np.pi * k**2 + 4j * np.pi * k * C, rtol=1e-12)


@pytest.mark.parametrize("x_p", [0.0, 0.4, 0.75, -0.5])
def test_moment_transfer_of_plunge(x_p):
    # the same (plunge) motion: cm about x_p = cm about c/4 + (x_p - 1/4) c_l (lift aft of a point is nose-down)
    wb = np.linspace(0.05, 3.0, 7)
    q, p = theodorsen_coefficients(wb, 0.25), theodorsen_coefficients(wb, x_p)
    np.testing.assert_allclose(p["cl_h"], q["cl_h"], rtol=1e-12)
    np.testing.assert_allclose(p["cm_h"], q["cm_h"] + (x_p - 0.25) * q["cl_h"], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(transfer_moment(q["cm_h"], q["cl_h"], 0.25, x_p), p["cm_h"], rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("x_from, x_to", [(0.25, 0.4), (0.25, -0.5), (0.0, 1.0), (0.6, 0.1)])
def test_pitch_axis_transfer_against_direct_theodorsen(x_from, x_to):
    # pitch about x_to = pitch about x_from + plunge alpha (x_from - x_to) of x_from: all four coefficients
    wb = np.geomspace(0.01, 4.0, 9)
    src, direct = theodorsen_coefficients(wb, x_from), theodorsen_coefficients(wb, x_to)
    moved = transfer_pitch_axis(*(src[k] for k in KEYS), x_from, x_to)
    for key in KEYS:
        np.testing.assert_allclose(moved[key], direct[key], rtol=1e-11, atol=1e-12, err_msg=key)


# ---------------------------------------------------------------- Possio table

def test_possio_reads_and_converts():
    p = possio_m05()
    np.testing.assert_allclose(p["omega_bar"], [0.1, 0.2, 0.4, 1.0, 2.0])  # omega_bar = 2 k
    assert p["cl_h"][0] == 2 * (0.05225 + 0.31767j)  # per h/b -> per h/c
    assert p["cm_h"][4] == 2 * (0.96529 - 0.33247j)
    assert p["cl_alpha"][1] == 5.79004 - 0.64133j  # per radian: unchanged
    assert p["cm_alpha"][3] == 0.08059 - 1.00437j
    assert p["x_p"] == 0.25 and p["mach"] == 0.5


def test_possio_path_resolution(tmp_path):
    """The shipped table, a copy given as a file or as its folder, and a missing one (FileNotFoundError)."""
    src = ref._possio_path()
    shutil.copy(src, tmp_path / src.name)
    np.testing.assert_array_equal(possio_m05(tmp_path / src.name)["cl_alpha"], possio_m05()["cl_alpha"])
    np.testing.assert_array_equal(possio_m05(tmp_path)["cl_h"], possio_m05(src)["cl_h"])
    with pytest.raises(FileNotFoundError):
        possio_m05(tmp_path / "nowhere")


def test_possio_low_frequency_limits():
    p = possio_m05()
    wb, t = p["omega_bar"], theodorsen_coefficients(p["omega_bar"], 0.25)
    # At the lowest k (0.05) |cl_alpha| is 11% below 2 pi / beta: the unsteady lift deficiency is not small there,
    # as for Theodorsen (|C(0.05)| = 0.92). The steady limit shows in the ratio to Theodorsen, which tends to
    # 1/beta (Prandtl-Glauert): extrapolated linearly from the two lowest points its magnitude is within 0.7%
    # (phase -1.8 deg); test 3%.
    ratio = BETA_05 * p["cl_alpha"] / t["cl_alpha"]
    assert abs(abs(2 * ratio[0] - ratio[1]) - 1.0) < 0.03
    assert abs(ratio[0] - 1.0) < 0.06  # lowest point itself: 3.2% measured
    # quarter chord moment small: steady part 0.15% of the lift, pitch damping (Im, O(k)) 1.6%
    assert abs(p["cm_alpha"][0].real) < 0.005 * abs(p["cl_alpha"][0])
    assert abs(p["cm_alpha"][0]) < 0.02 * abs(p["cl_alpha"][0])
    # plunge lift = j omega_bar x pitch lift up to the O(k) pitch-rate term about c/4 (5.0% at k = 0.05) ...
    r = p["cl_h"] / (1j * wb * p["cl_alpha"])
    assert abs(r[0] - 1.0) < 0.06
    # ... and that deviation is Theodorsen's (1 - j k + ...), to 0.5%
    r_t = t["cl_h"] / (1j * wb * t["cl_alpha"])
    np.testing.assert_allclose(r[:2], r_t[:2], atol=5e-3)


def test_possio_interpolation_reproduces_nodes_and_refuses_extrapolation():
    p = possio_m05()
    c = interpolate_coefficients(p, p["omega_bar"])
    for key in KEYS:
        np.testing.assert_allclose(c[key], p[key], rtol=1e-12)
    with pytest.raises(ValueError):
        interpolate_coefficients(p, [0.05])


# ---------------------------------------------------------------- typical section

def test_section_matrices_and_presets():
    s = PRESETS["isogai-a"]
    assert s.elastic_axis == -0.5  # half a chord ahead of the leading edge
    np.testing.assert_array_equal(s.mass_matrix, [[1.0, 0.9], [0.9, 0.87]])
    np.testing.assert_array_equal(s.stiffness_matrix, [[1.0, 0.0], [0.0, 0.87]])
    t = PRESETS["theodorsen-check"]
    assert (t.a, t.x_alpha, t.r_alpha2, t.mu, t.omega_ratio) == (-0.2, 0.1, 0.24, 20.0, 0.4)
    assert t.elastic_axis == pytest.approx(0.4)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.mu = 1.0


@pytest.mark.parametrize("kwargs", [dict(mu=0.0), dict(r_alpha2=-1.0), dict(omega_ratio=0.0),
                                    dict(x_alpha=2.0), dict(damping_h=-0.1), dict(a=np.nan)])
def test_section_validation(kwargs):
    base = dict(a=-2.0, x_alpha=1.8, r_alpha2=3.48, mu=60.0, omega_ratio=1.0)
    with pytest.raises(ValueError):
        TypicalSection(**{**base, **kwargs})


def test_isogai_wind_off_frequencies():
    # validation.md: 0.7134 and 5.3377 omega_alpha are the COUPLED natural frequencies det(K_s - W^2 M_s) = 0,
    # not the uncoupled (omega_h, omega_alpha) = (1, 1). Closed form: W^2 = r/(r -+ x_alpha), r = sqrt(r_alpha2).
    f = PRESETS["isogai-a"].wind_off_frequencies()
    np.testing.assert_allclose(f, [0.7134, 5.3377], atol=6e-5)
    r = np.sqrt(3.48)
    np.testing.assert_allclose(f, np.sqrt([r / (r + 1.8), r / (r - 1.8)]), rtol=1e-12)


def test_qhat_stacking():
    q = qhat_from_coefficients([1.0, 2.0], 3.0 + 1j, [4.0, 5.0], 6.0)
    assert q.shape == (2, 2, 2)
    np.testing.assert_array_equal(q[1], [[-2.0, -3.0 - 1j], [5.0, 6.0]])


def test_vg_branches_start_at_wind_off_frequencies():
    s = PRESETS["isogai-a"]
    w = np.geomspace(0.1, 200.0, 200)
    # without aerodynamics the V-g branches are the wind-off modes, undamped
    r = vg_flutter(s, w, np.zeros((len(w), 2, 2)))
    np.testing.assert_allclose(r.branch_frequency_ratio, np.repeat(s.wind_off_frequencies()[:, None], len(w), 1),
                               rtol=1e-12)
    np.testing.assert_allclose(r.branch_g, 0.0, atol=1e-12)
    # omega_bar -> infinity is zero speed: the branches tend to the structural modes lowered by the apparent
    # (added) mass, a relative O(1/mu) effect (0.9% here); test 1.5%
    r = vg_flutter(s, w, theodorsen_qhat(s, w))
    f = r.branch_frequency_ratio[:, 0]
    np.testing.assert_allclose(f, s.wind_off_frequencies(), rtol=0.015)
    assert np.all(f < s.wind_off_frequencies())
    assert np.all(r.branch_g[:, 0] < 0.0)


@pytest.mark.parametrize("name, u_ref, f_ref", [("theodorsen-check", 2.184, 0.649),
                                                ("isogai-a", 2.373 * np.sqrt(60.0), 2.535)])
def test_vg_flutter_theodorsen(name, u_ref, f_ref):
    # validation.md, V-g with Theodorsen; tolerance 0.5%
    s = PRESETS[name]
    r = vg_flutter_fn(s, lambda w: theodorsen_qhat(s, w), 0.02, 5.0)
    assert rel(r.reduced_velocity, u_ref) < 5e-3
    assert rel(r.frequency_ratio, f_ref) < 5e-3
    assert r.speed_index == pytest.approx(r.reduced_velocity / np.sqrt(s.mu))
    assert r.frequency_ratio == pytest.approx(r.omega_bar * r.reduced_velocity / 2, rel=1e-6)
    # the sampled solver (interpolated crossing) agrees with the refined one
    w = np.geomspace(0.02, 5.0, 300)
    rs = vg_flutter(s, w, theodorsen_qhat(s, w))
    assert rel(rs.reduced_velocity, r.reduced_velocity) < 1e-5
    assert rs.flutter_branch == r.flutter_branch


def test_vg_structural_damping_shifts_to_g_equal_damping():
    # uniform hysteretic damping g_s: Z -> Z/(1 + j g_s), so flutter sits where the undamped branch has g = g_s
    s0 = PRESETS["theodorsen-check"]
    gs = 0.02
    s1 = dataclasses.replace(s0, damping_h=gs, damping_alpha=gs)
    r1 = vg_flutter_fn(s1, lambda w: theodorsen_qhat(s1, w), 0.02, 5.0)
    r0 = vg_flutter_fn(s0, lambda w: theodorsen_qhat(s0, w), 0.02, 5.0)
    w = np.linspace(r1.omega_bar - 0.02, r1.omega_bar + 0.02, 41)
    u0 = vg_flutter(s0, w, theodorsen_qhat(s0, w))
    b = r0.flutter_branch
    g = u0.branch_g[b]
    u_at_gs = np.interp(gs, g, u0.branch_u_bar[b]) if g[0] < g[-1] else np.interp(gs, g[::-1], u0.branch_u_bar[b][::-1])
    assert r1.reduced_velocity > r0.reduced_velocity
    assert rel(r1.reduced_velocity, u_at_gs) < 1e-3


def _jones_flutter_speed(s, u_lo, u_hi):
    """Root-locus flutter speed with R.T. Jones' rational approximation of C(k) (independent of the V-g method).

    Laplace variable s per structural time; the aerodynamic p = s b / V = s / u_bar replaces j k in Theodorsen.
    """
    a, pi = s.a, np.pi

    def max_growth(u):
        p = Polynomial([0.0, 1.0 / u])
        den = (p + 0.0455) * (p + 0.3)
        num = den - 0.165 * p * (p + 0.3) - 0.335 * p * (p + 0.0455)  # C = num / den
        w = 1 + p * (0.5 - a)
        cl_h = 2 * pi * p**2 * den + 4 * pi * p * num
        cl_a = pi * (p - a * p**2) * den + 2 * pi * num * w
        cm_h = pi * a * p**2 * den + 2 * pi * (a + 0.5) * p * num
        cm_a = 0.5 * pi * (-(0.125 + a * a) * p**2 - (0.5 - a) * p) * den + pi * (a + 0.5) * num * w
        q = [[-cl_h, -cl_a], [cm_h, cm_a]]
        m, k, lam = s.mass_matrix, s.stiffness_matrix, Polynomial([0.0, 1.0])
        d = [[(lam**2 * m[i, j] + k[i, j]) * den - u**2 / (2 * pi * s.mu) * q[i][j] for j in range(2)]
             for i in range(2)]
        r = (d[0][0] * d[1][1] - d[0][1] * d[1][0]).roots()
        return r[np.argmax(r.real)]

    for _ in range(40):
        u = 0.5 * (u_lo + u_hi)
        u_lo, u_hi = (u, u_hi) if max_growth(u).real < 0 else (u_lo, u)
    return u_hi, abs(max_growth(u_hi).imag)


@pytest.mark.parametrize("name", ["theodorsen-check", "isogai-a"])
def test_vg_flutter_agrees_with_root_locus(name):
    # Isogai A folds back in the V-g plot (u_bar peaks just above the crossing): the flutter point is the g crossing
    # along decreasing omega_bar. A root locus with Jones' C(k) (accurate to a few % in C) puts the onset of
    # instability there: speeds within 0.6% of V-g (Isogai +0.6%, theodorsen-check -0.6%), frequencies within
    # 3.2% (Isogai 2.617 vs 2.535: the onset frequency is the most sensitive to C(k)); tolerance 1.5% and 4%.
    s = PRESETS[name]
    r = vg_flutter_fn(s, lambda w: theodorsen_qhat(s, w), 0.02, 5.0)
    u_j, f_j = _jones_flutter_speed(s, 0.3 * r.reduced_velocity, 1.5 * r.reduced_velocity)
    assert rel(u_j, r.reduced_velocity) < 0.015
    assert rel(f_j, r.frequency_ratio) < 0.04


def test_vg_flutter_isogai_possio_m05():
    # validation.md: speed index 2.083 at M = 0.5. The crossing (omega_bar ~ 0.254) lies inside the table
    # (0.1 .. 2.0), so interpolation suffices. Table good to 0.5%; interpolation choices spread 0.5%: test 0.5%.
    s = PRESETS["isogai-a"]
    p = possio_m05()

    def qhat(w):
        c = transfer_pitch_axis(*(interpolate_coefficients(p, w)[k] for k in KEYS), p["x_p"], s.elastic_axis)
        return qhat_from_coefficients(*(c[k] for k in KEYS))

    r = vg_flutter_fn(s, qhat, p["omega_bar"][0], p["omega_bar"][-1], n=200)
    assert p["omega_bar"][0] < r.omega_bar < p["omega_bar"][-1]
    assert rel(r.speed_index, 2.083) < 5e-3
    # compressibility lowers the flat-plate flutter speed (M = 0: 2.373)
    assert r.speed_index < 2.373


def test_vg_input_validation():
    s = PRESETS["isogai-a"]
    with pytest.raises(ValueError):
        vg_flutter(s, [0.1, 0.2], np.zeros((3, 2, 2)))
    with pytest.raises(ValueError):
        vg_flutter(s, [0.0, 0.2], np.zeros((2, 2, 2)))
    with pytest.raises(ValueError):
        vg_flutter_fn(s, lambda w: theodorsen_qhat(s, w), 1.0, 0.5)


def test_vg_no_crossing_returns_nan():
    s = PRESETS["isogai-a"]
    w = np.geomspace(1.0, 10.0, 50)  # low speeds only: stable
    r = vg_flutter(s, w, theodorsen_qhat(s, w))
    assert not r.found and np.isnan(r.reduced_velocity)
    assert r.branch_u_bar.shape == (2, 50)
