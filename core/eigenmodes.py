"""Eigenmodes of the quadratic pencil of the linearised unsteady flow, near a complex shift, by shift-invert Krylov.

Generic over matrices: nothing here knows about airfoils. The full-order system is, per motion, equation (7)

    (A0 + j w A1 + w^2 A2) phi = b0 + j w b1 + w^2 b2,        w = omega_bar (chord based, >= 0)

and with lam = j w (so w^2 = -lam^2) its left-hand side is the quadratic pencil

    Q(lam) = A0 + lam A1 - lam^2 A2.

State-space form (8), G = I, u = [lam phi ; phi]:

    calA = [[A1, A0], [I, 0]],   calB = [[A2, 0], [0, I]],   (calA - lam calB) u = [b ; 0]

(row 2: u1 = lam u2; row 1: lam A1 phi + A0 phi - lam^2 A2 phi = Q(lam) phi). Eigenvalues lam of
calA x = lam calB x are those of Q: x = [lam x2 ; x2] with Q(lam) x2 = 0.

Left eigenvectors, y^T calA = lam y^T calB, y = [y1 ; y2]. Block column 2 gives y1^T A0 = lam y2^T, block column 1
gives y1^T A1 + y2^T = lam y1^T A2, so

    y2 = (lam A2 - A1)^T y1     and     y1^T Q(lam) = 0.

So the left vector psi of the quadratic pencil (psi^T Q(lam) = 0) is the FIRST block of y in the ordering
u = [lam phi ; phi] used here (and in the paper's (8)); ``Spectrum.left`` holds psi. For the normalisation

    y^T calB x = lam psi^T A2 x2 + psi^T (lam A2 - A1) x2 = psi^T (2 lam A2 - A1) x2 = -psi^T Q'(lam) x2,

and for two eigenpairs y_i^T calB x_k = psi_i^T ((lam_i + lam_k) A2 - A1) x2_k, which vanishes for lam_i != lam_k
(biorthogonality). The eigenmode ROM formula (11) divides by y_i^T calB x_i, so this is the normalisation used:
``right`` has unit 2-norm columns (largest entry real positive), ``left`` is scaled so that y_i^T calB x_i = 1.

Complex shift (28)-(29). With lam = s + mu:

    Q(s + mu) = (A0 + s A1 - s^2 A2) + mu (A1 - 2 s A2) - mu^2 A2 = Q_s(mu),
    A0s = A0 + s A1 - s^2 A2 = Q(s),   A1s = A1 - 2 s A2,   A2s = A2,

the same signs as equations.md (28)-(29) for this A2 convention (``QuadraticPencil.shifted``; tested). The right
hand side transforms the same way: b0s = b0 + s b1 - s^2 b2, b1s = b1 - 2 s b2, b2s = b2. The shifted state is
u_s = [mu phi ; phi], calA_s = [[A1s, A0s], [I, 0]], calB unchanged; eigenvectors x_s = [mu x2 ; x2], left vectors
y_s = [psi ; (mu A2 - A1s)^T psi] = [psi ; ((lam + s) A2 - A1)^T psi], and y_s^T calB x_s = psi^T (2 lam A2 - A1) x2
is the same number as without the shift.

Shift-invert operator, with ONE sparse LU of the n x n matrix Q(sigma) (never a 2n x 2n LU). In shifted coordinates
K = calA_sigma^{-1} calB has eigenvalues theta = 1/(lam - sigma) (the same operator as (calA - sigma calB)^{-1} calB
in the coordinates u, up to the similarity [[I, -sigma I], [0, I]]). Applying it to v = [v1 ; v2]: solve
calA_sigma w = [A2 v1 ; v2]; row 2 gives w1 = v2, row 1 gives A1s w1 + Q(sigma) w2 = A2 v1, i.e.

    w1 = v2,     Q(sigma) w2 = A2 v1 - A1s v2,      A1s = A1 - 2 sigma A2.

(In the unshifted coordinates the same derivation gives w1 = v2 + sigma w2, Q(sigma) w2 = A2 v1 - (A1 - sigma A2) v2.)
Its eigenvectors are x_s = [mu x2 ; x2]; x2 is taken as the least-squares fit of both blocks,
(x_s2 + conj(mu) x_s1) / (1 + |mu|^2), so neither a small nor a large |mu| costs accuracy.

Left vectors: the left eigenvectors of Q are the right eigenvectors of the transposed pencil
Q(lam)^T = A0^T + lam A1^T - lam^2 A2^T, whose operator uses the SAME LU, transposed (``Factor.solve(trans='T')``, :mod:`core.sparse_lu`):

    w1 = v2,     Q(sigma)^T w2 = A2^T v1 - A1s^T v2.

(The transpose of the operator itself, calA_sigma^{-T} calB^T, would do as well: its eigenvectors are the left state
vectors y_s = [psi ; (mu A2 - A1s)^T psi], w1 = Q(sigma)^{-T} v2, w2 = A2^T v1 - A1s^T w1. The transposed pencil is
used because its eigenvectors [mu psi ; psi] have the same balance as the right ones, so psi is extracted the same
way, whatever the scaling of A1 and A2.)

Both operators are complex (sigma is complex): scipy's ``eigs`` is called with a complex LinearOperator, so that
ARPACK's complex driver returns the eigenvalues of largest |theta|, i.e. nearest sigma (``eigs(A, sigma=complex)`` on
a real matrix would return conjugate pairs instead; scipy's own documentation of eigs).

Region completeness. ``eigs`` returns the k eigenvalues of largest |theta| = 1/|lam - sigma|, i.e. the k nearest
sigma. For a region R with bound rho = max over z in R of |z - sigma|, every eigenvalue inside R is found once the
farthest of the k converged eigenvalues is farther than rho (|theta_k| < 1/rho). Otherwise the request k is grown
(k -> 1.25 k (rho / d_k)^alpha with the local density exponent alpha = log2(N(d_k) / N(d_k / 2)) in [1, 2] of the
converged values, at least k + 16, at most 4 k) and eigs is called again; the left-vector run then asks only for the
eigenvalues up to the farthest one kept, plus a margin. The result reports ``complete`` and a ``reason``. (This trusts ARPACK to return the k nearest;
tests/test_eigenmodes.py checks it against dense QZ, including regions with real eigenvalues on their edge. ARPACK
gives no intermediate Ritz values, so the callback reports operator applications during a run and the converged
eigenvalues after each run.)

Residuals (per eigenvalue, vectors of unit norm): ``residuals_abs = ||Q(lam) x2|| / ||x2||`` and
``residuals = residuals_abs / (||A0||_F + |lam| ||A1||_F + |lam|^2 ||A2||_F)``, the normwise backward error of
Tisseur (2000) evaluated with Frobenius norms instead of 2-norms (Frobenius >= 2-norm, so this is a slight
underestimate of the backward error, by at most a factor sqrt(rank)). The same two for the left vectors,
||Q(lam)^T psi|| / ||psi||.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.optimize import linear_sum_assignment

from . import sparse_lu
from .blas import blas_threads
from .regions import BOUNDARY_SLACK, Box, Circle, Count, Region, box, circle, count

__all__ = [
    "QuadraticPencil", "PencilFactor", "Circle", "Box", "Count", "circle", "box", "count", "Region",
    "Spectrum", "Progress", "eigenmodes", "spectrum_from_vectors", "as_pencil", "blas_threads",
]


# ----------------------------------------------------------------------------------------------------------------------
# The pencil and its factorisation at a shift
# ----------------------------------------------------------------------------------------------------------------------

class QuadraticPencil:
    """Q(lam) = A0 + lam A1 - lam^2 A2 (equation (7) with lam = j omega_bar); real or complex sparse n x n.

    Matrices are stored in CSR (fast products); transposes are formed lazily for the left-vector operator.
    ``local``: if given, the unknowns from this index on are element-local auxiliary unknowns (those of the absorbing
    layer), eliminated before each LU (core.sparse_lu.factorise(eliminate=...)).
    """

    def __init__(self, A0, A1, A2, local: int | None = None):
        mats = [sp.csr_matrix(A) for A in (A0, A1, A2)]
        n = mats[0].shape[0]
        for A in mats:
            if A.shape != (n, n):
                raise ValueError(f"pencil matrices must all be {n} x {n}, got {A.shape}")
        self.A0, self.A1, self.A2 = mats
        self.n = n
        self.local = local
        self._norms = None
        self._transposed = None

    @property
    def dtype(self):
        """The common numpy dtype of A0, A1 and A2."""
        return np.result_type(self.A0.dtype, self.A1.dtype, self.A2.dtype)

    def Q(self, lam) -> sp.csr_matrix:
        """The sparse matrix Q(lam)."""
        return (self.A0 + lam * self.A1 - (lam * lam) * self.A2).tocsr()

    def apply(self, lam, X):
        """Q(lam) X for a scalar lam, or column by column Q(lam_i) X[:, i] for a vector lam (len = X.shape[1])."""
        X = np.asarray(X)
        lam = np.asarray(lam)
        if lam.ndim == 0:
            return self.A0 @ X + lam * (self.A1 @ X) - lam * lam * (self.A2 @ X)
        return self.A0 @ X + (self.A1 @ X) * lam - (self.A2 @ X) * (lam * lam)

    def shifted(self, s) -> "QuadraticPencil":
        """The pencil in mu = lam - s: Q_s(mu) = A0s + mu A1s - mu^2 A2s = Q(s + mu), equations (28)-(29)."""
        return QuadraticPencil(self.A0 + s * self.A1 - s * s * self.A2, self.A1 - 2 * s * self.A2, self.A2,
                               self.local)

    def transposed(self) -> "QuadraticPencil":
        """Q(lam)^T: its right eigenvectors are the left eigenvectors of Q."""
        if self._transposed is None:
            t = QuadraticPencil(self.A0.T, self.A1.T, self.A2.T)  # the transposed local block is upper triangular
            t._transposed = self
            t._norms = self._norms
            self._transposed = t
        return self._transposed

    @property
    def norms(self) -> tuple[float, float, float]:
        """Frobenius norms (||A0||, ||A1||, ||A2||), used to make residuals relative."""
        if self._norms is None:
            self._norms = tuple(float(spla.norm(A)) if A.nnz else 0.0 for A in (self.A0, self.A1, self.A2))
        return self._norms

    def pencil_norm(self, lam):
        """||A0|| + |lam| ||A1|| + |lam|^2 ||A2|| (Frobenius norms), vectorised over lam."""
        a0, a1, a2 = self.norms
        r = np.abs(np.asarray(lam))
        return a0 + r * a1 + r * r * a2

    def lu(self, M):
        """The sparse LU (core.sparse_lu) of a matrix with this pencil's pattern, e.g. Q(sigma): the element-local
        auxiliary unknowns eliminated first if there are any, else with the cached nested-dissection ordering of the
        union pattern of A0, A1, A2."""
        if self.local is not None:
            return sparse_lu.factorise(M, eliminate=self.local)
        return sparse_lu.factorise(M, sparse_lu.ordering(self.A0, self.A1, self.A2))

    def factor(self, sigma) -> "PencilFactor":
        """One complex sparse LU of Q(sigma) (n x n, :func:`core.sparse_lu.factorise` with the cached ordering of the
        union pattern of A0, A1, A2), shared by eigensolvers and reductors at this shift."""
        return PencilFactor(self, sigma)

    def state_matrices(self):
        """calA, calB of equation (8) with G = I (2n x 2n sparse; for tests and small problems only)."""
        n = self.n
        I = sp.identity(n, format="csr")
        calA = sp.block_array([[self.A1, self.A0], [I, None]], format="csr")
        calB = sp.block_array([[self.A2, None], [None, I]], format="csr")
        return calA, calB


def as_pencil(A0, A1=None, A2=None) -> QuadraticPencil:
    """A QuadraticPencil from a pencil or from three matrices."""
    if isinstance(A0, QuadraticPencil):
        return A0
    if A1 is None or A2 is None:
        raise TypeError("pass a QuadraticPencil or the three matrices A0, A1, A2")
    return QuadraticPencil(A0, A1, A2)


class PencilFactor:
    """The complex sparse LU of Q(sigma) and the shift-invert Krylov operators built on it (see module docstring).

    ``solve(R, trans)`` solves Q(sigma) X = R ('N') or Q(sigma)^T X = R ('T'). ``apply(V, transpose)`` applies
    K = calA_sigma^{-1} calB (shifted coordinates, eigenvalues 1/(lam - sigma)) to the columns of the 2n x b array V,
    for the pencil (transpose=False) or for its transpose (left vectors). One LU solve per column.
    """

    def __init__(self, pencil: QuadraticPencil, sigma):
        t0 = time.perf_counter()
        self.pencil = pencil
        self.sigma = complex(sigma)
        Qs = pencil.Q(self.sigma).astype(complex).tocsc()
        try:
            self.lu = pencil.lu(Qs)
        except RuntimeError as exc:  # "Factor is exactly singular"
            raise ValueError(f"Q(sigma) is singular at sigma = {self.sigma}: move the shift ({exc})") from None
        self.A1s = (pencil.A1 - 2 * self.sigma * pencil.A2).astype(complex).tocsr()
        self._A1sT = None
        self._A2T = None
        self.n_solves = 0
        self.seconds = time.perf_counter() - t0

    @property
    def n(self) -> int:
        """Size n of the pencil (the state space of K is 2n)."""
        return self.pencil.n

    def solve(self, R, trans: str = "N"):
        """X with Q(sigma) X = R ('N') or Q(sigma)^T X = R ('T'), complex; counts one solve per column."""
        R = np.asarray(R, dtype=complex)
        self.n_solves += 1 if R.ndim == 1 else R.shape[1]
        return self.lu.solve(R, trans=trans)

    def apply(self, V, transpose: bool = False):
        """K V with K = calA_sigma^{-1} calB: [V2 ; Q(sigma)^{-1} (A2 V1 - A1s V2)] (or the transposed pencil's)."""
        V = np.asarray(V)
        n = self.n
        V1, V2 = V[:n], V[n:]
        if transpose:
            if self._A2T is None:
                self._A2T = self.pencil.A2.T.tocsr()
                self._A1sT = self.A1s.T.tocsr()
            W2 = self.solve(self._A2T @ V1 - self._A1sT @ V2, trans="T")
        else:
            W2 = self.solve(self.pencil.A2 @ V1 - self.A1s @ V2)
        return np.concatenate([np.asarray(V2, dtype=complex), W2], axis=0)

    def state_solve(self, R):
        """calA_sigma^{-1} [R1 ; R2] = [R2 ; Q(sigma)^{-1} (R1 - A1s R2)] (static corrections, starting blocks)."""
        R = np.asarray(R)
        n = self.n
        R1, R2 = R[:n], R[n:]
        return np.concatenate([np.asarray(R2, dtype=complex), self.solve(R1 - self.A1s @ R2)], axis=0)

    def linear_operator(self, transpose: bool = False, counter: Callable[[int], None] | None = None):
        """K (or the transposed pencil's) as a 2n x 2n scipy LinearOperator; counter(b), if given, is called
        for each product on b columns."""
        n2 = 2 * self.n

        def mv(v):
            if counter is not None:
                counter(1)
            return self.apply(v.reshape(-1, 1), transpose).ravel()

        def mm(V):
            if counter is not None:
                counter(V.shape[1])
            return self.apply(V, transpose)

        return spla.LinearOperator((n2, n2), matvec=mv, matmat=mm, dtype=complex)


# ----------------------------------------------------------------------------------------------------------------------
# Result objects
# ----------------------------------------------------------------------------------------------------------------------

def _frozen(a):
    if a is None:
        return None
    a = np.asarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Spectrum:
    """Eigenvalues and right/left eigenvectors of Q(lam) = A0 + lam A1 - lam^2 A2 (read-only arrays).

    eigenvalues   (m,)   lam (unshifted, chord-based reduced complex frequency), sorted by |lam - sigma|
    right         (n, m) x2, unit 2-norm, largest entry real positive; Q(lam) x2 = 0
    left          (n, m) psi, psi^T Q(lam) = 0, scaled so that y^T calB x = psi^T (2 lam A2 - A1) x2 = 1
                         (None if left vectors were not requested)
    residuals     (m,)   ||Q x2|| / (||x2|| (||A0|| + |lam| ||A1|| + |lam|^2 ||A2||)), Frobenius norms
    residuals_abs (m,)   ||Q x2|| / ||x2||
    left_residuals, left_residuals_abs: the same for psi with Q^T
    biorthogonality      max_{i != k} |y_i^T calB x_k| (with y_i^T calB x_i = 1); nan without left vectors
    sigma, region, complete, reason, seconds, requested (final number of eigenvalues asked of eigs), rounds
    """

    eigenvalues: np.ndarray
    right: np.ndarray
    left: np.ndarray | None
    residuals: np.ndarray
    residuals_abs: np.ndarray
    left_residuals: np.ndarray | None
    left_residuals_abs: np.ndarray | None
    biorthogonality: float
    sigma: complex
    region: Any
    complete: bool
    reason: str
    seconds: float
    requested: int = 0
    rounds: int = 0
    extra: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.eigenvalues.shape[0])

    @property
    def n(self) -> int:
        """Size n of the pencil (rows of the eigenvectors)."""
        return int(self.right.shape[0])

    def count_abs_lt(self, r: float) -> int:
        """Number of eigenvalues with |lam| < r (the paper's Figs. 3-5 count |lam| < 1 and < 2)."""
        return int(np.count_nonzero(np.abs(self.eigenvalues) < r))

    def select(self, mask) -> "Spectrum":
        """The sub-spectrum of the eigenpairs where mask (bool array, or a region) holds."""
        if hasattr(mask, "contains"):
            mask = mask.contains(self.eigenvalues)
        mask = np.asarray(mask, dtype=bool)
        pick = lambda a: None if a is None else a[..., mask]  # noqa: E731
        return Spectrum(pick(self.eigenvalues), pick(self.right), pick(self.left), pick(self.residuals),
                        pick(self.residuals_abs), pick(self.left_residuals), pick(self.left_residuals_abs),
                        self.biorthogonality, self.sigma, self.region, self.complete, self.reason, self.seconds,
                        self.requested, self.rounds, dict(self.extra))

    def state_right(self, shift=0.0) -> np.ndarray:
        """Right vectors of the (shifted) state-space pencil, x = [(lam - shift) x2 ; x2] (2n x m)."""
        mu = self.eigenvalues - shift
        return np.concatenate([self.right * mu, self.right], axis=0)

    def state_left(self, pencil: QuadraticPencil, shift=0.0) -> np.ndarray:
        """Left vectors of the (shifted) state-space pencil, y = [psi ; ((lam + shift) A2 - A1)^T psi] (2n x m)."""
        if self.left is None:
            raise ValueError("no left vectors")
        psi = self.left
        low = (pencil.A2.T @ psi) * (self.eigenvalues + shift) - pencil.A1.T @ psi
        return np.concatenate([psi, low], axis=0)

    def summary(self) -> str:
        """A few lines of text: count, sigma, region, completeness, time, and the largest residuals."""
        lines = [f"{len(self)} eigenvalues, sigma = {self.sigma:.4g}, {getattr(self.region, 'describe', str)()}",
                 f"complete = {self.complete} ({self.reason}), {self.seconds:.3f} s, requested {self.requested}, "
                 f"{self.rounds} round(s)"]
        if len(self):
            lines.append(f"max residual {np.max(self.residuals):.2e} (relative to pencil), "
                         f"{np.max(self.residuals_abs):.2e} (absolute)")
            if self.left is not None:
                lines.append(f"max left residual {np.max(self.left_residuals):.2e}, "
                             f"biorthogonality {self.biorthogonality:.2e}")
        return "\n".join(lines)


