"""Tests for core.geometry against independent references (lengths in chords).

References: the NACA 4-digit formula re-implemented here (Abbott & von Doenhoff
sec. 6.4), the raw numbers of the bundled data files read with np.loadtxt, and
the NACA TR-903 64A010 ordinates.
"""

import dataclasses
import math
from importlib import resources

import numpy as np
import pytest

from eigenfoil.core.conventions import Note
from eigenfoil.core import geometry
from eigenfoil.core.geometry import (
    Airfoil,
    AirfoilError,
    load_airfoil,
    naca4,
    read_coordinates,
    resample,
)

TWO_PI = 2.0 * math.pi


# ----------------------------------------------------------------------------- helpers


def naca_reference(code, n_side=161, closed=False):
    """Independent NACA 4-digit points (Selig order), cosine-spaced mean-line stations."""
    m, p, tau = int(code[0]) / 100, int(code[1]) / 10, int(code[2:]) / 100
    beta = np.linspace(0.0, math.pi, n_side)
    xc = 0.5 * (1.0 - np.cos(beta))  # LE -> TE
    a4 = -0.1036 if closed else -0.1015
    yt = 5 * tau * (0.2969 * np.sqrt(xc) - 0.1260 * xc - 0.3516 * xc**2 + 0.2843 * xc**3 + a4 * xc**4)
    if m:
        yc = np.where(xc < p, m / p**2 * (2 * p * xc - xc**2),
                      m / (1 - p) ** 2 * ((1 - 2 * p) + 2 * p * xc - xc**2))
        dyc = np.where(xc < p, 2 * m / p**2 * (p - xc), 2 * m / (1 - p) ** 2 * (p - xc))
    else:
        yc = dyc = np.zeros_like(xc)
    th = np.arctan(dyc)
    xu, yu = xc - yt * np.sin(th), yc + yt * np.cos(th)
    xl, yl = xc + yt * np.sin(th), yc - yt * np.cos(th)
    return np.r_[xu[::-1], xl[1:]], np.r_[yu[::-1], yl[1:]]


def write_selig(path, x, y, title="test airfoil"):
    with open(path, "w") as f:
        if title:
            f.write(title + "\n")
        for xi, yi in zip(x, y):
            f.write(f"{xi: .12f} {yi: .12f}\n")
    return path


def write_lednicer(path, x, y, i_le, title="test airfoil lednicer"):
    upper = np.c_[x[i_le::-1], y[i_le::-1]]
    lower = np.c_[x[i_le:], y[i_le:]]
    with open(path, "w") as f:
        f.write(f"{title}\n  {len(upper)}.  {len(lower)}.\n\n")
        f.writelines(f"{a: .12f} {b: .12f}\n" for a, b in upper)
        f.write("\n")
        f.writelines(f"{a: .12f} {b: .12f}\n" for a, b in lower)
    return path


def t_of_x(x, upper):
    """Parameter t with x = 0.5(1 + cos t) on the given side."""
    tu = 2.0 * np.arccos(np.sqrt(np.clip(x, 0.0, 1.0)))
    return np.where(upper, tu, TWO_PI - tu)


def raw_datafile(name):
    with resources.as_file(resources.files("core").joinpath("data", name)) as p:
        return np.loadtxt(p, comments="#")


def assert_one_line_error(excinfo, *fragments):
    msg = str(excinfo.value)
    assert isinstance(excinfo.value, AirfoilError) and isinstance(excinfo.value, ValueError)
    assert msg and "\n" not in msg, msg
    for frag in fragments:
        assert frag.lower() in msg.lower(), (frag, msg)


# ----------------------------------------------------------------------------- NACA


def test_naca0012_max_thickness():
    foil = naca4("0012")
    assert foil.name == "NACA 0012"
    t = np.linspace(0.0, math.pi, 100001)
    xu, yu = foil.surface(t)
    xl, yl = foil.surface(TWO_PI - t)
    np.testing.assert_allclose(xu, xl, atol=1e-15)
    thick = yu - yl
    k = np.argmax(thick)
    assert abs(thick[k] - 0.12) < 1e-4
    assert abs(xu[k] - 0.30) < 2e-3
    # exactly at x = 0.30
    _, y30 = foil.surface(t_of_x(np.array([0.3, 0.3]), np.array([True, False])))
    assert abs(y30[0] - y30[1] - 0.12) < 1e-4


