"""Eigenmodes of the quadratic pencil (core/eigenmodes.py) against dense references.

Test pencils behave like the linearised unsteady potential: a convected wave equation with damping on a rectangle
(finite differences, nonsymmetric, complex eigenvalues in the left half plane, dense near the origin), radiation
rows (A2 = 0, A1 != 0) and algebraic wall/Dirichlet rows (A1 = A2 = 0) so that A2 is singular; plus a small random
pencil. References: scipy.linalg.eig of the 2n x 2n state-space pencil (8), dense solves.
"""
from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from eigenfoil.core.eigenmodes import (Box, Circle, QuadraticPencil, blas_threads, box, circle, count, eigenmodes,
                             spectrum_from_vectors)

EIG_TOL = 1e-8  # eigenvalues (|lam| ~ 1): Krylov vs dense
RES_TOL = 1e-8  # residuals relative to the pencil, biorthogonality


# ----------------------------------------------------------------------------------------------------------------------
# Test pencils (also used by tests/test_rom.py)
# ----------------------------------------------------------------------------------------------------------------------

def convected_wave(nx=26, ny=16, Lx=10.0, Ly=6.0, mach=0.5, damping=0.05):
    """(1/c^2)(d/dt + U d/dx)^2 phi - lap phi + (gamma/c^2) dphi/dt = 0 on [0, Lx] x [0, Ly], e^{lam t}.

    Q(lam) = A0 + lam A1 - lam^2 A2 = -(lam^2 M + lam C + K) on interior rows: A2 = diag(1/c^2) (mass-like),
    A1 = -(2 U Dx + gamma)/c^2, A0 = lap - (U^2/c^2) Dxx. Rows x = 0, Lx: radiation phi_t + (U -/+ c) phi_x = 0
    (A2 row zero, A1 row e_i); y = 0: wall (Neumann, algebraic); y = Ly: Dirichlet (algebraic). Variable c and a
    sheared U(y) avoid symmetric (multiple) eigenvalues. Returns (A0, A1, A2, coordinates).
    """
    hx, hy = Lx / (nx - 1), Ly / (ny - 1)
    x, y = np.linspace(0, Lx, nx), np.linspace(0, Ly, ny)
    X, Y = np.meshgrid(x, y, indexing="ij")
    idx = np.arange(nx * ny).reshape(nx, ny)
    c = 1.0 + 0.15 * np.sin(1.3 * X + 0.4) * np.cos(0.7 * Y)
    U = mach * (0.8 + 0.4 * Y / Ly)
    m = 1.0 / c**2
    trip = [([], [], []) for _ in range(3)]

    def add(k, i, j, v):
        trip[k][0].append(i)
        trip[k][1].append(j)
        trip[k][2].append(v)

    for a in range(nx):
        for b in range(ny):
            i = idx[a, b]
            if a == 0:
                s_ = U[a, b] - c[a, b]
                add(0, i, idx[1, b], s_ / hx), add(0, i, i, -s_ / hx), add(1, i, i, 1.0)
            elif a == nx - 1:
                s_ = U[a, b] + c[a, b]
                add(0, i, i, s_ / hx), add(0, i, idx[a - 1, b], -s_ / hx), add(1, i, i, 1.0)
            elif b == 0:
                add(0, i, idx[a, 1], 1 / hy), add(0, i, i, -1 / hy)
            elif b == ny - 1:
                add(0, i, i, 1.0)
            else:
                mi, u = m[a, b], U[a, b]
                add(2, i, i, mi)
                add(1, i, idx[a + 1, b], -mi * u / hx), add(1, i, idx[a - 1, b], mi * u / hx)
                add(1, i, i, -mi * damping)
                cxx, cyy = (1 - mi * u * u) / hx**2, 1 / hy**2
                add(0, i, idx[a + 1, b], cxx), add(0, i, idx[a - 1, b], cxx), add(0, i, i, -2 * cxx - 2 * cyy)
                add(0, i, idx[a, b + 1], cyy), add(0, i, idx[a, b - 1], cyy)
    n = nx * ny
    mats = [sp.csr_matrix((v, (r, cc)), shape=(n, n)) for r, cc, v in trip]
    return mats[0], mats[1], mats[2], (X.ravel(), Y.ravel())


