"""O-grid around an airfoil, and the blending function that moves it.

Normalisation: lengths in chords (leading edge at (0, 0), trailing edge at (1, 0)).

Index convention (used by every module that touches the grid):

* ``i = 0 .. ni-1`` runs counterclockwise around the airfoil, starting at the trailing edge, over the upper surface
  to the leading edge (``i = (ni-1)/2``) and back along the lower surface. Node line ``i = ni-1`` coincides with
  ``i = 0``: together they form the wake cut from the trailing edge to the outer boundary. Line ``i = 0`` is the
  upper side of the cut, ``i = ni-1`` the lower side.
* ``j = 0 .. nj-1`` runs outward, ``j = 0`` on the wall and ``j = nj-1`` on the outer circle.

The grid is built algebraically: each radial grid line is a cubic Hermite curve that leaves the wall along the wall
normal (near-orthogonal at the wall; the normal tangent length is capped at ``normal_length`` chords, which keeps the
lines from fanning away from the wake) and meets the outer circle radially; the wall end of the curve is the surface
point at parameter ``t`` (``x = (1 + cos t)/2``) and the far end is the point at polar angle ``t`` on the circle of
radius ``radius`` about the mid-chord. Along each line the nodes sit at exponentially stretched arc-length distances
from a first spacing ``wall_spacing`` at the wall (smooth geometric growth).
"""
from __future__ import annotations

import resource
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from .geometry import Airfoil, resample

__all__ = ["OGrid", "make_ogrid", "parse_grid", "blending", "GridError", "MAX_NODES", "memory_estimate"]


class GridError(ValueError):
    """Bad grid parameters; str(e) is one line naming the problem."""


MIN_NI, MIN_NJ = 17, 5
#: Most grid nodes accepted (1025x401 is 411 025): checked before anything is allocated, with the memory estimate.
MAX_NODES = 420_000
#: Peak memory of a solve per grid node (bytes) and of the interpreter with numpy and scipy: measured peak RSS of
#: ``eigenfoil response`` at one frequency (the sparse LU of the linearised system with the layer) was 114, 173 and
#: 404 MB on 65x25, 129x51 and 257x101, about 12 kB per node above 100 MB; 16 kB leaves room for the models.
BYTES_PER_NODE = 16_000
BASE_BYTES = 100_000_000


def memory_estimate(ni: int, nj: int) -> float:
    """The estimated peak memory (bytes) of a linearised solve on an ni x nj grid (BYTES_PER_NODE, BASE_BYTES)."""
    return BASE_BYTES + BYTES_PER_NODE * float(ni) * float(nj)


def available_memory() -> float | None:
    """The memory available to a new allocation (bytes): MemAvailable of /proc/meminfo, capped by RLIMIT_AS; None
    when neither is known."""
    found = []
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    found.append(float(line.split()[1]) * 1024)
                    break
    except OSError:
        pass
    try:
        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
        if soft != resource.RLIM_INFINITY:
            found.append(float(soft))
    except (ValueError, OSError):
        pass
    return min(found) if found else None


