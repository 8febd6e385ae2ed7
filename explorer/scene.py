"""What the browser explorer and the Rerun recordings draw alike: the colour scales (one Mach scale everywhere) and
the meshes of the grid, the airfoil and the fields on it (trimesh, GLB for viser).

Colours: the local Mach number is diverging at the sonic value, blue (M = 0) -> white (M = 1) -> red (M = hi, at
least 1.2), so the supersonic region reads at a glance; signed fields (eigenmode shapes) are blue (negative) -> white
-> red (positive); reduced velocity is a viridis-like ramp. Lengths in chords; the airfoil's leading edge at (0, 0).
"""
from __future__ import annotations

import json
import math
import struct

import numpy as np

__all__ = ["mach_range", "mach_colours", "diverging_colours", "sequential_colours", "colormap", "srgb_to_linear",
           "mach_gradient_css", "grid_triangles", "grid_vertices", "grid_mesh", "airfoil_mesh", "unlit_glb",
           "grid_segments", "airfoil_pose", "contour_segments", "wall_sides", "mach_legend_html"]

# Colour scales (stated in the info panel and drawn as a colour bar)
_BLUE, _WHITE, _RED = np.array([59, 76, 192.0]), np.array([242, 242, 242.0]), np.array([180, 4, 38.0])
_VIRIDIS = np.array([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]], float)



def _ramp(t, anchors) -> np.ndarray:
    """Piecewise-linear colour ramp through the anchors for t in [0, 1]: (..., 3) uint8."""
    t = np.clip(np.nan_to_num(np.asarray(t, float), nan=0.0), 0.0, 1.0)
    x = np.linspace(0.0, 1.0, len(anchors))
    rgb = np.stack([np.interp(t, x, anchors[:, c]) for c in range(3)], axis=-1)
    return np.round(rgb).astype(np.uint8)


def mach_range(max_mach: float) -> tuple[float, float]:
    """The colour range of the Mach field: 0 to max(1.2, max Mach rounded up to 0.1)."""
    return 0.0, max(1.2, math.ceil(10.0 * float(max_mach) - 1e-9) / 10.0)


def mach_colours(m, hi: float) -> np.ndarray:
    """Diverging at the sonic value: blue (M = 0) -> white (M = 1) -> red (M = hi)."""
    m = np.asarray(m, float)
    lo_t = np.clip(m, 0.0, 1.0)
    hi_t = np.clip((m - 1.0) / max(hi - 1.0, 1e-12), 0.0, 1.0)
    sub = _BLUE + (_WHITE - _BLUE) * lo_t[..., None]
    sup = _WHITE + (_RED - _WHITE) * hi_t[..., None]
    return np.round(np.where((m <= 1.0)[..., None], sub, sup)).astype(np.uint8)


def diverging_colours(v, scale: float) -> np.ndarray:
    """Blue (-scale) -> white (0) -> red (+scale)."""
    t = np.clip(np.asarray(v, float) / (scale if scale > 0 else 1.0), -1.0, 1.0)
    neg = _WHITE + (_BLUE - _WHITE) * (-np.minimum(t, 0.0))[..., None]
    pos = _WHITE + (_RED - _WHITE) * np.maximum(t, 0.0)[..., None]
    return np.round(np.where((t < 0)[..., None], neg, pos)).astype(np.uint8)


def sequential_colours(v, lo: float, hi: float) -> np.ndarray:
    """Viridis-like ramp over [lo, hi] (used for reduced velocity)."""
    return _ramp((np.asarray(v, float) - lo) / (hi - lo if hi > lo else 1.0), _VIRIDIS)


def grid_triangles(grid) -> np.ndarray:
    """The grid's quadrilaterals as triangles (2 ne, 3), node numbers of the (ni, nj) arrays raveled row-major."""
    q = grid.elements
    return np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]]).astype(np.uint32)


def grid_vertices(grid) -> np.ndarray:
    """The grid's nodes as 3-D vertices (ni nj, 3) at z = 0, raveled row-major."""
    return np.stack([grid.x.ravel(), grid.y.ravel(), np.zeros(grid.x.size)], axis=1)



def mach_gradient_css(hi: float, stops: int = 13) -> str:
    """The Mach colour scale from 0 to ``hi`` as a CSS linear-gradient (the legend of the browser's Mach field)."""
    cols = mach_colours(np.linspace(0.0, hi, stops), hi)
    return "linear-gradient(to right, " + ", ".join(f"rgb({r},{g},{b})" for r, g, b in cols) + ")"


_VIRIDIS_10 = np.array([(68, 1, 84), (72, 40, 120), (62, 74, 137), (49, 104, 142), (38, 130, 142), (31, 158, 137),
                     (53, 183, 121), (109, 205, 89), (180, 222, 44), (253, 231, 37)], float) / 255


_DIVERGING = np.array([(33, 102, 172), (103, 169, 207), (209, 229, 240), (247, 247, 247), (253, 219, 199),
                       (239, 138, 98), (178, 24, 43)], float) / 255


def colormap(t, table=_VIRIDIS_10) -> np.ndarray:
    """sRGB colours in [0, 1] (..., 3) for t in [0, 1]."""
    t = np.clip(np.nan_to_num(np.asarray(t, float)), 0.0, 1.0)
    x = np.linspace(0.0, 1.0, len(table))
    return np.stack([np.interp(t, x, table[:, c]) for c in range(3)], axis=-1)


def srgb_to_linear(c):
    """sRGB colour components in [0, 1] as linear ones (glTF vertex colours are linear)."""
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


