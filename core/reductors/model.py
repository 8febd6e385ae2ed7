"""The reduced-order model: a small, immutable frequency-domain system, evaluated at many frequencies at once.

Every reductor of this package (``eigenmode.py``, ``arnoldi.py``) returns a :class:`FrequencyModel` in one form,

    (A - mu E) z = (B0 + j w B1 + w^2 B2) h,          mu = j w - s   (s = the complex shift)
    y            = C z + (D0 + j w D1 + w^2 D2) h,                        phi = basis @ z

w = omega_bar (chord based, real >= 0; any complex Laplace variable lam = j w is accepted by ``*_at``), h the
motion amplitudes (m inputs, e.g. plunge h/c and pitch alpha), z the k reduced states, y the p outputs
(y = T phi + d(w), e.g. c_l and c_m), phi the full-order potential reconstructed from the basis (n x k). In the
Laplace variable, B0 + j w B1 + w^2 B2 = B0 + lam B1 - lam^2 B2, and A - mu E = (A + s E) - lam E.

What the two reductors put in it (details in their modules):

* Arnoldi-Ritz (22)-(23) with the shift: A = I, E = H = V^H calA_s^{-1} calB V (k x k, Hessenberg-like),
  B_j = beta_j = V^H calA_s^{-1} [b_j ; 0], C = T V2 (V2 the phi rows of the Arnoldi basis), basis = V2.
* Eigenmode model (10)-(13), (28)-(30): two decoupled blocks. Modes: A = diag(lam_i - s), E = I,
  B_j = psi_i^T b_j / (y_i^T calB x_i), C = T X2, basis = X2. Static corrections (the Nc terms of (10), less their
  modal part): a nilpotent chain, A = I, E = N (block shift), z_chain,k = mu^k [h ; j w h ; w^2 h], C = T S_k.

Evaluation (``outputs``, ``states``, ``field``) is vectorised over frequencies. A and E are block diagonal
(``blocks``); each block is evaluated by the cheapest exact method: 'diag' (A^{-1} E diagonal: modes), 'nilpotent'
(A^{-1} E nilpotent: a polynomial in mu; static corrections), 'eig' (A^{-1} E = W diag(nu) W^{-1} with
cond(W) <= 1e6: partial fractions, O(F k) per input), 'schur' (complex Schur form, back substitution vectorised
over the frequencies, O(F k^2); for non-normal H with an ill-conditioned eigenvector basis) or 'solve' (batched
dense solves of (A - mu E), O(F k^3); reference). ``evaluator=`` forces one method for the non-trivial blocks.

Coupling to a structure (typical section, equations (24)-(27)). Use the matrices as a descriptor system in the
Laplace variable lam of aerodynamic time (c/V). With the motion xi = [h/c ; alpha] as the model's inputs and its rate
v = lam xi, the aerodynamic rows are linear in lam (``aero_rows()`` returns exactly these blocks; -lam B2 v is the
w^2 B2 xi term, -lam D2 v the w^2 D2 xi term):

    (A + s E) z - B0 xi - B1 v = lam (E z - B2 v),        y = C z + D0 xi + D1 v - lam D2 v.

The structure (24) is written in tau = omega_alpha t; since d/dt = (2/u_bar) d/dtau, a mode e^{lam t} has
lam_tau = (u_bar/2) lam, and (24) divided by (u_bar/2)^2 reads lam^2 M_s xi + (2/u_bar)^2 K_s xi = (2/(pi mu)) q,
q = [-c_l ; c_m] = S y (S = diag(-1, 1), c_m about the elastic axis). With g = 2/(pi mu) the coupled problem (27),
of order k + 4 in x = [z ; xi ; v], is P x = lam R x with

    P = [[A + s E, -B0,                          -B1   ],        R = [[E, 0, -B2            ],
         [0,        0,                            I     ],             [0, I,  0             ],
         [g S C,    g S D0 - (2/u_bar)^2 K_s,     g S D1]]             [0, 0,  M_s + g S D2  ]]

(the outputs' -lam D2 v moved to the right). Solve it with ``scipy.linalg.eig(P, R)`` and discard infinite
eigenvalues (R is singular when E is: static corrections, or a singular H). Only the stiffness block depends on
u_bar, so a root locus re-solves a (k + 4) problem per u_bar. At lam = j w this reduces to the V-g equation (31):
[M_s + g/w^2 Qhat(w)] xi = (2/(u_bar w))^2 K_s xi, Qhat = S (T phi + d) per unit xi.
"""
from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from typing import NamedTuple, Sequence

