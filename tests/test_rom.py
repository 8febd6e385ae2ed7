"""Reduced-order models (core/rom) against direct sparse solves of equation (7).

The reference is scipy's spsolve of (A0 + j w A1 + w^2 A2) phi = b0 + j w b1 + w^2 b2, written in the form of (7)
(not through the pencil or state-space conventions of core). Test pencil: the convected wave of test_eigenmodes.py
with "body" right-hand sides: smooth bumps about a point, plunge (b1, b2) and pitch (b0, b1, b2), which span three
directions only (the block Arnoldi must deflate), and outputs T = weighted averages over the bump (lift/moment-like).
"""
from __future__ import annotations

import time

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from test_eigenmodes import convected_wave, dense_spectrum  # noqa: E402

from eigenfoil.core.eigenmodes import QuadraticPencil, blas_threads, circle, eigenmodes  # noqa: E402
from eigenfoil.core.reductors import FrequencyModel, arnoldi_rom, eigenmode_rom, error_factor  # noqa: E402

EXACT = 1e-8  # "reproduces the direct solve": max |y_rom - y| / max |y| over the frequencies


@pytest.fixture(scope="module", autouse=True)
def single_threaded_blas():
    """Small BLAS calls are 10-100x slower threaded on a busy shared machine: see core.eigenmodes.blas_threads."""
    with blas_threads(1):
        yield


def body_problem(nx=20, ny=12, Lx=8.0, Ly=5.0):
    A0, A1, A2, (X, Y) = convected_wave(nx, ny, Lx, Ly)
    xc, yc = Lx / 2, 0.34 * Ly
    g = np.exp(-((X - xc) ** 2 + (Y - yc) ** 2) / 0.5)
    zero = 0 * g
    b = (np.stack([zero, g * (X - xc)], 1),  # b0: plunge none, pitch
         np.stack([g, g * (Y - yc) + 0.3 * g], 1),  # b1
         np.stack([0.2 * g * (X - xc), 0.1 * g], 1))  # b2
    T = np.stack([g, g * (X - xc)]) / g.sum()
    return QuadraticPencil(A0, A1, A2), b, T


def direct(P: QuadraticPencil, b, T, w, field=False):
    out = []
    for wi in np.atleast_1d(w):
        M = (P.A0 + 1j * wi * P.A1 + wi**2 * P.A2).tocsc()
        rhs = b[0] + 1j * wi * b[1] + wi**2 * b[2]
        phi = spla.spsolve(M, rhs.astype(complex))
        out.append(phi if field else T @ phi)
    return np.array(out)


def rel_err(Y, Yref):
    return float(np.abs(Y - Yref).max() / np.abs(Yref).max())


@pytest.fixture(scope="module")
def prob():
    P, b, T = body_problem()
    w = np.linspace(0.0, 2.0, 41)
    return P, b, T, w, direct(P, b, T, w)


@pytest.fixture(scope="module")
def dense(prob):
    return dense_spectrum(prob[0], sigma=0.5j)


# ----------------------------------------------------------------------------------------------------------------------
# Eigenmode ROM
# ----------------------------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("shift", [0.5j, 0.5 + 0.5j])
def test_eigenmode_rom_with_all_modes_is_exact(prob, dense, shift):
    """All finite modes + Nc >= 1 static corrections reproduce (7); Nc = 0 misses the algebraic rows' part."""
    P, b, T, w, Y = prob
    assert dense.residuals.max() < 1e-12 and dense.biorthogonality < 1e-8
    for Nc in (1, 2, 3, 4):
        M = eigenmode_rom(P, b, spectrum=dense, shift=shift, n_corrections=Nc, T=T)
        assert M.methods == ("diag", "diag" if Nc == 1 else "nilpotent")
        assert rel_err(M.outputs(w), Y) < EXACT, Nc
    M0 = eigenmode_rom(P, b, spectrum=dense, shift=shift, n_corrections=0, T=T)
    assert rel_err(M0.outputs(w), Y) > 100 * EXACT  # small here: b and T live away from the boundary rows


