"""The explorer's analysis of one case, without any GUI: the expensive part computed once (steady flow, the
full-order model linearised about the pitch axis, the direct frequency response on a coarse grid for reference), the
caches that make model changes cheap (the sparse LU at a shift, eigenmode spectra, the largest Arnoldi-Ritz model at
a shift), and :class:`ModelView`: a reduced-order model (core.airfoil_rom) with everything the page shows about it,
its response and error against the direct solution, its poles and mode shapes, V-g (31) and the coupled
typical section (27) for the root locus.

Flutter (core/aeroelastic.py): the aerodynamic model is linearised about the section's elastic axis (as
core.flutter_case.run_case does, so c_l and c_m of every plot are about the elastic axis), coupled to the typical
section (aeroelastic_model), and its root locus (on the reduced velocities of ``eigenfoil flutter``, flutter bisected
to 1e-4) gives the flutter readouts. The defaults are those of ``eigenfoil flutter``: the far field FAR_FIELDS[0], an
Arnoldi-Ritz model of DEFAULT_STATES states whose shift is tuned to the flutter frequency (:meth:`Analysis.tuned`
calls core.flutter_case.flutter_rom itself); V-g (31) with the same model's
aerodynamics (vg_from_rom) is the cross-check. At a reduced velocity the eigenvalues of (27) are solved directly
(AeroelasticModel.eigen) and matched to the selected tracked branch (:func:`branch_state`).

Units and conventions (docs/conventions.md): omega_bar = omega c / V; eigenvalues lam in the same units (e^{lam t},
t in c/V); c_l up, c_m nose-up about the pitch axis, transferred to the elastic axis for flutter; u_bar = V/(b
omega_alpha).
"""
from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, replace
from typing import Any, Callable

import numpy as np
from eigenfoil.core import aeroelastic as ae
from eigenfoil.core import airfoil_rom
from eigenfoil.core.airfoil_rom import DEFAULT_SHIFT
from eigenfoil.core.conventions import DEFAULT_STATES, FAR_FIELDS, MIN_STATES, MOTIONS, ROM_NAMES, SHOCK_MODELS, \
    check_states, far_field_name, rom_method
from eigenfoil.core.eigenmodes import blas_threads, count, eigenmodes
from eigenfoil.core.entropy import check_shock_model
from eigenfoil.core.flutter_case import AUTO_SHIFT_REAL, NEIGHBOUR_MACH, default_u_bar, flutter_rom
from eigenfoil.core.geometry import load_airfoil
from eigenfoil.core.grid import make_ogrid
from eigenfoil.core.reductors import arnoldi_prefix
from eigenfoil.core.steady import solve_steady, solve_steady_from
from eigenfoil.core.typical_section import PRESETS
from eigenfoil.core.unsteady import frequency_response, linearise

METHODS = {m: ROM_NAMES[m] for m in ("arnoldi", "eigen")}  # the model choices of the page, in its order
OMEGA_MAX = 2.0  # frequency range of the response plots (the paper's ROMs are built for 0 <= omega_bar <= 2)
NEAR_FLUTTER = 0.1  # omega_bar: the direct solves within this of the flutter frequency are "near flutter"
N_DIRECT = 21  # direct solves for the reference response (one sparse LU each)
N_MODEL = 161  # frequencies at which the model is drawn
VG_RANGE = (0.02, 3.0)  # omega_bar range of the V-g sweep
VG_POINTS = 240
PREFETCH_STATES = 160  # largest Arnoldi-Ritz model built ahead in the background (the states slider's maximum)
VIEW_RADIUS = 1.6  # chords about mid-chord shown by the Mach field and the O-grid (the near field)
MODE_RADIUS = 1.1  # chords about mid-chord shown by the eigenmode surface
MODE_OFFSET = np.array([3.0, 0.0, 0.0])  # where the eigenmode surface sits in the scene (right of the Mach field)
#: What the page accepts (inclusive): the Mach numbers the steady solver converges for on the default airfoil
#: (NACA 64A010, alpha 1 deg: 0.88 converges on 129x51 in 9 s, 0.9 does not), and the settings of the models.
RANGES = {"mach": (0.05, 0.88), "alpha": (-5.0, 5.0), "shift_re": (-1.0, 2.0), "shift_im": (-0.5, 3.0),
          "states": (MIN_STATES, PREFETCH_STATES), "modes": (1, 200), "corrections": (0, 6)}