import numpy as np
import scipy.linalg as sla

__all__ = ["FrequencyModel", "Descriptor", "AeroRows", "as_rhs", "as_feedthrough", "output_map", "model_bytes",
           "load_model", "FILE_FORMAT", "FILE_EQUATIONS"]

#: The saved model (``model_bytes``, ``load_model``): an .npz file (numpy; scipy.io or any npz reader opens it).
FILE_FORMAT = "eigenfoil-frequency-model-1"
FILE_EQUATIONS = ("(A - mu E) z = (B[0] + j w B[1] + w^2 B[2]) h,  y = C z + (D[0] + j w D[1] + w^2 D[2]) h,  "
                  "mu = j w - shift;  w = omega_bar = omega c / V (chord based), time factor exp(+j w t); "
                  "h = the inputs (input_names), y = the outputs (output_names); A, E block diagonal (blocks)")

EIG_COND_MAX = 1e6  # largest cond(W) for the partial-fraction evaluator; beyond it, Schur
_SOLVE_CHUNK = 64


def _ro(a):
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


def as_rhs(b, n: int | None = None) -> np.ndarray:
    """The right-hand sides of (7) as an array (3, n, m): b0, b1, b2 (coefficients of 1, j w, w^2) per motion.

    Accepts an array (3, n, m) or (3, n), or a sequence of three entries (each None = zero, (n,) or (n, m)).
    """
    if isinstance(b, np.ndarray) and b.ndim in (2, 3) and b.shape[0] == 3:
        out = b if b.ndim == 3 else b[:, :, None]
        if n is not None and out.shape[1] != n:
            raise ValueError(f"right-hand sides have {out.shape[1]} rows, expected {n}")
        return out
    if len(b) != 3:
        raise ValueError("give three right-hand sides (b0, b1, b2), None for zero")
    shapes = [np.shape(x) for x in b if x is not None]
    if not shapes:
        raise ValueError("all right-hand sides are None")
    nn = shapes[0][0]
    m = max(1 if len(s) == 1 else s[1] for s in shapes)
    if n is not None and nn != n:
        raise ValueError(f"right-hand sides have {nn} rows, expected {n}")
    dtype = np.result_type(*[np.asarray(x).dtype for x in b if x is not None], np.float64)
    out = np.zeros((3, nn, m), dtype=dtype)
    for j, x in enumerate(b):
        if x is None:
            continue
        x = np.asarray(x)
        out[j] = x.reshape(nn, -1)
    return out


def as_feedthrough(d, p: int, m: int) -> np.ndarray:
    """Output feedthrough (3, p, m): d0, d1, d2 (coefficients of 1, j w, w^2); None means zero."""
    out = np.zeros((3, p, m), dtype=complex)
    if d is None:
        return out
    if isinstance(d, np.ndarray) and d.ndim == 3 and d.shape[0] == 3:
        out[:] = d
        return out
    if len(d) != 3:
        raise ValueError("give three feedthrough terms (d0, d1, d2), None for zero")
    for j, x in enumerate(d):
        if x is not None:
            out[j] = np.asarray(x).reshape(p, m)
    return out