def _small_dense(kind, n=20, seed=5):
    rng = np.random.default_rng(seed)
    A0 = rng.standard_normal((n, n)) + 3 * np.eye(n)
    A1, A2 = rng.standard_normal((n, n)), rng.standard_normal((n, n))
    if kind in ("radiation", "algebraic"):
        A2[:4] = 0
    if kind == "algebraic":
        A1[:4] = 0
    if kind.startswith("bordered"):
        B = [np.zeros((n + 1, n + 1)) for _ in range(3)]
        for Bk, Ak in zip(B, (A0, A1, A2)):
            Bk[:n, :n] = Ak
        B[0][:n, n] = rng.standard_normal(n)
        B[0][n, :n] = rng.standard_normal(n)
        if kind == "bordered_A1":
            B[1][n, :n] = rng.standard_normal(n)
        A0, A1, A2 = B
    return QuadraticPencil(*(sp.csr_matrix(a) for a in (A0, A1, A2)))


@pytest.mark.parametrize("kind, nc_min", [("regular", 0), ("radiation", 0), ("algebraic", 1),
                                          ("bordered_A1", 2), ("bordered_A0", 3)])
def test_all_modes_need_nc_above_the_polynomial_degree_of_Q_inverse(kind, nc_min):
    """The infinite eigenvalues: Nc must exceed the degree of the polynomial part of Q(lam)^{-1} (docstring)."""
    P = _small_dense(kind)
    S = dense_spectrum(P, sigma=0.3 + 0.2j)
    rng = np.random.default_rng(1)
    b = (rng.standard_normal(P.n), rng.standard_normal(P.n), rng.standard_normal(P.n))
    T = np.eye(P.n)
    w = np.linspace(0, 3, 7)
    Y = direct(P, b, T, w)[:, :, None]
    errs = [rel_err(eigenmode_rom(P, b, spectrum=S, n_corrections=Nc, T=T).outputs(w), Y) for Nc in range(4)]
    assert all(e < 1e-9 for e in errs[nc_min:]), errs
    assert all(e > 1e-4 for e in errs[:nc_min]), errs


def test_eigenmode_rom_subset_converges_with_nc_in_region_of_validity(prob):
    """Modes inside |lam - s| < R only: for |j w - s| <= R/3 the error falls like (1/3)^Nc, (13)/(30)."""
    P, b, T, _, _ = prob
    s, R = 0.5j, 1.5
    S = eigenmodes(P, region=circle(0.0, 0.5, R))
    assert S.complete and 20 < len(S) < 60
    w = np.linspace(0.0, 1.0, 21)
    assert np.all(np.abs(1j * w - s) <= R / 3 + 1e-12)
    Y = direct(P, b, T, w)
    errs = []
    for Nc in range(8):
        M = eigenmode_rom(P, b, spectrum=S, n_corrections=Nc, T=T)
        assert M.info["neglected_bound"] == pytest.approx(R)
        assert error_factor(M, w).max() == pytest.approx((1 / 3) ** Nc)
        errs.append(rel_err(M.outputs(w), Y))
    for Nc in range(6):
        assert errs[Nc + 2] < errs[Nc] / 4, errs
        assert errs[Nc] <= 3 * errs[0] * (1 / 3) ** Nc, errs
    assert errs[7] < 1e-4


def test_eigenmode_rom_computes_its_spectrum(prob):
    P, b, T, w, Y = prob
    M = eigenmode_rom(P, b, region=circle(0.0, 0.5, 1.5), n_corrections=5, T=T)
    S = eigenmodes(P, region=circle(0.0, 0.5, 1.5))
    assert M.info["n_modes"] == len(S)
    assert np.allclose(np.sort_complex(M.poles()), np.sort_complex(S.eigenvalues), atol=1e-10)
    wv = w[w <= 1.0]
    assert rel_err(M.outputs(wv), Y[w <= 1.0]) < 1e-3


# ----------------------------------------------------------------------------------------------------------------------
# Arnoldi-Ritz ROM
# ----------------------------------------------------------------------------------------------------------------------

def test_arnoldi_error_falls_with_k_and_is_exact_for_large_k(prob):
    P, b, T, w, Y = prob
    s = 0.3 + 1.0j
    F = P.factor(s)
    errs = []
    for k in (24, 48, 96, 150):
        M = arnoldi_rom(P, b, k, shift=s, T=T, factor=F)
        assert M.n_states == k and M.info["orthogonality"] < 1e-12
        assert M.info["block_sizes"][0] == 3  # six vectors, three directions: deflated
        errs.append(rel_err(M.outputs(w), Y))
    assert all(e1 < e0 / 5 for e0, e1 in zip(errs, errs[1:])), errs
    assert errs[-1] < EXACT, errs
    # the reconstructed field, phi = V2 z, too
    phi = direct(P, b, T, w[::10], field=True)
    assert rel_err(M.field(w[::10]), phi) < 1e-7


