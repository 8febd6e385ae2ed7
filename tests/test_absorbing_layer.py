"""The absorbing layer beyond the outer circle (core.absorbing_layer): its elements are the grid's, its auxiliary
unknowns give the stretched weak form, the elimination of the auxiliary unknowns is exact, the layer is stable, and
the response and the flutter point no longer depend on the outer radius (issue 14)."""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from eigenfoil.core import absorbing_layer, sparse_lu, steady, unsteady
from eigenfoil.core.absorbing_layer import LayerSpec
from eigenfoil.core.eigenmodes import blas_threads
from eigenfoil.core.geometry import load_airfoil
from eigenfoil.core.grid import make_ogrid


@pytest.fixture(scope="module", autouse=True)
def single_threaded_blas():
    with blas_threads(1):
        yield


@pytest.fixture(scope="module")
def coarse():
    """NACA 0012 at M 0.6, alpha 1 deg on 65 x 25 (a lifting compressible case, small)."""
    return steady.solve_steady(make_ogrid(load_airfoil("naca0012"), 65, 25), 0.6, 1.0)


def test_free_stream_elements_are_the_grid_elements(coarse):
    """The unstretched layer element (free_stream_elements) against the complex-step linearisation of the grid's
    own element functions (UnsteadySystem._k_elements, _m_elements) about the free stream, on the layer's elements:
    P0 = K_V, P1 = K_Vdot - M_V, P2 = -M_Vdot, to round-off."""
    ops = unsteady.linearise(coarse, 0.25, far_field="layer")
    sys, lay = ops.system, ops.system.layer
    ni = lay.x.shape[0]
    i, l = (a.ravel() for a in np.meshgrid(np.arange(ni - 1), np.arange(lay.cells), indexing="ij"))
    li, ll = np.stack([i, i + 1, i + 1, i], 1), np.stack([l, l, l + 1, l + 1], 1)
    xe, ye = lay.x[li, ll], lay.y[li, ll]
    a = coarse.flow.alpha
    z = np.zeros_like(xe)
    own = (xe * np.cos(a) + ye * np.sin(a), z, xe, ye, z, z)  # the free stream, a fixed grid
    blk = {}
    for slot in (0, 1):
        blk["K", slot] = (unsteady._element_matrices(sys._k_elements, own, slot, own)
                          + unsteady._element_matrices(sys._k_elements, own, slot, own, perturb_up=True))
        blk["M", slot] = unsteady._element_matrices(sys._m_elements, own, slot)
    P0, P1, P2 = absorbing_layer.free_stream_elements(xe, ye, coarse.mach, a)
    scale = np.abs(P0).max()
    assert np.abs(P0 - blk["K", 0]).max() <= 1e-12 * scale
    assert np.abs(P1 - (blk["K", 1] - blk["M", 0])).max() <= 1e-12 * scale
    assert np.abs(P2 + blk["M", 1]).max() <= 1e-12 * scale
    assert np.abs(P1).max() > 1e-3 * scale and np.abs(P2).max() > 1e-3 * scale