@dataclass(frozen=True)
class Progress:
    """What the optional callback receives.

    stage: 'iterate' (during an eigs call: only ``matvecs`` is meaningful), 'right' (after an eigs call on the
    pencil; ``eigenvalues`` are the converged ones inside the region so far), 'left' (after the left-vector run),
    'done'. ``farthest`` is the largest |lam - sigma| among the converged values, ``bound`` the region's.
    """

    stage: str
    round: int
    requested: int
    converged: int
    eigenvalues: np.ndarray
    farthest: float
    bound: float | None
    matvecs: int
    seconds: float


# ----------------------------------------------------------------------------------------------------------------------
# Normalisation, residuals, biorthogonality
# ----------------------------------------------------------------------------------------------------------------------

def _normalise_right(X):
    X = X / np.linalg.norm(X, axis=0)
    idx = np.argmax(np.abs(X), axis=0)
    ph = X[idx, np.arange(X.shape[1])]
    return X * (np.abs(ph) / ph)


def _clusters(lam, tol):
    """Groups of indices whose eigenvalues agree to tol * (1 + |lam|) (transitively)."""
    m = lam.shape[0]
    order = np.argsort(lam.real)
    groups, used = [], np.zeros(m, bool)
    for a in order:
        if used[a]:
            continue
        g = [a]
        used[a] = True
        k = 0
        while k < len(g):
            i = g[k]
            close = np.nonzero(~used & (np.abs(lam - lam[i]) <= tol * (1 + abs(lam[i]))))[0]
            used[close] = True
            g.extend(close.tolist())
            k += 1
        if len(g) > 1:
            groups.append(np.array(sorted(g)))
    return groups