def random_pencil(n=40, nzero=6, seed=1):
    """Dense random A0 (diagonally shifted), A1, A2 with nzero zero rows of A2."""
    rng = np.random.default_rng(seed)
    A0 = rng.standard_normal((n, n)) + 3 * np.eye(n)
    A1 = 0.5 * rng.standard_normal((n, n))
    A2 = 0.3 * rng.standard_normal((n, n))
    A2[rng.choice(n, nzero, replace=False)] = 0
    return sp.csr_matrix(A0), sp.csr_matrix(A1), sp.csr_matrix(A2)


def dense_state(A0, A1, A2):
    """calA, calB of (8) with G = I, dense, built here independently of core."""
    A0, A1, A2 = (np.asarray(M.todense()) for M in (A0, A1, A2))
    n = A0.shape[0]
    I, Z = np.eye(n), np.zeros((n, n))
    return np.block([[A1, A0], [I, Z]]), np.block([[A2, Z], [Z, I]])


def dense_eigenvalues(A0, A1, A2):
    calA, calB = dense_state(A0, A1, A2)
    lam = sla.eig(calA, calB, right=False)
    return lam[np.isfinite(lam) & (np.abs(lam) < 1e10)]


def dense_spectrum(pencil: QuadraticPencil, sigma=0.0):
    """All finite eigenpairs from the dense 2n x 2n QZ: x2 = lower block of x, psi = upper block of conj(vl)."""
    calA, calB = dense_state(pencil.A0, pencil.A1, pencil.A2)
    lam, vl, vr = sla.eig(calA, calB, left=True, right=True)
    # Infinite eigenvalues in a Jordan block of size 2 (the algebraic rows of a pencil) come out of QZ as
    # |lam| ~ 1/sqrt(eps) ~ 1e8, not as inf: anything beyond 1e6 is infinite (the finite ones here are O(1-100)).
    fin = np.isfinite(lam) & (np.abs(lam) < 1e6)
    n = pencil.n
    # scipy: vl^H calA = lam vl^H calB, so y = conj(vl) satisfies y^T calA = lam y^T calB
    return spectrum_from_vectors(pencil, lam[fin], vr[n:, fin], np.conj(vl[:n, fin]), sigma=sigma, reason="dense")


def match(ref, got):
    """Max over ref of the distance to the nearest value of got, and vice versa."""
    if len(ref) == 0 and len(got) == 0:
        return 0.0
    D = np.abs(np.asarray(ref)[:, None] - np.asarray(got)[None, :])
    return max(D.min(axis=1).max(), D.min(axis=0).max())


# ----------------------------------------------------------------------------------------------------------------------
# Fixtures
# ----------------------------------------------------------------------------------------------------------------------

@pytest.fixture(scope="module", autouse=True)
def single_threaded_blas():
    """Small BLAS calls (ARPACK) are 10-100x slower threaded on a busy shared machine: see core.eigenmodes."""
    with blas_threads(1):
        yield


@pytest.fixture(scope="module")
def wave():
    A0, A1, A2, _ = convected_wave()
    P = QuadraticPencil(A0, A1, A2)
    return P, dense_eigenvalues(A0, A1, A2)


@pytest.fixture(scope="module")
def rand():
    A = random_pencil()
    return QuadraticPencil(*A), dense_eigenvalues(*A)


# ----------------------------------------------------------------------------------------------------------------------
# Algebra: shift identity, state-space form, operators, left vectors
# ----------------------------------------------------------------------------------------------------------------------