def output_map(T, T1, phi_basis, muphi_basis, shift) -> np.ndarray:
    """C of y = C z for outputs y = T phi + j w T1 phi (loads with a rate term), for a state-space basis.

    The reduced state represents u_s = [mu phi ; phi] (mu = j w - s) by [muphi_basis ; phi_basis] z, so
    j w phi = (mu + s) phi = (muphi_basis + s phi_basis) z and C = T phi_basis + T1 (muphi_basis + s phi_basis):
    a constant output map (no j w in C), exact wherever the state is. T or T1 may be None (zero).
    """
    k = phi_basis.shape[1]
    C = None
    if T is not None:
        C = np.asarray(T @ phi_basis, dtype=complex)
    if T1 is not None:
        C1 = np.asarray(T1 @ (muphi_basis + shift * phi_basis), dtype=complex)
        C = C1 if C is None else C + C1
    if C is None:
        return np.zeros((0, k), complex)
    p = (T if T is not None else T1).shape[0]
    return C.reshape(p, k)


class Descriptor(NamedTuple):
    """(A - mu E) z = (B0 + j w B1 + w^2 B2) h, y = C z + (D0 + j w D1 + w^2 D2) h, mu = j w - shift."""

    A: np.ndarray
    E: np.ndarray
    B0: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C: np.ndarray
    D0: np.ndarray
    D1: np.ndarray
    D2: np.ndarray
    shift: complex


class AeroRows(NamedTuple):
    """Linear-in-lam aerodynamic rows for x = [z ; h ; v], v = lam h:  P x = lam R x,  y = Cy x + lam Cy_lam x."""

    P: np.ndarray
    R: np.ndarray
    Cy: np.ndarray
    Cy_lam: np.ndarray


# ----------------------------------------------------------------------------------------------------------------------
# Per-block evaluators
# ----------------------------------------------------------------------------------------------------------------------

class _Part:
    """One decoupled block of (A, E); evaluates z_b(lam) and C_b z_b(lam) for many lam."""

    method = ""

    def __init__(self, sl, A, E, B, C):
        self.sl = sl
        self.k = A.shape[0]

    def states(self, lam, mu, coef):
        raise NotImplementedError

    def outputs(self, lam, mu, coef):
        raise NotImplementedError

    def poles_mu(self):
        return np.empty(0, complex)


class _Spectral(_Part):
    """A^{-1} E = W diag(nu) W^{-1}: z = W diag(1 / (1 - mu nu)) W^{-1} A^{-1} B(lam). W = None means identity."""

    def __init__(self, sl, A, E, B, C, nu, W, method):
        super().__init__(sl, A, E, B, C)
        self.method = method
        AiB = np.linalg.solve(A, B.transpose(1, 0, 2).reshape(self.k, -1)).reshape(self.k, 3, -1).transpose(1, 0, 2)
        if W is None:
            self.Bt = AiB
            self.Ct = C.astype(complex)
        else:
            Wi = np.linalg.inv(W)
            self.Bt = np.einsum("ak,jkm->jam", Wi, AiB)
            self.Ct = C @ W
        self.W = W
        self.nu = nu
        # outputs: y = sum_j coef_j sum_k R[j, p, k, m] / (1 - mu nu_k)
        self.R = self.Ct[None, :, :, None] * self.Bt[:, None, :, :]

    def _scale(self, mu):
        return 1.0 / (1.0 - mu[:, None] * self.nu[None, :])

    def states(self, lam, mu, coef):
        zt = np.einsum("fj,jkm->fkm", coef, self.Bt) * self._scale(mu)[:, :, None]
        return zt if self.W is None else np.matmul(self.W, zt)

    def outputs(self, lam, mu, coef):
        return np.einsum("fj,jpkm,fk->fpm", coef, self.R, self._scale(mu), optimize=True)

    def poles_mu(self):
        nz = self.nu != 0
        return 1.0 / self.nu[nz]


