"""Eigenmodes and reduced-order models on the REAL linearised operators (core.airfoil_rom, eigenfoil eigen, eigenfoil
response --method eigen|arnoldi), on a 33x13 grid so that the whole file runs in a minute or two: the local far field
(N = 446, state space 892; core.conventions.EIGEN_FAR_FIELD, the default of the eigenmode analyses) for the models and
the command line; the dense QZ reference of the eigenvalues runs on it and on a thin absorbing layer (N = 763: the
layer's structure, its auxiliary unknowns included).

Case: NACA 64A010, M = 0.79, alpha = 0, pitch about the quarter chord (the paper's ROM case, coarse grid).
References, independent of the Krylov code:
* eigenvalues: scipy.linalg.eigvals of the 2N x 2N state-space pencil (8), calA = [[A1, A0], [I, 0]],
  calB = [[A2, 0], [0, I]], built here from A0, A1, A2 (dense QZ of the whole pencil);
* residuals: ||Q(lam) x|| / ||x|| recomputed here from the sparse matrices, for the right and the left vectors;
* responses: core.unsteady.frequency_response (one sparse LU of (7) per frequency, no pencil, no state space).
"""
from __future__ import annotations

import io
import json

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import linear_sum_assignment

from conftest import PAPER

from eigenfoil.core import airfoil_rom
from eigenfoil.core.conventions import EIGEN_FAR_FIELD
from eigenfoil.core.absorbing_layer import LayerSpec
from eigenfoil.core.eigenmodes import blas_threads, box, circle
from eigenfoil.core.geometry import load_airfoil
from eigenfoil.core.grid import make_ogrid
from eigenfoil.core.steady import solve_steady
from eigenfoil.core.unsteady import frequency_response, linearise
from eigenfoil.explorer import cli

MACH, ALPHA, AXIS, GRID = 0.79, 0.0, 0.25, (33, 13)
#: the paper's model (this file checks the eigenvalue solvers on the paper's case; N = 446 counts its unknowns)
SHOCK_MODEL = PAPER
W = np.linspace(0.0, 2.0, 21)
EIG_TOL = 1e-8  # acceptance: Krylov eigenvalues vs dense QZ, and eigenvector residuals
ROM1 = circle(0.0, 0.5, 0.8)
ROM2_SHIFT, ROM2_BOX = 0.75 + 1.0j, box(-1.0, 0.05, -0.25, 2.25)


@pytest.fixture(scope="module", autouse=True)
def single_threaded_blas():
    with blas_threads(1):
        yield


@pytest.fixture(scope="module")
def flow():
    return solve_steady(make_ogrid(load_airfoil("naca64a010"), *GRID, 10.0), MACH, ALPHA, shock_model=SHOCK_MODEL)


@pytest.fixture(scope="module")
def ops(flow):
    """The operators of the eigenmode analyses (the local far field; N = 446 on this grid)."""
    return linearise(flow, AXIS, far_field=EIGEN_FAR_FIELD)


#: Operators for the dense QZ reference, which needs a small N: the local far field (N = 446) and a thin absorbing
#: layer (2 cells over 2 chords; N = 763).
DENSE_CASES = {"local": dict(far_field="local"),
               "thin-layer": dict(far_field="layer", layer=LayerSpec(cells=2, thickness=2.0))}
#: Eigenvalue agreement with dense QZ per case. With the layer, the auxiliary unknowns of the 32 elements of a ring
#: share one pole, so its spectrum has tight clusters on the negative real axis (e.g. three eigenvalues within 5e-6 of
#: -0.1, the CFS shift), which both QZ and the Krylov method resolve only to about sqrt(eps) times their spread:
#: measured 1.3e-8 to 1.6e-8 there, 1e-14 elsewhere.
DENSE_TOL = {"local": EIG_TOL, "thin-layer": 1e-7}