def test_shift_identity_Q_equals_Qs_of_lam_minus_s(rand):
    """(28)-(29): Q(lam) = Q_s(lam - s) with A0s = A0 + s A1 - s^2 A2, A1s = A1 - 2 s A2, A2s = A2."""
    P, _ = rand
    rng = np.random.default_rng(0)
    for s in (0.5 + 0.5j, -0.3 + 1.2j, 0.7):
        A0s = P.A0 + s * P.A1 - s**2 * P.A2
        A1s = P.A1 - 2 * s * P.A2
        Ps = P.shifted(s)
        assert spla.norm(Ps.A0 - A0s) == 0 and spla.norm(Ps.A1 - A1s) == 0 and spla.norm(Ps.A2 - P.A2) == 0
        for lam in rng.standard_normal(4) + 1j * rng.standard_normal(4):
            mu = lam - s
            diff = (P.Q(lam) - (A0s + mu * A1s - mu**2 * P.A2)).toarray()
            assert np.abs(diff).max() <= 1e-13 * (1 + abs(lam)) ** 2 * np.abs(P.A0.toarray()).max()
            # the right-hand side transforms the same way: b(lam) = b_s(mu)
            b0, b1, b2 = rng.standard_normal((3, P.n))
            b_lam = b0 + lam * b1 - lam**2 * b2
            b_mu = (b0 + s * b1 - s**2 * b2) + mu * (b1 - 2 * s * b2) - mu**2 * b2
            assert np.abs(b_lam - b_mu).max() <= 1e-12 * (1 + abs(lam)) ** 2


def test_state_space_form_gives_the_same_phi_as_7(rand):
    """(calA - j w calB) u = [b ; 0] with u = [j w phi ; phi] and (7) give the same phi (constant b)."""
    P, _ = rand
    calA, calB = dense_state(P.A0, P.A1, P.A2)
    rng = np.random.default_rng(1)
    b = rng.standard_normal(P.n)
    for w in (0.0, 0.4, 1.7):
        phi = np.linalg.solve((P.A0 + 1j * w * P.A1 + w**2 * P.A2).toarray(), b)
        u = np.linalg.solve(calA - 1j * w * calB, np.concatenate([b, np.zeros(P.n)]))
        assert np.allclose(u[P.n:], phi, rtol=0, atol=1e-12 * np.abs(phi).max())
        assert np.allclose(u[:P.n], 1j * w * phi, rtol=0, atol=1e-12 * np.abs(phi).max())


def test_shift_invert_operators_match_dense_solves(rand):
    """K = calA_s^{-1} calB (and its transposed-pencil version) from one n x n LU equals the dense 2n x 2n solve."""
    P, _ = rand
    s = 0.3 + 0.8j
    F = P.factor(s)
    Ps = P.shifted(s)
    calAs, calB = dense_state(Ps.A0, Ps.A1, Ps.A2)
    calAsT, calBT = dense_state(Ps.A0.T, Ps.A1.T, Ps.A2.T)
    rng = np.random.default_rng(2)
    V = rng.standard_normal((2 * P.n, 3)) + 1j * rng.standard_normal((2 * P.n, 3))
    ref = np.linalg.solve(calAs, calB @ V)
    assert np.abs(F.apply(V) - ref).max() <= 1e-11 * np.abs(ref).max()
    refT = np.linalg.solve(calAsT, calBT @ V)
    assert np.abs(F.apply(V, transpose=True) - refT).max() <= 1e-11 * np.abs(refT).max()
    # unshifted coordinates: (calA - s calB)^{-1} calB is the same operator under u_s = [u1 - s u2 ; u2]
    calA, _ = dense_state(P.A0, P.A1, P.A2)
    Tm = np.block([[np.eye(P.n), -s * np.eye(P.n)], [np.zeros((P.n, P.n)), np.eye(P.n)]])
    Ku = np.linalg.solve(calA - s * calB, calB)
    assert np.abs(Tm @ Ku @ np.linalg.inv(Tm) - np.linalg.solve(calAs, calB)).max() < 1e-10
    # state_solve = calA_s^{-1}
    assert np.abs(F.state_solve(V) - np.linalg.solve(calAs, V)).max() <= 1e-11 * np.abs(V).max() * 1e3


