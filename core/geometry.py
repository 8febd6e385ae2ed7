"""Airfoil geometry: NACA 4-digit sections, coordinate files, smooth surface evaluation.

Normalisation used throughout (lengths in chords): the leading edge (LE) is at
(0, 0) and the trailing-edge (TE) midpoint -- the midpoint of the first and last
contour points -- is at (1, 0), so the chord is 1. Contours are stored in Selig
order (counter-clockwise): TE upper -> upper surface -> LE -> lower surface -> TE
lower. For coordinate files the LE is the contour point farthest from the TE
midpoint; NACA 4-digit sections keep the standard NACA chord line (see
:func:`naca4`).

The surface is parametrised by t in [0, 2*pi] with x = 0.5*(1 + cos t) = cos^2(t/2)
on both sides: t in [0, pi] is the upper surface (t = 0 TE upper corner, t = pi
LE) and t in [pi, 2*pi] the lower surface (t = 2*pi TE lower corner). Uniform
steps in t therefore give cosine spacing in x, clustered at both LE and TE.
"""

from __future__ import annotations

import math
import os
import re
import stat
import warnings
from dataclasses import dataclass
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from .conventions import Note

__all__ = [
    "AirfoilError",
    "Airfoil",
    "Naca4Airfoil",
    "naca4",
    "read_coordinates",
    "load_airfoil",
    "resample",
]

#: Fewest contour points accepted from a file (and by :class:`Airfoil`).
MIN_POINTS = 10
#: Largest coordinate file read (bytes): a Selig file of 5000 points is about 150 kB; anything bigger is not one, and
#: is refused before it is read (a device such as /dev/zero, or a FIFO, is refused as not a regular file).
MAX_FILE_BYTES = 2_000_000
#: Most contour points accepted from a file: the self-intersection check compares every pair of segments.
MAX_POINTS = 5000
#: A file whose chord line is turned by more than this (degrees) from the x axis is turned onto it with a note
#: (core.conventions.Note): --alpha is then measured from the file's chord line, not from its x axis.
ROTATION_NOTE_DEG = 0.5
#: Tolerance (in chords) on the normalisation checked by :class:`Airfoil`.
_NORM_TOL = 1e-9
_TWO_PI = 2.0 * math.pi

MBBA3_MISSING = (
    "MBB A3 ordinates (AGARD AR-138) are not bundled: their published table was not found; "
    "supply it as a Selig or Lednicer coordinate file: --airfoil path/to/mbba3.dat"
)


class AirfoilError(ValueError):
    """Bad airfoil input; str(e) is one line naming the problem."""


def _check_t(t) -> np.ndarray:
    """Return t as a float array, validated to lie in [0, 2*pi] (1e-12 slack, then clipped)."""
    t = np.asarray(t, dtype=float)
    if not np.all(np.isfinite(t)):
        raise AirfoilError("surface parameter t contains non-finite values")
    if np.any(t < -1e-12) or np.any(t > _TWO_PI + 1e-12):
        raise AirfoilError(
            f"surface parameter t must lie in [0, 2*pi], got range "
            f"[{t.min():.6g}, {t.max():.6g}]"
        )
    return np.clip(t, 0.0, _TWO_PI)


# --------------------------------------------------------------------------- #
# Airfoil
# --------------------------------------------------------------------------- #


