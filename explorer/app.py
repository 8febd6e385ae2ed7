"""The browser explorer (``eigenfoil explore``): a viser app over one case of the linearised unsteady flow.

The analysis behind the page is explorer/analysis.py (no viser: :class:`Analysis` computes a case once and
:class:`ModelView` holds a reduced-order model and everything shown about it); the plots are explorer/figures.py,
the meshes and colours explorer/scene.py (the same Mach colour scale as the Rerun recordings), the background worker
explorer/background.py. This module is the viser server: scene, panel (sliders, plots, readouts) and callbacks.
Units and conventions: docs/conventions.md.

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
import threading
import time
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any, Callable

import numpy as np
from eigenfoil.core.aeroelastic import root_locus
from eigenfoil.core.conventions import MIN_STATES, MOTIONS
from eigenfoil.core.eigenmodes import blas_threads
from eigenfoil.core.files import atomic_write
from eigenfoil.core.steady import ConvergenceError

from . import recording as R
from .analysis import (
    METHODS,
    MODE_OFFSET,
    PREFETCH_STATES,
    VIEW_RADIUS,
    Analysis,
    CaseSpec,
    ModelView,
    RomSpec,
    branch_state,
    section_for,
    u_bar_grid,
)
from .background import LatestWins
from .blueprint import case_blueprint
from .figures import (
    Figure,
    eigenvalue_figure,
    json_default,
    locus_figure,
    response_figure,
)
from .scene import (
    airfoil_mesh,
    airfoil_pose,
    diverging_colours,
    grid_mesh,
    grid_segments,
    mach_colours,
    mach_gradient_css,
    mach_range,
    unlit_glb,
)

log = logging.getLogger("eigenfoil.explorer")

REPO = Path(__file__).resolve().parents[1]


# ----------------------------------------------------------------------------------------------------------------------
# The viser app
# ----------------------------------------------------------------------------------------------------------------------

def blas_threads_1():
    """Single-threaded BLAS for the explorer's work (core.eigenmodes.blas_threads)."""
    return blas_threads(1)


def _fmt(v, spec=".4g") -> str:
    """A number for the readouts ('n/a' when missing or not finite)."""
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
        """The port the viser server listens on."""
        return self.server.get_port()

    @property
    def url(self) -> str:
        """http://host:port of the page (127.0.0.1 for a wildcard host)."""
        host = self.host if self.host not in ("0.0.0.0", "::", "") else "127.0.0.1"
        return f"http://{host}:{self.port}"

    def stop(self):
        """Stop the background worker, the animation thread and the server."""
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
            self.states_in = gui.add_slider("States (Arnoldi)", MIN_STATES, PREFETCH_STATES, 1, int(r.states))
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
        """The RomSpec set on the panel (method, shift, states, modes, corrections)."""
        method = {v: k for k, v in METHODS.items()}[self.method_in.value]
        return RomSpec(method, complex(round(self.shift_re_in.value, 10), round(self.shift_im_in.value, 10)),
                       int(self.states_in.value), int(self.modes_in.value), int(self.corrections_in.value))

    def current_case_spec(self) -> CaseSpec:
        """The current case with the airfoil, Mach number and angle of attack (degrees) set on the panel."""
        return replace(self.case, airfoil=self.airfoil_in.value.strip(), mach=float(self.mach_in.value),
                       alpha=float(self.alpha_in.value))

    # -- case (background) ----------------------------------------------------------------------------------------
    def submit_case(self):
        """Queue the panel's case on the background worker (latest wins), unless it is the one shown."""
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
        """Rebuild the model from the panel's settings, serialised; returns at once if a newer request is queued."""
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
        if rs.method == "eigen":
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
        """Update the outputs at the panel's reduced velocity u_bar, serialised; latest request wins."""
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
        if view.spec.method == "eigen":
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
        top = mach_range(an.steady.max_mach)[1]  # the recordings' scale: blue 0, white sonic, red top
        cols = mach_colours(M, top) / 255.0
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
        ticks = np.linspace(0.0, top, 5)
        self.legend_html.content = (
            "<div style='font-size:11px'>Local Mach number (white: sonic, M = 1)"
            f"<div style='height:12px;background:{mach_gradient_css(top)};margin:2px 0'></div>"
            "<div style='display:flex;justify-content:space-between'>"
            + "".join(f"<span>{t:.2f}</span>" for t in ticks) + "</div>"
            f"<div>range on screen {mlo:.3f} to {mhi:.3f}; eigenmode colours: blue negative, red positive "
            "real part</div></div>")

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
        cols = diverging_colours(re, 1.0) / 255.0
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
        import trimesh  # optional dependency: only the export needs it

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
                                                                          default=json_default).encode())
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
        an, view = self.analysis, self.view
        try:
            method = "eigenmode" if view.spec.method == "eigen" else view.spec.method  # the recording's entity name
            with R.Recording(path, blueprint=case_blueprint(modes=[], has_locus=view.locus is not None,
                                                            methods=("direct", method))) as rf:
                rec = rf.rec
                R.log_grid(rec, an.grid)
                R.log_steady(rec, an.steady)
                if view.spec.method == "eigen":
                    sp = an.cached_spectrum(view.spec.shift, view.spec.modes)
                    if sp is not None:
                        R.log_spectrum(rec, sp)
                w = an.omega_direct
                resp = {"direct": {m: (an.y_direct[:, 0, k], an.y_direct[:, 1, k]) for k, m in enumerate(MOTIONS)},
                        method: {m: (view.y_model_at_direct[:, 0, k], view.y_model_at_direct[:, 1, k])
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
        """Case, model settings, readouts, u_bar, pitch c_l (direct and model) and poles: the exported JSON state."""
        an, view = self.analysis, self.view
        return {"case": {**asdict(an.spec), "grid": list(an.spec.grid)},
                "rom": {**asdict(view.spec), "shift": [view.spec.shift.real, view.spec.shift.imag]},
                "readouts": {k: ([v.real, v.imag] if isinstance(v, complex) else v)
                             for k, v in self.readouts.items()},
                "u_bar": float(self.ubar_in.value), "omega_direct": an.omega_direct,
                "y_direct_pitch_cl": [[c.real, c.imag] for c in an.y_direct[:, 0, 1]],
                "y_model_pitch_cl": [[c.real, c.imag] for c in view.y_model_at_direct[:, 0, 1]],
                "poles": [[c.real, c.imag] for c in view.poles]}