def test_naca0012_te_thickness_open_and_closed():
    expected = 2 * 5 * 0.12 * (0.2969 - 0.1260 - 0.3516 + 0.2843 - 0.1015)  # yt(1), both sides
    assert abs(expected - 0.00252) < 1e-12
    assert naca4("0012").te_thickness == pytest.approx(expected, abs=1e-12)
    closed = naca4("0012", closed_te=True)
    assert closed.te_thickness < 1e-12
    assert "closed" in closed.name.lower()


@pytest.mark.parametrize("code,closed", [("0012", False), ("2412", False), ("4415", True)])
def test_naca_surface_matches_independent_formula(code, closed):
    xr, yr = naca_reference(code, n_side=201, closed=closed)
    beta = np.linspace(0.0, math.pi, 201)
    t = np.r_[beta, math.pi + beta[1:]]  # mean-line station 0.5(1+cos t) = reference stations
    xs, ys = naca4(code, closed_te=closed).surface(t)
    np.testing.assert_allclose(xs, xr, atol=1e-12)
    np.testing.assert_allclose(ys, yr, atol=1e-12)


def test_naca2412_camber():
    foil = naca4("2412")
    t = np.linspace(0.0, math.pi, 200001)
    xu, yu = foil.surface(t)
    xl, yl = foil.surface(TWO_PI - t)
    camber = 0.5 * (np.interp(0.4, xu[::-1], yu[::-1]) + np.interp(0.4, xl[::-1], yl[::-1]))
    assert abs(camber - 0.02) < 1e-5
    # the stored points are the TE midpoint at (1, 0) and the mean-line nose at (0, 0)
    assert foil.x[foil.le_index] == 0.0 and foil.y[foil.le_index] == 0.0
    assert abs(0.5 * (foil.x[0] + foil.x[-1]) - 1.0) < 1e-15
    assert abs(0.5 * (foil.y[0] + foil.y[-1])) < 1e-15


@pytest.mark.parametrize("code", ["12", "00a2", "00120", "0000", "2012", ""])
def test_naca4_bad_code(code):
    with pytest.raises(AirfoilError) as excinfo:
        naca4(code)
    assert_one_line_error(excinfo, "naca")


def test_airfoil_is_frozen_and_readonly():
    foil = naca4("0012", n=41)
    with pytest.raises(dataclasses.FrozenInstanceError):
        foil.name = "x"
    with pytest.raises(ValueError):
        foil.x[3] = 0.5
    assert foil.x.size == 41


# ----------------------------------------------------------------------------- NACA 64A010 data files


def test_naca64a010_thickness_and_interpolation():
    foil = load_airfoil("naca64a010")
    raw = raw_datafile("naca64a010.dat")
    np.testing.assert_array_equal(foil.x, raw[:, 0])  # file is already normalised
    np.testing.assert_array_equal(foil.y, raw[:, 1])

    t = np.linspace(0.0, math.pi, 20001)
    _, yu = foil.surface(t)
    _, yl = foil.surface(TWO_PI - t)
    assert abs(np.max(yu - yl) - 0.100) < 1e-3

    upper = np.arange(raw.shape[0]) <= np.argmin(raw[:, 0])
    xs, ys = foil.surface(t_of_x(raw[:, 0], upper))
    np.testing.assert_allclose(xs, raw[:, 0], atol=1e-9)
    np.testing.assert_allclose(ys, raw[:, 1], atol=1e-9)