@pytest.fixture(scope="module", params=list(DENSE_CASES))
def dense_case(request, flow):
    """(operators, all finite eigenvalues of (8) by dense QZ: scipy.linalg.eigvals of the whole 2N x 2N pencil,
    the tolerance of the comparison)."""
    ops = linearise(flow, AXIS, **DENSE_CASES[request.param])
    n = ops.size
    A0, A1, A2 = (A.toarray() for A in (ops.A0, ops.A1, ops.A2))
    I, Z = np.eye(n), np.zeros((n, n))
    lam = sla.eigvals(np.block([[A1, A0], [I, Z]]), np.block([[A2, Z], [Z, I]]))
    return ops, lam[np.isfinite(lam)], DENSE_TOL[request.param]


@pytest.fixture(scope="module")
def direct(ops):
    r = frequency_response(ops, W)
    return np.stack([np.stack([r[m].cl, r[m].cm], 1) for m in airfoil_rom.MOTIONS], -1)  # (F, load, motion)


def residual(ops, lam, X, transpose=False):
    mats = [A.T if transpose else A for A in (ops.A0, ops.A1, ops.A2)]
    R = mats[0] @ X + (mats[1] @ X) * lam - (mats[2] @ X) * lam**2
    return np.linalg.norm(R, axis=0) / np.linalg.norm(X, axis=0)


def rel_err(Y, Yref):
    """Per frequency: max over loads and motions of |Y - Yref|, relative to max |Yref| of that load and motion."""
    return (np.abs(Y - Yref) / np.abs(Yref).max(axis=0)).max(axis=(1, 2))


# ----------------------------------------------------------------------------------------------- eigenvalues


#: The region of the layer's check: part of ROM2's box, above the tight clusters of the layer's poles on the
#: real axis (32-fold on this grid, near -0.1, -0.35 and -2.35), where a Krylov search for every eigenvalue of a
#: region takes minutes; its eigenvalues are those of the whole coupled system, the auxiliary unknowns included.
LAYER_BOX = box(-0.6, 0.05, 0.25, 1.25)


@pytest.mark.parametrize("dense_case, region, shift", [
    ("local", ROM1, None), ("local", ROM2_BOX, ROM2_SHIFT), ("local", box(-0.6, 0.0, -0.3, 0.3), None),
    ("thin-layer", LAYER_BOX, ROM2_SHIFT)], indirect=["dense_case"],
    ids=["rom1-circle", "rom2-box", "box-on-real-axis", "thin-layer-box"])
def test_krylov_region_equals_dense_qz(dense_case, region, shift):
    ops, ref, tol = dense_case
    spec = airfoil_rom.spectrum(ops, region, shift)
    assert spec.complete, spec.reason
    lam = np.asarray(spec.eigenvalues)
    # dense eigenvalues clearly inside (away from the edge, where rounding decides) must all be found ...
    near_edge = 1e-6
    if hasattr(region, "radius"):
        depth = region.radius - np.abs(ref - region.center)
    else:
        depth = np.minimum.reduce([ref.real - region.x0, region.x1 - ref.real, ref.imag - region.y0,
                                   region.y1 - ref.imag])
    inside = ref[depth > near_edge]
    assert inside.size >= 10
    D = np.abs(inside[:, None] - lam[None, :])
    r, c = linear_sum_assignment(D)
    assert r.size == inside.size
    assert D[r, c].max() < tol * (1 + np.abs(inside[r]).max())
    # ... and nothing else: every Krylov eigenvalue is a dense one, inside or on the edge
    assert len(spec) - inside.size == np.count_nonzero(np.abs(depth) <= near_edge)
    assert np.abs(lam[:, None] - ref[None, :]).min(axis=1).max() < tol
    # residuals, recomputed here: right and left eigenvectors
    assert residual(ops, lam, np.asarray(spec.right)).max() < tol
    assert residual(ops, lam, np.asarray(spec.left), transpose=True).max() < tol
    assert np.max(spec.residuals_abs) < tol and np.max(spec.left_residuals_abs) < tol
    # biorthogonal, normalised y_i^T calB x_i = psi^T (2 lam A2 - A1) x = 1
    X, P = np.asarray(spec.right), np.asarray(spec.left)
    Mx = (lam[:, None] + lam[None, :]) * (P.T @ (ops.A2 @ X)) - P.T @ (ops.A1 @ X)
    assert np.abs(Mx - np.eye(len(lam))).max() < 1e-6


