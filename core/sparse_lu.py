"""The one sparse LU of the project: nested-dissection ordering computed once per sparsity pattern, SuperLU with
threshold pivoting that keeps it, and a stability check with a pivoting fallback.

Every sparse system of eigenfoil (the steady Newton Jacobian, the frequency-domain matrix A0 + j w A1 + w^2 A2 of
equation (7), the shifted pencil Q(sigma) of the eigensolver and the reduced-order models) lives on one O-grid, with
a sparsity pattern that is the same for every frequency and shift (and, up to the upwind entries, every Newton step:
core.steady.jacobian_ordering). The expensive, pattern-only part of a good LU, the fill-reducing ordering, is
therefore computed once per pattern and cached here:

* ordering: METIS nested dissection (``pymetis.nested_dissection``) of the graph of the symmetrised pattern
  ``P + P^T``, applied as a symmetric permutation ``A = M[p][:, p]``; SuperLU then factorises A with its own column
  ordering switched off (``permc_spec="NATURAL"``, ``SymmetricMode``) and a diagonal pivot threshold
  DIAG_PIVOT_THRESH, so that it keeps the diagonal pivots of the ordering unless one is small against its column.
  Without pymetis the ordering is SuperLU's COLAMD with default partial pivoting (logged once at INFO level).
* check: the first solve with every new factor is checked (one product with M); if its normwise backward error
  ``||M x - b|| / (||M|| ||x|| + ||b||)`` (infinity norms) is above BACKWARD_ERROR_TOL, or the threshold
  factorisation meets an exactly zero pivot, M is factorised again with COLAMD and partial pivoting (SuperLU's
  defaults), the solve repeated, and a :class:`PivotingWarning` is issued.

Measured on 2 cores (single-threaded BLAS), NACA 64A010 at M 0.79, the matrix of (7) at omega_bar = 1: 129x51
(N 6601) MMD_AT_PLUS_A 357 ms, this 84 ms; 257x101 (N 25982) 2125 ms against 386 ms. Threshold 0.1 against 1.0
(SuperLU's default): 8 instead of 235 off-diagonal pivots, fill nnz(L+U)/nnz(M) 8.6 instead of 11.2, 30 % less time;
``SymmetricMode`` made no measurable difference (same pivots and fill), and a geometric nested dissection of the
O-grid (separators two grid lines wide, as the upwind stencil reaches two nodes) gave fill 9.3 (129x51) and 11.9
(257x101) against METIS's 8.6 and 10.6.

Local unknowns (``factorise(M, eliminate=n)``): the unknowns from n on are auxiliary unknowns that each belong to
one element (those of the absorbing layer, core.absorbing_layer), with ``M_aa`` lower triangular in short chains.
They are eliminated before the LU (:class:`SchurFactor`): ``M_aa^-1`` is formed exactly as a short Neumann series of
its strictly lower part, and the Schur complement ``S = M_nn - M_na M_aa^-1 M_an``, which has the pattern of the
element blocks of M_nn, is factorised as above. Measured with the default layer on 129x51 (N 16862, S of 8654):
0.067 s per frequency against 0.081 s for the LU of the whole matrix (and 0.059 s without the layer).
"""
from __future__ import annotations

import hashlib
import logging
import threading
import time
import warnings
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["Ordering", "Factor", "SchurFactor", "PivotingWarning", "factorise", "ordering", "pattern_key",
           "clear_cache", "local_inverse", "DIAG_PIVOT_THRESH", "BACKWARD_ERROR_TOL"]

DIAG_PIVOT_THRESH = 0.1  # SuperLU keeps the diagonal pivot unless it is below 0.1 x the largest in its column
BACKWARD_ERROR_TOL = 1e-8  # of the first solve; above it the matrix is factorised again with partial pivoting
FALLBACK_PERMC = "COLAMD"  # the pivoting LU: SuperLU's column ordering and default partial pivoting
CACHE_SIZE = 16  # orderings kept (one per sparsity pattern)

