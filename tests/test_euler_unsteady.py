"""The unsteady Euler reference (core.references.euler_unsteady) against independent checks: the geometric
conservation law, the Jacobian against complex steps along one direction and against finite differences, the
zero-frequency limit against steady solutions at two angles of attack, and the time-linearised response against
time marching of the same equations.

NACA 64A010, alpha 0, on the 65x26 grid (R 10) to stay fast; the 129x51 figures are in docs/validation.md.
"""
from __future__ import annotations

import numpy as np
import pytest

from eigenfoil.core.geometry import load_airfoil
from eigenfoil.core.grid import make_ogrid
from eigenfoil.core.references import euler_unsteady as eu
from eigenfoil.core.references.euler import Euler, Mesh


@pytest.fixture(scope="module")
def grid():
    return make_ogrid(load_airfoil("naca64a010"), 65, 26)


@pytest.fixture(scope="module")
def flow(grid):
    return eu.steady_euler(grid.x, grid.y, 0.5, 0.0, drop=5.0)


@pytest.fixture(scope="module")
def linear(flow):
    return eu.LinearisedEuler(flow, axis=0.25)


def test_uniform_flow_stays_uniform_on_a_moving_grid(grid):
    """A rigidly moving grid (turned by 3 deg, moved down by 0.2 chords, at a pitch rate and a plunge speed):
    the residual of the uniform free stream is zero to round-off in every cell away from the wall and the far
    field (their boundary conditions are not uniform flow); and for a straining motion the faces' swept areas
    add up to the rate of change of each cell's area (complex-step derivative of the area), the geometric
    conservation law that keeps a uniform flow uniform."""
    motion = eu.RigidMotion(axis=-0.5)
    x, y = motion.position(grid.x, grid.y, 0.2, np.radians(3.0))
    xd, yd = motion.velocity(grid.x, grid.y, 0.2, np.radians(3.0), 0.3, 0.05)
    mesh = Mesh(x, y)
    solver = Euler(mesh, 0.7, 2.0, vortex=False)
    vgi, vgj = mesh.face_speeds(xd, yd)
    moving = solver.moved(mesh, vgi, vgj)
    R = eu.residual(moving, moving.W)
    scale = np.max(np.abs(moving.W)) * np.max(mesh.sj_len)
    assert np.max(np.abs(R[:, :, 3:-4])) < 1e-12 * scale
    sweep = np.roll(vgi, -1, axis=0) - vgi + vgj[:, 1:] - vgj[:, :-1]
    assert np.max(np.abs(sweep)) < 1e-13 * np.max(np.abs(vgj))   # rigid: no cell changes its area

    # a straining motion (nodes moved by a smooth non-rigid field): d(area)/dt = sum of the face speeds
    rng = np.random.default_rng(3)
    a = rng.standard_normal(4)
    xd = a[0] * np.sin(grid.x) * np.cos(grid.y) + a[1] * grid.y ** 2
    yd = a[2] * np.cos(2 * grid.x) + a[3] * grid.x * grid.y
    h = 1e-30
    darea = Mesh(grid.x + 1j * h * xd, grid.y + 1j * h * yd).area.imag / h
    vgi, vgj = Mesh(grid.x, grid.y).face_speeds(xd, yd)
    sweep = np.roll(vgi, -1, axis=0) - vgi + vgj[:, 1:] - vgj[:, :-1]
    assert np.max(np.abs(sweep - darea)) < 1e-11 * np.max(np.abs(darea))


def test_coloured_jacobian_is_the_derivative_of_the_residual(flow, linear):
    """dR/dW from the coloured complex steps against (a) one complex step along a random direction (the whole
    residual at once, no colouring: exact to round-off) and (b) central finite differences (independent of the
    complex-step branches of |.| and max; 1e-4, the pressure switch's kinks)."""
    rng = np.random.default_rng(0)
    v = rng.standard_normal(flow.W.shape)
    h = 1e-30
    exact = (eu.residual(flow.solver, flow.W + 1j * h * v).imag / h).ravel()
    jv = linear.ops.J @ v.ravel()
    assert np.linalg.norm(jv - exact) < 1e-11 * np.linalg.norm(exact)
    d = 1e-6
    fd = ((eu.residual(flow.solver, flow.W + d * v) - eu.residual(flow.solver, flow.W - d * v)) / (2 * d)).ravel()
    assert np.linalg.norm(jv - fd) < 1e-4 * np.linalg.norm(fd)


def test_newton_converges_the_steady_solution(grid, flow):
    """The Newton steps with the exact Jacobian take the Runge-Kutta solution (5 orders) to a largest residual of
    1e-11 per unit area in at most four steps, and keep the symmetric flow symmetric (alpha 0: c_l 0)."""
    assert flow.residual < 1e-11
    assert flow.newton_steps <= 4
    assert abs(flow.cl) < 1e-10


def test_zero_frequency_limit_is_the_steady_lift_slope(grid, flow, linear):
    """At omega_bar 0 the pitch response is d c_l / d alpha and d c_m / d alpha of the steady flow: central
    differences of two steady solutions at alpha = +-0.25 deg on the grid at rest (the grid turned by alpha is
    the free stream turned by -alpha) within 0.2 %; a steady plunge changes nothing."""
    sol = linear.solve(0.0)
    d = 0.25
    plus = eu.steady_euler(grid.x, grid.y, 0.5, d, drop=5.0)
    minus = eu.steady_euler(grid.x, grid.y, 0.5, -d, drop=5.0)
    cm = [float(np.sum(eu.loads(f.solver, f.W, (0.25, 0.0))[1])) for f in (plus, minus)]
    dcl = (plus.cl - minus.cl) / np.radians(2 * d)
    dcm = (cm[0] - cm[1]) / np.radians(2 * d)
    assert abs(sol["pitch"][0] - dcl) < 2e-3 * abs(dcl)
    assert abs(sol["pitch"][1] - dcm) < 5e-3 * abs(dcm)
    assert abs(sol["plunge"][0]) < 1e-8 and abs(sol["plunge"][1]) < 1e-8


def test_time_marching_agrees_with_the_linearisation(flow, linear):
    """Pitch about c/4 at 0.1 deg, omega_bar 0.5, M 0.5: the first harmonics of the last of three periods of dual
    time stepping (32 steps a period) against the linearised response with the symbol of the same time
    differences (bdf2_symbol) within 0.5 % and 0.5 deg, and against the exact j omega within 1 % and 1 deg; the
    periodicity criterion below 2 % and the second harmonic below 1e-3 of the first."""
    amp = np.radians(0.1)
    r = eu.march(flow, "pitch", 0.5, amp, 0.25, steps_per_period=32, periods=3, inner_drop=2.0)
    discrete = linear.solve(0.5, s_state=eu.bdf2_symbol(0.5 * 0.5, r.dt))["pitch"]
    exact = linear.solve(0.5)["pitch"]
    for ref, tol, deg in ((discrete, 5e-3, 0.5), (exact, 1e-2, 1.0)):
        for got, want in ((r.cl, ref[0]), (r.cm, ref[1])):
            assert abs(got - want) < tol * abs(want)
            assert abs(np.degrees(np.angle(got / want))) < deg
    assert r.periodicity < 2e-2
    assert r.second_harmonic < 1e-3