@pytest.mark.parametrize("dense_case", ["local"], indirect=True)
def test_counts_and_conjugate_symmetry(dense_case):
    ops, ref, _ = dense_case
    spec = airfoil_rom.spectrum(ops, circle(0.0, 0.0, 2.0), left=False)
    assert spec.complete
    for r in (1.0, 2.0):
        rim = np.abs(np.abs(ref) - r) < 1e-9
        assert not np.any(rim)
        assert spec.count_abs_lt(r) == np.count_nonzero(np.abs(ref) < r)
    lam = np.asarray(spec.eigenvalues)  # a real pencil: the spectrum is symmetric about the real axis
    assert np.abs(lam.conj()[:, None] - lam[None, :]).min(axis=1).max() < 1e-8


def test_unconverged_region_warns_and_names_the_reason(ops):
    with pytest.warns(airfoil_rom.KrylovWarning, match="NOT complete.*maximum"):
        spec = airfoil_rom.spectrum(ops, circle(0.0, 0.0, 2.0), left=False, max_request=20)
    assert not spec.complete


@pytest.mark.parametrize("kind, values, words", [
    ("circle", [0, 0.5, 0.0], "empty"), ("circle", [0, 0.5, -1], "empty"), ("box", [0, -1, 0, 1], "empty"),
    ("box", [0, 1, 2, 1], "empty"), ("count", [0], "positive"), ("circle", [0, float("nan"), 1], "finite"),
    ("box", [0, 1, 0], "needs 4"), ("ellipse", [1], "unknown"),
])
def test_bad_regions(kind, values, words):
    with pytest.raises(ValueError, match=words):
        airfoil_rom.parse_region(kind, values)


def test_bad_model_options(ops):
    with pytest.raises(ValueError, match="an Arnoldi-Ritz model needs at least 6 states"):
        airfoil_rom.arnoldi(ops, states=5)
    with pytest.raises(ValueError, match="finite"):
        airfoil_rom.arnoldi(ops, shift=complex("nan+1j"))
    with pytest.raises(ValueError, match="corrections"):
        airfoil_rom.eigen(ops, corrections=-1)
    with pytest.raises(ValueError, match="unknown reduced-order model"):
        airfoil_rom.build(ops, "pod")


# ----------------------------------------------------------------------------------------------- ROMs vs direct


def test_arnoldi_with_a_full_krylov_space_is_exact(ops, direct):
    """The wiring of the real b, T0, T1, d (both motions, both loads): exact once the space is large enough."""
    rom = airfoil_rom.arnoldi(ops, states=400, shift=0.5 + 0.5j)
    assert rel_err(rom.coefficients(W), direct).max() < 1e-9
    r = rom.response(W)
    for k, m in enumerate(airfoil_rom.MOTIONS):
        np.testing.assert_allclose(r[m].cl, direct[:, 0, k], rtol=0, atol=1e-9 * np.abs(direct[:, 0, k]).max())
        np.testing.assert_allclose(r[m].cm, direct[:, 1, k], rtol=0, atol=1e-9 * np.abs(direct[:, 1, k]).max())
        assert r[m].method == "arnoldi" and r[m].n_states == 400


def test_arnoldi_matches_moments_near_the_shift(ops, direct):
    """Moment matching about s = 0.5 + 0.5j: with 200 states the error is smallest where |j w - s| is small."""
    err = rel_err(airfoil_rom.arnoldi(ops, states=200).coefficients(W), direct)
    near = (W >= 0.3) & (W <= 0.8)  # |j w - s| <= 0.58
    assert err[near].max() < 1e-8
    assert err.max() > 1e3 * err[near].max()  # and grows away from the shift (it is a reduced model)


