"""Reduced-order models of the airfoil's unsteady loads: the one bridge from the full-order model
(core.unsteady.LinearOperators) to the reductors of core.reductors, used by the command line, the flutter code, the
recordings and the explorer.

    ops = linearise(steady, axis=0.25)
    rom = build(ops, "arnoldi", shift=0.5 + 0.5j, states=73)              # block Arnoldi-Ritz, (14)-(23)
    rom = build(ops, "eigen", region=circle(0, 0.5, 0.8), corrections=5)   # eigenmodes + static corrections, (10)-(13)
    rom.coefficients(omega)      # (F, 2, 2): [c_l, c_m] x [plunge, pitch], complex, per unit motion
    rom.response(omega)          # {motion: core.unsteady.FrequencyResponse}, as core.unsteady.frequency_response
    rom.model                    # core.reductors.FrequencyModel: the reduced matrices (descriptor(), aero_rows())

Conventions (core.conventions, docs/conventions.md):

* inputs, in this order: ``MOTIONS = ('plunge', 'pitch')`` -- plunge per unit h/c positive down, pitch per radian
  nose-up about ``ops.axis``; outputs ``('cl', 'cm')`` -- c_l positive up, c_m nose-up about ``ops.axis``;
* right-hand sides ``ops.inputs`` b (3, N, 2) = (b0, b1, b2) of (7) per motion (coefficients of 1, j w, w^2);
* loads y = T0 v + j w T1 v + d0 + j w d1: ``ops.output_operators`` (T0, T1; T1 the rate term through the state's
  mu phi block) and ``ops.feedthrough`` (d0, d1, 0), each (2 outputs, 2 motions);
* w = omega_bar = omega c / V >= 0, time factor exp(+j w t); lam = j w is the Laplace variable of the pencil
  Q(lam) = A0 + lam A1 - lam^2 A2 (core.eigenmodes).

``build_seconds`` counts everything the model needs beyond the operators: the LU of Q(shift), the Krylov iterations
(eigenvalues and both eigenvector sets, or the Arnoldi basis), the static corrections and the small matrices.
A Krylov eigen-iteration that did not complete its region, or eigenpairs whose residual exceeds RESIDUAL_WARN, raise
a ``KrylovWarning`` naming the eigenvalues concerned (never silent).
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from .conventions import DEFAULT_STATES, MIN_STATES, MOTIONS, OUTPUTS, ROM_METHODS, check_states, rom_method
from .eigenmodes import (
    Box,
    Circle,
    Count,
    PencilFactor,
    Spectrum,
    box,
    circle,
    count,
    eigenmodes,
)
from .reductors import FrequencyModel, arnoldi_rom, eigenmode_rom, error_factor
from .unsteady import (
    FrequencyResponse,
    LinearOperators,
    check_frequencies,
    frequency_response,
)

__all__ = ["MOTIONS", "OUTPUTS", "METHODS", "AeroROM", "RomResponse", "ROMWarning", "KrylovWarning",
           "ValidityWarning", "spectrum", "arnoldi", "eigen", "build", "parse_region", "DEFAULT_SHIFT",
           "DEFAULT_STATES", "DEFAULT_REGION", "DEFAULT_CORRECTIONS", "RESIDUAL_WARN", "ERROR_FLOOR", "RomCheck",
           "check", "check_points", "relative_errors", "check_shift", "check_states",
           "MIN_STATES"]

METHODS = ROM_METHODS
DEFAULT_SHIFT = 0.5 + 0.5j  # Arnoldi-Ritz, as in the paper
DEFAULT_REGION = circle(0.0, 0.5, 0.8)  # the paper's ROM1 (valid for 0 <= omega_bar <= 1)
DEFAULT_CORRECTIONS = 5
ERROR_FLOOR = 0.1  # of relative_errors: where a coefficient nearly vanishes, relative to this share of its largest value
RESIDUAL_WARN = 1e-8  # relative residual (normwise backward error) above which an eigenpair is reported
#: First Krylov request of an eigenmode model: one per K0_UNKNOWNS unknowns (at least 24). Only a first guess (the
#: request grows until the region is complete), but every extra round repeats the work: ROM1 at 129x51 (N = 6601)
#: needs 150 eigenvalues about its centre; from 24 it took three rounds (23 s), from 137 one (14 s).
K0_UNKNOWNS = 48
VALIDITY_FACTOR = 1.0  # (|j w - s| / R)^Nc of (30) above which an eigenmode model is outside its range


class ROMWarning(UserWarning):
    """Something about a reduced-order model the user must know (the CLI prints these as one-line warnings)."""


class KrylovWarning(ROMWarning):
    """A Krylov eigen-iteration did not complete its region, or some eigenpairs are inaccurate."""


class ValidityWarning(ROMWarning):
    """An eigenmode model evaluated where the neglected-mode factor (30) is not small (>= VALIDITY_FACTOR)."""


def parse_region(kind: str, values) -> Circle | Box | Count:
    """A region from its CLI form: 'circle' (cx, cy, r), 'box' (x0, x1, y0, y1) or 'count' (N). ValueError if empty."""
    vals = [float(v) for v in np.atleast_1d(values)]
    need = {"circle": 3, "box": 4, "count": 1}.get(kind)
    if need is None:
        raise ValueError(f"unknown region {kind!r}: circle, box or count")
    if len(vals) != need:
        raise ValueError(f"{kind} needs {need} number{'s' if need > 1 else ''}, got {len(vals)}")
    if not all(np.isfinite(vals)):
        raise ValueError(f"{kind} values must be finite numbers")
    if kind == "circle":
        if vals[2] <= 0:
            raise ValueError(f"the circle is empty: radius must be > 0, got {vals[2]:g}")
        return circle(*vals)
    if kind == "box":
        if not (vals[1] > vals[0] and vals[3] > vals[2]):
            raise ValueError("the box is empty: it needs X0 < X1 and Y0 < Y1")
        return box(*vals)
    if vals[0] != int(vals[0]) or vals[0] < 1:
        raise ValueError(f"count must be a positive integer, got {vals[0]:g}")
    return count(int(vals[0]))


def _warn_spectrum(spec: Spectrum, what: str) -> None:
    bad = np.asarray(spec.residuals) > RESIDUAL_WARN
    if spec.left_residuals is not None:
        bad |= ~np.isfinite(np.asarray(spec.left_residuals)) | (np.asarray(spec.left_residuals) > RESIDUAL_WARN)
    if not spec.complete or np.any(bad):
        names = ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in spec.eigenvalues[bad][:20]) or "none identified"
        more = f" (and {int(bad.sum()) - 20} more)" if bad.sum() > 20 else ""
        warnings.warn(f"{what}: Krylov eigen-iteration {'complete' if spec.complete else 'NOT complete'} "
                      f"({spec.reason}); eigenpairs with residual > {RESIDUAL_WARN:g}: {names}{more}",
                      KrylovWarning, stacklevel=3)


def spectrum(ops: LinearOperators, region, shift=None, left: bool = True, **kwargs) -> Spectrum:
    """Eigenvalues of the pencil of ``ops`` in ``region`` (Circle, Box, Count or an int), shift-invert Krylov about
    ``shift`` (default the region's centre), with right and (if ``left``) left eigenvectors. Warns (KrylovWarning)
    when the region is not complete or a residual exceeds RESIDUAL_WARN."""
    spec = eigenmodes(ops.pencil, region=region, sigma=shift, left=left, **kwargs)
    _warn_spectrum(spec, "eigenvalues")
    return spec


def relative_errors(y_rom, y, floor: float = ERROR_FLOOR) -> np.ndarray:
    """|y_rom - y| / max(|y|, floor * max over the frequencies (axis 0) of |y|), elementwise.

    Relative, except where a coefficient nearly vanishes (c_l of plunge at omega 0, c_m of pitch about c/4 at low
    frequency): there it is relative to ``floor`` times its largest value among the frequencies given. Absolute where
    that is zero too (c_l of plunge checked at omega 0 alone). The measure of benchmarks/rom.py and of ``check``."""
    y_rom, y = np.asarray(y_rom), np.asarray(y)
    A = np.abs(y)
    den = np.maximum(A, floor * A.max(axis=0, keepdims=True))
    return np.abs(y_rom - y) / np.where(den > 0, den, 1.0)


def check_points(omega, k: int) -> np.ndarray:
    """``k`` of the distinct frequencies omega, evenly spread by index, both ends included (all of them if fewer)."""
    w = np.unique(check_frequencies(omega))
    k = int(k)
    if k < 1:
        raise ValueError(f"the number of check frequencies must be >= 1, got {k}")
    if k >= w.size:
        return w
    return w[np.unique(np.round(np.linspace(0, w.size - 1, k)).astype(int))]


@dataclass(frozen=True, eq=False)
class RomCheck:
    """A reduced-order model against the direct solution of (7) at some frequencies, for one motion: the errors of
    c_l and c_m per frequency (``relative_errors``, floor relative to the largest |value| among these frequencies)."""

    motion: str
    omega: np.ndarray
    cl_error: np.ndarray
    cm_error: np.ndarray
    seconds: float  # of the direct solves
    floor: float = ERROR_FLOOR  # of relative_errors

    @property
    def max_error(self) -> float:
        """The largest relative error of c_l and c_m over the check frequencies."""
        return float(max(self.cl_error.max(), self.cm_error.max()))

    def to_json(self) -> dict:
        """Frequencies, c_l and c_m errors, max_error, floor and seconds of the check, as a JSON-able dict."""
        return {"omega": self.omega.tolist(), "cl_error": self.cl_error.tolist(), "cm_error": self.cm_error.tolist(),
                "max_error": self.max_error, "floor": self.floor, "seconds": self.seconds}


def check(rom: "AeroROM", ops: LinearOperators, omega, motion: str, floor: float = ERROR_FLOOR) -> RomCheck:
    """Solve (7) directly at the frequencies omega (one sparse LU each) and compare the model's c_l and c_m there."""
    w = check_frequencies(omega)
    t0 = time.perf_counter()
    ref = frequency_response(ops, w, motions=(motion,))[motion]
    seconds = time.perf_counter() - t0
    y = rom.coefficients(w)[:, :, MOTIONS.index(motion)]
    E = relative_errors(y, np.stack([ref.cl, ref.cm], 1), floor)
    return RomCheck(motion, w, E[:, 0], E[:, 1], seconds, floor)


@dataclass(frozen=True)
class RomResponse(FrequencyResponse):
    """A FrequencyResponse from a reduced-order model; its JSON adds build_seconds, states (the model size), the
    shift [re, im] and, when the model was checked, ``check`` (RomCheck.to_json)."""

    build_seconds: float = 0.0
    n_states: int = 0
    shift: complex = 0j
    check: RomCheck | None = None
    model: FrequencyModel | None = field(default=None, repr=False, compare=False)  # the model evaluated (not in JSON)

    def to_json(self) -> dict:
        """FrequencyResponse.to_json plus build_seconds, states, shift [re, im] and (if checked) ``check``."""
        out = super().to_json()
        out.update(build_seconds=self.build_seconds, states=self.n_states,
                   shift=[float(self.shift.real), float(self.shift.imag)])
        if self.check is not None:
            out["check"] = self.check.to_json()
        return out


@dataclass(frozen=True, eq=False)
class AeroROM:
    """A reduced-order model of the loads of one linearised case (inputs MOTIONS, outputs OUTPUTS)."""

    method: str  # 'eigen' | 'arnoldi'
    model: FrequencyModel = field(repr=False)
    axis: float
    build_seconds: float
    spectrum: Spectrum | None = field(default=None, repr=False)  # eigen: the modes used
    options: dict = field(default_factory=dict)

    states = property(lambda self: self.model.n_states, doc="Number of reduced aerodynamic states k of the model.")
    shift = property(lambda self: self.model.shift,
                     doc="The model's complex shift s (its states use mu = lam - s, lam = j omega_bar).")

    def coefficients(self, omega) -> np.ndarray:
        """[c_l, c_m] x [plunge, pitch] at the reduced frequencies omega (F,): complex array (F, 2, 2)."""
        return self.model.outputs(check_frequencies(omega))

    def error_factor(self, omega) -> np.ndarray:
        """Eigenmode models: the neglected-mode factor (|j w - s| / R)^Nc of (30) at omega (R: the distance from the
        shift to the nearest mode not in the complete region); small where the model is valid. Arnoldi: nan."""
        w = check_frequencies(omega)
        if self.method != "eigen":
            return np.full(w.shape, np.nan)
        return error_factor(self.model, w)

    def response(self, omega, motions=MOTIONS) -> dict:
        """{motion: RomResponse} at the reduced frequencies omega, as core.unsteady.frequency_response returns.
        Warns (ValidityWarning) where an eigenmode model's factor (30) is >= VALIDITY_FACTOR (when a bound R is known:
        a complete circle, or a complete box that contains the shift)."""
        w = check_frequencies(omega)
        f = self.error_factor(w)
        out = w[np.isfinite(f) & (f >= VALIDITY_FACTOR)]  # inf: no bound known (shift outside the region)
        if out.size:
            warnings.warn(f"eigenmode model outside its range of validity at {out.size} of {w.size} frequencies "
                          f"(omega {out.min():.4g}..{out.max():.4g}: neglected-mode factor (30) >= "
                          f"{VALIDITY_FACTOR:g}); enlarge the region or move the shift", ValidityWarning,
                          stacklevel=2)
        idx = [MOTIONS.index(m) for m in motions]  # ValueError for an unknown motion
        t0 = time.perf_counter()
        y = self.model.outputs(w)
        sec = time.perf_counter() - t0
        return {m: RomResponse(m, self.axis, w, y[:, 0, i], y[:, 1, i], self.method, sec,
                               build_seconds=self.build_seconds, n_states=self.states, shift=self.shift,
                               model=self.model)
                for m, i in zip(motions, idx)}


def check_shift(shift) -> complex:
    """The complex shift as a complex number; ValueError if it is not finite."""
    s = complex(shift)
    if not np.isfinite(s):
        raise ValueError("the shift must be a finite complex number")
    return s


def _reduced(ops: LinearOperators) -> dict:
    """The full-order model's inputs and outputs in the reductors' keywords (the order of core.conventions)."""
    T, T1 = ops.output_operators
    return {"T": T, "T1": T1, "d": ops.feedthrough, "input_names": MOTIONS, "output_names": OUTPUTS}


def arnoldi(ops: LinearOperators, states: int = DEFAULT_STATES, shift=DEFAULT_SHIFT, callback=None,
            factor: PencilFactor | None = None) -> AeroROM:
    """Block Arnoldi-Ritz model (14)-(23) with ``states`` states (at least MIN_STATES, the first block) about the
    complex ``shift``, from the six starting vectors (b0, b1, b2 of plunge and pitch). ``factor``: the LU of Q(shift) if the caller has one;
    ``callback(done, k)`` after each block."""
    states = check_states(states)
    shift = check_shift(shift)
    t0 = time.perf_counter()
    model = arnoldi_rom(ops.pencil, ops.inputs, states, shift=shift, factor=factor, callback=callback,
                        **_reduced(ops))
    return AeroROM("arnoldi", model, ops.axis, time.perf_counter() - t0, None,
                   {"states": states, "shift": shift})


def eigen(ops: LinearOperators, region=DEFAULT_REGION, shift=None, corrections: int = DEFAULT_CORRECTIONS,
          spec: Spectrum | None = None, modes=None, factor: PencilFactor | None = None, **eig_kwargs) -> AeroROM:
    """Eigenmode model (10)-(13), (28)-(30): every eigenmode in ``region`` (shift-invert Krylov about the region's
    centre; for a Count region about ``shift``) plus ``corrections`` static corrections about ``shift`` (default the
    region's centre). ``spec``: a Spectrum (with left vectors) of these operators to reuse instead of computing one;
    ``modes``: indices of the eigenmodes of the spectrum to keep (default all); ``factor``: the LU of Q(shift) if the
    caller has one."""
    corrections = int(corrections)
    if corrections < 0:
        raise ValueError(f"corrections must be >= 0, got {corrections}")
    s = None if shift is None else check_shift(shift)
    t0 = time.perf_counter()
    P = ops.pencil
    if spec is None:
        # The Krylov iteration runs about the region's centre whatever the model's shift: the region is complete once
        # every eigenvalue within its bound max |z - sigma| has converged, and that bound is smallest about the
        # centre (ROM2, shift 0.75 + 1j outside its box: bound 2.15 about the shift, 1.36 about the box centre).
        sigma = s if (isinstance(region, Count) and s is not None) else region.default_sigma()
        if factor is None or factor.sigma != sigma:
            factor = P.factor(sigma)
        if not isinstance(region, Count):
            eig_kwargs.setdefault("k0", max(24, P.n // K0_UNKNOWNS))
        spec = eigenmodes(P, region=region, sigma=sigma, factor=factor, left=True, **eig_kwargs)
        _warn_spectrum(spec, "eigenmode model")
    s_rom = spec.sigma if s is None else s
    model = eigenmode_rom(P, ops.inputs, spectrum=spec, shift=s_rom, n_corrections=corrections, modes=modes,
                          factor=factor if factor is not None and factor.sigma == s_rom else None, **_reduced(ops))
    n_modes = len(spec) if modes is None else len(modes)
    return AeroROM("eigen", model, ops.axis, time.perf_counter() - t0, spec,
                   {"region": spec.region, "shift": s_rom, "corrections": corrections, "modes": n_modes})


def build(ops: LinearOperators, method: str, **options) -> AeroROM:
    """``arnoldi(ops, **options)`` or ``eigen(ops, **options)`` by name (METHODS, or an alias of
    core.conventions.ROM_ALIASES)."""
    return (arnoldi if rom_method(method) == "arnoldi" else eigen)(ops, **options)