class _Nilpotent(_Part):
    """A^{-1} E = M nilpotent (M^q = 0): z = sum_{i<q} mu^i M^i A^{-1} B(lam), a polynomial in mu."""

    method = "nilpotent"

    def __init__(self, sl, A, E, B, C, M, q):
        super().__init__(sl, A, E, B, C)
        AiB = np.linalg.solve(A, B.transpose(1, 0, 2).reshape(self.k, -1)).reshape(self.k, 3, -1).transpose(1, 0, 2)
        G = [AiB]
        for _ in range(1, q):
            G.append(np.einsum("ab,jbm->jam", M, G[-1]))
        self.G = np.array(G)  # (q, 3, k, m)
        self.CG = np.einsum("pk,ijkm->ijpm", C, self.G)
        self.q = q

    def _powers(self, mu):
        return mu[:, None] ** np.arange(self.q)[None, :]

    def states(self, lam, mu, coef):
        return np.einsum("fi,fj,ijkm->fkm", self._powers(mu), coef, self.G, optimize=True)

    def outputs(self, lam, mu, coef):
        return np.einsum("fi,fj,ijpm->fpm", self._powers(mu), coef, self.CG, optimize=True)


class _Schur(_Part):
    """A^{-1} E = Z T Z^H (complex Schur): (I - mu T) zt = Z^H A^{-1} B(lam) by back substitution over all lam."""

    method = "schur"

    def __init__(self, sl, A, E, B, C, M):
        super().__init__(sl, A, E, B, C)
        T, Z = sla.schur(M.astype(complex), output="complex")
        AiB = np.linalg.solve(A, B.transpose(1, 0, 2).reshape(self.k, -1)).reshape(self.k, 3, -1).transpose(1, 0, 2)
        self.T, self.Z = T, Z
        self.Bt = np.einsum("ka,jkm->jam", Z.conj(), AiB)
        self.Ct = C @ Z

    def _zt(self, mu, coef):
        G = np.einsum("fj,jkm->fkm", coef, self.Bt)  # (F, k, m), overwritten by the solution
        d = 1.0 - mu[:, None] * np.diag(self.T)[None, :]
        T = self.T
        for i in range(self.k - 1, -1, -1):
            zi = G[:, i, :] / d[:, i, None]
            G[:, i, :] = zi
            if i:
                G[:, :i, :] += (mu[:, None, None] * T[None, :i, i, None]) * zi[:, None, :]
        return G

    def states(self, lam, mu, coef):
        return np.matmul(self.Z, self._zt(mu, coef))

    def outputs(self, lam, mu, coef):
        return np.matmul(self.Ct, self._zt(mu, coef))

    def poles_mu(self):
        nu = np.diag(self.T)
        return 1.0 / nu[nu != 0]


class _Solve(_Part):
    """Batched dense solves of (A - mu E) z = B(lam) (chunks of frequencies)."""

    method = "solve"

    def __init__(self, sl, A, E, B, C):
        super().__init__(sl, A, E, B, C)
        self.A, self.E, self.B, self.C = A.astype(complex), E.astype(complex), B, C

    def states(self, lam, mu, coef):
        out = np.empty((mu.shape[0], self.k, self.B.shape[2]), complex)
        for a in range(0, mu.shape[0], _SOLVE_CHUNK):
            f = slice(a, a + _SOLVE_CHUNK)
            M = self.A[None] - mu[f, None, None] * self.E[None]
            out[f] = np.linalg.solve(M, np.einsum("fj,jkm->fkm", coef[f], self.B))
        return out

    def outputs(self, lam, mu, coef):
        return np.matmul(self.C, self.states(lam, mu, coef))

    def poles_mu(self):
        ev = sla.eigvals(self.A, self.E)
        return ev[np.isfinite(ev)]


def _make_part(sl, A, E, B, C, evaluator):
    k = A.shape[0]
    if evaluator == "solve":
        return _Solve(sl, A, E, B, C)
    try:
        M = np.linalg.solve(A, E)
    except np.linalg.LinAlgError:
        return _Solve(sl, A, E, B, C)
    # exact structure first (whatever was asked for the general blocks): diagonal, then nilpotent
    if np.count_nonzero(M - np.diag(np.diag(M))) == 0:
        return _Spectral(sl, A, E, B, C, np.diag(M).astype(complex), None, "diag")
    if not np.any(np.triu(M)) or not np.any(np.tril(M)):  # strictly triangular: nilpotent
        P = M.copy()
        for q in range(1, k + 1):
            if not np.any(P):
                return _Nilpotent(sl, A, E, B, C, M, q)
            P = P @ M
    if evaluator in ("auto", "eig"):
        nu, W = np.linalg.eig(M)
        W = W.astype(complex)
        cond = np.linalg.cond(W)
        if evaluator == "eig" or (np.isfinite(cond) and cond <= EIG_COND_MAX):
            part = _Spectral(sl, A, E, B, C, nu.astype(complex), W, "eig")
            part.cond = cond
            return part
    return _Schur(sl, A, E, B, C, M)