def test_arnoldi_shift_near_the_band_beats_zero_shift(prob):
    P, b, T, _, _ = prob
    w = np.linspace(1.0, 2.5, 31)
    Y = direct(P, b, T, w)
    k = 72
    e0 = rel_err(arnoldi_rom(P, b, k, shift=0.0, T=T).outputs(w), Y)
    e1 = rel_err(arnoldi_rom(P, b, k, shift=0.2 + 1.75j, T=T).outputs(w), Y)
    assert e1 < 1e-3 and e1 < e0 / 100, (e0, e1)


def test_arnoldi_ritz_values_approximate_eigenvalues_near_the_shift(prob, dense):
    P, b, T, _, _ = prob
    s = 0.3 + 1.0j
    M = arnoldi_rom(P, b, 120, shift=s, T=T)
    lam = dense.eigenvalues
    near = lam[np.argsort(np.abs(lam - s))[:5]]
    ritz = M.info["ritz"]
    assert np.min(np.abs(near[:, None] - ritz[None, :]), axis=1).max() < 1e-8
    assert np.allclose(np.sort_complex(M.poles()), np.sort_complex(ritz))


def test_arnoldi_w2_term_and_feedthrough(prob):
    """Only a w^2 b2 excitation (its sign in state-space form: w^2 = -(j w)^2), plus an output feedthrough."""
    P, b, T, w, _ = prob
    b2only = (None, None, b[2])
    rng = np.random.default_rng(3)
    d = tuple(rng.standard_normal((2, 2)) for _ in range(3))
    M = arnoldi_rom(P, b2only, 150, shift=0.3 + 1.0j, T=T, d=d)
    Y = direct(P, (0 * b[2], 0 * b[2], b[2]), T, w)
    Yd = Y + d[0] + 1j * w[:, None, None] * d[1] + (w**2)[:, None, None] * d[2]
    assert rel_err(M.outputs(w), Yd) < EXACT
    assert rel_err(M.outputs(w, feedthrough=False), Y) < EXACT


def test_outputs_with_a_rate_term_T1(prob, dense):
    """Loads y = T0 phi + j w T1 phi (the real load operators have a rate term): exact in both exact ROMs."""
    P, b, T, w, _ = prob
    T1 = np.roll(T, 7, axis=1) * 0.5
    phi = direct(P, b, T, w, field=True)  # (F, n, m)
    Y = T @ phi + 1j * w[:, None, None] * (T1 @ phi)
    Ma = arnoldi_rom(P, b, 150, shift=0.3 + 1.0j, T=T, T1=T1)
    assert rel_err(Ma.outputs(w), Y) < EXACT
    Me = eigenmode_rom(P, b, spectrum=dense, shift=0.5 + 0.5j, n_corrections=3, T=T, T1=T1)
    assert rel_err(Me.outputs(w), Y) < EXACT
    Mt1 = arnoldi_rom(P, b, 150, shift=0.3 + 1.0j, T1=T1)  # T1 alone
    assert rel_err(Mt1.outputs(w), Y - T @ phi) < EXACT


def test_arnoldi_invariant_subspace_small_pencil():
    P = _small_dense("algebraic", n=10)
    rng = np.random.default_rng(0)
    b = (rng.standard_normal(10), None, None)
    M = arnoldi_rom(P, b, 40, shift=0.2 + 0.3j, T=np.eye(10))
    assert M.info["invariant"] and M.n_states < 20
    w = np.linspace(0, 2, 9)
    assert rel_err(M.outputs(w), direct(P, (b[0], 0 * b[0], 0 * b[0]), np.eye(10), w)[:, :, None]) < 1e-10


# ----------------------------------------------------------------------------------------------------------------------
# The model: vectorised evaluation, evaluators, reduced matrices
# ----------------------------------------------------------------------------------------------------------------------