def test_left_vector_is_the_first_block_and_normalisation(rand):
    """y^T calA = lam y^T calB: y = [psi ; (lam A2 - A1)^T psi] with psi^T Q(lam) = 0; y^T calB x = 1."""
    P, _ = rand
    S = dense_spectrum(P)
    calA, calB = dense_state(P.A0, P.A1, P.A2)
    X, Y = S.state_right(), S.state_left(P)
    lam = S.eigenvalues
    assert np.abs(Y.T @ calA - lam[:, None] * (Y.T @ calB)).max() < 1e-9
    assert np.abs(calA @ X - (calB @ X) * lam).max() < 1e-9
    M = Y.T @ calB @ X
    assert np.abs(np.diag(M) - 1).max() < 1e-9
    assert np.abs(M - np.diag(np.diag(M))).max() < 1e-8
    assert S.left_residuals.max() < 1e-12 and S.residuals.max() < 1e-12
    # shifted state vectors: same normalisation y_s^T calB x_s = 1 with calA_s
    s = 0.4 + 0.3j
    Ps = P.shifted(s)
    calAs, _ = dense_state(Ps.A0, Ps.A1, Ps.A2)
    Xs, Ys = S.state_right(s), S.state_left(P, s)
    assert np.abs(Ys.T @ calAs - (lam - s)[:, None] * (Ys.T @ calB)).max() < 1e-9
    assert np.abs(np.diag(Ys.T @ calB @ Xs) - 1).max() < 1e-9


# ----------------------------------------------------------------------------------------------------------------------
# Krylov eigenvalues in regions against the dense spectrum
# ----------------------------------------------------------------------------------------------------------------------

def check_region(P, lam_dense, S, region):
    inside = lam_dense[region.contains(lam_dense)]
    assert S.complete, S.reason
    assert len(S) == len(inside), (len(S), len(inside), S.reason)
    assert match(inside, S.eigenvalues) < EIG_TOL
    assert S.residuals.max() < RES_TOL and S.left_residuals.max() < RES_TOL
    assert S.biorthogonality < RES_TOL
    # biorthogonality with the dense state-space matrices, y_i^T calB x_k = delta_ik
    _, calB = dense_state(P.A0, P.A1, P.A2)
    M = S.state_left(P).T @ (calB @ S.state_right())
    assert np.abs(M - np.eye(len(S))).max() < RES_TOL
    # left vectors: psi^T Q(lam) ~ 0, right: Q(lam) x2 ~ 0 (independently of the Spectrum's own residuals)
    for i in range(len(S)):
        Q = P.Q(S.eigenvalues[i])
        nq = spla.norm(P.A0) + abs(S.eigenvalues[i]) * spla.norm(P.A1) + abs(S.eigenvalues[i]) ** 2 * spla.norm(P.A2)
        assert np.linalg.norm(Q.T @ S.left[:, i]) / np.linalg.norm(S.left[:, i]) / nq < RES_TOL
        assert np.linalg.norm(Q @ S.right[:, i]) / nq < RES_TOL


@pytest.mark.parametrize("region", [circle(0.0, 0.5, 0.8), circle(-0.2, 1.0, 1.5)])
def test_circle_matches_dense(wave, region):
    P, lam = wave
    # no dense eigenvalue within 1e-6 of the boundary (otherwise "inside" is ambiguous at the tolerance)
    assert np.min(np.abs(np.abs(lam - region.center) - region.radius)) > 1e-6
    S = eigenmodes(P, region=region, k0=8)
    assert S.sigma == region.center
    check_region(P, lam, S, region)
    assert S.rounds >= 2  # k0 = 8 is too small: the request had to grow