def _stretched_layer(lay, mach, alpha, lam, n_keep):
    """The layer's rows on the grid/wake/layer nodes at lam, assembled directly from the rational functions of the
    stretching (no auxiliary unknowns): H = Pi + (t/s_r - 1) Pi_rr e_r e_r^T + (s_r/t - 1) Pi_tt e_t e_t^T at the
    centroid, the mass term (M/beta)^2 lam^2 (s_r t - 1), the wake segments with d_x g = -lam (s_r - M^2)/beta^2 g.
    Returns the (n_keep x n_keep) matrix of the element and wake rows (not the far field at the end)."""
    from eigenfoil.core import elements

    spec, R = lay.spec, lay.radii[0]
    a = lam + spec.alpha
    k2 = mach**2 / (1 - mach**2)
    es = np.array([np.cos(alpha), np.sin(alpha)])
    ni = lay.x.shape[0]
    nj = lay.virtual.nj - spec.cells
    n = lay.node0 - lay.wake.m
    i, l = (v.ravel() for v in np.meshgrid(np.arange(ni - 1), np.arange(spec.cells), indexing="ij"))
    li, ll = np.stack([i, i + 1, i + 1, i], 1), np.stack([l, l, l + 1, l + 1], 1)
    xe, ye = lay.x[li, ll], lay.y[li, ll]
    i0 = np.where(li == ni - 1, 0, li)
    col = np.where(ll == 0, i0 * nj + nj - 1, lay.node0 + i0 * spec.cells + ll - 1)
    cut = np.where(li == ni - 1, -1.0, 0.0)
    wcol = n + nj - 1 + ll
    P0, P1, P2 = absorbing_layer.free_stream_elements(xe, ye, mach, alpha)
    E = P0 + lam * P1 + lam**2 * P2
    b, _ = elements.gradient_operator(xe, ye, 0.0, 0.0)
    nc = 0.25
    area = sum(np.abs(elements.gradient_operator(xe, ye, x_, e_)[1]) for x_, e_, _ in elements.quadrature_points())
    int_n = sum(np.abs(elements.gradient_operator(xe, ye, x_, e_)[1])[:, None] * elements.shape(x_, e_)
                for x_, e_, _ in elements.quadrature_points())
    rx, ry = xe.mean(1) - 0.5, ye.mean(1)
    r = np.hypot(rx, ry)
    er = np.stack([rx, ry], 1) / r[:, None]
    et = np.stack([-er[:, 1], er[:, 0]], 1)
    sg, Sg = spec.profile(R, r)
    s_r, t = 1 + sg / a, 1 + Sg / r / a
    for u, c in ((er, (t / s_r - 1) * (1 - mach**2 * (er @ es) ** 2)),
                 (et, (s_r / t - 1) * (1 - mach**2 * (et @ es) ** 2))):
        dm = np.einsum("ek,eka->ea", u, b) - lam * k2 * (u @ es)[:, None] * nc  # u . D- N_b
        dp = np.einsum("ek,eka->ea", u, b) + lam * k2 * (u @ es)[:, None] * nc  # u . D+ N_a
        E = E + (area * c)[:, None, None] * dp[:, :, None] * dm[:, None, :]
    E = E + (k2 * lam**2 * (s_r * t - 1))[:, None, None] * int_n[:, :, None] * nc
    rows = np.broadcast_to(col[:, :, None], E.shape)
    cols = np.broadcast_to(col[:, None, :], E.shape)
    m = np.broadcast_to(cut[:, None, :] != 0, E.shape)
    rr = np.concatenate([rows.ravel(), rows[m]])
    cc = np.concatenate([cols.ravel(), np.broadcast_to(wcol[:, None, :], E.shape)[m]])
    vv = np.concatenate([E.ravel(), (E * cut[:, None, :])[m]])
    _, S = spec.profile(R, lay.radii)
    g = n + nj - 1 + np.arange(1, spec.cells + 1)
    z = lam * np.diff(lay.radii) + lam * np.diff(S) / ((1 - mach**2) * a)
    rr = np.concatenate([rr, g, g])
    cc = np.concatenate([cc, g, g - 1])
    vv = np.concatenate([vv, 1 + z / 2, -1 + z / 2])
    return sp.csr_matrix((vv, (rr, cc)), shape=(n_keep, n_keep))


def test_auxiliary_unknowns_give_the_stretched_weak_form(coarse):
    """Eliminating the auxiliary unknowns of the layer's operators at lam = j omega gives the stretched weak form
    (assembled directly from its rational functions, _stretched_layer) and the stretched wake convection, on every
    row but those of the end of the layer (the far field there is the same in both)."""
    lay = unsteady.make_system(coarse, far_field="layer").layer
    nk = lay.aux0
    end = np.zeros(nk, bool)
    end[lay.node0 + np.arange(lay.x.shape[0] - 1) * lay.cells + lay.cells - 1] = True  # the end ring's rows
    P0, P1, P2 = (P.tocsr() for P in (lay.P0, lay.P1, lay.P2))
    for omega in (0.0, 0.3, 1.7):
        lam = 1j * omega
        K = (P0 + lam * P1 + lam**2 * P2).tocsc()
        S = K[:nk, :nk] - K[:nk, nk:] @ spla.spsolve(K[nk:, nk:].tocsc(), K[nk:, :nk].tocsc())
        ref = _stretched_layer(lay, coarse.mach, coarse.flow.alpha, lam, nk)
        scale = abs(ref).max()
        d = (S - ref).tocsr()
        assert abs(d[~end]).max() <= 1e-10 * scale, (omega, abs(d[~end]).max())
        assert abs(d[end]).max() > 1e-6 * scale  # the far field at the end of the layer


