"""The browser explorer (``eigenfoil explore``): a viser app over one case of the linearised unsteady flow.

Layers (each usable without the one above it):

* :class:`Analysis` -- one case, computed once (steady flow, linearised operators, the direct frequency response
  on a coarse frequency grid for reference), plus caches of the sparse LU at a shift and of eigenmode spectra.
  :meth:`Analysis.build` turns a :class:`RomSpec` (method, shift, states / modes, corrections) into a
  :class:`ModelView`: the reduced-order model of core.rom, its response on a fine grid, its error against the direct
  solution, its poles and mode shapes, and the flutter analysis of the typical section with those aerodynamics.
* :class:`Explorer` -- the viser server: scene (trimesh meshes), panel (sliders, plots, readouts), callbacks.

Flutter (core/aeroelastic.py). The aerodynamic model is linearised about the section's elastic axis (as
core.case.run_case does), coupled to the typical section (27) (aeroelastic_model), and its root locus
(root_locus on LOCUS_POINTS reduced velocities, flutter bisected to 1e-4) gives the flutter readouts; V-g (31) with
the same model's aerodynamics (vg_from_rom) is shown as the cross-check. At the current reduced velocity the
eigenvalues of (27) are solved directly (AeroelasticModel.eigen) and matched to the selected tracked branch; its
eigenvector [h/c, alpha] moves the airfoil (plunge and pitch about the elastic axis).

Units and conventions: ../shared/spec/equations.md. omega_bar = omega c / V; eigenvalues lam in the same units
(e^{lam t}, t in c/V); c_l up, c_m nose-up about the pitch axis (quarter chord), transferred to the elastic axis for
flutter; u_bar = V / (b omega_alpha).

Concurrency. viser runs callbacks on a thread pool (two at once during a drag). Model rebuilds run in the callback
that asked for them, serialised by a lock, and the latest request wins (a request that finds a newer one queued
returns at once: the newer one does the work). Case recomputation (Mach number, angle, airfoil) and eigenmode
spectra at a new shift (seconds) run on one background worker with a latest-wins slot per kind, so the page stays
responsive; the GUI and the scene are shared by every open tab. Values from a client that are not numbers, or lie
outside a slider's range, are refused before viser applies them (:meth:`Explorer._guard_updates`).
"""
from __future__ import annotations

import asyncio
import json
import logging
import math
import struct
import threading
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Callable

import numpy as np

from explorer.cli import atomic_write

log = logging.getLogger("eigenfoil.explorer")

MOTIONS = ("plunge", "pitch")
OUTPUTS = ("c_l", "c_m")
METHODS = {"arnoldi": "Arnoldi-Ritz", "eigenmode": "Eigenmodes + static corrections"}
OMEGA_MAX = 2.0  # frequency range of the response plots (the paper's ROMs are built for 0 <= omega_bar <= 2)
N_DIRECT = 21  # direct solves for the reference response (one sparse LU each)
N_MODEL = 161  # frequencies at which the model is drawn
VG_RANGE = (0.02, 3.0)  # omega_bar range of the V-g sweep
VG_POINTS = 240
PREFETCH_STATES = 160  # largest Arnoldi-Ritz model built ahead in the background (the states slider's maximum)
LOCUS_POINTS = 60  # reduced velocities of the explorer's root locus (run_case uses 200; the flutter point is bisected)
VIEW_RADIUS = 2.2  # chords about mid-chord shown by the field meshes
MODE_OFFSET = np.array([0.0, -5.0, 0.0])  # where the eigenmode surface sits in the scene (beside the Mach field)
REPO = Path(__file__).resolve().parents[1]


# ----------------------------------------------------------------------------------------------------------------------
# Specifications
# ----------------------------------------------------------------------------------------------------------------------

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

    @property
    def pitch_axis(self) -> float:
        return section_for(self.structure).elastic_axis if self.axis is None else float(self.axis)

    def describe(self) -> str:
        return f"{self.airfoil} M = {self.mach:g}, alpha = {self.alpha:g} deg, {self.grid[0]}x{self.grid[1]}"