def _models(prob, dense):
    P, b, T, _, _ = prob
    S = eigenmodes(P, region=circle(0.0, 0.5, 1.5))
    return [arnoldi_rom(P, b, 60, shift=0.3 + 1.0j, T=T, d=(np.ones((2, 2)), None, np.eye(2))),
            eigenmode_rom(P, b, spectrum=S, n_corrections=3, T=T)]


def test_vectorised_evaluation_equals_a_loop(prob, dense):
    w = np.linspace(0.0, 2.0, 17)
    for M in _models(prob, dense):
        Y, Z, F = M.outputs(w), M.states(w), M.field(w)
        assert Y.shape == (17, 2, 2) and Z.shape == (17, M.n_states, 2) and F.shape == (17, prob[0].n, 2)
        for i, wi in enumerate(w):
            assert np.abs(M.outputs(wi) - Y[i]).max() <= 1e-13 * np.abs(Y).max()
            assert np.abs(M.states(wi) - Z[i]).max() <= 1e-13 * np.abs(Z).max()
            assert np.abs(M.field(wi) - F[i]).max() <= 1e-13 * np.abs(F).max()
        # the evaluators agree with batched dense solves
        Ys = M.with_evaluator("solve").outputs(w)
        for ev in ("auto", "schur"):
            assert rel_err(M.with_evaluator(ev).outputs(w), Ys) < 1e-11, (M.kind, ev)


def test_descriptor_and_aero_rows_reproduce_the_outputs(prob, dense):
    rng = np.random.default_rng(7)
    for M in _models(prob, dense):
        Dm = M.descriptor()
        ar = M.aero_rows()
        k, m = M.n_states, M.n_inputs
        for wi in (0.0, 0.7, 1.9):
            lam = 1j * wi
            mu = lam - Dm.shift
            z = np.linalg.solve(Dm.A - mu * Dm.E, Dm.B0 + 1j * wi * Dm.B1 + wi**2 * Dm.B2)
            y = Dm.C @ z + Dm.D0 + 1j * wi * Dm.D1 + wi**2 * Dm.D2
            assert rel_err(y, M.outputs(wi)) < 1e-10
            h = rng.standard_normal(m)
            x = np.concatenate([z @ h, h, lam * h])
            scale = (np.abs(ar.P).max() + np.abs(ar.R).max()) * np.abs(x).max()
            assert np.abs(ar.P @ x - lam * (ar.R @ x)).max() < 1e-12 * scale
            assert np.abs(ar.Cy @ x + lam * (ar.Cy_lam @ x) - M.outputs(wi) @ h).max() < 1e-10
        assert ar.P.shape == (k, k + 2 * m) and ar.Cy.shape == (2, k + 2 * m)


def test_model_is_immutable_and_checks_shapes(prob, dense):
    M = _models(prob, dense)[0]
    with pytest.raises(ValueError):
        M.C[0, 0] = 1.0
    with pytest.raises(Exception):
        M.shift = 1.0
    with pytest.raises(ValueError):
        FrequencyModel(np.eye(3), np.eye(2), np.zeros((3, 3, 1)), np.zeros((1, 3)), None)
    M2 = M.with_outputs(np.ones((1, prob[0].n)))
    assert M2.n_outputs == 1
    assert np.allclose(M2.outputs(0.5)[0], np.ones(prob[0].n) @ M.field(0.5))


def test_performance_build_and_evaluate():
    """Arnoldi k = 40 on n = 7000 beyond the LU: a fraction of a second; 200 frequencies of a k = 200 model: ms.
    (Typical on this machine, single-threaded BLAS: 0.1 s and 0.4 ms; the bounds leave room for a busy machine.)"""
    P, b, T = body_problem(100, 70, 10.0, 7.0)
    assert P.n == 7000
    F = P.factor(0.5 + 0.5j)
    M = arnoldi_rom(P, b, 40, shift=0.5 + 0.5j, T=T, factor=F)
    assert M.info["build_seconds"] < 1.0
    Pm, bm, Tm = body_problem()
    M200 = arnoldi_rom(Pm, bm, 200, shift=0.5 + 0.5j, T=Tm)
    w = np.linspace(0, 2, 200)
    M200.outputs(w)
    t = min(_timed(lambda: M200.outputs(w)) for _ in range(5))
    assert t < 0.02, t


def _timed(f):
    t0 = time.perf_counter()
    f()
    return time.perf_counter() - t0
