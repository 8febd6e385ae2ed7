"""Regions of the complex plane in which eigenvalues are sought (core.eigenmodes): a circle, a box, or the N
eigenvalues nearest the shift. Each knows whether it contains a point, its default shift and the bound
max |z - sigma| over the region that decides when a Krylov iteration about sigma has found all of it."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["BOUNDARY_SLACK", "Circle", "Box", "Count", "Region", "circle", "box", "count"]


# Regions are closed, with a slack of BOUNDARY_SLACK (1 + |lam|) so that an eigenvalue lying on the boundary (a real
# eigenvalue of a real pencil on a box edge Im = 0, say) is counted whatever the sign of its round-off.
BOUNDARY_SLACK = 1e-10


@dataclass(frozen=True)
class Circle:
    """|lam - center| <= radius."""

    center: complex
    radius: float

    def contains(self, lam):
        """Boolean mask of the points lam inside the closed disc (with the BOUNDARY_SLACK tolerance)."""
        lam = np.asarray(lam)
        return np.abs(lam - self.center) <= self.radius + BOUNDARY_SLACK * (1 + np.abs(lam))

    def default_sigma(self) -> complex:
        """The centre of the circle."""
        return complex(self.center)

    def bound(self, sigma) -> float:
        """max |z - sigma| over the region."""
        return abs(complex(sigma) - self.center) + self.radius

    def describe(self) -> str:
        """'circle(centre ..., radius ...)'."""
        c = complex(self.center)
        return f"circle(centre {c.real:g}{c.imag:+g}j, radius {self.radius:g})"


@dataclass(frozen=True)
class Box:
    """x0 <= Re lam <= x1 and y0 <= Im lam <= y1."""

    x0: float
    x1: float
    y0: float
    y1: float

    def contains(self, lam):
        """Boolean mask of the points lam inside the closed box (with the BOUNDARY_SLACK tolerance)."""
        lam = np.asarray(lam)
        e = BOUNDARY_SLACK * (1 + np.abs(lam))
        return ((lam.real >= self.x0 - e) & (lam.real <= self.x1 + e) & (lam.imag >= self.y0 - e)
                & (lam.imag <= self.y1 + e))

    def default_sigma(self) -> complex:
        """The centre of the box."""
        return complex(0.5 * (self.x0 + self.x1), 0.5 * (self.y0 + self.y1))

    def bound(self, sigma) -> float:
        """max |z - sigma| over the region (at a corner of the box)."""
        sigma = complex(sigma)
        return max(abs(complex(x, y) - sigma) for x in (self.x0, self.x1) for y in (self.y0, self.y1))

    def describe(self) -> str:
        """'box(Re x0..x1, Im y0..y1)'."""
        return f"box(Re {self.x0:g}..{self.x1:g}, Im {self.y0:g}..{self.y1:g})"


@dataclass(frozen=True)
class Count:
    """The ``n`` eigenvalues nearest the shift."""

    n: int

    def contains(self, lam):  # every computed eigenvalue belongs to the region
        """All True, of the shape of lam."""
        return np.ones(np.shape(lam), dtype=bool)

    def default_sigma(self) -> complex:
        """The origin, 0."""
        return 0j

    def bound(self, sigma):
        """None: the region has no bound (the iteration stops at n eigenvalues)."""
        return None

    def describe(self) -> str:
        """'count(n nearest the shift)'."""
        return f"count({self.n} nearest the shift)"


Region = Circle | Box | Count


def circle(cx: float, cy: float, r: float) -> Circle:
    """The disc of radius r about cx + j cy."""
    if r <= 0:
        raise ValueError("circle radius must be positive")
    return Circle(complex(cx, cy), float(r))


def box(x0: float, x1: float, y0: float, y1: float) -> Box:
    """The rectangle x0 <= Re lam <= x1, y0 <= Im lam <= y1."""
    if not (x1 > x0 and y1 > y0):
        raise ValueError("box needs x1 > x0 and y1 > y0")
    return Box(float(x0), float(x1), float(y0), float(y1))


def count(N: int) -> Count:
    """The N eigenvalues nearest the shift."""
    if N < 1:
        raise ValueError("count needs N >= 1")
    return Count(int(N))