@dataclass(frozen=True)
class RomSpec:
    """What defines a reduced-order model of a case: cheap to change (an LU per new shift, then milliseconds)."""

    method: str = "arnoldi"
    shift: complex = 0.5 + 0.5j
    states: int = 40  # Arnoldi-Ritz
    modes: int = 40  # eigenmode model: the modes nearest the shift
    corrections: int = 3  # eigenmode model: static corrections Nc

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(f"unknown method {self.method!r}: choose one of {sorted(METHODS)}")
        for name in ("states", "modes", "corrections"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or v < (0 if name == "corrections" else 1):
                raise ValueError(f"{name} must be a {'non-negative' if name == 'corrections' else 'positive'} "
                                 f"integer, got {v!r}")
        if not (math.isfinite(self.shift.real) and math.isfinite(self.shift.imag)):
            raise ValueError(f"the shift must be a finite complex number, got {self.shift!r}")


def section_for(name: str):
    from core.typical_section import PRESETS

    try:
        return PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown structure {name!r}: choose one of {', '.join(sorted(PRESETS))}") from None


# ----------------------------------------------------------------------------------------------------------------------
# One case
# ----------------------------------------------------------------------------------------------------------------------

def _load_airfoil(spec: str):
    """As the command line reads --airfoil (a NACA code, a bundled name, or a coordinate file)."""
    from explorer.cli import _airfoil

    return _airfoil(spec)


class Analysis:
    """The expensive part of a case and the caches that make model changes cheap. Thread-safe for reading."""

    def __init__(self, spec: CaseSpec, progress: Callable[[str, float], None] | None = None):
        from core.eigenmodes import QuadraticPencil, blas_threads
        from core.grid import make_ogrid
        from core.steady import solve_steady
        from core.unsteady import frequency_response, linearise

        t0 = time.perf_counter()
        report = progress or (lambda stage, fraction: None)
        self.spec = spec
        self.section = section_for(spec.structure)
        self.timings: dict[str, float] = {}
        with blas_threads(1):
            report("steady flow", 0.0)
            foil = _load_airfoil(spec.airfoil)
            grid = make_ogrid(foil, spec.grid[0], spec.grid[1], spec.radius)
            m0 = min(0.6, spec.mach)

            def newton(step):
                frac = 0.5 if spec.mach <= 0.6 else (step.mach - m0) / max(spec.mach - m0, 1e-9)
                report(f"steady flow: Newton step {step.iteration}, M = {step.mach:.3f}", 0.4 * min(frac, 1.0))

            self.steady = solve_steady(grid, spec.mach, spec.alpha, callback=newton)
            self.timings["steady"] = self.steady.seconds
            report("linearising", 0.4)
            self.axis = spec.pitch_axis
            self.ops = linearise(self.steady, self.axis)
            self.timings["linearise"] = self.ops.seconds
            ops = self.ops
            self.pencil = QuadraticPencil(ops.A0, ops.A1, ops.A2)
            # right-hand sides (3, n, 2) and feedthrough (3, 2, 2) with the motions as inputs (plunge, pitch)
            self.b = np.stack([np.stack([ops.b[m][j] for m in MOTIONS], axis=1) for j in range(3)])
            self.d = np.zeros((3, 2, 2), complex)
            for k, m in enumerate(MOTIONS):
                self.d[0, :, k] = ops.d[m][0]
                self.d[1, :, k] = ops.d[m][1]
            self.omega_direct = np.linspace(0.0, OMEGA_MAX, N_DIRECT)
            self.omega_model = np.linspace(0.0, OMEGA_MAX, N_MODEL)
            t1 = time.perf_counter()
            fr = frequency_response(ops, self.omega_direct,
                                    progress=lambda k, n: report(f"direct response {k}/{n}", 0.5 + 0.45 * k / n))
            self.timings["direct"] = time.perf_counter() - t1
            # (F, outputs [c_l, c_m], inputs [plunge, pitch])
            self.y_direct = np.stack([np.stack([fr[m].cl, fr[m].cm], axis=1) for m in MOTIONS], axis=2)
        self._factors: dict[complex, Any] = {}
        self._spectra: dict[complex, Any] = {}
        self._arnoldi: dict[complex, Any] = {}  # shift -> the largest Arnoldi-Ritz model built there
        self._lock = threading.Lock()
        self.timings["total"] = time.perf_counter() - t0
        report("ready", 1.0)

    # -- caches -------------------------------------------------------------------------------------------------
    def factor(self, shift: complex):
        """The sparse LU of Q(shift), cached (the last few shifts)."""
        shift = complex(shift)
        with self._lock:
            f = self._factors.get(shift)
        if f is None:
            from core.eigenmodes import blas_threads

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

    def spectrum(self, shift: complex, modes: int):
        """The ``modes`` eigenvalues nearest the shift with right and left vectors (cached per shift; seconds)."""
        from core.eigenmodes import blas_threads, count, eigenmodes

        sp = self.cached_spectrum(shift, modes)
        if sp is not None:
            return sp
        with blas_threads(1):
            sp = eigenmodes(self.pencil, region=count(int(modes)), sigma=complex(shift),
                            factor=self.factor(shift), left=True)
        sp.extra["requested_count"] = int(modes)
        with self._lock:
            self._spectra[complex(shift)] = sp
            while len(self._spectra) > 4:
                self._spectra.pop(next(iter(self._spectra)))
        return sp

    # -- models -------------------------------------------------------------------------------------------------
    def rom(self, rs: RomSpec, spectrum=None):
        """The core.rom FrequencyModel for these settings (eigenmode: pass the spectrum, else it is computed)."""
        from core.eigenmodes import blas_threads
        from core.rom import eigenmode_rom

        ops = self.ops
        if rs.method == "arnoldi":
            return self.arnoldi(rs.shift, rs.states)
        with blas_threads(1):
            sp = spectrum if spectrum is not None else self.spectrum(rs.shift, rs.modes)
            keep = np.arange(min(rs.modes, len(sp)))
            return eigenmode_rom(self.pencil, self.b, spectrum=sp, modes=keep, n_corrections=rs.corrections,
                                 T=ops.T0, T1=ops.T1, d=self.d, factor=self.factor(rs.shift),
                                 input_names=MOTIONS, output_names=OUTPUTS)

    def arnoldi(self, shift: complex, k: int):
        """Arnoldi-Ritz model with k states at the shift (core.rom.arnoldi_rom). A model of k states is the leading
        part of any larger one at the same shift (block Arnoldi builds its basis block after block, the same steps
        whatever k, and H = V^H K V is the exact Galerkin matrix, so H_k, beta_k and C_k are the leading blocks), so
        once a larger model exists at this shift a smaller one costs no solve: :func:`arnoldi_prefix`."""
        from core.eigenmodes import blas_threads
        from core.rom import arnoldi_rom

        shift, k = complex(shift), int(k)
        with self._lock:
            big = self._arnoldi.get(shift)
        if big is not None and (big.n_states >= k or big.info.get("invariant")):
            return arnoldi_prefix(big, k)
        with blas_threads(1):
            model = arnoldi_rom(self.pencil, self.b, k, shift=shift, T=self.ops.T0, T1=self.ops.T1, d=self.d,
                                factor=self.factor(shift), input_names=MOTIONS, output_names=OUTPUTS)
        with self._lock:
            big = self._arnoldi.get(shift)
            if big is None or model.n_states > big.n_states:
                self._arnoldi[shift] = model
                while len(self._arnoldi) > 4:
                    self._arnoldi.pop(next(iter(self._arnoldi)))
        return model

    def has_arnoldi(self, shift: complex, k: int) -> bool:
        with self._lock:
            big = self._arnoldi.get(complex(shift))
        return big is not None and (big.n_states >= k or bool(big.info.get("invariant")))

    def build(self, rs: RomSpec, spectrum=None) -> "ModelView":
        t0 = time.perf_counter()
        model = self.rom(rs, spectrum)
        t_rom = time.perf_counter() - t0
        return ModelView.make(self, rs, model, t_rom)

    # -- scene data ---------------------------------------------------------------------------------------------
    @property
    def grid(self):
        return self.steady.grid

    def field_rings(self) -> int:
        """Radial node rings shown by the field meshes (those within VIEW_RADIUS chords of mid-chord)."""
        g = self.grid
        r = np.hypot(g.x - 0.5, g.y).max(axis=0)
        return int(max(2, np.searchsorted(r, VIEW_RADIUS) + 1))


def arnoldi_prefix(model, k: int):
    """The k-state Arnoldi-Ritz model contained in a larger one at the same shift (see Analysis.arnoldi)."""
    from core.rom import FrequencyModel

    if k >= model.n_states:
        return model
    t0 = time.perf_counter()
    info = {"k_requested": int(k), "invariant": False, "prefix_of": model.n_states,
            "lu_seconds": 0.0, "build_seconds": 0.0, "seconds": 0.0}
    m = FrequencyModel(np.eye(k), model.E[:k, :k], model.B[:, :k], model.C[:, :k], model.D, model.shift,
                       model.basis[:, :k], (k,), "arnoldi", model.input_names, model.output_names, ("arnoldi",), info,
                       model.evaluator)
    ritz = m.poles()
    ritz = ritz[np.abs(ritz - m.shift) < 1e14 * (1 + abs(m.shift))]
    info["ritz"] = ritz[np.argsort(np.abs(ritz - m.shift))]
    info["seconds"] = info["build_seconds"] = time.perf_counter() - t0
    return m


def u_bar_grid(section) -> np.ndarray:
    """Reduced velocities of the explorer's root locus: LOCUS_POINTS from 0.5 to 4 sqrt(mu) (core.aeroelastic's
    default search range; the flutter point is bisected to 1e-4 whatever the sampling)."""
    from core.aeroelastic import default_u_hi

    return np.linspace(0.5, default_u_hi(section), LOCUS_POINTS)


def vg_omegas() -> np.ndarray:
    return np.geomspace(VG_RANGE[0], VG_RANGE[1], VG_POINTS)


def branch_state(am, locus, u_bar: float, branch: int) -> dict:
    """Branch ``branch`` of the root locus at reduced velocity u_bar: the eigenvalue lam_tau of (27) there
    (AeroelasticModel.eigen, matched to the tracked branch interpolated at u_bar) and its eigenvector [h/c, alpha]."""
    lam, X = am.eigen(float(u_bar), vectors=True)
    ev = np.asarray(locus.eigenvalues)[:, branch]
    u = np.asarray(locus.u_bar)
    pred = np.interp(u_bar, u, ev.real) + 1j * np.interp(u_bar, u, ev.imag)
    k = int(np.argmin(np.abs(lam - pred)))
    return {"branch": int(branch), "u_bar": float(u_bar), "eigenvalue": complex(lam[k]),
            "damping": float(lam[k].real), "frequency_ratio": float(lam[k].imag),
            "mode": _normalise_motion(X[:, k]), "all": lam}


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
    model: Any  # core.rom.FrequencyModel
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
    seconds: float = 0.0
    n_states: int = 0

    MAX_MODE_SHAPES = 24

    @classmethod
    def make(cls, an: Analysis, rs: RomSpec, model, rom_seconds: float) -> "ModelView":
        from core import aeroelastic as ae

        t0 = time.perf_counter()
        y = model.outputs(an.omega_model)
        yd_m = model.outputs(an.omega_direct)
        scale = np.abs(an.y_direct).max(axis=0, keepdims=True)  # per output and input
        err = (np.abs(yd_m - an.y_direct) / np.where(scale > 0, scale, 1.0)).max(axis=(1, 2))
        s = model.shift
        sysm = an.ops.system
        if rs.method == "arnoldi":
            part = model._parts[0]  # the evaluator's eigendecomposition of H when it made one (no second eig)
            if getattr(part, "W", None) is not None and getattr(part, "nu", None) is not None:
                nu, W = np.asarray(part.nu), np.asarray(part.W)
            else:
                nu, W = np.linalg.eig(np.asarray(model.E))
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
        am, err_msg = None, None
        try:
            am = ae.aeroelastic_model(model, an.section, an.axis)
        except Exception as exc:  # e.g. a structure with hysteretic damping: V-g only
            err_msg = f"{type(exc).__name__}: {exc}"
        view = cls(rs, model, rom_seconds, y, yd_m, err, float(err.max()), poles, fields, R, label, vg, am, err_msg,
                   n_states=model.n_states)
        view.seconds = rom_seconds + time.perf_counter() - t0
        return view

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


# ----------------------------------------------------------------------------------------------------------------------
# Meshes (trimesh) and colours
# ----------------------------------------------------------------------------------------------------------------------

_VIRIDIS = np.array([(68, 1, 84), (72, 40, 120), (62, 74, 137), (49, 104, 142), (38, 130, 142), (31, 158, 137),
                     (53, 183, 121), (109, 205, 89), (180, 222, 44), (253, 231, 37)], float) / 255
_DIVERGING = np.array([(33, 102, 172), (103, 169, 207), (209, 229, 240), (247, 247, 247), (253, 219, 199),
                       (239, 138, 98), (178, 24, 43)], float) / 255


def colormap(t, table=_VIRIDIS) -> np.ndarray:
    """sRGB colours in [0, 1] (..., 3) for t in [0, 1]."""
    t = np.clip(np.nan_to_num(np.asarray(t, float)), 0.0, 1.0)
    x = np.linspace(0.0, 1.0, len(table))
    return np.stack([np.interp(t, x, table[:, c]) for c in range(3)], axis=-1)


def _srgb_to_linear(c):
    c = np.asarray(c, float)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def grid_mesh(x, y, z, colours):
    """A trimesh of the (ni, nj) grid patch: quads split into triangles, vertex colours (sRGB in [0, 1]);
    process=False so the seam vertices of the O-grid keep their own colours."""
    import trimesh

    ni, nj = x.shape
    v = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    idx = np.arange(ni * nj).reshape(ni, nj)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    rgba = np.concatenate([colours.reshape(-1, 3), np.ones((ni * nj, 1))], axis=1)
    return trimesh.Trimesh(vertices=v, faces=faces, vertex_colors=(rgba * 255).round().astype(np.uint8),
                           process=False)


def airfoil_mesh(grid, z=0.0):
    """The airfoil as a flat filled outline: quads between upper node i and lower node ni-1-i of the wall ring."""
    import trimesh

    x, y = grid.x[:, 0], grid.y[:, 0]
    ni = x.shape[0]
    mid = (ni - 1) // 2
    up = np.arange(0, mid + 1)
    lo = ni - 1 - up
    v = np.concatenate([np.stack([x[up], y[up], np.full(up.size, z)], 1),
                        np.stack([x[lo], y[lo], np.full(up.size, z)], 1)])
    m = up.size
    i = np.arange(m - 1)
    faces = np.concatenate([np.stack([i, i + 1, m + i + 1], 1), np.stack([i, m + i + 1, m + i], 1)])
    col = np.tile(np.array([40, 40, 40, 255], np.uint8), (2 * m, 1))
    return trimesh.Trimesh(vertices=v, faces=faces, vertex_colors=col, process=False)


def unlit_glb(mesh) -> bytes:
    """GLB of a trimesh with an unlit, double-sided material (three.js would light a material-less GLB as metal).

    Vertex colours are sRGB; glTF vertex colours are linear, so they are linearised here."""
    import trimesh

    m = mesh.copy()
    vc = np.asarray(m.visual.vertex_colors, float) / 255
    vc[:, :3] = _srgb_to_linear(vc[:, :3])
    m.visual = trimesh.visual.ColorVisuals(m, vertex_colors=(vc * 255).round().astype(np.uint8))
    glb = m.export(file_type="glb")
    return _patch_glb_unlit(glb)


def _patch_glb_unlit(glb: bytes) -> bytes:
    magic, version, _ = struct.unpack_from("<III", glb, 0)
    jlen, jtype = struct.unpack_from("<II", glb, 12)
    doc = json.loads(glb[20:20 + jlen].decode("utf-8"))
    rest = glb[20 + jlen:]
    doc.setdefault("extensionsUsed", [])
    if "KHR_materials_unlit" not in doc["extensionsUsed"]:
        doc["extensionsUsed"].append("KHR_materials_unlit")
    doc["materials"] = [{"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0.0,
                                                  "roughnessFactor": 1.0},
                         "doubleSided": True, "extensions": {"KHR_materials_unlit": {}}}]
    for mesh in doc.get("meshes", []):
        for prim in mesh.get("primitives", []):
            prim["material"] = 0
    js = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    js += b" " * (-len(js) % 4)
    body = struct.pack("<II", len(js), jtype) + js + rest
    return struct.pack("<III", magic, version, 12 + len(body)) + body


