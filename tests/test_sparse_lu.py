"""core.sparse_lu: solves (vectors, blocks, transposes, real and complex), the ordering cache, the pivoting fallback
and the COLAMD fallback without pymetis."""
from __future__ import annotations

import logging

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from eigenfoil.core import sparse_lu


def convection_matrix(nx=30, ny=20, complex_=False, seed=0):
    """A nonsymmetric 9-point grid operator (diffusion + upwind convection) with one dense-ish extra unknown, like the
    circulation column of the steady Jacobian."""
    rng = np.random.default_rng(seed)
    n = nx * ny
    idx = np.arange(n).reshape(nx, ny)
    rows, cols, vals = [], [], []
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            a = idx[max(0, -di):nx - max(0, di), max(0, -dj):ny - max(0, dj)].ravel()
            b = idx[max(0, di):nx + min(0, di) or None, max(0, dj):ny + min(0, dj) or None].ravel()
            v = 8.0 if di == dj == 0 else -1.0 + 0.6 * (di == -1) + 0.1 * rng.standard_normal(a.size)
            rows.append(a), cols.append(b), vals.append(np.broadcast_to(v, a.shape))
    extra = idx[:, 0]
    rows += [extra, np.full(extra.size, n), [n]]
    cols += [np.full(extra.size, n), extra, [n]]
    vals += [np.ones(extra.size), np.linspace(-1, 1, extra.size), [0.5]]
    M = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n + 1, n + 1))
    if complex_:
        M = M + 0.3j * sp.diags(rng.standard_normal(n + 1))
    return M.tocsc()


@pytest.mark.parametrize("complex_", [False, True])
def test_solves_vectors_blocks_and_transposes(complex_):
    M = convection_matrix(complex_=complex_)
    n = M.shape[0]
    Md = M.toarray()
    f = sparse_lu.factorise(M)
    assert f.method == "nested-dissection" and np.isnan(f.backward_error)
    f.solve(np.zeros(n))  # nothing to check
    assert np.isnan(f.backward_error)
    rng = np.random.default_rng(1)
    for b in (rng.standard_normal(n), rng.standard_normal((n, 3)), rng.standard_normal((n, 2)) + 1j * rng.standard_normal((n, 2))):
        for trans, A in (("N", Md), ("T", Md.T), ("H", Md.conj().T)):
            x = f.solve(b, trans=trans)
            assert x.shape == b.shape
            assert np.abs(A @ x - b).max() <= 1e-12 * np.abs(b).max(), trans
    assert f.backward_error < 1e-15  # of the first (checked) solve


def test_ordering_is_cached_per_pattern_and_lowers_the_fill():
    M = convection_matrix()
    o = sparse_lu.ordering(M)
    M2 = M.copy()
    M2.data = M2.data * 1.7 + 0.1  # same pattern, other values
    assert sparse_lu.ordering(M2) is o
    assert sparse_lu.ordering(convection_matrix(31, 20)) is not o
    assert sorted(o.perm) == list(range(M.shape[0]))
    big = convection_matrix(60, 40)
    natural = spla.splu(big, permc_spec="NATURAL")
    assert sparse_lu.factorise(big).nnz < 0.7 * (natural.L.nnz + natural.U.nnz)  # measured 0.56
    # an ordering of the union pattern serves every matrix of it
    A, B = convection_matrix(seed=1), sp.diags(np.arange(1.0, M.shape[0] + 1)).tocsc()
    u = sparse_lu.ordering(A, B)
    f = sparse_lu.factorise(A + 2j * B, u)
    f.solve(np.ones(A.shape[0]))
    assert f.ordering is u and f.backward_error < 1e-15


def test_unstable_threshold_lu_falls_back_to_pivoting(monkeypatch):
    """Tiny diagonal pivots kept by a zero threshold grow the factors; the check of the first solve catches it, the
    matrix is factorised again with partial pivoting, the solve repeated, and a PivotingWarning says so."""
    monkeypatch.setattr(sparse_lu, "DIAG_PIVOT_THRESH", 0.0)
    blocks = [sp.csc_matrix(np.array([[1e-14, 1.0], [1.0, 1.0]]) * (1 + 0.1 * k)) for k in range(50)]
    M = sp.block_diag(blocks, format="csc") + sp.eye(100, k=2, format="csc") * 1e-3
    b = np.arange(1.0, 101.0)
    for trans, A in (("N", M), ("T", M.T)):
        f = sparse_lu.factorise(M)
        assert f.method == "nested-dissection"
        with pytest.warns(sparse_lu.PivotingWarning, match="factorised again with COLAMD"):
            x = f.solve(b, trans=trans)
        assert f.method == "nested-dissection+pivoting" and f.backward_error < 1e-15
        assert np.abs(A @ x - b).max() < 1e-12 * b.max()
        assert np.abs(A @ f.solve(2 * b, trans=trans) - 2 * b).max() < 1e-12 * b.max()


def test_without_pymetis_colamd_is_used_and_logged_once(monkeypatch, caplog):
    monkeypatch.setattr(sparse_lu, "pymetis", None)
    monkeypatch.setattr(sparse_lu, "_no_metis_logged", False)
    monkeypatch.setattr(sparse_lu, "_cache", type(sparse_lu._cache)())
    M = convection_matrix(complex_=True)
    with caplog.at_level(logging.INFO, logger="eigenfoil.core.sparse_lu"):
        f = sparse_lu.factorise(M)
        sparse_lu.factorise(convection_matrix(25, 20))
    b = np.ones(M.shape[0])
    assert f.method == "colamd" and np.abs(M @ f.solve(b) - b).max() < 1e-12
    assert sum("pymetis is not installed" in r.message for r in caplog.records) == 1


def test_singular_matrix_raises():
    M = convection_matrix().tolil()
    M[5, :] = 0.0
    M = M.tocsc()
    M.eliminate_zeros()
    with pytest.raises(RuntimeError):
        sparse_lu.factorise(M)
