"""The explorer's 3-D scene (explorer/app.py's Explorer inherits it): the Mach field of the near field (within
analysis.VIEW_RADIUS chords of mid-chord) on the recordings' colour scale, the sonic line (M = 1 contour, marching
squares on the grid's nodes) and the shocks of SteadyFlow.shocks (orange ticks off the surface), the airfoil moving
with the aeroelastic eigenvector at the slider's u_bar, the O-grid of the near field, and the eigenmode surface beside
them (MODE_OFFSET, within MODE_RADIUS chords). Lengths in chords, the leading edge at (0, 0), z up."""
from __future__ import annotations

import logging
import math
from types import SimpleNamespace

import numpy as np

from .analysis import MODE_OFFSET, MODE_RADIUS, VIEW_RADIUS, Analysis
from .scene import (
    airfoil_mesh,
    airfoil_pose,
    contour_segments,
    diverging_colours,
    grid_mesh,
    grid_segments,
    mach_colours,
    mach_legend_html,
    mach_range,
    unlit_glb,
    wall_sides,
)

log = logging.getLogger("eigenfoil.explorer")

__all__ = ["SceneMixin", "grid_segments_near", "FOV_DEG", "TOP_VIEW", "OBLIQUE_VIEW"]

FOV_DEG = 75.0  # viser's vertical field of view (ViserServer.initial_camera.fov)
#: Cameras (position, look_at, up): the top view frames the Mach field (within VIEW_RADIUS = 1.6 chords of mid-chord,
#: x from -1.15) and the eigenmode surface beside it (MODE_OFFSET = 3 chords to the right of it, MODE_RADIUS = 1.1: to
#: x = 4.65), with 12 % to spare in a square canvas (FOV_DEG: half the width seen is 0.77 times the height); it is the
#: page's first view (the initial camera), and the Top view button fits it to the case's meshes (SceneMixin.top_view).
#: The panel is docked beside the canvas (Explorer._build_gui), so nothing of the scene is behind it. The oblique view
#: shows both in perspective.
TOP_VIEW = ((1.75, 0.0, 4.3), (1.75, 0.0, 0.0), (0.0, 1.0, 0.0))
OBLIQUE_VIEW = ((1.9, -3.6, 2.6), (1.9, 0.0, 0.0), (0.0, 0.0, 1.0))