def grid_segments(grid) -> np.ndarray:
    """Line segments (N, 2, 3) of every grid line (both families)."""
    P = np.stack([grid.x, grid.y, np.zeros_like(grid.x)], axis=-1)
    a = np.concatenate([P[:-1, :].reshape(-1, 3), P[:, :-1].reshape(-1, 3)])
    b = np.concatenate([P[1:, :].reshape(-1, 3), P[:, 1:].reshape(-1, 3)])
    return np.stack([a, b], axis=1).astype(np.float32)


def _quat_z(angle: float) -> tuple[float, float, float, float]:
    return (math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))


def airfoil_pose(h: float, alpha: float, axis: float):
    """(wxyz, position) of the airfoil for a plunge h/c (positive down) and a pitch alpha (rad, nose-up) about
    (axis, 0). Nose-up with the flow along +x is a clockwise rotation in the x-y plane: angle -alpha about z."""
    th = -alpha
    c, s = math.cos(th), math.sin(th)
    px = axis - (c * axis)
    py = -(s * axis)
    return _quat_z(th), (px, py - h, 0.0)


# ----------------------------------------------------------------------------------------------------------------------
# Plots (plotly figure JSON; viser only needs an object with to_json)
# ----------------------------------------------------------------------------------------------------------------------

class Figure(dict):
    """A plotly figure as a plain dict ({'data': [...], 'layout': {...}}): what plotly.js renders, without the
    validation cost of plotly.graph_objects (milliseconds per update instead of tens)."""

    def to_json(self) -> str:
        return json.dumps(self, default=_json_default, allow_nan=False)


def _json_default(o):
    if isinstance(o, np.ndarray):
        return [None if (isinstance(v, float) and not math.isfinite(v)) else v for v in o.tolist()]
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(type(o).__name__)


def _clean(a) -> list:
    return [None if not math.isfinite(v) else float(v) for v in np.asarray(a, float).ravel()]


def _layout(title: str, xtitle: str, ytitle: str, **kw) -> dict:
    lay = {"title": {"text": title, "font": {"size": 12}}, "margin": {"l": 48, "r": 8, "t": 28, "b": 36},
           "xaxis": {"title": {"text": xtitle}}, "yaxis": {"title": {"text": ytitle}},
           "legend": {"font": {"size": 9}, "orientation": "h", "y": -0.25}, "showlegend": True,
           "paper_bgcolor": "white", "plot_bgcolor": "#f6f6f6", "font": {"size": 10}}
    lay.update(kw)
    return lay