SHIFT_MODES = ("auto", "fixed")  # auto: tuned to the flutter frequency as by eigenfoil flutter (core.flutter_case)


class Superseded(Exception):
    """Raised from a progress callback when newer input made the computation pointless."""


@dataclass(frozen=True)
class CaseSpec:
    """What defines a case: computing one costs seconds (steady solve, linearisation, direct reference)."""

    airfoil: str = "naca64a010"
    mach: float = 0.75
    alpha: float = 1.0
    grid: tuple[int, int] = (129, 51)
    radius: float = 10.0
    structure: str = "isogai-a"
    axis: float | None = None  # pitch axis and moment reference of the aerodynamic model; None: the elastic axis
    far_field: str = FAR_FIELDS[0]  # of the linearised flow: the default of eigenfoil flutter (core.conventions)
    shock_model: str = SHOCK_MODELS[0]  # of the steady flow and its linearisation (core.entropy)

    def __post_init__(self):
        object.__setattr__(self, "far_field", far_field_name(self.far_field))
        check_shock_model(self.shock_model)

    @property
    def pitch_axis(self) -> float:
        """Pitch axis and moment reference (chords): ``axis``, or the structure's elastic axis if None."""
        return section_for(self.structure).elastic_axis if self.axis is None else float(self.axis)

    def describe(self) -> str:
        """One line: airfoil, Mach number, angle of attack (degrees), grid size, far field and shock model."""
        return (f"{self.airfoil} M = {self.mach:g}, alpha = {self.alpha:g} deg, {self.grid[0]}x{self.grid[1]}, "
                f"far field {self.far_field}, {self.shock_model} shocks")