def test_box_matches_dense_including_real_eigenvalues_on_its_edge(wave):
    """A box on the upper half plane Im >= 0 keeps the real eigenvalues (round-off sign of Im notwithstanding)."""
    P, lam = wave
    region = box(-0.5, 0.1, 0.0, 2.5)
    assert np.any(np.abs(lam.imag) < 1e-12) and np.any(region.contains(lam[np.abs(lam.imag) < 1e-12]))
    S = eigenmodes(P, region=region, k0=16)
    assert S.sigma == region.default_sigma()
    check_region(P, lam, S, region)


def test_box_with_shift_off_centre(wave):
    P, lam = wave
    region = box(-0.6, 0.0, 0.3, 1.6)
    S = eigenmodes(P, region=region, sigma=0.2 + 1.0j)
    assert S.sigma == 0.2 + 1.0j
    check_region(P, lam, S, region)


def test_count_returns_the_nearest_not_conjugate_pairs(wave):
    """count(N) at a complex shift: the N eigenvalues nearest sigma (cf. eigs with a complex sigma on a real
    matrix, which returns conjugate pairs)."""
    P, lam = wave
    sigma = 0.1 + 1.2j
    S = eigenmodes(P, region=count(12), sigma=sigma)
    near = lam[np.argsort(np.abs(lam - sigma))[:12]]
    assert len(S) == 12 and S.complete
    assert match(near, S.eigenvalues) < EIG_TOL
    assert np.all(S.eigenvalues.imag > 0)  # none of the conjugates in the lower half plane
    assert np.all(np.diff(np.abs(S.eigenvalues - sigma)) >= 0)


def test_random_pencil_circle(rand):
    P, lam = rand
    region = circle(0.5, 0.5, 1.6)
    assert np.min(np.abs(np.abs(lam - region.center) - region.radius)) > 1e-6
    S = eigenmodes(P, region=region)
    check_region(P, lam, S, region)


def test_growth_callback_and_incomplete(wave):
    P, lam = wave
    region = circle(-0.2, 1.0, 1.5)
    events = []
    S = eigenmodes(P, region=region, k0=4, callback=events.append)
    stages = [e.stage for e in events if e.stage != "iterate"]
    assert stages.count("right") == S.rounds >= 3 and stages[-2:] == ["left", "done"]
    rights = [e for e in events if e.stage == "right"]
    assert all(r1.requested > r0.requested for r0, r1 in zip(rights, rights[1:]))
    assert rights[-1].farthest > region.radius and all(r.farthest <= region.radius for r in rights[:-1])
    assert any(e.stage == "iterate" and e.matvecs > 0 for e in events)
    assert len(events[-1].eigenvalues) == len(S)
    # a request cap below the region's count: reported incomplete, with a reason
    S2 = eigenmodes(P, region=region, k0=8, max_request=20)
    assert not S2.complete and "maximum" in S2.reason
    assert len(S2) <= 20


def test_spectrum_object(wave):
    P, lam = wave
    region = circle(0.0, 0.5, 0.8)
    S = eigenmodes(P, region=region)
    assert S.count_abs_lt(0.9) == int(np.sum(np.abs(S.eigenvalues) < 0.9))
    assert np.allclose(S.residuals, S.residuals_abs / P.pencil_norm(S.eigenvalues))
    with pytest.raises(ValueError):
        S.eigenvalues[0] = 0  # read-only
    sub = S.select(circle(0.0, 0.5, 0.5))
    assert len(sub) == int(np.sum(np.abs(S.eigenvalues - 0.5j) <= 0.5))
    assert np.allclose(np.linalg.norm(S.right, axis=0), 1)
    assert "complete = True" in S.summary()
    assert isinstance(region, Circle) and isinstance(box(0, 1, 0, 1), Box)


def test_singular_shift_is_reported():
    A0 = sp.csr_matrix(np.diag([1.0, 2.0, 3.0]))
    P = QuadraticPencil(A0, sp.csr_matrix((3, 3)), sp.identity(3, format="csr"))
    with pytest.raises(ValueError, match="singular"):
        P.factor(1.0)  # Q(1) = diag(0, 1, 2)