def eigenvalue_figure(view: ModelView) -> Figure:
    s = view.model.shift
    th = np.linspace(0, 2 * np.pi, 73)
    R = view.region_radius
    lam = view.poles
    near = np.abs(lam - s) <= 4 * max(R, 0.5)  # Ritz values far from the shift are inaccurate and off the plot
    data = [
        {"type": "scatter", "mode": "markers", "name": "eigenvalues" if view.spec.method == "eigenmode"
         else "Ritz values", "x": _clean(lam[near].real), "y": _clean(lam[near].imag),
         "marker": {"size": 5, "color": "#1f77b4"}},
        {"type": "scatter", "mode": "lines", "name": f"region: {view.region_label}",
         "x": _clean(s.real + R * np.cos(th)), "y": _clean(s.imag + R * np.sin(th)),
         "line": {"color": "#ff7f0e", "dash": "dot"}},
        {"type": "scatter", "mode": "markers", "name": "shift", "x": [s.real], "y": [s.imag],
         "marker": {"symbol": "x", "size": 9, "color": "#d62728"}},
        {"type": "scatter", "mode": "lines", "name": "j omega_bar, 0..2", "x": [0, 0], "y": [0, OMEGA_MAX],
         "line": {"color": "black", "width": 3}},
    ]
    return Figure(data=data, layout=_layout(f"Eigenvalues ({view.n_states} states)", "Re lambda", "Im lambda",
                                            yaxis={"title": {"text": "Im lambda"}, "scaleanchor": "x"}))


def response_figure(an: Analysis, view: ModelView, motion: str = "pitch") -> Figure:
    k = MOTIONS.index(motion)
    data = []
    colours = {"Re c_l": "#1f77b4", "Im c_l": "#aec7e8", "Re c_m": "#2ca02c", "Im c_m": "#98df8a"}
    for o, out in enumerate(OUTPUTS):
        for part, f in (("Re", np.real), ("Im", np.imag)):
            name = f"{part} {out}"
            data.append({"type": "scatter", "mode": "lines", "name": f"{name} model",
                         "x": _clean(an.omega_model), "y": _clean(f(view.y_model[:, o, k])),
                         "line": {"color": colours[name]}})
            data.append({"type": "scatter", "mode": "markers", "name": f"{name} direct", "showlegend": False,
                         "x": _clean(an.omega_direct), "y": _clean(f(an.y_direct[:, o, k])),
                         "marker": {"size": 5, "color": colours[name], "line": {"color": "black", "width": 1}}})
    data.append({"type": "scatter", "mode": "lines+markers", "name": "relative error (right axis)",
                 "x": _clean(an.omega_direct), "y": _clean(np.maximum(view.error, 1e-16)), "yaxis": "y2",
                 "line": {"color": "#d62728", "dash": "dash"}, "marker": {"size": 4}})
    lay = _layout(f"Response to {motion} (pitch and c_m about x/c = {an.axis:g}): model lines, direct dots",
                  "omega_bar = omega c / V", "coefficient per unit motion",
                  yaxis2={"type": "log", "overlaying": "y", "side": "right", "showgrid": False,
                          "title": {"text": "error"}})
    lay["margin"]["r"] = 40
    return Figure(data=data, layout=lay)


def locus_figure(view: ModelView, u_bar: float, state: dict) -> Figure:
    """Root locus of (27) (structural branches, structural units) with markers at the current u_bar, or the V-g
    damping against u_bar when there is no root locus (yet)."""
    lo = view.locus
    data = []
    if lo is not None:
        ev = np.asarray(lo.eigenvalues)
        for b in lo.structural_branches:
            data.append({"type": "scatter", "mode": "lines", "name": f"branch {b}",
                         "x": _clean(ev[:, b].real), "y": _clean(ev[:, b].imag)})
        fp = lo.flutter
        if fp is not None:
            data.append({"type": "scatter", "mode": "markers", "name": f"flutter u_bar = {fp.reduced_velocity:.4g}",
                         "x": [float(np.real(fp.eigenvalue))], "y": [float(np.imag(fp.eigenvalue))],
                         "marker": {"size": 11, "symbol": "star", "color": "black"}})
        if state.get("all") is not None:
            lam = np.asarray(state["all"])
            sel = (lam.imag >= -0.05) & (np.abs(lam) < 1.5 * max(1.0, float(np.abs(ev).max())))
            data.append({"type": "scatter", "mode": "markers", "name": f"at u_bar = {u_bar:.3g}",
                         "x": _clean(lam[sel].real), "y": _clean(lam[sel].imag),
                         "marker": {"size": 6, "color": "#d62728"}})
            e = state["eigenvalue"]
            data.append({"type": "scatter", "mode": "markers", "name": f"branch {state['branch']}",
                         "x": [e.real], "y": [e.imag],
                         "marker": {"size": 13, "color": "#d62728", "symbol": "circle-open", "line": {"width": 2}}})
        re_max = float(np.nanmax(np.abs(ev[:, lo.structural_branches].real))) if lo.structural_branches.size else 1.0
        im_max = float(np.nanmax(np.abs(ev[:, lo.structural_branches].imag))) if lo.structural_branches.size else 1.0
        return Figure(data=data, layout=_layout(
            "Root locus (27), structural units", "Re lambda_tau (damping)", "Im lambda_tau = omega / omega_alpha",
            xaxis={"title": {"text": "Re lambda_tau (damping)"}, "range": [-1.1 * re_max, 0.6 * re_max + 0.05]},
            yaxis={"title": {"text": "Im lambda_tau = omega / omega_alpha"}, "range": [-0.05, 1.15 * im_max]}))
    v = view.vg
    for b in range(2):
        data.append({"type": "scatter", "mode": "lines", "name": f"V-g branch {b}",
                     "x": _clean(v.branch_u_bar[b]), "y": _clean(v.branch_g[b])})
    data.append({"type": "scatter", "mode": "lines", "name": f"u_bar = {u_bar:.3g}", "x": [u_bar, u_bar],
                 "y": [-1.0, 0.5], "line": {"color": "#d62728"}})
    title = "V-g (31) on the model: " + ("root locus computing" if view.aeroelastic is not None else
                                         "no root locus")
    return Figure(data=data, layout=_layout(title, "u_bar = V / (b omega_alpha)", "damping g",
                                            yaxis={"title": {"text": "damping g"}, "range": [-1.0, 0.5]}))


# ----------------------------------------------------------------------------------------------------------------------
# Background work: one thread, latest submission per kind wins
# ----------------------------------------------------------------------------------------------------------------------

PRIORITY = ("case", "spectrum", "locus", "prefetch")  # order in which pending kinds of background jobs are taken


class LatestWins:
    """One worker thread. submit(kind, fn) replaces any pending job of that kind; pending kinds are taken in the
    order of PRIORITY. Exceptions are logged, never raised."""

    def __init__(self, name: str = "explorer-worker"):
        self._cv = threading.Condition()
        self._pending: dict[str, Callable[[], None]] = {}
        self._busy = False
        self._stopped = False
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def submit(self, kind: str, fn: Callable[[], None]) -> None:
        with self._cv:
            self._pending[kind] = fn
            self._cv.notify_all()

    def _run(self):
        while True:
            with self._cv:
                while not self._pending and not self._stopped:
                    self._cv.wait()
                if self._stopped:
                    return
                kind = min(self._pending, key=lambda k: PRIORITY.index(k) if k in PRIORITY else len(PRIORITY))
                fn = self._pending.pop(kind)
                self._busy = True
            try:
                fn()
            except Exception:
                log.exception("background %s job failed", kind)
            finally:
                with self._cv:
                    self._busy = False
                    self._cv.notify_all()

    def busy(self) -> bool:
        with self._cv:
            return self._busy or bool(self._pending)

    def wait_idle(self, timeout: float | None = None) -> bool:
        with self._cv:
            return self._cv.wait_for(lambda: not self._pending and not self._busy, timeout)

    def stop(self):
        with self._cv:
            self._stopped = True
            self._pending.clear()
            self._cv.notify_all()
        self._thread.join(timeout=5)