@dataclass(frozen=True, eq=False)
class Airfoil:
    """A closed airfoil contour in normalised coordinates (lengths in chords).

    ``x``, ``y`` run in Selig order: TE upper -> upper surface -> LE -> lower
    surface -> TE lower. They are normalised: the LE (for coordinate files the
    point farthest from the TE midpoint) is at (0, 0) and the TE midpoint (the
    midpoint of the first and last points) is at (1, 0). For a closed TE the
    first and last points coincide at (1, 0); for an open TE they are the two
    TE corners. The arrays are stored as read-only float64 copies.

    Instances compare by identity (``eq=False``), since the fields are arrays.
    Build them with :func:`naca4`, :func:`read_coordinates` or
    :func:`load_airfoil` rather than directly.
    """

    name: str
    x: np.ndarray
    y: np.ndarray

    def __post_init__(self) -> None:
        x = np.array(self.x, dtype=float)
        y = np.array(self.y, dtype=float)
        if x.ndim != 1 or x.shape != y.shape:
            raise AirfoilError(
                f"airfoil {self.name!r}: x and y must be 1-D arrays of equal length, "
                f"got shapes {np.shape(self.x)} and {np.shape(self.y)}"
            )
        if x.size < MIN_POINTS:
            raise AirfoilError(
                f"airfoil {self.name!r}: only {x.size} points (at least {MIN_POINTS} needed)"
            )
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise AirfoilError(f"airfoil {self.name!r}: non-finite coordinates")
        mid = 0.5 * np.array([x[0] + x[-1], y[0] + y[-1]])
        if np.hypot(mid[0] - 1.0, mid[1]) > _NORM_TOL or np.min(np.hypot(x, y)) > _NORM_TOL:
            raise AirfoilError(
                f"airfoil {self.name!r}: coordinates are not normalised (need a contour point "
                f"at (0,0) and the TE midpoint at (1,0), TE midpoint is "
                f"({mid[0]:.6g},{mid[1]:.6g})); use read_coordinates to normalise"
            )
        x.setflags(write=False)
        y.setflags(write=False)
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "y", y)

    @property
    def te_thickness(self) -> float:
        """Trailing-edge base thickness in chords: distance between first and last point."""
        return float(np.hypot(self.x[0] - self.x[-1], self.y[0] - self.y[-1]))

    @cached_property
    def le_index(self) -> int:
        """Index of the leading-edge point (the contour point at (0, 0))."""
        return int(np.argmin(np.hypot(self.x, self.y)))

    @cached_property
    def _spline(self) -> "_ContourSpline":
        return _ContourSpline(self.x, self.y, self.le_index, self.name)

    def surface(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Evaluate the smooth surface at parameter ``t`` in [0, 2*pi] (chords).

        x = 0.5*(1 + cos t) on both sides; t in [0, pi] is the upper surface
        (t = 0 TE upper, t = pi LE at (0, 0)), t in [pi, 2*pi] the lower surface
        (t = 2*pi TE lower). For an open TE, t = 0 and t = 2*pi are the two TE
        corners; if a corner does not lie exactly at x = 1 (TE base not normal
        to the chord) the cosine law on that side is scaled so that t = 0
        (resp. 2*pi) lands on the corner, i.e. x = x_corner * 0.5*(1 + cos t).

        The interpolant is a cubic spline (not-a-knot) of x(s) and y(s) over
        the cumulative chord length s of the whole contour, which is smooth
        through a round LE; x(s) is inverted on each side by bisection, so the
        input points are reproduced to rounding error.

        Returns arrays (x, y) with the shape of ``t``.
        """
        return self._spline(_check_t(t))


class _ContourSpline:
    """Chord-length cubic spline of a normalised contour, inverted in x on each side."""

    _BISECTIONS = 64

    def __init__(self, x: np.ndarray, y: np.ndarray, i_le: int, name: str) -> None:
        s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))))
        self.cx = CubicSpline(s, x)
        self.cy = CubicSpline(s, y)
        # Each side as (x, s) arrays ordered LE -> TE, x increasing.
        self.sides = (
            (x[i_le::-1], s[i_le::-1]),  # upper: s decreases from s_LE to 0
            (x[i_le:], s[i_le:]),  # lower: s increases from s_LE to s_end
        )
        for label, (xs, _) in zip(("upper", "lower"), self.sides):
            bad = np.flatnonzero(np.diff(xs) <= 0.0)
            if xs.size < 2 or bad.size:
                where = f" near x={xs[bad[0]]:.6g}" if bad.size else ""
                raise AirfoilError(
                    f"airfoil {name!r}: x is not strictly increasing from LE to TE along the "
                    f"{label} surface{where}; each surface must be single-valued in x"
                )

    def _invert(self, side: int, target: np.ndarray) -> np.ndarray:
        """Spline parameter s on one side where x(s) = target (target within the side's x range)."""
        xs, ss = self.sides[side]
        j = np.clip(np.searchsorted(xs, target, side="right"), 1, xs.size - 1)
        lo, hi = ss[j - 1].copy(), ss[j].copy()  # x(lo) <= target <= x(hi)
        exact = xs[j - 1] == target
        for _ in range(self._BISECTIONS):
            mid = 0.5 * (lo + hi)
            below = self.cx(mid) <= target
            lo = np.where(below, mid, lo)
            hi = np.where(below, hi, mid)
        return np.where(exact, ss[j - 1], 0.5 * (lo + hi))

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        shape = t.shape
        t = t.ravel()
        upper = t <= math.pi
        s = np.empty_like(t)
        for side, mask in ((0, upper), (1, ~upper)):
            if mask.any():
                x_te = self.sides[side][0][-1]  # x of this side's TE corner
                # x_te * cos^2(t/2), written so that it is exactly 0 at t = pi
                target = np.minimum(x_te * np.sin(0.5 * (math.pi - t[mask])) ** 2, x_te)
                s[mask] = self._invert(side, target)
        return self.cx(s).reshape(shape), self.cy(s).reshape(shape)


# --------------------------------------------------------------------------- #
# NACA 4-digit
# --------------------------------------------------------------------------- #

_NACA_A = (0.2969, -0.1260, -0.3516, 0.2843)
_NACA_A4_OPEN = -0.1015
_NACA_A4_CLOSED = -0.1036


def _naca4_surface(m: float, p: float, thickness: float, closed_te: bool, t: np.ndarray):
    """NACA 4-digit surface (x, y) at validated parameter t; mean-line station cos^2(t/2)."""
    # cos(t/2) written as sin((pi - t)/2): exactly 0 at the LE and accurate near it.
    half = np.sin(0.5 * (math.pi - t))  # = +/- sqrt(xc): + on the upper side, - on the lower
    sqx = np.abs(half)
    xc = half * half
    a0, a1, a2, a3 = _NACA_A
    a4 = _NACA_A4_CLOSED if closed_te else _NACA_A4_OPEN
    yt = 5.0 * thickness * (a0 * sqx + xc * (a1 + xc * (a2 + xc * (a3 + xc * a4))))
    if m > 0.0:
        fore = xc < p
        scale = np.where(fore, m / p**2, m / (1.0 - p) ** 2)
        yc = scale * np.where(fore, 2.0 * p * xc - xc**2, 1.0 - 2.0 * p + 2.0 * p * xc - xc**2)
        theta = np.arctan(2.0 * scale * (p - xc))
    else:
        yc = np.zeros_like(xc)
        theta = np.zeros_like(xc)
    sign = np.where(t <= math.pi, 1.0, -1.0)
    return xc - sign * yt * np.sin(theta), yc + sign * yt * np.cos(theta)


@dataclass(frozen=True, eq=False)
class Naca4Airfoil(Airfoil):
    """NACA 4-digit section whose :meth:`surface` evaluates the exact formula.

    ``code`` is the 4-digit string ("2412": max camber 2 %c at 40 %c, 12 %c
    thick). Lengths in chords, standard NACA chord line: mean-line nose at
    (0, 0), TE midpoint at (1, 0).
    """

    code: str
    closed_te: bool

    @property
    def max_camber(self) -> float:
        """Maximum camber m in chords."""
        return int(self.code[0]) / 100.0

    @property
    def camber_position(self) -> float:
        """Chordwise position p of maximum camber in chords."""
        return int(self.code[1]) / 10.0

    @property
    def thickness(self) -> float:
        """Maximum thickness in chords."""
        return int(self.code[2:]) / 100.0

    def surface(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Exact NACA 4-digit surface at parameter ``t`` in [0, 2*pi] (chords).

        The mean-line station is xc = 0.5*(1 + cos t); t in [0, pi] is the
        upper surface (t = 0 TE, t = pi LE), t in [pi, 2*pi] the lower one.
        The thickness yt(xc) is applied normal to the mean line:
        x = xc -/+ yt sin(theta), y = yc +/- yt cos(theta). For symmetric
        sections x = 0.5*(1 + cos t) exactly; for cambered ones x differs by
        yt sin(theta) (the upper surface reaches slightly ahead of x = 0 near
        the nose), which keeps the parametrisation smooth through the LE.
        """
        return _naca4_surface(
            self.max_camber, self.camber_position, self.thickness, self.closed_te, _check_t(t)
        )


def naca4(code: str, closed_te: bool = False, n: int = 241) -> Naca4Airfoil:
    """NACA 4-digit section from the standard formula (lengths in chords).

    Thickness yt = 5 t (0.2969 sqrt(x) - 0.1260 x - 0.3516 x^2 + 0.2843 x^3
    - 0.1015 x^4), with -0.1036 for the last coefficient when ``closed_te``
    (zero TE thickness), applied normal to the standard two-arc mean line.
    The chord is the standard NACA chord line: mean-line nose at (0, 0) and TE
    at (1, 0), so angles of attack refer to the usual NACA chord. For
    symmetric sections (0012 ...) the nose is also the point farthest from the
    TE midpoint, as for coordinate files; for cambered ones that point lies
    ~1e-4 chord away, so a file of the same coordinates read back through
    :func:`read_coordinates` is rotated by ~0.1 degree with respect to this.

    ``n`` (odd, >= 11) contour points are stored, cosine-spaced (uniform in t,
    the LE included), but :meth:`Naca4Airfoil.surface` evaluates the formula
    exactly. ``code`` is four digits, e.g. "0012" or "2412"; the name is
    e.g. "NACA 0012" (with " (closed TE)" appended when ``closed_te``).
    """
    code = str(code).strip()
    if not re.fullmatch(r"\d{4}", code):
        raise AirfoilError(f"bad NACA 4-digit code {code!r}: expected four digits such as '0012'")
    if int(code[2:]) == 0:
        raise AirfoilError(f"bad NACA 4-digit code {code!r}: zero thickness")
    if int(code[0]) > 0 and int(code[1]) == 0:
        raise AirfoilError(
            f"bad NACA 4-digit code {code!r}: nonzero camber needs a camber position 1-9"
        )
    if not isinstance(n, (int, np.integer)) or n < 11 or n % 2 == 0:
        raise AirfoilError(f"naca4: n must be an odd integer >= 11 (LE included), got {n!r}")
    name = f"NACA {code}" + (" (closed TE)" if closed_te else "")
    t = np.linspace(0.0, _TWO_PI, int(n))
    t[(n - 1) // 2] = math.pi
    m, p, thickness = int(code[0]) / 100.0, int(code[1]) / 10.0, int(code[2:]) / 100.0
    x, y = _naca4_surface(m, p, thickness, bool(closed_te), t)
    return Naca4Airfoil(name=name, x=x, y=y, code=code, closed_te=bool(closed_te))


# --------------------------------------------------------------------------- #
# Coordinate files
# --------------------------------------------------------------------------- #


def _parse_pair(line: str) -> tuple[float, float] | None:
    """Two floats from a whitespace/comma separated line, or None."""
    parts = line.replace(",", " ").split()
    if len(parts) != 2:
        return None
    try:
        return float(parts[0]), float(parts[1])
    except ValueError:
        return None


def _read_text(path: Path) -> str:
    """The text of a coordinate file, checked before it is read: a regular file (not a directory, a device such as
    /dev/zero or a FIFO, which would block or never end) of at most MAX_FILE_BYTES, read with that cap; AirfoilError
    (one line) otherwise."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise AirfoilError(f"{path}: airfoil file not found") from None
    except OSError as exc:
        raise AirfoilError(f"{path}: cannot read airfoil file ({exc.strerror or exc})") from None
    if stat.S_ISDIR(info.st_mode):
        raise AirfoilError(f"{path}: is a directory, not an airfoil file")
    if not stat.S_ISREG(info.st_mode):
        kind = ("a FIFO" if stat.S_ISFIFO(info.st_mode) else "a device" if stat.S_ISCHR(info.st_mode)
                or stat.S_ISBLK(info.st_mode) else "a socket" if stat.S_ISSOCK(info.st_mode) else "not a file")
        raise AirfoilError(f"{path}: {kind}, not a regular airfoil file")
    if info.st_size > MAX_FILE_BYTES:
        raise AirfoilError(f"{path}: {info.st_size / 1e6:.1f} MB, larger than any coordinate file (at most "
                           f"{MAX_FILE_BYTES / 1e6:g} MB)")
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise AirfoilError(f"{path}: cannot read airfoil file ({exc.strerror or exc})") from None
    if len(data) > MAX_FILE_BYTES:  # it grew after the stat
        raise AirfoilError(f"{path}: larger than any coordinate file (at most {MAX_FILE_BYTES / 1e6:g} MB)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise AirfoilError(f"{path}: not a UTF-8 text file") from None


def _read_rows(path: Path) -> tuple[str | None, np.ndarray, np.ndarray]:
    """Title (or None) and the numeric rows (N, 2) with their 1-based line numbers."""
    text = _read_text(path)
    title, rows, lines = None, [], []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        pair = _parse_pair(line)
        if pair is None:
            if title is None and not rows:
                title = line
                continue
            shown = line if len(line) <= 60 else line[:57] + "..."
            raise AirfoilError(f"{path}, line {lineno}: expected two numbers 'x y', got {shown!r}")
        rows.append(pair)
        lines.append(lineno)
    return title, np.array(rows, dtype=float).reshape(-1, 2), np.array(lines, dtype=int)


def _lednicer_counts(rows: np.ndarray) -> tuple[int, int] | None:
    """(n_upper, n_lower) if the first row is a Lednicer count line matching the rest."""
    if rows.shape[0] < 1:
        return None
    a, b = rows[0]
    if not (np.isfinite(a) and np.isfinite(b)) or a < 2 or b < 2 or a != round(a) or b != round(b):
        return None
    nu, nl = int(a), int(b)
    return (nu, nl) if nu + nl == rows.shape[0] - 1 else None


def _miscounted_lednicer(rows: np.ndarray) -> str | None:
    """The reason a file whose first row looks like a Lednicer count line ('61. 61.': two integers >= 2, far outside
    the contour of the other rows) does not match its points, else None."""
    if rows.shape[0] < 3 or _lednicer_counts(rows) is not None:
        return None
    a, b = rows[0]
    rest = rows[1:]
    if not (np.isfinite(a) and np.isfinite(b)) or a < 2 or b < 2 or a != round(a) or b != round(b):
        return None
    if not np.all(np.isfinite(rest)):
        return None
    extent = max(float(np.ptp(rest[:, 0])), float(np.ptp(rest[:, 1])), 1e-300)
    if max(abs(a - rest[:, 0].mean()), abs(b - rest[:, 1].mean())) < 3 * extent:
        return None
    return (f"the first numeric line ({a:g} {b:g}) reads as a Lednicer count line ({int(a)} upper + {int(b)} lower "
            f"= {int(a) + int(b)} points), but {rest.shape[0]} points follow it; correct the counts (or drop the line "
            "for a Selig file)")


def _first_self_intersection(x: np.ndarray, y: np.ndarray):
    """First pair (i, j) of non-adjacent contour segments that intersect or touch, else None.

    Segment k joins points k and k+1 (k = 0..N-2); the TE closure (last point back
    to the first) is not a segment, and segments 0 and N-2 are treated as adjacent
    through it. Vectorised over blocks of segment pairs.
    """
    ax, ay, bx, by = x[:-1], y[:-1], x[1:], y[1:]
    m = ax.size
    xmin, xmax = np.minimum(ax, bx), np.maximum(ax, bx)
    ymin, ymax = np.minimum(ay, by), np.maximum(ay, by)
    j = np.arange(m)[None, :]
    block = max(1, (1 << 18) // m)  # rows per block: ~2.6e5 pairs, a few MB per temporary

    def orient(px, py, qx, qy, rx, ry):
        return np.sign((qx - px) * (ry - py) - (qy - py) * (rx - px))

    for start in range(0, m, block):
        i = np.arange(start, min(m, start + block))[:, None]
        ai_x, ai_y, bi_x, bi_y = ax[i], ay[i], bx[i], by[i]
        d1 = orient(ai_x, ai_y, bi_x, bi_y, ax[j], ay[j])
        d2 = orient(ai_x, ai_y, bi_x, bi_y, bx[j], by[j])
        d3 = orient(ax[j], ay[j], bx[j], by[j], ai_x, ai_y)
        d4 = orient(ax[j], ay[j], bx[j], by[j], bi_x, bi_y)
        boxes = (
            (np.maximum(xmin[i], xmin[j]) <= np.minimum(xmax[i], xmax[j]))
            & (np.maximum(ymin[i], ymin[j]) <= np.minimum(ymax[i], ymax[j]))
        )
        hit = (j >= i + 2) & ~((i == 0) & (j == m - 1)) & (d1 * d2 <= 0) & (d3 * d4 <= 0) & boxes
        if hit.any():
            ii, jj = np.argwhere(hit)[0]
            return int(start + ii), int(jj)
    return None


def _normalise(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Translate, rotate and scale so the LE (farthest point from TE midpoint) is (0,0)
    and the TE midpoint (1,0)."""
    mx, my = 0.5 * (x[0] + x[-1]), 0.5 * (y[0] + y[-1])
    i_le = int(np.argmax(np.hypot(x - mx, y - my)))
    dx, dy = x - x[i_le], y - y[i_le]
    cx, cy = mx - x[i_le], my - y[i_le]
    chord = math.hypot(cx, cy)
    c, s = cx / chord, cy / chord
    return (c * dx + s * dy) / chord, (c * dy - s * dx) / chord


def _max_thickness(x: np.ndarray, y: np.ndarray, i_le: int) -> float:
    """The largest distance in y between the two sides of a normalised contour split at ``i_le`` (each side sorted
    by x and interpolated at the other's abscissae): near 0 for a flat plate or a camber line traced twice."""
    sides = [(x[: i_le + 1], y[: i_le + 1]), (x[i_le:], y[i_le:])]
    (xu, yu), (xl, yl) = [(a[np.argsort(a, kind="stable")], b[np.argsort(a, kind="stable")]) for a, b in sides]
    xs = np.concatenate((xu, xl))
    return float(np.max(np.abs(np.interp(xs, xu, yu) - np.interp(xs, xl, yl))))


def read_coordinates(path, name: str | None = None) -> Airfoil:
    """Read a Selig or Lednicer coordinate file and normalise it (lengths in chords).

    Selig: optional title line, then "x y" pairs in one loop TE -> upper -> LE
    -> lower -> TE. Lednicer: title line, a line with the two point counts
    (e.g. "61. 61."), then the upper surface LE -> TE and the lower surface
    LE -> TE (blank separator lines optional). The format is detected from the
    count line. '#' starts a comment; blank lines are ignored.

    The contour is translated, rotated and scaled so that the LE -- the point
    farthest from the TE midpoint (midpoint of the first and last points) --
    is at (0, 0) and the TE midpoint at (1, 0); a clockwise contour (lower
    surface first) is reversed into Selig order. ``name`` defaults to the
    title line, else the file stem.

    Raises AirfoilError (one line, naming the file) for a missing/unreadable
    file, non-numeric lines, fewer than 10 points, non-finite values, zero
    chord, duplicate consecutive points, a self-intersecting contour, or a
    surface that is not single-valued in x.
    """
    path = Path(os.fspath(path))
    title, rows, lines = _read_rows(path)
    counts = _lednicer_counts(rows)
    if counts is not None:
        nu, nl = counts
        upper, lower = rows[1 : 1 + nu], rows[1 + nu :]
        if np.array_equal(upper[0], lower[0]):
            lower = lower[1:]
        pts = np.vstack((upper[::-1], lower))
        row_lines = np.concatenate((lines[1 : 1 + nu][::-1], lines[1 + nu :][-lower.shape[0] :]))
    else:
        miscount = _miscounted_lednicer(rows)
        if miscount is not None:
            raise AirfoilError(f"{path}: {miscount}")
        pts, row_lines = rows, lines
    n = pts.shape[0]
    if n < MIN_POINTS:
        raise AirfoilError(f"{path}: only {n} coordinate points (at least {MIN_POINTS} needed)")
    if n > MAX_POINTS:
        raise AirfoilError(f"{path}: {n} coordinate points, more than {MAX_POINTS} (resample the contour)")
    bad = np.flatnonzero(~np.all(np.isfinite(pts), axis=1))
    if bad.size:
        raise AirfoilError(f"{path}, line {row_lines[bad[0]]}: non-finite coordinate")
    x, y = pts[:, 0].copy(), pts[:, 1].copy()

    extent = max(np.ptp(x), np.ptp(y))
    mx, my = 0.5 * (x[0] + x[-1]), 0.5 * (y[0] + y[-1])
    if np.max(np.hypot(x - mx, y - my)) <= 1e-12 * max(1.0, np.max(np.abs(pts))):
        raise AirfoilError(f"{path}: zero chord (all points coincide with the TE midpoint)")
    dup = np.flatnonzero(np.hypot(np.diff(x), np.diff(y)) <= 1e-12 * extent)
    if dup.size:
        k = dup[0]
        raise AirfoilError(
            f"{path}: duplicate consecutive points at lines {row_lines[k]} and "
            f"{row_lines[k + 1]} ({x[k]:.6g}, {y[k]:.6g})"
        )
    i_far = int(np.argmax(np.hypot(x - 0.5 * (x[0] + x[-1]), y - 0.5 * (y[0] + y[-1]))))  # the LE of _normalise
    thickness = _max_thickness(*_normalise(x, y), i_far)
    if thickness < 1e-4:  # chords: a NACA 0001 is 0.01 thick
        raise AirfoilError(f"{path}: zero thickness (at most {thickness:.2g} chords between the surfaces: a flat plate "
                           "or a camber line traced twice); the O-grid needs a section with thickness, e.g. naca0002")
    cross = _first_self_intersection(x, y)
    if cross is not None:
        i, j = cross
        raise AirfoilError(
            f"{path}: self-intersecting contour (segment lines {row_lines[i]}-{row_lines[i + 1]} "
            f"crosses lines {row_lines[j]}-{row_lines[j + 1]})"
        )

    turned = math.degrees(math.atan2(0.5 * (y[0] + y[-1]) - y[i_far], 0.5 * (x[0] + x[-1]) - x[i_far]))
    x, y = _normalise(x, y)
    area2 = np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))  # shoelace, closed polygon
    if area2 < 0.0:  # clockwise: lower surface first
        x, y = x[::-1].copy(), y[::-1].copy()
    i_le = int(np.argmin(np.hypot(x, y)))
    if i_le in (0, n - 1):
        raise AirfoilError(
            f"{path}: the leading edge is an end point of the contour; the file must run "
            "TE -> upper surface -> LE -> lower surface -> TE"
        )
    label = name if name is not None else (title if title is not None else path.stem)
    try:
        foil = Airfoil(name=label, x=x, y=y)
        foil._spline  # validate single-valued surfaces now, with the file named
    except AirfoilError as exc:
        raise AirfoilError(f"{path}: {exc}") from None
    if abs(turned) > ROTATION_NOTE_DEG and name is None:  # (the bundled files, named, are turned by 0.1 deg or less)
        warnings.warn(Note(f"{path}: the chord line (leading edge to trailing-edge midpoint) is at {turned:.2f} deg "
                           "to the file's x axis; the contour is turned onto the x axis, so --alpha is measured from "
                           "the chord line"), stacklevel=2)
    return foil


# --------------------------------------------------------------------------- #
# Named airfoils and resampling
# --------------------------------------------------------------------------- #


def _data_resource(filename: str):
    """Traversable for a bundled coordinate file in core/data/."""
    return resources.files(__package__ or "core").joinpath("data", filename)


def _load_bundled(filename: str, name: str) -> Airfoil:
    res = _data_resource(filename)
    with resources.as_file(res) as p:
        return read_coordinates(p, name=name)


_ACCEPTED = (
    "a NACA 4-digit code ('naca0012', 'NACA 2412', '0012', 'naca0012-closed'), "
    "'naca64a010', 'naca64a010-tr903', 'mbba3', or the path of a Selig/Lednicer coordinate file"
)


def load_airfoil(spec: str) -> Airfoil:
    """Airfoil from a name or a coordinate-file path (normalised, lengths in chords).

    Accepted (case-insensitive, spaces ignored in names):
    'naca0012', 'naca 2412', '0012' -> :func:`naca4`; 'naca0012-closed' ->
    closed TE; 'naca64a010' -> bundled core/data/naca64a010.dat;
    'naca64a010-tr903' -> bundled core/data/naca64a010_tr903.dat (NACA TR-903
    ordinates); 'mbba3' -> core/data/mbba3.dat if bundled; an existing file
    path -> :func:`read_coordinates` (a spec that looks like a path -- a slash or a suffix -- is always read as
    one, so a missing file says so).
    """
    raw = str(spec).strip()
    path = Path(raw).expanduser()
    if ("/" in raw or "\\" in raw or path.suffix) and not path.is_file():
        return read_coordinates(path)  # a spec that looks like a path is a file: AirfoilError says it is missing
    key = re.sub(r"\s+", "", raw.lower()).replace("_", "-")
    match = re.fullmatch(r"(?:naca)?(\d{4})(-closed)?", key)
    if match:
        return naca4(match.group(1), closed_te=match.group(2) is not None)
    if key in ("naca64a010", "64a010"):
        return _load_bundled("naca64a010.dat", "NACA 64A010")
    if key in ("naca64a010-tr903", "64a010-tr903"):
        return _load_bundled("naca64a010_tr903.dat", "NACA 64A010 (TR-903)")
    if key in ("mbba3", "mbb-a3"):
        if not _data_resource("mbba3.dat").is_file():
            raise AirfoilError(MBBA3_MISSING)
        return _load_bundled("mbba3.dat", "MBB A3")
    if raw and Path(raw).expanduser().is_file():
        return read_coordinates(Path(raw).expanduser())
    raise AirfoilError(f"unknown airfoil {raw!r}: expected {_ACCEPTED}")


def resample(airfoil: Airfoil, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` distinct surface points for an O-grid (lengths in chords).

    t_k = 2*pi*k/n, k = 0..n-1, evaluated with :meth:`Airfoil.surface`, so
    x = 0.5*(1 + cos t_k): cosine spacing, clustered at both the LE (k = n/2,
    at (0, 0)) and the TE; k = 1..n/2-1 is the upper surface, k = n/2+1..n-1
    the lower surface, running counter-clockwise. Point 0 is the trailing
    edge: for a closed TE the TE point (1, 0); for an open TE the midpoint of
    the TE base, (1, 0), so the TE corners are not grid points and the grid
    closes the finite TE thickness over the panels adjacent to point 0 (the
    last panel n-1 -> 0 and the first 0 -> 1), each bridging half the base.

    ``n`` must be even and >= 16. Returns (x, y, t), each of length n.
    """
    if not isinstance(n, (int, np.integer)) or n < 16 or n % 2:
        raise AirfoilError(f"resample: n must be an even integer >= 16, got {n!r}")
    n = int(n)
    t = _TWO_PI * np.arange(n) / n
    t[n // 2] = math.pi
    x, y = airfoil.surface(t)
    x, y = np.array(x, dtype=float), np.array(y, dtype=float)
    xu, yu = airfoil.surface(np.array([0.0, _TWO_PI]))
    x[0], y[0] = 0.5 * (xu[0] + xu[1]), 0.5 * (yu[0] + yu[1])
    return x, y, t