@dataclass(frozen=True)
class OGrid:
    """Node coordinates of the O-grid, ``x[i, j]``, ``y[i, j]`` (see the module docstring for the indices)."""

    x: np.ndarray
    y: np.ndarray
    t: np.ndarray  # surface parameter of each i line (t = 2 pi i / (ni - 1))
    radius: float
    airfoil: Airfoil = field(repr=False)

    @property
    def ni(self) -> int:
        """Number of node lines ni around the airfoil (i = ni-1 repeats i = 0, the cut)."""
        return self.x.shape[0]

    @property
    def nj(self) -> int:
        """Number of nodes nj along each radial line, wall (j = 0) to outer circle."""
        return self.x.shape[1]

    @property
    def shape(self) -> tuple[int, int]:
        """(ni, nj)."""
        return self.x.shape

    @property
    def n_nodes(self) -> int:
        """Distinct nodes (the lower side of the cut shares the unknowns of the upper side)."""
        return (self.ni - 1) * self.nj

    @property
    def node_ids(self) -> np.ndarray:
        """(ni, nj) array of distinct-node numbers; row ``ni-1`` repeats row 0 (the cut)."""
        ids = np.arange(self.n_nodes).reshape(self.ni - 1, self.nj)
        return np.vstack([ids, ids[:1]])

    @property
    def cut_sign(self) -> np.ndarray:
        """(ni, nj) array: -1 on the lower side of the cut (``i = ni-1``), 0 elsewhere.

        The potential there is ``Phi[node] + cut_sign * Gamma`` (``Gamma`` = upper minus lower potential on the cut).
        """
        s = np.zeros(self.shape)
        s[-1, :] = -1.0
        return s

    @property
    def elements(self) -> np.ndarray:
        """(ne, 4) grid indices (flat ``i * nj + j``) of the quadrilaterals, local order
        (i, j), (i+1, j), (i+1, j+1), (i, j+1); element number ``e = i * (nj-1) + j``."""
        ni, nj = self.shape
        i, j = np.meshgrid(np.arange(ni - 1), np.arange(nj - 1), indexing="ij")
        i, j = i.ravel(), j.ravel()
        return np.stack([i * nj + j, (i + 1) * nj + j, (i + 1) * nj + j + 1, i * nj + j + 1], axis=1)

    @property
    def trailing_edge_angle(self) -> float:
        """The airfoil's interior angle (degrees) at the trailing-edge point i = 0, between the first wall panels: the
        corner of the Kutta condition. A sharp edge's own angle on every grid; a blunt edge's base is closed at its
        midpoint by these panels, so their angle grows towards 180 deg with ni."""
        up = np.arctan2(self.y[1, 0] - self.y[0, 0], self.x[1, 0] - self.x[0, 0])
        low = np.arctan2(self.y[-2, 0] - self.y[0, 0], self.x[-2, 0] - self.x[0, 0])
        return float(360.0 - np.degrees(up - low))

    def quality(self) -> dict:
        """Minimum Jacobian ratio, maximum wall skew (degrees from orthogonal) and maximum radial stretching ratio."""
        dxi = np.diff(self.x, axis=0)[:, :-1], np.diff(self.y, axis=0)[:, :-1]
        deta = np.diff(self.x, axis=1)[:-1], np.diff(self.y, axis=1)[:-1]
        cross = dxi[0] * deta[1] - dxi[1] * deta[0]
        tx, ty = self.x[2:, 0] - self.x[:-2, 0], self.y[2:, 0] - self.y[:-2, 0]
        rx, ry = self.x[1:-1, 1] - self.x[1:-1, 0], self.y[1:-1, 1] - self.y[1:-1, 0]
        cosang = (tx * rx + ty * ry) / np.hypot(tx, ty) / np.hypot(rx, ry)
        dr = np.hypot(np.diff(self.x, axis=1), np.diff(self.y, axis=1))
        return {
            "all_cells_valid": bool(np.all(cross < 0) or np.all(cross > 0)),
            "max_wall_skew_deg": float(np.degrees(np.max(np.abs(np.arcsin(np.clip(cosang, -1, 1)))))),
            "max_stretch": float(np.max(dr[:, 1:] / dr[:, :-1])),
            "first_spacing": float(np.median(dr[:, 0])),
        }


def parse_grid(text: str) -> tuple[int, int]:
    """'129x51' -> (129, 51), with a one-line GridError for anything else."""
    try:
        a, b = text.lower().split("x")
        ni, nj = int(a), int(b)
    except ValueError:
        raise GridError(f"grid must look like 129x51 (nodes around x nodes outward), got {text!r}") from None
    check_grid_size(ni, nj)
    return ni, nj


def check_grid_size(ni: int, nj: int) -> None:
    """Raise GridError unless ni >= MIN_NI, nj >= MIN_NJ and ni is odd."""
    if ni < MIN_NI or nj < MIN_NJ:
        raise GridError(f"grid {ni}x{nj} is too small: need at least {MIN_NI} nodes around and {MIN_NJ} outward")
    if (ni - 1) % 2:
        raise GridError(f"grid {ni}x{nj}: the number of nodes around must be odd (129, 257, ...)")
    nodes = ni * nj
    need = memory_estimate(ni, nj)
    if nodes > MAX_NODES:
        raise GridError(f"grid {ni}x{nj} has {nodes:,} nodes, more than {MAX_NODES:,} (1025x401 is 411,025; a solve "
                        f"on it would need about {need / 1e9:.3g} GB)")
    have = available_memory()
    if have is not None and need > have:
        raise GridError(f"grid {ni}x{nj} ({nodes:,} nodes) needs about {need / 1e9:.2g} GB of memory, more than the "
                        f"{have / 1e9:.2g} GB available; use a coarser --grid")