# ----------------------------------------------------------------------------------------------------------------------
# The viser app
# ----------------------------------------------------------------------------------------------------------------------

def blas_threads_1():
    from core.eigenmodes import blas_threads

    return blas_threads(1)


def _fmt(v, spec=".4g") -> str:
    try:
        return "n/a" if v is None or not math.isfinite(float(v)) else format(float(v), spec)
    except (TypeError, ValueError):
        return str(v)


class Explorer:
    """The viser server with its scene and panel over one case at a time (see the module docstring).

    ``analysis``: an :class:`Analysis` to show at once (else ``case`` is computed in the background).
    ``progress``: an extra callback(stage, fraction) for case computations (the command line prints it).
    """

    FPS = 10.0  # animation frames per second (mode surface and airfoil)
    PHASE_STEPS = 24

    def __init__(self, case: CaseSpec | None = None, rom: RomSpec | None = None, *, host: str = "127.0.0.1",
                 port: int = 8080, analysis: Analysis | None = None,
                 progress: Callable[[str, float], None] | None = None, animate: bool = True,
                 recordings: Path | str = REPO / "recordings", verbose: bool = False):
        import viser

        self.case = analysis.spec if analysis is not None else (case or CaseSpec())
        self.rom_spec = rom or RomSpec()
        self.recordings = Path(recordings)
        self._extra_progress = progress
        self.analysis: Analysis | None = analysis
        self.view: ModelView | None = None
        self.vg_now: dict = {}
        self.readouts: dict[str, Any] = {}
        self.errors: list[str] = []  # problems shown to the user (not crashes)
        self.refused: list[tuple[str, Any]] = []  # client values refused by the guard
        self.status = "starting"
        self.case_error: str | None = None
        self.model_updates = 0
        self.last_update_seconds: dict[str, float] = {}
        self._phase = 0.0
        self._mode_glb_cache = None
        self._req_lock = threading.Lock()
        self._compute_lock = threading.RLock()
        self._scene_lock = threading.Lock()
        self._model_gen = 0
        self._ubar_gen = 0
        self._branch_chosen = False
        self._stopped = threading.Event()
        self.worker = LatestWins()

        self.server = viser.ViserServer(host=host, port=port, label="eigenfoil explorer", verbose=verbose)
        self.host = host
        self.server.scene.set_up_direction("+z")
        self.server.initial_camera.position = (0.5, -8.5, 6.5)  # from below the mode view, tilted: heights show
        self.server.initial_camera.look_at = (0.5, -2.2, 0.0)
        self._animate_thread = threading.Thread(target=self._animate, name="explorer-animation", daemon=True)
        try:
            self._build_gui()
            self._guard_updates()
            if analysis is not None:
                self._install(analysis)
            else:
                self.submit_case()
        except BaseException:  # never leave a server thread running behind a failed constructor
            self.stop()
            raise
        if animate:
            self._animate_thread.start()

    # -- lifecycle ----------------------------------------------------------------------------------------------
    @property
    def port(self) -> int:
        return self.server.get_port()

    @property
    def url(self) -> str:
        host = self.host if self.host not in ("0.0.0.0", "::", "") else "127.0.0.1"
        return f"http://{host}:{self.port}"

    def stop(self):
        self._stopped.set()
        self.worker.stop()
        if self._animate_thread.is_alive():
            self._animate_thread.join(timeout=2)
        self.server.stop()

    def wait_idle(self, timeout: float = 60.0) -> bool:
        """Wait until no background job (case, spectrum) is pending or running."""
        return self.worker.wait_idle(timeout)

    # -- panel ----------------------------------------------------------------------------------------------------
    def _build_gui(self):
        gui = self.server.gui
        gui.configure_theme(control_width="large")
        c, r = self.case, self.rom_spec
        self.status_md = gui.add_markdown("**Status:** starting")
        self.progress_bar = gui.add_progress_bar(0.0, animated=True, visible=False)
        with gui.add_folder("Case"):
            self.airfoil_in = gui.add_text("Airfoil", c.airfoil)
            self.mach_in = gui.add_slider("Mach number", 0.05, 0.9, 0.005, float(c.mach))
            self.alpha_in = gui.add_slider("Angle of attack (deg)", -5.0, 5.0, 0.05, float(c.alpha))
        with gui.add_folder("Reduced-order model"):
            self.method_in = gui.add_dropdown("Method", tuple(METHODS.values()), initial_value=METHODS[r.method])
            self.shift_re_in = gui.add_slider("Shift Re", -1.0, 2.0, 0.05, float(r.shift.real))
            self.shift_im_in = gui.add_slider("Shift Im", -0.5, 3.0, 0.05, float(r.shift.imag))
            self.states_in = gui.add_slider("States (Arnoldi)", 2, PREFETCH_STATES, 1, int(r.states))
            self.modes_in = gui.add_slider("Modes (eigenmode)", 1, 200, 1, int(r.modes))
            self.corrections_in = gui.add_slider("Static corrections", 0, 6, 1, int(r.corrections))
        with gui.add_folder("Flutter"):
            u_grid = u_bar_grid(section_for(self.case.structure))
            self.ubar_in = gui.add_slider("Reduced velocity u_bar", float(u_grid[0]), round(float(u_grid[-1]), 2),
                                          0.01, round(float(min(5.0, u_grid[-1])), 2))
            self.branch_in = gui.add_dropdown("Branch", ("branch 0", "branch 1"), initial_value="branch 0")
            self.readout_md = gui.add_markdown("")
        with gui.add_folder("Plots"):
            self.motion_in = gui.add_dropdown("Response to", MOTIONS, initial_value="pitch")
            self.eig_plot = gui.add_plotly(Figure(data=[], layout={}), aspect=1.2)
            self.response_plot = gui.add_plotly(Figure(data=[], layout={}), aspect=1.2)
            self.locus_plot = gui.add_plotly(Figure(data=[], layout={}), aspect=1.2)
        with gui.add_folder("Scene"):
            self.show_grid_in = gui.add_checkbox("O-grid", False)
            self.show_airfoil_in = gui.add_checkbox("Airfoil", True)
            self.show_mach_in = gui.add_checkbox("Mach field", True)
            self.show_mode_in = gui.add_checkbox("Eigenmode surface", True)
            self.mode_in = gui.add_dropdown("Mode", ("mode 0",), initial_value="mode 0")
            self.animate_in = gui.add_checkbox("Animate in phase", True)
            self.amplitude_in = gui.add_slider("Amplitude", 0.0, 2.0, 0.05, 1.0)
            self.legend_html = gui.add_html("")
        self.export_btn = gui.add_button("Export meshes and recording")
        self.export_md = gui.add_markdown("")

        # numeric inputs: the guard checks range and type of every client value for these
        self._numeric = {h._impl.uuid: h for h in (self.mach_in, self.alpha_in, self.shift_re_in, self.shift_im_in,
                                                   self.states_in, self.modes_in, self.corrections_in, self.ubar_in,
                                                   self.amplitude_in)}
        self._choices = {self.method_in._impl.uuid: self.method_in, self.branch_in._impl.uuid: self.branch_in,
                         self.motion_in._impl.uuid: self.motion_in, self.mode_in._impl.uuid: self.mode_in}
        self._last_good = {u: h.value for u, h in {**self._numeric, **self._choices}.items()}

        for h in (self.mach_in, self.alpha_in):
            h.on_update(lambda e: self.submit_case())
        self.airfoil_in.on_update(lambda e: self.submit_case())
        for h in (self.method_in, self.shift_re_in, self.shift_im_in, self.states_in, self.modes_in,
                  self.corrections_in):
            h.on_update(lambda e: self.request_model())
        self.ubar_in.on_update(lambda e: self.request_ubar())
        self.branch_in.on_update(lambda e: self._on_branch())
        self.motion_in.on_update(lambda e: self._update_response_plot())
        self.mode_in.on_update(lambda e: self._update_mode(force=True))
        self.amplitude_in.on_update(lambda e: self._update_mode(force=True))
        for h, name in ((self.show_grid_in, "grid"), (self.show_airfoil_in, "airfoil"),
                        (self.show_mach_in, "mach"), (self.show_mode_in, "mode")):
            h.on_update(lambda e, name=name, h=h: self._set_visible(name, h.value))
        self.export_btn.on_click(lambda e: self.export())
        self.scene_handles: dict[str, Any] = {}

    def _guard_updates(self):
        """Refuse client values that are not finite numbers inside a slider's range (or not one of a dropdown's
        options) before viser casts and applies them; its own cast of a non-number would raise in the server."""
        iface = self.server.gui._websock_interface
        from viser import _messages

        handlers = iface._incoming_handlers.get(_messages.GuiUpdateMessage, [])
        originals = list(handlers)
        guard_self = self

        async def guarded(client_id, message):
            if guard_self._check_client_update(message):
                for cb in originals:
                    res = cb(client_id, message)
                    if asyncio.iscoroutine(res):
                        await res

        handlers[:] = [guarded]
        self._guarded_handler = guarded

    def _check_client_update(self, message) -> bool:
        h = self._numeric.get(message.uuid)
        if h is not None and "value" in message.updates:
            v = message.updates["value"]
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) \
                and h.min - 1e-9 <= v <= h.max + 1e-9
            if ok and isinstance(h.value, int) and float(v) != int(v):
                ok = False
            if not ok:
                self.refused.append((h.label, v))
                log.warning("refused %r for %s (range %g..%g)", v, h.label, h.min, h.max)
                return False
        h = self._choices.get(message.uuid)
        if h is not None and "value" in message.updates and message.updates["value"] not in h.options:
            self.refused.append((h.label, message.updates["value"]))
            log.warning("refused %r for %s", message.updates["value"], h.label)
            return False
        return True

    # -- settings from the panel ----------------------------------------------------------------------------------
    def current_rom_spec(self) -> RomSpec:
        method = {v: k for k, v in METHODS.items()}[self.method_in.value]
        return RomSpec(method, complex(round(self.shift_re_in.value, 10), round(self.shift_im_in.value, 10)),
                       int(self.states_in.value), int(self.modes_in.value), int(self.corrections_in.value))

    def current_case_spec(self) -> CaseSpec:
        return replace(self.case, airfoil=self.airfoil_in.value.strip(), mach=float(self.mach_in.value),
                       alpha=float(self.alpha_in.value))

    # -- case (background) ----------------------------------------------------------------------------------------
    def submit_case(self):
        spec = self.current_case_spec()
        if self.analysis is not None and spec == self.analysis.spec:
            return
        self.progress_bar.value = 0.0
        self.progress_bar.visible = True
        self._set_status(f"queued: {spec.describe()}")
        self.worker.submit("case", lambda: self._compute_case(spec))

    def _progress(self, stage: str, fraction: float):
        self.progress_bar.visible = fraction < 1.0
        self.progress_bar.value = float(min(max(100.0 * fraction, 0.0), 100.0))
        self._set_status(f"computing: {stage}")
        if self._extra_progress is not None:
            self._extra_progress(stage, fraction)

    def _compute_case(self, spec: CaseSpec):
        from core.steady import ConvergenceError

        self.progress_bar.visible = True
        try:
            an = Analysis(spec, progress=self._progress)
        except (ConvergenceError, ValueError, OSError) as exc:  # bad airfoil name, no convergence: say so, keep going
            msg = " ".join(str(exc).split())
            self.case_error = msg
            self.errors.append(msg)
            self.progress_bar.visible = False
            shown = f"; showing {self.analysis.spec.describe()}" if self.analysis is not None else ""
            self._set_status(f"**case failed**: {msg}{shown}")
            return
        self.case_error = None
        self._install(an)

    def _install(self, an: Analysis):
        with self._compute_lock:
            self.analysis = an
            self.case = an.spec
            self._build_case_scene(an)
        self.progress_bar.visible = False
        self.request_model()

    # -- model (synchronous in the callback, serialised, latest wins) --------------------------------------------
    def request_model(self):
        with self._req_lock:
            self._model_gen += 1
            gen = self._model_gen
        with self._compute_lock:
            if gen != self._model_gen:
                return  # a newer request is queued behind this one: it will do the work
            self._rebuild_model()

    def _rebuild_model(self):
        an = self.analysis
        if an is None:
            return
        t0 = time.perf_counter()
        try:
            rs = self.current_rom_spec()
        except ValueError as exc:
            self._set_status(f"**bad setting**: {exc}")
            return
        spectrum = None
        if rs.method == "eigenmode":
            spectrum = an.cached_spectrum(rs.shift, rs.modes)
            if spectrum is None:
                self._set_status(f"computing the {rs.modes} eigenmodes nearest the shift {rs.shift:.3g} ...")
                self.worker.submit("spectrum", lambda: self._compute_spectrum(an, rs))
                return
        try:
            view = an.build(rs, spectrum)
        except Exception as exc:  # a singular shift and the like: report, keep the previous model
            msg = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
            self.errors.append(msg)
            log.warning("model rebuild failed: %s", msg)
            self._set_status(f"**model not built**: {msg}")
            return
        self.view = view
        self.rom_spec = rs
        self.model_updates += 1
        names = tuple(f"mode {i}: {lam.real:+.3f}{lam.imag:+.3f}j" for i, lam in
                      enumerate(view.poles[: view.mode_fields.shape[-1]])) or ("mode 0",)
        self.mode_in.options = names
        if self.mode_in.value not in names:
            self.mode_in.value = names[0]
        self.eig_plot.figure = eigenvalue_figure(view)
        self._update_response_plot()
        self._update_ubar_outputs()
        self._update_mode(force=True)
        self._set_status(f"ready: {an.spec.describe()}" + ("" if view.aeroelastic is None else
                                                            "; root locus computing"))
        self.last_update_seconds["model"] = time.perf_counter() - t0
        if view.aeroelastic is not None:
            self.worker.submit("locus", lambda: self._compute_locus(an, view))
        if rs.method == "arnoldi" and not an.has_arnoldi(rs.shift, PREFETCH_STATES):
            self.worker.submit("prefetch", lambda: self._prefetch(an, rs.shift))

    def _prefetch(self, an: Analysis, shift: complex):
        """Build larger Arnoldi-Ritz models at the current shift in the background (doubling, up to the slider's
        maximum), so that later changes of the number of states take the leading part of one (no solves)."""
        if self.analysis is not an or self.rom_spec.shift != shift:
            return
        with an._lock:
            have = an._arnoldi.get(complex(shift))
        k = min(PREFETCH_STATES, 2 * (have.n_states if have is not None else 20))
        if have is not None and (have.n_states >= PREFETCH_STATES or have.info.get("invariant")):
            return
        an.arnoldi(shift, k)
        if k < PREFETCH_STATES:
            self.worker.submit("prefetch", lambda: self._prefetch(an, shift))

    def _compute_spectrum(self, an: Analysis, rs: RomSpec):
        t0 = time.perf_counter()
        an.spectrum(rs.shift, rs.modes)
        log.info("spectrum at %s: %.2f s", rs.shift, time.perf_counter() - t0)
        self.request_model()

    def _compute_locus(self, an: Analysis, view: ModelView):
        """Root locus of the current model (background worker; dropped if a newer model replaced it)."""
        from core.aeroelastic import root_locus

        if self.view is not view:
            return
        t0 = time.perf_counter()
        with blas_threads_1():
            locus = root_locus(view.aeroelastic, u_bar_grid(an.section))
        dt = time.perf_counter() - t0
        with self._compute_lock:
            if self.view is not view:
                return
            view.locus, view.locus_seconds = locus, dt
            opts = tuple(f"branch {b}" for b in locus.structural_branches) or ("branch 0",)
            self.branch_in.options = opts
            want = f"branch {locus.flutter.branch}" if locus.flutter is not None else opts[0]
            if self.branch_in.value not in opts or not self._branch_chosen:
                self._set_branch(want)
            self._update_ubar_outputs()
            self._set_status(f"ready: {an.spec.describe()}")

    def _set_branch(self, value: str):
        self._setting_branch = True
        try:
            self.branch_in.value = value
        finally:
            self._setting_branch = False

    def _on_branch(self):
        if not getattr(self, "_setting_branch", False):
            self._branch_chosen = True
        self.request_ubar()

    def _update_response_plot(self):
        if self.view is not None and self.analysis is not None:
            self.response_plot.figure = response_figure(self.analysis, self.view, self.motion_in.value)

    # -- reduced velocity ---------------------------------------------------------------------------------------
    def request_ubar(self):
        with self._req_lock:
            self._ubar_gen += 1
            gen = self._ubar_gen
        with self._compute_lock:
            if gen != self._ubar_gen:
                return
            t0 = time.perf_counter()
            self._update_ubar_outputs()
            self.last_update_seconds["u_bar"] = time.perf_counter() - t0

    def _update_ubar_outputs(self):
        view, an = self.view, self.analysis
        if view is None or an is None:
            return
        u = float(self.ubar_in.value)
        state: dict = {"u_bar": u}
        if view.locus is not None:
            try:
                branch = int(self.branch_in.value.split()[-1])
            except ValueError:
                branch = 0
            branch = min(branch, np.asarray(view.locus.eigenvalues).shape[1] - 1)
            state = branch_state(view.aeroelastic, view.locus, u, branch)
        self.vg_now = state
        self.locus_plot.figure = locus_figure(view, u, state)
        self._update_readouts()
        self._update_airfoil()

    def _update_readouts(self):
        view, an = self.view, self.analysis
        fl = view.flutter()
        sec = an.section
        u = float(self.ubar_in.value)
        st = self.vg_now or {}
        r = {
            "case": an.spec.describe(), "method": METHODS[view.spec.method], "states": view.n_states,
            "shift": view.model.shift, "build_ms": 1e3 * view.seconds, "max_error": view.max_error,
            "locus_ready": fl["locus_ready"], "flutter_message": fl["message"],
            "flutter_u_bar": fl["reduced_velocity"], "flutter_speed_index": fl["speed_index"],
            "flutter_frequency_ratio": fl["frequency_ratio"], "flutter_omega_bar": fl["omega_bar"],
            "flutter_branch": fl["branch"],
            "vg_u_bar": fl["vg_reduced_velocity"], "vg_frequency_ratio": fl["vg_frequency_ratio"],
            "u_bar": u, "speed_index": u / math.sqrt(sec.mu), "branch": st.get("branch"),
            "branch_damping": st.get("damping", math.nan), "branch_frequency_ratio": st.get("frequency_ratio",
                                                                                             math.nan),
        }
        if view.spec.method == "eigenmode":
            r["modes"] = int(view.model.info["n_modes"])
            r["corrections"] = int(view.model.info["n_corrections"])
        self.readouts = r
        s = view.model.shift
        lines = [
            f"**Model**: {r['method']}, **{r['states']}** states, shift "
            f"{s.real:.3g}{s.imag:+.3g}j, built in {r['build_ms']:.0f} ms; max error vs direct "
            f"{_fmt(r['max_error'], '.2e')}",
            f"**Flutter** (root locus): u_bar = {_fmt(r['flutter_u_bar'], '.4f')}, "
            f"speed index {_fmt(r['flutter_speed_index'], '.4f')}, omega/omega_alpha "
            f"{_fmt(r['flutter_frequency_ratio'], '.4f')}, omega_bar "
            f"{_fmt(r['flutter_omega_bar'], '.4f')} ({r['flutter_message']})",
            f"V-g check: u_bar = {_fmt(r['vg_u_bar'], '.4f')}, omega/omega_alpha {_fmt(r['vg_frequency_ratio'], '.4f')}",
            f"**At u_bar = {u:.2f}** (speed index {r['speed_index']:.4f}), branch "
            f"{r['branch'] if r['branch'] is not None else '-'}: damping "
            f"{_fmt(r['branch_damping'], '.5f')}, omega/omega_alpha "
            f"{_fmt(r['branch_frequency_ratio'], '.5f')}",
        ]
        self.readout_md.content = "\n\n".join(lines)

    # -- scene ----------------------------------------------------------------------------------------------------
    def _build_case_scene(self, an: Analysis):
        sc = self.server.scene
        g = an.grid
        J = an.field_rings()
        M = an.steady.node_mach[:, :J]
        mlo, mhi = float(M.min()), float(M.max())
        self.mach_range = (mlo, mhi)
        cols = colormap((M - mlo) / max(mhi - mlo, 1e-12))
        mach_mesh = grid_mesh(g.x[:, :J], g.y[:, :J], np.full(M.shape, -0.01), cols)
        self.meshes = {"mach": mach_mesh, "airfoil": airfoil_mesh(g, 0.005)}
        with self._scene_lock:
            h = self.scene_handles
            h["mach"] = sc.add_glb("/mach", unlit_glb(mach_mesh), visible=self.show_mach_in.value)
            h["airfoil"] = sc.add_glb("/airfoil", unlit_glb(self.meshes["airfoil"]),
                                      visible=self.show_airfoil_in.value)
            h["airfoil_ref"] = sc.add_glb("/mode_airfoil", unlit_glb(self.meshes["airfoil"]),
                                          position=tuple(MODE_OFFSET), visible=self.show_mode_in.value)
            h["grid"] = sc.add_line_segments("/grid", grid_segments(g), colors=(120, 120, 120), thickness=1.0, thickness_units="screen",
                                             visible=self.show_grid_in.value)
            h["mach_label"] = sc.add_label("/labels/mach", f"local Mach number, {an.spec.describe()}",
                                           position=(0.5, VIEW_RADIUS + 0.2, 0.0))
            h["mode_label"] = sc.add_label("/labels/mode", "eigenmode: height and colour = Re(mode e^(j phase))",
                                           position=tuple(MODE_OFFSET + np.array([0.5, VIEW_RADIUS + 0.2, 0.0])))
        stops = ", ".join(f"rgb({int(255 * c[0])},{int(255 * c[1])},{int(255 * c[2])})" for c in _VIRIDIS)
        ticks = np.linspace(mlo, mhi, 5)
        self.legend_html.content = (
            "<div style='font-size:11px'>Local Mach number"
            f"<div style='height:12px;background:linear-gradient(to right,{stops});margin:2px 0'></div>"
            "<div style='display:flex;justify-content:space-between'>"
            + "".join(f"<span>{t:.3f}" for t in ticks) + "</div>"
            f"<div>sonic line at M = 1{' (inside the range)' if mlo < 1 < mhi else ''}; eigenmode colours: "
            "blue negative, red positive real part</div></div>")

    def _set_visible(self, name: str, visible: bool):
        with self._scene_lock:
            for key in ((name,) if name != "mode" else ("mode", "airfoil_ref")):
                h = self.scene_handles.get(key)
                if h is not None:
                    h.visible = bool(visible)

    def mode_mesh(self, phase: float = 0.0):
        """The selected eigenmode as a trimesh surface at this phase: height and colour from Re(mode e^{j phase})."""
        view, an = self.view, self.analysis
        if view is None or view.mode_fields.shape[-1] == 0:
            return None
        try:
            k = int(self.mode_in.value.split(":")[0].split()[-1])
        except ValueError:
            k = 0
        k = min(k, view.mode_fields.shape[-1] - 1)
        J = an.field_rings()
        F = view.mode_fields[:, :J, k]
        amax = float(np.abs(F).max()) or 1.0
        re = np.real(F * np.exp(1j * phase)) / amax
        z = 0.6 * float(self.amplitude_in.value) * re
        cols = colormap(0.5 + 0.5 * re, _DIVERGING)
        g = an.grid
        return grid_mesh(g.x[:, :J] + MODE_OFFSET[0], g.y[:, :J] + MODE_OFFSET[1], z, cols)

    def _update_mode(self, force: bool = False):
        mesh = self.mode_mesh(self._phase)
        if mesh is None:
            return
        data = unlit_glb(mesh)
        with self._scene_lock:
            self.meshes["mode"] = mesh
            h = self.scene_handles.get("mode")
            if h is None:
                self.scene_handles["mode"] = self.server.scene.add_glb("/mode", data,
                                                                       visible=self.show_mode_in.value)
            else:
                h.glb_data = data
        self._update_airfoil()

    def airfoil_motion(self, phase: float) -> tuple[float, float]:
        """(h/c, alpha) of the airfoil at this phase: the eigenvector of the selected branch at the current u_bar
        (scaled to 0.08 chord / 0.15 rad at most)."""
        mode = self.vg_now.get("mode") if self.vg_now else None
        if mode is None:
            return 0.0, 0.0
        amp = float(self.amplitude_in.value)
        x = mode * np.exp(1j * phase)
        scale = amp / max(abs(mode[0]) / 0.08, abs(mode[1]) / 0.15, 1e-12)
        return float(scale * x[0].real), float(scale * x[1].real)

    def _update_airfoil(self):
        if self.analysis is None:
            return
        h, a = self.airfoil_motion(self._phase)
        wxyz, pos = airfoil_pose(h, a, self.analysis.section.elastic_axis)
        with self._scene_lock:
            hd = self.scene_handles.get("airfoil")
            if hd is not None:
                hd.wxyz = wxyz
                hd.position = pos

    def _animate(self):
        dt = 1.0 / self.FPS
        while not self._stopped.wait(dt):
            if not self.animate_in.value or self.view is None:
                continue
            self._phase = (self._phase + 2 * math.pi / self.PHASE_STEPS) % (2 * math.pi)
            try:
                if self.show_mode_in.value:
                    self._update_mode()
                else:
                    self._update_airfoil()
            except Exception:  # never let the animation thread die silently
                log.exception("animation frame failed")

    def _set_status(self, text: str):
        self.status = text
        self.status_md.content = f"**Status:** {text}"

    # -- export ---------------------------------------------------------------------------------------------------
    def export(self, folder: Path | str | None = None) -> dict[str, Path]:
        """Write the current meshes (GLB scene, PLY per mesh) and a recording of the current state into
        ``folder`` (default recordings/). Returns the paths written."""
        import trimesh

        folder = Path(folder) if folder is not None else self.recordings
        folder.mkdir(parents=True, exist_ok=True)
        an, view = self.analysis, self.view
        if an is None or view is None:
            self.export_md.content = "nothing to export yet"
            return {}
        stem = (f"explore-{Path(an.spec.airfoil).stem}-M{an.spec.mach:g}-a{an.spec.alpha:g}-"
                f"{view.spec.method}-{view.n_states}-{time.strftime('%Y%m%d-%H%M%S')}")
        meshes = {k: v for k, v in self.meshes.items()}
        mode = self.mode_mesh(0.0)
        if mode is not None:
            meshes["mode"] = mode
        out: dict[str, Path] = {}
        scene = trimesh.Scene()
        for name, m in meshes.items():
            scene.add_geometry(m, node_name=name, geom_name=name)
        out["glb"] = atomic_write(folder / f"{stem}.glb", scene.export(file_type="glb"))
        for name, m in meshes.items():
            out[f"ply_{name}"] = atomic_write(folder / f"{stem}-{name}.ply", m.export(file_type="ply"))
        out["state"] = atomic_write(folder / f"{stem}.json", json.dumps(self.state_dict(), indent=1,
                                                                          default=_json_default).encode())
        rec = self._record(folder / f"{stem}.rrd")
        if rec is not None:
            out["recording"] = rec
        self.export_md.content = "Exported to recordings/: " + ", ".join(p.name for p in out.values()) + (
            "" if rec is not None else f" (no .rrd: {self.errors[-1] if self.errors else 'unknown error'})")
        return out

    def _record(self, path: Path) -> Path | None:
        """A Rerun recording of the current state with explorer/recording.py (the entities of ``eigenfoil record``:
        grid, steady flow, the current model's spectrum (eigenmode method) or Ritz values, responses direct vs the
        current model, root locus, info). None, with the reason in self.errors, if it could not be written."""
        try:
            from explorer import recording as R
        except ImportError as exc:
            self.errors.append(f"no recording: {exc}")
            return None
        an, view = self.analysis, self.view
        try:
            with R.Recording(path, blueprint=R.case_blueprint(modes=[], has_locus=view.locus is not None,
                                                              methods=("direct", view.spec.method))) as rf:
                rec = rf.rec
                R.log_grid(rec, an.grid)
                R.log_steady(rec, an.steady)
                if view.spec.method == "eigenmode":
                    sp = an.cached_spectrum(view.spec.shift, view.spec.modes)
                    if sp is not None:
                        R.log_spectrum(rec, sp)
                w = an.omega_direct
                resp = {"direct": {m: (an.y_direct[:, 0, k], an.y_direct[:, 1, k]) for k, m in enumerate(MOTIONS)},
                        view.spec.method: {m: (view.y_model_at_direct[:, 0, k], view.y_model_at_direct[:, 1, k])
                                           for k, m in enumerate(MOTIONS)}}
                R.log_response(rec, w, resp)
                if view.locus is not None:
                    R.log_locus(rec, view.locus)
                params = {k: (f"{v.real:g}{v.imag:+g}j" if isinstance(v, complex) else str(v))
                          for k, v in self.readouts.items()}
                R.log_info(rec, R.info_markdown(f"eigenfoil explore: {an.spec.describe()}", params,
                                                dict(an.timings, model=view.seconds)))
                rf.commit()
        except Exception as exc:
            log.warning("recording failed: %s: %s", type(exc).__name__, exc)
            self.errors.append(f"recording failed: {type(exc).__name__}: {exc}")
            return None
        return path if path.exists() else None

    def state_dict(self) -> dict:
        an, view = self.analysis, self.view
        return {"case": {**asdict(an.spec), "grid": list(an.spec.grid)},
                "rom": {**asdict(view.spec), "shift": [view.spec.shift.real, view.spec.shift.imag]},
                "readouts": {k: ([v.real, v.imag] if isinstance(v, complex) else v)
                             for k, v in self.readouts.items()},
                "u_bar": float(self.ubar_in.value), "omega_direct": an.omega_direct,
                "y_direct_pitch_cl": [[c.real, c.imag] for c in an.y_direct[:, 0, 1]],
                "y_model_pitch_cl": [[c.real, c.imag] for c in view.y_model_at_direct[:, 0, 1]],
                "poles": [[c.real, c.imag] for c in view.poles]}


def listening_addresses(port: int) -> list[str]:
    """Local addresses listening on TCP ``port`` (from /proc/net/tcp and tcp6; Linux)."""
    out = []
    for fname, v6 in (("/proc/net/tcp", False), ("/proc/net/tcp6", True)):
        try:
            lines = Path(fname).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            parts = line.split()
            local, state = parts[1], parts[3]
            addr, p = local.split(":")
            if state != "0A" or int(p, 16) != port:
                continue
            if v6:
                import ipaddress
                raw = bytes.fromhex(addr)
                raw = b"".join(raw[i:i + 4][::-1] for i in range(0, 16, 4))
                out.append(str(ipaddress.IPv6Address(raw)))
            else:
                out.append(".".join(str(b) for b in bytes.fromhex(addr)[::-1]))
    return out
