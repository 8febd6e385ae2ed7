"""The browser explorer (``eigenfoil explore``): a viser app over one case of the linearised unsteady flow.

The analysis behind the page is explorer/analysis.py (no viser: :class:`Analysis` computes a case once and
:class:`ModelView` holds a reduced-order model and everything shown about it); the plots are explorer/figures.py,
the meshes and colours explorer/scene.py (the same Mach colour scale as the Rerun recordings), the input checks
explorer/inputs.py, the background worker explorer/background.py, the export explorer/export.py. This module is the
viser server: scene, panel (sliders, plots, readouts) and callbacks. Units and conventions: docs/conventions.md.

Defaults are those of ``eigenfoil flutter``: far field core.conventions.FAR_FIELDS[0], shock model SHOCK_MODELS[0]
(both on the panel, under Case), Arnoldi-Ritz with
DEFAULT_STATES states and the shift tuned to the flutter frequency ('auto', core.flutter_case.flutter_rom), the
aerodynamics linearised about the elastic axis (so c_m is about it), the root locus on the same reduced velocities.

Concurrency. viser runs callbacks on a thread pool. A change that costs no solve (u_bar, the number of states or
modes once a larger model or the spectrum at that shift is cached) is done in the callback, serialised by a lock.
Anything else (a new case, a new shift, the tuning of the shift, an eigenmode spectrum, a root locus) runs on one
background worker with a latest-wins slot per kind, its progress in the page; a newer request supersedes a running
one (its progress callback raises analysis.Superseded). The panel and the scene are shared by every open tab. The
status line always names the case and model on screen, and what is being computed.
"""
from __future__ import annotations

import logging
import math
import threading
import time
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable

import numpy as np
from eigenfoil.core.aeroelastic import root_locus
from eigenfoil.core.conventions import FAR_FIELDS, MOTIONS, SHOCK_MODEL_HELP, SHOCK_MODELS
from eigenfoil.core.eigenmodes import blas_threads
from eigenfoil.core.geometry import load_airfoil
from eigenfoil.core.steady import ConvergenceError

from . import export as _export
from .analysis import (
    METHODS,
    PREFETCH_STATES,
    RANGES,
    SHIFT_MODES,
    Analysis,
    CaseSpec,
    ModelView,
    RomSpec,
    Superseded,
    branch_state,
    section_for,
    u_bar_grid,
)
from .background import LatestWins
from .figures import Figure, cp_figure, eigenvalue_figure, locus_figure, response_figure
from .inputs import Control, InputGuard, number_row
from .readouts import readouts
from .scene_view import OBLIQUE_VIEW, TOP_VIEW, SceneMixin
from .status import StatusMixin

log = logging.getLogger("eigenfoil.explorer")

REPO = Path(__file__).resolve().parents[1]

SHIFT_LABELS = {"auto": "auto: tuned to the flutter frequency", "fixed": "fixed: the sliders"}
EIGEN_LAYER_NOTE = ("The eigenmode model converges slowly on the absorbing layer (far field 'layer'): the layer's own "
                    "modes crowd the origin, so the modes nearest the shift are mostly the layer's. Far field "
                    "'local' is the one for eigenmodes (core.conventions).")


def blas_threads_1():
    """Single-threaded BLAS for the explorer's work (core.eigenmodes.blas_threads)."""
    return blas_threads(1)