# ----------------------------------------------------------------------------------------------------------------------
# The model
# ----------------------------------------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class FrequencyModel:
    """(A - mu E) z = (B0 + j w B1 + w^2 B2) h,  y = C z + (D0 + j w D1 + w^2 D2) h,  mu = j w - shift.

    A, E  (k, k)       block diagonal with the block sizes ``blocks`` (one block unless given)
    B     (3, k, m)    B[0], B[1], B[2] = B0, B1, B2
    C     (p, k)
    D     (3, p, m)
    basis (n, k) or None: phi = basis @ z
    kind: 'arnoldi' | 'eigenmode' | ...; info: what the reductor measured (timings, sizes, ritz values...)
    evaluator: 'auto' (default), 'eig', 'schur' or 'solve' for the non-diagonal blocks.
    All arrays are read-only. See the module docstring for the evaluators and for coupling to a structure.
    """

    A: np.ndarray
    E: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    shift: complex = 0j
    basis: np.ndarray | None = None
    blocks: tuple[int, ...] | None = None
    kind: str = ""
    input_names: tuple[str, ...] = ()
    output_names: tuple[str, ...] = ()
    block_names: tuple[str, ...] = ()
    info: dict = field(default_factory=dict)
    evaluator: str = "auto"

    def __post_init__(self):
        A = np.atleast_2d(np.asarray(self.A, dtype=complex))
        E = np.atleast_2d(np.asarray(self.E, dtype=complex))
        k = A.shape[0]
        B = np.asarray(self.B, dtype=complex)
        if B.ndim == 2:
            B = B[:, :, None]
        if A.shape != (k, k) or E.shape != (k, k) or B.shape[:2] != (3, k):
            raise ValueError(f"inconsistent shapes: A {A.shape}, E {E.shape}, B {B.shape}")
        m = B.shape[2]
        C = np.asarray(self.C, dtype=complex).reshape(-1, k)
        p = C.shape[0]
        D = as_feedthrough(self.D, p, m)
        blocks = tuple(self.blocks) if self.blocks else (k,)
        if sum(blocks) != k:
            raise ValueError(f"block sizes {blocks} do not add up to {k}")
        if self.evaluator not in ("auto", "eig", "schur", "solve"):
            raise ValueError(f"unknown evaluator {self.evaluator!r}")
        basis = self.basis
        if basis is not None:
            basis = np.asarray(basis)
            if basis.shape[1] != k:
                raise ValueError(f"basis has {basis.shape[1]} columns, expected {k}")
            basis = _ro(basis)
        set_ = object.__setattr__
        for name, val in (("A", A), ("E", E), ("B", B), ("C", C), ("D", D)):
            set_(self, name, _ro(val))
        set_(self, "basis", basis)
        set_(self, "blocks", blocks)
        set_(self, "shift", complex(self.shift))
        set_(self, "input_names", tuple(self.input_names))
        set_(self, "output_names", tuple(self.output_names))
        parts, a = [], 0
        for kb in blocks:
            sl = slice(a, a + kb)
            off = np.ones((k,), bool)
            off[sl] = False
            if np.any(A[sl][:, off]) or np.any(E[sl][:, off]) or np.any(A[off][:, sl]) or np.any(E[off][:, sl]):
                raise ValueError(f"A, E are not block diagonal with blocks {blocks}")
            ev = "solve" if self.evaluator == "solve" else self.evaluator
            parts.append(_make_part(sl, A[sl, sl], E[sl, sl], B[:, sl], C[:, sl], ev))
            a += kb
        set_(self, "_parts", tuple(parts))

    def spectral_decomposition(self) -> tuple[np.ndarray, np.ndarray]:
        """(nu, W) with A^{-1} E = W diag(nu) W^{-1} for a one-block model: the evaluator's own decomposition when it
        made one (no second eig), else numpy's. The poles are shift + 1 / nu (nu != 0); the columns of basis @ W are
        the state-space vectors of the modes (Ritz vectors for an Arnoldi-Ritz model)."""
        if len(self.blocks) != 1:
            raise ValueError(f"a spectral decomposition needs one block, the model has {len(self.blocks)}")
        part = self._parts[0]
        if getattr(part, "W", None) is not None and getattr(part, "nu", None) is not None:
            return np.asarray(part.nu), np.asarray(part.W)
        return np.linalg.eig(np.linalg.solve(self.A, self.E))

    # --- sizes ---
    @property
    def n_states(self) -> int:
        """Number of reduced states k."""
        return self.A.shape[0]

    n_inputs = property(lambda self: self.B.shape[2], doc="Number of inputs m (the columns of h).")
    n_outputs = property(lambda self: self.C.shape[0], doc="Number of outputs p (the rows of y).")

    @property
    def methods(self) -> tuple[str, ...]:
        """The evaluator chosen for each block."""
        return tuple(p.method for p in self._parts)

    # --- evaluation ---
    def _prep(self, lam):
        lam = np.asarray(lam, dtype=complex)
        scalar = lam.ndim == 0
        lam = lam.reshape(-1)
        mu = lam - self.shift
        coef = np.stack([np.ones_like(lam), lam, -lam * lam], axis=1)  # 1, j w, w^2
        return scalar, lam, mu, coef

    def outputs_at(self, lam, feedthrough: bool = True) -> np.ndarray:
        """y at Laplace values lam (complex, any shape -> (F, p, m); a scalar gives (p, m))."""
        scalar, lam, mu, coef = self._prep(lam)
        y = np.zeros((lam.shape[0], self.n_outputs, self.n_inputs), complex)
        for part in self._parts:
            y += part.outputs(lam, mu, coef)
        if feedthrough:
            y += np.einsum("fj,jpm->fpm", coef, self.D)
        return y[0] if scalar else y

    def states_at(self, lam) -> np.ndarray:
        """z at Laplace values lam: (F, k, m) (scalar lam gives (k, m))."""
        scalar, lam, mu, coef = self._prep(lam)
        z = np.empty((lam.shape[0], self.n_states, self.n_inputs), complex)
        for part in self._parts:
            z[:, part.sl] = part.states(lam, mu, coef)
        return z[0] if scalar else z

    def outputs(self, w, feedthrough: bool = True) -> np.ndarray:
        """y(w) = T phi + d(w) at reduced frequencies w = omega_bar: (F, p, m), or (p, m) for a scalar w."""
        return self.outputs_at(1j * np.asarray(w), feedthrough)

    def states(self, w) -> np.ndarray:
        """Reduced states z(w): (F, k, m), or (k, m) for a scalar w."""
        return self.states_at(1j * np.asarray(w))

    def field(self, w, inputs=None) -> np.ndarray:
        """Full-order phi(w) = basis @ z(w): (F, n, m') (or (n, m')) for the inputs selected (default all)."""
        if self.basis is None:
            raise ValueError("this model carries no basis")
        z = self.states(w)
        if inputs is not None:
            z = z[..., inputs]
        return np.matmul(self.basis, z)

    __call__ = outputs

    # --- structure ---
    def poles(self) -> np.ndarray:
        """Finite poles of the model in lam (= shift + mu, the eigenvalues of (A, E) shifted back), unsorted."""
        mus = [p.poles_mu() for p in self._parts]
        return self.shift + np.concatenate(mus) if mus else np.empty(0, complex)

    def descriptor(self) -> Descriptor:
        """The reduced matrices (see the class docstring): what a coupled (aeroelastic) model builds on."""
        return Descriptor(self.A, self.E, self.B[0], self.B[1], self.B[2], self.C, self.D[0], self.D[1], self.D[2],
                          self.shift)

    def aero_rows(self) -> AeroRows:
        """Linear-in-lam form with x = [z ; h ; v], v = lam h (k + 2m columns):

        P = [A + s E, -B0, -B1],  R = [E, 0, -B2]      (P x = lam R x  <=>  the model's state equation)
        Cy = [C, D0, D1],         Cy_lam = [0, 0, -D2] (y = Cy x + lam Cy_lam x)
        """
        k, m, p = self.n_states, self.n_inputs, self.n_outputs
        s = self.shift
        P = np.hstack([self.A + s * self.E, -self.B[0], -self.B[1]])
        R = np.hstack([self.E, np.zeros((k, m)), -self.B[2]])
        Cy = np.hstack([self.C, self.D[0], self.D[1]])
        Cy_lam = np.hstack([np.zeros((p, k + m)), -self.D[2]])
        return AeroRows(P, R, Cy, Cy_lam)

    def with_outputs(self, T, d=None, output_names: Sequence[str] = ()) -> "FrequencyModel":
        """The same model with other outputs y = T phi + d(w) (needs the basis)."""
        if self.basis is None:
            raise ValueError("this model carries no basis")
        C = np.asarray(T @ self.basis)
        return FrequencyModel(self.A, self.E, self.B, C, as_feedthrough(d, C.shape[0], self.n_inputs), self.shift,
                              self.basis, self.blocks, self.kind, self.input_names, tuple(output_names),
                              self.block_names, dict(self.info), self.evaluator)

    def with_evaluator(self, evaluator: str) -> "FrequencyModel":
        """The same model with another evaluator ('auto', 'eig', 'schur' or 'solve')."""
        return FrequencyModel(self.A, self.E, self.B, self.C, self.D, self.shift, self.basis, self.blocks, self.kind,
                              self.input_names, self.output_names, self.block_names, dict(self.info), evaluator)

    def __repr__(self) -> str:
        return (f"FrequencyModel(kind={self.kind!r}, states={self.n_states}, inputs={self.n_inputs}, "
                f"outputs={self.n_outputs}, shift={self.shift:.4g}, blocks={self.blocks}, methods={self.methods})")


