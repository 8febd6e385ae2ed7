"""Eigenmode reduced-order model with Nc static corrections and a complex shift, equations (10)-(13), (28)-(30).

Conventions of core/eigenmodes.py: lam = j w, mu = lam - s, shifted state u_s = [mu phi ; phi],
K = calA_s^{-1} calB, eigenpairs lam_i, x2_i (right), psi_i (left, psi^T Q(lam) = 0), mu_i = lam_i - s,
c_i = y_i^T calB x_i = psi_i^T (2 lam_i A2 - A1) x2_i (the same with or without the shift; 1 for a Spectrum).

For a constant right-hand side btilde = [b ; 0], (I - mu K)^{-1} = sum_{k<Nc} mu^k K^k + mu^Nc K^Nc (I - mu K)^{-1}.
The first sum applied to calA_s^{-1} btilde is the static part of (10), u_{s,1} = calA_s^{-1} btilde,
u_{s,k} = calA_s^{-1} calB u_{s,k-1} (12). In the remainder the spectral projector of K on 1/mu_i is
x_i y_i^T calA_s / (mu_i c_i), which gives (11) in shifted form,

    u_s = sum_{k=1..Nc} mu^{k-1} u_{s,k} + sum_i (mu/mu_i)^Nc (psi_i^T b) / ((mu_i - mu) c_i) x_i
          (y_i^T btilde = psi_i^T b: btilde has a zero lower block and psi is the first block of y_i),

exact when all finite modes are kept and Nc exceeds the degree d of the polynomial part of Q(lam)^{-1} (its growth
as lam -> infinity, i.e. the part of the infinite eigenvalues that K^Nc must annihilate). Measured on small dense
pencils (tests/test_rom.py): A2 nonsingular, or zero rows of A2 where A1 survives (radiation-type rows):
Q^{-1} -> 0, Nc = 0 is exact. Purely algebraic rows (A1 = A2 = 0: Dirichlet, Neumann): d = 0, Nc >= 1. A bordered,
saddle-point-like unknown (say Gamma) entering the other rows through A0 only, with a constraint row of A0 only:
d = 2, Nc >= 3; with A1 in the constraint row (a Kutta condition on the unsteady pressure): d = 1, Nc >= 2. The
paper's Nc = 5 covers all of these; Nc = 0 with algebraic rows misses a frequency-independent part of phi.
A neglected mode i contributes an error factor |(j w - s)/(lam_i - s)|^Nc (30).

Frequency-dependent right-hand side: b(lam) = b0 + lam b1 - lam^2 b2 (w^2 = -lam^2); by linearity the expansion is
applied to each of b0, b1, b2 (per motion) and summed with the coefficients 1, j w, w^2.

Evaluation and the model's form. With (mu/mu_i)^Nc / (mu_i - mu) = 1 / (mu_i - mu) - sum_{k<Nc} mu^k / mu_i^{k+1},

    phi = sum_i x2_i (psi_i^T b(lam)) / (c_i (mu_i - mu)) + sum_{k<Nc} mu^k S_k b(lam),
    S_k b = (u_{s,k+1}[b])_2 - sum_i x2_i (psi_i^T b) / (c_i mu_i^{k+1})      (the static corrections less their
                                                                              modal part: the neglected modes' share)

which is the FrequencyModel form with two blocks: 'modes' (A = diag(mu_i), E = I, B_j = psi^T b_j / c,
C = T X2, basis X2: the modal form) and 'static' (a nilpotent chain, A = I, E = block shift N, states
r_k = mu^k [h ; j w h ; w^2 h] for k < Nc, C = T S_k, basis S_k; 3 m Nc states). Both forms are algebraically
identical to (10)-(11); both lose digits when Nc is large and some |mu_i| is small (the paper: Nc between 1 and 6).
"""
from __future__ import annotations

import time
from typing import Sequence

import numpy as np

from ..eigenmodes import (
    Box,
    Circle,
    PencilFactor,
    QuadraticPencil,
    Spectrum,
    as_pencil,
    eigenmodes,
)
from .model import FrequencyModel, as_feedthrough, as_rhs, output_map

__all__ = ["eigenmode_rom", "neglected_mode_bound", "error_factor"]


def neglected_mode_bound(spectrum: Spectrum, shift) -> float:
    """A lower bound R on |lam_i - s| over the modes NOT in a complete spectrum (0 if unknown).

    For a complete circle region: R = radius - |centre - s|; for a complete box: the distance from s to the box
    boundary (s inside); for count(N): the distance of the farthest kept eigenvalue is not a bound, 0 is returned.
    """
    reg = spectrum.region
    s = complex(shift)
    if not spectrum.complete:
        return 0.0
    if isinstance(reg, Circle):
        return max(0.0, reg.radius - abs(reg.center - s))
    if isinstance(reg, Box):
        if not reg.contains(s):
            return 0.0
        return float(min(s.real - reg.x0, reg.x1 - s.real, s.imag - reg.y0, reg.y1 - s.imag))
    return 0.0


def error_factor(model: FrequencyModel, w) -> np.ndarray:
    """(|j w - s| / R)^Nc of (30) for an eigenmode model (R = info['neglected_bound']); < 1 where it is valid."""
    R = model.info.get("neglected_bound", 0.0)
    Nc = model.info.get("n_corrections", 0)
    mu = np.abs(1j * np.asarray(w) - model.shift)
    if R <= 0:
        return np.full(mu.shape, np.inf)
    return (mu / R) ** Nc