class SceneMixin:
    """The scene methods of the Explorer (they use its server, handles, analysis and view)."""

    def _build_case_scene(self, an: Analysis):
        """Mach field (near field), sonic line, shocks, airfoil, O-grid (near field) and the legend of a case."""
        sc = self.server.scene
        g = an.grid
        J = an.field_rings(VIEW_RADIUS)
        M = an.steady.node_mach[:, :J]
        mlo, mhi = float(M.min()), float(M.max())
        self.mach_range = (mlo, mhi)
        top = mach_range(an.steady.max_mach)[1]  # the recordings' scale: blue 0, white sonic, red top
        cols = mach_colours(M, top) / 255.0
        mach_mesh = grid_mesh(g.x[:, :J], g.y[:, :J], np.full(M.shape, -0.01), cols)
        self.meshes = {"mach": mach_mesh, "airfoil": airfoil_mesh(g, 0.005)}
        sonic = contour_segments(g.x[:, :J], g.y[:, :J], M, 1.0, z=0.003)
        self.sonic_segments = sonic
        sides = wall_sides(g)
        shocks = an.steady.shocks
        ticks = []
        for s_ in shocks:
            xs, ys = sides[s_["surface"]]
            y0 = float(np.interp(s_["x"], xs, ys))
            d = 0.12 if s_["surface"] == "upper" else -0.12
            ticks.append([[s_["x"], y0, 0.004], [s_["x"], y0 + d, 0.004]])
        with self._scene_lock:
            h = self.scene_handles
            h["mach"] = sc.add_glb("/mach", unlit_glb(mach_mesh), visible=self.show_mach_in.value)
            # the rest position in light grey under the moving airfoil (else the hole of the Mach field looks like a
            # white second airfoil beside it)
            h["airfoil_rest"] = sc.add_glb("/airfoil_rest", unlit_glb(airfoil_mesh(g, 0.002, (205, 205, 205))),
                                           visible=self.show_airfoil_in.value)
            h["airfoil"] = sc.add_glb("/airfoil", unlit_glb(self.meshes["airfoil"]),
                                      visible=self.show_airfoil_in.value)
            h["airfoil_ref"] = sc.add_glb("/mode_airfoil", unlit_glb(self.meshes["airfoil"]),
                                          position=tuple(MODE_OFFSET), visible=self.show_mode_in.value)
            Jg = an.field_rings(VIEW_RADIUS)
            h["grid"] = sc.add_line_segments("/grid", grid_segments_near(g, Jg), colors=(90, 90, 90), thickness=0.6,
                                             thickness_units="screen", visible=self.show_grid_in.value)
            vis = self.show_sonic_in.value
            if sonic.shape[0]:
                h["sonic"] = sc.add_line_segments("/sonic", sonic, colors=(0, 0, 0), thickness=2.0,
                                                  thickness_units="screen", visible=vis)
            elif "sonic" in h:
                h.pop("sonic").remove()
            if ticks:
                h["shocks"] = sc.add_line_segments("/shocks", np.array(ticks, np.float32), colors=(255, 127, 14),
                                                   thickness=4.0, thickness_units="screen", visible=vis)
            elif "shocks" in h:
                h.pop("shocks").remove()
            h["mach_label"] = sc.add_label("/labels/mach", f"local Mach number, {an.spec.describe()}",
                                           position=(-0.45, 0.62, 0.0))
            h["mode_label"] = sc.add_label("/labels/mode", "eigenmode: height and colour = Re(mode e^(j phase))",
                                           position=tuple(MODE_OFFSET + np.array([-0.6, MODE_RADIUS + 0.1, 0.0])))
        self.legend_html.content = mach_legend_html(top, mlo, mhi, len(shocks))

    def top_view(self, margin: float = 1.15) -> tuple:
        """The top view's camera (position, look_at, up): straight down on the middle of the Mach field and the
        eigenmode surface beside it, high enough that both fit across a square canvas (viser's vertical field of view
        FOV_DEG; the wider canvas of a landscape window shows more) with ``margin``; app.TOP_VIEW before a case."""
        xs = [m.vertices[:, 0] for k, m in self.meshes.items() if k in ("mach", "mode") and m is not None]
        ys = [m.vertices[:, 1] for k, m in self.meshes.items() if k in ("mach", "mode") and m is not None]
        if not xs:
            return TOP_VIEW
        x0, x1 = float(min(v.min() for v in xs)), float(max(v.max() for v in xs))
        y0, y1 = float(min(v.min() for v in ys)), float(max(v.max() for v in ys))
        half = margin * max(x1 - x0, y1 - y0) / 2
        height = half / math.tan(math.radians(FOV_DEG) / 2)
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        return (cx, cy, height), (cx, cy, 0.0), (0.0, 1.0, 0.0)

    def _set_visible(self, name: str, visible: bool):
        keys = {"mode": ("mode", "airfoil_ref"), "sonic": ("sonic", "shocks"),
                "airfoil": ("airfoil", "airfoil_rest")}.get(name, (name,))
        with self._scene_lock:
            for key in keys:
                h = self.scene_handles.get(key)
                if h is not None:
                    h.visible = bool(visible)

    def mode_mesh(self, phase: float = 0.0):
        """The selected eigenmode as a trimesh surface at this phase: height and colour from Re(mode e^{j phase}),
        on the grid within MODE_RADIUS chords of mid-chord, beside the Mach field (MODE_OFFSET)."""
        view, an = self.view, self.analysis
        if view is None or an is None or view.mode_fields.shape[-1] == 0:
            return None
        try:
            k = int(self.mode_in.value.split(":")[0].split()[-1])
        except ValueError:
            k = 0
        k = min(k, view.mode_fields.shape[-1] - 1)
        J = an.field_rings(MODE_RADIUS)
        F = view.mode_fields[:, :J, k]
        amax = float(np.abs(F).max()) or 1.0
        re = np.real(F * np.exp(1j * phase)) / amax
        z = 0.25 * float(self.amplitude_in.value) * re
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
        """The animation loop: frames only while a browser is connected and something animates; otherwise the
        thread sleeps on an event (no wake-ups with no browser)."""
        dt = 1.0 / self.FPS
        while not self._stopped.is_set():
            self._clients.wait()
            if self._stopped.wait(dt):
                return
            if not self.animate_in.value or self.view is None or not self.server.get_clients():
                continue
            self._phase = (self._phase + 2 * math.pi / self.PHASE_STEPS) % (2 * math.pi)
            try:
                if self.show_mode_in.value:
                    self._update_mode()
                else:
                    self._update_airfoil()
            except Exception:  # never let the animation thread die silently
                log.exception("animation frame failed")


def grid_segments_near(grid, rings: int) -> np.ndarray:
    """The O-grid lines of the first ``rings`` node rings (the near field shown)."""
    return grid_segments(SimpleNamespace(x=grid.x[:, :rings], y=grid.y[:, :rings]))