def model_bytes(model: FrequencyModel, metadata: dict | None = None) -> bytes:
    """The model as the bytes of an .npz file: A, E (k, k), B (3, k, m), C (p, k), D (3, p, m), shift, blocks, kind,
    input_names, output_names, block_names, equations (FILE_EQUATIONS, the meaning of the arrays), format
    (FILE_FORMAT) and metadata (a JSON object: the case and the conventions, as the caller gives them). The
    full-order basis is not saved (n x k; the loaded model has none). No pickles: every entry is a plain array."""
    arrays = {"A": model.A, "E": model.E, "B": model.B, "C": model.C, "D": model.D,
              "shift": np.array(model.shift, complex), "blocks": np.array(model.blocks, int),
              "kind": np.array(model.kind), "input_names": np.array(model.input_names, dtype=str),
              "output_names": np.array(model.output_names, dtype=str),
              "block_names": np.array(model.block_names, dtype=str), "equations": np.array(FILE_EQUATIONS),
              "format": np.array(FILE_FORMAT), "metadata": np.array(json.dumps(metadata or {}, allow_nan=False))}
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def load_model(file, evaluator: str = "auto") -> tuple[FrequencyModel, dict]:
    """(FrequencyModel, metadata) from a file written with ``model_bytes`` (a path or a binary file object)."""
    with np.load(file, allow_pickle=False) as f:
        if "format" not in f.files or str(f["format"]) != FILE_FORMAT:
            raise ValueError(f"not an eigenfoil model file (expected format {FILE_FORMAT!r})")
        names = lambda key: tuple(str(x) for x in f[key])  # noqa: E731
        model = FrequencyModel(f["A"], f["E"], f["B"], f["C"], f["D"], complex(f["shift"]),
                               None, tuple(int(b) for b in f["blocks"]),
                               str(f["kind"]), names("input_names"), names("output_names"), names("block_names"),
                               {}, evaluator)
        return model, json.loads(str(f["metadata"]))