def spectrum_from_vectors(pencil, eigenvalues, right, left=None, *, sigma=0.0, region=None, complete=True,
                          reason="given", seconds=0.0, requested=0, rounds=0, cluster_tol=1e-8,
                          extra=None) -> Spectrum:
    """Normalise eigenpairs of Q (from any solver, e.g. a dense one) and compute residuals: a ``Spectrum``.

    right: (n, m) vectors x2 with Q(lam) x2 = 0; left: (n, m) vectors psi with psi^T Q(lam) = 0, or None.
    Left vectors are scaled to y^T calB x = psi^T (2 lam A2 - A1) x2 = 1. Within a cluster of (numerically) equal
    eigenvalues (|lam_i - lam_k| <= cluster_tol (1 + |lam|)) the left vectors are recombined so that the block of
    y^T calB x is the identity (biorthogonal bases of the cluster's invariant subspaces).
    """
    pencil = as_pencil(pencil)
    lam = np.asarray(eigenvalues, dtype=complex).ravel()
    X = _normalise_right(np.asarray(right, dtype=complex).reshape(pencil.n, -1))
    R = pencil.apply(lam, X)
    res_abs = np.linalg.norm(R, axis=0)
    res = res_abs / pencil.pencil_norm(lam)
    Psi = lres = lres_abs = None
    biorth = float("nan")
    if left is not None:
        Psi = np.asarray(left, dtype=complex).reshape(pencil.n, -1)
        with np.errstate(invalid="ignore", divide="ignore"):  # a missing left vector (zero column) stays NaN
            Psi = Psi / np.linalg.norm(Psi, axis=0)
        L = pencil.transposed().apply(lam, Psi)
        lres_abs = np.linalg.norm(L, axis=0)
        lres = lres_abs / pencil.pencil_norm(lam)
        # M_ik = y_i^T calB x_k = psi_i^T ((lam_i + lam_k) A2 - A1) x2_k
        P2 = Psi.T @ (pencil.A2 @ X)
        P1 = Psi.T @ (pencil.A1 @ X)
        M = (lam[:, None] + lam[None, :]) * P2 - P1
        d = np.diag(M).copy()
        with np.errstate(invalid="ignore", divide="ignore"):
            Psi = Psi / d
            M = M / d[:, None]
        for g in (_clusters(lam, cluster_tol) if np.all(np.isfinite(M)) else []):
            blk = M[np.ix_(g, g)]
            Psi[:, g] = Psi[:, g] @ np.linalg.inv(blk).T
            M[g, :] = np.linalg.solve(blk, M[g, :])
        off = M - np.eye(lam.shape[0])
        biorth = float(np.nanmax(np.abs(off))) if lam.shape[0] > 1 else 0.0
    order = np.argsort(np.abs(lam - sigma), kind="stable")
    pick = lambda a: None if a is None else (a[order] if a.ndim == 1 else a[:, order])  # noqa: E731
    return Spectrum(_frozen(lam[order]), _frozen(pick(X)), _frozen(pick(Psi)), _frozen(res[order]),
                    _frozen(res_abs[order]), _frozen(pick(lres)), _frozen(pick(lres_abs)), biorth, complex(sigma),
                    region, bool(complete), reason, float(seconds), int(requested), int(rounds), dict(extra or {}))