class Explorer(SceneMixin, StatusMixin):
    """The viser server with its scene and panel over one case at a time (see the module docstring).

    ``analysis``: an :class:`Analysis` to show at once (else ``case`` is computed in the background).
    ``progress``: an extra callback(stage, fraction) for case computations (the command line prints it).
    """

    FPS = 10.0  # animation frames per second (mode surface and airfoil), only while a browser is connected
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
        self.refused: list[tuple[str, Any]] = []  # client values refused by the input checks
        self.case_error: str | None = None
        self.model_updates = 0
        self.last_update_seconds: dict[str, float] = {}
        self.last_tuned_at = math.nan  # time.perf_counter() when a tuned model was last put on screen
        self.meshes: dict[str, Any] = {}
        self._phase = 0.0
        self._req_lock = threading.Lock()
        self._compute_lock = threading.RLock()
        self._scene_lock = threading.Lock()
        self._wanted_case: CaseSpec | None = None
        self._wanted_rom: tuple | None = None
        self._ubar_gen = 0
        self._branch_chosen = False
        self._quiet = False  # True while the server sets controls itself (no callbacks act on that)
        self._airfoil_timer: threading.Timer | None = None
        self._stopped = threading.Event()
        self._clients = threading.Event()  # set while a browser is connected: the animation runs only then
        self.worker = LatestWins()
        self._init_status()  # the status line, the wait timer and readiness (explorer/status.py)

        self.server = viser.ViserServer(host=host, port=port, label="eigenfoil explorer", verbose=verbose)
        self.host = host
        self.server.scene.set_up_direction("+z")
        pos, look, up = TOP_VIEW
        self.server.initial_camera.position, self.server.initial_camera.look_at = pos, look
        try:
            self.server.initial_camera.up = up
        except AttributeError:  # older viser: the +z up direction of the scene
            pass
        self.server.on_client_connect(self._on_connect)
        self.server.on_client_disconnect(lambda c: self._clients.set() if self.server.get_clients()
                                         else self._clients.clear())
        self._animate_thread = threading.Thread(target=self._animate, name="explorer-animation", daemon=True)
        try:
            self._build_gui()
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
        self._clients.set()  # wake the animation thread so that it sees the stop
        self.worker.stop()
        self._stop_status()
        if self._animate_thread.is_alive():
            self._animate_thread.join(timeout=2)
        self.server.stop()

    def wait_idle(self, timeout: float = 60.0) -> bool:
        """Wait until no background job is pending or running and no refused box is still to be snapped back."""
        t0 = time.monotonic()
        while True:
            left = timeout - (time.monotonic() - t0)
            if not self.worker.wait_idle(max(left, 0.0)):
                return False
            timer = self._airfoil_timer
            if not self.guard.pending() and (timer is None or not timer.is_alive()) and not self.worker.busy():
                return True
            if left <= 0:
                return False
            time.sleep(0.05)

    def _on_connect(self, client):
        self._clients.set()
        self.set_view("top", client)

    def set_view(self, which: str, client=None):
        """Move the camera of one client (or of every client) to the top or the oblique view."""
        pos, look, up = self.top_view() if which == "top" else OBLIQUE_VIEW
        for c in ([client] if client is not None else list(self.server.get_clients().values())):
            with c.atomic():
                c.camera.up_direction = up
                c.camera.position = pos
                c.camera.look_at = look

    # -- panel ----------------------------------------------------------------------------------------------------
    def _build_gui(self):
        gui = self.server.gui
        gui.configure_theme(control_width="large")
        try:  # beside the canvas, not over it: the top view's scene is not hidden behind the panel
            gui.main_panel.dock_right()
        except AttributeError:  # viser before 1.1: the panel floats
            pass
        c, r = self.case, self.rom_spec
        self.status_md = gui.add_markdown("**Status:** starting")
        self.progress_bar = gui.add_progress_bar(0.0, animated=True, visible=False)
        with gui.add_folder("Case"):
            self.airfoil_in = gui.add_text("Airfoil", c.airfoil, hint="NACA 4-digit (naca0012), naca64a010, "
                                           "naca64a010-tr903 or a coordinate file")
            self.mach_in, self.mach_box = number_row(gui, "Mach number", *RANGES["mach"], 0.005, float(c.mach),
                                                     "Where the steady solver converges.")
            self.alpha_in, self.alpha_box = number_row(gui, "Angle of attack (deg)", *RANGES["alpha"], 0.05,
                                                       float(c.alpha))
            self.far_field_in = gui.add_dropdown("Far field", FAR_FIELDS, initial_value=c.far_field,
                                                 hint="layer: the absorbing layer (default of eigenfoil flutter); "
                                                 "local: the paper's condition on the outer circle")
            self.shock_model_in = gui.add_dropdown("Shock model", SHOCK_MODELS, initial_value=c.shock_model,
                                                   hint=SHOCK_MODEL_HELP)
            self.case_note = gui.add_markdown("")
        with gui.add_folder("Reduced-order model"):
            self.method_in = gui.add_dropdown("Method", tuple(METHODS.values()), initial_value=METHODS[r.method])
            self.shift_mode_in = gui.add_dropdown("Shift", tuple(SHIFT_LABELS[m] for m in SHIFT_MODES),
                                                  initial_value=SHIFT_LABELS["auto" if r.auto else "fixed"],
                                                  hint="auto: as eigenfoil flutter --shift auto (Arnoldi-Ritz)")
            self.shift_re_in, self.shift_re_box = number_row(gui, "Shift Re", *RANGES["shift_re"], 0.05,
                                                             float(r.shift.real))
            self.shift_im_in, self.shift_im_box = number_row(gui, "Shift Im", *RANGES["shift_im"], 0.05,
                                                             float(r.shift.imag))
            self.states_in, self.states_box = number_row(gui, "States (Arnoldi)", *RANGES["states"], 1,
                                                         int(r.states))
            self.modes_in, self.modes_box = number_row(gui, "Modes (eigenmode)", *RANGES["modes"], 1, int(r.modes))
            self.corrections_in, self.corrections_box = number_row(gui, "Static corrections", *RANGES["corrections"],
                                                                   1, int(r.corrections))
            self.rom_note = gui.add_markdown("")
        with gui.add_folder("Flutter"):
            u_grid = u_bar_grid(section_for(self.case.structure))
            self.ubar_in, self.ubar_box = number_row(gui, "Reduced velocity u_bar", float(u_grid[0]),
                                                     round(float(u_grid[-1]), 2), 0.01,
                                                     round(float(min(5.0, u_grid[-1])), 2))
            self.branch_in = gui.add_dropdown("Branch", ("branch 0", "branch 1"), initial_value="branch 0")
            self.flutter_note = gui.add_markdown("")
            self.readout_md = gui.add_markdown("")
        with gui.add_folder("Plots"):
            self.motion_in = gui.add_dropdown("Response to", MOTIONS, initial_value="pitch")
            self.eig_plot = gui.add_plotly(Figure(data=[], layout={}), aspect=1.2)
            self.response_plot = gui.add_plotly(Figure(data=[], layout={}), aspect=1.2)
            self.locus_plot = gui.add_plotly(Figure(data=[], layout={}), aspect=1.2)
            self.cp_plot = gui.add_plotly(Figure(data=[], layout={}), aspect=1.4)
        with gui.add_folder("Scene"):
            self.top_btn = gui.add_button("Top view")
            self.oblique_btn = gui.add_button("Oblique view")
            self.show_grid_in = gui.add_checkbox("O-grid", False)
            self.show_airfoil_in = gui.add_checkbox("Airfoil", True)
            self.show_mach_in = gui.add_checkbox("Mach field", True)
            self.show_sonic_in = gui.add_checkbox("Sonic line and shocks", True)
            self.show_mode_in = gui.add_checkbox("Eigenmode surface", True)
            self.mode_in = gui.add_dropdown("Mode", ("mode 0",), initial_value="mode 0")
            self.animate_in = gui.add_checkbox("Animate in phase", True)
            self.amplitude_in, self.amplitude_box = number_row(gui, "Amplitude", 0.0, 2.0, 0.05, 1.0)
            self.scene_note = gui.add_markdown("")
            self.legend_html = gui.add_html("")
        self.export_btn = gui.add_button("Export meshes and recording")
        self.export_md = gui.add_markdown("")

        why = {"mach": "where the steady solver converges for the default airfoil"}
        controls = [Control(self.mach_in, *RANGES["mach"], False, self.case_note, why["mach"], self.mach_box),
                    Control(self.alpha_in, *RANGES["alpha"], False, self.case_note, box=self.alpha_box),
                    Control(self.shift_re_in, *RANGES["shift_re"], False, self.rom_note, box=self.shift_re_box),
                    Control(self.shift_im_in, *RANGES["shift_im"], False, self.rom_note, box=self.shift_im_box),
                    Control(self.states_in, *RANGES["states"], True, self.rom_note,
                            "an Arnoldi-Ritz model needs at least one block of 6 states", self.states_box),
                    Control(self.modes_in, *RANGES["modes"], True, self.rom_note, box=self.modes_box),
                    Control(self.corrections_in, *RANGES["corrections"], True, self.rom_note,
                            box=self.corrections_box),
                    Control(self.ubar_in, self.ubar_in.min, self.ubar_in.max, False, self.flutter_note,
                            "the range of the root locus", self.ubar_box),
                    Control(self.amplitude_in, 0.0, 2.0, False, self.scene_note, box=self.amplitude_box)]
        self.guard = InputGuard(self.server, controls, [self.method_in, self.shift_mode_in, self.branch_in,
                                                        self.motion_in, self.mode_in, self.far_field_in,
                                                        self.shock_model_in],
                                on_refused=lambda label, v, why: self.refused.append((label, v)))

        for h in (self.mach_in, self.alpha_in, self.far_field_in, self.shock_model_in):
            h.on_update(lambda e: self.submit_case())
        self.airfoil_in.on_update(lambda e: self._on_airfoil(e))
        for h in (self.method_in, self.shift_mode_in, self.states_in, self.modes_in, self.corrections_in):
            h.on_update(lambda e: self.request_model())
        for h in (self.shift_re_in, self.shift_im_in):
            h.on_update(lambda e: self._on_shift())
        self.ubar_in.on_update(lambda e: self.request_ubar())
        self.branch_in.on_update(lambda e: self._on_branch())
        self.motion_in.on_update(lambda e: self._update_response_plot())
        self.mode_in.on_update(lambda e: self._update_mode(force=True))
        self.amplitude_in.on_update(lambda e: self._update_mode(force=True))
        for h, name in ((self.show_grid_in, "grid"), (self.show_airfoil_in, "airfoil"),
                        (self.show_mach_in, "mach"), (self.show_mode_in, "mode"), (self.show_sonic_in, "sonic")):
            h.on_update(lambda e, name=name, h=h: self._set_visible(name, h.value))
        self.top_btn.on_click(lambda e: self.set_view("top", e.client))
        self.oblique_btn.on_click(lambda e: self.set_view("oblique", e.client))
        self.export_btn.on_click(lambda e: self.export())
        self.scene_handles: dict[str, Any] = {}

    def _set_quietly(self, handle, value):
        """Set a control from the server without its callbacks acting on it (they see self._quiet)."""
        self._quiet = True
        try:
            handle.value = value
        finally:
            self._quiet = False

    # -- settings from the panel ----------------------------------------------------------------------------------
    def current_rom_spec(self) -> RomSpec:
        """The RomSpec set on the panel (method, shift, states, modes, corrections, shift tuned or fixed)."""
        method = {v: k for k, v in METHODS.items()}[self.method_in.value]
        auto = self.shift_mode_in.value == SHIFT_LABELS["auto"]
        return RomSpec(method, complex(round(self.shift_re_in.value, 10), round(self.shift_im_in.value, 10)),
                       int(self.states_in.value), int(self.modes_in.value), int(self.corrections_in.value), auto)

    def current_case_spec(self) -> CaseSpec:
        """The current case with the airfoil, Mach number, angle of attack (degrees), far field and shock model on the
        panel."""
        return replace(self.case, airfoil=self.airfoil_in.value.strip(), mach=float(self.mach_in.value),
                       alpha=float(self.alpha_in.value), far_field=self.far_field_in.value,
                       shock_model=self.shock_model_in.value)

    def _show_case_controls(self, spec: CaseSpec):
        """Put the case controls back to ``spec`` (the case on screen) without starting anything."""
        for h, v in ((self.airfoil_in, spec.airfoil), (self.mach_in, float(spec.mach)),
                     (self.alpha_in, float(spec.alpha)), (self.far_field_in, spec.far_field),
                     (self.shock_model_in, spec.shock_model)):
            self._set_quietly(h, v)

    def _on_airfoil(self, event):
        """Check the airfoil text once typing has paused (0.8 s; at once when set from the server)."""
        if self._quiet:
            return
        if self._airfoil_timer is not None:
            self._airfoil_timer.cancel()
        if event.client is None:
            self._check_airfoil()
            return
        self._airfoil_timer = threading.Timer(0.8, self._check_airfoil)
        self._airfoil_timer.daemon = True
        self._airfoil_timer.start()

    def _check_airfoil(self):
        text = self.airfoil_in.value.strip()
        try:
            load_airfoil(text)
        except Exception as exc:  # AirfoilError, OSError, ValueError: the message says which
            shown = self.analysis.spec.airfoil if self.analysis is not None else self.case.airfoil
            self.case_note.content = (f"**Airfoil: {text!r} refused**, {' '.join(str(exc).split())}; kept "
                                      f"{shown}.")
            self.refused.append(("Airfoil", text))
            self._set_quietly(self.airfoil_in, shown)
            return
        self.submit_case()

    # -- case (background) ----------------------------------------------------------------------------------------
    def submit_case(self):
        """Queue the panel's case on the background worker (latest wins), unless it is the one shown."""
        if self._quiet:
            return
        spec = self.current_case_spec()
        if self.analysis is not None and spec == self.analysis.spec:
            self._wanted_case = None
            if self.analysis.y_direct is None:  # its direct response may have been dropped for the other case
                an = self.analysis
                self._submit("direct", lambda: self._compute_direct(an))
            return
        self.case_note.content = ""
        self._wanted_case = spec
        self.progress_bar.value = 0.0
        self.progress_bar.visible = True
        self._set_status(f"queued: {spec.describe()}")
        self._submit("case", lambda: self._compute_case(spec))

    def _progress(self, spec: CaseSpec, stage: str, fraction: float):
        if self._wanted_case != spec:
            raise Superseded(spec.describe())
        self.progress_bar.visible = fraction < 1.0
        self.progress_bar.value = float(min(max(100.0 * fraction, 0.0), 100.0))
        self._set_status(f"computing {spec.describe()}: {stage}")
        if self._extra_progress is not None:  # the case is the first half of the wait for a ready page
            self._extra_progress("case computed, building the model" if stage == "ready" else stage, 0.5 * fraction)

    def _compute_case(self, spec: CaseSpec):
        if self._wanted_case != spec:
            return
        self.progress_bar.visible = True
        try:
            an = Analysis(spec, progress=lambda s, f: self._progress(spec, s, f), previous=self.analysis,
                          defer_direct=True)
        except Superseded:
            return
        except (ConvergenceError, ValueError, OSError) as exc:  # bad airfoil, no convergence: say so, snap back
            msg = " ".join(str(exc).split())
            self.case_error = msg
            self.errors.append(msg)
            self.progress_bar.visible = False
            if self._wanted_case == spec:
                self._wanted_case = None
            self.case_note.content = f"**The case {spec.describe()} failed**: {msg}"
            if self.analysis is not None:
                self._show_case_controls(self.analysis.spec)
                if self.analysis.y_direct is None:
                    an0 = self.analysis
                    self._submit("direct", lambda: self._compute_direct(an0))
                self._set_status(f"showing {self.analysis.spec.describe()} (the case asked for failed: see Case)")
            else:
                self._set_status(f"**case failed**: {msg}")
            return
        if self._wanted_case != spec:
            return
        self._wanted_case = None
        self.case_error = None
        self._install(an)

    def _install(self, an: Analysis):
        with self._compute_lock:
            self.analysis = an
            self.case = an.spec
            self.view = None
            self._wanted_rom = None
            self._build_case_scene(an)
            self.cp_plot.figure = cp_figure(an)
        self.progress_bar.visible = False
        self.rom_note.content = EIGEN_LAYER_NOTE if (self.method_in.value == METHODS["eigen"]
                                                     and an.spec.far_field == "layer") else ""
        self.request_model()

    # -- model ----------------------------------------------------------------------------------------------------
    def _on_shift(self):
        """A shift slider moved by the user: the shift is then fixed (the tuned one is shown on the sliders)."""
        if self._quiet:
            return
        if self.shift_mode_in.value != SHIFT_LABELS["fixed"]:
            self._set_quietly(self.shift_mode_in, SHIFT_LABELS["fixed"])
        self.request_model()

    def _model_key(self, an, rs: RomSpec) -> tuple:
        """What identifies the model asked for (a tuned model does not depend on the shift sliders)."""
        if rs.tuned:
            return (id(an), "tuned", rs.states)
        return (id(an), rs)

    def request_model(self):
        """Show the panel's model: at once if it costs no solve, else computed on the background worker."""
        if self._quiet:
            return
        an = self.analysis
        if an is None:
            return
        rs = self.current_rom_spec()
        self.rom_note.content = EIGEN_LAYER_NOTE if rs.method == "eigen" and an.spec.far_field == "layer" else ""
        key = self._model_key(an, rs)
        with self._req_lock:
            if key == self._wanted_rom:
                return
            self._wanted_rom = key
        if an.ready(rs):
            with self._compute_lock:
                if self._wanted_rom != key:
                    return
                t0 = time.perf_counter()
                self._show_view(an, an.build(rs))
                self.last_update_seconds["model"] = time.perf_counter() - t0
            return
        self.progress_bar.value = 0.0
        self.progress_bar.visible = True
        self._set_status(self._status_text(f"computing the model: {self._describe_rom(rs)}"))
        self._submit("model", lambda: self._compute_model(an, rs, key))

    def _describe_rom(self, rs: RomSpec) -> str:
        if rs.tuned:
            return f"Arnoldi-Ritz, {rs.states} states, shift tuned to the flutter frequency"
        if rs.method == "arnoldi":
            return f"Arnoldi-Ritz, {rs.states} states, shift {rs.shift:.3g}"
        return f"{rs.modes} eigenmodes nearest {rs.shift:.3g} + {rs.corrections} corrections"

    def _compute_model(self, an: Analysis, rs: RomSpec, key: tuple):
        if self._wanted_rom != key or self.analysis is not an:
            return
        t0 = time.perf_counter()
        passes = {"n": 0}

        def progress(stage, fraction):
            if self._wanted_rom != key or self.analysis is not an:
                raise Superseded(str(key))
            if stage == "rom" and fraction == 0.0:
                passes["n"] += 1
            what = {"rom": "Arnoldi-Ritz model", "locus": "root locus"}.get(stage, stage)
            f = min(max(fraction, 0.0), 1.0)
            self.progress_bar.value = float(100.0 * f)
            text = (f"tuning the shift, pass {passes['n']}: {what} {100 * f:.0f}%" if rs.tuned else
                    f"computing the model ({self._describe_rom(rs)}): {what}")
            self._set_status(self._status_text(text))
            if self._extra_progress is not None and self._ready_for is not an:  # the second half of the wait
                self._extra_progress(f"model: {text}", 0.5 + 0.45 * f)

        try:
            first = None
            nb = an.neighbour_shift(rs.states) if rs.tuned and an.cached_tuned(rs.states) is None else None
            if nb is not None:  # a new case: first the model about the previous case's tuned shift, on screen
                self._set_status(self._status_text("model about the previous case's tuned shift"))
                view0 = an.build(replace(rs, shift=nb, auto=False))
                view0.provisional = True
                with self._compute_lock:
                    if self._wanted_rom != key or self.analysis is not an:
                        return
                    self._show_view(an, view0)
                    self.last_update_seconds["model_provisional"] = time.perf_counter() - t0
                first = an.first_from_vg(view0)
            view = an.build(rs, progress=progress, first=first)
        except Superseded:
            return
        except Exception as exc:  # a singular shift and the like: report, keep the previous model
            msg = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
            self.errors.append(msg)
            log.warning("model rebuild failed: %s", msg)
            self.progress_bar.visible = False
            self.rom_note.content = f"**The model was not built**: {msg}"
            self._set_status(self._status_text("model not built (see Reduced-order model)"))
            return
        with self._compute_lock:
            if self._wanted_rom != key or self.analysis is not an:
                return
            self._show_view(an, view)
            self.last_update_seconds["model_background"] = time.perf_counter() - t0
            if view.spec.tuned:
                self.last_tuned_at = time.perf_counter()  # (benchmarks/explorer.py)

    def _show_view(self, an: Analysis, view: ModelView):
        """Put a model on screen: mode list, plots, readouts, mode surface; its root locus and larger models
        follow in the background."""
        self.view = view
        self.rom_spec = view.spec
        self.model_updates += 1
        self.progress_bar.visible = False
        if view.spec.tuned:  # the sliders show the tuned shift
            self._set_quietly(self.shift_re_in, float(view.model.shift.real))
            self._set_quietly(self.shift_im_in, float(view.model.shift.imag))
        names = tuple(f"mode {i}: {lam.real:+.3f}{lam.imag:+.3f}j" for i, lam in
                      enumerate(view.poles[: view.mode_fields.shape[-1]])) or ("mode 0",)
        self.mode_in.options = names
        if self.mode_in.value not in names:
            self._set_quietly(self.mode_in, names[0])
        self.eig_plot.figure = eigenvalue_figure(view)
        self._update_response_plot()
        if view.locus is not None:
            self._locus_ready(view)
        else:
            self._update_ubar_outputs()
        self._update_mode(force=True)
        self._set_status(self._status_text("ready" if view.locus is not None or view.aeroelastic is None else
                                           "root locus computing"))
        if not view.provisional and (view.locus is not None or view.aeroelastic is None):
            self._mark_ready(an)
        if view.provisional:  # the tuned model follows (its job is running): no locus, no prefetch for this one
            self._set_status(self._status_text("tuning the shift, starting from the previous case's (this model "
                                               "is about it; its flutter point follows)"))
            return
        if view.locus is None and view.aeroelastic is not None:
            self._submit("locus", lambda: self._compute_locus(an, view))
        if an.y_direct is None:
            self._submit("direct", lambda: self._compute_direct(an))
        rs = view.spec
        if rs.method == "arnoldi" and not rs.tuned and not an.has_arnoldi(rs.shift, PREFETCH_STATES):
            self._submit("prefetch", lambda: self._prefetch(an, rs.shift))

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
            self._submit("prefetch", lambda: self._prefetch(an, shift))

    def _compute_locus(self, an: Analysis, view: ModelView):
        """Root locus of the current model (background worker; dropped if a newer model replaced it)."""
        if self.view is not view:
            return
        t0 = time.perf_counter()

        def progress(i, n):
            if self.view is not view:
                raise Superseded("locus")
            self.progress_bar.visible = True
            self.progress_bar.value = 100.0 * i / n
            self._set_status(self._status_text(f"root locus computing: {i}/{n} reduced velocities"))

        try:
            with blas_threads_1():
                locus = root_locus(view.aeroelastic, u_bar_grid(an.section), callback=progress)
        except Superseded:
            return
        dt = time.perf_counter() - t0
        with self._compute_lock:
            if self.view is not view:
                return
            view.locus, view.locus_seconds = locus, dt
            self._locus_ready(view)
            self.progress_bar.visible = False
            self._set_status(self._status_text("ready"))
            self._mark_ready(an)

    def _compute_direct(self, an: Analysis):
        """The case's direct reference response (background worker, after the model is on screen); then the model's
        errors against it in the response plot and the readouts."""
        if self.analysis is not an:
            return

        def progress(k, n):
            if self.analysis is not an or self._wanted_case is not None:  # a new case is asked for: it goes first
                raise Superseded("direct response")
            if self.view is not None:
                self._set_status(self._status_text(f"the direct reference response {k}/{n}"))

        try:
            an.direct_response(progress)
        except Superseded:
            return
        with self._compute_lock:
            view = self.view
            if self.analysis is not an or view is None:
                return
            view.compare_direct(an)
            self._update_response_plot()
            self._update_readouts()
            self._set_status(self._status_text("ready" if view.locus is not None or view.aeroelastic is None else
                                               "root locus computing"))

    def _locus_ready(self, view: ModelView):
        locus = view.locus
        opts = tuple(f"branch {b}" for b in locus.structural_branches) or ("branch 0",)
        self.branch_in.options = opts
        want = f"branch {locus.flutter.branch}" if locus.flutter is not None else opts[0]
        if self.branch_in.value not in opts or not self._branch_chosen:
            self._set_branch(want)
        self._update_ubar_outputs()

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
        self.readouts, self.readout_md.content = readouts(self.analysis, self.view, float(self.ubar_in.value),
                                                          self.vg_now or {})


    # -- export ---------------------------------------------------------------------------------------------------
    def export(self, folder: Path | str | None = None) -> dict[str, Path]:
        """Write the current meshes (GLB scene, PLY per mesh), the state (JSON) and a recording into ``folder``
        (default recordings/): explorer/export.py. Returns the paths written."""
        return _export.export(self, folder)

    def state_dict(self) -> dict:
        """The exported JSON state (explorer/export.py)."""
        return _export.state_dict(self)