def eigenmode_rom(pencil, b, *, spectrum: Spectrum | None = None, region=None, shift=None, n_corrections: int = 5,
                  T=None, d=None, T1=None, factor: PencilFactor | None = None, modes=None, input_names: Sequence[str] = (),
                  output_names: Sequence[str] = (), evaluator: str = "auto", **eig_kwargs) -> FrequencyModel:
    """Eigenmode ROM (10)-(13) with Nc = n_corrections static corrections about the shift s (28)-(30).

    pencil: QuadraticPencil (or (A0, A1, A2)); b: (b0, b1, b2) each (n,) or (n, m), or an array (3, n, m);
    spectrum: a Spectrum with left vectors (else it is computed: eigenmodes(pencil, region=region, sigma=shift,
    factor=factor, **eig_kwargs)); shift: default spectrum.sigma; modes: optional boolean mask / index array of the
    spectrum's modes to keep; T, T1, d: outputs y = T phi + j w T1 phi + d0 + j w d1 + w^2 d2 (T1 through the
    mu phi block of the state vectors, see model.output_map); factor: PencilFactor of Q(shift) to reuse.
    Returns a FrequencyModel (kind 'eigenmode', blocks ('modes', 'static')); info has 'eigenvalues', 'c' (the
    y^T calB x used), 'n_corrections', 'neglected_bound' (R of neglected_mode_bound), 'seconds'.
    """
    t0 = time.perf_counter()
    if isinstance(pencil, (tuple, list)):
        pencil = QuadraticPencil(*pencil)
    pencil = as_pencil(pencil)
    n = pencil.n
    if spectrum is None:
        if region is None:
            raise TypeError("give a spectrum or a region")
        spectrum = eigenmodes(pencil, region=region, sigma=shift, factor=factor, left=True, **eig_kwargs)
    if spectrum.left is None:
        raise ValueError("the spectrum has no left vectors")
    s = complex(spectrum.sigma if shift is None else shift)
    Nc = int(n_corrections)
    if Nc < 0:
        raise ValueError("n_corrections must be >= 0")
    lam = np.asarray(spectrum.eigenvalues)
    X2 = np.asarray(spectrum.right)
    Psi = np.asarray(spectrum.left)
    if modes is not None:
        sel = np.asarray(modes)
        lam, X2, Psi = lam[sel], X2[:, sel], Psi[:, sel]
    if not np.all(np.isfinite(Psi)):
        raise ValueError("some left vectors are missing (nan): recompute the spectrum")
    Bf = as_rhs(b, n)
    m = Bf.shape[2]
    q = 3 * m
    bcols = Bf.transpose(1, 0, 2).reshape(n, q)  # column j * m + motion
    mu = lam - s
    c = np.einsum("ni,ni->i", Psi, pencil.A2 @ X2) * (2 * lam) - np.einsum("ni,ni->i", Psi, pencil.A1 @ X2)
    PB = (Psi.T @ bcols) / c[:, None]  # (modes, q): psi_i^T b / c_i
    nm = lam.shape[0]
    C_modes = output_map(T, T1, X2, X2 * mu, s)  # modal state vectors x_s = [mu_i x2 ; x2]
    p = C_modes.shape[0]

    # static chain
    S = np.zeros((n, Nc * q), complex)  # phi block of the chain vectors
    S1 = np.zeros((n, Nc * q), complex)  # their mu phi block (for outputs with T1)
    if Nc:
        if factor is None or factor.sigma != s:
            factor = pencil.factor(s)
        U = np.zeros((2 * n, q), complex)
        nz = np.linalg.norm(bcols, axis=0) > 0
        U[n:, nz] = factor.solve(bcols[:, nz])  # u_{s,1} = calA_s^{-1} [b ; 0]
        for k in range(Nc):
            if k:
                U = factor.apply(U)  # u_{s,k+1} = calA_s^{-1} calB u_{s,k}
            coef = PB / mu[:, None] ** (k + 1)
            S[:, k * q:(k + 1) * q] = U[n:] - X2 @ coef
            S1[:, k * q:(k + 1) * q] = U[:n] - (X2 * mu) @ coef
    kc = Nc * q
    ktot = nm + kc
    A = np.zeros((ktot, ktot), complex)
    E = np.zeros((ktot, ktot), complex)
    B = np.zeros((3, ktot, m), complex)
    A[:nm, :nm] = np.diag(mu)
    E[:nm, :nm] = np.eye(nm)
    for j in range(3):
        B[j, :nm] = PB[:, j * m:(j + 1) * m]
    if kc:
        A[nm:, nm:] = np.eye(kc)
        for k in range(1, Nc):
            idx = np.arange(q)
            E[nm + k * q + idx, nm + (k - 1) * q + idx] = 1.0
        for j in range(3):
            B[j, nm + j * m + np.arange(m), np.arange(m)] = 1.0
    C_static = output_map(T, T1, S, S1, s)
    C = np.hstack([C_modes.reshape(p, nm), C_static])
    basis = np.hstack([X2, S])
    D = as_feedthrough(d, p, m)
    blocks = tuple(x for x in (nm, kc) if x)
    names = tuple(nme for nme, x in (("modes", nm), ("static", kc)) if x)
    info = {"eigenvalues": lam.copy(), "c": c, "n_corrections": Nc, "n_modes": nm,
            "neglected_bound": neglected_mode_bound(spectrum, s) if modes is None else 0.0,
            "spectrum_complete": spectrum.complete, "seconds": 0.0}
    model = FrequencyModel(A, E, B, C, D, s, basis, blocks, "eigenmode", tuple(input_names), tuple(output_names),
                           names, info, evaluator)
    info["seconds"] = time.perf_counter() - t0
    return model