# ----------------------------------------------------------------------------------------------------------------------
# The Krylov driver
# ----------------------------------------------------------------------------------------------------------------------

def _quadratic_vectors(theta, V, n):
    """Eigenvalue mu = 1/theta and the quadratic vector from x_s = [mu x2 ; x2]: least-squares fit of both blocks."""
    mu = 1.0 / theta
    X1, X2 = V[:n], V[n:]
    X = (X2 + X1 * np.conj(mu)) / (1.0 + np.abs(mu) ** 2)
    return mu, X


def _density_exponent(dist):
    """Local growth exponent alpha of the count N(r) ~ r^alpha of eigenvalues about the shift, from the converged
    distances: log2(N(d) / N(d/2)), clipped to [1, 2] (1: eigenvalues along a line, e.g. near the imaginary axis;
    2: filling an area)."""
    d = float(np.max(dist))
    n_half = int(np.count_nonzero(dist <= 0.5 * d))
    if n_half < 4:
        return 2.0
    return float(np.clip(np.log2(len(dist) / n_half), 1.0, 2.0))


def _eigs(op, k, ncv, tol, maxiter, v0):
    try:
        vals, vecs = spla.eigs(op, k=k, which="LM", ncv=ncv, tol=tol, maxiter=maxiter, v0=v0)
        return vals, vecs, True
    except spla.ArpackNoConvergence as exc:
        return exc.eigenvalues, exc.eigenvectors, False