def test_naca64a010_resampled_has_no_wiggles():
    foil = load_airfoil("NACA64A010")
    n = 2048
    x, y, t = resample(foil, n)
    assert np.all(np.diff(x[: n // 2 + 1]) < 0)  # upper: TE -> LE
    assert np.all(np.diff(x[n // 2 :]) > 0)  # lower: LE -> TE
    # discrete turning (cross product of successive chords) is positive (convex) near the LE
    px, py = np.r_[x, x[0]], np.r_[y, y[0]]
    dx, dy = np.diff(px), np.diff(py)
    turn = dx[:-1] * dy[1:] - dy[:-1] * dx[1:]  # at points 1..n-1
    near_le = x[1:] < 0.1
    assert near_le.sum() > 200
    assert np.all(turn[near_le] > 0)


def test_naca64a010_against_tr903():
    data = load_airfoil("naca64a010")
    tr = load_airfoil("naca64a010-tr903")
    raw = raw_datafile("naca64a010_tr903.dat")
    upper = np.arange(raw.shape[0]) <= np.argmin(raw[:, 0])
    inner = (raw[:, 0] > 0.0) & (raw[:, 0] < 1.0)
    xs, ys = data.surface(t_of_x(raw[inner, 0], upper[inner]))
    np.testing.assert_allclose(xs, raw[inner, 0], atol=1e-12)
    assert np.max(np.abs(ys - raw[inner, 1])) < 2e-4
    # the TE differs by construction: closed set vs open TR-903 (+/-0.00021)
    assert data.te_thickness < 1e-12
    assert tr.te_thickness == pytest.approx(0.00042, abs=1e-9)


# ----------------------------------------------------------------------------- file formats


def test_selig_and_lednicer_round_trip(tmp_path):
    x, y = naca_reference("0012", n_side=161)
    i_le = 160
    selig = read_coordinates(write_selig(tmp_path / "n0012_selig.dat", x, y, title="NACA 0012 selig"))
    led = read_coordinates(write_lednicer(tmp_path / "n0012_led.dat", x, y, i_le))
    assert selig.name == "NACA 0012 selig"
    assert led.x.size == x.size  # shared LE point written once
    ref = naca4("0012")
    t = np.linspace(0.0, TWO_PI, 20001)
    xr, yr = ref.surface(t)
    for foil in (selig, led):
        xs, ys = foil.surface(t)
        np.testing.assert_allclose(xs, xr, atol=1e-12)
        assert np.max(np.abs(ys - yr)) < 1e-6


def test_selig_without_title_and_with_comments(tmp_path):
    x, y = naca_reference("0012", n_side=41)
    p = tmp_path / "plain.dat"
    with open(p, "w") as f:
        f.write("# a comment\n\n")
        for xi, yi in zip(x, y):
            f.write(f"{xi:.12f}, {yi:.12f}   # inline\n")
    foil = read_coordinates(p)
    assert foil.name == "plain"
    assert read_coordinates(p, name="custom").name == "custom"
    np.testing.assert_allclose(foil.y, y, atol=1e-12)


def test_reversed_orientation(tmp_path):
    x, y = naca_reference("2412", n_side=81)
    fwd = read_coordinates(write_selig(tmp_path / "fwd.dat", x, y))
    rev = read_coordinates(write_selig(tmp_path / "rev.dat", x[::-1], y[::-1]))
    np.testing.assert_allclose(rev.x, fwd.x, atol=1e-14)
    np.testing.assert_allclose(rev.y, fwd.y, atol=1e-14)
    _, yy = rev.surface(np.array([t_of_x(0.4, True), t_of_x(0.4, False)]))
    assert yy[0] > 0.05 and yy[1] < 0.0  # upper surface first
    # open, cambered TE: the base is not normal to the chord; t = 0 / 2*pi hit the corners
    assert rev.x[0] != rev.x[-1]
    xe, ye = rev.surface(np.array([0.0, TWO_PI]))
    np.testing.assert_allclose(xe, rev.x[[0, -1]], atol=1e-15)
    np.testing.assert_allclose(ye, rev.y[[0, -1]], atol=1e-15)


def test_unnormalised_file(tmp_path):
    x, y = naca_reference("0012", n_side=81)
    a = math.radians(3.0)
    xt = 2.0 * (math.cos(a) * x - math.sin(a) * y) + 0.37
    yt = 2.0 * (math.sin(a) * x + math.cos(a) * y) - 1.25
    with pytest.warns(Note, match=r"at 3\.00 deg to the file's x axis"):  # turned onto the x axis: said (issue 38)
        foil = read_coordinates(write_selig(tmp_path / "moved.dat", xt, yt, title=None))
    # reference: the file's own (12-decimal) points are x, y up to 5e-13 after the inverse map
    np.testing.assert_allclose(foil.x, x, atol=1e-9)
    np.testing.assert_allclose(foil.y, y, atol=1e-9)
    assert foil.x[foil.le_index] == 0.0 and foil.y[foil.le_index] == 0.0

    # cambered: transformed file normalises to the same contour as the untransformed one
    x2, y2 = naca_reference("2412", n_side=81)
    xt2 = 2.0 * (math.cos(a) * x2 - math.sin(a) * y2) + 0.37
    yt2 = 2.0 * (math.sin(a) * x2 + math.cos(a) * y2) - 1.25
    with pytest.warns(Note, match=r"at 3\.00 deg"):
        moved = read_coordinates(write_selig(tmp_path / "moved2412.dat", xt2, yt2))
    plain = read_coordinates(write_selig(tmp_path / "plain2412.dat", x2, y2))
    np.testing.assert_allclose(moved.x, plain.x, atol=1e-9)
    np.testing.assert_allclose(moved.y, plain.y, atol=1e-9)


# ----------------------------------------------------------------------------- errors


def test_missing_file(tmp_path):
    with pytest.raises(AirfoilError) as excinfo:
        read_coordinates(tmp_path / "nope.dat")
    assert_one_line_error(excinfo, "nope.dat", "not found")


def test_garbage_line(tmp_path):
    x, y = naca_reference("0012", n_side=21)
    p = tmp_path / "garbage.dat"
    lines = ["title"] + [f"{a:.8f} {b:.8f}" for a, b in zip(x, y)]
    lines.insert(7, "0.5 oops")
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(AirfoilError) as excinfo:
        read_coordinates(p)
    assert_one_line_error(excinfo, "garbage.dat", "line 8", "oops")


def test_too_few_points(tmp_path):
    x, y = naca_reference("0012", n_side=4)  # 7 points
    with pytest.raises(AirfoilError) as excinfo:
        read_coordinates(write_selig(tmp_path / "few.dat", x, y))
    assert_one_line_error(excinfo, "few.dat", "7", "at least 10")


def test_nan(tmp_path):
    x, y = naca_reference("0012", n_side=21)
    p = tmp_path / "nan.dat"
    lines = [f"{a:.8f} {b:.8f}" for a, b in zip(x, y)]
    lines[5] = "0.5 nan"
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(AirfoilError) as excinfo:
        read_coordinates(p)
    assert_one_line_error(excinfo, "nan.dat", "line 6", "non-finite")


def test_duplicate_points(tmp_path):
    x, y = naca_reference("0012", n_side=21)
    x, y = np.insert(x, 5, x[5]), np.insert(y, 5, y[5])
    with pytest.raises(AirfoilError) as excinfo:
        read_coordinates(write_selig(tmp_path / "dup.dat", x, y))
    assert_one_line_error(excinfo, "dup.dat", "duplicate")


def test_zero_chord(tmp_path):
    p = tmp_path / "zero.dat"
    p.write_text("0.5 0.25\n" * 12)
    with pytest.raises(AirfoilError) as excinfo:
        read_coordinates(p)
    assert_one_line_error(excinfo, "zero.dat", "zero chord")


def test_self_intersecting_figure_eight(tmp_path):
    t = np.linspace(0.0, TWO_PI, 61)[:-1] + 0.01  # avoid hitting the crossing point exactly
    x, y = 0.5 * (1.0 + np.cos(t)), 0.06 * np.sin(2.0 * t)
    with pytest.raises(AirfoilError) as excinfo:
        read_coordinates(write_selig(tmp_path / "eight.dat", x, y))
    assert_one_line_error(excinfo, "eight.dat", "self-intersecting")
    # crossing exactly through a shared (non-consecutive) point is also caught
    t = np.linspace(0.0, TWO_PI, 61)[:-1] + 0.5 * TWO_PI / 60
    x, y = 0.5 * (1.0 + np.cos(t)), 0.06 * np.sin(2.0 * t)
    x[[14, 44]], y[[14, 44]] = 0.5, 0.0
    with pytest.raises(AirfoilError) as excinfo:
        read_coordinates(write_selig(tmp_path / "eight2.dat", x, y))
    assert_one_line_error(excinfo, "self-intersecting")


def test_unknown_name():
    with pytest.raises(AirfoilError) as excinfo:
        load_airfoil("clarky-nonexistent")
    assert_one_line_error(excinfo, "clarky-nonexistent", "naca0012", "naca64a010", "mbba3")


def test_mbba3_absent(monkeypatch, tmp_path):
    monkeypatch.setattr(geometry, "_data_resource", lambda filename: tmp_path / filename)
    with pytest.raises(AirfoilError) as excinfo:
        load_airfoil("mbba3")
    assert str(excinfo.value) == (
        "MBB A3 ordinates (AGARD AR-138) are not bundled: their published table was not found; "
        "supply it as a Selig or Lednicer coordinate file: --airfoil path/to/mbba3.dat"
    )
    assert_one_line_error(excinfo)


def test_mbba3_present(monkeypatch, tmp_path):
    x, y = naca_reference("0012", n_side=41)
    write_selig(tmp_path / "mbba3.dat", x, y, title="stand-in")
    monkeypatch.setattr(geometry, "_data_resource", lambda filename: tmp_path / filename)
    assert load_airfoil("MBBA3").name == "MBB A3"


def test_mbba3_bundled_or_not():
    bundled = resources.files("core").joinpath("data", "mbba3.dat").is_file()
    if bundled:
        assert load_airfoil("mbba3").x.size >= 10
    else:
        with pytest.raises(AirfoilError, match="not bundled"):
            load_airfoil("mbba3")


# ----------------------------------------------------------------------------- load_airfoil / resample


@pytest.mark.parametrize(
    "spec,name",
    [
        ("naca0012", "NACA 0012"),
        ("NACA0012", "NACA 0012"),
        ("naca 2412", "NACA 2412"),
        ("0012", "NACA 0012"),
        ("naca0012-closed", "NACA 0012 (closed TE)"),
        ("NACA64A010", "NACA 64A010"),
        ("naca64a010-TR903", "NACA 64A010 (TR-903)"),
    ],
)
def test_load_airfoil_names(spec, name):
    assert load_airfoil(spec).name == name


def test_load_airfoil_path(tmp_path):
    x, y = naca_reference("0012", n_side=41)
    p = write_selig(tmp_path / "my.dat", x, y, title="My foil")
    assert load_airfoil(str(p)).name == "My foil"


@pytest.mark.parametrize("spec", ["naca0012", "naca64a010", "naca64a010-tr903"])
def test_resample(spec):
    foil = load_airfoil(spec)
    n = 64
    x, y, t = resample(foil, n)
    assert x.shape == y.shape == t.shape == (n,)
    np.testing.assert_allclose(t, TWO_PI * np.arange(n) / n, atol=1e-15)
    assert (x[0], y[0]) == pytest.approx((1.0, 0.0), abs=1e-15)  # TE (midpoint of an open base)
    assert (x[n // 2], y[n // 2]) == (0.0, 0.0)
    np.testing.assert_allclose(x[1:], 0.5 * (1.0 + np.cos(t[1:])), atol=1e-12)
    assert np.all(y[1 : n // 2] > 0) and np.all(y[n // 2 + 1 :] < 0)
    pts = np.c_[x, y]
    gaps = np.hypot(*np.diff(np.r_[pts, pts[:1]], axis=0).T)
    assert gaps.min() > 1e-4  # distinct points


@pytest.mark.parametrize("n", [15, 17, 8, 0, 64.0])
def test_resample_bad_n(n):
    with pytest.raises(AirfoilError) as excinfo:
        resample(naca4("0012"), n)
    assert_one_line_error(excinfo, "even")


def test_surface_rejects_t_out_of_range():
    with pytest.raises(AirfoilError) as excinfo:
        load_airfoil("naca64a010").surface(np.array([0.0, 7.0]))
    assert_one_line_error(excinfo, "[0, 2*pi]")


def test_airfoil_rejects_unnormalised_arrays():
    x, y = naca_reference("0012", n_side=21)
    Airfoil("ok", x, y)
    with pytest.raises(AirfoilError) as excinfo:
        Airfoil("scaled", 2.0 * x, y)
    assert_one_line_error(excinfo, "scaled", "not normalised")