_log = logging.getLogger(__name__)


class PivotingWarning(RuntimeWarning):
    """The nested-dissection LU was unstable for a matrix and it was factorised again with partial pivoting."""


try:  # pragma: no cover - depends on the environment
    import pymetis
except ImportError:  # pragma: no cover
    pymetis = None
_no_metis_logged = False


def pattern_key(M) -> tuple:
    """A cheap key of the sparsity pattern of a CSC matrix: (shape, nnz, blake2b hash of indptr and indices)."""
    h = hashlib.blake2b(digest_size=16)
    h.update(np.ascontiguousarray(M.indptr, dtype=np.int64).tobytes())
    h.update(np.ascontiguousarray(M.indices, dtype=np.int64).tobytes())
    return (M.shape, int(M.nnz), h.hexdigest())


def _csc(M) -> sp.csc_matrix:
    M = M.tocsc() if sp.issparse(M) else sp.csc_matrix(M)
    if not M.has_sorted_indices:
        M = M.copy()
        M.sort_indices()
    return M


@dataclass(frozen=True)
class Ordering:
    """A fill-reducing symmetric permutation of one sparsity pattern: row and column ``perm[k]`` of M is row and
    column k of the permuted matrix ``M[perm][:, perm]``. ``method`` is "nested-dissection" (METIS) or "colamd"
    (no pymetis: ``perm`` is None and SuperLU orders each matrix itself); ``seconds`` the time it took."""

    n: int
    perm: np.ndarray | None = field(repr=False)
    method: str
    key: tuple = field(repr=False)
    seconds: float = 0.0

    @classmethod
    def compute(cls, *matrices) -> "Ordering":
        """The ordering of the union of the sparsity patterns of the square matrices given (same size), uncached."""
        t0 = time.perf_counter()
        mats = [_csc(M) for M in matrices]
        n = mats[0].shape[0]
        if any(M.shape != (n, n) for M in mats):
            raise ValueError(f"an ordering needs square matrices of one size, got {[M.shape for M in mats]}")
        key = _union_key(mats)
        if pymetis is None:
            global _no_metis_logged
            if not _no_metis_logged:
                _log.info("pymetis is not installed: sparse LUs use SuperLU's COLAMD ordering (slower)")
                _no_metis_logged = True
            return cls(n, None, "colamd", key, time.perf_counter() - t0)
        P = _structure(mats)
        G = (P + P.T).tocsr()
        G.setdiag(0)
        G.eliminate_zeros()
        G.sort_indices()
        xadj = G.indptr.astype(np.int64)
        adjncy = G.indices.astype(np.int64)
        if hasattr(pymetis, "CSRAdjacency"):
            perm, _ = pymetis.nested_dissection(pymetis.CSRAdjacency(xadj, adjncy))
        else:  # pragma: no cover - pymetis before 2025
            perm, _ = pymetis.nested_dissection(xadj=xadj, adjncy=adjncy)
        perm = np.asarray(perm, dtype=np.int64)
        if perm.size != n or np.unique(perm).size != n:  # pragma: no cover - a broken METIS build
            raise RuntimeError("METIS returned no permutation of the unknowns")
        return cls(n, perm, "nested-dissection", key, time.perf_counter() - t0)


def _structure(mats) -> sp.csr_matrix:
    """The union pattern of CSC matrices as a CSR matrix of ones (explicit zeros count as entries)."""
    P = None
    for M in mats:
        S = sp.csc_matrix((np.ones(M.nnz), M.indices, M.indptr), shape=M.shape)
        P = S if P is None else P + S
    return P.tocsr()


def _union_key(mats) -> tuple:
    if len(mats) == 1:
        return pattern_key(mats[0])
    return tuple(pattern_key(M) for M in mats)


_cache: "OrderedDict[tuple, Ordering]" = OrderedDict()
_cache_lock = threading.Lock()