def airfoil_mesh(grid, z=0.0, colour=(40, 40, 40)):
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
    col = np.tile(np.array([*colour, 255], np.uint8), (2 * m, 1))
    return trimesh.Trimesh(vertices=v, faces=faces, vertex_colors=col, process=False)


def unlit_glb(mesh) -> bytes:
    """GLB of a trimesh with an unlit, double-sided material (three.js would light a material-less GLB as metal).

    Vertex colours are sRGB; glTF vertex colours are linear, so they are linearised here."""
    import trimesh

    m = mesh.copy()
    vc = np.asarray(m.visual.vertex_colors, float) / 255
    vc[:, :3] = srgb_to_linear(vc[:, :3])
    m.visual = trimesh.visual.ColorVisuals(m, vertex_colors=(vc * 255).round().astype(np.uint8))
    glb = m.export(file_type="glb")
    return _patch_glb_unlit(glb)


def _patch_glb_unlit(glb: bytes) -> bytes:
    """The GLB with one unlit (KHR_materials_unlit), double-sided material on every primitive."""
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
    """The quaternion (w, x, y, z) of a rotation by ``angle`` about z."""
    return (math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))


def airfoil_pose(h: float, alpha: float, axis: float):
    """(wxyz, position) of the airfoil for a plunge h/c (positive down) and a pitch alpha (rad, nose-up) about
    (axis, 0). Nose-up with the flow along +x is a clockwise rotation in the x-y plane: angle -alpha about z."""
    th = -alpha
    c, s = math.cos(th), math.sin(th)
    px = axis - (c * axis)
    py = -(s * axis)
    return _quat_z(th), (px, py - h, 0.0)



def contour_segments(x, y, f, level: float, z: float = 0.0) -> np.ndarray:
    """Line segments (N, 2, 3) of the contour f = level on an (ni, nj) structured patch (marching squares: on each
    quadrilateral the crossings of its edges, found by linear interpolation, joined in pairs). The sonic line is
    contour_segments(x, y, node_mach, 1.0)."""
    x, y, f = (np.asarray(a, float) for a in (x, y, f))
    P = np.stack([x, y], axis=-1)
    corners = [(slice(None, -1), slice(None, -1)), (slice(1, None), slice(None, -1)),
               (slice(1, None), slice(1, None)), (slice(None, -1), slice(1, None))]
    fv = [f[c] - level for c in corners]
    pv = [P[c] for c in corners]
    pts, hit = [], []
    for e in range(4):
        f0, f1, p0, p1 = fv[e], fv[(e + 1) % 4], pv[e], pv[(e + 1) % 4]
        cross = (f0 > 0) != (f1 > 0)
        t = np.where(cross, f0 / np.where(cross, f0 - f1, 1.0), 0.0)
        pts.append((p0 + t[..., None] * (p1 - p0)).reshape(-1, 2))
        hit.append(cross.ravel())
    pts, hit = np.stack(pts, axis=1), np.stack(hit, axis=1)  # (cells, 4, 2), (cells, 4)
    n = hit.sum(axis=1)
    segs = []
    two = np.flatnonzero(n == 2)
    if two.size:
        order = np.argsort(~hit[two], axis=1, kind="stable")[:, :2]
        segs.append(np.take_along_axis(pts[two], order[..., None], axis=1))
    four = np.flatnonzero(n == 4)
    if four.size:
        segs += [pts[four][:, [0, 1]], pts[four][:, [2, 3]]]
    if not segs:
        return np.zeros((0, 2, 3), np.float32)
    s2 = np.concatenate(segs)
    return np.concatenate([s2, np.full(s2.shape[:2] + (1,), z)], axis=-1).astype(np.float32)


def wall_sides(grid) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The airfoil surface from the grid's wall ring: {'upper': (x, y), 'lower': (x, y)}, x increasing."""
    x, y = grid.x[:, 0], grid.y[:, 0]
    ni = x.shape[0]
    mid = (ni - 1) // 2
    out = {}
    for side, idx in (("upper", np.arange(0, mid + 1)), ("lower", np.arange(mid, ni))):
        xs, ys = x[idx], y[idx]
        if np.mean(ys) < 0 and side == "upper" or np.mean(ys) > 0 and side == "lower":
            idx = np.arange(mid, ni) if side == "upper" else np.arange(0, mid + 1)
            xs, ys = x[idx], y[idx]
        o = np.argsort(xs)
        out[side] = (xs[o], ys[o])
    return out


def mach_legend_html(top: float, lo: float, hi: float, shocks: int) -> str:
    """The legend of the browser's Mach field: the colour bar from 0 to ``top`` (the recordings' scale, white at the
    sonic value) with its ticks, the range on screen, and what the lines drawn mean."""
    ticks = [t for t in np.arange(0.0, top + 1e-9, 0.2)]
    labels = "".join(f"<span style='position:absolute;left:{100 * t / top:.1f}%;transform:translateX(-50%)'>"
                     f"{t:.1f}</span>" for t in ticks)
    return ("<div style='font-size:11px;line-height:1.3'>"
            "<div><b>Local Mach number</b> (blue 0, white sonic M = 1, red supersonic)</div>"
            f"<div style='height:12px;background:{mach_gradient_css(top)};margin:2px 6px'></div>"
            f"<div style='position:relative;height:14px;margin:0 6px'>{labels}</div>"
            f"<div>on screen: M = {lo:.3f} to {hi:.3f}</div>"
            "<div>black line: sonic line (M = 1); " + (f"orange ticks: the {shocks} shock(s)" if shocks else
                                                       "no shock") + "</div>"
            "<div>eigenmode surface (right): height and colour Re(mode e<sup>j phase</sup>), blue negative, "
            "red positive</div></div>")