@dataclass(frozen=True)
class RomSpec:
    """What defines a reduced-order model of a case: cheap to change (an LU per new shift, then milliseconds)."""

    method: str = "arnoldi"
    shift: complex = DEFAULT_SHIFT  # the fixed shift (the sliders); the tuning of ``auto`` starts from DEFAULT_SHIFT
    states: int = DEFAULT_STATES  # Arnoldi-Ritz, at least core.conventions.MIN_STATES (the default of the CLI)
    modes: int = 40  # eigenmode model: the modes nearest the shift
    corrections: int = 3  # eigenmode model: static corrections Nc
    auto: bool = True  # Arnoldi-Ritz: shift tuned to the flutter frequency (core.flutter_case.flutter_rom), as the CLI

    @property
    def tuned(self) -> bool:
        """Whether this model's shift is tuned to the flutter frequency (Arnoldi-Ritz with ``auto``)."""
        return self.method == "arnoldi" and self.auto

    def __post_init__(self):
        object.__setattr__(self, "method", rom_method(self.method))  # one spelling (aliases: eigenmode)
        for name in ("states", "modes", "corrections"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or v < (0 if name == "corrections" else 1):
                raise ValueError(f"{name} must be a {'non-negative' if name == 'corrections' else 'positive'} "
                                 f"integer, got {v!r}")
        check_states(self.states)  # the one minimum of an Arnoldi-Ritz model, with its message
        if not (math.isfinite(self.shift.real) and math.isfinite(self.shift.imag)):
            raise ValueError(f"the shift must be a finite complex number, got {self.shift!r}")


def section_for(name: str):
    """The typical-section preset of this name (ValueError naming the presets otherwise)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown structure {name!r}: choose one of {', '.join(sorted(PRESETS))}") from None


class Analysis:
    """The expensive part of a case and the caches that make model changes cheap. Thread-safe for reading.

    ``previous``: the Analysis on screen; when it has the same airfoil, grid and radius its grid is reused and Newton's
    method starts from its flow (a warm start: a step of 0.01 in Mach number takes 2-3 Newton steps instead of the
    cold start's continuation), falling back to a cold start if that does not converge. ``progress(stage,
    fraction)`` may raise :class:`Superseded` to abandon the case. A ``previous`` case of the same airfoil, grid,
    structure and far field within NEIGHBOUR_MACH in Mach number also hands on its tuned shifts: the tuning of
    :meth:`tuned` starts from them (core.flutter_case.flutter_rom(first=...), as a boundary point starts from its
    neighbour's), normally one pass instead of two or three.

    ``defer_direct``: leave the direct reference response (N_DIRECT sparse LUs, the largest part of a case) to
    :meth:`direct_response`, so that the explorer shows the new case's model first (``y_direct`` is None until
    then and the models' errors against it are NaN)."""

    def __init__(self, spec: CaseSpec, progress: Callable[[str, float], None] | None = None,
                 previous: "Analysis | None" = None, defer_direct: bool = False):
        t0 = time.perf_counter()
        report = progress or (lambda stage, fraction: None)
        self.spec = spec
        self.section = section_for(spec.structure)
        self.timings: dict[str, float] = {}
        with blas_threads(1):
            report("steady flow", 0.0)
            same_grid = previous is not None and (previous.spec.airfoil, previous.spec.grid, previous.spec.radius) \
                == (spec.airfoil, spec.grid, spec.radius)
            if same_grid:
                grid = previous.grid
            else:
                foil = load_airfoil(spec.airfoil)
                grid = make_ogrid(foil, spec.grid[0], spec.grid[1], spec.radius)
            m0 = min(0.6, spec.mach)

            def newton(step):
                frac = 0.5 if spec.mach <= 0.6 else (step.mach - m0) / max(spec.mach - m0, 1e-9)
                report(f"steady flow: Newton step {step.iteration}, M = {step.mach:.3f}", 0.4 * min(frac, 1.0))

            if same_grid:
                self.steady, self.warm_start = solve_steady_from(grid, spec.mach, spec.alpha, previous.steady.U,
                                                                 callback=newton, disc=previous.steady.disc,
                                                                 shock_model=spec.shock_model)
            else:
                self.steady = solve_steady(grid, spec.mach, spec.alpha, callback=newton, shock_model=spec.shock_model)
                self.warm_start = False
            self.timings["steady"] = self.steady.seconds
            report("linearising", 0.4)
            self.axis = spec.pitch_axis
            self.ops = linearise(self.steady, self.axis, far_field=self.spec.far_field)
            self.timings["linearise"] = self.ops.seconds
            ops = self.ops
            self.pencil = ops.pencil
            self.omega_direct = np.linspace(0.0, OMEGA_MAX, N_DIRECT)
            self.omega_model = np.linspace(0.0, OMEGA_MAX, N_MODEL)
        self.y_direct: np.ndarray | None = None  # (F, outputs [c_l, c_m], inputs [plunge, pitch])
        self._direct_lock = threading.Lock()
        if not defer_direct:
            self.direct_response(lambda k, n: report(f"direct response {k}/{n}", 0.5 + 0.45 * k / n))
        self._first: dict[int, complex] = {}  # states -> the tuned shift of the previous case (first model here)
        if previous is not None and (previous.spec.airfoil, previous.spec.grid, previous.spec.radius,
                                     previous.spec.structure, previous.spec.far_field, previous.spec.shock_model,
                                     previous.axis) == \
                (spec.airfoil, spec.grid, spec.radius, spec.structure, spec.far_field, spec.shock_model, self.axis) \
                and abs(previous.spec.mach - spec.mach) <= NEIGHBOUR_MACH:
            with previous._lock:
                self._first = {k: v[3][-1] for k, v in previous._tuned.items() if v[2].flutter is not None}
        self._factors: dict[complex, Any] = {}
        self._spectra: dict[complex, Any] = {}
        self._arnoldi: dict[complex, Any] = {}  # shift -> the largest Arnoldi-Ritz model built there
        self._tuned: dict[int, Any] = {}  # states -> (rom, aeroelastic model, locus, shifts) of flutter_rom
        self._lock = threading.Lock()
        self.timings["total"] = time.perf_counter() - t0
        report("ready", 1.0)

    def direct_response(self, progress: Callable[[int, int], None] | None = None) -> np.ndarray:
        """The direct frequency response at ``omega_direct`` (core.unsteady.frequency_response: one sparse LU per
        frequency), computed once: (F, outputs [c_l, c_m], inputs [plunge, pitch]). ``progress(k, n)`` may raise
        :class:`Superseded`."""
        with self._direct_lock:
            if self.y_direct is None:
                t1 = time.perf_counter()
                with blas_threads(1):
                    fr = frequency_response(self.ops, self.omega_direct, progress=progress)
                self.timings["direct"] = time.perf_counter() - t1
                self.y_direct = np.stack([np.stack([fr[m].cl, fr[m].cm], axis=1) for m in MOTIONS], axis=2)
            return self.y_direct

    def neighbour_shift(self, states: int) -> complex | None:
        """The tuned shift the previous case handed on (class docstring), None if there is none."""
        return self._first.get(int(states), next(iter(self._first.values()), None))

    def tuned(self, states: int, progress: Callable[[str, float], None] | None = None, first: complex | None = None):
        """(rom, aeroelastic model, root locus, shifts) of the Arnoldi-Ritz model whose shift is tuned to the flutter
        frequency: core.flutter_case.flutter_rom, the very search of ``eigenfoil flutter`` (first model about
        DEFAULT_SHIFT, or about ``first``, then 0.1 + j omega_f; the root locus on core.flutter_case.default_u_bar),
        cached per number of states. ``progress`` as core.flutter_case's (stages 'rom', 'locus'); it may raise
        :class:`Superseded`. ``first`` (default :meth:`neighbour_shift`): see :meth:`first_from_vg`."""
        k = int(states)
        with self._lock:
            hit = self._tuned.get(k)
        if hit is not None:
            return hit
        first = first if first is not None else self.neighbour_shift(k)
        with blas_threads(1):
            rom, model, loc, shifts, _ = flutter_rom(self.ops, self.section, k, "auto", default_u_bar(self.section),
                                                     progress=progress, first=first)
        with self._lock:
            self._tuned[k] = (rom, model, loc, shifts)
            big = self._arnoldi.get(rom.shift)
            if big is None or rom.n_states > big.n_states:
                self._arnoldi[rom.shift] = rom
        return rom, model, loc, shifts

    @staticmethod
    def first_from_vg(view: "ModelView") -> complex | None:
        """A first shift for the tuning from a model's V-g flutter frequency (AUTO_SHIFT_REAL + j omega_f): the
        explorer builds a model about the previous case's tuned shift first (shown while the tuning runs); its V-g
        frequency, close to its root locus's, makes the tuning stop after one pass."""
        w = float(view.vg.omega_bar)
        return complex(AUTO_SHIFT_REAL, w) if math.isfinite(w) and w > 0 else None

    def cached_tuned(self, states: int):
        """The tuned model of :meth:`tuned` if it is cached, else None."""
        with self._lock:
            return self._tuned.get(int(states))

    # -- caches -------------------------------------------------------------------------------------------------
    def cached_factor(self, shift: complex):
        """The sparse LU of Q(shift) if it is cached, else None."""
        with self._lock:
            return self._factors.get(complex(shift))

    def factor(self, shift: complex):
        """The sparse LU of Q(shift), cached (the last few shifts)."""
        shift = complex(shift)
        with self._lock:
            f = self._factors.get(shift)
        if f is None:
            with blas_threads(1):
                f = self.pencil.factor(shift)
            with self._lock:
                self._factors[shift] = f
                while len(self._factors) > 6:
                    self._factors.pop(next(iter(self._factors)))
        return f

    def cached_spectrum(self, shift: complex, modes: int):
        """The spectrum at this shift if one with at least ``modes`` eigenvalues is cached, else None."""
        with self._lock:
            sp = self._spectra.get(complex(shift))
        return sp if sp is not None and sp.extra.get("requested_count", len(sp)) >= modes else None

    def spectrum(self, shift: complex, modes: int, progress: Callable[[str, float], None] | None = None):
        """The ``modes`` eigenvalues nearest the shift with right and left vectors (cached per shift; seconds to
        minutes). ``progress(stage, fraction)``: the LU, then the Krylov rounds (operator applications, eigenvalues
        converged of ``modes``); it may raise :class:`Superseded`."""
        sp = self.cached_spectrum(shift, modes)
        if sp is not None:
            return sp
        report = progress or (lambda stage, fraction: None)

        def krylov(p):
            done = min(p.converged / max(int(modes), 1), 1.0)
            report(f"eigenmodes, round {p.round}: {p.converged} of {int(modes)} converged, {p.matvecs} operator "
                   "applications" if p.stage != "iterate" else
                   f"eigenmodes, round {p.round}: {p.matvecs} operator applications", done)

        with blas_threads(1):
            if self.cached_factor(shift) is None:
                report("eigenmodes: the sparse LU of Q(shift)", 0.0)
            sp = eigenmodes(self.pencil, region=count(int(modes)), sigma=complex(shift),
                            factor=self.factor(shift), left=True, callback=krylov)
        sp.extra["requested_count"] = int(modes)
        with self._lock:
            self._spectra[complex(shift)] = sp
            while len(self._spectra) > 4:
                self._spectra.pop(next(iter(self._spectra)))
        return sp

    # -- models -------------------------------------------------------------------------------------------------
    def rom(self, rs: RomSpec, spectrum=None, progress=None):
        """The core.reductors FrequencyModel for these settings (eigenmode: pass the spectrum, else it is computed,
        ``progress`` passed on to :meth:`spectrum`)."""
        if rs.method == "arnoldi":
            return self.arnoldi(rs.shift, rs.states)
        with blas_threads(1):
            sp = spectrum if spectrum is not None else self.spectrum(rs.shift, rs.modes, progress)
            keep = np.arange(min(rs.modes, len(sp)))
            return airfoil_rom.eigen(self.ops, spec=sp, modes=keep, corrections=rs.corrections,
                                     factor=self.factor(rs.shift)).model

    def arnoldi(self, shift: complex, k: int):
        """Arnoldi-Ritz model with k states at the shift (core.reductors.arnoldi_rom). A model of k states is the leading
        part of any larger one at the same shift (block Arnoldi builds its basis block after block, the same steps
        whatever k, and H = V^H K V is the exact Galerkin matrix, so H_k, beta_k and C_k are the leading blocks), so
        once a larger model exists at this shift a smaller one costs no solve: :func:`arnoldi_prefix`."""
        shift, k = complex(shift), int(k)
        with self._lock:
            big = self._arnoldi.get(shift)
        if big is not None and (big.n_states >= k or big.info.get("invariant")):
            return arnoldi_prefix(big, k)
        with blas_threads(1):
            model = airfoil_rom.arnoldi(self.ops, k, shift, factor=self.factor(shift)).model
        with self._lock:
            big = self._arnoldi.get(shift)
            if big is None or model.n_states > big.n_states:
                self._arnoldi[shift] = model
                while len(self._arnoldi) > 4:
                    self._arnoldi.pop(next(iter(self._arnoldi)))
        return model

    def has_arnoldi(self, shift: complex, k: int) -> bool:
        """Whether a k-state Arnoldi-Ritz model at this shift costs no solve (a larger one is cached)."""
        with self._lock:
            big = self._arnoldi.get(complex(shift))
        return big is not None and (big.n_states >= k or bool(big.info.get("invariant")))

    def build(self, rs: RomSpec, spectrum=None, progress=None, first: complex | None = None) -> "ModelView":
        """The reduced-order model of these settings and its ModelView (timed). A tuned model (``rs.tuned``) comes
        with its root locus and the shifts of the tuning (:meth:`tuned`, ``progress`` passed on); otherwise the root
        locus is not yet computed (``progress`` passed on to the eigenmodes' :meth:`spectrum`). ``first``: see
        :meth:`tuned`."""
        t0 = time.perf_counter()
        if rs.tuned:
            rom, am, loc, shifts = self.tuned(rs.states, progress, first)
            view = ModelView.make(self, replace(rs, shift=rom.shift), rom, time.perf_counter() - t0, aeroelastic=am)
            view.locus, view.shifts = loc, shifts
            return view
        model = self.rom(rs, spectrum, progress)
        t_rom = time.perf_counter() - t0
        return ModelView.make(self, rs, model, t_rom)

    def ready(self, rs: RomSpec) -> bool:
        """Whether the model of these settings costs no solve (its pieces are cached): :meth:`build` is then
        milliseconds and may run in a callback."""
        if rs.tuned:
            return self.cached_tuned(rs.states) is not None
        if rs.method == "arnoldi":
            return self.has_arnoldi(rs.shift, rs.states)
        return self.cached_spectrum(rs.shift, rs.modes) is not None

    # -- scene data ---------------------------------------------------------------------------------------------
    @property
    def grid(self):
        """The O-grid of the case's steady flow."""
        return self.steady.grid

    def field_rings(self, radius: float = VIEW_RADIUS) -> int:
        """Radial node rings shown by the field meshes (those within ``radius`` chords of mid-chord)."""
        g = self.grid
        r = np.hypot(g.x - 0.5, g.y).max(axis=0)
        return int(max(2, np.searchsorted(r, radius) + 1))


def u_bar_grid(section) -> np.ndarray:
    """Reduced velocities of the explorer's root locus: those of ``eigenfoil flutter``
    (core.flutter_case.default_u_bar, 0.5 to 4 sqrt(mu); the flutter point is bisected to 1e-4)."""
    return default_u_bar(section)


def vg_omegas() -> np.ndarray:
    """The reduced frequencies of the explorer's V-g sweep."""
    return np.geomspace(VG_RANGE[0], VG_RANGE[1], VG_POINTS)


def branch_state(am, locus, u_bar: float, branch: int) -> dict:
    """Branch ``branch`` of the root locus at reduced velocity u_bar: the eigenvalue lam_tau of (27) there
    (AeroelasticModel.eigen, matched to the tracked branch interpolated at u_bar) and its eigenvector [h/c, alpha]."""
    lam = am.eigen(float(u_bar))  # the eigenvalues only: half the cost of eigenvalues and vectors
    ev = np.asarray(locus.eigenvalues)[:, branch]
    u = np.asarray(locus.u_bar)
    pred = np.interp(u_bar, u, ev.real) + 1j * np.interp(u_bar, u, ev.imag)
    k = int(np.argmin(np.abs(lam - pred)))
    return {"branch": int(branch), "u_bar": float(u_bar), "eigenvalue": complex(lam[k]),
            "damping": float(lam[k].real), "frequency_ratio": float(lam[k].imag),
            "mode": _normalise_motion(am.motion(float(u_bar), complex(lam[k]))), "all": lam}


def _normalise_motion(x) -> np.ndarray:
    """[h/c, alpha] scaled so that alpha = 1 (or h/c = 1 for a motion that is mostly plunge)."""
    x = np.asarray(x, complex)
    ref = x[1] if abs(x[1]) >= 1e-3 * abs(x[0]) else x[0]
    return x / ref if abs(ref) > 0 else x


@dataclass
class ModelView:
    """A reduced-order model and everything the panel shows about it. Made in the callback (milliseconds) except the
    root locus, which the background worker adds (:meth:`Explorer._compute_locus`)."""

    spec: RomSpec
    model: Any  # core.reductors.FrequencyModel
    rom_seconds: float
    y_model: np.ndarray  # (N_MODEL, 2, 2)
    y_model_at_direct: np.ndarray  # (N_DIRECT, 2, 2)
    error: np.ndarray  # (N_DIRECT,) max over outputs and inputs of |y_model - y_direct| / max |y_direct|
    max_error: float
    poles: np.ndarray  # eigenvalues of the model (Ritz values or the kept eigenmodes), sorted by |lam - s|
    mode_fields: np.ndarray  # (ni, nj, n_modes) complex mode shapes on the grid, same order as poles (first few)
    region_radius: float  # radius of the region drawn about the shift
    region_label: str
    vg: Any  # core.typical_section.VgResult: V-g (31) with the model's aerodynamics (core.aeroelastic.vg_from_rom)
    aeroelastic: Any = None  # core.aeroelastic.AeroelasticModel, None if the coupling failed (see coupling_error)
    coupling_error: str | None = None
    locus: Any = None  # core.aeroelastic.RootLocus once computed
    locus_seconds: float = math.nan
    shifts: tuple = ()  # the shifts of the tuning (tuned models: the last is model.shift)
    provisional: bool = False  # shown while the tuning runs: the model about the previous case's tuned shift
    seconds: float = 0.0
    n_states: int = 0

    MAX_MODE_SHAPES = 24

    @classmethod
    def make(cls, an: Analysis, rs: RomSpec, model, rom_seconds: float, aeroelastic=None) -> "ModelView":
        """Responses, errors against the direct solves, poles, mode shapes, V-g and coupled model of ``model``
        (``aeroelastic``: the coupled model if already made)."""
        t0 = time.perf_counter()
        y = model.outputs(an.omega_model)
        yd_m = model.outputs(an.omega_direct)
        err = cls.errors(an, yd_m)
        s = model.shift
        sysm = an.ops.system
        if rs.method == "arnoldi":
            nu, W = model.spectral_decomposition()
            ok = np.abs(nu) > 1e-14 * max(1.0, np.abs(nu).max())
            lam = s + 1.0 / nu[ok]
            order = np.argsort(np.abs(lam - s))
            k = min(cls.MAX_MODE_SHAPES, order.size)
            poles = lam[order]
            vecs = np.asarray(model.basis) @ W[:, ok][:, order[:k]]  # Ritz vectors (phi part)
            R = float(max(abs(1j * w - s) for w in (0.0, OMEGA_MAX)))
            label = "frequency range 0..2 seen from the shift"
        else:
            nm = int(model.info["n_modes"])
            poles = np.asarray(model.info["eigenvalues"])
            k = min(cls.MAX_MODE_SHAPES, nm)
            vecs = np.asarray(model.basis)[:, :k]
            R = float(np.abs(poles - s).max()) if poles.size else 0.0
            label = f"the {nm} modes nearest the shift"
        fields = np.stack([sysm.grid_field(vecs[:, i]) for i in range(k)], axis=-1) if k else \
            np.zeros(an.grid.shape + (0,), complex)
        vg = ae.vg_from_rom(model, an.section, vg_omegas(), an.axis)
        am, err_msg = aeroelastic, None
        try:
            am = am if am is not None else ae.aeroelastic_model(model, an.section, an.axis)
        except Exception as exc:  # e.g. a structure with hysteretic damping: V-g only
            err_msg = f"{type(exc).__name__}: {exc}"
        view = cls(rs, model, rom_seconds, y, yd_m, err, float(err.max()), poles, fields, R, label, vg, am, err_msg,
                   n_states=model.n_states)
        view.seconds = rom_seconds + time.perf_counter() - t0
        return view

    @staticmethod
    def errors(an: Analysis, y_at_direct: np.ndarray) -> np.ndarray:
        """(N_DIRECT,) max over outputs and inputs of |y_model - y_direct| / max |y_direct| (NaN while the direct
        response is not computed)."""
        if an.y_direct is None:
            return np.full(len(an.omega_direct), np.nan)
        scale = np.abs(an.y_direct).max(axis=0, keepdims=True)  # per output and input
        return (np.abs(y_at_direct - an.y_direct) / np.where(scale > 0, scale, 1.0)).max(axis=(1, 2))

    def compare_direct(self, an: Analysis) -> None:
        """Fill in the errors against the direct response once it is computed (Analysis.direct_response)."""
        self.error = self.errors(an, self.y_model_at_direct)
        self.max_error = float(self.error.max())

    def flutter(self) -> dict:
        """Flutter readouts: the root locus of (27) (None until computed) and the V-g cross-check (31)."""
        nan = math.nan
        out = {"locus_ready": self.locus is not None, "reduced_velocity": nan, "speed_index": nan,
               "frequency_ratio": nan, "omega_bar": nan, "branch": None, "message": "root locus: computing"}
        if self.aeroelastic is None:
            out["message"] = f"no root locus ({self.coupling_error})"
        elif self.locus is not None:
            fp = self.locus.flutter
            out["message"] = self.locus.message
            if fp is not None:
                out.update(reduced_velocity=float(fp.reduced_velocity), speed_index=float(fp.speed_index),
                           frequency_ratio=float(fp.frequency_ratio), omega_bar=float(fp.omega_bar),
                           branch=int(fp.branch))
        v = self.vg
        out.update(vg_reduced_velocity=float(v.reduced_velocity), vg_speed_index=float(v.speed_index),
                   vg_frequency_ratio=float(v.frequency_ratio), vg_omega_bar=float(v.omega_bar))
        return out