def ordering(*matrices) -> Ordering:
    """The (cached) :class:`Ordering` of the union of the sparsity patterns of one or more square matrices, e.g.
    ``ordering(A0, A1, A2)`` for every frequency of (7). Computed once per pattern (the key is
    :func:`pattern_key`); at most CACHE_SIZE patterns are kept."""
    mats = [_csc(M) for M in matrices]
    key = _union_key(mats)
    with _cache_lock:
        hit = _cache.get(key)
        if hit is not None:
            _cache.move_to_end(key)
            return hit
    order = Ordering.compute(*mats)
    with _cache_lock:
        _cache[key] = order
        while len(_cache) > CACHE_SIZE:
            _cache.popitem(last=False)
    return order


def clear_cache() -> None:
    """Forget every cached ordering (benchmarks of a first solve; tests)."""
    with _cache_lock:
        _cache.clear()


def _checked_rhs(b, trans: str, shape) -> np.ndarray:
    """b as an array, checked against a factor of ``shape`` and the solve's ``trans`` (ValueError otherwise)."""
    if trans not in ("N", "T", "H"):
        raise ValueError(f"trans must be 'N', 'T' or 'H', got {trans!r}")
    b = np.asarray(b)
    if b.ndim not in (1, 2) or b.shape[0] != shape[0]:
        raise ValueError(f"right-hand side of shape {b.shape} for a {shape[0]} x {shape[1]} factor")
    return b


class Factor:
    """The sparse LU of a square matrix M. ``solve(b, trans)`` solves M x = b ('N'), M^T x = b ('T') or M^H x = b
    ('H') for a vector (n,) or a block (n, k); complex right-hand sides of a real M are solved by parts.

    The first solve (with a nonzero right-hand side) is checked: if its normwise backward error
    ``max_k ||M x_k - b_k|| / (||M|| ||x_k|| + ||b_k||)`` (infinity norms, per column) is above BACKWARD_ERROR_TOL,
    M is factorised again with COLAMD and partial pivoting, a :class:`PivotingWarning` is issued and the solve is
    repeated with that factor. Attributes: ``method`` ("nested-dissection" or "colamd", "+pivoting" after a
    fallback), ``ordering``, ``backward_error`` (of the checked solve; nan before), ``seconds`` (the factorisation,
    the ordering excluded), ``nnz`` (nnz of L + U).
    """

    def __init__(self, M, lu, perm, method: str, order: Ordering | None, seconds: float, check: bool = True):
        self._lu = lu
        self._perm = perm
        self._M = M if check else None  # kept until the first solve has been checked
        self.method = method
        self.ordering = order
        self.shape = M.shape
        self.dtype = np.dtype(M.dtype)
        self.seconds = seconds
        self.backward_error = np.nan

    @property
    def nnz(self) -> int:
        """Entries of the factors L + U."""
        return int(self._lu.L.nnz + self._lu.U.nnz)

    def solve(self, b, trans: str = "N") -> np.ndarray:
        """x with M x = b ('N'), M^T x = b ('T') or M^H x = b ('H'); b is (n,) or (n, k)."""
        b = _checked_rhs(b, trans, self.shape)
        if self.dtype.kind != "c" and np.iscomplexobj(b):
            if trans == "H":
                trans = "T"
            return self.solve(b.real, trans) + 1j * self.solve(b.imag, trans)
        b = np.asarray(b, dtype=self.dtype)
        x = self._solve(b, trans)
        if self._M is not None:
            x = self._check(b, x, trans)
        return x

    def _solve(self, b, trans):
        p = self._perm
        if p is None:
            return self._lu.solve(b, trans=trans)
        x = np.empty_like(b)
        x[p] = self._lu.solve(np.ascontiguousarray(b[p]), trans=trans)
        return x

    def _check(self, b, x, trans):
        M = self._M
        err = _backward_error(M, x, b, trans)
        if np.isnan(err):  # b = 0: nothing to check yet
            return x
        self.backward_error = err
        self._M = None
        if err <= BACKWARD_ERROR_TOL:
            return x
        n = self.shape[0]
        warnings.warn(
            f"sparse LU with the {self.method} ordering and pivot threshold {DIAG_PIVOT_THRESH} was unstable for "
            f"this {n} x {n} matrix (backward error {err:.1e} of its first solve); factorised again with "
            f"{FALLBACK_PERMC} and partial pivoting (slower)", PivotingWarning, stacklevel=3)
        t0 = time.perf_counter()
        self._lu, self._perm = spla.splu(M, permc_spec=FALLBACK_PERMC), None
        self.method += "+pivoting"
        self.seconds += time.perf_counter() - t0
        x = self._solve(b, trans)
        self.backward_error = _backward_error(M, x, b, trans)
        return x