def make_ogrid(
    airfoil: Airfoil,
    ni: int = 129,
    nj: int = 51,
    radius: float = 10.0,
    wall_spacing: float | None = None,
    normal_length: float = 1.5,
) -> OGrid:
    """Build the O-grid. ``wall_spacing`` (chords) defaults to ``0.25 / (nj - 1)``, which halves on refinement;
    ``normal_length`` (chords) caps the wall-normal tangent of the Hermite lines."""
    check_grid_size(ni, nj)
    if not np.isfinite(radius) or radius < 2.0:
        raise GridError(f"outer radius must be a finite number of chords >= 2, got {radius}")
    h0 = 0.25 / (nj - 1) if wall_spacing is None else float(wall_spacing)
    if not (0 < h0 < radius / (nj - 1)):
        raise GridError(f"wall spacing {h0} must be positive and below radius/(nj-1)")

    xw, yw, t = resample(airfoil, ni - 1)
    xw, yw, t = np.append(xw, xw[0]), np.append(yw, yw[0]), np.append(t, 2 * np.pi)

    # Outward wall normal: counterclockwise contour, normal = (dy, -dx) of the central difference.
    tx = np.roll(xw[:-1], -1) - np.roll(xw[:-1], 1)
    ty = np.roll(yw[:-1], -1) - np.roll(yw[:-1], 1)
    tx, ty = np.append(tx, tx[0]), np.append(ty, ty[0])
    nrm = np.hypot(tx, ty)
    nx, ny = ty / nrm, -tx / nrm

    xo, yo = 0.5 + radius * np.cos(t), radius * np.sin(t)
    rx, ry = np.cos(t), np.sin(t)
    length = np.hypot(xo - xw, yo - yw)
    L0 = np.minimum(length, normal_length)[:, None]
    L1 = length[:, None]

    # Sample each Hermite line finely, then place the nodes at exponentially stretched arc-length distances
    # d_j = ell (exp(beta eta_j) - 1) / (exp(beta) - 1), beta per line such that d_1 = h0.
    sf = np.linspace(0.0, 1.0, 4001)[None, :]
    h00, h01 = 2 * sf**3 - 3 * sf**2 + 1, -2 * sf**3 + 3 * sf**2
    h10, h11 = sf**3 - 2 * sf**2 + sf, sf**3 - sf**2
    xf = h00 * xw[:, None] + h01 * xo[:, None] + h10 * L0 * nx[:, None] + h11 * L1 * rx[:, None]
    yf = h00 * yw[:, None] + h01 * yo[:, None] + h10 * L0 * ny[:, None] + h11 * L1 * ry[:, None]
    ell = np.concatenate([np.zeros((ni, 1)), np.cumsum(np.hypot(np.diff(xf, axis=1), np.diff(yf, axis=1)), axis=1)], axis=1)
    eta = np.linspace(0.0, 1.0, nj)
    x = np.empty((ni, nj))
    y = np.empty((ni, nj))
    for i in range(ni):  # 129 lines, once per grid
        total = ell[i, -1]
        s1 = h0 / total
        beta = brentq(lambda b: np.expm1(b / (nj - 1)) / np.expm1(b) - s1, 1e-9, 300.0) if s1 < 1 / (nj - 1) else 1e-9
        d = total * np.expm1(beta * eta) / np.expm1(beta)
        x[i] = np.interp(d, ell[i], xf[i])
        y[i] = np.interp(d, ell[i], yf[i])
    x[-1], y[-1] = x[0], y[0]
    grid = OGrid(x=x, y=y, t=t, radius=float(radius), airfoil=airfoil)
    if not grid.quality()["all_cells_valid"]:
        raise GridError(f"the {ni}x{nj} grid around {airfoil.name} has folded cells: its wall-normal lines cross "
                        "where the contour turns sharply (a bump, notch or kink in the coordinates); smooth the "
                        "contour (finer grids resolve such a feature and fold more; --radius does not help)")
    return grid


def blending(grid: OGrid, inner: float = 1.0, outer: float | None = None) -> np.ndarray:
    """Weight b[i, j] of the airfoil motion carried by each node of the moving (strained) grid.

    b = 1 (rigid with the airfoil) within ``inner`` chords of the wall, b = 0 (fixed) beyond ``outer`` chords
    (default 0.6 x the outer radius), and a C1 cubic ``1 - 3 r^2 + 2 r^3`` in between, ``r`` the normalised distance
    from the wall measured along the radial grid line. The grid displacement of a rigid motion d(x) is b d(x).
    """
    outer = 0.6 * grid.radius if outer is None else outer
    d = np.hypot(grid.x - grid.x[:, :1], grid.y - grid.y[:, :1])
    r = np.clip((d - inner) / (outer - inner), 0.0, 1.0)
    return 1.0 - 3.0 * r**2 + 2.0 * r**3