def test_eliminating_the_auxiliary_unknowns_equals_the_lu_of_the_whole_system(coarse):
    """LinearOperators.factor (the auxiliary unknowns eliminated first: core.sparse_lu.SchurFactor) gives the
    solution of the whole system (SuperLU's spsolve of it), at omega 0 and 1.3, for both motions, and of its
    transpose and conjugate transpose (the left vectors of the eigensolver); so does the pencil's factor at a complex
    shift."""
    ops = unsteady.linearise(coarse, 0.25, far_field="layer")
    for omega in (0.0, 1.3):
        K = ops.matrix(omega)
        F = ops.factor(omega)
        assert isinstance(F, sparse_lu.SchurFactor) and F.inner.shape[0] == ops.system.layer.aux0 < ops.size
        for m in unsteady.MOTIONS:
            b = ops.rhs(m, omega)
            for trans, Kt in (("N", K), ("T", K.T), ("H", K.conj().T)):
                v = F.solve(b, trans)
                ref = spla.spsolve(Kt.tocsc(), b)
                assert np.abs(v - ref).max() <= 1e-9 * np.abs(ref).max(), (omega, m, trans)
    s = -0.2 + 0.7j
    P = ops.pencil.factor(s)
    assert isinstance(P.lu, sparse_lu.SchurFactor)
    b = ops.rhs("pitch", 0.7)
    assert np.abs(ops.pencil.Q(s) @ P.solve(b) - b).max() <= 1e-9 * np.abs(b).max()


def test_the_layer_is_stable():
    """No eigenvalue of the pencil with the layer in the right half plane near the imaginary axis (NACA 64A010 at
    M 0.8, alpha 1 deg, 65 x 25: shift-invert about 0.3 + j y, y = 0 .. 3, the 30 nearest each). Measured: the
    least damped Re lambda = -0.0057 (the wake's pole near 0), then below -0.1."""
    f = steady.solve_steady(make_ogrid(load_airfoil("naca64a010"), 65, 25), 0.8, 1.0)
    ops = unsteady.linearise(f, 0.25, far_field="layer")
    pencil = ops.pencil  # its factors eliminate the auxiliary unknowns
    lam = []
    for y in (0.0, 0.75, 1.5, 2.25, 3.0):
        s = 0.3 + 1j * y
        th = spla.eigs(pencil.factor(s).linear_operator(), k=30, which="LM", return_eigenvectors=False, tol=1e-10)
        lam.append(s + 1 / th)
    lam = np.concatenate(lam)
    assert np.all(lam.real < 0), lam[lam.real >= 0]


def test_unstretched_layer_is_the_grid_continued():
    """With sigma = 0 the layer is the grid continued by its rings, closed by the far field at the end: at omega = 0
    (where the two far fields are the same, the vortex of the circulation) the response equals that of the grid
    extended by the same rings with the local far field on the new outer circle, within the difference of their
    mean flows beyond R (the free stream in the layer, the steady solution of the extended grid). NACA 0012 at
    M 0.5, alpha 2 deg, 65 x 25, 4 cells over 3 chords; measured 5.8e-6 of c_l. (At omega > 0 they differ by the far
    fields: the local one has the whole wake as a sheet, the layer's end the vortex of the enclosed circulation,
    which is right once the layer has damped the wake.)"""
    from eigenfoil.core.grid import OGrid

    g = make_ogrid(load_airfoil("naca0012"), 65, 25)
    spec = LayerSpec(cells=4, thickness=3.0, sigma=0.0)
    f = steady.solve_steady(g, 0.5, 2.0)
    ops = unsteady.linearise(f, 0.25, far_field="layer", layer=spec)
    lay = ops.system.layer
    ge = OGrid(np.concatenate([g.x, lay.x[:, 1:]], 1), np.concatenate([g.y, lay.y[:, 1:]], 1), g.t,
               float(lay.radii[-1]), g.airfoil)
    fe = steady.solve_steady(ge, 0.5, 2.0)
    ref = unsteady.linearise(fe, 0.25, far_field="local", blend_outer=0.6 * g.radius)
    a, b = unsteady.frequency_response(ops, [0.0]), unsteady.frequency_response(ref, [0.0])
    for m in unsteady.MOTIONS:
        for load in ("cl", "cm"):
            x, y = getattr(a[m], load), getattr(b[m], load)
            assert np.all(np.abs(x - y) <= 2e-5 * np.abs(b["pitch"].cl)), (m, load, np.abs(x - y).max())


def test_bad_layer():
    for bad in (dict(cells=0), dict(thickness=0.0), dict(sigma=-1.0), dict(alpha=0.0)):
        with pytest.raises(ValueError, match="absorbing layer"):
            LayerSpec(**bad)
    f = steady.solve_steady(make_ogrid(load_airfoil("naca0012"), 33, 13), 0.5, 0.0)
    with pytest.raises(ValueError, match="far field"):
        unsteady.linearise(f, 0.25, far_field="dirichlet")