def _backward_error(M, x, b, trans="N") -> float:
    """max over the columns of ||op(M) x - b|| / (||op(M)|| ||x|| + ||b||), infinity norms; nan if b = 0."""
    if trans == "N":
        r = M @ x - b
        w = np.bincount(M.indices, weights=np.abs(M.data), minlength=M.shape[0])  # row sums of |M|
    else:
        Mt = M.T if trans == "T" else M.conj().T
        r = Mt @ x - b
        w = np.add.reduceat(np.abs(M.data), M.indptr[:-1]) if M.nnz else np.zeros(M.shape[1])
        w[np.diff(M.indptr) == 0] = 0.0  # reduceat of an empty column gives the next value
    norm = float(np.max(w)) if w.size else 0.0
    r, x, b = (a.reshape(a.shape[0], -1) for a in (r, x, b))
    den = norm * np.max(np.abs(x), axis=0) + np.max(np.abs(b), axis=0)
    live = den > 0
    if not np.any(live):
        return np.nan
    err = np.max(np.max(np.abs(r[:, live]), axis=0) / den[live])
    return float(err) if np.isfinite(err) else np.inf


class SchurFactor:
    """M = [[M_nn, M_na], [M_an, M_aa]] solved with the unknowns from n eliminated first (see the module docstring):
    ``solve(b, trans)`` as :meth:`Factor.solve`; ``inner`` is the :class:`Factor` of the Schur complement."""

    def __init__(self, M, n: int, inv_aa, check: bool = True):
        M = M.tocsr()
        self.shape, self.n = M.shape, n
        self.dtype = np.result_type(M.dtype, inv_aa.dtype)
        self._na, self._an, self._inv = M[:n, n:].tocsr(), M[n:, :n].tocsr(), inv_aa.tocsr()
        S = (M[:n, :n] - self._na @ (self._inv @ self._an)).tocsc()
        self.inner = factorise(S, check=check)
        self._t = None

    @property
    def nnz(self) -> int:
        """Entries of the Schur complement's factors L + U."""
        return self.inner.nnz

    @property
    def seconds(self) -> float:
        """The factorisation of the Schur complement (its ordering excluded)."""
        return self.inner.seconds

    @property
    def backward_error(self) -> float:
        """That of the Schur complement's checked first solve."""
        return self.inner.backward_error

    def _blocks(self, trans: str):
        """(upper right, lower left, inverse of the lower right block) of M ('N') or of M^T ('T'):
        M^T = [[M_nn^T, M_an^T], [M_na^T, M_aa^T]]."""
        if trans == "N":
            return self._na, self._an, self._inv
        if self._t is None:
            self._t = tuple(A.T.tocsr() for A in (self._an, self._na, self._inv))
        return self._t

    def solve(self, b, trans: str = "N") -> np.ndarray:
        """x with M x = b ('N'), M^T x = b ('T') or M^H x = b ('H'); b is (n,) or (n, k)."""
        b = _checked_rhs(b, trans, self.shape)
        if trans == "H":
            return np.conj(self.solve(np.conj(b), "T"))
        na, an, inv = self._blocks(trans)
        n = self.n
        ya = inv @ b[n:]
        xn = self.inner.solve(b[:n] - na @ ya, trans)
        return np.concatenate([xn, ya - inv @ (an @ xn)], axis=0)