def eigenmodes(A0, A1=None, A2=None, *, region=None, sigma=None, factor: PencilFactor | None = None,
               left: bool = True, k0: int | None = None, max_request: int | None = None, tol: float = 0.0,
               maxiter: int | None = None, time_budget: float | None = None,
               callback: Callable[[Progress], Any] | None = None, seed: int = 0) -> Spectrum:
    """Eigenvalues of Q(lam) = A0 + lam A1 - lam^2 A2 in a region, with right and left eigenvectors.

    region: ``circle(cx, cy, r)``, ``box(x0, x1, y0, y1)``, ``count(N)`` (or an int N). sigma: the shift (default: the
    circle or box centre; 0 for count). factor: a ``PencilFactor`` at sigma to reuse (else one LU of Q(sigma) is made).
    k0: first request (default 24, or N); max_request: largest request (default min(2n - 2, 1500)); tol: ARPACK
    tolerance (0 = machine precision); time_budget: seconds after which no new round is started.
    callback(progress): called with a ``Progress`` every 64 operator applications (stage 'iterate'), after each round
    ('right'), after the left vectors ('left') and at the end ('done'); raise from it to abort.

    Region mode: the request grows until the farthest converged eigenvalue lies outside the region's bound (see the
    module docstring); ``complete`` says whether that happened. Returns a ``Spectrum`` (eigenvalues inside the region,
    sorted by distance to sigma).
    """
    t0 = time.perf_counter()
    pencil = as_pencil(A0, A1, A2)
    n = pencil.n
    N = 2 * n
    if region is None:
        raise TypeError("give a region: circle(cx, cy, r), box(x0, x1, y0, y1) or count(N)")
    if isinstance(region, (int, np.integer)):
        region = count(int(region))
    if sigma is None:
        sigma = factor.sigma if factor is not None else region.default_sigma()
    sigma = complex(sigma)
    if factor is None:
        factor = pencil.factor(sigma)
    elif abs(factor.sigma - sigma) > 0:
        raise ValueError(f"factor is at sigma = {factor.sigma}, not {sigma}")
    kmax = N - 2
    if max_request is not None:
        kmax = min(kmax, int(max_request))
    else:
        kmax = min(kmax, 1500)
    if kmax < 1:
        raise ValueError("pencil too small for the Krylov solver (2n - 2 < 1)")
    bound = region.bound(sigma)
    if bound is not None:  # include the boundary slack of ``contains``
        bound = bound + BOUNDARY_SLACK * (1 + abs(sigma) + bound)
    is_count = isinstance(region, Count)
    k = region.n if is_count else (k0 if k0 is not None else 24)
    k = max(1, min(int(k), kmax))

    rng = np.random.default_rng(seed)
    matvecs = [0]
    last_report = [0]
    state = {"round": 0, "requested": k}

    def counter(c):
        matvecs[0] += c
        if callback is not None and matvecs[0] - last_report[0] >= 64:
            last_report[0] = matvecs[0]
            callback(Progress("iterate", state["round"], state["requested"], 0, np.empty(0, complex), float("nan"),
                              bound, matvecs[0], time.perf_counter() - t0))

    def run(transpose, k, v0):
        op = factor.linear_operator(transpose=transpose, counter=counter)
        ncv = min(N, max(2 * k + 1, k + 24))
        vals, vecs, ok = _eigs(op, k, ncv, tol, maxiter, v0)
        if not ok:  # one retry with a larger subspace and more iterations
            ncv2 = min(N, max(ncv + k, 3 * k + 1))
            vals2, vecs2, ok = _eigs(op, k, ncv2, tol, (maxiter or 10 * N) * 2, v0)
            if len(vals2) >= len(vals):
                vals, vecs = vals2, vecs2
        keep = np.abs(vals) > 1e-13 * max(np.abs(vals).max(initial=0.0), 1e-300)  # theta ~ 0: infinite eigenvalues
        vals, vecs = vals[keep], vecs[:, keep]
        mu, X = _quadratic_vectors(vals, vecs, n)
        return mu + sigma, X, vecs, ok

    def v0_from(prev):
        v = rng.standard_normal(N) + 1j * rng.standard_normal(N)
        v /= np.linalg.norm(v)
        if prev is not None and prev.shape[1]:
            p = prev.sum(axis=1)
            v = v * 0.1 + p / np.linalg.norm(p)
        return v

    complete, reason = False, ""
    prev = None
    rounds = 0
    while True:
        rounds += 1
        state["round"], state["requested"] = rounds, k
        lam, X, vecs, ok = run(False, k, v0_from(prev))
        dist = np.abs(lam - sigma)
        farthest = float(dist.max()) if dist.size else 0.0
        inside = region.contains(lam)
        if callback is not None:
            callback(Progress("right", rounds, k, len(lam), lam[inside].copy(), farthest, bound, matvecs[0],
                              time.perf_counter() - t0))
        if not ok:
            reason = f"ARPACK did not converge all {k} requested eigenvalues ({len(lam)} converged)"
            if is_count or k >= kmax:
                break
        if is_count:
            complete = ok and len(lam) >= region.n
            reason = reason or f"the {region.n} eigenvalues nearest sigma"
            break
        if ok and len(lam) >= k and farthest > bound:
            complete, reason = True, (f"farthest of {k} converged eigenvalues at |lam - sigma| = {farthest:.4g} "
                                      f"> region bound {bound:.4g}")
            break
        if len(lam) < k - 0 and ok:
            # fewer finite eigenvalues than requested: all finite eigenvalues were returned
            complete, reason = True, f"all {len(lam)} finite eigenvalues found"
            break
        if k >= kmax:
            reason = (f"request reached its maximum ({kmax}) with the farthest eigenvalue at {farthest:.4g} <= region "
                      f"bound {bound:.4g}: the region holds more eigenvalues than the limit (raise max_request or "
                      f"shrink the region)")
            break
        if time_budget is not None and time.perf_counter() - t0 > time_budget:
            reason = f"time budget of {time_budget:g} s exhausted after {rounds} round(s)"
            break
        if ok and farthest > 0:
            alpha = _density_exponent(dist)
            grow = 1.25 * len(dist) * (bound / farthest) ** alpha
        else:
            grow = 2 * k
        k = int(min(kmax, max(k + 16, min(4 * k, math.ceil(grow)))))
        prev = vecs[:, inside]

    inside = region.contains(lam)
    lam_in, X_in = lam[inside], X[:, inside]
    if is_count:
        order = np.argsort(np.abs(lam_in - sigma))[: region.n]
        lam_in, X_in = lam_in[order], X_in[:, order]

    Psi = None
    extra = {"matvecs_right": matvecs[0]}
    if left and lam_in.size:
        # the left run needs the nearest eigenvalues up to the farthest one kept, plus a margin
        d_in = np.abs(lam_in - sigma).max()
        n_near = int(np.count_nonzero(np.abs(lam - sigma) <= d_in * (1 + 1e-9)))
        kl = min(kmax, n_near + max(8, n_near // 10))
        Psi = None
        for attempt in range(2):
            lamL, Y, _, okL = run(True, kl, v0_from(None))
            # match left to right by eigenvalue (optimal assignment on the distance)
            D = np.abs(lam_in[:, None] - lamL[None, :])
            ri, ci = linear_sum_assignment(D)
            good = D[ri, ci] <= 1e-6 * (1 + np.abs(lam_in[ri]))
            if np.all(good) and ri.size == lam_in.size:
                Psi = np.empty_like(X_in)
                Psi[:, ri] = Y[:, ci]
                break
            kl = min(kmax, kl + max(16, kl // 2))
        if Psi is None:
            Psi = np.full_like(X_in, np.nan)
            if ri.size:
                Psi[:, ri[good]] = Y[:, ci[good]]
            missing = lam_in.size - int(np.count_nonzero(good))
            complete = False
            reason += f"; left vectors missing for {missing} eigenvalue(s)"
        extra["matvecs_left"] = matvecs[0] - extra["matvecs_right"]
        if callback is not None:
            callback(Progress("left", rounds, kl, lam_in.size, lam_in.copy(), farthest, bound, matvecs[0],
                              time.perf_counter() - t0))
    extra["lu_seconds"] = factor.seconds
    spec = spectrum_from_vectors(pencil, lam_in, X_in, Psi if left else None, sigma=sigma, region=region,
                                 complete=complete, reason=reason, seconds=time.perf_counter() - t0, requested=k,
                                 rounds=rounds, extra=extra)
    if callback is not None:
        callback(Progress("done", rounds, k, len(spec), spec.eigenvalues.copy(), farthest, bound, matvecs[0],
                          spec.seconds))
    return spec