def test_eigenmode_rom_error_follows_the_neglected_mode_bound(ops, direct):
    """ROM1 (circle 0.5j, 0.8; Nc = 5): error below half of (|j w - s| / R)^Nc (equation 30), R = 0.8."""
    rom = airfoil_rom.eigen(ops, region=ROM1, corrections=5)
    assert rom.spectrum.complete and rom.model.info["n_modes"] == len(rom.spectrum) > 30
    err = rel_err(rom.coefficients(W), direct)
    factor = (np.abs(1j * W - 0.5j) / 0.8) ** 5
    ok = factor < 1
    assert np.all(err[ok] <= 0.5 * factor[ok] + 1e-9), np.c_[W[ok], err[ok], factor[ok]]  # measured: ~0.35
    assert err[W >= 1.8].min() > 0.05  # beyond its range of validity it is not accurate


def test_rom2_box_is_accurate_across_the_band(ops, direct):
    """ROM2 (box, shift 0.75 + 1j, Nc = 5) on this coarse grid: within 2% on 0.3 <= w <= 1.5 (measured 1.2%), and
    within 10% at the ends of 0..2 (measured 4.8% at w = 0 and 6.5% at w = 2, where the static corrections about the
    shift are furthest from it and the box edge Im = 2.25 is near)."""
    rom = airfoil_rom.eigen(ops, region=ROM2_BOX, shift=ROM2_SHIFT, corrections=5)
    assert rom.spectrum.complete
    err = rel_err(rom.coefficients(W), direct)
    assert err[(W >= 0.3) & (W <= 1.5)].max() < 0.02
    assert err.max() < 0.10