def local_inverse(Maa, max_chain: int = 8):
    """M_aa^-1 for a lower triangular M_aa whose strictly lower part is nilpotent of index <= max_chain (chains of
    auxiliary unknowns), as the finite Neumann series sum_k (-D^-1 L)^k D^-1; None if it is not such a matrix or a
    diagonal entry is small (below 1e-8 of the largest)."""
    Maa = sp.csr_matrix(Maa)
    if sp.triu(Maa, k=1).nnz:
        return None
    d = Maa.diagonal()
    if d.size == 0 or np.min(np.abs(d)) <= 1e-8 * np.max(np.abs(d)):
        return None
    dinv = sp.diags(1.0 / d, format="csr")
    low = dinv @ sp.tril(Maa, k=-1, format="csr")
    inv, term = dinv, dinv
    for _ in range(max_chain):
        term = -(low @ term)
        term.eliminate_zeros()
        if term.nnz == 0:
            return inv.tocsr()
        inv = inv + term
    return None


def factorise(M, order: Ordering | None = None, check: bool = True, eliminate: int | None = None):
    """Sparse LU of a square real or complex matrix M (any scipy sparse format), with the cached nested-dissection
    ordering of its pattern (or ``order``, an :class:`Ordering` of a pattern containing M's, e.g. of
    ``ordering(A0, A1, A2)``). With ``check`` the first solve is checked (see :class:`Factor`) and the factor falls
    back to partial pivoting if it was unstable; a threshold LU that meets an exactly zero pivot falls back at once
    (with a :class:`PivotingWarning`). Raises RuntimeError if M is singular also for the pivoting LU.

    ``eliminate=n``: the unknowns from n on are element-local auxiliary unknowns, eliminated first
    (:class:`SchurFactor`; ``order`` is then not used); if their block is not lower triangular in short chains or has
    a near-zero diagonal entry (a shift at one of their poles), M is factorised whole instead."""
    M = _csc(M)
    n = M.shape[0]
    if M.shape != (n, n):
        raise ValueError(f"factorise needs a square matrix, got {M.shape}")
    if M.dtype.kind not in "fc":
        M = M.astype(float)
    if eliminate is not None and 0 < eliminate < n:
        inv = local_inverse(M[eliminate:, eliminate:])
        if inv is not None:
            return SchurFactor(M, eliminate, inv, check)
    order = ordering(M) if order is None else order
    if order.n != n:
        raise ValueError(f"ordering of {order.n} unknowns for a matrix of {n}")
    t0 = time.perf_counter()
    if order.perm is None:
        lu = spla.splu(M, permc_spec=FALLBACK_PERMC)
        return Factor(M, lu, None, order.method, order, time.perf_counter() - t0, check=False)
    p = order.perm
    A = M[p][:, p]
    try:
        lu = spla.splu(A, permc_spec="NATURAL", diag_pivot_thresh=DIAG_PIVOT_THRESH,
                       options=dict(SymmetricMode=True))
    except RuntimeError as exc:  # "Factor is exactly singular": a zero pivot the threshold kept
        lu = spla.splu(M, permc_spec=FALLBACK_PERMC)  # raises RuntimeError if M is singular
        warnings.warn(
            f"sparse LU with the {order.method} ordering and pivot threshold {DIAG_PIVOT_THRESH} met a zero pivot "
            f"for this {n} x {n} matrix ({exc}); factorised again with {FALLBACK_PERMC} and partial pivoting",
            PivotingWarning, stacklevel=2)
        return Factor(M, lu, None, order.method + "+pivoting", order, time.perf_counter() - t0, check=False)
    return Factor(M, lu, p, order.method, order, time.perf_counter() - t0, check=check)