# ----------------------------------------------------------------------------------------------- CLI in-process


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    code = cli.main(argv, stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


CASE = ["--airfoil", "naca64a010", "--mach", str(MACH), "--alpha", str(ALPHA), "--grid", "33x13", "--shock-model",
        SHOCK_MODEL, "--far-field", "local"]


@pytest.mark.parametrize("argv, far_field", [
    (["response", "--motion", "pitch", "--omega", "0.5"], "layer"),
    (["response", "--motion", "pitch", "--omega", "0.5", "--method", "arnoldi", "--states", "12"], "layer"),
    (["response", "--motion", "pitch", "--omega", "0.5", "--method", "arnoldi", "--states", "12", "--far-field",
      "local"], "local"),
    (["response", "--motion", "pitch", "--omega", "0.5", "--method", "arnoldi", "--states", "12", "--far-field",
      "layer"], "layer"),
    (["response", "--motion", "pitch", "--omega", "0.5", "--method", "eigen", "--circle", "0,0.5,0.5"], "local"),
    (["response", "--motion", "pitch", "--omega", "0.5", "--method", "eigen", "--circle", "0,0.5,0.3", "--far-field",
      "layer"], "layer"),
    (["eigen", "--count", "4"], "local"),
])
def test_default_far_field_of_each_analysis(argv, far_field):
    """The absorbing layer, the one default of every command (issue 38), for the direct response and the
    Arnoldi-Ritz model; the local far field (core.conventions.EIGEN_FAR_FIELD) for the methods that compute the
    eigenmodes of a region (the eigen command, --method eigen), which say so in one note line; --far-field overrides
    either (the layer with an eigenmode search: a warning line). The JSON says which, and its unknowns are those of
    that far field (the layer adds nodes and auxiliary unknowns)."""
    case = CASE[:-2]
    code, out, err = run([argv[0], *case, *argv[1:], "--json"])
    assert code == 0, err
    eigen_search = argv[0] == "eigen" or "eigen" in argv
    given = "--far-field" in argv
    assert err.count("eigenfoil: note: far field local") == (eigen_search and not given), err
    assert err.count("eigenfoil: warning: the eigenmode search on the absorbing layer") == (
        eigen_search and given and far_field == "layer"), err
    r = json.loads(out)
    assert r["far_field"] == far_field
    assert (r["n_unknowns"] > 446) == (far_field == "layer")


def test_cli_eigen_json_equals_the_api(ops):
    code, out, err = run(["eigen", *CASE, "--circle", "0,0.5,0.8", "--json"])
    assert code == 0 and err == "", err
    r = json.loads(out)
    for key in ("eigenvalues", "residuals", "left_residuals", "count_abs_lt_1", "count_abs_lt_2", "seconds",
                "complete", "shift", "region", "n_unknowns"):
        assert key in r
    spec = airfoil_rom.spectrum(ops, ROM1)
    lam = np.array([complex(a, b) for a, b in r["eigenvalues"]])
    assert r["complete"] and r["count"] == len(spec) == lam.size and r["n_unknowns"] == ops.size
    assert np.abs(lam[:, None] - np.asarray(spec.eigenvalues)[None, :]).min(axis=1).max() < 1e-10
    assert max(r["residuals"]) < EIG_TOL and max(r["left_residuals"]) < EIG_TOL
    assert r["count_abs_lt_1"] == np.count_nonzero(np.abs(lam) < 1)
    assert r["shift"] == [0.0, 0.5] and r["region"] == {"kind": "circle", "values": [0.0, 0.5, 0.8]}


def test_cli_eigen_text_and_count():
    code, out, err = run(["eigen", *CASE, "--count", "12", "--shift", "0,1"])
    assert code == 0 and err == ""
    assert "12 eigenvalues" in out and "shift 0+1j" in out and "Re lambda" in out
    assert len([ln for ln in out.splitlines() if ln[:5].strip().isdigit()]) == 12


@pytest.mark.parametrize("method, extra, n_states", [
    ("arnoldi", ["--states", "60", "--shift", "0.5,0.5"], 60),
    ("eigen", ["--box=-1,0.05,-0.25,2.25", "--shift", "0.75,1", "--corrections", "5"], None),
])
def test_cli_response_methods_equal_the_api(ops, method, extra, n_states):
    code, out, err = run(["response", *CASE, "--motion", "plunge", "--omega", "0:2:5", "--method", method, *extra,
                          "--json"])
    assert code == 0 and err == "", err
    r = json.loads(out)
    assert r["method"] == method and r["build_seconds"] > 0 and r["states"] >= 1
    if method == "arnoldi":
        rom = airfoil_rom.arnoldi(ops, 60, 0.5 + 0.5j)
    else:
        rom = airfoil_rom.eigen(ops, region=ROM2_BOX, shift=ROM2_SHIFT, corrections=5)
    assert r["states"] == (n_states or rom.states)
    y = rom.response(np.linspace(0, 2, 5))["plunge"]
    cl = np.array([complex(a, b) for a, b in r["cl"]])
    cm = np.array([complex(a, b) for a, b in r["cm"]])
    np.testing.assert_allclose(cl, y.cl, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(cm, y.cm, rtol=1e-9, atol=1e-12)


def test_check_against_the_direct_solution(ops, direct):
    """core.airfoil_rom.check solves (7) directly where it checks; its errors equal those computed here from the
    fixture's direct solution (a separate frequency_response call), relative except below a tenth of the largest
    |value|. A small model is far off (> 1%), a large one exact (< 1e-9)."""
    w = airfoil_rom.check_points(W, 5)
    np.testing.assert_array_equal(w, W[[0, 5, 10, 15, 20]])  # evenly spread by index, both ends
    idx = [int(np.argmin(np.abs(W - x))) for x in w]
    for states in (6, 400):
        rom = airfoil_rom.arnoldi(ops, states, 0.5 + 0.5j)
        Y = rom.coefficients(w)
        for k, motion in enumerate(airfoil_rom.MOTIONS):
            c = airfoil_rom.check(rom, ops, w, motion)
            ref = direct[idx, :, k]
            A = np.abs(ref)
            expected = np.abs(Y[:, :, k] - ref) / np.maximum(A, 0.1 * A.max(axis=0))
            np.testing.assert_allclose(c.cl_error, expected[:, 0], rtol=1e-6, atol=1e-12)
            np.testing.assert_allclose(c.cm_error, expected[:, 1], rtol=1e-6, atol=1e-12)
            assert (c.max_error > 0.01) if states == 6 else (c.max_error < 1e-9), (states, motion, c.max_error)
    assert list(airfoil_rom.check_points([0.0, 1.0, 1.0, 2.0], 9)) == [0.0, 1.0, 2.0]  # fewer distinct than asked
    with pytest.raises(ValueError, match=">= 1"):
        airfoil_rom.check_points(W, 0)


def test_cli_response_check(ops, direct):
    """--check K: the JSON's check equals core.airfoil_rom.check, and the table shows it; --check with the direct
    method, or below 1, is bad input."""
    code, out, err = run(["response", *CASE, "--motion", "pitch", "--omega", "0:2:21", "--method", "arnoldi",
                          "--states", "12", "--check", "3", "--json"])
    assert code == 0 and err == "", err
    c = json.loads(out)["check"]
    assert c["omega"] == [0.0, 1.0, 2.0] and c["floor"] == 0.1 and c["seconds"] > 0
    ref = airfoil_rom.check(airfoil_rom.arnoldi(ops, 12, 0.5 + 0.5j), ops, [0.0, 1.0, 2.0], "pitch")
    np.testing.assert_allclose(c["cl_error"], ref.cl_error, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(c["cm_error"], ref.cm_error, rtol=1e-9, atol=1e-15)
    assert c["max_error"] == pytest.approx(ref.max_error, rel=1e-9)
    code, out, err = run(["response", *CASE, "--motion", "pitch", "--omega", "0:2:21", "--method", "arnoldi",
                          "--states", "12", "--check", "3"])
    assert code == 0 and err == "", err
    assert f"max error {100 * ref.max_error:.3g}%" in out and "c_l error" in out


@pytest.fixture
def no_heavy_work(monkeypatch):
    """Bad input must be rejected before the steady solve or the linearisation: patched wherever the
    name is bound (the command modules import them by name, inside the functions that use them, from the modules
    loaded here)."""
    import sys

    import eigenfoil.core.steady  # noqa: F401
    import eigenfoil.core.unsteady  # noqa: F401
    import eigenfoil.explorer.cli  # noqa: F401  (every command module loaded)

    def forbidden(*args, **kwargs):
        raise AssertionError("heavy work started on bad input")

    for module in [m for k, m in sys.modules.items() if k.startswith("eigenfoil.")]:
        for name in ("solve_steady", "linearise"):
            if hasattr(module, name):
                monkeypatch.setattr(module, name, forbidden)


RESP = ["response", *CASE, "--motion", "pitch", "--omega", "0:1:3"]


@pytest.mark.parametrize("argv, words", [
    (["eigen", *CASE], "one of the arguments --circle --box --count is required"),
    (["eigen", *CASE, "--circle", "0,0.5,0"], "--circle: the circle is empty"),
    (["eigen", *CASE, "--box=0,-1,0,1"], "--box: the box is empty"),
    (["eigen", *CASE, "--circle", "0,0.5"], "--circle: expected 3"),
    (["eigen", *CASE, "--count", "0"], "--count: count must be a positive integer"),
    (["eigen", *CASE, "--count", "two"], "--count: expected a positive integer"),
    (["eigen", *CASE, "--circle", "0,0.5,1", "--shift", "a,b"], "--shift: expected 2"),
    (["eigen", *CASE, "--circle", "0,0.5,1", "--shift", "nan,1"], "--shift: must be finite"),
    (["eigen", *CASE, "--circle", "0,0.5,1", "--box", "0,1,0,1"], "not allowed with argument"),
    ([*RESP, "--method", "arnoldi", "--states", "0"], "--states: an Arnoldi-Ritz model needs at least 6 states"),
    ([*RESP, "--method", "arnoldi", "--shift", "1"], "--shift: expected 2"),
    ([*RESP, "--method", "arnoldi", "--corrections", "3"], "--corrections: only with --method eigen"),
    ([*RESP, "--method", "eigen", "--states", "30"], "--states: only with --method arnoldi"),
    ([*RESP, "--method", "eigen", "--corrections", "-1"], "--corrections: must be between 0"),
    ([*RESP, "--method", "eigen", "--circle", "0,0,-2"], "--circle: the circle is empty"),
    ([*RESP, "--count", "30"], "--count: only with --method eigen"),
    ([*RESP, "--method", "eigen", "--count", "0"], "--count"),
    ([*RESP, "--method", "eigen", "--count", "5", "--circle", "0,0.5,1"], "not allowed with argument"),
    ([*RESP, "--shift", "0,1"], "--shift: only with --method eigen or arnoldi"),
    ([*RESP, "--check", "2"], "--check: only with --method eigen or arnoldi"),
    ([*RESP, "--method", "arnoldi", "--check", "0"], "--check: must be >= 1"),
    ([*RESP, "--method", "eigen", "--check", "many"], "--check: invalid int value"),
    ([*RESP, "--save-model", "m.npz"], "--save-model: only with --method eigen or arnoldi"),
    ([*RESP, "--method", "arnoldi", "--save-model", "m.txt"], "--save-model: the file name must end in .npz"),
    ([*RESP, "--method", "eigen", "--save-model", "no/such/folder/m.npz"], "--save-model: folder 'no/such/folder'"),
    ([*RESP, "--method", "pod"], "invalid choice"),
])
def test_bad_input_is_one_line_exit_2(no_heavy_work, argv, words):
    code, out, err = run(argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("eigenfoil: error: ") and words in err, err


def test_cli_warns_when_the_region_is_not_complete(monkeypatch):
    """A Krylov run stopped early (here: a request cap of 8) is reported on stderr, and complete is false."""

    real = airfoil_rom.eigenmodes

    def capped(*args, **kwargs):
        return real(*args, **{**kwargs, "max_request": 8})

    monkeypatch.setattr(airfoil_rom, "eigenmodes", capped)
    code, out, err = run(["eigen", *CASE, "--circle", "0,0,2", "--json"])
    assert code == 0 and not json.loads(out)["complete"]
    assert err.startswith("eigenfoil: warning: ") and "NOT complete" in err and err.count("\n") == 1


def test_warnings_to_reemits_other_warnings_once():
    """Other warnings raised under rom_cli.warnings_to are shown once, after the recording context (re-emitting them
    inside it recorded them again, without end: the process ran out of memory)."""
    import warnings

    from eigenfoil.explorer.cli import common as rom_cli

    err = io.StringIO()
    with warnings.catch_warnings(record=True) as outer:
        warnings.simplefilter("always")
        with rom_cli.warnings_to(err):
            warnings.warn("a Krylov warning", airfoil_rom.KrylovWarning)
            warnings.warn("something else", RuntimeWarning)
    assert err.getvalue().count("\n") == 1 and "a Krylov warning" in err.getvalue()
    assert [str(w.message) for w in outer] == ["something else"]


def test_cli_warns_outside_the_range_of_validity():
    """ROM1 (the default eigen model) asked for omega up to 2: its factor (30) exceeds 1 beyond omega = 1.3."""
    code, out, err = run(["response", *CASE, "--motion", "pitch", "--omega", "0:2:5", "--method", "eigen", "--json"])
    assert code == 0 and len(json.loads(out)["cl"]) == 5
    assert err.startswith("eigenfoil: warning: eigenmode model outside its range of validity at 2 of 5 frequencies")
    assert "omega 1.5..2" in err and err.count("\n") == 1
    code, out, err = run(["response", *CASE, "--motion", "pitch", "--omega", "0:1:5", "--method", "eigen", "--json"])
    assert code == 0 and err == ""


def test_saved_model_evaluated_from_its_arrays_equals_the_direct_solution(ops, direct, tmp_path):
    """core.reductors.model_bytes / load_model: the .npz file holds plain arrays whose stated equations (FILE_EQUATIONS),
    evaluated here by dense solves straight from the file, reproduce the direct solution of (7) for an exact model
    (400 states on this grid: within 1e-8); load_model gives back the same model, and an eigenmode model (two
    blocks) survives the round trip."""
    from eigenfoil.core.reductors import load_model, model_bytes
    from eigenfoil.core.reductors.model import FILE_EQUATIONS, FILE_FORMAT

    rom = airfoil_rom.arnoldi(ops, 400, 0.5 + 0.5j)
    path = tmp_path / "m.npz"
    path.write_bytes(model_bytes(rom.model, {"mach": MACH}))
    with np.load(path, allow_pickle=False) as f:
        assert str(f["format"]) == FILE_FORMAT and str(f["equations"]) == FILE_EQUATIONS
        assert list(f["input_names"]) == list(airfoil_rom.MOTIONS) and list(f["output_names"]) == list(airfoil_rom.OUTPUTS)
        A, E, B, C, D, s = f["A"], f["E"], f["B"], f["C"], f["D"], complex(f["shift"])
    Y = np.empty_like(direct)
    for i, w in enumerate(W):
        z = np.linalg.solve(A - (1j * w - s) * E, B[0] + 1j * w * B[1] + w**2 * B[2])
        Y[i] = C @ z + D[0] + 1j * w * D[1] + w**2 * D[2]
    assert rel_err(Y, direct).max() < 1e-8
    for r in (rom, airfoil_rom.eigen(ops, region=ROM1)):
        path.write_bytes(model_bytes(r.model, {"mach": MACH}))
        m, meta = load_model(path)
        assert meta == {"mach": MACH} and m.blocks == r.model.blocks and m.kind == r.model.kind
        np.testing.assert_allclose(m.outputs(W), r.model.outputs(W), rtol=0, atol=1e-12 * np.abs(direct).max())
    with pytest.raises(ValueError, match="not an eigenfoil model file"):
        np.savez(tmp_path / "other.npz", A=np.eye(2))
        load_model(tmp_path / "other.npz")


def test_cli_response_save_model(tmp_path):
    """--save-model FILE.npz writes the model the response came from, with the case; its outputs at the requested
    frequencies are the printed ones."""
    from eigenfoil.core.reductors import load_model

    path = tmp_path / "rom.npz"
    code, out, err = run(["response", *CASE, "--motion", "pitch", "--omega", "0:2:5", "--method", "arnoldi",
                          "--states", "30", "--save-model", str(path), "--json"])
    assert code == 0 and err == "", err
    r = json.loads(out)
    assert r["saved_model"] == str(path) and sorted(p.name for p in tmp_path.iterdir()) == ["rom.npz"]
    m, meta = load_model(path)
    assert meta["airfoil"] == "NACA 64A010" and meta["mach"] == MACH and meta["grid"] == list(GRID)
    assert meta["states"] == 30 and meta["shift"] == [0.5, 0.5] and "plunge h/c positive down" in meta["conventions"]
    y = m.outputs(np.array(r["omega"]))[:, :, airfoil_rom.MOTIONS.index("pitch")]
    np.testing.assert_allclose(y[:, 0], [complex(a, b) for a, b in r["cl"]], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(y[:, 1], [complex(a, b) for a, b in r["cm"]], rtol=1e-12, atol=1e-12)


def test_response_help_states_the_defaults(capsys):
    """The help text quotes the defaults the code uses (core.airfoil_rom)."""
    code, out, err = run(["response", "--help"])
    text = " ".join((out + capsys.readouterr().out).split())
    assert code == 0, err
    assert f"number of states, {airfoil_rom.MIN_STATES}..2000 (default {airfoil_rom.DEFAULT_STATES})" in text
    assert f"static corrections, 0..10 (default {airfoil_rom.DEFAULT_CORRECTIONS})" in text
